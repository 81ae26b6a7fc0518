"""screwdoe surrogate package: response surfaces, ANOVA, alternative surrogates and export.

Public names are imported lazily (PEP 562) so that ``import screwdoe.surrogate.runtime`` -- the
numpy-only loader used in controllers -- does not pull in pandas, scipy or statsmodels.
To export a new name, add ``"Name": "._module"`` to ``_LAZY`` (no eager imports here).
"""

from __future__ import annotations

import importlib

_LAZY = {
    # response surfaces and their results
    "ResponseSurface": "._response_surface",
    "PerfectFitWarning": "._response_surface",
    "OutOfRangeWarning": "._response_surface",
    "FactorCoding": "._coding",
    "Prediction": "._results",
    "FitSummary": "._results",
    "Equation": "._results",
    "StationaryPoint": "._results",
    "Canonical": "._results",
    "SteepestPath": "._results",
    "Solution": "._results",
    # alternative surrogates
    "GaussianProcess": "._alternatives",
    "RadialBasis": "._alternatives",
    "PowerLaw": "._alternatives",
    "PowerLawSummary": "._alternatives",
    "Comparison": "._alternatives",
    "compare": "._alternatives",
    # plots (PNG files; the returned PlotResult holds the plotted data)
    "PlotResult": "._plots",
    "pareto_chart": "._plots",
    "normal_plot_effects": "._plots",
    "normal_plot_residuals": "._plots",
    "residuals_vs_fits": "._plots",
    "residuals_vs_order": "._plots",
    "main_effects_plot": "._plots",
    "interaction_plot": "._plots",
    "contour_plot": "._plots",
    "surface_plot": "._plots",
    "write_standard_plots": "._plots",
    "display_name": "._plots",
    "axis_label": "._plots",
    # desirability optimisation and confirmation runs
    "Goal": "._desirability",
    "Maximize": "._desirability",
    "Minimize": "._desirability",
    "Target": "._desirability",
    "InRange": "._desirability",
    "composite_desirability": "._desirability",
    "optimize": "._optimize",
    "Optimum": "._optimize",
    "Candidate": "._optimize",
    "LinearConstraint": "._optimize",
    "InfeasibleGoalsWarning": "._optimize",
    "confirm": "._confirm",
    "Confirmation": "._confirm",
    # verdicts in words, extrapolation flags and response transforms
    "ModelVerdict": "._verdict",
    "model_verdict": "._verdict",
    "ConfirmationVerdict": "._verdict",
    "confirmation_verdict": "._verdict",
    "format_p": "._verdict",
    "DesignRegion": "._extrapolation",
    "Extrapolation": "._extrapolation",
    "extrapolation": "._extrapolation",
    "design_region": "._extrapolation",
    "ResponseTransform": "._transform",
    # convergence over parcel sizes and two-level (multi-fidelity) correction models
    "ConvergenceEvidence": "._convergence",
    "assess_convergence": "._convergence",
    "plot_convergence": "._convergence",
    "MultiFidelity": "._multifidelity",
    "MultiFidelitySummary": "._multifidelity",
    "Estimate": "._multifidelity",
    "LeaveOneOut": "._multifidelity",
    "HighPointSelection": "._multifidelity",
    "min_high_points": "._multifidelity",
    "select_high_points": "._multifidelity",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

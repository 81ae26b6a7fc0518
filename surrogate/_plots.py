"""Diagnostic and response plots written to PNG files (matplotlib Agg, no pyplot state).

Every function returns a `PlotResult` whose `data` is exactly what was drawn, so tests and
reports can check the plotted quantities (critical t, effect order, grid values) without pixels.
The layouts follow Minitab's (seed 004 Figs 7-16): Pareto chart of standardized effects with the
critical t line, normal probability plots, residuals vs fits / order, main effects, interaction,
contour and surface plots over two factors with the others held.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

import screwdoe._validation as _validate


@dataclass(frozen=True, eq=False)
class PlotResult:
    """A written figure and the data it shows.

    Attributes
    ----------
    path : pathlib.Path
        PNG file written.
    kind : str
        Plot type ("pareto", "normal_effects", "contour", ...).
    data : pandas.DataFrame
        The plotted points (one row per bar/point/grid node).
    values : dict
        Scalar annotations (e.g. ``critical_t``, ``alpha``, held factor values).
    """

    path: Path
    kind: str
    data: pd.DataFrame
    values: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain dict (data as lists)."""
        return {
            "path": str(self.path),
            "kind": self.kind,
            "data": self.data.to_dict(orient="list"),
            "values": dict(self.values),
        }

    def to_frame(self) -> pd.DataFrame:
        """The plotted data."""
        return self.data.copy()


def _figure(width=6.4, height=4.8, projection=None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1, projection=projection)
    return fig, ax


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, format="png")
    return path


def _blom(n: int) -> np.ndarray:
    """Normal scores by Blom's plotting positions (i - 3/8) / (n + 1/4)."""
    return stats.norm.ppf((np.arange(1, n + 1) - 0.375) / (n + 0.25))


def display_name(name: str, unit: str | None = None) -> str:
    """A column name as a label: underscores as spaces, a unit suffix already given by `unit`
    dropped (``speed_rpm``, "rpm" -> ``speed``; ``mass_flow_tph``, "t/h" -> ``mass flow``)."""
    words = str(name).split("_")
    suffix = {"tph": "t/h", "rpm": "rpm", "deg": "deg", "mm": "mm", "pct": "%", "min": "min"}
    if unit and len(words) > 1 and suffix.get(words[-1]) == unit:
        words = words[:-1]
    return " ".join(words)


def axis_label(name: str, unit: str | None = None) -> str:
    """``display_name`` with the unit in brackets: ``speed [rpm]``, ``clearance [mm]``."""
    text = display_name(name, unit)
    return f"{text} [{unit}]" if unit else text


def _label(rs) -> str:
    """The response's axis label, on the transformed scale when the fit has a transform."""
    unit = getattr(rs, "response_unit", None)
    transform = getattr(rs, "transform_", None)
    if transform is not None and transform.active:
        return transform.label(display_name(rs.response_, unit)) + (f" ({unit})" if unit else "")
    return axis_label(rs.response_, unit)


def _response_label(rs) -> str:
    """The response's axis label on its own (back-transformed) scale."""
    return axis_label(rs.response_, getattr(rs, "response_unit", None))


def _term_label(rs, term: str) -> str:
    """A model term with factor display names: ``speed_rpm*clearance`` -> ``speed*clearance``."""
    units = {c.name: c.unit for c in rs.factors_}
    return "*".join(display_name(part, units.get(part)) for part in term.split("*"))


def _wrap(fig, text: str, fontsize: float) -> str:
    """`text` wrapped to the figure's width (about 0.55 em per character)."""
    import textwrap

    chars = max(20, int(fig.get_figwidth() * 72 / (0.55 * fontsize)))
    return "\n".join(textwrap.fill(line, chars) for line in text.split("\n"))


def _factor_label(rs, name: str) -> str:
    coding = rs.factors_[rs.factor_names_.index(name)]
    return axis_label(name, coding.unit)


def _hold_text(rs, held: Mapping[str, float]) -> str:
    """``hold: speed = 200 rpm, pitch = 82.5 mm``."""
    parts = []
    for name, value in held.items():
        unit = rs.factors_[rs.factor_names_.index(name)].unit
        parts.append(f"{display_name(name, unit)} = {value:.4g}{f' {unit}' if unit else ''}")
    return "hold: " + ", ".join(parts) if parts else ""


def _outside(rs, coded: np.ndarray) -> np.ndarray:
    """Which coded points (m, k) lie outside the convex hull of the fitted runs."""
    from ._extrapolation import design_region

    return ~design_region(rs).contains(coded)


def _coded_frame(rs, columns: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.column_stack(
        [
            c.code(np.asarray(columns[n], dtype=float))
            for n, c in zip(rs.factor_names_, rs.factors_, strict=True)
        ]
    )


def _effects(rs) -> pd.DataFrame:
    table = rs.coefficients()
    terms = [t for t in rs.terms_ if t in table.index]
    return pd.DataFrame(
        {
            "term": terms,
            "t": table.loc[terms, "t"].to_numpy(),
            "p": table.loc[terms, "p"].to_numpy(),
        }
    )


def _critical_t(rs, alpha: float) -> float:
    alpha = _validate.probability("alpha", alpha)
    return float(stats.t.ppf(1.0 - alpha / 2.0, rs.df_resid_))


def pareto_chart(rs, path, alpha: float = 0.05) -> PlotResult:
    """Pareto chart of standardized effects |t| with the critical t line.

    Parameters
    ----------
    rs : ResponseSurface
        Fitted surface (block terms are not shown, as in Minitab).
    path : str or Path
        PNG to write.
    alpha : float
        Significance level of the reference line t_(1 - alpha/2, df_error).

    Returns
    -------
    PlotResult
        data: ``term``, ``effect`` (|t|), ``significant``, largest first; values:
        ``critical_t``, ``alpha``, ``df``.
    """
    crit = _critical_t(rs, alpha)
    eff = _effects(rs)
    eff["effect"] = eff["t"].abs()
    eff = eff.sort_values("effect", ascending=False, kind="stable").reset_index(drop=True)
    eff["significant"] = eff["effect"] > crit
    fig, ax = _figure(6.4, max(3.0, 0.3 * len(eff) + 1.8))
    ypos = np.arange(len(eff))[::-1]
    ax.barh(ypos, eff["effect"], color=np.where(eff["significant"], "tab:blue", "tab:gray"))
    ax.set_yticks(ypos, [_term_label(rs, t) for t in eff["term"]])
    ax.axvline(crit, color="tab:red", linestyle="--", label=f"critical |t| = {crit:.3f}")
    ax.set_xlabel("Standardized effect |t| (dimensionless)")
    ax.set_title(
        f"Pareto chart of the standardized effects\n(response is {_label(rs)}, alpha = {alpha:g})",
        fontsize=10,
    )
    ax.legend(loc="lower right", fontsize=8)
    out = _save(fig, path)
    return PlotResult(
        path=out,
        kind="pareto",
        data=eff[["term", "effect", "significant"]],
        values={"critical_t": crit, "alpha": alpha, "df": rs.df_resid_},
    )


def normal_plot_effects(rs, path, alpha: float = 0.05) -> PlotResult:
    """Normal probability plot of the standardized effects (t values), significant ones marked.

    Returns
    -------
    PlotResult
        data: ``term``, ``effect`` (t, ascending), ``normal_score`` (Blom), ``significant``.
    """
    crit = _critical_t(rs, alpha)
    eff = _effects(rs).sort_values("t", kind="stable").reset_index(drop=True)
    eff = eff.rename(columns={"t": "effect"})
    eff["normal_score"] = _blom(len(eff))
    eff["significant"] = eff["effect"].abs() > crit
    fig, ax = _figure()
    sig = eff["significant"].to_numpy()
    ax.scatter(
        eff["effect"][~sig], eff["normal_score"][~sig], color="tab:gray", label="not significant"
    )
    ax.scatter(eff["effect"][sig], eff["normal_score"][sig], color="tab:red", label="significant")
    lo, hi = float(eff["effect"].min()), float(eff["effect"].max())
    span = max(hi - lo, 1e-12)
    ax.set_xlim(lo - 0.15 * span, hi + 0.15 * span)
    middle = 0.5 * (lo + hi)
    for _, row in eff[eff["significant"]].iterrows():
        right = row["effect"] <= middle  # label towards the inside of the frame
        ax.annotate(
            _term_label(rs, row["term"]),
            (row["effect"], row["normal_score"]),
            xytext=(5 if right else -5, 0),
            textcoords="offset points",
            ha="left" if right else "right",
            va="center",
            fontsize=8,
            annotation_clip=True,
        )
    ax.set_xlabel("Standardized effect t (dimensionless)")
    ax.set_ylabel("Normal score (dimensionless)")
    ax.set_title(
        f"Normal plot of the standardized effects\n(response is {_label(rs)}, alpha = {alpha:g})",
        fontsize=10,
    )
    ax.legend(loc="upper left", fontsize=8)
    out = _save(fig, path)
    return PlotResult(
        path=out,
        kind="normal_effects",
        data=eff[["term", "effect", "normal_score", "significant"]],
        values={"critical_t": crit, "alpha": alpha},
    )


def normal_plot_residuals(rs, path) -> PlotResult:
    """Normal probability plot of the residuals with the line mean + s * z.

    Returns
    -------
    PlotResult
        data: ``residual`` (ascending), ``normal_score``, ``run`` (0-based run order).
    """
    order = np.argsort(rs.residuals_, kind="stable")
    data = pd.DataFrame(
        {"residual": rs.residuals_[order], "normal_score": _blom(rs.n_), "run": order}
    )
    fig, ax = _figure()
    ax.scatter(data["residual"], data["normal_score"], color="tab:blue")
    z = np.array([data["normal_score"].min(), data["normal_score"].max()])
    sd = float(np.std(rs.residuals_, ddof=1))
    ax.plot(float(np.mean(rs.residuals_)) + sd * z, z, color="tab:red")
    ax.set_xlabel(f"Residual, {_label(rs)}")
    ax.set_ylabel("Normal score (dimensionless)")
    ax.set_title("Normal probability plot of residuals")
    out = _save(fig, path)
    return PlotResult(path=out, kind="normal_residuals", data=data, values={"s": sd})


def residuals_vs_fits(rs, path) -> PlotResult:
    """Residuals against fitted values. data: ``fitted``, ``residual``."""
    data = pd.DataFrame({"fitted": rs.fitted_, "residual": rs.residuals_})
    fig, ax = _figure()
    ax.scatter(data["fitted"], data["residual"], color="tab:blue")
    ax.axhline(0.0, color="tab:red", linestyle="--")
    ax.set_xlabel(f"Fitted value, {_label(rs)}")
    ax.set_ylabel(f"Residual, {_label(rs)}")
    ax.set_title("Residuals versus fits")
    return PlotResult(path=_save(fig, path), kind="residuals_vs_fits", data=data)


def residuals_vs_order(rs, path) -> PlotResult:
    """Residuals in run (data row) order. data: ``order`` (1-based), ``residual``."""
    data = pd.DataFrame({"order": np.arange(1, rs.n_ + 1), "residual": rs.residuals_})
    fig, ax = _figure()
    ax.plot(data["order"], data["residual"], marker="o", color="tab:blue")
    ax.axhline(0.0, color="tab:red", linestyle="--")
    ax.set_xlabel("Observation order (run)")
    ax.set_ylabel(f"Residual, {_label(rs)}")
    ax.set_title("Residuals versus order")
    return PlotResult(path=_save(fig, path), kind="residuals_vs_order", data=data)


def main_effects_plot(rs, path) -> PlotResult:
    """Main effects plot of data means: mean response at each distinct level of each factor.

    Returns
    -------
    PlotResult
        data: ``factor``, ``level`` (natural units), ``mean``, ``n``; values: ``grand_mean``.
    """
    frame = rs.data_
    rows = []
    for name in rs.factor_names_:
        grouped = frame.groupby(name)[rs.response_]
        for level, vals in grouped:
            rows.append(
                {
                    "factor": name,
                    "level": float(level),
                    "mean": float(vals.mean()),
                    "n": int(vals.size),
                }
            )
    data = pd.DataFrame(rows)
    k = len(rs.factor_names_)
    fig, axes = _panels(k)
    grand = float(np.mean(frame[rs.response_]))
    for i, (ax, name) in enumerate(zip(axes, rs.factor_names_, strict=False)):
        sub = data[data["factor"] == name]
        ax.plot(sub["level"], sub["mean"], marker="o", color="tab:blue")
        ax.axhline(grand, color="gray", linestyle="--")
        ax.set_xlabel(_factor_label(rs, name))
        if i % _PANEL_COLUMNS == 0:
            ax.set_ylabel(f"Mean of {_response_label(rs)}", fontsize=9)
    name = display_name(rs.response_, rs.response_unit)
    fig.suptitle(_wrap(fig, f"Main effects plot for {name} (data means)", 11), fontsize=11)
    return PlotResult(
        path=_save(fig, path), kind="main_effects", data=data, values={"grand_mean": grand}
    )


# Panels per row of the multi-panel figures: three 3.6-inch panels make a 10.8-inch figure whose
# 9-10 pt labels stay legible at a report's page width (about 1100 px).
_PANEL_COLUMNS = 3


def _panels(n: int, width: float = 3.6, height: float = 3.1):
    """A figure with `n` panels, at most `_PANEL_COLUMNS` per row; unused panels hidden."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cols = min(_PANEL_COLUMNS, n)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(width * cols, height * rows + 0.5), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes


def _hold_values(rs, hold: Mapping[str, float] | None, skip: Sequence[str]) -> dict:
    hold = dict(hold or {})
    unknown = [n for n in hold if n not in rs.factor_names_]
    if unknown:
        raise ValueError(f"hold must name factors {rs.factor_names_}, got {unknown}")
    return {
        n: float(hold.get(n, c.centre))
        for n, c in zip(rs.factor_names_, rs.factors_, strict=True)
        if n not in skip
    }


def _predict_frame(rs, columns: dict) -> np.ndarray:
    import warnings

    from ._response_surface import OutOfRangeWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutOfRangeWarning)
        return rs.predict(pd.DataFrame(columns)).mean


def interaction_plot(
    rs,
    path,
    pairs: Sequence[tuple[str, str]] | None = None,
    hold: Mapping[str, float] | None = None,
    n: int = 25,
) -> PlotResult:
    """Interaction plot of fitted means: response along factor a at the low and high setting
    (coded -1/+1) of factor b, other factors held (default: their centre).

    Returns
    -------
    PlotResult
        data: ``a``, ``b``, ``a_value``, ``b_value``, ``predicted`` for every drawn point.
    """
    names = rs.factor_names_
    if len(names) < 2:
        raise ValueError(f"interaction_plot needs >= 2 factors, got {names}")
    pairs = list(pairs) if pairs is not None else list(itertools.combinations(names, 2))
    for a, b in pairs:
        if a not in names or b not in names or a == b:
            raise ValueError(f"pairs must be two different factors of {names}, got {(a, b)}")
    fig, axes = _panels(len(pairs))
    rows = []
    for i, (ax, (a, b)) in enumerate(zip(axes, pairs, strict=False)):
        ia, ib = names.index(a), names.index(b)
        grid = np.linspace(rs.data_min_[ia], rs.data_max_[ia], n)
        held = _hold_values(rs, hold, (a, b))
        for coded_b, style, color in ((-1.0, "--", "tab:blue"), (1.0, "-", "tab:red")):
            bval = float(rs.factors_[ib].decode(coded_b))
            cols_ = {**{k: np.full(n, v) for k, v in held.items()}, a: grid, b: np.full(n, bval)}
            pred = _predict_frame(rs, cols_)
            outside = _outside(rs, _coded_frame(rs, cols_))
            unit = rs.factors_[ib].unit
            ax.plot(
                grid,
                np.where(outside, np.nan, pred),
                linestyle=style,
                color=color,
                label=f"{display_name(b, unit)} = {bval:.4g}{f' {unit}' if unit else ''}",
            )
            ax.plot(grid, np.where(outside, pred, np.nan), linestyle=":", color=color, lw=1.0)
            rows += [
                {"a": a, "b": b, "a_value": float(x), "b_value": bval, "predicted": float(p),
                 "outside_hull": bool(o)}
                for x, p, o in zip(grid, pred, outside, strict=True)
            ]  # fmt: skip
        ax.set_xlabel(_factor_label(rs, a))
        if i % _PANEL_COLUMNS == 0:
            ax.set_ylabel(_response_label(rs), fontsize=9)
        ax.legend(fontsize=7)
    name = display_name(rs.response_, rs.response_unit)
    title = (
        f"Interaction plot for {name} (fitted means; dotted: outside the convex hull of the "
        "design points)"
    )
    if len(names) > 2:
        held = _hold_text(rs, _hold_values(rs, hold, ())).removeprefix("hold: ")
        title += "\nfactors off a panel's axis and legend held at " + held
    fig.suptitle(_wrap(fig, title, 9), fontsize=9)
    return PlotResult(
        path=_save(fig, path),
        kind="interaction",
        data=pd.DataFrame(rows),
        values={"hold": _hold_values(rs, hold, ()), "unit": rs.response_unit},
    )


def _grid(rs, x: str, y: str, hold, n: int):
    names = rs.factor_names_
    for f in (x, y):
        if f not in names:
            raise ValueError(f"plot factors must be among {names}, got {f!r}")
    if x == y:
        raise ValueError(f"x and y must be different factors, got {x!r} twice")
    n = _validate.positive_int("n", n, minimum=2)
    ix, iy = names.index(x), names.index(y)
    gx = np.linspace(rs.data_min_[ix], rs.data_max_[ix], n)
    gy = np.linspace(rs.data_min_[iy], rs.data_max_[iy], n)
    X, Y = np.meshgrid(gx, gy)
    held = _hold_values(rs, hold, (x, y))
    cols = {**{k: np.full(X.size, v) for k, v in held.items()}, x: X.ravel(), y: Y.ravel()}
    Z = _predict_frame(rs, cols).reshape(X.shape)
    outside = _outside(rs, _coded_frame(rs, cols))
    data = pd.DataFrame(
        {x: X.ravel(), y: Y.ravel(), "predicted": Z.ravel(), "outside_hull": outside}
    )
    return X, Y, Z, held, data


def contour_plot(
    rs, path, x: str, y: str, hold: Mapping[str, float] | None = None, n: int = 60, levels: int = 12
) -> PlotResult:
    """Filled contour plot of the fitted response over factors `x` and `y` (fitted ranges),
    the other factors held at `hold` (default: their centre), design points overlaid.

    Returns
    -------
    PlotResult
        data: one row per grid node (``x``, ``y`` columns named by factor, ``predicted``);
        values: ``hold``.
    """
    X, Y, Z, held, data = _grid(rs, x, y, hold, n)
    fig, ax = _figure(6.8, 5.2)
    filled = ax.contourf(X, Y, Z, levels=levels, cmap="viridis")
    lines = ax.contour(X, Y, Z, levels=levels, colors="k", linewidths=0.5)
    ax.clabel(lines, fontsize=7)
    fig.colorbar(filled, ax=ax, label=_response_label(rs))
    outside = data["outside_hull"].to_numpy().reshape(X.shape).astype(float)
    if outside.any():
        ax.contourf(X, Y, outside, levels=[0.5, 1.5], colors="none", hatches=["///"], zorder=2)
        ax.contour(X, Y, outside, levels=[0.5], colors="white", linewidths=1.2, zorder=2)
    ax.scatter(rs.data_[x], rs.data_[y], color="white", edgecolor="k", s=18, zorder=3)
    ax.set_xlabel(_factor_label(rs, x))
    ax.set_ylabel(_factor_label(rs, y))
    title = f"Contour plot of {display_name(rs.response_, rs.response_unit)}"
    if held:
        title += "\n" + _hold_text(rs, held)
    if outside.any():
        title += "\nhatched: outside the convex hull of the design points"
    ax.set_title(_wrap(fig, title, 8), fontsize=8)
    labels = {
        "title": title,
        "xlabel": ax.get_xlabel(),
        "ylabel": ax.get_ylabel(),
        "colorbar": _response_label(rs),
    }
    return PlotResult(
        path=_save(fig, path), kind="contour", data=data, values={"hold": held, **labels}
    )


def surface_plot(
    rs, path, x: str, y: str, hold: Mapping[str, float] | None = None, n: int = 40
) -> PlotResult:
    """3-D surface plot of the fitted response over `x` and `y`, others held.

    Returns
    -------
    PlotResult
        Same data layout as `contour_plot`.
    """
    X, Y, Z, held, data = _grid(rs, x, y, hold, n)
    fig, ax = _figure(7.0, 5.6, projection="3d")
    outside = data["outside_hull"].to_numpy().reshape(X.shape)
    ax.plot_surface(X, Y, np.where(outside, np.nan, Z), cmap="viridis", linewidth=0)
    if outside.any():
        ax.plot_wireframe(
            X, Y, np.where(outside, Z, np.nan), color="gray", linewidth=0.4, rstride=2, cstride=2
        )
    ax.set_xlabel(_factor_label(rs, x), fontsize=8)
    ax.set_ylabel(_factor_label(rs, y), fontsize=8)
    ax.set_zlabel(_response_label(rs), fontsize=8)
    title = f"Surface plot of {display_name(rs.response_, rs.response_unit)}"
    if held:
        title += "\n" + _hold_text(rs, held)
    if outside.any():
        title += "\ngray mesh: outside the convex hull of the design points"
    ax.set_title(_wrap(fig, title, 8), fontsize=8)
    return PlotResult(path=_save(fig, path), kind="surface", data=data, values={"hold": held})


def write_standard_plots(
    rs,
    directory,
    prefix: str | None = None,
    alpha: float = 0.05,
    hold: Mapping[str, float] | None = None,
    max_pairs: int = 10,
) -> list[PlotResult]:
    """All the standard figures for one response, named ``<prefix>_<kind>[_x_y].png``.

    Contour and surface plots are drawn for the first `max_pairs` factor pairs.
    """
    directory = Path(directory)
    prefix = prefix or rs.response_
    out = [
        pareto_chart(rs, directory / f"{prefix}_pareto.png", alpha=alpha),
        normal_plot_effects(rs, directory / f"{prefix}_normal_effects.png", alpha=alpha),
        normal_plot_residuals(rs, directory / f"{prefix}_normal_residuals.png"),
        residuals_vs_fits(rs, directory / f"{prefix}_residuals_vs_fits.png"),
        residuals_vs_order(rs, directory / f"{prefix}_residuals_vs_order.png"),
        main_effects_plot(rs, directory / f"{prefix}_main_effects.png"),
    ]
    names = rs.factor_names_
    if len(names) >= 2:
        pairs = list(itertools.combinations(names, 2))[:max_pairs]
        out.append(
            interaction_plot(rs, directory / f"{prefix}_interaction.png", pairs=pairs, hold=hold)
        )
        for a, b in pairs:
            out.append(
                contour_plot(rs, directory / f"{prefix}_contour_{a}_{b}.png", a, b, hold=hold)
            )
            out.append(
                surface_plot(rs, directory / f"{prefix}_surface_{a}_{b}.png", a, b, hold=hold)
            )
    return out

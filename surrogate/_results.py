"""Frozen result types returned by the surrogate models (no bare tuples)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True, eq=False)
class Prediction:
    """Predicted response at a set of points.

    Attributes
    ----------
    mean : (n,) float
        Predicted response, in the response's units.
    lower, upper : (n,) float or None
        Interval bounds; ``None`` when no interval was asked for (never NaN-filled arrays).
    interval : {"confidence", "prediction"} or None
        Which interval the bounds are: for the mean response, or for a new observation.
    level : float or None
        Coverage probability of the interval (e.g. 0.95).
    std : (n,) float or None
        Standard error of the mean (confidence) or of a new observation (prediction).
    """

    mean: np.ndarray
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    interval: str | None = None
    level: float | None = None
    std: np.ndarray | None = None

    @classmethod
    def symmetric(
        cls, mean: np.ndarray, std: np.ndarray, quantile: float, interval: str, level: float
    ) -> Prediction:
        """The interval ``mean -+ quantile * std`` (a normal or t quantile at `level`)."""
        return cls(
            mean=mean,
            lower=mean - quantile * std,
            upper=mean + quantile * std,
            interval=interval,
            level=float(level),
            std=std,
        )

    def to_dict(self) -> dict:
        """Plain-Python form (lists), JSON-ready."""
        return {
            k: _plain(getattr(self, k))
            for k in ("mean", "lower", "upper", "interval", "level", "std")
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per point: mean and, when present, std, lower and upper."""
        cols = {"mean": self.mean}
        for k in ("std", "lower", "upper"):
            if getattr(self, k) is not None:
                cols[k] = getattr(self, k)
        return pd.DataFrame(cols)


@dataclass(frozen=True)
class FitSummary:
    """Model summary statistics (Minitab "Model Summary").

    Attributes
    ----------
    s : float
        Residual standard error sqrt(SSE / df_resid), response units.
    r2, r2_adj, r2_pred : float
        R-squared, adjusted R-squared and predicted R-squared (1 - PRESS / SST).
    press : float
        Prediction error sum of squares, sum of (e_i / (1 - h_ii))^2; ``inf`` when a point has
        leverage 1 (then r2_pred is ``-inf``).
    n : int
        Number of runs used.
    df_resid : int
        Error degrees of freedom.
    """

    s: float
    r2: float
    r2_adj: float
    r2_pred: float
    press: float
    n: int
    df_resid: int

    def to_dict(self) -> dict:
        """Plain dict."""
        return {k: _plain(v) for k, v in self.__dict__.items()}

    def to_frame(self) -> pd.DataFrame:
        """One-row DataFrame."""
        return pd.DataFrame([self.to_dict()])


@dataclass(frozen=True)
class Equation:
    """A fitted polynomial written out term by term.

    Attributes
    ----------
    response : str
        Response name (left-hand side).
    coefficients : dict of str to float
        Term name (``"Constant"``, ``"speed_rpm"``, ``"speed_rpm*pitch"``) to coefficient.
    coded : bool
        Whether the terms are in coded units.
    block_offsets : dict of str to float
        Additive offset of each block (empty without blocks); the equation itself is the
        average over blocks.
    text : str
        The equation as printed.
    """

    response: str
    coefficients: dict
    coded: bool
    block_offsets: dict = field(default_factory=dict)
    text: str = ""

    def __str__(self) -> str:
        return self.text

    def to_dict(self) -> dict:
        """Plain dict."""
        return {k: _plain(v) for k, v in self.__dict__.items()}

    def to_frame(self) -> pd.DataFrame:
        """Coefficients as a one-column DataFrame indexed by term."""
        return pd.DataFrame({"coef": pd.Series(self.coefficients, dtype=float)})


@dataclass(frozen=True)
class StationaryPoint:
    """Stationary point of a second-order surface.

    Attributes
    ----------
    point : dict of str to float
        Location, in natural units (or coded when asked with ``coded=True``).
    coded_point, natural_point : dict of str to float
        The location in both unit systems.
    predicted : float
        Predicted response there (average over blocks).
    nature : {"maximum", "minimum", "saddle", "ridge"}
        From the signs of the eigenvalues (see `ResponseSurface.canonical`).
    distance : float
        Euclidean distance from the design centre, coded units.
    inside : bool
        Whether the point lies inside the fitted range of every factor.
    """

    point: dict
    coded_point: dict
    natural_point: dict
    predicted: float
    nature: str
    distance: float
    inside: bool

    def to_dict(self) -> dict:
        """Plain dict."""
        return {k: _plain(v) for k, v in self.__dict__.items()}

    def to_frame(self) -> pd.DataFrame:
        """Rows coded/natural, one column per factor."""
        return pd.DataFrame([self.coded_point, self.natural_point], index=["coded", "natural"])


@dataclass(frozen=True, eq=False)
class Canonical:
    """Canonical analysis of the second-order part x'Bx (coded units).

    Attributes
    ----------
    eigenvalues : (k,) float
        Eigenvalues of B in decreasing order.
    eigenvectors : (k, k) float
        Column j is the eigenvector of eigenvalue j; rows follow the factor order.
    factor_names : tuple of str
        Row labels of `eigenvectors`.
    nature : {"maximum", "minimum", "saddle", "ridge"}
        "ridge" when an eigenvalue is below `threshold` in magnitude.
    threshold : float
        Magnitude below which eigenvalues count as zero.
    stationary_coded : (k,) float
        Stationary point using only eigenvalues above the threshold (as R's rsm does), coded.
    stationary_natural : (k,) float
        The same point in natural units.
    predicted : float
        Predicted response at that point.
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    factor_names: tuple
    nature: str
    threshold: float
    stationary_coded: np.ndarray
    stationary_natural: np.ndarray
    predicted: float

    def to_dict(self) -> dict:
        """Plain dict."""
        return {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__}

    def to_frame(self) -> pd.DataFrame:
        """Eigenvectors as columns, with the eigenvalues as the first row."""
        frame = pd.DataFrame(
            self.eigenvectors,
            index=list(self.factor_names),
            columns=[f"w{j + 1}" for j in range(len(self.eigenvalues))],
        )
        return pd.concat(
            [pd.DataFrame([self.eigenvalues], index=["eigenvalue"], columns=frame.columns), frame]
        )


@dataclass(frozen=True, eq=False)
class SteepestPath:
    """Path of steepest ascent (first order) or ridge path (second order).

    Attributes
    ----------
    frame : pandas.DataFrame
        Columns ``distance`` (coded radius), ``<factor>_coded`` per factor, ``<factor>`` in
        natural units, and ``predicted``.
    method : {"steepest", "ridge"}
        Linear path or ridge analysis (Hoerl/Draper) for second-order models.
    """

    frame: pd.DataFrame
    method: str

    def to_dict(self) -> dict:
        """Plain dict (columns to lists)."""
        return {"method": self.method, "frame": self.frame.to_dict(orient="list")}

    def to_frame(self) -> pd.DataFrame:
        """The path table."""
        return self.frame.copy()


@dataclass(frozen=True)
class Solution:
    """Factor setting that gives a target response with the other factors fixed.

    Attributes
    ----------
    factor : str
        The factor solved for.
    value : float
        The root closest to the factor's range centre (natural units).
    roots : tuple of float
        All roots inside the range, ascending.
    target, predicted : float
        Wanted and achieved response.
    fixed : dict of str to float
        Settings of the other factors.
    """

    factor: str
    value: float
    roots: tuple
    target: float
    predicted: float
    fixed: dict

    def to_dict(self) -> dict:
        """Plain dict."""
        return {k: _plain(v) for k, v in self.__dict__.items()}

    def to_frame(self) -> pd.DataFrame:
        """One row per root."""
        return pd.DataFrame({self.factor: list(self.roots)}).assign(target=self.target)

"""Measurements of a conveyor run: signed mass through a section, and steady-window reduction.

`SectionCounter` counts, between two samples of the particle positions, the signed number of
times each particle's straight path crossed the plane ``x = x_c`` (with the period along x in
periodic mode, where the minimum-image displacement is used), and adds its mass, per tracer tag.
The net mass is exact as long as no particle moves half a period between samples. Particles
that disappear between samples (deleted at an outlet downstream of the section) count as having
crossed if they were still upstream.

`reduce_window` applies the steady-state criterion of :mod:`screwdoe.solver._steady_state` to
per-revolution batch values of several signals at once: the MSER truncation point of each
steering signal (mass flow, torque, and in full mode the hold-up), the largest of them starts
the common steady window, and every response is averaged over that same window with its
batch-means standard error, so ratios (specific energy) can use the batch covariance. In full
mode the window must also balance: the hold-up may not change by more than a small fraction of
the mass conveyed per revolution (`screwdoe.solver._steady_state.accumulating`).

`bed_kinematics` reduces one sample of the bed to the two numbers that explain a volumetric
efficiency below the fill: how fast the bed advances against the flight's own axial speed, and
how much of the screw's rotation it follows.

`compare_power_with_standard` puts the standard's (DIN 15262) drive power at the simulated mass
flow beside the simulated power, with their ratio and the plausibility band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from screwdoe.solver._steady_state import (
    MIN_STEADY_BATCHES,
    accumulating,
    mser_truncation,
    trend_drifting,
)


class SectionCounter:
    """Signed mass through the plane x = x_c, per tag, from successive position samples.

    Parameters
    ----------
    x_c : float
        Section position, m.
    n_tags : int
        Number of tracer tags (tag indices 0..n_tags-1).
    period : float, optional
        Period along x, m (periodic mode).
    """

    def __init__(self, x_c: float, n_tags: int, period: float | None = None):
        self.x_c = float(x_c)
        self.period = period
        self.mass = np.zeros(n_tags)
        self.count = np.zeros(n_tags, dtype=np.int64)
        self._ids = np.zeros(0, dtype=np.int64)
        self._x = np.zeros(0)
        self._m = np.zeros(0)
        self._tag = np.zeros(0, dtype=np.int64)

    def _side(self, x):
        if self.period is None:
            return (x >= self.x_c).astype(np.int64)
        return np.floor((x - self.x_c) / self.period).astype(np.int64)

    def update(self, ids, x, masses, tags) -> None:
        """Take a new sample: ids (n,) increasing, x (n,) m, masses (n,) kg, tags (n,) int."""
        ids = np.asarray(ids, dtype=np.int64)
        x = np.asarray(x, dtype=float)
        if self._ids.size:
            pos = np.searchsorted(ids, self._ids)
            pos_c = np.minimum(pos, max(ids.size - 1, 0))
            kept = (pos < ids.size) & (ids[pos_c] == self._ids) if ids.size else pos < 0
            old_x = self._x[kept]
            new_x = x[pos_c[kept]]
            if self.period is None:
                crossings = self._side(new_x) - self._side(old_x)
            else:
                dx = new_x - old_x
                dx -= self.period * np.round(dx / self.period)
                crossings = self._side(old_x + dx) - self._side(old_x)
            np.add.at(self.mass, self._tag[kept], crossings * self._m[kept])
            np.add.at(self.count, self._tag[kept], crossings)
            gone = ~kept
            if gone.any() and self.period is None:
                upstream = gone & (self._x < self.x_c)
                np.add.at(self.mass, self._tag[upstream], self._m[upstream])
                np.add.at(self.count, self._tag[upstream], 1)
        self._ids = ids.copy()
        self._x = x.copy()
        self._m = np.asarray(masses, dtype=float).copy()
        self._tag = np.asarray(tags, dtype=np.int64).copy()

    @property
    def total_mass(self) -> float:
        """Net signed mass through the section since the start, kg."""
        return float(self.mass.sum())


@dataclass(frozen=True)
class WindowStats:
    """Steady window of per-revolution batch values.

    Attributes
    ----------
    start : int
        Index of the first revolution in the window.
    n_batches : int
    steady : bool
        False when a steering signal still drifts (a significant trend), the hold-up still
        accumulates against the mass conveyed, or fewer than `MIN_STEADY_BATCHES` revolutions
        remain.
    means, stderrs : dict
        Signal -> window mean and batch-means standard error (NaN with one batch).
    """

    start: int
    n_batches: int
    steady: bool
    means: dict
    stderrs: dict

    def ratio(self, numerator: str, denominator: str, batches: dict) -> tuple[float, float]:
        """Ratio of two window means and its delta-method standard error (batch covariance)."""
        a = np.asarray(batches[numerator][self.start :], dtype=float)
        b = np.asarray(batches[denominator][self.start :], dtype=float)
        ma, mb = a.mean(), b.mean()
        if mb == 0.0:
            return float("nan"), float("nan")
        r = ma / mb
        if len(a) < 2:
            return float(r), float("nan")
        cov = np.cov(a, b, ddof=1)
        var = (cov[0, 0] - 2.0 * r * cov[0, 1] + r * r * cov[1, 1]) / (mb * mb * len(a))
        return float(r), float(np.sqrt(max(var, 0.0)))


def bed_kinematics(positions, velocities, masses, omega: float, pitch: float):
    """Axial speed ratio and co-rotation of the particles about the screw axis (the x axis).

    Parameters
    ----------
    positions, velocities : (n, 3) float
        m, m/s; the axis is the line y = z = 0.
    masses : (n,) float
        kg.
    omega : float
        Screw angular velocity about +x, rad/s (signed, non-zero).
    pitch : float
        Screw pitch, m.

    Returns
    -------
    axial_speed_ratio : float
        Mass-mean axial velocity / the flight's axial speed ``|omega| pitch / 2 pi`` (1: the
        bed advances as a nut on the screw would; signed, + in the conveying direction x).
    corotation : float
        Angular momentum about the axis / its moment of inertia (point masses), over ``omega``
        (0: the bed does not turn; 1: it turns with the screw as a rigid body).
        Both are NaN without particles.
    """
    m = np.asarray(masses, dtype=float)
    total = m.sum()
    if not total > 0.0:
        return float("nan"), float("nan")
    p = np.asarray(positions, dtype=float)
    v = np.asarray(velocities, dtype=float)
    y, z = p[:, 1], p[:, 2]
    flight_speed = abs(omega) * pitch / (2.0 * np.pi)
    axial = float(m @ v[:, 0]) / total / flight_speed
    inertia = float(m @ (y * y + z * z))
    spin = float(m @ (y * v[:, 2] - z * v[:, 1])) / inertia if inertia > 0.0 else float("nan")
    return axial, spin / omega


def drifting(values) -> tuple[int, bool]:
    """(MSER truncation point, drifting) of one batch series (see screwdoe.solver._steady_state)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n == 0:
        return 0, True
    d = mser_truncation(values)
    return d, trend_drifting(values[d:])


def reduce_window(
    batches: dict, steering: tuple[str, ...], balance: tuple[str, str, float] | None = None
) -> WindowStats:
    """Common steady window of per-revolution batches and every signal's mean and stderr.

    Parameters
    ----------
    batches : dict
        Signal -> (n,) per-revolution values (all the same length).
    steering : tuple of str
        Signals whose drift decides the window.
    balance : (str, str, float), optional
        (hold-up signal in kg, mass-flow signal in kg/s, batch length in s): the window is not
        steady while the hold-up accumulates against the mass conveyed.
    """
    n = len(next(iter(batches.values())))
    start, steady = 0, True
    for name in steering:
        d, drift = drifting(batches[name])
        start = max(start, d)
        steady &= not drift
    window = n - start
    steady &= window >= MIN_STEADY_BATCHES
    if balance is not None:
        holdup, flow, period = balance
        conveyed = np.asarray(batches[flow], dtype=float)[start:] * period
        steady &= not accumulating(np.asarray(batches[holdup], dtype=float)[start:], conveyed)
    means, errs = {}, {}
    for name, values in batches.items():
        w = np.asarray(values, dtype=float)[start:]
        means[name] = float(w.mean()) if w.size else float("nan")
        errs[name] = float(w.std(ddof=1) / np.sqrt(w.size)) if w.size > 1 else float("nan")
    return WindowStats(start, window, bool(steady), means, errs)


@dataclass(frozen=True)
class PowerComparison:
    """A simulated drive power beside the DIN 15262 estimate at the same mass flow.

    Attributes
    ----------
    standard : screwdoe.geometry.StandardPower or None
        The standard's terms at the simulated mass flow (None when the mass flow is not > 0:
        the standard sizes a conveyor that conveys).
    material_stderr : float
        Standard error of the standard's material terms P_H + P_St from the mass flow's, W.
    ratio : float
        Simulated power / (P_H + P_St) (NaN without a standard estimate).
    band : (float, float)
        The accepted ratio, ``screwdoe.geometry.POWER_PLAUSIBILITY_BAND``.
    """

    standard: object
    material_stderr: float
    ratio: float
    band: tuple[float, float]

    @property
    def outside(self) -> bool:
        """Whether the ratio lies outside the band (False without a standard estimate)."""
        if self.standard is None or not np.isfinite(self.ratio):
            return False
        low, high = self.band
        return not low <= self.ratio <= high

    def message(self, power: float) -> str:
        """The plausibility warning for a simulated ``power`` (W) outside the band."""
        s = self.standard
        return (
            f"DEM power {power:.3g} W is {self.ratio:.2g} times the DIN 15262 estimate of the "
            f"material's power P_H + P_St = {s.material:.3g} W (progress resistance "
            f"{s.progress_resistance:g}, {s.mass_flow:.3g} kg/s over {s.length:.3g} m), outside "
            f"the plausibility band [{self.band[0]:g}, {self.band[1]:g}] "
            "(geometry.POWER_PLAUSIBILITY_BAND): check the set-up and the material's class; a "
            "plausibility flag, not a tuning target"
        )


def compare_power_with_standard(
    power: float,
    mass_flow: float,
    mass_flow_stderr: float,
    *,
    length: float,
    screw_diameter: float,
    inclination: float,
    progress_resistance: float,
) -> PowerComparison:
    """The DIN 15262 drive power at a simulated mass flow, and the simulated power's ratio to it.

    The ratio is taken to the material terms P_H + P_St only: a DEM of the bulk has no bearings
    or seals, the standard's no-load term P_N.

    Parameters
    ----------
    power : float
        Simulated drive power, W.
    mass_flow, mass_flow_stderr : float
        Simulated mass flow and its standard error, kg/s.
    length : float
        Conveyor length the simulated power stands for, m.
    screw_diameter : float
        m.
    inclination : float
        Upward inclination, rad.
    progress_resistance : float
        The material's lambda (``BulkMaterial.progress_resistance``).

    Returns
    -------
    PowerComparison
    """
    from screwdoe.geometry import POWER_PLAUSIBILITY_BAND, din15262_power

    band = tuple(POWER_PLAUSIBILITY_BAND)
    if not (np.isfinite(mass_flow) and mass_flow > 0.0):
        return PowerComparison(None, float("nan"), float("nan"), band)
    standard = din15262_power(
        mass_flow=float(mass_flow),
        length=length,
        screw_diameter=screw_diameter,
        progress_resistance=progress_resistance,
        inclination=inclination,
    )
    # P_H + P_St is proportional to the mass flow
    stderr = standard.material / standard.mass_flow * float(mass_flow_stderr)
    ratio = float(power) / standard.material if standard.material > 0.0 else float("nan")
    return PowerComparison(standard, stderr, ratio, band)

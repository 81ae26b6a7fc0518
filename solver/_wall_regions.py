"""Screw wall loads resolved by pitch and by surface class: where the drive torque and the wear go.

Every triangle of the screw mesh gets a surface class from its geometry region tag and a pitch
number from its centroid's axial position (pitch k holds ``k p <= x < (k + 1) p``). The surface
classes:

* ``pushing_face``: the flight face whose outward normal points along the conveying direction
  (+x here; the conveyor turns the screw so that it conveys towards +x), which pushes the bulk;
* ``trailing_face``: the other flight face, against which the bulk of the pitch ahead rests;
* ``rim``: the flight tip facing the housing across the clearance;
* ``root``: the flight's inner edge at the shaft;
* ``shaft``; ``end``: the flight's end caps (full mode).

Per revolution, the engine's per-triangle moment on the wall (contact-point force moments and
rolling moments about the screw axis, accumulated at every step) gives each triangle's drive
torque, so the cells add up to the screw's torque exactly; the shear work rates are summed into
the same pitch x surface cells (for the shear intensity of each cell).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

#: Surface classes, in table order.
SURFACES = ("pushing_face", "trailing_face", "rim", "root", "shaft", "end")

#: Geometry region tag -> surface class.
SURFACE_OF_REGION = {
    "face_plus_x": "pushing_face",
    "face_minus_x": "trailing_face",
    "rim": "rim",
    "root": "root",
    "shaft": "shaft",
    "end": "end",
}


@dataclass(frozen=True)
class ScrewRegions:
    """Pitch and surface class of every screw triangle.

    Attributes
    ----------
    surface : (nt,) int
        Index into ``SURFACES``.
    pitch : (nt,) int
        Pitch number, 0 at the feed end (x = 0).
    areas : (nt,) float
        m2.
    n_pitches : int
    """

    surface: np.ndarray
    pitch: np.ndarray
    areas: np.ndarray
    n_pitches: int

    @classmethod
    def from_mesh(cls, mesh, pitch: float, length: float) -> ScrewRegions:
        """Classify ``mesh`` (a trimesh with ``face_attributes["region"]``) over ``length``."""
        from screwdoe.geometry import REGIONS

        code_to_surface = {
            REGIONS[name]: SURFACES.index(s) for name, s in SURFACE_OF_REGION.items()
        }
        codes = np.asarray(mesh.face_attributes["region"]).astype(int)
        unknown = sorted(set(codes.tolist()) - set(code_to_surface))
        if unknown:
            raise ValueError(f"screw mesh regions must be screw surfaces, got codes {unknown}")
        centroids = np.asarray(mesh.triangles_center, dtype=float)
        n_pitches = max(1, int(math.ceil(length / pitch - 1e-9)))
        pitch_index = np.clip(np.floor(centroids[:, 0] / pitch).astype(int), 0, n_pitches - 1)
        return cls(
            surface=np.array([code_to_surface[c] for c in codes], dtype=int),
            pitch=pitch_index,
            areas=np.asarray(mesh.area_faces, dtype=float),
            n_pitches=n_pitches,
        )

    def revolution_loads(
        self, mean_moment_x, shear_work, period: float, omega: float
    ) -> np.ndarray:
        """One window's loads per cell: (n_pitches, n_surfaces, 2) of drive torque (N m) and
        shear work rate (W).

        Parameters
        ----------
        mean_moment_x : (nt,) float
            Mean axial moment on each triangle (on the wall, about the screw axis through the
            origin) over the window, N m.
        shear_work : (nt,) float
            Shear work over the window, J.
        period : float
            Length of the window, s.
        omega : float
            Screw angular velocity about +x, rad/s (its sign sets the drive torque's).
        """
        drive = -np.asarray(mean_moment_x, dtype=float) * math.copysign(1.0, omega)
        cell = self.pitch * len(SURFACES) + self.surface
        size = self.n_pitches * len(SURFACES)
        torque = np.bincount(cell, weights=drive, minlength=size)
        shear = np.bincount(cell, weights=np.asarray(shear_work, dtype=float) / period,
                            minlength=size)  # fmt: skip
        return np.stack([torque, shear], axis=-1).reshape(self.n_pitches, len(SURFACES), 2)

    def cell_areas(self) -> np.ndarray:
        """(n_pitches, n_surfaces) area of each cell, m2."""
        cell = self.pitch * len(SURFACES) + self.surface
        size = self.n_pitches * len(SURFACES)
        return np.bincount(cell, weights=self.areas, minlength=size).reshape(
            self.n_pitches, len(SURFACES)
        )


def developed_length_factor(pitch_torques, simulated_pitches: int, full_pitches: float) -> float:
    """Factor from a truncated run's torque to the whole conveyor's: the simulated pitches as
    simulated, and the ``full_pitches - simulated_pitches`` pitches beyond them at the torque of
    the first conveying pitch (pitch 1, the one after the inlet pitch).

    A steady whole screw under a hopper carries its inlet pitch's load, then a level (developed)
    torque, then a falling one over the last three pitches or so, where the bed runs out at the
    outlet (seed 004's centre point at quick, docs/validation.md, "Session 13"). A truncated run
    has the same inlet pitch and the same outlet region, so the length it lacks is developed
    length; of its pitches the first conveying one is the farthest from the outlet region.
    Where even that one is in the outlet region (4 pitches at seed 004's centre point) the
    estimate is low; where the inlet's stress still decays there it is high (`developing_ratio`
    measures how far pitch 1 is from level).

    Parameters
    ----------
    pitch_torques : (n,) float
        Torque of each simulated pitch, N m (n = ``simulated_pitches`` >= 3).
    simulated_pitches : int
    full_pitches : float
        The whole conveyor's length over its pitch (>= simulated_pitches).

    Returns
    -------
    float
        Whole-length torque / simulated torque (1 when nothing is truncated; the plain length
        ratio when the simulated torque is zero).
    """
    t = np.asarray(pitch_torques, dtype=float)
    if simulated_pitches < 3 or t.shape != (simulated_pitches,):
        raise ValueError(
            f"pitch_torques must hold >= 3 pitches (inlet, conveying, last), got {t.shape}"
        )
    if full_pitches <= simulated_pitches + 1e-9:
        return 1.0
    total = float(t.sum())
    if total == 0.0:
        return full_pitches / simulated_pitches
    return (total + float(t[1]) * (full_pitches - simulated_pitches)) / total


def developed_conveying_intensity(pitch_work, pitch_area, simulated_pitches: int,
                                  full_pitches: float) -> float:  # fmt: skip
    """Shear intensity (W/m2) of the whole conveyor's conveying flight from a truncated run, by
    the rule of `developed_length_factor`: the conveying pitches 1 .. n - 2 as simulated, and
    the ``full_pitches - simulated_pitches`` pitches beyond them like the first conveying pitch
    (its shear work rate and its area), over the area of all of them. The inlet pitch 0 and the
    outlet pitch n - 1 are not conveying flight (seed 004's region).

    Parameters
    ----------
    pitch_work : (n,) float
        Shear work rate on each simulated pitch's flight, W.
    pitch_area : (n,) float
        That flight's area, m2.
    simulated_pitches : int
        n >= 3.
    full_pitches : float
        The whole conveyor's length over its pitch (>= n).
    """
    w = np.asarray(pitch_work, dtype=float)
    a = np.asarray(pitch_area, dtype=float)
    if simulated_pitches < 3 or w.shape != (simulated_pitches,) or a.shape != w.shape:
        raise ValueError(
            f"pitch_work and pitch_area must hold >= 3 pitches (inlet, conveying, last), got "
            f"{w.shape} and {a.shape}"
        )
    beyond = max(0.0, full_pitches - simulated_pitches)
    work = float(w[1:-1].sum()) + beyond * float(w[1])
    area = float(a[1:-1].sum()) + beyond * float(a[1])
    return work / area


def developing_ratio(pitch_torques) -> float:
    """Torque of the first two conveying pitches, the first over the second (pitches 1 and 2 of
    n >= 4 simulated pitches; nan with fewer or a second torque <= 0): 1 where pitch 1 carries
    the developed torque the pitches beyond it are taken at, above 1 where the outlet region
    already reaches pitch 2 or the inlet's stress still decays in pitch 1 (no level stretch in
    the simulated pitches)."""
    t = np.asarray(pitch_torques, dtype=float)
    if t.ndim != 1 or t.size < 4 or not t[2] > 0.0:
        return float("nan")
    return float(t[1] / t[2])


def region_table(regions: ScrewRegions, means: np.ndarray, stderrs: np.ndarray,
                 omega: float) -> pd.DataFrame:  # fmt: skip
    """The steady window's loads, one row per pitch x surface cell with triangles.

    Columns: pitch, surface, area (m2), torque and torque_stderr (N m), power and power_stderr
    (W, torque x |omega|), shear_power (W), shear_intensity and shear_intensity_stderr (W/m2),
    torque_share (of the whole screw's torque).
    """
    areas = regions.cell_areas()
    total = float(means[..., 0].sum())
    rows = []
    for k in range(regions.n_pitches):
        for s, surface in enumerate(SURFACES):
            if areas[k, s] <= 0.0:
                continue
            torque, shear = means[k, s]
            torque_se, shear_se = stderrs[k, s]
            rows.append(
                {
                    "pitch": k,
                    "surface": surface,
                    "area": float(areas[k, s]),
                    "torque": float(torque),
                    "torque_stderr": float(torque_se),
                    "power": float(torque * abs(omega)),
                    "power_stderr": float(torque_se * abs(omega)),
                    "shear_power": float(shear),
                    "shear_intensity": float(shear / areas[k, s]),
                    "shear_intensity_stderr": float(shear_se / areas[k, s]),
                    "torque_share": float(torque / total) if total else math.nan,
                }
            )
    return pd.DataFrame.from_records(rows)

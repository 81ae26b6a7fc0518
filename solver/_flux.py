"""Flux planes of a :class:`solver.Simulation`: signed mass crossing planes along exact paths.

Flux planes count signed crossings of unwrapped particle paths: the engine wraps positions only
at neighbour-list rebuilds, and :meth:`FluxPlanes.wrap` does it here, keeping each particle's
periodic image count. The crossing number of a particle is floor(d / s) (d the signed distance
of the unwrapped centre to the plane, s the spacing of the plane's periodic images along its
normal; without periodic images, the side 0/1). The signed mass since the last reset is then
exact for any back-and-forth path, and a periodic wrap is never a crossing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ._neighbors import wrap_positions


@dataclass(frozen=True)
class FluxPlane:
    """Handle of a flux plane: index, point (m), unit normal and image spacing (m, 0: none)."""

    index: int
    point: tuple
    normal: tuple
    spacing: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


class FluxPlanes:
    """The flux planes of one simulation and the per-particle data they count with.

    Per particle (engine order, kept in step with the host's arrays through :meth:`on_add`,
    :meth:`on_permute` and :meth:`on_delete`): the periodic image count (n, 3) int64 and the
    crossing number of each plane when it was added or last reset (n, nf) int64. Positions are
    the host's (n, 3) float arrays in m, ``period`` its (3,) periods in m (0: not periodic).
    """

    def __init__(self):
        self.planes: list[FluxPlane] = []
        self.images = np.zeros((0, 3), np.int64)
        self.base = np.zeros((0, 0), np.int64)
        self.banked: list[float] = []

    def add(self, point, normal, positions, period) -> FluxPlane:
        """A new plane through ``point`` (m) along the unit ``normal``; its count starts at 0.

        Raises
        ------
        ValueError
            A normal with components along two periodic axes (the plane's images would be
            dense).
        """
        n = np.asarray(normal, float)
        periodic_axes = [a for a in range(3) if period[a] > 0 and abs(n[a]) > 1e-12]
        if len(periodic_axes) > 1:
            raise ValueError(
                "normal must have a component along at most one periodic axis, got "
                f"{tuple(normal)!r} with periodic axes {[('xyz')[a] for a in periodic_axes]}"
            )
        spacing = (
            float(period[periodic_axes[0]] * abs(n[periodic_axes[0]])) if periodic_axes else 0.0
        )
        flux = FluxPlane(len(self.planes), tuple(point), tuple(n), spacing)
        self.planes.append(flux)
        self.banked.append(0.0)
        nf = len(self.planes)
        count = positions.shape[0]
        base = np.zeros((count, nf), np.int64)
        base[:, : nf - 1] = self.base.reshape(count, nf - 1)
        self.base = base
        self.base[:, nf - 1] = self.crossings(nf - 1, slice(None), positions, period)
        return flux

    def crossings(self, f, sel, positions, period):
        """Crossing numbers of plane f for the particles ``sel`` (index or mask), int64."""
        plane = self.planes[f]
        u = positions[sel] + self.images[sel] * period
        d = (u - np.asarray(plane.point)) @ np.asarray(plane.normal)
        if plane.spacing > 0:
            return np.floor(d / plane.spacing).astype(np.int64)
        return (d >= 0).astype(np.int64)

    def index(self, flux) -> int:
        """The plane's index; ValueError for a plane of another simulation."""
        idx = flux.index if isinstance(flux, FluxPlane) else int(flux)
        if not 0 <= idx < len(self.planes):
            raise ValueError(f"flux must be one of this simulation's flux planes, got {flux!r}")
        return idx

    def mass(self, f, positions, period, masses) -> float:
        """Signed mass (kg) through plane f since it was added or last reset."""
        cross = self.crossings(f, slice(None), positions, period) - self.base[:, f]
        return float(np.sum(masses * cross) + self.banked[f])

    def reset(self, f, positions, period) -> None:
        """Restart the count of plane f at zero."""
        self.base[:, f] = self.crossings(f, slice(None), positions, period)
        self.banked[f] = 0.0

    def wrap(self, positions, box_lo, period) -> None:
        """Wrap ``positions`` into the periodic box in place, counting the images crossed."""
        before = positions.copy()
        wrap_positions(positions, box_lo, period)
        for a in range(3):
            if period[a] > 0:
                self.images[:, a] += np.rint((before[:, a] - positions[:, a]) / period[a]).astype(
                    np.int64
                )

    def on_add(self, k, positions, period) -> None:
        """The last k of ``positions`` are new: no images, crossing baselines where they are."""
        self.images = np.concatenate([self.images, np.zeros((k, 3), np.int64)])
        nf = len(self.planes)
        n = positions.shape[0]
        base = np.zeros((k, nf), np.int64)
        if k and nf:
            sl = slice(n - k, n)
            for f in range(nf):
                base[:, f] = self.crossings(f, sl, positions, period)
        self.base = np.concatenate([self.base.reshape(n - k, nf), base])

    def on_permute(self, perm) -> None:
        """Reorder (or subset) the per-particle data: new index k is old index perm[k]."""
        self.images = np.ascontiguousarray(self.images[perm])
        self.base = np.ascontiguousarray(self.base[perm])

    def on_delete(self, gone, positions, period, masses) -> None:
        """Bank the crossings of the particles about to be deleted (mask, engine order)."""
        for f in range(len(self.planes)):
            if gone.any():
                idx = np.flatnonzero(gone)
                cross = self.crossings(f, idx, positions, period) - self.base[idx, f]
                self.banked[f] += float(np.sum(masses[idx] * cross))

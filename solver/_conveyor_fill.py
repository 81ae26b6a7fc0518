"""Free space of a screw conveyor and overlap-free particle placement in it.

Particles are placed on a jittered face-centred cubic lattice (nearest sites
``2 r LATTICE_SPACING`` apart, a loose pour) inside the free space between shaft, flight and
housing, lowest sites first along gravity, so a bed is built from the bottom up, or a random
choice of the free sites (the cloud of a pour, solver._periodic_fill). A site is free when its
sphere clears the shaft, the housing and the flight at the screw's current rotation angle, and
every particle already there.

The flight test is analytic. The flight's centre helicoid in the screw's body frame is
``x = k phi (mod pitch)``, ``k = pitch / (2 pi)``, with ``phi`` measured from +y towards +z
(geometry._mesh); a world point at angle ``phi_w`` has body angle ``phi_w - angle`` when the
screw has turned by ``angle`` about +x. The flight occupies axial distances below half the
flight thickness t from that helicoid; the normal distance of a point at axial distance ``d``
from the flight face is ``(d - t/2) / sqrt(1 + (k / rho)**2)``, evaluated at the smallest
radius the sphere spans (the conservative side).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

#: Order in which :func:`place` takes the free sites.
PlacementOrder = Literal["lowest", "random"]

#: Relative gap between a new sphere and any wall or existing particle: 5 % keeps every new
#: contact open (the engine refuses initial overlaps above 5 % of the radius).
PLACEMENT_GAP = 0.05

#: Lattice spacing / particle diameter. 1.15 packs the lattice at 0.74 / 1.15**3 = 0.49 solid
#: fraction, a loose pour that settles under gravity. A dense lattice (1.05: 0.64, denser than
#: any settled random bed) is a crystal the flight cannot shear: a periodic seed 004 section at
#: fill 0.8 and 4 diameters across jammed at the 20 % overlap limit within 0.023 s.
LATTICE_SPACING = 1.15


def flight_distance(points, conveyor, angle: float, radius=0.0) -> np.ndarray:
    """Conservative normal distance from points to the flight surface (negative inside), m.

    Parameters
    ----------
    points : (k, 3) float
        World points, m.
    conveyor : screwdoe.geometry.ScrewConveyor
    angle : float
        Rotation of the screw about +x since t = 0, rad.
    radius : float or (k,) float
        Sphere radii, m: the helix slope factor is taken at ``rho - radius``.

    Returns
    -------
    (k,) float
        m; ``inf`` where the point lies outside the flight's radial span (rho > R + radius).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    radius = np.broadcast_to(np.asarray(radius, dtype=float), (p.shape[0],))
    k = conveyor.pitch / (2.0 * math.pi)
    rho = np.hypot(p[:, 1], p[:, 2])
    phi_body = np.arctan2(p[:, 2], p[:, 1]) - angle
    d = np.mod(p[:, 0] - k * phi_body, conveyor.pitch)
    d = np.minimum(d, conveyor.pitch - d)
    rho_min = np.maximum(rho - radius, conveyor.shaft_radius)
    dist = (d - 0.5 * conveyor.flight_thickness) / np.sqrt(1.0 + (k / rho_min) ** 2)
    return np.where(rho > conveyor.screw_radius + radius, np.inf, dist)


def clear_of_walls(points, radii, conveyor, angle: float, x_range=None) -> np.ndarray:
    """(k,) bool: spheres that clear shaft, housing, flight (and the x_range ends) by the gap.

    The clearance also covers the meshes' largest deviation from the true surfaces
    (``conveyor.mesh_resolution.max_deviation``: chords of the housing, flat flight facets).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (p.shape[0],)) * (1.0 + PLACEMENT_GAP)
    r = r + conveyor.mesh_resolution.max_deviation
    ok = inside_free_space(p, r, conveyor, angle)
    if x_range is not None:
        ok &= (p[:, 0] >= x_range[0] + r) & (p[:, 0] <= x_range[1] - r)
    return ok


def inside_free_space(points, radii, conveyor, angle: float) -> np.ndarray:
    """(k,) bool: spheres of ``radii`` (m; 0 for points) inside the free space between shaft,
    housing and flight at the screw's rotation ``angle`` (rad), touching allowed; the true
    surfaces (no gap, no mesh deviation)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (p.shape[0],))
    y, z = p[:, 1], p[:, 2]
    rho = np.hypot(y, z)
    ok = rho >= conveyor.shaft_radius + r
    big_r = conveyor.housing_radius
    if conveyor.housing == "tube":
        ok &= rho <= big_r - r
    else:
        top = conveyor.side_height
        below = (z <= 0.0) & (rho <= big_r - r)
        above = (z > 0.0) & (np.abs(y) <= big_r - r) & (z <= top - r)
        ok &= below | above
    return ok & (flight_distance(p, conveyor, angle, r) >= r)


def lattice_sites(lo, hi, spacing: float, rng, *, period_x: float | None = None) -> np.ndarray:
    """Face-centred cubic sites ``spacing`` apart (nearest neighbours) covering a box, jittered.

    The lattice gets a random offset, and each site a random displacement of at most
    ``(spacing - 2 r (1 + PLACEMENT_GAP)) / (2 sqrt 3)`` per axis, ``r = spacing / (2
    LATTICE_SPACING)``, so spheres of radius r on neighbouring sites stay ``2 r PLACEMENT_GAP``
    apart or more.
    With ``period_x`` the x spacing is stretched to fit a whole number of cells in the period.

    Returns
    -------
    (k, 3) float
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    a = math.sqrt(2.0) * spacing  # cubic cell of the fcc lattice
    cells = np.maximum(1, np.ceil((hi - lo) / a).astype(int) + 1)
    ax = np.full(3, a)
    offset = rng.uniform(0.0, a, size=3)
    if period_x is not None:
        n = max(1, int(math.floor(period_x / a)))
        ax[0] = period_x / n
        cells[0] = n
        offset[0] = rng.uniform(0.0, ax[0])
    basis = np.array([[0.0, 0.0, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [0.5, 0.5, 0.0]])
    ii, jj, kk = np.meshgrid(*(np.arange(-1, c) for c in cells), indexing="ij")
    corners = np.stack([ii.ravel(), jj.ravel(), kk.ravel()], axis=1).astype(float)
    sites = (corners[:, None, :] + basis[None, :, :]).reshape(-1, 3) * ax + lo + offset - ax
    if period_x is not None:
        sites[:, 0] = np.mod(sites[:, 0] - lo[0], period_x) + lo[0]
        # the stretched lattice repeats exactly; drop duplicates created by the wrap
        sites = np.unique(np.round(sites, 12), axis=0)
    inside = np.all((sites >= lo) & (sites <= hi), axis=1)
    sites = sites[inside]
    radius = spacing / (2.0 * LATTICE_SPACING)
    jitter = 0.5 * (spacing - 2.0 * radius * (1.0 + PLACEMENT_GAP)) / math.sqrt(3.0)
    return sites + rng.uniform(-jitter, jitter, size=sites.shape)


def clear_of_particles(points, radii, existing_positions, existing_radii, period_x=None):
    """(k,) bool: new spheres that clear every existing sphere by the gap (x periodic if given)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (p.shape[0],))
    e = np.asarray(existing_positions, dtype=float).reshape(-1, 3)
    er = np.asarray(existing_radii, dtype=float).reshape(-1)
    if e.shape[0] == 0 or p.shape[0] == 0:
        return np.ones(p.shape[0], dtype=bool)
    reach = (r.max() + er.max()) * (1.0 + PLACEMENT_GAP)
    if period_x is not None:
        lo = e[:, 0] < reach
        hi = e[:, 0] > period_x - reach
        e = np.vstack([e, e[lo] + [period_x, 0, 0], e[hi] - [period_x, 0, 0]])
        er = np.concatenate([er, er[lo], er[hi]])
    tree = cKDTree(e)
    k = min(64, e.shape[0])
    dist, idx = tree.query(p, k=k, distance_upper_bound=reach)
    dist = dist.reshape(p.shape[0], -1)
    idx = idx.reshape(p.shape[0], -1)
    found = np.isfinite(dist)
    rj = np.where(found, er[np.minimum(idx, e.shape[0] - 1)], 0.0)
    need = (r[:, None] + rj) * (1.0 + PLACEMENT_GAP)
    return np.all(~found | (dist >= need), axis=1)


def place(
    conveyor,
    count: int,
    radii_by_phase,
    count_fractions,
    *,
    angle: float,
    gravity,
    rng,
    x_range,
    existing_positions=None,
    existing_radii=None,
    period_x=None,
    order: PlacementOrder = "lowest",
):
    """Up to ``count`` new overlap-free spheres in the free space, lowest first along gravity
    (or a random choice of the free sites).

    Parameters
    ----------
    conveyor : screwdoe.geometry.ScrewConveyor
    count : int
        Spheres wanted (fewer are returned when the free space is full).
    radii_by_phase : sequence of float
        Radius of each phase, m.
    count_fractions : sequence of float
        Fraction by number of each phase (sums to 1); each site draws its phase from them.
    angle : float
        Screw rotation angle, rad.
    gravity : (3,) float
        m/s2; sites are taken in order of increasing height against it.
    rng : numpy.random.Generator
    x_range : (float, float)
        Axial extent to fill, m (the period in periodic mode).
    existing_positions, existing_radii : arrays, optional
        Spheres already present.
    period_x : float, optional
        Period along x (periodic mode; x_range must then be (0, period)).
    order : {"lowest", "random"}
        ``"lowest"`` builds a bed from the bottom up; ``"random"`` takes ``count`` of the free
        sites at random wherever they are (a cloud spread over the free space, for a pour).

    Returns
    -------
    positions : (k, 3) float
    phases : (k,) int
        Index into ``radii_by_phase``.
    """
    big_r = conveyor.housing_radius
    top = big_r if conveyor.housing == "tube" else conveyor.side_height
    walls_x = None if period_x else x_range
    g = np.asarray(gravity, dtype=float)
    down = g / np.linalg.norm(g)
    return place_on_lattice(
        (x_range[0], -big_r, -big_r), (x_range[1], big_r, top), count, radii_by_phase,
        count_fractions, lambda sites, radii: clear_of_walls(sites, radii, conveyor, angle,
                                                               walls_x),
        rng=rng, existing_positions=existing_positions, existing_radii=existing_radii,
        period_x=period_x, height=None if order == "random" else (lambda sites: -(sites @ down)),
    )  # fmt: skip


def place_on_lattice(
    lo, hi, count: int, radii_by_phase, count_fractions, clear, *, rng,
    existing_positions=None, existing_radii=None, period_x=None, height=None,
):  # fmt: skip
    """Up to ``count`` overlap-free spheres on the jittered lattice over the box ``lo``-``hi``.

    ``clear(sites, radii) -> (k,) bool`` says which sites clear the walls; sites that also clear
    the existing spheres are taken lowest ``height(sites)`` first (ties at random), or at random
    when ``height`` is None. Returns (positions (k, 3), phases (k,) int into ``radii_by_phase``).
    """
    radii_by_phase = np.asarray(radii_by_phase, dtype=float)
    if count <= 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    spacing = 2.0 * float(radii_by_phase.max()) * LATTICE_SPACING
    sites = lattice_sites(np.asarray(lo, float), np.asarray(hi, float), spacing, rng,
                          period_x=period_x)  # fmt: skip
    phase = rng.choice(len(radii_by_phase), size=sites.shape[0], p=np.asarray(count_fractions))
    radii = radii_by_phase[phase]
    ok = clear(sites, radii)
    sites, phase, radii = sites[ok], phase[ok], radii[ok]
    if existing_positions is not None and len(existing_positions):
        ok = clear_of_particles(sites, radii, existing_positions, existing_radii, period_x)
        sites, phase = sites[ok], phase[ok]
    if height is None:
        chosen = rng.permutation(sites.shape[0])[:count]
    else:
        chosen = np.lexsort((rng.random(sites.shape[0]), np.round(height(sites), 9)))[:count]
    return sites[chosen], phase[chosen].astype(np.int64)


def band_tags(positions, conveyor, n_bands: int) -> np.ndarray:
    """(k,) int: band index of each position across the width (y) of the housing, 0..n-1."""
    big_r = conveyor.housing_radius
    y = np.asarray(positions, dtype=float).reshape(-1, 3)[:, 1]
    return np.clip(((y + big_r) / (2.0 * big_r) * n_bands).astype(np.int64), 0, n_bands - 1)

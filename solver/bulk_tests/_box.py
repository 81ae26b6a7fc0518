"""Walls for the box tests: open boxes and plates as triangle meshes, moved in straight lines.

The engine moves a mesh wall only by rotation about a fixed axis (``Simulation.add_mesh``,
``angular_velocity``, a number or ``f(t)``). A wall that must translate (the shear box's lower
half, its loading lid, the wall-friction coupon) is rotated here about an axis ``LEVER`` metres
away, so every point of it moves at ``omega x r``, the same velocity within ``extent / LEVER``;
over a test's travel ``s`` the wall tilts by ``s / LEVER`` rad. With ``LEVER`` = 1000 m and
travels of centimetres the tilt is below 1e-4 rad (a 60 mm plate's ends 3 um apart, under 0.2 %
of a millimetre sphere's radius) and the wall speed uniform to 1e-4: a translation for the
contacts. Positions relative to the axis are about 1e3 m, so their float64 rounding is 1e-13 m.
"""

from __future__ import annotations

import numpy as np

#: Distance of the rotation axis that stands for a translation, m (module docstring).
LEVER = 1000.0


def quads(corners) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (4k, 3), faces (2k, 3)) of k flat quadrilaterals, corners (k, 4, 3) in order."""
    c = np.asarray(corners, dtype=float).reshape(-1, 4, 3)
    k = c.shape[0]
    base = 4 * np.arange(k)[:, None]
    faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])
    return c.reshape(-1, 3), faces.astype(np.int64)


def rectangle(x, y, z) -> list:
    """Corners of the horizontal rectangle x = (lo, hi), y = (lo, hi) at height z."""
    return [[x[0], y[0], z], [x[1], y[0], z], [x[1], y[1], z], [x[0], y[1], z]]


def side_walls(half: float, z) -> list:
    """Corners of the four vertical walls of the square |x|, |y| <= half, z = (lo, hi)."""
    h = half
    return [
        [[-h, -h, z[0]], [h, -h, z[0]], [h, -h, z[1]], [-h, -h, z[1]]],
        [[h, -h, z[0]], [h, h, z[0]], [h, h, z[1]], [h, -h, z[1]]],
        [[h, h, z[0]], [-h, h, z[0]], [-h, h, z[1]], [h, h, z[1]]],
        [[-h, h, z[0]], [-h, -h, z[0]], [-h, -h, z[1]], [-h, h, z[1]]],
    ]


def flange(half: float, width: float, z: float) -> list:
    """Corners of the horizontal frame between the squares of half-sides half and half + width."""
    a, b = half, half + width
    return [
        rectangle((-b, b), (-b, -a), z),
        rectangle((-b, b), (a, b), z),
        rectangle((-b, -a), (-a, a), z),
        rectangle((a, b), (-a, a), z),
    ]


class Drive:
    """A prescribed speed (m/s) that the rotation of a wall about a distant axis realises.

    ``speed`` may be changed between (or, from a ``run`` callback, during) runs: the engine
    tabulates ``angular_velocity(t)`` at the start of each advance, so the new speed holds from
    the next advance on.
    """

    def __init__(self, speed: float = 0.0):
        self.speed = float(speed)

    def angular_velocity(self, t: float) -> float:
        """rad/s about the mesh's axis: -speed / LEVER (see :func:`translating_mesh`)."""
        return -self.speed / LEVER


def translating_mesh(sim, mesh, material, direction: str, drive: Drive, name: str,
                     at=(0.0, 0.0, 0.0)):  # fmt: skip
    """Add ``mesh`` as a wall that translates along +x or +z at ``drive.speed`` (m/s).

    The velocity is exact at the point ``at`` (m) and uniform to ``extent / LEVER`` around it.

    Both axes are along +y, at omega = -speed / LEVER: through (0, 0, LEVER) the points below it
    move along +x, through (-LEVER, 0, 0) the points beside it along +z.
    """
    if direction == "x":
        offset = (0.0, 0.0, LEVER)
    elif direction == "z":
        offset = (-LEVER, 0.0, 0.0)
    else:
        raise ValueError(f"direction must be 'x' or 'z', got {direction!r}")
    origin = np.add(at, offset)
    return sim.add_mesh(mesh, material, name=name, axis=(0.0, 1.0, 0.0), origin=origin,
                        angular_velocity=drive.angular_velocity)  # fmt: skip


def polygon(radius: float, segments: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y), each (segments + 1,), of the regular polygon about the z axis circumscribed about
    the circle of ``radius`` (m; each edge touches it at its middle), the first corner repeated."""
    a = 2.0 * np.pi * (np.arange(segments + 1) + 0.5) / segments
    corner = radius / np.cos(np.pi / segments)
    return corner * np.cos(a), corner * np.sin(a)


def tube(radius: float, z, segments: int) -> list:
    """Corners of the ``segments`` vertical faces of a tube about the z axis, z = (lo, hi) (m),
    its :func:`polygon` of ``radius``: no sphere inside the circle reaches outside the tube."""
    x, y = polygon(radius, segments)
    return [[[x[k], y[k], z[0]], [x[k + 1], y[k + 1], z[0]], [x[k + 1], y[k + 1], z[1]],
             [x[k], y[k], z[1]]] for k in range(segments)]  # fmt: skip


def annulus(inner: float, outer: float, z: float, segments: int) -> list:
    """Corners of the horizontal ring at height z between the :func:`polygon` of ``inner`` (the
    hole holds that circle) and that of ``outer`` (the edge a :func:`tube` of it meets), m."""
    xi, yi = polygon(inner, segments)
    xo, yo = polygon(outer, segments)
    return [[[xi[k], yi[k], z], [xo[k], yo[k], z], [xo[k + 1], yo[k + 1], z],
             [xi[k + 1], yi[k + 1], z]] for k in range(segments)]  # fmt: skip

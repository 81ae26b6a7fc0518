"""Mesh walls through the full engine, each against a reference: the analytic plane, a plane
through an edge or vertex, rigid-body kinematics (omega x r, r x F), the Coulomb sliding power
mu N v, exact crossing counts, the periodic seam, and meshio."""

from __future__ import annotations

import math

import meshio
import numba
import numpy as np
import pytest
import trimesh
from scipy.spatial import Delaunay
from turning_plate import SPHERE_X, turning_plate

from screwdoe.solver import Interaction, Material, Simulation
from screwdoe.solver._triangles import MeshTopology, sphere_contacts

SOFT = Material("soft", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
STEEL = Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3)
R = 1e-3


def _sim(wall_friction=0.4, wall_rolling=0.02, gravity=(0.0, 0.0, -9.81), periodic=None, **kw):
    return Simulation(
        [SOFT, STEEL],
        {
            ("soft", "soft"): Interaction(restitution=0.5, friction=0.3, rolling_friction=0.05),
            ("soft", "steel"): Interaction(
                restitution=0.6, friction=wall_friction, rolling_friction=wall_rolling
            ),
        },
        gravity=gravity,
        periodic=periodic,
        **kw,
    )


# ------------------------------------------------------------------ flat mesh == plane
def _square(n, half):
    """n x n grid of the square [-half, half]^2 with alternating diagonals."""
    x = np.linspace(-half, half, n + 1)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    faces = []
    for i in range(n):
        for j in range(n):
            a, b = i * (n + 1) + j, (i + 1) * (n + 1) + j
            c, d = b + 1, a + 1
            faces += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    return v, np.array(faces)


def _slivers(half, k=150):
    """Fan of long thin triangles from one corner to k points on each far side."""
    t = np.linspace(-half, half, k + 1)
    rim = np.vstack(
        [
            np.column_stack([np.full(k + 1, half), t]),
            np.column_stack([t[::-1], np.full(k + 1, half)])[1:],
        ]
    )
    v = np.vstack([[[-half, -half]], rim])
    faces = [[0, i, i + 1] for i in range(1, len(rim))]
    return np.column_stack([v, np.zeros(len(v))]), np.array(faces)


def _random_delaunay(half, k=300, seed=3):
    rng = np.random.default_rng(seed)
    corners = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    pts = np.vstack([corners, rng.uniform(-half, half, (k, 2))])
    tri = Delaunay(pts).simplices
    return np.column_stack([pts, np.zeros(len(pts))]), tri


TRIANGULATIONS = {
    "two": lambda h: _square(1, h),
    "grid": lambda h: _square(12, h),
    "slivers": _slivers,
    "delaunay": _random_delaunay,
}


def _drop_rest_roll(sim):
    pos = [[-0.008, -0.006, 1.6 * R], [0.004, 0.007, R * (1 - 1e-4)], [0.0, -0.004, R]]
    vel = [[0.08, 0.05, -0.15], [0.0, 0.0, 0.0], [0.2, 0.0, 0.0]]
    omg = [[3.0, -40.0, 10.0], [0.0, 0.0, 0.0], [0.0, 0.2 / R, 0.0]]
    sim.add_particles(pos, R, "soft", velocities=vel, angular_velocities=omg)


def _history(sim, wall, steps):
    rows = []

    def grab(s):
        rows.append(np.concatenate([s.wall_force(wall), s.wall_torque(wall), s.forces.ravel()]))

    sim.run(steps * sim.dt, callback=grab, every=1)
    return np.array(rows), sim.positions


@pytest.mark.parametrize("name", sorted(TRIANGULATIONS))
def test_flat_mesh_force_history_equals_the_analytic_plane(name):
    steps = 1500
    ref = _sim()
    _drop_rest_roll(ref)
    plane = ref.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "steel")
    h_ref, p_ref = _history(ref, plane, steps)
    sim = _sim()
    _drop_rest_roll(sim)
    v, f = TRIANGULATIONS[name](0.02)
    mesh = sim.add_mesh((v, f), "steel")
    h, p = _history(sim, mesh, steps)
    scale = np.abs(h_ref).max(axis=0)
    scale[scale == 0] = 1.0
    assert np.abs(h_ref[:, 2]).max() > 0.0  # the contacts really happen
    assert sim.wall_contact_count == ref.wall_contact_count >= 2
    np.testing.assert_allclose(h / scale, h_ref / scale, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "model, extra",
    [
        ("jkr", {"surface_energy": 0.05}),
        ("adhesion", {"adhesion_fraction": 3.0, "adhesion_distance": 2e-5}),
    ],
)
def test_cohesive_contacts_with_a_flat_mesh_equal_the_plane_including_tension(model, extra):
    """JKR (tension down to the pull-off separation) and constant adhesion (across a gap) act
    on mesh walls exactly as on the plane: a sphere thrown down bounces, sticks or leaves."""

    def make():
        sim = Simulation(
            [SOFT, STEEL],
            {
                ("soft", "soft"): Interaction(restitution=0.5, friction=0.3, **extra),
                ("soft", "steel"): Interaction(restitution=0.5, friction=0.3, **extra),
            },
            cohesion_model=model,
        )
        pos = [[-0.006, 0.0, 1.05 * R], [0.006, 0.003, 1.05 * R]]
        sim.add_particles(pos, R, "soft", velocities=[[0.02, 0, -0.05], [0.0, 0.0, -0.4]])
        return sim

    ref = make()
    plane = ref.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "steel")
    h_ref, p_ref = _history(ref, plane, 2500)
    sim = make()
    mesh = sim.add_mesh(_square(7, 0.02), "steel")
    h, p = _history(sim, mesh, 2500)
    assert (h_ref[:, 2] < 0).any()  # the wall is pulled up: the contacts carry tension
    scale = np.abs(h_ref).max(axis=0)
    scale[scale == 0] = 1.0
    np.testing.assert_allclose(h / scale, h_ref / scale, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12)


# ----------------------------------------------------------- cube edge and vertex
@pytest.mark.parametrize(
    "feature, normal, tangent",
    [
        ("edge", np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0), np.array([0.0, 0.05, 0.0])),
        ("vertex", np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0), np.zeros(3)),
    ],
)
def test_cube_edge_and_vertex_bounce_as_sphere_edge_and_sphere_point(feature, normal, tangent):
    half = 0.01
    point = np.array([half, 0.0, half]) if feature == "edge" else np.full(3, half)
    start = point + normal * (R * 1.02)
    vel = -0.3 * normal + tangent

    def run(add_wall):
        sim = _sim(gravity=(0.0, 0.0, 0.0))
        sim.add_particles([start], R, "soft", velocities=[vel])
        wall = add_wall(sim)
        hist, _ = _history(sim, wall, 1500)
        return hist, sim.velocities[0]

    cube = trimesh.creation.box(extents=(2 * half, 2 * half, 2 * half))
    h_mesh, v_mesh = run(lambda s: s.add_mesh(cube, "steel"))
    h_plane, v_plane = run(lambda s: s.add_plane(point, normal, "steel"))
    cols = np.r_[0:3, 6 : h_plane.shape[1]]  # wall and particle forces (torque origins differ)
    h_mesh, h_plane = h_mesh[:, cols], h_plane[:, cols]
    scale = np.abs(h_plane).max(axis=0)
    scale[scale == 0] = 1.0
    assert np.abs(h_plane[:, :3]).max() > 0.0
    np.testing.assert_allclose(h_mesh / scale, h_plane / scale, rtol=0, atol=1e-8)
    # the rebound leaves along the closest-point direction
    vn = v_mesh @ normal
    assert vn > 0.0
    np.testing.assert_allclose(
        v_mesh - vn * normal, v_plane - (v_plane @ normal) * normal, atol=1e-9
    )


# ------------------------------------------------------------- rotating cylinder
def test_rotating_cylinder_drags_along_omega_cross_r_and_torque_is_r_cross_f():
    radius, omega = 0.02, 2.0
    cyl = trimesh.creation.cylinder(radius=radius, height=0.04, sections=96)
    cyl.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    sim = _sim(wall_friction=0.5, wall_rolling=0.0)  # no rolling torque: the torque is r x F
    sim.add_particles([[0.0, 0.0, radius + R * 1.0001]], R, "soft")
    wall = sim.add_mesh(cyl, "steel", axis=(1, 0, 0), origin=(0, 0, 0), angular_velocity=omega)
    sim.run(0.001)  # within the slip phase (about 2/7 omega R / (mu g) = 2.3 ms)
    # the mesh turned by omega t about x
    rot = trimesh.transformations.rotation_matrix(omega * sim.time, [1, 0, 0])[:3, :3]
    np.testing.assert_allclose(sim.mesh_vertices(wall), cyl.vertices @ rot.T, atol=1e-12)
    x = sim.positions[0]
    # independent contact geometry on the rotated mesh
    topo = MeshTopology((sim.mesh_vertices(wall), cyl.faces))
    c = sphere_contacts(topo, x, R)
    assert len(c) == 1
    n, delta = c.normal[0], c.overlap[0]
    point = x - (R - 0.5 * delta) * n
    f_wall = sim.wall_force(wall)
    torque = sim.wall_torque(wall)
    np.testing.assert_allclose(torque, np.cross(point, f_wall), rtol=1e-9, atol=1e-15)
    # the drag on the particle follows the wall velocity omega x r at the contact point
    v_wall = np.cross([omega, 0.0, 0.0], point)
    f_particle_t = -f_wall - (-f_wall @ n) * n
    assert f_particle_t @ v_wall > 0.9 * np.linalg.norm(f_particle_t) * np.linalg.norm(v_wall)
    assert sim.velocities[0] @ v_wall > 0.0
    # the particle resists the rotation: torque against omega, positive drive power
    assert torque[0] < 0.0
    assert sim.wall_power(wall) == pytest.approx(-torque[0] * omega, rel=1e-12)
    assert sim.wall_power(wall) > 0.0


# ------------------------------------------------------------- shear intensity
def test_shear_intensity_of_a_block_held_on_a_turning_plate_is_mu_n_v_over_a():
    """Particles held by a frictionless fence on a plate turning about z slide at v = omega x."""
    mu, omega = 0.4, 1.5
    sim, plate = turning_plate(mu, omega)
    sim.run(0.02)  # settle against the fence
    sim.reset_wall_fields(plate)
    sim.run(0.05)
    fields = sim.wall_fields(plate)
    mass = sim.masses[0]
    expected_power = mu * mass * 9.81 * omega * SPHERE_X.sum()
    touched = fields[fields.shear_work > 0]
    area = touched.area.sum()
    measured = (touched.shear_intensity * touched.area).sum()
    print(f"shear: {measured:.6e} W measured, mu N v = {expected_power:.6e} W, area {area:.4e} m2")
    assert measured == pytest.approx(expected_power, rel=0.02)
    mean_i = (touched.shear_intensity * touched.area).sum() / area
    assert mean_i == pytest.approx(expected_power / area, rel=0.02)
    # Archard wear from the same shear work
    assert fields.archard_wear.sum() == pytest.approx(
        7e-3 * fields.shear_work.sum() / (186.0 * 9.80665e6), rel=1e-12
    )


# ------------------------------------------------------------------ flux planes
def test_flux_plane_counts_a_back_and_forth_stream_exactly():
    g = 9.81
    sim = _sim(gravity=(-g, 0.0, 0.0))
    rng = np.random.default_rng(1)
    k = 40
    x0 = rng.uniform(-0.01, -0.002, k)
    v0 = rng.uniform(0.15, 0.6, k)
    pos = np.column_stack([x0, 0.01 * np.arange(k), np.zeros(k)])
    radii = rng.uniform(1e-3, 1.5e-3, k)
    sim.add_particles(pos, radii, "soft", velocities=np.column_stack([v0, 0 * v0, 0 * v0]))
    flux = sim.add_flux_plane((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    masses = sim.masses
    seen = []

    def check(s):
        t = s.time
        x = x0 + v0 * t - 0.5 * g * t * t
        seen.append((s.flux_mass(flux), float(np.sum(masses[x > 0]))))

    sim.run(0.12, callback=check, every=50)
    got, want = np.array(seen).T
    assert want.max() > 0 and want[-1] < want.max()  # particles crossed and came back
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    sim.reset_flux(flux)
    assert sim.flux_mass(flux) == 0.0


def test_flux_plane_in_a_periodic_box_counts_laps_not_wraps():
    lo, hi = 0.0, 0.02
    sim = _sim(gravity=(0.0, 0.0, 0.0), periodic={"x": (lo, hi)})
    k = 6
    x0 = np.linspace(0.001, 0.019, k)
    v = 3.0 * np.array([0.3, -0.2, 0.5, 0.1, -0.45, 0.25])
    sim.add_particles(
        np.column_stack([x0, 0.004 * np.arange(k), np.zeros(k)]), 1e-3, "soft",
        velocities=np.column_stack([v, 0 * v, 0 * v]),
    )  # fmt: skip
    plane_x = sim.add_flux_plane((0.0123, 0.0, 0.0), (1.0, 0.0, 0.0))
    plane_y = sim.add_flux_plane((0.0, 0.009, 0.0), (0.0, 1.0, 0.0))
    sim.run(0.1)
    t = sim.time
    laps = np.floor((x0 + v * t - 0.0123) / (hi - lo)) - np.floor((x0 - 0.0123) / (hi - lo))
    m = sim.masses
    assert np.abs(laps).max() >= 3
    assert sim.flux_mass(plane_x) == pytest.approx(float(np.sum(m * laps)), abs=1e-18)
    assert sim.flux_mass(plane_y) == 0.0


# ------------------------------------------------------------- periodic screw seam
def _ray_hits_minus_x(mesh, origins):
    """Every hit of rays along -x from `origins` (Moeller-Trumbore, numpy): points, normals."""
    tri = mesh.vertices[mesh.faces]
    a, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    d = np.array([-1.0, 0.0, 0.0])
    pvec = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > 1e-18
    points, normals = [], []
    for o in origins:
        tvec = o - a
        u = np.einsum("ij,ij->i", tvec, pvec) / np.where(ok, det, 1.0)
        qvec = np.cross(tvec, e1)
        v = (qvec @ d) / np.where(ok, det, 1.0)
        t = np.einsum("ij,ij->i", e2, qvec) / np.where(ok, det, 1.0)
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        for f in np.flatnonzero(hit):
            points.append(o + t[f] * d)
            normals.append(mesh.face_normals[f])
    return np.array(points), np.array(normals)


def test_particle_sliding_along_a_periodic_flight_crosses_the_seam_without_force_spike():
    """A frictionless slide down a static one-pitch flight under axial gravity, across the
    periodic seam, against the same slide on three tiled copies in a non-periodic box (the
    seam is then an ordinary interior edge): the force histories agree, so the seam adds
    nothing; and the normal force stays near m g cos(alpha), cos alpha = r / sqrt(r^2 + c^2)
    (c = pitch / 2 pi, no normal curvature along a helix on a helicoid), away from the
    facet kinks."""
    from screwdoe.geometry import ScrewConveyor

    screw = ScrewConveyor(
        screw_diameter=0.1, shaft_diameter=0.04, pitch=0.05, clearance=0.005,
        flight_thickness=0.004, length=0.5,
    )  # fmt: skip
    surface = screw.periodic_screw_surface(1)
    period = surface.metadata["period"]
    g = 9.81
    # start on the +x-facing flight face at mid radius, 2.5 mm above the seam plane x = 0
    r0 = 0.035
    theta = np.linspace(0.0, 2 * math.pi, 721)
    origins = np.column_stack([np.full_like(theta, period), r0 * np.cos(theta), r0 * np.sin(theta)])
    hits, normals = _ray_hits_minus_x(surface, origins)
    up = normals[:, 0] > 0.5
    k = int(np.argmin(np.where(up, np.abs(hits[:, 0] - 2.5e-3), np.inf)))
    start = hits[k] + normals[k] * R * 1.0005
    c = screw.pitch / (2 * math.pi)

    def slide(mesh, periodic):
        sim = _sim(wall_friction=0.0, wall_rolling=0.0, gravity=(-g, 0.0, 0.0), periodic=periodic)
        wall = sim.add_mesh(mesh, "steel")
        sim.add_particles([start], R, "soft")
        rows = []

        def grab(s):
            p = s.positions[0]
            r = math.hypot(p[1], p[2])
            f = s.wall_force(wall)
            rows.append([*f, p[0], r, s.wall_contact_count])

        sim.run(0.14, callback=grab, every=5)
        return np.array(rows), sim.masses[0]

    per, mass = slide(surface, {"x": (0.0, period)})
    tiles = [surface.vertices + [k * period, 0.0, 0.0] for k in (-1, 0, 1)]
    n = len(surface.vertices)
    tiled = (np.vstack(tiles), np.vstack([surface.faces + k * n for k in range(3)]))
    ref, _ = slide(tiled, None)
    x_per, x_ref = per[:, 3], ref[:, 3]
    crossed = np.flatnonzero(np.diff(x_per) > 0.5 * period)
    assert len(crossed) == 1 and x_ref[-1] < 0.0  # it crossed the seam, downwards
    scale = np.abs(ref[:, :3]).max()
    np.testing.assert_allclose(per[:, :3], ref[:, :3], rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(np.mod(x_per, period), np.mod(x_ref, period), atol=1e-9)
    assert set(per[:, 5]) == set(ref[:, 5])
    # around the seam crossing (+-10 samples) the force is the helicoid's m g cos(alpha)
    near = slice(max(crossed[0] - 10, 0), crossed[0] + 10)
    r = per[near, 4]
    expected = mass * g * r / np.hypot(r, c)
    np.testing.assert_allclose(np.linalg.norm(per[near, :3], axis=1), expected, rtol=0.02)


# ------------------------------------------------------------------------ VTK
def test_write_vtk_round_trips_through_meshio(tmp_path):
    sim = _sim()
    sim.add_particles([[0.0, 0.0, 1.1 * R], [0.003, 0.0, 1.1 * R]], R, "soft")
    v, f = _square(4, 0.01)
    wall = sim.add_mesh((v, f), "steel", name="floor", axis=(0, 0, 1), angular_velocity=0.5)
    sim.run(0.03)
    files = sim.write_vtk(tmp_path)
    mesh_file = [p for p in files if p.name.startswith("floor")][0]
    back = meshio.read(mesh_file)
    np.testing.assert_array_equal(back.points, sim.mesh_vertices(wall))
    np.testing.assert_array_equal(back.cells_dict["triangle"], f)
    fields = sim.wall_fields(wall)
    for col in ("shear_work", "normal_work", "shear_intensity", "contacts", "mean_force_z"):
        np.testing.assert_array_equal(back.cell_data[col][0].ravel(), fields[col].to_numpy())
    assert fields.mean_force_z.sum() == pytest.approx(-sim.masses.sum() * 9.81, rel=0.1)


# ------------------------------------------------------------ paddle energy balance
def _hertz_energy(e_star, r_eff, delta):
    return 8.0 / 15.0 * e_star * np.sqrt(r_eff) * np.clip(delta, 0.0, None) ** 2.5


def test_paddle_power_equals_the_rate_of_work_on_an_elastic_frictionless_bed():
    """A plate turning about z stirs a bed in a box. With elastic (e = 1), frictionless
    contacts nothing is dissipated, so the drive work int P dt (P = wall_power = torque . omega)
    equals the change of kinetic + gravitational + Hertz elastic energy (pairs, planes and
    the paddle, evaluated independently from the positions)."""
    from scipy.spatial import cKDTree

    omega, g = 4.0, 9.81
    sim = Simulation(
        [SOFT, STEEL],
        {
            ("soft", "soft"): Interaction(restitution=1.0, friction=0.0),
            ("soft", "steel"): Interaction(restitution=1.0, friction=0.0),
        },
        gravity=(0.0, 0.0, -g),
    )
    box = 0.012
    xs = np.arange(-0.0105, 0.0106, 2.1 * R)
    zs = np.arange(1.2 * R, 0.009, 2.1 * R)
    lattice = np.array([[x, y, z] for x in xs for y in xs for z in zs if abs(y) > 1.6 * R])
    rng = np.random.default_rng(0)
    lattice += rng.uniform(-0.02 * R, 0.02 * R, lattice.shape)
    sim.add_particles(lattice, R, "soft")
    planes = [((0, 0, 0), (0, 0, 1))] + [
        (tuple(s * box * np.eye(3)[a]), tuple(-s * np.eye(3)[a])) for a in (0, 1) for s in (1, -1)
    ]
    for p, n in planes:
        sim.add_plane(p, n, "steel")
    pv = np.array([[-0.008, 0, 0.0005], [0.008, 0, 0.0005], [0.008, 0, 0.008], [-0.008, 0, 0.008]])
    paddle_faces = np.array([[0, 1, 2], [0, 2, 3]])
    paddle = sim.add_mesh((pv, paddle_faces), "steel", axis=(0, 0, 1), angular_velocity=omega)
    sim.run(0.02)  # the paddle starts stirring

    e_ss = SOFT.youngs_modulus / (2 * (1 - SOFT.poisson_ratio**2))
    e_sw = 1.0 / ((1 - 0.09) / SOFT.youngs_modulus + (1 - 0.09) / STEEL.youngs_modulus)

    def energy(s):
        x, m = s.positions, s.masses
        u = 0.0
        pairs = cKDTree(x).query_pairs(2 * R, output_type="ndarray")
        d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
        u += _hertz_energy(e_ss, R / 2, 2 * R - d).sum()
        for p, n in planes:
            u += _hertz_energy(e_sw, R, R - (x - np.array(p, float)) @ np.array(n, float)).sum()
        topo = MeshTopology((s.mesh_vertices(paddle), paddle_faces))
        for c in x[np.abs(x[:, 2]) < 0.01]:
            u += _hertz_energy(e_sw, R, sphere_contacts(topo, c, R).overlap).sum()
        return s.kinetic_energy() + g * float(m @ x[:, 2]) + u

    e0 = energy(sim)
    power = [sim.wall_power(paddle)]
    sim.run(0.03, callback=lambda s: power.append(s.wall_power(paddle)), every=1)
    work = float(np.trapezoid(power, dx=sim.dt))
    gained = energy(sim) - e0
    print(f"paddle: work {work:.6e} J, energy gain {gained:.6e} J, bed energy {e0:.6e} J")
    assert work > 0.0 and abs(work) > 1e-3 * abs(e0)  # the paddle really works on the bed
    assert gained == pytest.approx(work, rel=0.02)


# --------------------------------------------------------------- LIGGGHTS drum peer
@pytest.mark.slow
def test_rotating_drum_torque_and_bed_angle_match_liggghts():
    """../shared/references/liggghts-drum: 1,435 spheres in a 96-segment closed drum turning
    at 30 rpm about +x after 0.5 s at rest; torque and bed angle over 1.5-3.5 s vs LIGGGHTS
    (-0.02167 N m within 5 %, 36.8 deg within 2 deg)."""
    import json
    from pathlib import Path

    from screwdoe.solver import Box

    ref_dir = Path(__file__).resolve().parents[3] / "shared" / "references" / "liggghts-drum"
    if not ref_dir.exists():
        ref_dir = Path("/work/shared/references/liggghts-drum")
    ref = json.loads((ref_dir / "reference.json").read_text())
    mat = Material("grain", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    wall_mat = Material("drum", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = Interaction(restitution=0.5, friction=0.5, rolling_friction=0.05)
    sim = Simulation(
        [mat, wall_mat], {("grain", "grain"): inter, ("grain", "drum"): inter},
        gravity=(0.0, 0.0, -9.81), dt=1e-5,
    )  # fmt: skip
    drum = trimesh.creation.cylinder(radius=0.05, height=0.04, sections=96)
    drum.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    drum.apply_translation([0.02, 0, 0])
    drum.invert()
    assert len(drum.faces) == 384
    speed = 30.0 * 2 * math.pi / 60.0
    wall = sim.add_mesh(
        drum, "drum", axis=(1, 0, 0), origin=(0, 0, 0),
        angular_velocity=lambda t: speed if t >= 0.5 else 0.0,
    )  # fmt: skip
    sim.fill(Box((0.003, -0.033, -0.033), (0.037, 0.033, 0.033)), 0.002, "grain", count=1435)
    torque, com = [], []

    def grab(s):
        if s.time >= 1.5 - 1e-9:
            torque.append(s.wall_torque(wall)[0])
            com.append(s.positions.mean(axis=0))

    # One thread: at 1,435 particles the three parallel regions per step cost more than they
    # share (2 threads ran 6-16x slower than 1 on the loaded 2-core machine, 2026-12-12); the
    # thread count changes only the summation order, not the physics.
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        report = sim.run(3.5, callback=grab, every=100)
    finally:
        numba.set_num_threads(threads)
    t = float(np.mean(torque))
    y, z = np.mean(com, axis=0)[1:]
    angle = math.degrees(math.atan2(y, -z))
    print(
        f"drum: torque {t:.5f} N m (LIGGGHTS {ref['torque_x_Nm']:.5f}), angle {angle:.2f} deg "
        f"({ref['com_angle_deg']:.2f}), com y {y * 1e3:.2f} mm z {z * 1e3:.2f} mm, power "
        f"{-t * speed:.4f} W, {report.particle_steps_per_s / 1e6:.2f} M particle-steps/s "
        f"({report.threads} threads)"
    )
    assert t == pytest.approx(ref["torque_x_Nm"], rel=0.05)
    assert abs(angle - ref["com_angle_deg"]) < 2.0

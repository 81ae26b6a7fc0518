"""Triangle bins against brute force, periodic images against an explicitly tiled mesh, and the
body/world helpers against scipy's rotations and finite differences."""

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from screwdoe.solver import _mesh_bins as B
from screwdoe.solver import _triangles as T

SEED = 4242


def ref_distances(p, tri):
    """Independent vectorised point-triangle distances, tri (n, 3, 3): projection if inside,
    else the nearest of the three clamped segments."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    h = np.einsum("ij,ij->i", p - a, n)
    proj = p - h[:, None] * n
    inside = np.ones(len(tri), bool)
    for s, e in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(e - s, proj - s), n) >= 0
    best = np.where(inside, np.abs(h), np.inf)
    for s, e in ((a, b), (b, c), (c, a)):
        t = np.clip(np.einsum("ij,ij->i", p - s, e - s) / np.einsum("ij,ij->i", e - s, e - s), 0, 1)
        best = np.minimum(best, np.linalg.norm(p - (s + t[:, None] * (e - s)), axis=1))
    return best


def random_soup(rng, n, size=0.2):
    centers = rng.uniform(0, 1, (n, 3))
    scale = size * rng.uniform(0.05, 1.0, (n, 1, 1)) ** 2
    v = (centers[:, None, :] + scale * rng.normal(size=(n, 3, 3))).reshape(-1, 3)
    return v, np.arange(3 * n).reshape(n, 3)


def sorted_frame(contacts):
    df = contacts.to_frame()
    return df.sort_values(["particle", "key_triangle", "key_feature"]).reset_index(drop=True)


def test_candidates_are_a_superset_of_all_triangles_in_reach():
    rng = np.random.default_rng(SEED)
    v, f = random_soup(rng, 300)
    topo = T.MeshTopology((v, f))
    reach = 0.04
    bins = B.MeshBins(topo, reach)
    tri = v[f]
    sizes = []
    for p in rng.uniform(-0.05, 1.05, (300, 3)):
        cand = set(bins.candidates(p)[:, 0].tolist())
        near = set(np.flatnonzero(ref_distances(p, tri) <= reach).tolist())
        assert near <= cand
        sizes.append(len(cand))
    assert np.mean(sizes) < 0.1 * len(f)  # short lists, not the whole mesh


def test_registration_is_tighter_than_the_bounding_box():
    v = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    topo = T.MeshTopology((v, np.array([[0, 1, 2]])))
    bins = B.MeshBins(topo, 0.02, cell_size=0.05)
    aabb_cells = int(np.prod(bins.grid.dims))
    assert bins.registrations < 0.25 * aabb_cells
    # and still complete: every cell centre within reach of the triangle holds it
    g = bins.grid
    for cell in range(aabb_cells):
        ix, rem = divmod(cell, g.dims[1] * g.dims[2])
        iy, iz = divmod(rem, g.dims[2])
        center = g.lo + (np.array([ix, iy, iz]) + 0.5) * g.cell_size
        if ref_distances(center, v[None])[0] <= 0.02:
            assert 0 in g.cell_tri[g.cell_ptr[cell] : g.cell_ptr[cell + 1]]


def test_binned_contacts_equal_brute_force_contacts():
    rng = np.random.default_rng(SEED + 1)
    box = trimesh.creation.box(extents=(0.6, 0.5, 0.4)).subdivide().subdivide()
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.2)
    sphere.apply_translation([0.7, 0.0, 0.0])
    soup_v, soup_f = random_soup(rng, 60, size=0.3)
    v = np.vstack([box.vertices, sphere.vertices, soup_v])
    f = np.vstack(
        [
            box.faces,
            sphere.faces + len(box.vertices),
            soup_f + len(box.vertices) + len(sphere.vertices),
        ]
    )
    topo = T.MeshTopology((v, f))
    reach = 0.06
    bins = B.MeshBins(topo, reach)
    pos = rng.uniform(v.min(0) - 0.05, v.max(0) + 0.05, (1500, 3))
    rad = rng.uniform(0.3 * reach, reach, len(pos))
    got = bins.contacts(pos, rad)
    assert len(got) > 80
    rows = []
    for i in range(len(pos)):
        c = T.sphere_contacts(topo, pos[i], rad[i])
        c.particle[:] = i
        rows.append(c)
    ref = T.MeshContacts(
        *(
            np.concatenate([getattr(c, k) for c in rows])
            for k in (
                "particle",
                "triangle",
                "key_triangle",
                "key_feature",
                "point",
                "normal",
                "overlap",
            )
        )
    )
    a, b = sorted_frame(got), sorted_frame(ref)
    assert len(a) == len(b)
    assert a.equals(b)


def helix_ribbon(pitch=0.1, r_in=0.02, r_out=0.05, n_theta=60, n_r=4):
    th = np.linspace(0.0, 2 * np.pi, n_theta + 1)
    rr = np.linspace(r_in, r_out, n_r + 1)
    tt, rg = np.meshgrid(th, rr, indexing="ij")
    v = np.column_stack(
        [
            pitch * tt.ravel() / (2 * np.pi),
            rg.ravel() * np.cos(tt.ravel()),
            rg.ravel() * np.sin(tt.ravel()),
        ]
    )
    idx = np.arange(len(v)).reshape(n_theta + 1, n_r + 1)
    f = []
    for i in range(n_theta):
        for j in range(n_r):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            f += [[a, b, c], [a, c, d]]
    return v, np.array(f)


def test_periodic_images_match_an_explicitly_tiled_mesh():
    pitch = 0.1
    v, f = helix_ribbon(pitch)
    topo = T.MeshTopology((v, f), periodic=(0, 0.0, pitch))
    # a flat helicoid strip seen across the seam: the seam edges are interior edges
    assert np.sum(topo.edge_kind == T.EDGE_BOUNDARY) == 2 * 60
    reach = 0.012
    bins = B.MeshBins(topo, reach)
    # reference: three copies side by side, no periodicity
    tiled_v = np.vstack([v + [k * pitch, 0, 0] for k in (-1, 0, 1)])
    tiled_f = np.vstack([f + k * len(v) for k in range(3)])
    tiled = T.MeshTopology((tiled_v, tiled_f))
    rng = np.random.default_rng(SEED + 2)
    n_checked = 0
    centers, radii = [], []
    for _ in range(600):
        # a point of the flight near the seam (x near 0 or near the pitch), nudged along x
        ang = 2 * np.pi * rng.choice([rng.uniform(0, 0.15), rng.uniform(0.85, 1.0)])
        rad = rng.uniform(0.02, 0.05)
        r = rng.uniform(0.4, 1.0) * reach
        x = pitch * ang / (2 * np.pi) + rng.uniform(-1, 1) * r
        centers.append([np.mod(x, pitch), rad * np.cos(ang), rad * np.sin(ang)])
        radii.append(r)
    centers, radii = np.array(centers), np.array(radii)
    got_all = bins.contacts(centers, radii)
    for i, (c, r) in enumerate(zip(centers, radii, strict=True)):
        sel = got_all.particle == i
        got = T.MeshContacts(
            *(
                a[sel]
                for a in (
                    got_all.particle,
                    got_all.triangle,
                    got_all.key_triangle,
                    got_all.key_feature,
                    got_all.point,
                    got_all.normal,
                    got_all.overlap,
                )
            )
        )
        ref = T.sphere_contacts(tiled, c, r)
        assert len(got) == len(ref)
        if len(ref):
            n_checked += 1
            order_g = np.lexsort((got.overlap,))
            order_r = np.lexsort((ref.overlap,))
            np.testing.assert_allclose(got.point[order_g], ref.point[order_r], atol=1e-15)
            np.testing.assert_allclose(got.normal[order_g], ref.normal[order_r], atol=1e-12)
            np.testing.assert_allclose(got.overlap[order_g], ref.overlap[order_r], atol=1e-15)
            # face contacts sit on the same triangle (edge/vertex owners differ at the seam:
            # the smallest id of the sharing triangles depends on the numbering of the copies)
            face_g = np.sort(got.triangle[got.key_feature == T.FACE])
            face_r = np.sort(ref.triangle[ref.key_feature == T.FACE] % len(f))
            np.testing.assert_array_equal(face_g, face_r)
    assert n_checked > 500


def test_rotation_helpers_match_scipy_and_finite_differences():
    rng = np.random.default_rng(SEED + 3)
    rot = np.empty((3, 3))
    out = np.empty(3)
    back = np.empty(3)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(-7, 7)
        B.axis_rotation(axis, angle, rot)
        np.testing.assert_allclose(rot, Rotation.from_rotvec(angle * axis).as_matrix(), atol=1e-14)
        origin, x = rng.normal(size=3), rng.normal(size=3)
        B.to_world(x, origin, rot, out)
        np.testing.assert_allclose(out, origin + rot @ (x - origin), atol=1e-14)
        B.to_body(out, origin, rot, back)
        np.testing.assert_allclose(back, x, atol=1e-14)
        B.vector_to_world(x, rot, out)
        B.vector_to_body(out, rot, back)
        np.testing.assert_allclose(back, x, atol=1e-14)
        many = rng.normal(size=(50, 3))
        body = np.empty_like(many)
        B.points_to_body(many, 50, origin, rot, body)
        np.testing.assert_allclose(body, origin + (many - origin) @ rot, atol=1e-14)
        # wall velocity = d/dt of a body point rotating at omega
        speed, dt = rng.uniform(-20, 20), 1e-6
        plus, minus, r_plus, r_minus = np.empty(3), np.empty(3), np.empty((3, 3)), np.empty((3, 3))
        B.axis_rotation(axis, angle + speed * dt, r_plus)
        B.axis_rotation(axis, angle - speed * dt, r_minus)
        B.to_world(x, origin, r_plus, plus)
        B.to_world(x, origin, r_minus, minus)
        world = np.empty(3)
        B.to_world(x, origin, rot, world)
        B.wall_velocity(speed * axis, origin, world, out)
        np.testing.assert_allclose(out, (plus - minus) / (2 * dt), rtol=1e-6, atol=1e-8)


def test_rotating_mesh_contacts_through_the_body_frame_equal_a_rotated_copy():
    rng = np.random.default_rng(SEED + 4)
    v, f = helix_ribbon(0.1, n_theta=40)
    topo = T.MeshTopology((v, f))
    reach = 0.01
    bins = B.MeshBins(topo, reach)  # built once
    axis, origin = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.003, -0.002])
    rot = np.empty((3, 3))
    body = np.empty(3)
    for angle in np.linspace(0.0, 3.0, 7):
        B.axis_rotation(axis, angle, rot)
        world_v = origin + (v - origin) @ rot.T
        rotated = T.MeshTopology((world_v, f))
        for _ in range(60):
            tri = rng.integers(len(f))
            on = world_v[f[tri]].mean(axis=0)
            c = on + rng.normal(size=3) * 0.004
            r = rng.uniform(0.5, 1.0) * reach
            B.to_body(c, origin, rot, body)
            got = bins.contacts(body[None, :], [r])
            ref = T.sphere_contacts(rotated, c, r)
            assert len(got) == len(ref)
            for k in range(len(got)):
                j = int(np.flatnonzero(ref.triangle == got.triangle[k])[0])
                pw, nw = np.empty(3), np.empty(3)
                B.to_world(got.point[k], origin, rot, pw)
                B.vector_to_world(got.normal[k], rot, nw)
                np.testing.assert_allclose(pw, ref.point[j], atol=1e-14)
                np.testing.assert_allclose(nw, ref.normal[j], atol=1e-10)
                assert abs(got.overlap[k] - ref.overlap[j]) < 1e-14


def test_floor_of_2000_triangles_gives_short_candidate_lists():
    n = 32  # 2 * 32 * 32 = 2048 triangles on a 0.1 m square
    x = np.linspace(0.0, 0.1, n + 1)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    idx = np.arange(len(v)).reshape(n + 1, n + 1)
    f = np.array(
        [
            q
            for i in range(n)
            for j in range(n)
            for q in (
                [idx[i, j], idx[i + 1, j], idx[i + 1, j + 1]],
                [idx[i, j], idx[i + 1, j + 1], idx[i, j + 1]],
            )
        ]
    )
    topo = T.MeshTopology((v, f))
    radius = 0.001
    bins = B.MeshBins(topo, 1.2 * radius)
    rng = np.random.default_rng(SEED + 5)
    pts = np.column_stack([rng.uniform(0, 0.1, (3000, 2)), rng.uniform(0, radius, 3000)])
    sizes = [len(bins.candidates(p)) for p in pts[:500]]
    # cell 1.2 mm, triangles ~3.1 mm: a centre sees its own triangle and a few neighbours
    assert np.mean(sizes) < 10
    assert len(pts) >= B._PARALLEL_MIN  # the prange path
    got = bins.contacts(pts, np.full(len(pts), radius))
    assert np.array_equal(np.bincount(got.particle, minlength=len(pts)), np.ones(len(pts)))
    np.testing.assert_allclose(got.overlap, radius - pts[got.particle, 2], atol=1e-15)
    # the parallel chunks give exactly the serial result
    out = T.new_contact_buffer(8 * len(pts))
    counts = np.zeros(len(pts), np.int64)
    rad = np.full(len(pts), radius)
    T.contacts_kernel(pts, rad, 0, len(pts), bins.grid, topo.arrays, out, 8, counts)
    np.testing.assert_array_equal(got.triangle, out.triangle[8 * np.arange(len(pts))])
    np.testing.assert_array_equal(got.point, out.point[8 * np.arange(len(pts))])


def test_bad_input_is_rejected():
    topo = T.MeshTopology(trimesh.creation.box())
    with pytest.raises(ValueError, match="reach must be > 0"):
        B.MeshBins(topo, 0.0)
    bins = B.MeshBins(topo, 0.1)
    with pytest.raises(ValueError, match=r"radii must be in \(0, reach"):
        bins.contacts(np.zeros((1, 3)), [0.2])
    with pytest.raises(ValueError, match="positions must have shape"):
        bins.contacts(np.zeros((1, 2)), [0.05])
    v, f = helix_ribbon()
    periodic = T.MeshTopology((v, f), periodic=(0, 0.0, 0.1))
    with pytest.raises(ValueError, match="reach must be < half the period"):
        B.MeshBins(periodic, 0.06)


@pytest.mark.slow
def test_binned_equals_brute_force_random_sweep():
    """200,000 random spheres around a mixed mesh (box, sphere, random soup)."""
    rng = np.random.default_rng(SEED + 100)
    box = trimesh.creation.box(extents=(0.6, 0.5, 0.4)).subdivide().subdivide()
    soup_v, soup_f = random_soup(rng, 200, size=0.3)
    v = np.vstack([box.vertices, soup_v])
    f = np.vstack([box.faces, soup_f + len(box.vertices)])
    topo = T.MeshTopology((v, f))
    reach = 0.05
    bins = B.MeshBins(topo, reach)
    pos = rng.uniform(v.min(0) - 0.05, v.max(0) + 0.05, (200_000, 3))
    rad = rng.uniform(0.2 * reach, reach, len(pos))
    got = bins.contacts(pos, rad)
    grid = T.candidate_list(np.arange(len(f)))
    cap = 32
    out = T.new_contact_buffer(cap * len(pos))
    counts = np.zeros(len(pos), np.int64)
    T.contacts_kernel(pos, rad, 0, len(pos), grid, topo.arrays, out, cap, counts)
    idx = (cap * np.arange(len(pos)))[:, None] + np.arange(cap)[None, :]
    idx = idx[np.arange(cap)[None, :] < counts[:, None]]
    ref = T.MeshContacts(*(np.array(a[idx]) for a in out))
    print(f"{len(got)} contacts from {len(pos)} spheres")
    assert len(got) > 5000
    assert sorted_frame(got).equals(sorted_frame(ref))


def test_periodic_screw_surface_of_the_geometry_package_matches_its_tiled_copies():
    """The project's own one-pitch screw (helicoid faces, rim, shaft; seam loops at x = 0 and
    x = pitch): contacts near the seam through periodic images equal those with three copies
    placed end to end, so a particle crossing the seam feels no extra (seam) contact."""
    from screwdoe import geometry

    conveyor = geometry.ScrewConveyor(
        screw_diameter=0.1, shaft_diameter=0.03, pitch=0.1, clearance=0.005,
        flight_thickness=0.003, length=0.5, housing="tube", inclination_deg=0.0,
    )  # fmt: skip
    surface = conveyor.periodic_screw_surface(1)
    pitch = 0.1
    topo = T.MeshTopology(surface, periodic=(0, 0.0, pitch))
    assert np.sum(topo.edge_kind == T.EDGE_BOUNDARY) == 0  # the seam loops are identified
    v, f = surface.vertices, surface.faces
    tiled = T.MeshTopology(
        (np.vstack([v + [k * pitch, 0, 0] for k in (-1, 0, 1)]),
         np.vstack([f + k * len(v) for k in range(3)]))
    )  # fmt: skip
    r = 0.004
    bins = B.MeshBins(topo, r)
    rng = np.random.default_rng(SEED + 9)
    n = 4000
    x = np.mod(rng.uniform(-0.01, 0.01, n), pitch)
    rho = rng.uniform(0.015, 0.052, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    pos = np.column_stack([x, rho * np.cos(ang), rho * np.sin(ang)])
    got = bins.contacts(pos, np.full(n, r))
    grid = T.candidate_list(np.arange(tiled.n_triangles))
    cap = 16
    out = T.new_contact_buffer(cap * n)
    counts = np.zeros(n, np.int64)
    T.contacts_kernel(pos, np.full(n, r), 0, n, grid, tiled.arrays, out, cap, counts)
    np.testing.assert_array_equal(np.bincount(got.particle, minlength=n), counts)
    assert counts.sum() > 300
    for i in np.flatnonzero(counts):
        mine = np.flatnonzero(got.particle == i)
        ref = cap * i + np.arange(counts[i])
        a, b = np.lexsort(got.point[mine].T), np.lexsort(out.point[ref].T)
        np.testing.assert_allclose(got.point[mine][a], out.point[ref][b], atol=1e-15)
        np.testing.assert_allclose(got.normal[mine][a], out.normal[ref][b], atol=1e-12)
        np.testing.assert_allclose(got.overlap[mine][a], out.overlap[ref][b], atol=1e-15)

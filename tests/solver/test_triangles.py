"""Sphere-triangle contact geometry against independent references.

References: dense barycentric sampling for the closest point; the analytic plane for flat
tilings (several triangulations incl. slivers and fans); clip(c, lo, hi) for the exact closest
point on a box from outside; per-wall distances inside a box (concave corners); the exact
2-D nearest point on a convex polygon for a faceted cylinder.
"""

import numpy as np
import pytest
import trimesh
from scipy.spatial import Delaunay

from screwdoe.solver import _triangles as T

RNG_SEED = 20261212


# --- tilings of the unit square (z = 0) --------------------------------------------------------


def grid_tiling(n, flip=False):
    x = np.linspace(0.0, 1.0, n + 1)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    idx = np.arange(v.shape[0]).reshape(n + 1, n + 1)
    f = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            if flip ^ ((i + j) % 2 == 0):
                f += [[a, b, c], [a, c, d]]
            else:
                f += [[a, b, d], [b, c, d]]
    return v, np.array(f)


def delaunay_tiling(n_points, seed):
    rng = np.random.default_rng(seed)
    pts = np.vstack([[[0, 0], [1, 0], [1, 1], [0, 1]], rng.uniform(0.02, 0.98, (n_points, 2))])
    tri = Delaunay(pts).simplices
    return np.column_stack([pts, np.zeros(len(pts))]), tri


def fan_tiling(per_side):
    """Fan from the centre: one vertex shared by 4 * per_side long thin triangles."""
    s = np.linspace(0.0, 1.0, per_side + 1)[:-1]
    ring = np.vstack(
        [
            np.column_stack([s, 0 * s]),
            np.column_stack([1 + 0 * s, s]),
            np.column_stack([1 - s, 1 + 0 * s]),
            np.column_stack([0 * s, 1 - s]),
        ]
    )
    v = np.vstack([[0.5, 0.5], ring])
    m = len(ring)
    f = np.array([[0, 1 + i, 1 + (i + 1) % m] for i in range(m)])
    return np.column_stack([v, np.zeros(len(v))]), f


def strip_tiling(n):
    """Long thin triangles (1 x 1/n) spanning the square, alternating orientation."""
    x = np.linspace(0.0, 1.0, n + 1)
    bottom = np.column_stack([x, 0 * x, 0 * x])
    top = np.column_stack([x, 1 + 0 * x, 0 * x])
    v = np.vstack([bottom, top])
    f = []
    for i in range(n):
        f += [[i, i + 1, n + 2 + i], [i, n + 2 + i, n + 1 + i]]
    return v, np.array(f)


def sliver_tiling():
    """Square split with a sliver of height ~7e-8 along the diagonal."""
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5 + 1e-7, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 4], [0, 4, 3], [4, 2, 3]])
    return v, f


TILINGS = {
    "grid": grid_tiling(12),
    "grid_flipped": grid_tiling(7, flip=True),
    "delaunay": delaunay_tiling(150, RNG_SEED),
    "fan": fan_tiling(50),
    "strips": strip_tiling(300),
    "sliver": sliver_tiling(),
}


def random_rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


# --- closest point ---------------------------------------------------------------------------


def brute_closest(p, a, b, c, n=400):
    """Nearest of a dense barycentric sample (plus the three edges sampled finer)."""
    u, w = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    keep = u + w <= 1.0
    u, w = u[keep], w[keep]
    pts = a + np.outer(u, b - a) + np.outer(w, c - a)
    t = np.linspace(0, 1, 20 * n + 1)[:, None]
    pts = np.vstack([pts, a + t * (b - a), b + t * (c - b), c + t * (a - c)])
    d = np.linalg.norm(pts - p, axis=1)
    return pts[np.argmin(d)], d.min()


def test_closest_point_matches_dense_sampling_and_feature_is_consistent():
    rng = np.random.default_rng(RNG_SEED)
    for trial in range(60):
        a, b, c = rng.normal(size=(3, 3))
        if trial % 3 == 0:  # long thin triangle
            c = a + 0.5 * (b - a) + 1e-3 * rng.normal(size=3)
        p = rng.normal(size=3) * 1.5
        q, feature = T.closest_point_on_triangle(p, a, b, c)
        _, d_ref = brute_closest(p, a, b, c)
        d = np.linalg.norm(p - q)
        # ours is a point of the triangle, so never farther than the best sample, and
        # never nearer than the sample resolution allows
        assert d <= d_ref + 1e-12
        assert d >= d_ref - 3e-3 * np.linalg.norm(b - a)
        # the point lies on the triangle and on the reported feature
        lam = np.linalg.lstsq(np.column_stack([b - a, c - a]), q - a, rcond=None)[0]
        bary = np.array([1 - lam.sum(), lam[0], lam[1]])
        assert np.linalg.norm(a * bary[0] + b * bary[1] + c * bary[2] - q) < 1e-9
        assert bary.min() > -1e-9
        if feature == T.FACE:
            assert bary.min() > -1e-12
        elif feature < T.VERTEX_0:
            k = feature - T.EDGE_0
            assert abs(bary[(k + 2) % 3]) < 1e-9  # opposite vertex has zero weight
        else:
            assert abs(bary[feature - T.VERTEX_0] - 1.0) < 1e-9


def test_closest_point_exact_on_a_sliver():
    # triangle of length 1 and height 1e-9
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.4, 1e-9, 0])
    # above the interior: exact projection
    p = np.array([0.4, 0.5e-9, 2.0])
    q, feature = T.closest_point_on_triangle(p, a, b, c)
    assert feature == T.FACE
    np.testing.assert_allclose(q, [0.4, 0.5e-9, 0.0], rtol=0, atol=1e-18)
    # beside the long edge a-b, below it: the segment point
    p = np.array([0.7, -3e-6, 1e-3])
    q, feature = T.closest_point_on_triangle(p, a, b, c)
    assert feature == T.EDGE_0
    np.testing.assert_allclose(q, [0.7, 0.0, 0.0], rtol=0, atol=1e-18)
    # beyond vertex b
    q, feature = T.closest_point_on_triangle(np.array([1.5, 0.2, 0.1]), a, b, c)
    assert feature == T.VERTEX_0 + 1
    np.testing.assert_array_equal(q, b)


# --- flat tilings vs the analytic plane --------------------------------------------------------


def adversarial_xy(v, f):
    """Points exactly at vertices and edge midpoints and a hair beside edges."""
    v2 = v[:, :2]
    inner = (v2 > 0.2).all(axis=1) & (v2 < 0.8).all(axis=1)
    pts = [v2[inner]]
    mids = 0.5 * (v2[f] + v2[np.roll(f, -1, axis=1)]).reshape(-1, 2)
    mids = mids[((mids > 0.2) & (mids < 0.8)).all(axis=1)]
    pts += [mids, mids + 1e-17, mids - 1e-16]
    return np.vstack(pts)


@pytest.mark.parametrize("name", sorted(TILINGS))
def test_flat_tiling_gives_exactly_the_plane_contact(name):
    v, f = TILINGS[name]
    rng = np.random.default_rng(RNG_SEED + len(name))
    rot = random_rotation(rng)
    origin = rng.normal(size=3)
    topo = T.MeshTopology((v @ rot.T + origin, f))
    assert len(np.unique(topo.patch)) == 1, "a flat tiling is one flat patch"
    plane_normal = rot[:, 2]
    r = 0.05
    xy = np.vstack([rng.uniform(0.1, 0.9, (300, 2)), adversarial_xy(v, f)])
    h = np.concatenate([rng.uniform(0.05 * r, 0.999 * r, len(xy) - 40), np.full(40, 0.5 * r)])
    rng.shuffle(h)
    sides = np.where(rng.uniform(size=len(xy)) < 0.2, -1.0, 1.0)  # two-sided surface
    keys = set()
    for (x, y), hi, s in zip(xy, h, sides, strict=True):
        foot = origin + rot @ np.array([x, y, 0.0])
        center = foot + s * hi * plane_normal
        got = T.sphere_contacts(topo, center, r)
        assert len(got) == 1, (name, x, y, got.to_frame())
        np.testing.assert_allclose(got.point[0], foot, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.normal[0], s * plane_normal, rtol=0, atol=1e-12)
        assert abs(got.overlap[0] - (r - hi)) < 1e-12
        # the contact point lies in the triangle reported
        tri = v[f[got.triangle[0]], :2]
        lam = np.linalg.solve(
            np.column_stack([tri[1] - tri[0], tri[2] - tri[0]]), np.array([x, y]) - tri[0]
        )
        assert min(lam.min(), 1 - lam.sum()) > -1e-6
        keys.add((int(got.key_triangle[0]), int(got.key_feature[0])))
    # one key everywhere on the plane: history never needs handing over
    assert keys == {(int(topo.patch[0]), T.FACE)}


def test_far_sphere_and_sphere_outside_the_tiling_edge():
    v, f = grid_tiling(4)
    topo = T.MeshTopology((v, f))
    assert len(T.sphere_contacts(topo, [0.5, 0.5, 0.2], 0.1)) == 0
    # beyond the mesh border x = 1: one boundary-edge contact, closest point on the border
    got = T.sphere_contacts(topo, [1.03, 0.4, 0.04], 0.1)
    assert len(got) == 1 and got.key_feature[0] in (1, 2, 3)
    np.testing.assert_allclose(got.point[0], [1.0, 0.4, 0.0], atol=1e-15)
    np.testing.assert_allclose(got.normal[0], np.array([0.03, 0, 0.04]) / 0.05, atol=1e-14)
    assert abs(got.overlap[0] - 0.05) < 1e-15


# --- convex box: clip(c, lo, hi) is the exact closest point --------------------------------------


@pytest.mark.parametrize("subdivide", [0, 2])
def test_box_outside_one_contact_at_the_clip_point(subdivide):
    rng = np.random.default_rng(RNG_SEED + subdivide)
    box = trimesh.creation.box(extents=(1.0, 0.6, 0.4))
    for _ in range(subdivide):
        box = box.subdivide()
    rot = random_rotation(rng)
    topo = T.MeshTopology((box.vertices @ rot.T, box.faces))
    lo, hi = np.array([-0.5, -0.3, -0.2]), np.array([0.5, 0.3, 0.2])
    r = 0.1
    counts = {"face": 0, "edge": 0, "vertex": 0}
    for trial in range(600):
        # local coordinates outside the box within reach; every third one near a corner
        x = rng.uniform(lo - 0.08, hi + 0.08)
        if trial % 3 == 0:
            corner = np.where(rng.uniform(size=3) < 0.5, lo, hi)
            x = corner + np.sign(corner) * rng.uniform(-0.02, 0.06, 3)
        if np.all((x > lo) & (x < hi)):
            continue
        q = np.clip(x, lo, hi)
        d = np.linalg.norm(x - q)
        got = T.sphere_contacts(topo, rot @ x, r)
        if d >= r:
            assert len(got) == 0
            continue
        assert len(got) == 1
        np.testing.assert_allclose(got.point[0], rot @ q, atol=1e-12)
        np.testing.assert_allclose(got.normal[0], rot @ ((x - q) / d), atol=1e-10)
        assert abs(got.overlap[0] - (r - d)) < 1e-12
        n_out = int(np.sum((x < lo) | (x > hi)))
        kind = {1: "face", 2: "edge", 3: "vertex"}[n_out]
        feature = got.key_feature[0]
        assert T.FEATURE_NAMES[feature].startswith(kind), (x, T.FEATURE_NAMES[feature])
        counts[kind] += 1
    assert min(counts.values()) > 30  # all three kinds exercised


@pytest.mark.parametrize("shape", ["icosphere", "random_hull"])
def test_convex_polyhedron_one_contact_at_trimesh_nearest_point(shape):
    """Any convex mesh seen from outside: one contact, at the nearest point that trimesh's own
    point-triangle routine finds over all triangles."""
    rng = np.random.default_rng(RNG_SEED + 11)
    if shape == "icosphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    else:
        mesh = trimesh.convex.convex_hull(rng.normal(size=(60, 3)) * [0.6, 0.4, 0.3])
    topo = T.MeshTopology(mesh)
    tris = mesh.triangles
    r = 0.1
    checked = 0
    for _ in range(300):
        t = rng.integers(len(tris))
        u, w = rng.uniform(size=2)
        if u + w > 1:
            u, w = 1 - u, 1 - w
        on = tris[t, 0] + u * (tris[t, 1] - tris[t, 0]) + w * (tris[t, 2] - tris[t, 0])
        x = on + mesh.face_normals[t] * rng.uniform(0, r) + rng.uniform(-r, r, 3)
        if np.all(np.einsum("ij,ij->i", x - tris[:, 0], mesh.face_normals) < 0):
            continue  # inside the convex body
        near = trimesh.triangles.closest_point(tris, np.repeat(x[None], len(tris), axis=0))
        d = np.linalg.norm(near - x, axis=1)
        got = T.sphere_contacts(topo, x, r)
        if d.min() >= r:
            assert len(got) == 0
            continue
        assert len(got) == 1
        np.testing.assert_allclose(got.point[0], near[np.argmin(d)], atol=1e-12)
        assert abs(got.overlap[0] - (r - d.min())) < 1e-12
        checked += 1
    assert checked > 150


def test_box_inside_one_contact_per_wall_in_reach():
    """Concave corners: inside a box each wall within reach is one face contact."""
    rng = np.random.default_rng(RNG_SEED + 7)
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0)).subdivide()
    topo = T.MeshTopology(box)
    r = 0.2
    seen = set()
    for _ in range(300):
        x = rng.uniform(-0.45, 0.45, 3)
        expect = {}
        for d in range(3):
            if x[d] - (-0.5) < r:
                expect[(d, 1.0)] = r - (x[d] + 0.5)
            if 0.5 - x[d] < r:
                expect[(d, -1.0)] = r - (0.5 - x[d])
        got = T.sphere_contacts(topo, x, r)
        assert len(got) == len(expect)
        for k in range(len(got)):
            n = got.normal[k]
            d = int(np.argmax(np.abs(n)))
            s = float(np.sign(n[d]))
            np.testing.assert_allclose(n, s * np.eye(3)[d], atol=1e-14)
            assert abs(got.overlap[k] - expect[(d, s)]) < 1e-14
            assert got.key_feature[k] == T.FACE
        seen.add(len(got))
    assert {1, 2, 3} <= seen  # faces, 90-degree edges and corners met


def test_concave_right_angle_corner_gives_two_faces():
    floor = grid_tiling(5)
    wall_v = floor[0][:, [2, 1, 0]]  # x = 0 wall
    v = np.vstack([floor[0], wall_v])
    f = np.vstack([floor[1], floor[1] + len(floor[0])])
    topo = T.MeshTopology((v, f))  # the shared line x = z = 0 is welded
    assert np.sum(topo.edge_kind == T.EDGE_BOUNDARY) < 4 * 5 * 2
    got = T.sphere_contacts(topo, [0.08, 0.5, 0.09], 0.1)
    assert len(got) == 2
    normals = sorted(map(tuple, np.round(got.normal, 12)))
    assert normals == [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)]
    np.testing.assert_allclose(sorted(got.overlap), [0.01, 0.02], atol=1e-15)


# --- faceted cylinders ------------------------------------------------------------------------


def prism(segments, radius=1.0, length=1.0, invert=False):
    ang = 2 * np.pi * np.arange(segments) / segments
    ring = np.column_stack([np.zeros(segments), radius * np.cos(ang), radius * np.sin(ang)])
    v = np.vstack([ring, ring + [length, 0, 0]])
    f = []
    for i in range(segments):
        j = (i + 1) % segments
        f += [[i, j, segments + j], [i, segments + j, segments + i]]
    f = np.array(f)
    return v, (f[:, ::-1] if invert else f)


def polygon_nearest(yz, segments, radius=1.0):
    ang = 2 * np.pi * np.arange(segments + 1) / segments
    pts = radius * np.column_stack([np.cos(ang), np.sin(ang)])
    best, bq = np.inf, None
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        t = np.clip(np.dot(yz - a, b - a) / np.dot(b - a, b - a), 0, 1)
        q = a + t * (b - a)
        if np.linalg.norm(yz - q) < best:
            best, bq = np.linalg.norm(yz - q), q
    return bq, best


def test_sphere_rolling_around_a_faceted_cylinder_hands_history_over():
    segments, r = 16, 0.1
    topo = T.MeshTopology(prism(segments))
    prev = None
    kinds = set()
    for phi in np.linspace(0, 2 * np.pi, 721):
        yz = (1.0 + 0.05) * np.array([np.cos(phi), np.sin(phi)])
        center = np.array([0.5, *yz])
        got = T.sphere_contacts(topo, center, r)
        q, d = polygon_nearest(yz, segments)
        assert len(got) == 1
        np.testing.assert_allclose(got.point[0], [0.5, *q], atol=1e-12)
        assert abs(got.overlap[0] - (r - d)) < 1e-12
        kinds.add(T.FEATURE_NAMES[got.key_feature[0]][:4])
        keys = np.column_stack([got.key_triangle, got.key_feature])
        if prev is not None:
            src = np.full(1, -7)
            n = T.match_contact_history(
                prev[0],
                prev[1],
                prev[2],
                1,
                keys,
                got.triangle,
                got.point,
                1,
                topo.arrays,
                r,
                src,
            )
            assert n == 1 and src[0] == 0
        prev = (keys, got.triangle, got.point)
    assert kinds == {"face", "edge"}


def test_sphere_inside_a_faceted_tube_gets_one_contact_on_creases():
    """Shallow concave creases (tessellated tube): one contact, the deepest facet's."""
    segments, r = 48, 0.1
    topo = T.MeshTopology(prism(segments, invert=True))
    ang = 2 * np.pi * np.arange(segments) / segments
    half = np.pi / segments
    for phi in np.linspace(0, 2 * np.pi, 500):
        c_yz = (1.0 - 0.095) * np.array([np.cos(phi), np.sin(phi)])
        got = T.sphere_contacts(topo, [0.5, *c_yz], r)
        # reference: the nearest facet line (apothem direction), projection inside the facet
        mid = ang + half
        dist = np.cos(half) - (np.cos(mid) * c_yz[0] + np.sin(mid) * c_yz[1])
        assert len(got) == 1
        assert abs(got.overlap[0] - (r - dist.min())) < 1e-12


def test_result_is_independent_of_candidate_order_and_duplicates():
    rng = np.random.default_rng(RNG_SEED + 3)
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0)).subdivide()
    topo = T.MeshTopology(box)
    for _ in range(50):
        x = rng.uniform(-0.6, 0.6, 3)
        ref = T.sphere_contacts(topo, x, 0.25).to_frame()
        cand = np.concatenate([rng.permutation(topo.n_triangles), rng.integers(0, 12, 5)])
        got = T.sphere_contacts(topo, x, 0.25, cand).to_frame()
        assert (
            ref.sort_values("key_triangle")
            .reset_index(drop=True)
            .equals(got.sort_values("key_triangle").reset_index(drop=True))
        )


# --- the selection rule restated in slow numpy, on a non-convex terrain -------------------------


def reference_contacts(v, f, c, r):
    """The module's selection rule, written independently with trimesh's point-triangle code:
    local minima of the distance to c over the surface (tested by stepping from the closest
    point into every triangle that holds it), one per point, then the 15-degree merge on
    touching triangles keeping the deeper contact. Returns (points, normals, overlaps)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    tris = v[f]
    q = trimesh.triangles.closest_point(tris, np.repeat(c[None], len(tris), axis=0))
    d = np.linalg.norm(c - q, axis=1)
    eps = 1e-7 * r
    groups = []  # [point, distance, triangles holding the point]
    for t in np.flatnonzero(d < r):
        holding = np.flatnonzero(
            np.linalg.norm(
                trimesh.triangles.closest_point(tris, np.repeat(q[t][None], len(tris), axis=0))
                - q[t],
                axis=1,
            )
            < 1e-12
        )
        local_min = True
        for s in holding:
            for target in (*tris[s], tris[s].mean(axis=0)):
                step = target - q[t]
                if np.linalg.norm(step) < 1e-15:
                    continue
                trial = q[t] + eps * step / np.linalg.norm(step)
                if np.linalg.norm(c - trial) < d[t] - 1e-6 * eps:
                    local_min = False
        if not local_min:
            continue
        for g in groups:
            if np.linalg.norm(g[0] - q[t]) < 1e-10:
                break
        else:
            groups.append([q[t], d[t], holding])
    # flat patches and vertex sharing for "touching"
    mesh = trimesh.Trimesh(v, f, process=False)
    adj = mesh.face_adjacency[mesh.face_adjacency_angles < 1e-8]
    graph = coo_matrix((np.ones(len(adj)), (adj[:, 0], adj[:, 1])), shape=(len(f),) * 2)
    patch = connected_components(graph, directed=False)[1]

    def report(g):
        # a face contact is held by one triangle; edge/vertex contacts by their smallest id
        return int(g[2].min())

    def touch(a, b):
        return patch[a] == patch[b] or len(set(f[a]) & set(f[b])) > 0

    normals = [(c - g[0]) / g[1] for g in groups]
    keep = []
    for i, gi in enumerate(groups):
        dominated = False
        for j, gj in enumerate(groups):
            if i != j and np.dot(normals[i], normals[j]) >= T.MERGE_COS and gj[1] < gi[1]:
                if touch(report(gi), report(gj)):
                    dominated = True
        if not dominated:
            keep.append(i)
    return (
        np.array([groups[i][0] for i in keep]).reshape(-1, 3),
        np.array([normals[i] for i in keep]).reshape(-1, 3),
        np.array([r - groups[i][1] for i in keep]),
    )


def terrain(n=8, seed=5):
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n + 1)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    zz = 0.06 * rng.integers(0, 3, xx.shape)
    v = np.column_stack([xx.ravel(), yy.ravel(), zz.ravel()])
    return v, grid_tiling(n)[1]


def test_terrain_contacts_equal_the_rule_restated_in_numpy():
    """Flat terraces, convex and concave creases of many angles, saddles: the kernel gives the
    contacts of the independent numpy statement of the rule, sphere by sphere."""
    v, f = terrain()
    topo = T.MeshTopology((v, f))
    rng = np.random.default_rng(RNG_SEED + 21)
    r = 0.1
    counts = []
    for _ in range(150):
        x, y = rng.uniform(0.15, 0.85, 2)
        tris = v[f]
        near = trimesh.triangles.closest_point(tris, np.repeat([[x, y, 1.0]], len(tris), axis=0))[
            :, 2
        ].max()
        c = np.array([x, y, near + rng.uniform(-0.03, 0.09)])
        got = T.sphere_contacts(topo, c, r)
        pts, nrm, ovl = reference_contacts(v, f, c, r)
        assert len(got) == len(pts), (c, got.to_frame(), pts)
        a, b = np.lexsort(np.round(got.point, 8).T), np.lexsort(np.round(pts, 8).T)
        np.testing.assert_allclose(got.point[a], pts[b], atol=1e-9)
        np.testing.assert_allclose(got.normal[a], nrm[b], atol=1e-7)
        np.testing.assert_allclose(got.overlap[a], ovl[b], atol=1e-9)
        counts.append(len(got))
    assert max(counts) >= 2 and 1 in counts  # single and multiple contacts both met


# --- topology, periodic seam, validation -------------------------------------------------------


def test_topology_of_a_closed_box():
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    topo = T.MeshTopology(box)
    assert (topo.neighbors >= 0).all()
    kinds = np.bincount(topo.edge_kind, minlength=5)
    assert kinds[T.EDGE_FLAT] == 6 and kinds[T.EDGE_CONVEX] == 12  # diagonals and cube edges
    assert len(np.unique(topo.patch)) == 6
    np.testing.assert_allclose(topo.areas.sum(), 6.0)
    counts = np.diff(topo.vertex_triangles_ptr)
    assert counts.sum() == 3 * topo.n_triangles


def test_triangle_soup_is_welded():
    v, f = grid_tiling(3)
    soup_v = v[f].reshape(-1, 3)
    soup_f = np.arange(len(soup_v)).reshape(-1, 3)
    topo = T.MeshTopology((soup_v, soup_f))
    assert len(np.unique(topo.patch)) == 1
    got = T.sphere_contacts(topo, [1 / 3, 1 / 3, 0.05], 0.1)  # above a shared vertex
    assert len(got) == 1 and got.key_feature[0] == T.FACE


def test_periodic_seam_is_an_interior_flat_edge():
    v, f = strip_tiling(10)  # x in [0, 1]
    plain = T.MeshTopology((v, f))
    seam = T.MeshTopology((v, f), periodic=(0, 0.0, 1.0))
    assert np.sum(plain.edge_kind == T.EDGE_BOUNDARY) == 22
    assert np.sum(seam.edge_kind == T.EDGE_BOUNDARY) == 20  # only y = 0 and y = 1 borders
    # contacts tested against the image beyond the seam merge into the single plane contact
    grid = T.candidate_list(np.arange(seam.n_triangles), periodic=(0, 0.0, 1.0))
    out = T.new_contact_buffer(16)
    counts = np.zeros(1, np.int64)
    c = np.array([[0.999, 0.5, 0.05]])
    T.contacts_kernel(c, np.array([0.1]), 0, 1, grid, seam.arrays, out, 16, counts)
    assert counts[0] == 1
    np.testing.assert_allclose(out.point[0], [0.999, 0.5, 0.0], atol=1e-15)


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        ([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [[0, 1, 2]], "finite"),
        ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], "triangle 0 must have non-zero area"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]], "triangle 0"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 1]], "three distinct"),
    ],
)
def test_bad_meshes_are_rejected_naming_the_problem(vertices, faces, message):
    with pytest.raises(ValueError, match=message):
        T.MeshTopology((np.array(vertices, float), np.array(faces)))


def test_periodic_mesh_must_lie_within_its_period():
    v, f = strip_tiling(4)
    with pytest.raises(ValueError, match=r"periodic mesh must lie within \[lo, hi\]"):
        T.MeshTopology((v, f), periodic=(0, 0.0, 0.5))
    with pytest.raises(ValueError, match="periodic hi must be > lo"):
        T.MeshTopology((v, f), periodic=(0, 1.0, 0.0))


def test_bad_sphere_input_is_rejected():
    topo = T.MeshTopology(grid_tiling(2))
    with pytest.raises(ValueError, match="radius must be > 0"):
        T.sphere_contacts(topo, [0, 0, 0], -1.0)
    with pytest.raises(ValueError, match="candidates must be triangle ids"):
        T.sphere_contacts(topo, [0, 0, 0], 1.0, [99])


# --- force histories: tiled plane vs analytic plane ----------------------------------------------


def _contact_force(x, v, w, q, n, overlap, spring, dt, radius):
    """Hertz normal + damping, Mindlin-like linear spring with Coulomb cap (numpy reference)."""
    kn, damping, kt, mu = 1e6, 150.0, 1e4, 0.3
    lever = q - x
    v_rel = v + np.cross(w, lever)
    vn = np.dot(v_rel, n)
    fn = max(kn * overlap**1.5 - damping * vn, 0.0)
    spring = spring - np.dot(spring, n) * n  # rotate into the tangent plane
    spring = spring + (v_rel - vn * n) * dt
    ft = -kt * spring
    if np.linalg.norm(ft) > mu * fn:
        ft *= mu * fn / np.linalg.norm(ft)
        spring = -ft / kt
    force = fn * n + ft
    return force, np.cross(lever, ft), spring


def _roll(contacts_of, steps=4000, dt=1e-4, radius=0.05, frame=None, start=None):
    """Drop a spinning sphere obliquely; return the wall-force history (steps, 3)."""
    rot, origin = frame
    m, inertia = 1.0, 0.4 * 1.0 * radius**2
    x0, v0, w0 = start or ([0.2, 0.3, radius + 0.01], [1.0, 0.3, -0.3], [0.0, 8.0, 0.0])
    x = origin + rot @ np.asarray(x0, float)
    v = rot @ np.asarray(v0, float)
    w = rot @ np.asarray(w0, float)
    g = rot @ np.array([0.0, 0.0, -9.81])
    history = {}  # key -> spring
    forces = np.zeros((steps, 3))
    for k in range(steps):
        f_tot, t_tot = m * g, np.zeros(3)
        new_history = {}
        for key, q, n, overlap, spring in contacts_of(x, radius, history):
            force, torque, spring = _contact_force(x, v, w, q, n, overlap, spring, dt, radius)
            f_tot = f_tot + force
            t_tot = t_tot + torque
            forces[k] += force
            new_history[key] = spring
        history = new_history
        v = v + f_tot / m * dt
        w = w + t_tot / inertia * dt
        x = x + v * dt
    return forces


def _plane_contacts(rot, origin):
    normal = rot[:, 2]

    def contacts(x, radius, history):
        h = np.dot(x - origin, normal)
        if abs(h) >= radius:
            return []
        return [("plane", x - h * normal, normal, radius - h, history.get("plane", np.zeros(3)))]

    return contacts


def _mesh_contacts(topo):
    """Mesh contacts with history carried by match_contact_history (history keyed by index)."""
    last = {"keys": np.zeros((0, 2), np.int64), "tri": np.zeros(0, np.int64),
            "points": np.zeros((0, 3))}  # fmt: skip

    def contacts(x, radius, history):
        got = T.sphere_contacts(topo, x, radius)
        keys = np.column_stack([got.key_triangle, got.key_feature])
        source = np.full(len(got), -1)
        T.match_contact_history(
            last["keys"], last["tri"], last["points"], len(last["tri"]),
            keys, got.triangle, got.point, len(got), topo.arrays, radius, source,
        )  # fmt: skip
        last.update(keys=keys, tri=got.triangle, points=got.point)
        return [
            (j, got.point[j], got.normal[j], got.overlap[j], history.get(source[j], np.zeros(3)))
            for j in range(len(got))
        ]

    return contacts


@pytest.mark.parametrize("name", ["grid", "strips", "fan", "sliver", "delaunay"])
def test_tiled_plane_gives_the_analytic_plane_force_history(name):
    """Drop, bounce, slide and roll across many triangles: same forces as on the plane."""
    rng = np.random.default_rng(RNG_SEED + 99)
    frame = (random_rotation(rng), rng.normal(size=3))
    v, f = TILINGS[name]
    topo = T.MeshTopology((v @ frame[0].T + frame[1], f))
    ref = _roll(_plane_contacts(*frame), frame=frame)
    got = _roll(_mesh_contacts(topo), frame=frame)
    scale = np.abs(ref).max()
    assert np.count_nonzero(np.linalg.norm(ref, axis=1)) > 3000  # mostly in contact
    err = np.abs(got - ref).max() / scale
    assert err < 1e-9, err


def test_sphere_rolling_over_convex_facet_edges_keeps_one_history():
    """Over the top of a 12-sided prism: face -> edge -> face hand-overs give the forces of the
    exact polygonal contact with one continuous tangential spring."""
    segments, radius = 12, 0.05
    topo = T.MeshTopology(prism(segments, length=2.0))
    frame = (np.eye(3), np.zeros(3))

    def exact(x, r, history):
        q2, d = polygon_nearest(x[1:], segments)
        if d >= r:
            return []
        q = np.array([x[0], *q2])
        return [("prism", q, (x - q) / d, r - d, history.get("prism", np.zeros(3)))]

    theta = np.deg2rad(105.0)  # the middle of the facet left of the top vertex (90 deg)
    d0 = np.cos(np.pi / segments) + radius - 0.0005
    start = (
        [1.0, d0 * np.cos(theta), d0 * np.sin(theta)],
        [0.0, 2.0 * np.sin(theta), -2.0 * np.cos(theta)],  # towards the top edge
        [3.0, 0.0, 0.0],
    )
    ref = _roll(exact, frame=frame, start=start, steps=5000)
    got = _roll(_mesh_contacts(topo), frame=frame, start=start, steps=5000)
    assert np.count_nonzero(np.linalg.norm(ref, axis=1)) > 3000
    err = np.abs(got - ref).max() / np.abs(ref).max()
    assert err < 1e-9, err


# --- long random sweeps (pytest -m slow) -------------------------------------------------------


def _batch(topo, centers, radii, periodic=None):
    grid = T.candidate_list(np.arange(topo.n_triangles), periodic=periodic)
    cap = 32
    out = T.new_contact_buffer(cap * len(centers))
    counts = np.zeros(len(centers), np.int64)
    T.contacts_kernel(centers, radii, 0, len(centers), grid, topo.arrays, out, cap, counts)
    assert np.all(counts >= 0)
    return out, counts, cap


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TILINGS))
def test_flat_tilings_random_sweep(name):
    """50,000 random spheres per tiling (random plane orientation): one contact equal to the
    analytic plane's to 1e-12."""
    rng = np.random.default_rng(RNG_SEED + 1000 + len(name))
    v, f = TILINGS[name]
    worst = 0.0
    for _ in range(5):
        rot, origin = random_rotation(rng), rng.normal(size=3) * 10
        topo = T.MeshTopology((v @ rot.T + origin, f))
        n = 10_000
        xy = rng.uniform(0.05, 0.95, (n, 2))
        h = rng.uniform(-0.999, 0.999, n) * 0.05
        foot = origin + np.column_stack([xy, np.zeros(n)]) @ rot.T
        centers = foot + h[:, None] * rot[:, 2]
        out, counts, cap = _batch(topo, centers, np.full(n, 0.05))
        assert np.all(counts == 1)
        first = cap * np.arange(n)
        worst = max(
            worst,
            np.abs(out.point[first] - foot).max(),
            np.abs(out.normal[first] - np.sign(h)[:, None] * rot[:, 2]).max(),
            np.abs(out.overlap[first] - (0.05 - np.abs(h))).max(),
        )
        assert len(set(zip(out.key_triangle[first], out.key_feature[first], strict=True))) == 1
    print(f"{name}: worst deviation from the analytic plane {worst:.2e}")
    assert worst < 1e-12


@pytest.mark.slow
def test_box_random_sweep_against_clip():
    """100,000 spheres around a rotated, subdivided box: one contact at clip(c, lo, hi)."""
    rng = np.random.default_rng(RNG_SEED + 2000)
    box = trimesh.creation.box(extents=(1.0, 0.6, 0.4)).subdivide()
    rot = random_rotation(rng)
    topo = T.MeshTopology((box.vertices @ rot.T, box.faces))
    lo, hi, r = np.array([-0.5, -0.3, -0.2]), np.array([0.5, 0.3, 0.2]), 0.1
    x = rng.uniform(lo - 0.1, hi + 0.1, (100_000, 3))
    x = x[~np.all((x > lo) & (x < hi), axis=1)]
    q = np.clip(x, lo, hi)
    d = np.linalg.norm(x - q, axis=1)
    out, counts, cap = _batch(topo, x @ rot.T, np.full(len(x), r))
    np.testing.assert_array_equal(counts, (d < r).astype(int))
    hit = np.flatnonzero(d < r)
    slot = cap * hit
    err_p = np.abs(out.point[slot] - q[hit] @ rot.T).max()
    err_o = np.abs(out.overlap[slot] - (r - d[hit])).max()
    print(f"box: {len(hit)} contacts, worst point error {err_p:.2e}, overlap error {err_o:.2e}")
    assert err_p < 1e-12 and err_o < 1e-12


@pytest.mark.parametrize("target", ["edge", "vertex"])
def test_sphere_bouncing_off_a_cube_edge_or_vertex_matches_the_exact_box_contact(target):
    """Drop onto a convex edge / vertex of a subdivided cube: forces as from the exact
    sphere-edge / sphere-point contact (closest point clip(c, lo, hi), normal along c - q)."""
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0)).subdivide()
    topo = T.MeshTopology(box)
    lo, hi = -0.5 * np.ones(3), 0.5 * np.ones(3)

    def exact(x, r, history):
        q = np.clip(x, lo, hi)
        d = np.linalg.norm(x - q)
        if d >= r:
            return []
        return [("box", q, (x - q) / d, r - d, history.get("box", np.zeros(3)))]

    radius = 0.05
    if target == "edge":  # above the edge y = z = 0.5, off-centre along x
        start = ([0.1, 0.5 + 0.03, 0.5 + radius], [0.2, 0.0, -0.6], [0.0, 0.0, 0.0])
    else:
        start = ([0.5 + 0.02, 0.5 + 0.03, 0.5 + radius], [0.0, 0.0, -0.6], [0.0, 0.0, 0.0])
    frame = (np.eye(3), np.zeros(3))
    ref = _roll(exact, frame=frame, start=start, steps=1500)
    got = _roll(_mesh_contacts(topo), frame=frame, start=start, steps=1500)
    in_contact = np.linalg.norm(ref, axis=1) > 0
    assert 20 < np.count_nonzero(in_contact) < 1500  # it hits and bounces off
    err = np.abs(got - ref).max() / np.abs(ref).max()
    assert err < 1e-9, err
    # the contact normal is tilted off every face normal: an edge/vertex contact, not a face
    first = np.flatnonzero(in_contact)[0]
    n = ref[first] / np.linalg.norm(ref[first])
    assert np.abs(n).max() < 0.999


def test_batch_history_matching_equals_the_per_sphere_rule():
    """Spheres rolling over a faceted prism, two consecutive steps, slot layout."""
    rng = np.random.default_rng(RNG_SEED + 5)
    topo = T.MeshTopology(prism(10, length=2.0))
    n, r, cap = 400, 0.1, 8
    phi = rng.uniform(0, 2 * np.pi, n)
    x = rng.uniform(0.2, 1.8, n)
    grid = T.candidate_list(np.arange(topo.n_triangles))
    steps = []
    for k in range(2):
        ang = phi + 0.08 * k
        c = np.column_stack([x, 1.05 * np.cos(ang), 1.05 * np.sin(ang)])
        out = T.new_contact_buffer(cap * n)
        counts = np.zeros(n, np.int64)
        T.contacts_kernel(c, np.full(n, r), 0, n, grid, topo.arrays, out, cap, counts)
        steps.append((out, counts))
    (old, oc), (new, nc) = steps
    source = np.full(cap * n, -9)
    matched = T.match_history_kernel(old, oc, new, nc, 0, n, cap, topo.arrays, r, source)
    expect = 0
    for p in range(n):
        s = slice(p * cap, p * cap + oc[p])
        t = slice(p * cap, p * cap + nc[p])
        src = np.full(nc[p], -9)
        expect += T.match_contact_history(
            np.column_stack([old.key_triangle[s], old.key_feature[s]]), old.triangle[s],
            old.point[s], oc[p], np.column_stack([new.key_triangle[t], new.key_feature[t]]),
            new.triangle[t], new.point[t], nc[p], topo.arrays, r, src,
        )  # fmt: skip
        np.testing.assert_array_equal(source[t], np.where(src >= 0, src + p * cap, -1))
    assert matched == expect == nc.sum()  # every contact keeps its history
    keys_changed = np.sum(old.key_triangle[source[source >= 0]] != new.key_triangle[source >= 0])
    assert keys_changed > 10  # hand-overs between features were exercised


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_terrain_random_sweep_against_the_numpy_rule(seed):
    v, f = terrain(n=10, seed=seed)
    topo = T.MeshTopology((v, f))
    rng = np.random.default_rng(seed)
    tris = v[f]
    multi = 0
    for _ in range(1500):
        x, y = rng.uniform(0.1, 0.9, 2)
        top = trimesh.triangles.closest_point(tris, np.repeat([[x, y, 1.0]], len(tris), 0))
        c = np.array([x, y, top[:, 2].max() + rng.uniform(-0.04, 0.09)])
        r = rng.uniform(0.05, 0.15)
        got = T.sphere_contacts(topo, c, r)
        pts, nrm, ovl = reference_contacts(v, f, c, r)
        assert len(got) == len(pts), c
        a, b = np.lexsort(np.round(got.point, 8).T), np.lexsort(np.round(pts, 8).T)
        np.testing.assert_allclose(got.point[a], pts[b], atol=1e-9)
        np.testing.assert_allclose(got.overlap[a], ovl[b], atol=1e-9)
        multi += len(got) > 1
    print(f"terrain seed {seed}: 1500 spheres, {multi} with several contacts")


def test_bounding_spheres_hold_every_point_of_their_triangle_and_touch_a_corner():
    from screwdoe.solver._triangles import bounding_spheres

    rng = np.random.default_rng(7)
    corners = rng.normal(size=(200, 3, 3)) * rng.uniform(1e-3, 1.0, size=(200, 1, 1))
    corners[0] = [[0, 0, 0], [1, 0, 0], [0, 1e-9, 0]]  # a sliver
    bound = bounding_spheres(corners)
    w = rng.dirichlet([1.0, 1.0, 1.0], size=500)
    points = np.einsum("sk,tkc->tsc", w, corners)  # 500 points inside each triangle
    dist = np.linalg.norm(points - bound[:, None, :3], axis=2)
    assert np.all(dist <= bound[:, 3:4] * (1 + 1e-12))
    corner_dist = np.linalg.norm(corners - bound[:, None, :3], axis=2)
    np.testing.assert_allclose(corner_dist.max(axis=1), bound[:, 3], rtol=1e-12)

"""Triangle-mesh topology and sphere-triangle contact geometry for mesh walls.

The engine calls `contacts_kernel` once per step and mesh with the spheres near it (centres in
the mesh's body frame): a mesh is a `MeshArrays` named tuple (built once by `MeshTopology`),
the candidates come from a `MeshGrid` (screwdoe.solver._mesh_bins) and the contacts go into a
preallocated `ContactBuffer`, sphere i in slots i*capacity onwards. The kernel unpacks every
array once per call: in numba, passing a tuple of ~30 arrays into a non-inlined function
costs ~400 ns (reference counting), more than the geometry of a sphere on a floor (~300 ns),
so there is deliberately no per-sphere kernel. Nothing in a kernel allocates or validates;
the Python entry points (`sphere_contacts`, `MeshBins.contacts`) do.

Contact selection rule (one contact per geometric feature actually touched)
---------------------------------------------------------------------------
For a sphere (centre c, radius r) and its candidate triangles:

1. Each triangle gives its closest point q to c and the feature q lies on (face interior,
   edge k, vertex k). It is a *raw* contact if |c - q| < r.
2. A raw contact is kept only if q is a local minimum of the distance to c over the whole
   mesh surface, not just over its own triangle: an edge point must not get closer by stepping
   into any other triangle sharing the edge (n . t_B <= 0 for each neighbour's inward in-plane
   edge normal t_B, n = (c - q)/|c - q|), a vertex must not get closer along any edge leaving it
   (n . e <= 0). This keeps convex edges and vertices and drops every edge/vertex candidate
   of a flat or concave configuration, where a face of a neighbour is closer.
   Exactly flat edges (coplanar neighbours) and vertices all of whose edges are flat never
   give contacts; face tests include points within FACE_TOLERANCE * r outside the triangle,
   so a sphere exactly above a shared edge of a flat region still gets its face contact.
3. Raw contacts are reduced to one per key (below): the larger overlap wins, exact ties go to
   the lexicographically smaller point. Edge and vertex contacts are attributed to the key's
   owner triangle, face contacts to the triangle holding the point.
4. Non-maximum suppression: a contact is dropped if another kept-or-dropped raw contact on a
   touching triangle (same flat patch or sharing a vertex) has a normal within MERGE_ANGLE_DEG
   and higher priority (larger overlap; then face < edge < vertex; then smaller key). This
   merges the two face contacts at a shallow concave crease of a tessellated smooth surface
   (a tube's inside) into one; a 90 degree concave corner keeps two.
   The result is a function of the candidate *set*, independent of its order.

Contact keys and history hand-over
----------------------------------
Every contact has a key (key_triangle, key_feature) naming the geometric feature, not the
triangle that happened to report it:

- face contacts: (owner of the flat patch, FACE). A flat patch is a connected set of coplanar
  triangles joined by flat edges; its owner is its smallest triangle id. A sphere sliding or
  rolling over a flat region tiled by any triangulation keeps one key, so its tangential and
  rolling history carries over with no hand-over at all.
- edge contacts: (smallest id of the triangles sharing the edge, EDGE_0 + local edge index).
- vertex contacts: (smallest id of the triangles at the vertex, VERTEX_0 + local vertex index).

When a contact's key changes (face -> convex edge -> next face of a faceted cylinder; across a
shallow concave crease), `match_contact_history` hands the old history to the new contact:
exact key matches first; then each unmatched new contact takes the nearest unmatched old
contact whose triangle touches its triangle (same patch or a shared vertex) and whose contact
point is within `max_distance`. The engine then rotates the carried spring into the new
tangent plane as it does for any contact.

Periodic meshes (a flight spanning whole pitches) are handled by identifying the vertices on
the two seam faces, so the seam edges are ordinary interior edges (flat where the surface is
flat) and the patch, edge and vertex keys continue across the seam.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
from numba import njit

# --- numerics-tuning constants (why each value) ------------------------------------------------
# Coplanarity of two triangles sharing an edge, measured as a distance (angles are useless for
# slivers, whose normals carry rounding errors of eps * length / height): the apex of the
# smaller triangle lies within FLAT_TOLERANCE * (longest edge) of the larger one's plane, plus
# 16 ulp of the largest coordinate for meshes far from the origin. Flat patches then share one
# contact normal (area-weighted, so accurate to rounding), which makes the face tests of two
# coplanar neighbours exact complements: no sphere position above a flat edge is missed.
FLAT_TOLERANCE = 1e-12
# Face test tolerance, relative to the sphere radius: projections up to this far outside a
# triangle still count as face contacts. Covers rounding at shared edges of flat regions.
FACE_TOLERANCE = 1e-9
# Cone tests for edge and vertex contacts accept n . t <= CONE_TOLERANCE (dimensionless cosine);
# inclusive so a centre on a region boundary is never rejected by every candidate at once.
# Duplicates this admits are removed by the key merge and the suppression step.
CONE_TOLERANCE = 1e-9
# Two contacts on touching triangles whose normals differ by less than this are one physical
# contact (tessellation of a smooth surface). 15 deg treats any circle of >= 24 segments as
# smooth and keeps two contacts in real corners (45 deg and sharper creases).
MERGE_ANGLE_DEG = 15.0
MERGE_COS = float(np.cos(np.deg2rad(MERGE_ANGLE_DEG)))
# Vertices closer than this (relative to the bounding-box diagonal) are welded for topology
# (triangle soups from STL, periodic seam identification).
WELD_TOLERANCE = 1e-9
# Triangles with height / longest edge below this are degenerate (zero area for our purposes).
DEGENERATE_ASPECT = 1e-12

# --- feature codes -----------------------------------------------------------------------------
FACE = 0
EDGE_0 = 1  # edge k joins local vertices k and (k + 1) % 3; code EDGE_0 + k
VERTEX_0 = 4  # code VERTEX_0 + k
_SUPPRESSED = 8  # added to key_feature while suppression runs

FEATURE_NAMES = ("face", "edge0", "edge1", "edge2", "vertex0", "vertex1", "vertex2")

MeshArrays = namedtuple(
    "MeshArrays",
    [
        "vertices",  # (nv, 3) float, m
        "faces",  # (nt, 3) int
        "corners",  # (nt, 3, 3) float: vertex k of triangle t, m (contiguous per triangle)
        "normals",  # (nt, 3) float, unit
        "edge_perp",  # (nt, 3, 3) float: unit in-plane normal of local edge k, into the triangle
        "edge_length",  # (nt, 3) float, m
        "tri_edge",  # (nt, 3) int: global edge of local edge k
        "edge_tri_ptr",  # (ne + 1,) int: CSR into edge_tri / edge_tri_local
        "edge_tri",  # (m,) int: triangles sharing each edge
        "edge_tri_local",  # (m,) int: local edge index in that triangle
        "edge_flat",  # (ne,) bool
        "edge_owner",  # (ne, 2) int: key (triangle, local edge)
        "vertex_canon",  # (nv,) int: welded vertex id
        "vertex_dir_ptr",  # (nv + 1,) int: CSR over welded vertex ids
        "vertex_dir",  # (m, 3) float: unit directions of the edges leaving the vertex
        "vertex_flat",  # (nv,) bool, by welded id
        "vertex_owner",  # (nv, 2) int: key (triangle, local vertex), by welded id
        "patch",  # (nt,) int: owner (smallest triangle id) of the flat patch
        "bound",  # (nt, 4) float: sphere holding the triangle (centroid, radius), m
    ],
)

ContactBuffer = namedtuple(
    "ContactBuffer",
    [
        "particle",  # (m,) int (filled by batch drivers)
        "triangle",  # (m,) int: triangle holding the contact point
        "key_triangle",  # (m,) int
        "key_feature",  # (m,) int
        "point",  # (m, 3) float: contact point on the wall, m (in the sphere's frame/image)
        "normal",  # (m, 3) float: unit, from the wall towards the sphere centre
        "overlap",  # (m,) float, m
    ],
)


def new_contact_buffer(capacity: int) -> ContactBuffer:
    """Allocate an empty `ContactBuffer` for `capacity` contacts.

    Parameters
    ----------
    capacity : int
        Number of contact slots (> 0).

    Returns
    -------
    ContactBuffer
        Named tuple of arrays: particle, triangle, key_triangle, key_feature (m,) int;
        point, normal (m, 3) float; overlap (m,) float.
    """
    if int(capacity) <= 0:
        raise ValueError(f"capacity must be > 0, got {capacity}")
    m = int(capacity)
    return ContactBuffer(
        np.full(m, -1, np.int64),
        np.full(m, -1, np.int64),
        np.full(m, -1, np.int64),
        np.full(m, -1, np.int64),
        np.zeros((m, 3)),
        np.zeros((m, 3)),
        np.zeros(m),
    )


# --- topology (Python, built once) ---------------------------------------------------------------


def _component_owner(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Smallest member index of each node's connected component (edges i-j)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    owner = np.full(labels.max() + 1, n, np.int64)
    np.minimum.at(owner, labels, np.arange(n))
    return owner[labels]


def _as_mesh_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    if hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
        vertices, faces = mesh.vertices, mesh.faces
    else:
        try:
            vertices, faces = mesh
        except (TypeError, ValueError):
            raise ValueError(
                "mesh must be a trimesh.Trimesh or a (vertices, faces) pair, "
                f"got {type(mesh).__name__}"
            ) from None
    vertices = np.ascontiguousarray(np.asarray(vertices, dtype=np.float64))
    faces_in = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) == 0:
        raise ValueError(f"vertices must have shape (n, 3) with n > 0, got {vertices.shape}")
    if faces_in.ndim != 2 or faces_in.shape[1] != 3 or len(faces_in) == 0:
        raise ValueError(f"faces must have shape (m, 3) with m > 0, got {faces_in.shape}")
    if not np.issubdtype(faces_in.dtype, np.integer):
        if not np.all(np.mod(faces_in, 1) == 0):
            raise ValueError("faces must hold integer vertex indices, got non-integers")
    faces = np.ascontiguousarray(faces_in.astype(np.int64))
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"vertices must be finite, got {vertices[i].tolist()} at vertex {i}")
    out_of_range = (faces < 0) | (faces >= len(vertices))
    if out_of_range.any():
        t = int(np.flatnonzero(out_of_range.any(axis=1))[0])
        raise ValueError(
            f"faces must index vertices 0..{len(vertices) - 1}, got {faces[t].tolist()} "
            f"in triangle {t}"
        )
    repeated = (
        (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    )
    if repeated.any():
        t = int(np.flatnonzero(repeated)[0])
        raise ValueError(f"triangle {t} must have three distinct vertices, got {faces[t].tolist()}")
    return vertices, faces


def _weld(vertices: np.ndarray, tol: float, periodic) -> np.ndarray:
    """Welded vertex ids (smallest original index of each group)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(vertices)
    pairs = [tree.query_pairs(tol, output_type="ndarray")]
    if periodic is not None:
        axis, lo, hi = periodic
        shifted = vertices.copy()
        shifted[:, axis] -= hi - lo
        hits = tree.query_ball_point(shifted, tol)
        lengths = np.array([len(h) for h in hits], dtype=np.int64)
        if lengths.sum():
            i = np.repeat(np.arange(len(vertices)), lengths)
            j = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if len(h)])
            pairs.append(np.stack([i, j], axis=1))
    pairs = np.concatenate(pairs).reshape(-1, 2)
    return _component_owner(len(vertices), pairs[:, 0], pairs[:, 1])


@dataclass(frozen=True, eq=False)
class MeshTopology:
    """Connectivity and contact-selection data of a triangle mesh, built once.

    Parameters
    ----------
    mesh : trimesh.Trimesh or tuple of ((nv, 3) float, (nt, 3) int)
        The wall surface, vertices in m (the mesh's body frame). Triangles are two-sided
        surfaces; a closed mesh is touched from outside as long as particles stay outside.
    periodic : tuple (axis, lo, hi), optional
        The mesh spans the period [lo, hi) (m) along coordinate `axis` (0, 1, 2): vertices on
        the face x_axis = hi are identified with those on x_axis = lo, so the seam is no edge.

    Attributes
    ----------
    vertices : (nv, 3) float
    faces : (nt, 3) int
    normals : (nt, 3) float
        Unit contact normals, oriented by the right-hand rule on each face's vertex order;
        all triangles of a flat patch share one (area-weighted) normal up to orientation.
    areas : (nt,) float, m2
    neighbors : (nt, 3) int
        Triangle across local edge k (k joins local vertices k and k+1), -1 on a boundary,
        -2 on a non-manifold edge (three or more triangles; see `edge_triangles`).
    edges : (ne, 2) int
        Welded vertex ids of each edge.
    edge_triangles_ptr, edge_triangles : (ne + 1,) int, (m,) int
        CSR: triangles sharing edge e are edge_triangles[ptr[e]:ptr[e + 1]].
    edge_kind : (ne,) int
        EDGE_BOUNDARY, EDGE_FLAT, EDGE_CONVEX, EDGE_CONCAVE, EDGE_NONMANIFOLD; convex/concave
        are relative to the normals' side (meaningful for consistently wound meshes).
    vertex_triangles_ptr, vertex_triangles : (nv + 1,) int, (m,) int
        CSR vertex-to-triangle incidence over welded vertex ids.
    vertex_flat : (nv,) bool
        Welded vertex whose every edge is flat (interior of a flat region).
    patch : (nt,) int
        Flat patch owner (smallest triangle id of the coplanar connected region).
    arrays : MeshArrays
        The named tuple the @njit kernels take.

    Raises
    ------
    ValueError
        Non-finite vertices, bad face indices, repeated vertices in a face, zero-area triangles,
        a bad `periodic` spec.
    """

    mesh: object = field(repr=False)
    periodic: tuple | None = None
    vertices: np.ndarray = field(init=False, repr=False)
    faces: np.ndarray = field(init=False, repr=False)
    normals: np.ndarray = field(init=False, repr=False)
    areas: np.ndarray = field(init=False, repr=False)
    neighbors: np.ndarray = field(init=False, repr=False)
    edges: np.ndarray = field(init=False, repr=False)
    edge_triangles_ptr: np.ndarray = field(init=False, repr=False)
    edge_triangles: np.ndarray = field(init=False, repr=False)
    edge_kind: np.ndarray = field(init=False, repr=False)
    vertex_triangles_ptr: np.ndarray = field(init=False, repr=False)
    vertex_triangles: np.ndarray = field(init=False, repr=False)
    vertex_flat: np.ndarray = field(init=False, repr=False)
    patch: np.ndarray = field(init=False, repr=False)
    arrays: MeshArrays = field(init=False, repr=False)

    def __post_init__(self) -> None:
        vertices, faces = _as_mesh_arrays(self.mesh)
        periodic = _check_periodic(self.periodic)
        object.__setattr__(self, "periodic", periodic)
        nt, nv = len(faces), len(vertices)
        a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
        cross = np.cross(b - a, c - a)
        double_area = np.linalg.norm(cross, axis=1)
        corners = np.stack([a, b, c], axis=1)  # (nt, 3 corners, 3)
        edge_vec = np.roll(corners, -1, axis=1) - corners  # edge k: corner k -> k+1
        edge_len = np.linalg.norm(edge_vec, axis=2)
        longest = edge_len.max(axis=1)
        bad = ~(double_area > DEGENERATE_ASPECT * longest**2)
        if bad.any():
            t = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"triangle {t} must have non-zero area (height/length >= {DEGENERATE_ASPECT}), "
                f"got area {0.5 * double_area[t]:.3g} m2 for vertices {faces[t].tolist()}"
            )
        normals = cross / double_area[:, None]
        # inward in-plane unit normal of edge k: n x e_k points into the triangle
        perp = np.cross(normals[:, None, :], edge_vec)
        perp /= np.linalg.norm(perp, axis=2)[:, :, None]

        diag = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
        if periodic is not None:
            diag = max(diag, periodic[2] - periodic[1])
        weld_tol = WELD_TOLERANCE * max(diag, 1e-300)
        if periodic is not None:
            axis, plo, phi = periodic
            lo_v, hi_v = vertices[:, axis].min(), vertices[:, axis].max()
            if lo_v < plo - weld_tol or hi_v > phi + weld_tol:
                raise ValueError(
                    f"periodic mesh must lie within [lo, hi] = [{plo}, {phi}] m along axis "
                    f"{axis}, got {lo_v}..{hi_v}"
                )
        canon = _weld(vertices, weld_tol, periodic)
        cf = canon[faces]  # welded ids per corner

        # edges over welded ids
        ekeys = np.sort(np.stack([cf, np.roll(cf, -1, axis=1)], axis=2), axis=2).reshape(-1, 2)
        uniq, inverse = np.unique(ekeys, axis=0, return_inverse=True)
        inverse = inverse.reshape(nt, 3)
        ne = len(uniq)
        order = np.argsort(inverse.ravel(), kind="stable")
        counts = np.bincount(inverse.ravel(), minlength=ne)
        edge_ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        edge_tri = (order // 3).astype(np.int64)
        edge_tri_local = (order % 3).astype(np.int64)
        if np.any(uniq[:, 0] == uniq[:, 1]):
            e = int(np.flatnonzero(uniq[:, 0] == uniq[:, 1])[0])
            t = int(edge_tri[edge_ptr[e]])
            raise ValueError(
                f"triangle {t} must not have an edge shorter than the weld tolerance "
                f"({WELD_TOLERANCE * diag:.3g} m), got vertices {faces[t].tolist()}"
            )

        neighbors = np.full((nt, 3), -1, np.int64)
        edge_owner = np.stack([edge_tri[edge_ptr[:-1]], edge_tri_local[edge_ptr[:-1]]], axis=1)
        edge_kind = np.full(ne, EDGE_BOUNDARY, np.int64)
        edge_kind[counts > 2] = EDGE_NONMANIFOLD
        many = np.repeat(counts > 2, counts)
        neighbors[edge_tri[many], edge_tri_local[many]] = -2
        two = np.flatnonzero(counts == 2)
        t0, t1 = edge_tri[edge_ptr[two]], edge_tri[edge_ptr[two] + 1]
        k0, k1 = edge_tri_local[edge_ptr[two]], edge_tri_local[edge_ptr[two] + 1]
        neighbors[t0, k0], neighbors[t1, k1] = t1, t0
        continuing = np.einsum("ij,ij->i", perp[t0, k0], perp[t1, k1]) < 0.0
        big_first = double_area[t0] >= double_area[t1]
        t_big, t_small = np.where(big_first, t0, t1), np.where(big_first, t1, t0)
        k_small = np.where(big_first, k1, k0)
        apex = vertices[faces[t_small, (k_small + 2) % 3]] - vertices[faces[t_small, k_small]]
        deviation = np.abs(np.einsum("ij,ij->i", apex, normals[t_big]))
        scale = np.maximum(longest[t0], longest[t1])
        tol = FLAT_TOLERANCE * scale + 16 * np.finfo(float).eps * np.abs(vertices).max()
        flat = (deviation <= tol) & continuing
        opposite = vertices[faces[t1, (k1 + 2) % 3]] - vertices[faces[t1, k1]]
        below = np.einsum("ij,ij->i", opposite, normals[t0]) < 0.0
        edge_kind[two] = np.where(flat, EDGE_FLAT, np.where(below, EDGE_CONVEX, EDGE_CONCAVE))
        edge_flat = edge_kind == EDGE_FLAT
        patch = _component_owner(nt, t0[flat], t1[flat])
        # one contact normal per flat patch: area-weighted, oriented like each triangle
        largest = np.full(nt, -1, np.int64)
        order_area = np.argsort(double_area, kind="stable")
        largest[patch[order_area]] = order_area  # last write = largest area
        ref = normals[largest[patch]]
        sign = np.where(np.einsum("ij,ij->i", normals, ref) < 0.0, -1.0, 1.0)
        summed = np.zeros((nt, 3))
        np.add.at(summed, patch, sign[:, None] * cross)
        patch_normal = summed[patch] / np.linalg.norm(summed[patch], axis=1)[:, None]
        normals = sign[:, None] * patch_normal
        perp = np.cross(normals[:, None, :], edge_vec)
        perp /= np.linalg.norm(perp, axis=2)[:, :, None]

        # vertices (welded ids)
        corner_ids = cf.ravel()
        vorder = np.argsort(corner_ids, kind="stable")
        vcounts = np.bincount(corner_ids, minlength=nv)
        vptr = np.concatenate([[0], np.cumsum(vcounts)]).astype(np.int64)
        vtri = (vorder // 3).astype(np.int64)
        vloc = (vorder % 3).astype(np.int64)
        vertex_owner = np.full((nv, 2), -1, np.int64)
        has = vcounts > 0
        vertex_owner[has, 0] = vtri[vptr[:-1][has]]
        vertex_owner[has, 1] = vloc[vptr[:-1][has]]
        # two edge directions per incident corner: to the next and to the previous corner
        dirs = np.empty((len(vorder), 2, 3))
        dirs[:, 0] = edge_vec[vtri, vloc]
        dirs[:, 1] = -edge_vec[vtri, (vloc + 2) % 3]
        dirs /= np.linalg.norm(dirs, axis=2)[:, :, None]
        vertex_dir = np.ascontiguousarray(dirs.reshape(-1, 3))
        vertex_dir_ptr = 2 * vptr
        # a welded vertex is flat if every edge at it is flat
        vertex_flat = has.copy()
        corner_flat = edge_flat[inverse] & edge_flat[np.roll(inverse, 1, axis=1)]
        vertex_flat[cf[~corner_flat]] = False

        set_ = object.__setattr__
        set_(self, "vertices", vertices)
        set_(self, "faces", faces)
        set_(self, "normals", normals)
        set_(self, "areas", 0.5 * double_area)
        set_(self, "neighbors", neighbors)
        set_(self, "edges", uniq.astype(np.int64))
        set_(self, "edge_triangles_ptr", edge_ptr)
        set_(self, "edge_triangles", edge_tri)
        set_(self, "edge_kind", edge_kind)
        set_(self, "vertex_triangles_ptr", vptr)
        set_(self, "vertex_triangles", vtri)
        set_(self, "vertex_flat", vertex_flat)
        set_(self, "patch", patch)
        set_(
            self,
            "arrays",
            MeshArrays(
                vertices,
                faces,
                np.ascontiguousarray(corners),
                np.ascontiguousarray(normals),
                np.ascontiguousarray(perp),
                np.ascontiguousarray(edge_len),
                np.ascontiguousarray(inverse.astype(np.int64)),
                edge_ptr,
                edge_tri,
                edge_tri_local,
                edge_flat,
                edge_owner,
                canon.astype(np.int64),
                vertex_dir_ptr.astype(np.int64),
                vertex_dir,
                vertex_flat,
                vertex_owner,
                patch,
                bounding_spheres(corners),
            ),
        )

    @property
    def n_triangles(self) -> int:
        """Number of triangles."""
        return len(self.faces)

    def to_frame(self):
        """Per-triangle table: area, normal components, patch owner, neighbours."""
        import pandas as pd

        return pd.DataFrame(
            {
                "area": self.areas,
                "normal_x": self.normals[:, 0],
                "normal_y": self.normals[:, 1],
                "normal_z": self.normals[:, 2],
                "patch": self.patch,
                "neighbor_0": self.neighbors[:, 0],
                "neighbor_1": self.neighbors[:, 1],
                "neighbor_2": self.neighbors[:, 2],
            }
        ).rename_axis("triangle")


EDGE_BOUNDARY = 0
EDGE_FLAT = 1
EDGE_CONVEX = 2
EDGE_CONCAVE = 3
EDGE_NONMANIFOLD = 4


def _check_periodic(periodic):
    if periodic is None:
        return None
    try:
        axis, lo, hi = periodic
    except (TypeError, ValueError):
        raise ValueError(f"periodic must be (axis, lo, hi), got {periodic!r}") from None
    if axis not in (0, 1, 2):
        raise ValueError(f"periodic axis must be 0, 1 or 2, got {axis!r}")
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ValueError(f"periodic hi must be > lo ({lo} m), got {hi}")
    return (int(axis), lo, hi)


# --- kernels ---------------------------------------------------------------------------------


def bounding_spheres(corners: np.ndarray) -> np.ndarray:
    """(nt, 4): each triangle's centroid and the largest centroid-corner distance, m (a sphere
    holding the triangle: the contact query skips triangles whose sphere the particle cannot
    reach)."""
    centroid = corners.mean(axis=1)
    radius = np.sqrt(((corners - centroid[:, None, :]) ** 2).sum(axis=2)).max(axis=1)
    return np.ascontiguousarray(np.column_stack([centroid, radius]))


@njit(cache=True)
def _closest_point_xyz(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz, nx, ny, nz, tol_len):
    """Closest point of triangle abc (unit normal n) to p: (qx, qy, qz, feature). Scalars only.

    Voronoi regions as in Ericson (Real-Time Collision Detection, 5.1.5), decided with
    predicates that stay exact for slivers: the face region by the sign of the distance of p's
    projection to each edge line ((e_k x (p - v_k)) . n, scaled by |e_k| only), the boundary
    regions by the nearest clamped segment point. A projection up to tol_len (m) outside the
    triangle still counts as the face.
    """
    inside = True
    for k in range(3):
        if k == 0:
            v0x, v0y, v0z, v1x, v1y, v1z = ax, ay, az, bx, by, bz
        elif k == 1:
            v0x, v0y, v0z, v1x, v1y, v1z = bx, by, bz, cx, cy, cz
        else:
            v0x, v0y, v0z, v1x, v1y, v1z = cx, cy, cz, ax, ay, az
        ex, ey, ez = v1x - v0x, v1y - v0y, v1z - v0z
        wx, wy, wz = px - v0x, py - v0y, pz - v0z
        s = (ey * wz - ez * wy) * nx + (ez * wx - ex * wz) * ny + (ex * wy - ey * wx) * nz
        if s < 0.0:
            if tol_len <= 0.0 or s < -tol_len * np.sqrt(ex * ex + ey * ey + ez * ez):
                inside = False
                break
    if inside:
        h = (px - ax) * nx + (py - ay) * ny + (pz - az) * nz
        return px - h * nx, py - h * ny, pz - h * nz, FACE
    best = np.inf
    qx = qy = qz = 0.0
    feature = FACE
    for k in range(3):
        if k == 0:
            v0x, v0y, v0z, v1x, v1y, v1z = ax, ay, az, bx, by, bz
        elif k == 1:
            v0x, v0y, v0z, v1x, v1y, v1z = bx, by, bz, cx, cy, cz
        else:
            v0x, v0y, v0z, v1x, v1y, v1z = cx, cy, cz, ax, ay, az
        ex, ey, ez = v1x - v0x, v1y - v0y, v1z - v0z
        t = ((px - v0x) * ex + (py - v0y) * ey + (pz - v0z) * ez) / (ex * ex + ey * ey + ez * ez)
        if t <= 0.0:
            sx, sy, sz, f = v0x, v0y, v0z, VERTEX_0 + k
        elif t >= 1.0:
            sx, sy, sz, f = v1x, v1y, v1z, VERTEX_0 + (k + 1) % 3
        else:
            sx, sy, sz, f = v0x + t * ex, v0y + t * ey, v0z + t * ez, EDGE_0 + k
        dx, dy, dz = px - sx, py - sy, pz - sz
        d2 = dx * dx + dy * dy + dz * dz
        if d2 < best:
            best = d2
            qx, qy, qz, feature = sx, sy, sz, f
    return qx, qy, qz, feature


@njit(cache=True)
def closest_point_on_triangle(p, a, b, c):
    """Closest point of triangle abc to point p, and the feature it lies on.

    Parameters
    ----------
    p, a, b, c : (3,) float
        Query point and triangle vertices, m. The triangle must have non-zero area.

    Returns
    -------
    point : (3,) float
        The closest point, m.
    feature : int
        FACE (0, interior), EDGE_0 + k (edge from vertex k to k+1), or VERTEX_0 + k.
    """
    nx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1])
    ny = (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2])
    nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    norm = np.sqrt(nx * nx + ny * ny + nz * nz)
    qx, qy, qz, feature = _closest_point_xyz(
        p[0], p[1], p[2], a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2],
        nx / norm, ny / norm, nz / norm, 0.0,
    )  # fmt: skip
    q = np.empty(3)
    q[0], q[1], q[2] = qx, qy, qz
    return q, feature


@njit(cache=True)
def _rank(feature):
    if feature == FACE:
        return 0
    if feature < VERTEX_0:
        return 1
    return 2


@njit(cache=True)
def _beats(ov_i, f_i, kt_i, t_i, ov_j, f_j, kt_j, t_j):
    """Priority of raw contact i over j: overlap, face < edge < vertex, key, triangle."""
    if ov_i != ov_j:
        return ov_i > ov_j
    ri, rj = _rank(f_i), _rank(f_j)
    if ri != rj:
        return ri < rj
    if kt_i != kt_j:
        return kt_i < kt_j
    if f_i != f_j:
        return f_i < f_j
    return t_i < t_j


@njit(cache=True)
def triangles_touch(mesh, t0, t1):
    """True if triangles t0 and t1 are the same, in one flat patch, or share a (welded) vertex."""
    return _touch(mesh.patch, mesh.vertex_canon, mesh.faces, t0, t1)


@njit(cache=True)
def _touch(patch, canon, faces, t0, t1):
    if t0 == t1 or patch[t0] == patch[t1]:
        return True
    for i in range(3):
        vi = canon[faces[t0, i]]
        for j in range(3):
            if vi == canon[faces[t1, j]]:
                return True
    return False


@njit(cache=True, error_model="numpy")
def contacts_kernel(positions, radii, begin, end, grid, mesh, out, capacity, counts):
    """Contacts of many spheres with one binned mesh, by the module's selection rule.

    This is the hot path: every array is unpacked once per call, so the per-sphere cost is
    the geometry alone. Call it once per step per mesh with the spheres near that mesh.

    Parameters
    ----------
    positions : (n, 3) float
        Sphere centres in the mesh's body frame, m.
    radii : (n,) float
        Sphere radii, m, each <= grid.reach.
    begin, end : int
        Spheres begin .. end - 1 are processed (chunks for prange callers).
    grid : MeshGrid (screwdoe.solver._mesh_bins) or any named tuple with its fields
    mesh : MeshArrays
    out : ContactBuffer
        At least end * capacity slots; sphere i uses slots i*capacity .. +counts[i]-1, with
        out.particle = i.
    capacity : int
        Raw-contact slots per sphere.
    counts : (>= n,) int
        Output: contacts of each sphere, or -1 where `capacity` was too small.

    Returns
    -------
    int
        Total number of contacts (spheres with overflow count 0 here).
    """
    none = np.zeros(0, np.int64)
    return _contacts(positions, radii, begin, end, grid, mesh, out, capacity, counts, False,
                     none, none, none, none)  # fmt: skip


@njit(cache=True, error_model="numpy")
def list_contacts_kernel(positions, radii, begin, end, grid, mesh, out, capacity, counts,
                         row_lo, row_hi, list_tri, list_shift):  # fmt: skip
    """`contacts_kernel` with each sphere's candidates from a neighbour list instead of its
    grid cell: sphere i tests entries row_lo[i] .. row_hi[i] - 1 of ``list_tri`` (triangle ids)
    and ``list_shift`` (periodic image, in whole periods along ``grid.periodic_axis``; 0 if the
    mesh is not periodic). With the same candidates in the cell walk's order (by image, then
    ascending triangle id) it gives the same contacts in the same slots."""
    return _contacts(positions, radii, begin, end, grid, mesh, out, capacity, counts, True,
                     row_lo, row_hi, list_tri, list_shift)  # fmt: skip


@njit(cache=True, error_model="numpy")
def _contacts(positions, radii, begin, end, grid, mesh, out, capacity, counts, listed, row_lo,
              row_hi, list_tri, list_shift):  # fmt: skip
    """The body of `contacts_kernel` (``listed`` False: candidates from the grid cell of each
    image) and `list_contacts_kernel` (``listed`` True)."""
    lo = grid.lo
    inv_h = 1.0 / grid.cell_size
    dims = grid.dims
    cell_ptr = grid.cell_ptr
    cell_tri = grid.cell_tri
    axis = grid.periodic_axis
    period = grid.period_hi - grid.period_lo
    plo = grid.period_lo
    corners = mesh.corners
    normals = mesh.normals
    edge_perp = mesh.edge_perp
    tri_edge = mesh.tri_edge
    edge_tri_ptr = mesh.edge_tri_ptr
    edge_tri = mesh.edge_tri
    edge_tri_local = mesh.edge_tri_local
    edge_flat = mesh.edge_flat
    edge_owner = mesh.edge_owner
    vertex_canon = mesh.vertex_canon
    faces = mesh.faces
    vertex_dir_ptr = mesh.vertex_dir_ptr
    vertex_dir = mesh.vertex_dir
    vertex_flat = mesh.vertex_flat
    vertex_owner = mesh.vertex_owner
    patch = mesh.patch
    bound = mesh.bound
    o_particle = out.particle
    o_tri = out.triangle
    o_ktri = out.key_triangle
    o_kfeat = out.key_feature
    o_point = out.point
    o_normal = out.normal
    o_overlap = out.overlap
    n_images = 1 if axis < 0 else 3
    total = 0
    for i in range(begin, end):
        cx0, cy0, cz0 = positions[i, 0], positions[i, 1], positions[i, 2]
        radius = radii[i]
        tol_len = FACE_TOLERANCE * radius
        start = i * capacity
        count = 0
        first = 0
        if axis >= 0:
            c_axis = cx0 if axis == 0 else (cy0 if axis == 1 else cz0)
            first = -int(np.floor((c_axis - plo) / period)) - 1
        for m in range(1 if listed else n_images):
            shift = (first + m) * period if n_images == 3 else 0.0
            sx = shift if axis == 0 else 0.0
            sy = shift if axis == 1 else 0.0
            sz = shift if axis == 2 else 0.0
            px, py, pz = cx0 + sx, cy0 + sy, cz0 + sz
            if listed:
                s_lo, s_hi = row_lo[i], row_hi[i]
            else:
                ix = int(np.floor((px - lo[0]) * inv_h))
                iy = int(np.floor((py - lo[1]) * inv_h))
                iz = int(np.floor((pz - lo[2]) * inv_h))
                if ix < 0 or iy < 0 or iz < 0 or ix >= dims[0] or iy >= dims[1] or iz >= dims[2]:
                    continue
                cell = (ix * dims[1] + iy) * dims[2] + iz
                s_lo, s_hi = cell_ptr[cell], cell_ptr[cell + 1]
            for s in range(s_lo, s_hi):
                if listed:
                    tri = list_tri[s]
                    if n_images == 3:
                        shift = list_shift[s] * period
                        sx = shift if axis == 0 else 0.0
                        sy = shift if axis == 1 else 0.0
                        sz = shift if axis == 2 else 0.0
                        px, py, pz = cx0 + sx, cy0 + sy, cz0 + sz
                else:
                    tri = cell_tri[s]
                nx, ny, nz = normals[tri, 0], normals[tri, 1], normals[tri, 2]
                ax, ay, az = corners[tri, 0, 0], corners[tri, 0, 1], corners[tri, 0, 2]
                h = (px - ax) * nx + (py - ay) * ny + (pz - az) * nz
                if abs(h) >= radius:
                    continue
                # no point of the triangle (or of its face tolerance band) within the radius
                bx, by, bz = px - bound[tri, 0], py - bound[tri, 1], pz - bound[tri, 2]
                far = radius + bound[tri, 3] + tol_len
                if bx * bx + by * by + bz * bz >= far * far:
                    continue
                qx, qy, qz, feature = _closest_point_xyz(
                    px, py, pz, ax, ay, az,
                    corners[tri, 1, 0], corners[tri, 1, 1], corners[tri, 1, 2],
                    corners[tri, 2, 0], corners[tri, 2, 1], corners[tri, 2, 2],
                    nx, ny, nz, tol_len,
                )  # fmt: skip
                if feature == FACE:
                    dist = abs(h)
                    sgn = 1.0 if h >= 0.0 else -1.0
                    ux, uy, uz = sgn * nx, sgn * ny, sgn * nz
                    key_tri = patch[tri]
                    key_feat = FACE
                    report = tri
                else:
                    dx, dy, dz = px - qx, py - qy, pz - qz
                    dist = np.sqrt(dx * dx + dy * dy + dz * dz)
                    if dist >= radius:
                        continue
                    if dist > 0.0:
                        ux, uy, uz = dx / dist, dy / dist, dz / dist
                    else:
                        ux, uy, uz = nx, ny, nz
                    rejected = False
                    if feature < VERTEX_0:
                        e = tri_edge[tri, feature - EDGE_0]
                        if edge_flat[e]:
                            continue
                        for q in range(edge_tri_ptr[e], edge_tri_ptr[e + 1]):
                            t2 = edge_tri[q]
                            if t2 == tri:
                                continue
                            k2 = edge_tri_local[q]
                            dot = (
                                ux * edge_perp[t2, k2, 0]
                                + uy * edge_perp[t2, k2, 1]
                                + uz * edge_perp[t2, k2, 2]
                            )
                            if dot > CONE_TOLERANCE:
                                rejected = True
                                break
                        key_tri = edge_owner[e, 0]
                        key_feat = EDGE_0 + edge_owner[e, 1]
                    else:
                        v = vertex_canon[faces[tri, feature - VERTEX_0]]
                        if vertex_flat[v]:
                            continue
                        for q in range(vertex_dir_ptr[v], vertex_dir_ptr[v + 1]):
                            dot = (
                                ux * vertex_dir[q, 0]
                                + uy * vertex_dir[q, 1]
                                + uz * vertex_dir[q, 2]
                            )
                            if dot > CONE_TOLERANCE:
                                rejected = True
                                break
                        key_tri = vertex_owner[v, 0]
                        key_feat = VERTEX_0 + vertex_owner[v, 1]
                    if rejected:
                        continue
                    report = key_tri  # edges and vertices belong to their owner triangle
                overlap = radius - dist
                rx, ry, rz = qx - sx, qy - sy, qz - sz  # back next to the sphere
                # one raw contact per key: larger overlap, then the smaller point
                slot = -1
                for j in range(start, start + count):
                    if o_ktri[j] == key_tri and o_kfeat[j] == key_feat:
                        slot = j
                        break
                if slot < 0:
                    if count >= capacity:
                        count = -1
                        break
                    slot = start + count
                    count += 1
                else:
                    so = o_overlap[slot]
                    if so > overlap:
                        continue
                    if so == overlap and (o_point[slot, 0], o_point[slot, 1], o_point[slot, 2]) <= (
                        rx,
                        ry,
                        rz,
                    ):
                        continue
                o_particle[slot] = i
                o_tri[slot] = report
                o_ktri[slot] = key_tri
                o_kfeat[slot] = key_feat
                o_point[slot, 0] = rx
                o_point[slot, 1] = ry
                o_point[slot, 2] = rz
                o_normal[slot, 0] = ux
                o_normal[slot, 1] = uy
                o_normal[slot, 2] = uz
                o_overlap[slot] = overlap
            if count < 0:
                break
        if count > 1:
            # suppression: drop a contact beaten by a near-parallel one on a touching triangle
            end = start + count
            for a in range(start, end):
                for b in range(start, end):
                    if a == b:
                        continue
                    dot = (
                        o_normal[a, 0] * o_normal[b, 0]
                        + o_normal[a, 1] * o_normal[b, 1]
                        + o_normal[a, 2] * o_normal[b, 2]
                    )
                    if dot < MERGE_COS:
                        continue
                    fa, fb = o_kfeat[a] % _SUPPRESSED, o_kfeat[b] % _SUPPRESSED
                    if not _beats(o_overlap[b], fb, o_ktri[b], o_tri[b],
                                  o_overlap[a], fa, o_ktri[a], o_tri[a]):  # fmt: skip
                        continue
                    if _touch(patch, vertex_canon, faces, o_tri[a], o_tri[b]):
                        o_kfeat[a] += _SUPPRESSED
                        break
            kept = start
            for a in range(start, end):
                if o_kfeat[a] >= _SUPPRESSED:
                    continue
                if kept != a:
                    o_particle[kept] = o_particle[a]
                    o_tri[kept] = o_tri[a]
                    o_ktri[kept] = o_ktri[a]
                    o_kfeat[kept] = o_kfeat[a]
                    for d in range(3):
                        o_point[kept, d] = o_point[a, d]
                        o_normal[kept, d] = o_normal[a, d]
                    o_overlap[kept] = o_overlap[a]
                kept += 1
            count = kept - start
        counts[i] = count
        if count > 0:
            total += count
    return total


_AllCandidates = namedtuple(
    "_AllCandidates",
    ["lo", "cell_size", "dims", "cell_ptr", "cell_tri", "reach", "periodic_axis", "period_lo",
     "period_hi"],
)  # fmt: skip


def candidate_list(candidates, periodic=None) -> _AllCandidates:
    """A one-cell 'grid' for `contacts_kernel` giving the same triangles to every point.

    Parameters
    ----------
    candidates : (k,) int
        Triangle ids (brute force: all of them).
    periodic : tuple (axis, lo, hi), optional
        Also test the sphere's images one period either side.
    """
    cand = np.ascontiguousarray(np.asarray(candidates, dtype=np.int64).reshape(-1))
    axis, plo, phi = (-1, 0.0, 0.0) if periodic is None else _check_periodic(periodic)
    return _AllCandidates(
        np.full(3, -1e300), 1e301, np.ones(3, np.int64), np.array([0, len(cand)], np.int64),
        cand, np.inf, axis, plo, phi,
    )  # fmt: skip


@njit(cache=True)
def match_contact_history(
    old_keys,
    old_triangles,
    old_points,
    n_old,
    new_keys,
    new_triangles,
    new_points,
    n_new,
    mesh,
    max_distance,
    source,
):
    """Which old contact's history each new contact of one sphere with one mesh inherits.

    Parameters
    ----------
    old_keys, new_keys : (m, 2) int
        (key_triangle, key_feature) of the previous and current contacts.
    old_triangles, new_triangles : (m,) int
        Triangles holding the contact points.
    old_points, new_points : (m, 3) float
        Contact points, m.
    n_old, n_new : int
    mesh : MeshArrays
    max_distance : float
        Largest contact-point displacement for a hand-over between different keys, m
        (e.g. the particle radius).
    source : (>= n_new,) int
        Output: index of the old contact whose history new contact j takes, or -1 (new
        contact, fresh history).

    Returns
    -------
    int
        Number of new contacts that inherited a history.

    Notes
    -----
    Exact key matches first; then, for each unmatched new contact in order, the nearest
    unmatched old contact on a touching triangle (`triangles_touch`) within `max_distance`.
    Each old contact is handed over at most once.
    """
    matched = 0
    for j in range(n_new):
        source[j] = -1
    for j in range(n_new):
        for i in range(n_old):
            if old_keys[i, 0] == new_keys[j, 0] and old_keys[i, 1] == new_keys[j, 1]:
                source[j] = i
                matched += 1
                break
    for j in range(n_new):
        if source[j] >= 0:
            continue
        best = -1
        best_d2 = max_distance * max_distance
        for i in range(n_old):
            taken = False
            for jj in range(n_new):
                if source[jj] == i:
                    taken = True
                    break
            if taken:
                continue
            dx = old_points[i, 0] - new_points[j, 0]
            dy = old_points[i, 1] - new_points[j, 1]
            dz = old_points[i, 2] - new_points[j, 2]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 <= best_d2 and triangles_touch(mesh, old_triangles[i], new_triangles[j]):
                if best < 0 or d2 < best_d2:
                    best = i
                    best_d2 = d2
        if best >= 0:
            source[j] = best
            matched += 1
    return matched


# --- Python wrappers -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MeshContacts:
    """Sphere-mesh contacts as flat arrays, one row per contact.

    Attributes
    ----------
    particle, triangle, key_triangle, key_feature : (m,) int
        Sphere index, triangle holding the contact point, and the history key.
    point : (m, 3) float
        Contact point on the wall, m (next to the sphere, also for periodic images).
    normal : (m, 3) float
        Unit normal from the wall towards the sphere centre.
    overlap : (m,) float
        r - |c - point|, m (> 0).
    """

    particle: np.ndarray
    triangle: np.ndarray
    key_triangle: np.ndarray
    key_feature: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    overlap: np.ndarray

    @classmethod
    def from_buffer(cls, out: ContactBuffer, n: int) -> MeshContacts:
        """Copy the first `n` rows of a `ContactBuffer`."""
        return cls(*(np.array(a[:n]) for a in out))

    def __len__(self) -> int:
        return len(self.overlap)

    def to_dict(self) -> dict:
        """Column name -> list, with point/normal split into _x/_y/_z columns."""
        return {k: v.tolist() for k, v in self.to_frame().items()}

    def to_frame(self):
        """DataFrame with one row per contact; `feature` holds the readable key feature."""
        import pandas as pd

        return pd.DataFrame(
            {
                "particle": self.particle,
                "triangle": self.triangle,
                "key_triangle": self.key_triangle,
                "key_feature": self.key_feature,
                "feature": [FEATURE_NAMES[f] for f in self.key_feature],
                "point_x": self.point[:, 0],
                "point_y": self.point[:, 1],
                "point_z": self.point[:, 2],
                "normal_x": self.normal[:, 0],
                "normal_y": self.normal[:, 1],
                "normal_z": self.normal[:, 2],
                "overlap": self.overlap,
            }
        )


def sphere_contacts(
    topology: MeshTopology, center, radius: float, candidates=None, *, capacity: int = 64
) -> MeshContacts:
    """Contacts of one sphere with a mesh by the module's selection rule (validating wrapper).

    Parameters
    ----------
    topology : MeshTopology
    center : (3,) float
        Sphere centre in the mesh's body frame, m.
    radius : float
        Sphere radius, m (> 0).
    candidates : (k,) int, optional
        Triangles to test; all triangles if omitted (brute force).
    capacity : int
        Raw-contact slots; raised automatically when exceeded.

    Returns
    -------
    MeshContacts
        With particle = 0.

    Raises
    ------
    ValueError
        Non-finite centre, radius <= 0, candidate ids out of range.
    """
    c = np.asarray(center, dtype=np.float64).reshape(-1)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"center must be 3 finite numbers, got {np.asarray(center).tolist()}")
    if not (np.isfinite(radius) and radius > 0.0):
        raise ValueError(f"radius must be > 0, got {radius}")
    if candidates is None:
        cand = np.arange(topology.n_triangles, dtype=np.int64)
    else:
        cand = np.ascontiguousarray(np.asarray(candidates, dtype=np.int64).reshape(-1))
        if cand.size and (cand.min() < 0 or cand.max() >= topology.n_triangles):
            raise ValueError(
                f"candidates must be triangle ids 0..{topology.n_triangles - 1}, "
                f"got {int(cand.min())}..{int(cand.max())}"
            )
    grid = candidate_list(cand)
    positions = c.reshape(1, 3)
    radii = np.array([float(radius)])
    counts = np.zeros(1, np.int64)
    while True:
        out = new_contact_buffer(capacity)
        contacts_kernel(positions, radii, 0, 1, grid, topology.arrays, out, capacity, counts)
        n = int(counts[0])
        if n >= 0:
            return MeshContacts.from_buffer(out, n)
        capacity *= 2


@njit(cache=True, error_model="numpy")
def match_history_kernel(old, old_counts, new, new_counts, begin, end, capacity, mesh,
                         max_distance, source):  # fmt: skip
    """`match_contact_history` for many spheres in the slot layout of `contacts_kernel`.

    Parameters
    ----------
    old, new : ContactBuffer
        Previous and current contacts; sphere i in slots i*capacity .. + count - 1 of each
        (the engine permutes `old` with its particles when it re-sorts them).
    old_counts, new_counts : (n,) int
    begin, end : int
        Spheres processed.
    capacity : int
    mesh : MeshArrays
    max_distance : float
        Largest contact-point displacement for a hand-over between different keys, m.
    source : (>= end * capacity,) int
        Output: for each current slot, the previous slot whose history it takes, or -1.

    Returns
    -------
    int
        Number of current contacts that inherited a history.
    """
    o_kt, o_kf, o_tri, o_pt = old.key_triangle, old.key_feature, old.triangle, old.point
    n_kt, n_kf, n_tri, n_pt = new.key_triangle, new.key_feature, new.triangle, new.point
    patch, canon, faces = mesh.patch, mesh.vertex_canon, mesh.faces
    max_d2 = max_distance * max_distance
    matched = 0
    for p in range(begin, end):
        s0 = p * capacity
        n_old = max(old_counts[p], 0)
        n_new = max(new_counts[p], 0)
        for j in range(s0, s0 + n_new):
            source[j] = -1
            for i in range(s0, s0 + n_old):
                if o_kt[i] == n_kt[j] and o_kf[i] == n_kf[j]:
                    source[j] = i
                    matched += 1
                    break
        for j in range(s0, s0 + n_new):
            if source[j] >= 0:
                continue
            best = -1
            best_d2 = max_d2
            for i in range(s0, s0 + n_old):
                taken = False
                for jj in range(s0, s0 + n_new):
                    if source[jj] == i:
                        taken = True
                        break
                if taken:
                    continue
                dx = o_pt[i, 0] - n_pt[j, 0]
                dy = o_pt[i, 1] - n_pt[j, 1]
                dz = o_pt[i, 2] - n_pt[j, 2]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 <= best_d2 and _touch(patch, canon, faces, o_tri[i], n_tri[j]):
                    if best < 0 or d2 < best_d2:
                        best = i
                        best_d2 = d2
            if best >= 0:
                source[j] = best
                matched += 1
    return matched

"""Wall fields against analytic references: a block dragged over a plate (shear intensity
mu N v / A, seed 004 eq. 4), eq. 5 mean forces, Archard k W / H, nodal force conservation, and
race-free per-thread accumulation under prange."""

import numba
import numpy as np
import pandas as pd
import pytest
from numba import njit, prange

from screwdoe.solver import _triangles as T
from screwdoe.solver import _wall_fields as W
from screwdoe.solver import materials

EYE = np.eye(3)  # a static wall: body and world frames agree
UP = np.array([0.0, 0.0, 1.0])


def plate(n=8, size=0.2):
    x = np.linspace(0.0, size, n + 1)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    idx = np.arange(len(v)).reshape(n + 1, n + 1)
    f = [
        q
        for i in range(n)
        for j in range(n)
        for q in ([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1]],
                  [idx[i, j], idx[i + 1, j + 1], idx[i, j + 1]])
    ]  # fmt: skip
    return v, np.array(f)


def containing_triangle(v, f, p):
    """Independent point location: barycentric coordinates in 2-D."""
    a, b, c = v[f, :2].transpose(1, 0, 2)
    m = np.stack([b - a, c - a], axis=2)  # (nt, 2, 2)
    lam = np.linalg.solve(m, (p[:2] - a)[:, :, None])[:, :, 0]
    inside = (lam.min(axis=1) >= -1e-12) & (lam.sum(axis=1) <= 1 + 1e-12)
    return int(np.flatnonzero(inside)[0])


def test_block_dragged_over_a_plate_has_shear_intensity_mu_n_v_over_a():
    v, f = plate()
    topo = T.MeshTopology((v, f))
    mu, speed, radius, dt, steps = 0.3, 0.1, 0.005, 1e-3, 400
    gx, gy = np.meshgrid(np.linspace(0.03, 0.06, 4), np.linspace(0.05, 0.15, 4))
    start = np.column_stack([gx.ravel(), gy.ravel(), np.full(16, 0.99 * radius)])
    load = np.linspace(1.0, 2.5, 16)  # N, normal load per particle
    vel = np.array([speed, 0.0, 0.0])
    buffers = W.new_wall_field_buffers(len(f))
    ref_shear = np.zeros(len(f))
    ref_impulse = np.zeros((len(f), 3))
    ref_moment = np.zeros((len(f), 3))
    for k in range(steps):
        for i in range(16):
            c = start[i] + vel * (k * dt)
            got = T.sphere_contacts(topo, c, radius)
            assert len(got) == 1
            fn = -load[i] * got.normal[0]  # particle presses on the wall
            ft = mu * load[i] * vel / speed  # friction drags the wall along
            moment = np.cross(got.point[0], fn + ft)  # about the wall's origin (0, 0, 0)
            W.accumulate_wall_contact(
                buffers, 0, got.triangle[0], got.normal[0], fn + ft, vel, moment, EYE, dt, k == 0
            )
            t_ref = containing_triangle(v, f, got.point[0])
            ref_shear[t_ref] += mu * load[i] * speed * dt
            ref_impulse[t_ref] += (fn + ft) * dt
            ref_moment[t_ref] += moment * dt
    window = steps * dt
    frame = W.wall_fields_frame(topo.areas, buffers, window)
    plate_area = 0.2 * 0.2
    intensity = (frame.shear_intensity * frame.area).sum() / plate_area
    expected = mu * load.sum() * speed / plate_area
    assert abs(intensity / expected - 1) < 1e-12
    # where the work went, triangle by triangle, against independent point location
    np.testing.assert_allclose(frame.shear_work, ref_shear, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        frame[["mean_force_x", "mean_force_y", "mean_force_z"]].to_numpy(),
        ref_impulse / window,
        rtol=1e-12,
        atol=1e-15,
    )
    np.testing.assert_allclose(
        frame[["mean_moment_x", "mean_moment_y", "mean_moment_z"]].to_numpy(),
        ref_moment / window,
        rtol=1e-12,
        atol=1e-15,
    )
    total = frame[["mean_force_x", "mean_force_y", "mean_force_z"]].sum().to_numpy()
    np.testing.assert_allclose(total, [mu * load.sum(), 0.0, -load.sum()], rtol=1e-12)
    assert frame.normal_work.abs().max() == 0.0  # sliding at constant height: no normal work
    assert frame.contacts.sum() == 16
    np.testing.assert_allclose(frame.contact_time.sum(), 16 * window, rtol=1e-12)
    assert (frame.shear_work > 0).sum() > 8  # the block crossed many triangles


def test_archard_wear_is_k_w_over_h_with_documented_steel_defaults():
    buffers = W.new_wall_field_buffers(3)
    buffers.shear_work[0] = [1.0, 2.0, 0.0]
    areas = np.array([0.5, 0.25, 1.0])
    frame = W.wall_fields_frame(areas, buffers, 2.0)
    k, h = materials.STEEL_ARCHARD_WEAR_COEFFICIENT, materials.STEEL_HARDNESS
    assert (k, h) == (7e-3, 186.0 * 9.80665e6)  # Archard & Hirst (1956), mild steel
    np.testing.assert_allclose(frame.archard_wear, k * np.array([1.0, 2.0, 0.0]) / h)
    np.testing.assert_allclose(frame.archard_depth, frame.archard_wear / areas)
    np.testing.assert_allclose(frame.shear_intensity, [1.0, 4.0, 0.0])  # W / (A * window)
    custom = W.wall_fields_frame(areas, buffers, 2.0, wear_coefficient=1e-4, hardness=5e9)
    np.testing.assert_allclose(custom.archard_wear, 1e-4 * np.array([1.0, 2.0, 0.0]) / 5e9)
    assert list(frame.columns) == list(W.FIELD_COLUMNS)


def test_normal_work_is_the_work_of_the_normal_force():
    # a contact loading at 0.2 m/s then unloading at 0.2 m/s: |F v| dt both ways
    buffers = W.new_wall_field_buffers(1)
    dt = 1e-4
    expected = 0.0
    for k in range(200):
        force = np.array([0.0, 0.0, -50.0 * (k if k < 100 else 200 - k)])
        vel = np.array([0.0, 0.0, -0.2 if k < 100 else 0.2])
        W.accumulate_wall_contact(buffers, 0, 0, UP, force, vel, np.zeros(3), EYE, dt, k == 0)
        expected += abs(force[2] * vel[2]) * dt
    frame = W.wall_fields_frame([1.0], buffers, 0.02)
    assert abs(frame.normal_work[0] - expected) < 1e-12 * expected
    assert frame.shear_work[0] == 0.0


@njit(parallel=True)
def _parallel_accumulate(buffers, tri, nrm, force, vel, dt, mo, rot):
    for i in prange(len(tri)):
        W.accumulate_wall_contact(
            buffers, numba.get_thread_id(), tri[i], nrm[i], force[i], vel[i], mo[i], rot, dt,
            i % 3 == 0,
        )  # fmt: skip


def test_per_thread_buffers_accumulate_without_races_and_reduce_exactly():
    rng = np.random.default_rng(7)
    n, nt = 20000, 50
    tri = rng.integers(0, nt, n)
    nrm, force, vel, mo = rng.normal(size=(4, n, 3))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    ft = force - np.einsum("ij,ij->i", force, nrm)[:, None] * nrm
    serial = W.new_wall_field_buffers(nt)
    for i in range(n):
        W.accumulate_wall_contact(
            serial, 0, tri[i], nrm[i], force[i], vel[i], mo[i], EYE, 1e-5, i % 3 == 0
        )
    threads = numba.config.NUMBA_NUM_THREADS
    parallel = W.new_wall_field_buffers(nt, threads)
    _parallel_accumulate(parallel, tri, nrm, force, vel, 1e-5, mo, EYE)
    a = W.wall_fields_frame(np.ones(nt), serial, 1.0)
    b = W.wall_fields_frame(np.ones(nt), parallel, 1.0)
    pd.testing.assert_frame_equal(a, b, rtol=1e-12, atol=1e-15)
    # reference without the kernels: numpy scatter-add
    ref = np.zeros(nt)
    np.add.at(ref, tri, np.abs(np.einsum("ij,ij->i", ft, vel)) * 1e-5)
    np.testing.assert_allclose(a.shear_work, ref, rtol=1e-12)
    ref_moment = np.zeros((nt, 3))
    np.add.at(ref_moment, tri, mo * 1e-5)
    np.testing.assert_allclose(
        a[["mean_moment_x", "mean_moment_y", "mean_moment_z"]].to_numpy(), ref_moment, rtol=1e-12
    )
    assert a.contacts.sum() == len(range(0, n, 3))
    W.reset_wall_field_buffers(parallel)
    assert all(np.all(arr == 0) for arr in parallel)


def test_a_rotating_wall_keeps_impulse_and_moment_in_its_body_frame():
    """A wall turned by R: the world-frame force F and moment M are stored as R^T F, R^T M;
    the work terms do not depend on the frame."""
    angle = 0.7
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # about z, body -> world
    normal = np.array([0.0, 0.0, 1.0])
    force = np.array([2.0, -1.0, -5.0])
    vel = np.array([0.3, 0.4, -0.1])
    moment = np.array([0.01, 0.02, -0.03])
    turned = W.new_wall_field_buffers(1)
    still = W.new_wall_field_buffers(1)
    W.accumulate_wall_contact(turned, 0, 0, normal, force, vel, moment, rot, 1e-3, True)
    W.accumulate_wall_contact(still, 0, 0, normal, force, vel, moment, EYE, 1e-3, True)
    np.testing.assert_allclose(turned.impulse[0, 0], rot.T @ force * 1e-3, rtol=1e-14)
    np.testing.assert_allclose(turned.moment[0, 0], rot.T @ moment * 1e-3, rtol=1e-14)
    np.testing.assert_allclose(still.impulse[0, 0], force * 1e-3, rtol=1e-14)
    assert turned.normal_work[0, 0] == pytest.approx(abs(force[2] * vel[2]) * 1e-3, rel=1e-14)
    assert turned.shear_work[0, 0] == pytest.approx(abs(force[:2] @ vel[:2]) * 1e-3, rel=1e-14)
    assert turned.normal_work[0, 0] == still.normal_work[0, 0]
    assert turned.contacts[0, 0] == 1 and turned.contact_time[0, 0] == 1e-3


def test_nodal_forces_split_each_triangle_force_in_thirds(tmp_path):
    rng = np.random.default_rng(11)
    v, f = plate(3)
    force = rng.normal(size=(len(f), 3))
    nodal = W.nodal_forces(v, f, force)
    ref = np.zeros((len(v), 3))
    for t, tri in enumerate(f):
        for vert in tri:
            ref[vert] += force[t] / 3
    np.testing.assert_allclose(nodal[["fx", "fy", "fz"]].to_numpy(), ref, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(nodal[["fx", "fy", "fz"]].sum().to_numpy(), force.sum(axis=0))
    np.testing.assert_array_equal(nodal[["x", "y", "z"]].to_numpy(), v)
    path = W.write_nodal_forces_csv(tmp_path / "nodal.csv", v, f, force)
    back = pd.read_csv(path, index_col="vertex")
    pd.testing.assert_frame_equal(back.astype(float), nodal, check_exact=True)


def test_bad_input_is_rejected():
    buffers = W.new_wall_field_buffers(2)
    with pytest.raises(ValueError, match="window must be > 0"):
        W.wall_fields_frame([1.0, 1.0], buffers, 0.0)
    with pytest.raises(ValueError, match=r"areas must have shape \(2,\)"):
        W.wall_fields_frame([1.0], buffers, 1.0)
    with pytest.raises(ValueError, match="areas must be > 0, got 0.0 for triangle 1"):
        W.wall_fields_frame([1.0, 0.0], buffers, 1.0)
    with pytest.raises(ValueError, match="hardness must be > 0"):
        W.wall_fields_frame([1.0, 1.0], buffers, 1.0, hardness=-1.0)
    with pytest.raises(ValueError, match="n_threads must be > 0"):
        W.new_wall_field_buffers(2, 0)
    with pytest.raises(ValueError, match=r"mean_force must have shape \(1, 3\)"):
        W.nodal_forces(np.zeros((3, 3)), [[0, 1, 2]], np.zeros((2, 3)))

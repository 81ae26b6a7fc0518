"""The meshes' neighbour lists: while `mesh_lists_expired` is False, the contacts found from a
particle's list are exactly those the grid-cell walk finds (an independent candidate source),
for a rotating screw and a periodic one; beyond the criterion the lists miss contacts. (A
helicoid turned about its axis moves little, so the test of the criterion's rotation part is on
its arithmetic.)"""

from __future__ import annotations

import numpy as np
import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.solver import Interaction, Material, Simulation, config
from screwdoe.solver._mesh_bins import axis_rotation
from screwdoe.solver._mesh_kernels import build_mesh_lists, mesh_lists_expired
from screwdoe.solver._triangles import contacts_kernel, list_contacts_kernel, new_contact_buffer

R = 0.0024  # m, fine's parcel at seed 004's centre point
OMEGA = 20.94  # rad/s, 200 rpm
SCREW = ScrewConveyor(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=0.165
)


def _screw_sim(periodic: bool, n: int, seed: int):
    """A simulation with the screw (whole or one periodic pitch) turning about x and ``n``
    spheres spread over the channel, many of them within reach of the flight and shaft."""
    rng = np.random.default_rng(seed)
    materials = [
        Material("grain", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3),
        Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3),
    ]
    pairs = {
        ("grain", "grain"): Interaction(restitution=0.5, friction=0.5),
        ("grain", "steel"): Interaction(restitution=0.5, friction=0.5),
    }
    if periodic:
        mesh = SCREW.periodic_screw_surface(1)
        period = {"x": (0.0, SCREW.pitch)}
        sim = Simulation(materials, pairs, gravity=(0, 0, -9.81), periodic=period)
        x = rng.uniform(0.0, SCREW.pitch, n)
    else:
        mesh = SCREW.screw_mesh
        sim = Simulation(materials, pairs, gravity=(0, 0, -9.81))
        x = rng.uniform(0.0, SCREW.length, n)
    r = rng.uniform(0.5 * SCREW.shaft_diameter, 0.5 * SCREW.screw_diameter + R, n)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    pos = np.column_stack([x, r * np.cos(phi), r * np.sin(phi)])
    sim.add_particles(pos, R, "grain")
    sim.add_mesh(mesh, "steel", axis=(1, 0, 0), origin=(0, 0, 0), angular_velocity=OMEGA)
    sim._rebuild()  # the lists are built at the positions of the rebuild
    return sim


def _contacts(sim, positions, angle, source):
    """Per sphere the sorted (key triangle, key feature, overlap) of its contacts with the
    screw turned to ``angle``, candidates from the lists or from the grid cells."""
    data = sim._meshes._data
    ms, mesh = data.meshes, data.triangles
    spec = sim._meshes.specs[0]
    rot = np.empty((3, 3))
    axis_rotation(spec.axis, angle, rot)
    body = positions @ rot  # world -> body for a rotation about the origin
    radii = np.full(len(body), R + ms.contact_range[0])
    cap = 16
    out = new_contact_buffer(len(body) * cap)
    counts = np.zeros(len(body), np.int64)
    grid = spec.bins.grid
    if source == "lists":
        n = ms.list_n[0]
        lo, hi = ms.list_ptr[:n], ms.list_ptr[1 : n + 1]  # one mesh: nm = 1
        list_contacts_kernel(body, radii, 0, len(body), grid, mesh, out, cap, counts, lo, hi,
                             ms.list_tri, ms.list_shift)  # fmt: skip
    else:
        contacts_kernel(body, radii, 0, len(body), grid, mesh, out, cap, counts)
    assert (counts >= 0).all()
    return [
        sorted(
            (int(out.key_triangle[j]), int(out.key_feature[j]), round(float(out.overlap[j]), 15))
            for j in range(i * cap, i * cap + counts[i])
        )
        for i in range(len(body))
    ]


def _moved(sim, seed, budget):
    """Positions displaced by random vectors of length ``budget`` (m) from the rebuild's."""
    rng = np.random.default_rng(seed)
    step = rng.normal(size=sim._xref.shape)
    step *= budget / np.linalg.norm(step, axis=1)[:, None]
    return sim._xref + step


@pytest.mark.parametrize("periodic", [False, True])
def test_lists_find_every_contact_of_the_cell_walk_within_their_validity(periodic):
    sim = _screw_sim(periodic, n=3000, seed=1)
    ms = sim._meshes._data.meshes
    skin = ms.list_skin[0]
    assert skin == pytest.approx(config.MESH_LIST_SKIN_FACTOR * sim._skin)
    angle0 = ms.list_angle[0]
    rho = ms.list_rho[0]
    # half the margin in displacement, just under the other half in rotation
    turn = 0.499 * skin / rho
    moved = _moved(sim, seed=2, budget=0.5 * skin)
    ms.angle[0] = angle0 + turn
    assert not mesh_lists_expired(ms, (0.5 * skin) ** 2)
    by_list = _contacts(sim, moved, angle0 + turn, "lists")
    by_cell = _contacts(sim, moved, angle0 + turn, "cells")
    touching = sum(1 for c in by_cell if c)
    assert touching > 100  # the comparison covers many contacts
    assert by_list == by_cell


def test_lists_miss_contacts_beyond_their_validity_and_say_so():
    sim = _screw_sim(False, n=3000, seed=3)
    ms = sim._meshes._data.meshes
    skin = ms.list_skin[0]
    angle = ms.list_angle[0]
    moved = _moved(sim, seed=4, budget=3.0 * skin)  # three margins from the rebuild's positions
    assert mesh_lists_expired(ms, (3.0 * skin) ** 2)
    by_list = _contacts(sim, moved, angle, "lists")
    by_cell = _contacts(sim, moved, angle, "cells")
    missed = sum(len(set(c) - set(b)) for c, b in zip(by_cell, by_list, strict=True))
    assert missed > 0


def test_expiry_is_displacement_plus_rotation_times_the_axis_distance():
    sim = _screw_sim(False, n=200, seed=4)
    ms = sim._meshes._data.meshes
    skin, rho = ms.list_skin[0], ms.list_rho[0]
    # the largest distance from the axis of a point within reach: the tip radius + the reach
    assert rho == pytest.approx(0.5 * SCREW.screw_diameter + sim._meshes.specs[0].bins.reach,
                                rel=1e-3)  # fmt: skip
    d = 0.3 * skin
    ms.angle[0] = ms.list_angle[0] + 0.69 * skin / rho
    assert not mesh_lists_expired(ms, d * d)
    ms.angle[0] = ms.list_angle[0] - 0.71 * skin / rho  # either sense of rotation
    assert mesh_lists_expired(ms, d * d)
    ms.angle[0] = ms.list_angle[0]
    assert not mesh_lists_expired(ms, (0.99 * skin) ** 2)
    assert mesh_lists_expired(ms, (1.01 * skin) ** 2)


def test_a_build_that_outgrows_its_first_guess_gives_the_same_lists():
    sim = _screw_sim(False, n=3000, seed=5)
    data = sim._meshes._data
    n_slots = sim._wkey.shape[0] // sim._pos.shape[0]
    args = (data.meshes, data.triangles, sim._xref, sim._rad, sim._wkey, sim._whist, n_slots)
    roomy, entries = build_mesh_lists(*args, 10 * data.meshes.list_tri.shape[0])
    tight, entries_tight = build_mesh_lists(*args, 0)  # the smallest first guess: 1,024 entries
    assert entries > 1024 * int(data.meshes.n_chunks[0])  # so the tight build had to grow
    assert entries_tight == entries
    np.testing.assert_array_equal(tight.list_ptr, roomy.list_ptr)
    np.testing.assert_array_equal(tight.list_tri, roomy.list_tri)
    np.testing.assert_array_equal(tight.list_shift, roomy.list_shift)

"""The full-mode inlet: checks, placement in the hopper column, top-up arithmetic, and a hopper
run that conserves mass exactly and carries the column's overburden."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from screwdoe.geometry import Hopper, ScrewConveyor
from screwdoe.solver import _conveyor_fill, _conveyor_inlet
from screwdoe.solver.conveyor import simulate_conveyor

SEED004_CENTRE = dict(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=1.0
)


def _conveyor(**kw) -> ScrewConveyor:
    return ScrewConveyor(**{**SEED004_CENTRE, **kw})


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("chute", None, None, "full"), "inlet must be one of hopper, flooded, fed, got 'chute'"),
        (("hopper", 0.1, None, "full"), "feed_rate must not be given with inlet 'hopper'"),
        (("fed", None, None, "full"), "inlet 'fed' needs a feed_rate in kg/s, got none"),
        (("flooded", None, Hopper(head=0.1), "full"), "hopper applies only to inlet 'hopper'"),
        (("hopper", None, None, "periodic"), "apply only to mode 'full', got mode 'periodic'"),
    ],
)
def test_contradicting_inlet_inputs_are_refused(args, message):
    with pytest.raises(ValueError, match=message):
        _conveyor_inlet.check_inlet(*args)


def test_inlet_defaults_keep_the_old_meaning():
    assert _conveyor_inlet.check_inlet(None, None, None, "full") == "flooded"
    assert _conveyor_inlet.check_inlet(None, 0.2, None, "full") == "fed"
    assert _conveyor_inlet.check_inlet(None, None, None, "periodic") == "flooded"


def test_simulate_refuses_a_hopper_that_misses_the_inlet_pitch():
    with pytest.raises(ValueError, match="hopper start must be < the pitch"):
        simulate_conveyor(
            _conveyor(), "alumina-abrasive", speed_rpm=200, mode="full", fidelity="smoke",
            inlet="hopper", hopper=Hopper(head=0.1, start=0.09),
        )  # fmt: skip


def test_default_ledge_keeps_walls_a_parcel_clear_of_the_rim():
    conveyor = _conveyor()
    d = 0.0155
    ledge = _conveyor_inlet.default_ledge(conveyor, d)
    gap_at_wall = conveyor.housing_radius + ledge - conveyor.screw_radius
    assert gap_at_wall == pytest.approx(
        (1 + _conveyor_inlet.LEDGE_MARGIN) * _conveyor_inlet.LEDGE_PARCELS * d
    )
    # a parcel that fits the clearance alone still gets a ledge: two side by side do not fit
    assert _conveyor_inlet.default_ledge(conveyor, 0.8 * conveyor.clearance) == pytest.approx(
        (2.2 * 0.8 - 1.0) * conveyor.clearance
    )
    assert _conveyor_inlet.default_ledge(conveyor, 0.45 * conveyor.clearance) == 0.0
    assert _conveyor_inlet.default_ledge(_conveyor(housing="u-trough"), d) == 0.0


def test_column_placement_is_inside_the_column_and_overlap_free():
    conveyor = _conveyor()
    hop = Hopper(head=0.1, ledge=0.011).resolved(conveyor)
    rng = np.random.default_rng(3)
    radii = np.array([0.006, 0.0045])
    pos, phase = _conveyor_inlet.place_in_column(
        conveyor, hop, 150, radii, [0.5, 0.5], angle=0.3, rng=rng,
        existing_positions=np.zeros((0, 3)), existing_radii=np.zeros(0),
    )  # fmt: skip
    assert pos.shape[0] == 150
    r = radii[phase]
    # inside the column's walls and below its top, clear of the tube and the flight
    assert (pos[:, 0] - r >= hop.start - 1e-12).all() and (pos[:, 0] + r <= hop.end).all()
    assert (np.abs(pos[:, 1]) + r <= hop.half_span).all() and (pos[:, 2] + r <= hop.top).all()
    beside = np.abs(pos[:, 1]) > 0.5 * hop.width
    assert (pos[beside, 2] - r[beside] >= hop.edge_height).all()
    assert (_conveyor_fill.flight_distance(pos, conveyor, 0.3, r) >= r).all()
    # lowest first: what was placed is the bottom of the column, nothing left below it
    assert pos[:, 2].max() < hop.edge_height + 0.6 * (hop.top - hop.edge_height)
    gaps = np.linalg.norm(pos[:, None] - pos[None], axis=2) - (r[:, None] + r[None])
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > 0.0


def test_inlet_feed_books_what_each_inlet_wants():
    hopper = _conveyor_inlet.InletFeed("hopper", 2.0, 5.0, None)
    assert hopper.wanted(1.5, 4.0, 0.01) == (pytest.approx(0.5), pytest.approx(1.0))
    assert hopper.wanted(2.5, 6.0, 0.01) == (0.0, 0.0)
    flooded = _conveyor_inlet.InletFeed("flooded", 2.0, 0.0, None)
    assert flooded.wanted(0.5, 3.0, 0.01) == (pytest.approx(1.5), 0.0)
    fed = _conveyor_inlet.InletFeed("fed", 2.0, 0.0, 10.0)
    assert fed.wanted(0.0, 0.0, 0.05) == (pytest.approx(0.5), 0.0)  # 10 kg/s x 0.05 s
    fed.delivered(0.3)
    assert fed.wanted(1.9, 0.0, 0.05) == (pytest.approx(0.1), 0.0)  # capped by the room
    assert fed.owed == pytest.approx(0.7)
    drawdown = _conveyor_inlet.InletFeed("hopper", 2.0, 5.0, None, refill=False)
    assert drawdown.wanted(0.0, 0.0, 0.01) == (pytest.approx(2.0), pytest.approx(5.0))
    assert drawdown.wanted(0.0, 0.0, 0.01) == (0.0, 0.0)  # filled once, then it empties


@pytest.fixture(scope="module")
def hopper_and_flooded():
    """The seed 004 centre point at smoke, one revolution measured, hopper and flooded."""
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for inlet in ("hopper", "flooded"):
            out[inlet] = simulate_conveyor(
                _conveyor(), "alumina-abrasive", speed_rpm=200, mode="full", fidelity="smoke",
                inlet=inlet, seed=0, duration=0.6,
            )  # fmt: skip
    return out


def test_hopper_run_conserves_mass_exactly(hopper_and_flooded):
    d = hopper_and_flooded["hopper"].details
    assert d["inlet"] == "hopper" and d["hopper"]["ledge"] > 0
    balance = d["inserted_mass"] - d["domain_mass"] - d["outlet_mass"]
    assert abs(balance) < 1e-12 * d["inserted_mass"]


def test_hopper_column_stays_full_and_loads_the_screw(hopper_and_flooded):
    """The column is topped up to its bulk mass (less the wall porosity of coarse parcels), and
    its overburden raises the drive torque above the flooded inlet's (seed 004 ran from a
    hopper; a flooded inlet carries no head). Not the mass flow: in the one revolution measured
    here the section downstream passes the same initial fill in both runs (equal to the last
    parcel at 1cfd3d3); the hopper's flow gain shows in steady runs (docs/validation.md, "The
    hopper inlet")."""
    hopper, flooded = hopper_and_flooded["hopper"], hopper_and_flooded["flooded"]
    d = hopper.details
    assert d["hopper_column_mass"] > 0.7 * d["hopper_column_target_mass"]
    assert flooded.details["hopper_column_mass"] == 0.0
    assert hopper.torque > 1.5 * flooded.torque
    assert math.isfinite(hopper.fill_fraction) and 0.3 < hopper.fill_fraction <= 1.0


def test_hopper_draw_down_empties_the_column_it_filled_once():
    """Insertion off after the first fill (seed 001's draw-down): nothing more is inserted, the
    column's mass falls as the screw draws from it, and mass is still conserved."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate_conveyor(
            _conveyor(), "alumina-abrasive", speed_rpm=200, mode="full", fidelity="smoke",
            inlet="hopper", hopper_refill=False, seed=0, duration=0.9, tags=3,
        )  # fmt: skip
    d = result.details
    series = result.timeseries
    inserted = series["inserted_mass"].to_numpy()
    # the one top-up comes with the first feed chunk; nothing is inserted after it
    assert inserted[-1] > inserted[0] and (inserted[1:] == d["inserted_mass"]).all()
    assert d["hopper_column_mass"] < 0.8 * d["hopper_column_target_mass"]
    assert abs(d["inserted_mass"] - d["domain_mass"] - d["outlet_mass"]) < 1e-12 * inserted[-1]
    assert result.inputs["hopper_refill"] is False
    assert {f"mass_flow_{name}" for name in d["tags"]} <= set(series.columns)

"""The inlet of a full-mode conveyor run: flooded, fed at a rate, or under a hopper.

``"flooded"``: the inlet pitch ``[0, pitch]`` is topped up to fill 1 at the bulk density
between feed chunks (a full inlet without overburden). ``"fed"``: the same pitch receives
``feed_rate`` kg/s, never more than fits. ``"hopper"``: a rectangular column
(`geometry.Hopper`) stands on the housing over the inlet; between feed chunks the inlet pitch
and the column are topped up to the bulk density, the inlet pitch first and the column's lowest
free places next, so the column stays full to its head and the inlet carries the overburden of
a full hopper. Top-up insertion happens between compiled run chunks (``FEED_CHUNKS_PER_
REVOLUTION`` of them per revolution, screwdoe.solver.conveyor).

Placement in the column uses the same jittered lattice and overlap checks as the fill
(screwdoe.solver._conveyor_fill), on sites above the housing's opening edge inside the column.
"""

from __future__ import annotations

import numpy as np

from screwdoe.solver import _conveyor_fill

INLETS = ("hopper", "flooded", "fed")

#: Default hopper head as a multiple of the housing's inner diameter (geometry.Hopper.head).
#: Janssen's vertical stress in a column of hydraulic diameter D_h saturates over a length
#: D_h / (4 mu_w K); the default is set so that doubling it changes the inlet's stress by
#: little (docs/validation.md, "Hopper head").
DEFAULT_HEAD_DIAMETERS = 2.0


#: Parcels side by side that the narrowest gap between the flight rim and a hopper side wall
#: must hold, and the margin on that width. Between the descending rim and a side wall the gap
#: narrows downwards; coarse parcels dragged into it jam against the wall. A gap of one parcel
#: (plus 10 %) still jammed a chain of two parcels at quick (12.9 mm parcels, 45 % overlap at
#: 0.8 s, seed 004's centre point); two side by side is the width used.
LEDGE_PARCELS = 2.0
LEDGE_MARGIN = 0.1


def default_ledge(conveyor, parcel_diameter: float) -> float:
    """Ledge width, m, that keeps every side wall ``LEDGE_PARCELS`` parcel diameters (plus
    ``LEDGE_MARGIN``) from the flight rim: ``max(0, (1 + margin) n d - clearance)`` for a tube
    (0 for a U-trough, whose sides are its walls). Only parcels below ``clearance / ((1 +
    margin) n)`` need none: a parcel that fits the clearance alone can still be wedged at the
    opening's edge by a second one (a 9 mm parcel at a 10 mm clearance did, 45 % overlap)."""
    if conveyor.housing != "tube":
        return 0.0
    width = (1.0 + LEDGE_MARGIN) * LEDGE_PARCELS * parcel_diameter
    return max(0.0, width - conveyor.clearance)


def run_hopper(hopper, conveyor, parcel_diameter: float):
    """The hopper a run uses: ``hopper`` (default: one pitch long, open across the housing's
    width, ``DEFAULT_HEAD_DIAMETERS`` housing diameters of head) with its ledge, if None, set to
    `default_ledge` for the run's largest parcel diameter, m."""
    import dataclasses

    from screwdoe.geometry import Hopper

    if hopper is None:
        hopper = Hopper(head=DEFAULT_HEAD_DIAMETERS * conveyor.housing_inner_diameter, ledge=None)
    if not isinstance(hopper, Hopper):
        raise ValueError(f"hopper must be a screwdoe.geometry.Hopper, got {type(hopper).__name__}")
    if hopper.ledge is None:
        hopper = dataclasses.replace(hopper, ledge=default_ledge(conveyor, parcel_diameter))
    return hopper


def check_inlet(inlet, feed_rate, hopper, mode: str) -> str:
    """The inlet name, checked against the other inlet inputs.

    Raises
    ------
    ValueError
        An unknown inlet, a feed rate without ``inlet="fed"`` (or "fed" without one), a hopper
        with another inlet, or any inlet outside full mode.
    """
    if inlet is None:
        inlet = "fed" if feed_rate is not None else "flooded"
    if inlet not in INLETS:
        raise ValueError(f"inlet must be one of {', '.join(INLETS)}, got {inlet!r}")
    if mode != "full" and (inlet != "flooded" or hopper is not None):
        raise ValueError(f"inlet and hopper apply only to mode 'full', got mode {mode!r}")
    if inlet == "hopper" and feed_rate is not None:
        raise ValueError(
            f"feed_rate must not be given with inlet 'hopper' (the hopper sets the feed), got "
            f"feed_rate {feed_rate!r}"
        )
    if inlet == "fed" and feed_rate is None:
        raise ValueError("inlet 'fed' needs a feed_rate in kg/s, got none")
    if inlet != "hopper" and hopper is not None:
        raise ValueError(f"hopper applies only to inlet 'hopper', got inlet {inlet!r}")
    return inlet


def column_clear(points, radii, conveyor, hopper, angle: float) -> np.ndarray:
    """(k,) bool: spheres inside ``hopper``'s column (a `geometry.ResolvedHopper`) above the
    housing's opening edge, clear of its walls, the flight and the shaft by the placement gap."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (p.shape[0],))
    r = r * (1.0 + _conveyor_fill.PLACEMENT_GAP) + conveyor.mesh_resolution.max_deviation
    y = np.abs(p[:, 1])
    # over the opening down to its edges' height; over a ledge, one radius above it
    floor = np.where(y <= 0.5 * hopper.width - r, hopper.edge_height, hopper.edge_height + r)
    ok = (p[:, 0] >= hopper.start + r) & (p[:, 0] <= hopper.end - r)
    ok &= (y <= hopper.half_span - r) & (p[:, 2] >= floor) & (p[:, 2] <= hopper.top - r)
    ok &= np.hypot(p[:, 1], p[:, 2]) >= conveyor.shaft_radius + r
    return ok & (_conveyor_fill.flight_distance(p, conveyor, angle, r) >= r)


def place_in_column(
    conveyor, hopper, count: int, radii_by_phase, count_fractions, *, angle, rng,
    existing_positions, existing_radii,
):  # fmt: skip
    """Up to ``count`` overlap-free spheres in the hopper column, lowest first (along -z).

    Returns
    -------
    positions : (k, 3) float
    phases : (k,) int
    """
    return _conveyor_fill.place_on_lattice(
        (hopper.start, -hopper.half_span, min(0.0, hopper.edge_height)),
        (hopper.end, hopper.half_span, hopper.top), count, radii_by_phase, count_fractions,
        lambda sites, radii: column_clear(sites, radii, conveyor, hopper, angle), rng=rng,
        existing_positions=existing_positions, existing_radii=existing_radii,
        height=lambda sites: sites[:, 2],
    )  # fmt: skip


class InletFeed:
    """How much an inlet wants between two feed chunks (masses in kg).

    Parameters
    ----------
    inlet : {"hopper", "flooded", "fed"}
    pitch_target : float
        Mass of the inlet pitch at fill 1 and the bulk density.
    column_target : float
        Mass of the full hopper column at the bulk density (0 without a hopper).
    feed_rate : float or None
        kg/s for "fed".
    refill : bool
        "hopper": top up at every call (True), or only at the first (a draw-down).
    """

    def __init__(self, inlet: str, pitch_target: float, column_target: float, feed_rate,
                 *, refill: bool = True):  # fmt: skip
        self.inlet = inlet
        self.pitch_target = pitch_target
        self.column_target = column_target
        self.feed_rate = feed_rate
        self.refill = refill
        self.owed = 0.0
        self.calls = 0

    def wanted(self, pitch_mass: float, column_mass: float, chunk_time: float):
        """(mass for the inlet pitch, mass for the column) to insert now, kg (>= 0 each)."""
        self.calls += 1
        if self.inlet == "hopper" and not self.refill and self.calls > 1:
            return 0.0, 0.0
        pitch = max(0.0, self.pitch_target - pitch_mass)
        if self.inlet == "fed":
            self.owed += self.feed_rate * chunk_time
            return min(pitch, self.owed), 0.0
        column = max(0.0, self.column_target - column_mass) if self.inlet == "hopper" else 0.0
        return pitch, column

    def delivered(self, mass: float) -> None:
        """Book ``mass`` (kg) inserted against what a "fed" inlet owes."""
        if self.inlet == "fed":
            self.owed -= mass

"""Drive power of a screw conveyor by the standard calculation method (DIN 15262).

The method
----------
DIN 15262 ("Stetigförderer; Schneckenförderer; Berechnungsgrundsätze") sizes the drive of a
screw conveyor from three terms. In SI units (mass flow in kg/s, lengths in m, power in W):

``P = P_H + P_N + P_St``

``P_H = lambda * m_dot * g * L``
    Progress resistance: the power to move the mass flow ``m_dot`` over the conveying length
    ``L`` against a lumped resistance coefficient ``lambda`` of the material
    ("Verschiebewiderstandsbeiwert"). It is an artificial friction coefficient: it lumps the
    friction of the bulk on trough and flight with the bulk's internal friction and the
    resistance of its recirculation, which is why it is larger than any sliding friction
    coefficient of the material.
``P_N = c_N * D * L``
    No-load power: the screw running empty (bearings, hanger bearings, seals), proportional to
    the nominal screw diameter ``D`` and the length, with ``c_N = 50 W/m2``
    (:data:`NO_LOAD_POWER_COEFFICIENT`). Independent of the flow.
``P_St = m_dot * g * H``, ``H = L sin(theta)``
    Lift: the potential energy given to the mass flow, with ``theta`` the upward inclination
    (negative for a descending conveyor, where the term is negative).

Sources, and what is our reading
--------------------------------
The text of DIN 15262 itself was not available to check. The formula and coefficients are read
from reproductions of the method in engineering references, in their customary units (``I_m``
in t/h, power in kW): ``P_H = I_m L lambda / 367``, ``P_N = D L / 20``, ``P_St = I_m H / 367``
with ``367 = 3600 / g`` (blogmech.com, "Screw Conveyor Power Calculation", which names the
three terms and lambda the progress resistance coefficient; the same symbols F_H, F_N, F_St,
lambda, I_m are listed by bestproductpage.com, "Building the basics of screw feeder"). The
conversion ``I_m [t/h] / 3.6 = m_dot [kg/s]`` gives the SI forms above; ``D L / 20 kW`` is
``50 W/m2 * D * L``. The same P_H and P_St with the same material table appear in
M. P. Alexandrov, "Materials Handling Equipment" (Mir), as reproduced in a published Mathcad
worksheet ("Book-II Chapter 5, Conveying Systems, Screw Conveyor", scribd 361554071), whose
worked example (25.447 t/h over 5 m, lambda 4: 1.387 kW; with a 0.3 m lift: 1.408 kW) is the
reference test of this module. That worksheet has no no-load term.

The material classes (:data:`PROGRESS_RESISTANCE_CLASSES`) are the tabulated means of those
references: 1.2 for flour, cereals and sawdust, 1.6 for pulverised coal, 2.5 for lump coal and
rock salt, 4.0 for cement, gypsum, lumpy or dry fine clay, foundry sand, ash, lime and coarse
sand. "Generally of the order of 2 to 4" (blogmech). A manufacturer's version of the same
method (CE Schneckenflügel, "Calculations for conveying screws") gives 2-4 for horizontal and
4-8 for vertical screw conveyors: the classes hold for horizontal and gently inclined screws,
steep ones take more. Materials not named in the tables are classed by flowability and
abrasiveness; which class a material gets is our reading and is stated where it is assigned
(``screwdoe.solver.materials``).

The plausibility band
---------------------
:data:`POWER_PLAUSIBILITY_BAND` = (0.3, 3.0) bounds the ratio of a simulated (DEM) drive power to
the standard's material terms ``P_H + P_St`` (a DEM of the bulk has no bearings or seals, so
the no-load term is left out of the comparison). The tabulated lambda classes span 1.2 to 4.0,
a factor of 3.3 from the easiest to the hardest material: a simulated power off by more than a
factor of 3 either way (1.2 / 4.0 = 0.3 below) is further from the standard than choosing the
wrong class of the whole table would explain. It is a plausibility flag, not a tuning target:
the standard is a sizing rule for conveyors at the design fill (about 15-45 % of the channel)
with margins; a flooded or short screw need not follow it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import screwdoe._validation as _validate

#: Standard gravity, m/s2 (the references' 367 = 3600 / 9.81 is the same to 0.03 %).
STANDARD_GRAVITY = 9.80665

#: No-load power per unit nominal diameter and unit length, W/m2: DIN 15262's P_N = D L / 20 kW
#: (D and L in m) as reproduced by blogmech.com, "Screw Conveyor Power Calculation".
NO_LOAD_POWER_COEFFICIENT = 50.0

#: Progress resistance coefficient lambda (dimensionless) by material class: the tabulated means
#: of the DIN 15262 method as reproduced by M. P. Alexandrov, "Materials Handling Equipment"
#: (flour, cereal, sawdust 1.2; pulverised coal 1.6; lump coal 2.5; cement, gypsum, clay, ash,
#: lime 4) and by blogmech.com (rock salt 2.5; gypsum, dry fine clay, foundry sand, cement, ash,
#: lime, coarse sand 4.0).
PROGRESS_RESISTANCE_CLASSES: dict[str, float] = {
    "free-flowing": 1.2,  # flour, cereals, grain, sawdust
    "pulverised-coal": 1.6,
    "granular": 2.5,  # lump coal, rock salt
    "abrasive": 4.0,  # cement, gypsum, clay, foundry sand, ash, lime, sand
}

#: Accepted ratio of a simulated drive power to the standard's material terms P_H + P_St
#: (low, high): the spread of the lambda classes, 1.2 to 4.0 (see the module docstring).
POWER_PLAUSIBILITY_BAND: tuple[float, float] = (0.3, 3.0)


@dataclass(frozen=True)
class StandardPower:
    """Drive power of a screw conveyor by DIN 15262, term by term (see :func:`din15262_power`).

    Attributes
    ----------
    progress : float
        P_H = lambda m_dot g L, progress resistance of the material, W.
    no_load : float
        P_N = c_N D L, the screw running empty, W.
    lift : float
        P_St = m_dot g L sin(theta), W (negative for a descending conveyor).
    mass_flow : float
        kg/s.
    length : float
        Conveying length L, m.
    screw_diameter : float
        Nominal screw diameter D, m.
    progress_resistance : float
        lambda, dimensionless.
    inclination : float
        Upward inclination theta of the axis, rad.
    g : float
        Gravity, m/s2.
    method : str
        "DIN 15262".
    """

    progress: float
    no_load: float
    lift: float
    mass_flow: float
    length: float
    screw_diameter: float
    progress_resistance: float
    inclination: float
    g: float
    method: str = "DIN 15262"

    @property
    def total(self) -> float:
        """P = P_H + P_N + P_St, the drive power at the screw shaft, W."""
        return self.progress + self.no_load + self.lift

    @property
    def material(self) -> float:
        """P_H + P_St, the power the bulk material takes (no bearings or seals), W."""
        return self.progress + self.lift

    def to_dict(self) -> dict:
        """Every term, the total and the material part, and the inputs, as plain data."""
        return {**asdict(self), "total": self.total, "material": self.material}


def din15262_power(
    *,
    mass_flow: float,
    length: float,
    screw_diameter: float,
    progress_resistance: float,
    inclination: float = 0.0,
    g: float = STANDARD_GRAVITY,
) -> StandardPower:
    """Drive power of a screw conveyor by DIN 15262: P = P_H + P_N + P_St.

    ``P_H = lambda m_dot g L``, ``P_N = 50 W/m2 * D L``, ``P_St = m_dot g L sin(theta)``; the
    formulas, coefficients and their sources are in the module docstring
    (:mod:`screwdoe.geometry._power_standard`).

    Parameters
    ----------
    mass_flow : float
        Conveyed mass flow m_dot, kg/s, >= 0.
    length : float
        Conveying length L (inlet to discharge), m, > 0.
    screw_diameter : float
        Nominal (outer) screw diameter D, m, > 0.
    progress_resistance : float
        Progress resistance coefficient lambda of the material, dimensionless, > 0 (classes in
        :data:`PROGRESS_RESISTANCE_CLASSES`: 1.2 free-flowing to 4.0 abrasive).
    inclination : float, optional
        Upward inclination theta of the conveyor axis, rad, in [-pi/2, pi/2] (negative:
        descending). The lambda classes hold for horizontal and gently inclined conveyors.
    g : float, optional
        Gravity, m/s2, > 0.

    Returns
    -------
    StandardPower
        Each term, with ``total`` and ``material`` (P_H + P_St).

    Raises
    ------
    ValueError
        Naming the argument, the rule and the value, e.g.
        ``progress_resistance must be > 0, got 0``.
    """
    mass_flow = _validate.non_negative("mass_flow", mass_flow)
    length = _validate.positive("length", length)
    screw_diameter = _validate.positive("screw_diameter", screw_diameter)
    progress_resistance = _validate.positive("progress_resistance", progress_resistance)
    inclination = _validate.in_range("inclination", inclination, -0.5 * math.pi, 0.5 * math.pi)
    g = _validate.positive("g", g)
    weight_flow = mass_flow * g  # N/s: the weight conveyed per second
    return StandardPower(
        progress=progress_resistance * weight_flow * length,
        no_load=NO_LOAD_POWER_COEFFICIENT * screw_diameter * length,
        lift=weight_flow * length * math.sin(inclination),
        mass_flow=mass_flow,
        length=length,
        screw_diameter=screw_diameter,
        progress_resistance=progress_resistance,
        inclination=inclination,
        g=g,
    )

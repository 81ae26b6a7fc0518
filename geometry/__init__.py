"""Parametric screw conveyor geometry: validated parameters, analytic areas, volumes and the
theoretical capacity, the standard (DIN 15262) drive power, and triangle meshes (trimesh) of
flight, shaft, screw and housing, and of a feed hopper over the inlet.

Axis convention: conveyor axis along +x from x = 0 to x = length, screw axis at y = z = 0, +z up
in the cross-section (a U-trough opens towards +z); gravity is tilted later by the inclination
(`ScrewConveyor.gravity`). All quantities are SI.
"""

from screwdoe.geometry._capacity import (
    INCLINATION_FACTOR_TABLE,
    inclination_factor,
    theoretical_mass_flow,
)
from screwdoe.geometry._conveyor import GeometryExport, GeometrySummary, ScrewConveyor
from screwdoe.geometry._hopper import Hopper, ResolvedHopper, hopper_walls, housing_with_opening
from screwdoe.geometry._mesh import REGIONS, MeshResolution
from screwdoe.geometry._power_standard import (
    NO_LOAD_POWER_COEFFICIENT,
    POWER_PLAUSIBILITY_BAND,
    PROGRESS_RESISTANCE_CLASSES,
    StandardPower,
    din15262_power,
)
from screwdoe.geometry._sections import HOUSINGS, FreeSpace, Housing, free_space, helicoid_area

__all__ = [
    "HOUSINGS",
    "INCLINATION_FACTOR_TABLE",
    "NO_LOAD_POWER_COEFFICIENT",
    "POWER_PLAUSIBILITY_BAND",
    "PROGRESS_RESISTANCE_CLASSES",
    "REGIONS",
    "FreeSpace",
    "GeometryExport",
    "GeometrySummary",
    "Hopper",
    "Housing",
    "MeshResolution",
    "ResolvedHopper",
    "ScrewConveyor",
    "StandardPower",
    "din15262_power",
    "free_space",
    "helicoid_area",
    "hopper_walls",
    "housing_with_opening",
    "inclination_factor",
    "theoretical_mass_flow",
]

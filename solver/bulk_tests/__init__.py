"""Bulk tests of a material in the engine, as a calibration lab runs them.

Each test is a function that takes a :class:`solver.materials.BulkMaterial` at its own particles
or coarse-grained (``scale``, ``youngs_modulus``: the numbers a fidelity preset resolves for a
conveyor) and returns a frozen result with ``to_dict()``:

* :func:`poured_heap` -> :class:`HeapResult`: the angle of repose of a poured quasi-2D heap, from
  straight-line fits to its flanks (:func:`flank_fit`).
* :func:`poured_bulk_density` -> :class:`BulkDensityResult`: the bulk density of a poured bed
  clear of the floor and the surface (:func:`slab_packing`).
* :func:`direct_shear` -> :class:`ShearBoxResult`: a direct shear box at several normal
  stresses, peak and steady shear stress (:class:`ShearTest`), and the Mohr-Coulomb yield loci
  (:func:`fit_yield_locus` -> :class:`YieldLocus`).
* :func:`inclined_plate` -> :class:`InclinedPlateResult`: the wall friction angle, the
  inclination at which a bed (or a monolayer) slides on the wall, bisected over trial
  inclinations (:class:`PlateTrial`).
* :func:`lifting_cylinder` -> :class:`LiftingCylinderResult`: the angle of repose of the cone a
  slowly lifted cylinder leaves, by the heap's flank fit.
* :func:`orifice_discharge` -> :class:`DischargeResult`: the mass flow out of a flat-bottomed
  bin's circular orifice, beside Beverloo's correlation.

Each result's ``run`` (:class:`RunRecord`) says how it ran: particles, scale, modulus, final
kinetic energy, cost. :func:`pour` is the pour they share, for scenes built by hand.
"""

from ._bulk_density import BulkDensityResult, poured_bulk_density, slab_packing
from ._discharge import DischargeResult, orifice_discharge
from ._heap import FlankFit, HeapResult, flank_fit, poured_heap
from ._inclined_plate import InclinedPlateResult, PlateTrial, inclined_plate
from ._lifting_cylinder import LiftingCylinderResult, lifting_cylinder
from ._pour import RunRecord, pour
from ._shear_box import ShearBoxResult, ShearTest, direct_shear
from ._yield_locus import YieldLocus, fit_yield_locus

__all__ = [
    "BulkDensityResult",
    "DischargeResult",
    "FlankFit",
    "HeapResult",
    "InclinedPlateResult",
    "LiftingCylinderResult",
    "PlateTrial",
    "RunRecord",
    "ShearBoxResult",
    "ShearTest",
    "YieldLocus",
    "direct_shear",
    "fit_yield_locus",
    "flank_fit",
    "inclined_plate",
    "lifting_cylinder",
    "orifice_discharge",
    "pour",
    "poured_bulk_density",
    "poured_heap",
    "slab_packing",
]

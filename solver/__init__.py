"""screwdoe solver package."""

# before any kernel is decorated: compiled kernels go to a per-user cache, not the package
from ._kernel_cache import configure_kernel_cache as _configure_kernel_cache

_configure_kernel_cache()

# isort: split

# DEM engine core
from ._properties import Interaction, Material  # noqa: E402, F401
from ._simulation import RunReport, Simulation, SimulationError, Wall  # noqa: E402, F401
from .regions import Annulus, Box, Cylinder  # noqa: E402, F401

# isort: split
# mesh walls, wall loads, flux planes; the bulk-material model and catalogue
from . import materials  # noqa: E402, F401
from ._flux import FluxPlane  # noqa: E402, F401
from .materials import BulkMaterial  # noqa: E402, F401

# isort: split
# screw-conveyor scenario
from .conveyor import ConveyorResult, simulate_conveyor  # noqa: E402, F401

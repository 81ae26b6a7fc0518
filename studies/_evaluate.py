"""One design point: build the conveyor and material, simulate, reduce to responses.

`simulate_point` runs in worker processes (local pool or Dask), so it is a module-level function
of plain inputs; heavy imports happen inside it. A point runs on the number of numba threads its
inputs name (`numba_threads`, 1 for every planned point): the engine's result depends on the
thread count (the same count gives the same result), so the count is part of the point's key and
the pool's size never changes a result. Warnings of the simulation (not steady, large overlaps,
fill shortfall) go into the point's record, not to stderr.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping

from screwdoe.studies._runner import PointOutcome

# response -> (attribute of ConveyorResult, attribute of its standard error, factor on the error)
RESPONSE_ATTRIBUTES = {
    "mass_flow": ("mass_flow", "mass_flow_stderr", 1.0),
    "mass_flow_tph": ("mass_flow_tph", "mass_flow_stderr", 3.6),  # kg/s -> t/h
    "power": ("power", "power_stderr", 1.0),
    "torque": ("torque", "torque_stderr", 1.0),
    "shear_intensity": ("shear_intensity", "shear_intensity_stderr", 1.0),
    "wear_rate": ("wear_rate", "wear_rate_stderr", 1.0),
    "volumetric_efficiency": ("volumetric_efficiency", "volumetric_efficiency_stderr", 1.0),
    "specific_energy": ("specific_energy", "specific_energy_stderr", 1.0),
}


def build_material(material: Mapping):
    """The solver's BulkMaterial for a point's material entry (name, overrides, parameters)."""
    from screwdoe.solver import materials

    if "batch_time_min" in material:
        bulk = materials.concrete(batch_time_min=float(material["batch_time_min"]))
    else:
        bulk = materials.get(material["name"])
    overrides = dict(material.get("overrides", {}))
    return bulk.replace(**overrides) if overrides else bulk


def point_fidelity(value):
    """A point's fidelity from its inputs: a preset name, or ``{"preset", "parcel_diameter"}``
    for a rung of a custom resolution ladder (`screwdoe.solver._fidelity.derive`)."""
    if isinstance(value, Mapping):
        from screwdoe.solver import _fidelity

        return _fidelity.derive(value["preset"], parcel_diameter=float(value["parcel_diameter"]))
    return value


def inlet_options(inputs: Mapping) -> dict:
    """A point's ``inlet`` and ``hopper`` arguments of `solver.simulate_conveyor` (none for a
    point without an ``inlet``: periodic mode). A hopper's ledge is left to the run."""
    inlet = inputs.get("inlet")
    if inlet is None:
        return {}
    hopper = None
    if inlet["kind"] == "hopper" and inlet.get("head") is not None:
        from screwdoe.geometry import Hopper

        hopper = Hopper(head=float(inlet["head"]), ledge=None)
    return {"inlet": inlet["kind"], "hopper": hopper}


@contextlib.contextmanager
def point_threads(inputs: Mapping):
    """Run the block on the point's ``numba_threads`` (default 1), then restore the count.

    Raises
    ------
    RuntimeError
        When the count exceeds the worker's NUMBA_NUM_THREADS.
    """
    import numba

    threads = int(inputs.get("numba_threads", 1))
    if threads > numba.config.NUMBA_NUM_THREADS:
        raise RuntimeError(
            f"numba_threads {threads} exceeds this worker's NUMBA_NUM_THREADS "
            f"{numba.config.NUMBA_NUM_THREADS}"
        )
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def simulate_point(inputs: Mapping) -> PointOutcome:
    """Simulate one point and return its responses (value, standard error) and full record."""
    import warnings

    from screwdoe.geometry import ScrewConveyor
    from screwdoe.solver import simulate_conveyor

    conveyor = ScrewConveyor(**inputs["geometry"])
    material = build_material(inputs["material"])
    operating = dict(inputs["operating"])
    with point_threads(inputs), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate_conveyor(
            conveyor,
            material,
            speed_rpm=operating.pop("speed_rpm"),
            mode=inputs["mode"],
            fidelity=point_fidelity(inputs["fidelity"]),
            seed=int(inputs["seed"]),
            **operating,
            **inlet_options(inputs),
        )
    record = _record(result)
    record["warnings"] = list(dict.fromkeys(str(w.message) for w in caught))
    return PointOutcome(responses=collect_responses(result), record=record)


def collect_responses(result) -> dict[str, tuple[float, float | None]]:
    """Every response the result carries, with its standard error where it has one."""
    out = {}
    for name, (attribute, error_attribute, factor) in RESPONSE_ATTRIBUTES.items():
        value = getattr(result, attribute, None)
        if value is None:
            continue
        error = getattr(result, error_attribute, None)
        error = None if error is None or not math.isfinite(error) else float(error) * factor
        out[name] = (float(value), error)
    return out


def _record(result) -> dict:
    record = result.to_dict()
    record.pop("timeseries", None)
    return record

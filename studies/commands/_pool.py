"""The worker pool of a command: a local process pool or an existing Dask cluster."""

from __future__ import annotations

import screwdoe._validation as _validate


def make_pool(workers: int | None, scheduler: str | None):
    """A `DaskPool` on ``scheduler`` or a `LocalPool` of ``workers`` processes.

    Raises
    ------
    ValueError
        For ``workers < 1`` or a scheduler address that is not ``tcp://`` or ``tls://``.
    """
    from screwdoe.studies._runner import DaskPool, LocalPool

    if workers is not None:
        _validate.positive_int("--workers", workers)
    if scheduler is not None and not scheduler.startswith(("tcp://", "tls://")):
        raise ValueError(f"--scheduler must be an address like tcp://HOST:PORT, got {scheduler!r}")
    return DaskPool(scheduler) if scheduler else LocalPool(workers)

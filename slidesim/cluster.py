"""Tasks on Dask: the one place slidesim starts a cluster, submits work and collects it.

Used by ``slidesim sweep`` (:func:`slidesim.calibration.run_sweep`, one task per table point)
and ``slidesim ensemble`` (:func:`slidesim.ensemble.run_ensemble`, one task per member).

:func:`run_tasks` runs ``fn(*args)`` for every task on

- ``scheduler=None``: a ``distributed.LocalCluster`` of ``n_workers`` single-threaded worker
  processes (default: the CPU count, at most one per task), started for the call and closed
  after it;
- ``scheduler="synchronous"``: dask's synchronous scheduler in this process, one task after
  the other (tests, debugging, a profiler);
- any other string: the address of a running scheduler (``tcp://host:8786``, started with
  ``dask scheduler``, its workers with ``dask worker ADDRESS --nthreads 1``).

Results are handed to ``on_result(key, result)`` as tasks finish (``as_completed``), so the
caller can store each one at once and an interrupted run loses only the tasks in flight. With
``capture=True`` a task that raises (or whose worker died) gives a :class:`TaskFailure` in
place of its result instead of stopping the whole run.

Dask is an optional dependency (``pip install 'slidesim[dask]'``): :func:`require_dask` says so
with :class:`~slidesim.errors.InputError` (exit code 2) before anything starts.
"""

from __future__ import annotations

import asyncio
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from slidesim.errors import InputError

SYNCHRONOUS = "synchronous"
"""The ``--scheduler`` value that runs every task in this process."""

Task = tuple[str, tuple]
"""(key, arguments): the key names the task on the scheduler and in ``on_result``."""


@dataclass(frozen=True)
class TaskFailure:
    """What a task that raised left behind (``capture=True``): the error in one line."""

    message: str


def failure_text(exc: BaseException) -> str:
    """One line for a failed task: the exception's type and message."""
    return f"{type(exc).__name__}: {exc}"


def require_dask(what: str) -> None:
    """Raise :class:`InputError` naming the extra to install if dask or distributed is missing."""
    try:
        import dask  # noqa: F401 — the optional extra `dask`
        import distributed  # noqa: F401
    except ImportError:
        raise InputError(f"{what} run on Dask, which is not installed: pip install "
                         "'slidesim[dask]'") from None


def scheduler_label(scheduler: str | None, n_workers: int) -> str:
    """How a run is described in reports: the scheduler address, ``synchronous`` or
    ``LocalCluster(K workers × 1 thread)``."""
    if scheduler is None:
        return f"LocalCluster({n_workers} workers × 1 thread)"
    return scheduler


def local_workers(n_workers: int | None, n_tasks: int) -> int:
    """Worker processes of a LocalCluster: ``n_workers``, or the CPU count capped by the tasks."""
    return n_workers or max(1, min(os.cpu_count() or 1, n_tasks))


def connect(address: str):
    """A ``distributed.Client`` of the scheduler at ``address``; :class:`InputError` naming the
    address and the fix when it is not one or nothing answers there."""
    from distributed import Client

    try:
        return Client(address)
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"cannot use the Dask scheduler --scheduler {address} ({exc}): start "
                         "one with `dask scheduler` and give the address it prints "
                         "(tcp://host:8786), or leave --scheduler out for a LocalCluster") from None


def run_tasks(fn: Callable[..., Any], tasks: Sequence[Task], on_result: Callable[[str, Any], None],
              scheduler: str | None = None, n_workers: int | None = None,
              what: str = "tasks", capture: bool = False) -> str:
    """Run ``fn(*args)`` for each ``(key, args)`` of ``tasks``; call ``on_result(key, value)`` as
    each finishes. Returns the label of where they ran (:func:`scheduler_label`).

    ``what`` names the work in the message of a missing Dask ("sweeps", "ensembles").
    ``capture``: a task that raises gives ``TaskFailure`` (the others go on); otherwise the
    first error is raised here (after the cluster is closed).
    """
    if not tasks:
        return "none (nothing to compute)"
    require_dask(what)
    if scheduler == SYNCHRONOUS:
        import dask

        for key, args in tasks:
            try:
                value = dask.delayed(fn)(*args).compute(scheduler=SYNCHRONOUS)
            except Exception as exc:  # noqa: BLE001 — recorded for the caller, not hidden
                if not capture:
                    raise
                value = TaskFailure(failure_text(exc))
            on_result(key, value)
        return SYNCHRONOUS
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    workers = local_workers(n_workers, len(tasks))
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")  # any free port
        client = Client(cluster)
    else:
        client = connect(scheduler)
    try:
        futures = {client.submit(fn, *args, key=key, pure=False): key for key, args in tasks}
        for future in as_completed(futures):
            try:
                value = future.result()
            except (Exception, asyncio.CancelledError) as exc:  # noqa: BLE001 — a task raised,
                # its worker died or the scheduler cancelled it
                if not capture:
                    raise
                value = TaskFailure(failure_text(exc))
            on_result(futures[future], value)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return scheduler_label(scheduler, workers)

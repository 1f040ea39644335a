"""Where a campaign's tasks run: in this process (``workers=0``), on a Dask ``LocalCluster`` of
worker processes (the default: one per core), or on an existing Dask cluster (``scheduler``:
``tcp://HOST:PORT``, started with ``dask scheduler`` / ``dask worker``, dask-jobqueue, ...).

Results stream back as tasks finish (``distributed.as_completed``) and are handed to ``on_result``
in completion order; the caller stores them by key, so the order never matters. The plan is sent
to the cluster once, as a task returning it, and every task refers to it. A worker lost mid-task is
Dask's business: the scheduler reassigns its tasks (``distributed.scheduler.allowed-failures``
times) and each future still completes exactly once here.
"""
from __future__ import annotations

import logging
import os
from typing import Any, Callable, Sequence

from ..errors import CableloopError
from .tasks import Plan, run_task


class EngineError(CableloopError):
    """The cluster could not be reached or started, or a task failed on it."""


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class Engine:
    """Runs tasks somewhere (see the module docstring); a context manager that closes what it
    started (a LocalCluster), never an existing cluster."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        self.scheduler, self.workers = scheduler, workers
        self.client: Any = None
        self.cluster: Any = None

    @property
    def serial(self) -> bool:
        return self.scheduler is None and self.workers == 0

    def describe(self) -> str:
        if self.serial:
            return "this process (serial)"
        if self.scheduler:
            n = len(self.client.nthreads()) if self.client else "?"
            return f"Dask cluster {self.scheduler} ({n} workers)"
        return f"Dask LocalCluster of {self.workers} worker processes"

    def __enter__(self) -> "Engine":
        if self.serial:
            return self
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - a dependency of the package
            raise EngineError(f"campaigns on Dask need the 'distributed' package ({exc})") from None
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError, TypeError) as exc:  # unreachable, or not an address
                raise EngineError(f"cannot reach the Dask scheduler at {self.scheduler}: {exc}") from None
            if self.workers:
                try:
                    self.client.wait_for_workers(self.workers, timeout=60)
                except TimeoutError:
                    raise EngineError(f"the Dask cluster at {self.scheduler} did not have {self.workers} workers "
                                      "within 60 s") from None
        else:
            self.workers = self.workers or default_workers()
            # processes: MuJoCo and numpy hold the GIL; one thread each (the nanny pins BLAS to 1)
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def map(self, plan: Plan, tasks: Sequence[Any], on_result: Callable[[str, Any], None],
            name: str = "cableloop") -> None:
        """Run ``tasks`` and call ``on_result(key, result)`` for each as it finishes."""
        if self.serial:
            for task in tasks:
                on_result(*run_task(plan, task))
            return
        from distributed import as_completed
        # the plan as a task of its own (not scattered data): if the worker holding it is lost,
        # the scheduler recomputes it like any other result
        shared = self.client.submit(_identity, plan, key=f"{name}-plan", pure=False)
        futures = [self.client.submit(run_task, shared, task, key=f"{name}-{task.key}", pure=False)
                   for task in tasks]
        try:
            for future in as_completed(futures):
                try:
                    key, result = future.result()
                except Exception as exc:  # a task that failed on the cluster: name it
                    raise EngineError(f"task {future.key} failed on the cluster: {type(exc).__name__}: {exc}") from exc
                on_result(key, result)
                future.release()
        finally:
            for f in futures:
                f.cancel()


def _identity(value: Any) -> Any:
    return value

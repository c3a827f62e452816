"""The one resumable parallel runner: sweeps and the validation suite run their builds here.

:func:`run_tasks` maps a function over plain-data tasks on dask.distributed — an
embedded LocalCluster of single-threaded worker processes by default, or an existing
cluster given by its scheduler address — and reports every result as it arrives. With
a *store* (anything with ``load(task)`` and ``save(task, result)``, e.g. the
validation's :class:`scarlet_validation.record_store.RecordStore`) tasks it already holds are
not run again and every finished one is saved at once, so an interrupted study resumes
where it stopped. One worker and no scheduler runs in this process (no cluster to
start). The command-line flags of every command that runs builds in parallel (``scarlet
sweep``, ``validate``, ``compare``) come from :func:`add_runner_flags`, so they are
spelled the same everywhere: ``--workers N`` (alias ``--jobs``), ``--scheduler ADDRESS``.

Tasks and results cross process boundaries: they must pickle, and the function must be
importable by name on the workers (which need scarlet installed and the same file
system paths).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, TypeVar

from scarlet.errors import ScarletError

T = TypeVar("T")
R = TypeVar("R")
#: Environment variables that keep each worker process to one thread.
_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class Store(Protocol[T, R]):
    """Finished results kept between runs (see :func:`run_tasks`)."""

    def load(self, task: T) -> R | None:
        """The stored result of ``task``, or ``None``."""

    def save(self, task: T, result: R) -> None:
        """Keep the result of a finished task."""


def check_workers(scheduler: str | None, n_workers: int | None) -> None:
    """Refuse ``--workers`` below 1, or together with ``--scheduler``.

    Raises
    ------
    ScarletError
        Naming the flag and what to do.
    """
    if n_workers is not None and n_workers < 1:
        raise ScarletError(f"--workers {n_workers}: give at least 1 worker process")
    if scheduler is not None and n_workers is not None:
        raise ScarletError(
            "--workers sets the size of the local cluster; an existing cluster "
            f"({scheduler}) has the workers it was started with"
        )


@contextlib.contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Let worker processes use one thread each (the workers already fill the cores)."""
    saved = {name: os.environ.get(name) for name in _THREAD_VARIABLES}
    for name in _THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


@contextlib.contextmanager
def dask_client(scheduler: str | None, n_workers: int | None) -> Iterator[Any]:
    """A ``distributed.Client``: on an embedded LocalCluster, or on ``scheduler``.

    Parameters
    ----------
    scheduler
        Address of a running Dask scheduler (``tcp://HOST:PORT``); ``None`` starts a
        LocalCluster of ``n_workers`` single-threaded worker processes.
    n_workers
        Local worker processes (default: one per core). Only for the embedded cluster.

    Raises
    ------
    ScarletError
        If the scheduler cannot be reached.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ScarletError(
                f"--scheduler {scheduler}: cannot connect to a Dask scheduler there ({exc})"
            ) from None
        with client:
            yield client
        return
    with _single_threaded_children():
        cluster = LocalCluster(
            n_workers=n_workers if n_workers is not None else (os.cpu_count() or 1),
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # no fixed port: other clusters may hold 8787
            # Task errors reach the client as exceptions; what workers log at ERROR is
            # shutdown noise (a heartbeat racing the scheduler's close) for a user.
            silence_logs=logging.CRITICAL,
        )
    with cluster, Client(cluster) as client:
        yield client


def run_tasks(
    function: Callable[[T], R],
    tasks: Sequence[T],
    *,
    scheduler: str | None = None,
    n_workers: int | None = None,
    store: Store[T, R] | None = None,
    on_result: Callable[[int, R], None] | None = None,
    on_lost: Callable[[int, BaseException], R] | None = None,
    on_resume: Callable[[int], None] | None = None,
    label: str = "task",
) -> list[R]:
    """Run ``function`` on every task (those not in ``store``); results in task order.

    Parameters
    ----------
    function
        Takes one task, returns its result; it should record a failure in its result
        rather than raise (a raised exception stops the run unless ``on_lost`` turns it
        into a result).
    tasks
        Plain data (picklable).
    scheduler
        Address of an existing Dask scheduler; ``None`` starts a LocalCluster.
    n_workers
        Worker processes of the LocalCluster (default: one per core); with 1 (and no
        scheduler), or a single task to run, the tasks run in this process.
    store
        Finished results: tasks it holds are not run (nor passed to ``on_result``);
        every result is saved to it as it arrives.
    on_result
        Called with (task index, result) as each task finishes, in completion order.
    on_lost
        Turns an exception of a task (its worker died, or ``function`` raised) into its
        result; without it, the exception propagates.
    on_resume
        Called once, before any task runs, with the number of results found in
        ``store``.
    label
        Names the Dask tasks (``scarlet-LABEL-INDEX-…``).
    """
    check_workers(scheduler, n_workers)
    results: list[R | None] = [store.load(task) if store is not None else None for task in tasks]
    todo = [index for index, result in enumerate(results) if result is None]
    if on_resume is not None:
        on_resume(len(tasks) - len(todo))

    def finish(index: int, result: R) -> None:
        results[index] = result
        if store is not None:
            store.save(tasks[index], result)
        if on_result is not None:
            on_result(index, result)

    def failed(index: int, exc: BaseException) -> R:
        if on_lost is None:
            raise exc
        return on_lost(index, exc)

    if not todo:  # everything was in the store: no cluster to start
        return results  # type: ignore[return-value]
    local_workers = n_workers if n_workers is not None else (os.cpu_count() or 1)
    if scheduler is None and (local_workers == 1 or len(todo) == 1):
        for index in todo:
            try:
                result = function(tasks[index])
            except Exception as exc:
                result = failed(index, exc)
            finish(index, result)
        return results  # type: ignore[return-value]
    from distributed import as_completed

    with _quiet_client(), dask_client(scheduler, n_workers) as client:
        tag = uuid.uuid4().hex[:8]
        futures = {
            client.submit(function, tasks[i], key=f"scarlet-{label}-{i}-{tag}", pure=False): i
            for i in todo
        }
        for future in as_completed(futures):
            index = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the task was lost: its worker died, or the scheduler
                if _scheduler_lost(client, exc):
                    kept = sum(r is not None for r in results)
                    raise ScarletError(
                        f"lost the Dask scheduler {scheduler or '(local cluster)'}: {kept} of "
                        f"{len(tasks)} {label}s are finished and kept; start the scheduler "
                        "again and run the same command to continue"
                    ) from None
                result = failed(index, exc)
            finish(index, result)
    return results  # type: ignore[return-value]


def _scheduler_lost(client: Any, exc: BaseException) -> bool:
    """Whether a task failed because the client lost its scheduler (not its worker)."""
    from distributed.comm.core import CommClosedError

    return (
        client.status != "running"
        or isinstance(exc, CommClosedError)
        or "scheduler-connection-lost" in str(exc)
    )


@contextlib.contextmanager
def _quiet_client() -> Iterator[None]:
    """Keep the Dask client's own error log off the user's terminal.

    Its tracebacks of a lost connection say what :func:`run_tasks` reports in one line.
    """
    logger = logging.getLogger("distributed.client")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def add_runner_flags(p: argparse.ArgumentParser) -> None:
    """Add ``--workers`` (alias ``--jobs``) and ``--scheduler`` to a command's parser."""
    p.add_argument(
        "--workers", "--jobs", dest="workers", type=int, metavar="N",
        help="worker processes of the local cluster (default: one per core; "
        "1 runs in this process)",
    )  # fmt: skip
    p.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786 (its workers need "
        "scarlet installed and the same paths; default: a local cluster)",
    )  # fmt: skip


def add_overwrite_flag(p: argparse.ArgumentParser, what: str) -> None:
    """Add ``--overwrite`` (alias ``--fresh``): start over instead of resuming."""
    p.add_argument(
        "--overwrite", "--fresh", dest="overwrite", action="store_true",
        help=f"start over: {what} (by default an earlier run into the same --out "
        "folder is resumed)",
    )  # fmt: skip

"""A real dask cluster for the tests: a scheduler and worker processes on 127.0.0.1."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path


class ExternalCluster:
    """A ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1, always stopped; a
    context manager. Each process is in a session of its own (a test may kill one, and
    its children with it); their output goes to ``folder/dask.log``.
    """

    def __init__(self, folder: Path, n_workers: int = 2) -> None:
        self.folder, self.n_workers = folder, n_workers
        self.log = (folder / "dask.log").open("a")
        self.scheduler: subprocess.Popen | None = None
        self.workers: list[subprocess.Popen] = []
        self.address = ""

    def _start(self, module: str, *args: str) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", f"distributed.cli.{module}", *args, "--no-dashboard"],
            stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip

    def __enter__(self) -> ExternalCluster:
        from distributed import Client

        file = self.folder / f"scheduler-{time.monotonic_ns()}.json"
        self.scheduler = self._start("dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                                     "--scheduler-file", str(file))  # fmt: skip
        deadline = time.monotonic() + 60
        while not self.address:
            assert self.scheduler.poll() is None, (self.folder / "dask.log").read_text()
            assert time.monotonic() < deadline, "the dask scheduler did not start"
            with contextlib.suppress(OSError, ValueError, KeyError):
                self.address = json.loads(file.read_text())["address"]
            time.sleep(0.05)
        self.workers = [
            self._start("dask_worker", self.address, "--nthreads", "1", "--host", "127.0.0.1")
            for _ in range(self.n_workers)
        ]
        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(self.n_workers, timeout=60)
        return self

    def __exit__(self, *exc: object) -> None:
        procs = [p for p in (*self.workers, self.scheduler) if p is not None]
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        self.log.close()


@contextlib.contextmanager
def external_cluster(folder: Path, n_workers: int = 2) -> Iterator[str]:
    """An :class:`ExternalCluster`; yields the scheduler's address."""
    with ExternalCluster(folder, n_workers) as cluster:
        yield cluster.address

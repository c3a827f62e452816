"""Helpers of the fault tests: the small build config, a small real disk, and a
thread that kills a process (a Dask worker, a scheduler) when a condition holds.

:class:`SmallDisk` is a real tmpfs of a few megabytes (mounting it needs root, as in
the CI container; elsewhere the tests that need it are skipped): it fills up for real,
and a "ballast" file in it is the space a user frees.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from threading import Thread
from typing import Any

from scarlet.files.toml_write import dumps

ELLIPSOID = {"shape": "ellipsoid", "axes": [3.0, 2.0, 1.5], "subdivisions": 3}


def small_document(coating: dict[str, Any] = ELLIPSOID, stl: bool = False) -> dict[str, Any]:
    """A build of a fraction of a second: a sphere core of size 10, 30 small particles
    (sizes 2 to 4.5) of ``coating``, 10 spheres per shape, a checkpoint after every
    particle, no pictures (an STL only with ``stl``).
    """
    return {
        "core": {"shape": "sphere", "subdivisions": 3, "size": 10.0},
        "coating": [coating],
        "sizes": {"values": [2.0, 2.5, 3.0, 3.5, 4.0, 4.5], "replicate": 5},
        "placement": {"cone_aperture_deg": 10.0, "seed": 1},
        "output": {"pictures": False, "stl": stl, "checkpoint_seconds": 0.0},
        "spheres": {"n_spheres": 10},
    }


def small_build(folder: Path, stl: bool = False, name: str = "build.toml", **options: Any) -> Path:
    """Write :func:`small_document` as ``folder/name``; return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(dumps(small_document(stl=stl, **options)), encoding="utf-8")
    return path


def mount(*args: str) -> bool:
    """Run ``mount ARGS``; True if it succeeded."""
    return subprocess.run(["mount", *args], capture_output=True).returncode == 0


class SmallDisk:
    """A mounted tmpfs of ``size`` bytes; :meth:`fill` leaves only so much free."""

    def __init__(self, path: Path, size: int) -> None:
        self.path, self.size = path, size
        self.ballast = path / "ballast.bin"

    def fill(self, leave: int) -> None:
        """Write a ballast file so that about ``leave`` bytes stay free."""
        self.ballast.unlink(missing_ok=True)
        free = os.statvfs(self.path).f_bavail * os.statvfs(self.path).f_frsize
        with self.ballast.open("wb") as handle:
            handle.write(b"\0" * max(free - leave, 0))

    def free_space(self) -> None:
        """Remove the ballast (what a user does when the disk is full)."""
        self.ballast.unlink(missing_ok=True)

    def read_only(self, flag: bool = True) -> None:
        """Remount the disk read-only (or writable again)."""
        assert mount("-o", f"remount,{'ro' if flag else 'rw'}", str(self.path))


def local_workers() -> list[Any]:
    """The worker processes of this process's embedded LocalCluster (psutil handles)."""
    import psutil

    return [
        child
        for child in psutil.Process().children(recursive=True)
        if any("spawn_main" in part for part in child.cmdline())
    ]


def kill_when(condition: Callable[[], bool], victims: Callable[[], list[Any]]) -> Thread:
    """Start a thread that SIGKILLs the first of ``victims()`` once ``condition()`` holds
    (polled every 5 ms, for at most 120 s); its ``killed`` attribute is the pid.
    """

    def watch() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if condition():
                found = victims()
                if found:
                    os.kill(found[0].pid, signal.SIGKILL)
                    thread.killed = found[0].pid  # type: ignore[attr-defined]
                    return
            time.sleep(0.005)

    thread = Thread(target=watch, daemon=True)
    thread.killed = None  # type: ignore[attr-defined]
    thread.start()
    return thread


def checkpoint_with(out: Path, particles: int) -> bool:
    """Whether a run of the sweep in ``out`` has a checkpoint of ``particles`` or more."""
    for path in out.glob("runs/*/checkpoint.json"):
        with contextlib.suppress(OSError, ValueError, KeyError):
            if len(json.loads(path.read_text())["placements"]["particles"]) >= particles:
                return True
    return False

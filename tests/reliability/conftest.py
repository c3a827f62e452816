"""Fixtures of the fault tests (see :mod:`reliability_support`)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from reliability_support import SmallDisk, mount


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[SmallDisk]:
    """A 4 MB tmpfs (skipped where mounting needs privileges the tests lack)."""
    path = tmp_path / f"disk-{uuid.uuid4().hex[:6]}"
    path.mkdir()
    size = 4 * 1024 * 1024
    if os.geteuid() != 0 or not mount("-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)):
        pytest.skip("mounting a tmpfs needs root")
    try:
        yield SmallDisk(path, size)
    finally:
        with contextlib.suppress(AssertionError):
            SmallDisk(path, size).read_only(False)
        subprocess.run(["umount", "-l", str(path)], check=False)

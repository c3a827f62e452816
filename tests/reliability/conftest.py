"""Fixtures of the fault tests (see :mod:`tests.support.faults`) and the hypothesis
profiles of the property tests (``SCARLET_HYPOTHESIS_PROFILE``: ``default`` or
``thorough``).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from tests.support.faults import SmallDisk, mount

#: Property tests: a few examples in the default test set (seconds), many when hunting.
settings.register_profile(
    "default", max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("SCARLET_HYPOTHESIS_PROFILE", "default"))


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

"""Shared fixtures and markers of every test folder.

A private preprocessing cache, the shapes the tests read (every file is in the
repository, :mod:`tests.support.paths`: the shipped example shapes, the L-shape and the
scanned particle of SCARLET-1.0, BSD-2 licence in ``LICENSE-SCARLET.txt``;
``tests/data/Menger2.stl``, the study's level-2 Menger sponge, same licence; and meshes
the fixtures generate), and the ``numba`` marker: a test of a compiled kernel is marked
``@pytest.mark.numba`` and skipped where numba is not installed (or ``SCARLET_NO_JIT``
is set).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import trimesh

from scarlet.runtime.jit import AVAILABLE as NUMBA_AVAILABLE
from tests.support.paths import SHAPES, TEST_DATA


def pytest_runtest_setup(item: pytest.Item) -> None:
    """Skip a test marked ``numba`` where the compiled kernels are not in use."""
    if item.get_closest_marker("numba") is not None and not NUMBA_AVAILABLE:
        pytest.skip("numba is not installed (pip install 'scarlet-aggregates[fast]')")


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Keep the tests' sphere packings and convex parts out of the user's cache
    (CI sets SCARLET_CACHE_DIR itself; keep that one if given).
    """
    if "SCARLET_CACHE_DIR" not in os.environ:
        os.environ["SCARLET_CACHE_DIR"] = str(tmp_path_factory.mktemp("scarlet-cache"))
    os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def l_shape_stl() -> Path:
    """The L-shape of SCARLET-1.0 (eight disjoint blocks in one file)."""
    return SHAPES / "L_shaped.stl"


@pytest.fixture(scope="session")
def particle_stl() -> Path:
    """The scanned volcanic particle of SCARLET-1.0 (non-convex, nearly closed)."""
    return SHAPES / "particle.stl"


@pytest.fixture(scope="session")
def menger2_stl() -> Path:
    """The level-2 Menger sponge of SCARLET-1.0 (a unit cube standing on a corner)."""
    return TEST_DATA / "Menger2.stl"


@pytest.fixture(scope="session")
def open_stl(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A binary STL that stays open after merging: a sphere of diameter 2 with a cap of
    faces removed, so that its hole is far too large to fill without ``repair``).
    """
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    keep = mesh.triangles_center[:, 2] < 0.8
    mesh.update_faces(keep)
    mesh.remove_unreferenced_vertices()
    path = tmp_path_factory.mktemp("open") / "open_cap.stl"
    mesh.export(path)
    return path

"""Memory estimates: a phase that cannot fit is refused up front, with what to do."""

import numpy as np
import pytest

import scarlet.runtime.memory
from scarlet.errors import ScarletError
from scarlet.placements import Aggregate, Placement
from scarlet.printing.export import LATER_BYTES_PER_TRIANGLE
from scarlet.printing.necks import NECK_TRIANGLES
from scarlet.printing.union import check_memory
from scarlet.runtime.memory import available_bytes, require
from scarlet.shapes.shape import load_shape
from scarlet_exact.backend import ExactBackend
from tests.support.exact_growth import SPHERE


def test_a_phase_that_fits_runs_and_one_that_does_not_is_refused_with_advice():
    require("a small phase", 1e6, "nothing", available=2**30)
    with pytest.raises(
        ScarletError, match=r"^the union needs about 2\.0 GB.*1\.0 GB is avail.*: do x"
    ):
        require("the union", 2 * 2**30, "do x", available=2**30)
    free = available_bytes()
    assert free is None or free > 0


def test_exact_export_too_big_for_memory_is_refused_before_anything_is_written(
    tmp_path, monkeypatch
):
    backend = ExactBackend({"decomposition": "none"}, cache_root=False)
    body = backend.prepare(load_shape(SPHERE, "."))
    core = Placement(SPHERE, 1.0, np.eye(3), np.zeros(3))
    aggregate = Aggregate(core, [Placement(SPHERE, 1.0, np.eye(3), [1.0, 0.0, 0.0])])
    monkeypatch.setattr(scarlet.runtime.memory, "available_bytes", lambda: 1_000_000)
    with pytest.raises(ScarletError, match=r"the union of [\d,]+ triangles.*stl = false"):
        backend.export(aggregate, {SPHERE: body}, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_the_full_27sk21_exact_export_fits_24_gb_and_is_refused_clearly_below(monkeypatch):
    """The estimate of the 5,210-particle 27Sk21 loose export at 50 mm (1,010,454
    simplified particle triangles and 9,093 necks, measured) fits a 24 GB machine; on
    one with 3 GB free it is refused before the union, naming the file and the way out.
    """
    n_triangles = 1_010_454 + NECK_TRIANGLES * 9_093
    monkeypatch.setattr(scarlet.runtime.memory, "available_bytes", lambda: 24 * 2**30)
    need = check_memory(n_triangles, "out/aggregate.stl", LATER_BYTES_PER_TRIANGLE)
    assert 2**30 < need < 0.5 * 24 * 2**30
    monkeypatch.setattr(scarlet.runtime.memory, "available_bytes", lambda: 3 * 2**30)
    with pytest.raises(
        ScarletError,
        match=rf"^out/aggregate.stl: the union of {n_triangles:,} triangles needs about "
        r"\d+\.\d GB of memory and 3\.0 GB is available: .*stl = false",
    ):
        check_memory(n_triangles, "out/aggregate.stl", LATER_BYTES_PER_TRIANGLE)

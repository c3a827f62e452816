"""The one parallel runner: store reuse, order, failures."""

from __future__ import annotations

import pytest

from scarlet.errors import ScarletError
from scarlet.runtime.parallel import check_workers, run_tasks


class DictStore:
    def __init__(self, held: dict[int, int]):
        self.held = dict(held)
        self.saved: list[int] = []

    def load(self, task: int) -> int | None:
        return self.held.get(task)

    def save(self, task: int, result: int) -> None:
        self.held[task] = result
        self.saved.append(task)


def square(x: int) -> int:
    if x < 0:
        raise ValueError(f"negative {x}")
    return x * x


def test_results_in_task_order_and_stored_ones_not_rerun():
    # In process; the Dask path is run by the sweep and compare tests.
    store = DictStore({3: -9})  # a stored result wins over recomputing it
    seen, resumed = [], []
    results = run_tasks(
        square, [1, 2, 3, 4], n_workers=1, store=store,
        on_result=lambda i, r: seen.append(i), on_resume=resumed.append,
    )  # fmt: skip
    assert results == [1, 4, -9, 16]
    assert sorted(seen) == [0, 1, 3] and resumed == [1]
    assert sorted(store.saved) == [1, 2, 4]


def test_a_raising_task_becomes_its_on_lost_result_or_propagates():
    results = run_tasks(square, [2, -1], n_workers=1, on_lost=lambda i, e: str(e))
    assert results == [4, "negative -1"]
    with pytest.raises(ValueError, match="negative"):
        run_tasks(square, [-1], n_workers=1)


def test_worker_flags_are_checked():
    with pytest.raises(ScarletError, match="--workers 0: give at least 1"):
        check_workers(None, 0)
    with pytest.raises(ScarletError, match="existing cluster"):
        check_workers("tcp://127.0.0.1:1", 2)

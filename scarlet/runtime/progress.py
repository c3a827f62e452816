"""Progress of the phases a user waits for (preprocessing, placement, union, export, ...).

Library code wraps every long phase in :func:`task` and calls ``advance`` as it goes;
nothing is shown unless the caller switched progress on with :func:`enable` (the command
line does, unless ``--no-progress``), so library use, tests and worker processes stay
quiet. Bars go to standard error.

Example
-------
>>> from scarlet.runtime import progress
>>> with progress.task("uniting", total=3, unit="piece") as bar:
...     for _ in range(3):
...         bar.advance()
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol

_state = {"enabled": False}


class Task(Protocol):
    """A running phase: call :meth:`advance` after each step."""

    def advance(self, steps: int = 1) -> None:
        """Record ``steps`` more steps done."""


class _Silent:
    def advance(self, steps: int = 1) -> None:
        pass


class _Bar:
    def __init__(self, description: str, total: int | None, unit: str) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=total, desc=description, unit=unit, file=sys.stderr, dynamic_ncols=True
        )

    def advance(self, steps: int = 1) -> None:
        self._bar.update(steps)

    def close(self) -> None:
        self._bar.close()


def enable(on: bool = True) -> None:
    """Show progress bars (on standard error) for the phases that follow."""
    _state["enabled"] = on


@contextmanager
def task(description: str, total: int | None = None, unit: str = "step") -> Iterator[Task]:
    """A phase with a progress bar when progress is enabled, silent otherwise.

    Parameters
    ----------
    description
        What the phase does, as a user reads it (e.g. ``"convex decomposition of L.stl"``).
    total
        Number of steps, or ``None`` if unknown (the bar then counts without an end).
    unit
        Name of one step (``"particle"``, ``"piece"``, ...).

    Yields
    ------
    Task
        Call ``advance(steps)`` as steps finish.
    """
    if not _state["enabled"]:
        yield _Silent()
        return
    bar = _Bar(description, total, unit)
    try:
        yield bar
    finally:
        bar.close()

"""The coating particle list: sizes from the config, their order and their shapes."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scarlet.config.build_config import CoatingConfig, SizesConfig
from scarlet.errors import ConfigError
from scarlet.placements import ShapeSpec

_COUNT_NAMES = ("count", "counts", "n", "number", "frequency")


def read_size_table(path: str | Path, column: str | None = None) -> list[float]:
    """Read a size table: one size column and, optionally, a count column.

    The first row may be a header. The size column is ``column`` if given, else the first
    column; a column named ``count`` (or ``counts``, ``n``, ``number``, ``frequency``)
    repeats each size that many times.

    Raises
    ------
    ConfigError
        Naming the file and row for a non-numeric, negative, zero or non-finite entry.
    """
    file = Path(path)
    try:
        rows = [r for r in csv.reader(file.read_text(encoding="utf-8-sig").splitlines()) if r]
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"[sizes] file {file}: cannot read ({exc})") from None
    if not rows:
        raise ConfigError(f"[sizes] file {file}: the table is empty")
    header = [h.strip() for h in rows[0]]
    has_header = not _is_number(header[0])
    names = [h.lower() for h in header] if has_header else []
    body = rows[1:] if has_header else rows
    size_col = 0
    if column is not None:
        if column.lower() not in names:
            raise ConfigError(f"[sizes] column = {column!r}: {file} has columns {header}")
        size_col = names.index(column.lower())
    count_col = next((names.index(n) for n in _COUNT_NAMES if n in names), None)
    sizes: list[float] = []
    for line_no, row in enumerate(body, start=2 if has_header else 1):
        try:
            size = float(row[size_col])
            count = 1 if count_col is None else float(row[count_col])
        except (ValueError, IndexError):
            raise ConfigError(f"[sizes] file {file}, line {line_no}: not a number: {row}") from None
        if not (math.isfinite(size) and size > 0):
            raise ConfigError(f"[sizes] file {file}, line {line_no}: size {size} must be positive")
        if not (math.isfinite(count) and count >= 0 and count == int(count)):
            raise ConfigError(
                f"[sizes] file {file}, line {line_no}: count {count} must be a whole number ≥ 0"
            )
        sizes.extend([size] * int(count))
    return sizes


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class Arrival:
    """One coating particle to place: its size (in the config's convention) and shape."""

    size: float
    shape: ShapeSpec
    #: Built-in shape whose proportions convert ``size`` (see ``[[coating]] size_as``).
    size_as: str | None = None


def plan_arrivals(
    sizes: SizesConfig, coating: tuple[CoatingConfig, ...], rng: np.random.Generator
) -> list[Arrival]:
    """Resolve the size list, order it and assign a coating shape to each size.

    Sizes come from ``values`` or the table ``file``, repeated ``replicate`` times (the
    paper's N_A), cut to ``[min, max)``, then ordered at random (a permutation drawn from
    ``rng``) or largest first. Each size gets a shape drawn (by ``weight``) among the
    coating shapes whose ``size_range`` contains it (all shapes without a range do).

    Raises
    ------
    ConfigError
        If a size falls in no coating shape's range.
    """
    values = list(sizes.values) if sizes.values else []
    if sizes.file:
        values = read_size_table(sizes.file, sizes.column)
    values = values * sizes.replicate
    if sizes.min is not None:
        values = [v for v in values if v >= sizes.min]
    if sizes.max is not None:
        values = [v for v in values if v < sizes.max]
    array = np.asarray(values, dtype=float)
    if sizes.order == "random":
        array = array[rng.permutation(len(array))]
    else:
        array = np.sort(array, kind="stable")[::-1]
    arrivals = []
    for size in array:
        eligible = [
            c for c in coating if c.size_range is None or c.size_range[0] <= size < c.size_range[1]
        ]
        if not eligible:
            raise ConfigError(
                f"[[coating]] no coating shape covers size {size:g} "
                "(extend a size_range or add a shape without one)"
            )
        if len(eligible) == 1:
            chosen = eligible[0]
        else:
            weights = np.array([c.weight for c in eligible])
            chosen = eligible[int(rng.choice(len(eligible), p=weights / weights.sum()))]
        arrivals.append(Arrival(float(size), chosen.shape, chosen.size_as))
    return arrivals

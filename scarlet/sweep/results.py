"""The results of a sweep: ``results.csv`` and the summary plots.

``results.csv`` has one row per run: ``run``, ``folder``, ``set``, ``label``,
``repetition``, ``seed``, one column per swept key, ``status`` (``ok`` or ``failed``),
``run_time_s``, every number of the run's ``metrics.json``, and ``error``. It is
rewritten atomically whenever a run finishes, so it is always a valid table.

The plots, written next to it:

* ``porosity_vs_collisions.png`` — porosity against the number of collisions, the mean
  and 16–84 % band of the repetitions of each parameter set (from each ``history.csv``);
  a sweep of more than 10 parameter sets gets ``porosity_vs_collisions_01.png``, ``_02``,
  ... with 10 sets each (and a sweep of one-particle aggregates none);
* ``porosity_vs_<key>.png`` — final porosity against each swept key, mean ± one
  standard deviation over the repetitions, one line per combination of the other keys
  (a labelled ``[[runs]]`` entry is one line, named by its label; the keys that only
  labelled entries set get no plot of their own).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.errors import ScarletError
from scarlet.files import atomic
from scarlet.sweep.spec import SweepSpec, format_value

RESULTS_NAME = "results.csv"
#: Columns before the swept keys, and between them and the metrics.
LEADING = ("run", "folder", "set", "label", "repetition", "seed")
MIDDLE = ("status", "run_time_s")
TRAILING = ("error",)
#: Parameter sets per porosity-vs-collisions figure (more are split over numbered files).
BANDS_PER_PLOT = 10


def columns(spec: SweepSpec, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Column order of results.csv: run facts, swept keys, status, metrics, error."""
    fixed = {*LEADING, *spec.keys, *MIDDLE, *TRAILING}
    metrics = dict.fromkeys(k for row in rows for k in row if k not in fixed)
    return [*LEADING, *spec.keys, *MIDDLE, *metrics, *TRAILING]


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)


def write_results(path: Path, spec: SweepSpec, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write results.csv atomically (one row per run, in the given order)."""
    names = columns(spec, rows)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(names)
    for row in rows:
        writer.writerow([_cell(row.get(name)) for name in names])
    atomic.write_text(path, buffer.getvalue())


def check_results(path: Path, spec: SweepSpec, rows: Mapping[str, Mapping[str, Any]]) -> str | None:
    """Check an existing results.csv against the rows known from the run folders.

    Parameters
    ----------
    path
        The results.csv of an earlier session (it need not exist).
    spec
        The sweep.
    rows
        Run name -> row, for the runs whose outcome is known now (found complete, or
        invalid).

    Returns
    -------
    str or None
        A one-line message if the file is unreadable, truncated, or a line of it
        disagrees with its run (damaged or edited); ``None`` if it agrees.
    """
    try:
        with path.open(encoding="utf-8", newline="") as handle:
            reader = csv.DictReader(handle)
            lines = list(reader)
            fields = [name for name in reader.fieldnames or () if name]
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        return f"{path}: cannot be read ({exc})"
    if fields[: len(LEADING)] != list(LEADING):
        return f"{path}: not a results table (its header is damaged)"
    for line in lines:
        row = rows.get(line.get("run") or "")
        if row is None:
            continue
        if any(line.get(name) != _cell(row.get(name)) for name in fields):
            return f"{path}: the line of run {line['run']} disagrees with its run folder"
    return None


def read_history(folder: Path) -> np.ndarray:
    """The porosity column of a run's ``history.csv`` (one value per collision)."""
    path = folder / "history.csv"
    try:
        with path.open(encoding="utf-8", newline="") as handle:
            return np.array([float(row["porosity"]) for row in csv.DictReader(handle)])
    except (OSError, KeyError, ValueError) as exc:
        raise ScarletError(f"{path}: cannot read the porosity history ({exc})") from None


def _numeric(values: Sequence[Any]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _file_name(key: str) -> str:
    return "porosity_vs_" + re.sub(r"[^A-Za-z0-9_.-]+", "_", key) + ".png"


def plotted_keys(spec: SweepSpec) -> list[str]:
    """Swept keys that get a final-porosity plot.

    All but those that only labelled
    ``[[runs]]`` entries set (their label names the combination, e.g. one shape's e and f
    set on both the core and the coating, so they are not separate axes).
    """
    return [
        key
        for key in spec.keys
        if any(key not in s.entry_keys or not s.label for s in spec.sets if key in s.values)
    ]


def write_plots(out: Path, spec: SweepSpec, rows: Sequence[Mapping[str, Any]]) -> list[Path]:
    """Write the summary plots of the finished runs; return their paths.

    Runs that failed are left out; a swept key that takes a single value among the
    finished runs gets no plot of its own.
    """
    from scarlet.plotting.charts import plot_bands, plot_xy

    ok = [row for row in rows if row["status"] == "ok"]
    if not ok:
        return []
    written = []
    curves: dict[str, list[np.ndarray]] = defaultdict(list)
    for row in ok:
        history = read_history(out / row["folder"])
        if len(history):
            curves[spec.sets[row["set"]].describe(spec.keys, spec.keys)].append(history)
    # Aggregates of one coating particle (e.g. particle pairs) have no curve to show.
    labels = [label for label, reps in curves.items() if max(len(c) for c in reps) > 1]
    chunks = [labels[i : i + BANDS_PER_PLOT] for i in range(0, len(labels), BANDS_PER_PLOT)]
    for number, chunk in enumerate(chunks, start=1):
        suffix = f"_{number:02d}" if len(chunks) > 1 else ""
        path = out / f"porosity_vs_collisions{suffix}.png"
        part = f" ({number}/{len(chunks)})" if len(chunks) > 1 else ""
        plot_bands({label: curves[label] for label in chunk}, path,
                   title=f"{spec.title}: porosity vs collisions{part}")  # fmt: skip
        written.append(path)

    for key in plotted_keys(spec):
        values = [row[key] for row in ok]
        distinct = list(dict.fromkeys(json.dumps(v, sort_keys=True) for v in values))
        if len(distinct) < 2:
            continue
        numeric = _numeric(values)
        others = tuple(k for k in spec.keys if k != key)
        series: dict[str, dict[Any, list[float]]] = defaultdict(lambda: defaultdict(list))
        for row in ok:
            legend = spec.sets[row["set"]].describe(others, spec.keys)
            x = row[key] if numeric else distinct.index(json.dumps(row[key], sort_keys=True))
            series[legend][x].append(float(row["porosity"]))
        points = {}
        for legend, by_x in series.items():
            xs = list(by_x)
            means = [float(np.mean(by_x[x])) for x in xs]
            spread = [float(np.std(by_x[x], ddof=1)) if len(by_x[x]) > 1 else 0.0 for x in xs]
            points[legend] = (xs, means, spread if any(len(by_x[x]) > 1 for x in xs) else None)
        label = key
        if not numeric:
            names = [format_value(json.loads(d)) for d in distinct]
            label += " (" + ", ".join(f"{i} = {n}" for i, n in enumerate(names)) + ")"
        path = out / _file_name(key)
        plot_xy(points, path, label, "final porosity φ",
                f"{spec.title}: mean ± 1 s.d. over repetitions")  # fmt: skip
        written.append(path)
    return written

"""The output folder of a build (SPEC §7), every file written atomically.

``metrics.json``, ``placements.json``, ``history.csv``, the backend's files
(``aggregate.stl``, and ``spheres.csv`` for the sphere backend), ``aggregate.png`` and
``porosity.png``. While a build runs, ``checkpoint.json`` holds its progress; it is
removed once every output file is written.
"""

from __future__ import annotations

import csv
import io
import platform
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from scarlet import atomic
from scarlet.build import CHECKPOINT_NAME, BuildResult, ProgressCallback, start
from scarlet.config import BuildConfig
from scarlet.errors import ScarletError
from scarlet.metrics import HISTORY_COLUMNS

_VERSIONED = (
    "scarlet-aggregates",
    "numpy",
    "scipy",
    "trimesh",
    "python-fcl",
    "manifold3d",
    "coacd",
)


def versions() -> dict[str, str]:
    """Versions of Python and of the packages that determine the results."""
    out = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def history_csv(history: Sequence[dict[str, float]]) -> str:
    """The porosity history as CSV text (one row per placed particle)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=HISTORY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in history:
        writer.writerow(
            {k: repr(row[k]) if isinstance(row[k], float) else row[k] for k in HISTORY_COLUMNS}
        )
    return buffer.getvalue()


def write_outputs(result: BuildResult, out_dir: str | Path) -> dict[str, Any]:
    """Write the full output folder of a finished build; return the metrics document."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.aggregate.save(out / "placements.json")
    atomic.write_text(out / "history.csv", history_csv(result.history))
    config = result.config
    exported = result.backend.export(result.aggregate, result.bodies, out, config.print)
    if config.output.pictures:
        from scarlet.plots import length_unit_label, plot_history, plot_placements

        title = (
            f"{result.metrics['n_particles']} particles, porosity {result.metrics['porosity']:.3f}"
            f" ({result.backend.name} backend)"
        )
        unit = length_unit_label(config.material.length_unit)
        plot_placements(
            result.aggregate, result.shapes, out / "aggregate.png", title=title, unit=unit
        )
        plot_history(result.history, out / "porosity.png", title=title, unit=unit)
    n = max(result.metrics["n_particles"], 1)
    doc = {
        **result.metrics,
        **exported,
        "time_per_particle_s": result.metrics["wall_time_s"] / n,
        "shapes": result.shape_reports,
        "version": versions()["scarlet-aggregates"],
        "versions": versions(),
        "config": config.to_dict(),
    }
    atomic.write_json(out / "metrics.json", doc)
    return doc


def build_to_folder(
    config: BuildConfig,
    out_dir: str | Path,
    *,
    resume: bool = False,
    overwrite: bool = False,
    progress: ProgressCallback | None = None,
    cache_root: str | Path | bool | None = None,
) -> dict[str, Any]:
    """Grow an aggregate and write its output folder, checkpointing as it goes.

    Parameters
    ----------
    config
        Validated build config.
    out_dir
        Output folder (created if needed).
    resume
        Continue an interrupted build from ``out_dir/checkpoint.json``.
    overwrite
        Start over even though ``out_dir`` holds an interrupted build.
    progress
        Called after every particle with (placed, total, porosity).
    cache_root
        Preprocessing cache root.

    Returns
    -------
    dict
        The ``metrics.json`` document.

    Raises
    ------
    ScarletError
        If ``out_dir`` holds an interrupted build and neither ``resume`` nor ``overwrite``
        is given.
    """
    out = Path(out_dir)
    checkpoint = out / CHECKPOINT_NAME
    if checkpoint.is_file() and not (resume or overwrite):
        raise ScarletError(
            f"{out} holds an interrupted build: add --resume to continue it "
            "or --overwrite to start over"
        )
    if out.exists() and not out.is_dir():
        raise ScarletError(f"--out {out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    grower = start(config, checkpoint, resume, cache_root)
    result = grower.run(checkpoint, progress)
    doc = write_outputs(result, out)
    checkpoint.unlink(missing_ok=True)
    return doc

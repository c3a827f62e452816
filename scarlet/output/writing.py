"""The output folder of a build (specification §7), every file written atomically.

``metrics.json``, ``placements.json``, ``history.csv``, the backend's files
(``aggregate.stl``, and ``spheres.csv`` for the sphere backend), ``aggregate.png`` and
``porosity.png``. While a build runs, ``checkpoint.json`` holds its progress; it is
removed once every output file is written, after ``metrics.json`` says
``"complete": true`` (:mod:`scarlet.output.folder_state`).
"""

from __future__ import annotations

import csv
import io
import math
import platform
import time
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from scarlet.config.build_config import BuildConfig
from scarlet.files import atomic
from scarlet.files.json_read import write_checked_json
from scarlet.growth.driver import start
from scarlet.growth.result import BuildResult, ProgressCallback
from scarlet.metrics.growth_metrics import HISTORY_COLUMNS
from scarlet.output.folder_state import CHECKPOINT_NAME, METRICS_NAME, prepare_build_folder
from scarlet.output.lock import folder_lock
from scarlet.runtime import progress as _progress
from scarlet.shapes.cluster import refuse_source_folder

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
    """The growth history as CSV text.

    One row per placed particle (:data:`~scarlet.metrics.growth_metrics.HISTORY_COLUMNS`)
    or, for cluster–cluster growth, one per merge (the columns of its rows).
    """
    columns = list(history[0]) if history else list(HISTORY_COLUMNS)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in history:
        writer.writerow({k: repr(row[k]) if isinstance(row[k], float) else row[k] for k in columns})
    return buffer.getvalue()


def metrics_document(
    result: BuildResult,
    *,
    complete: bool,
    exported: Mapping[str, Any] | None = None,
    timings: Mapping[str, float] | None = None,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``metrics.json`` document of a build (the one place it is assembled).

    Parameters
    ----------
    result
        The finished placement.
    complete
        Whether every output file is written (the ``"complete"`` marker that
        ``--overwrite``, ``--resume``, sweeps and the validation read).
    exported
        Facts the backend's export returned (merged at the top level).
    timings
        Seconds per phase (``preprocessing``, ``placement``, ``outputs``, ``pictures``,
        ``export``); default: the result's own (preprocessing and placement).
    extra
        More top-level entries (e.g. the validation's own facts).
    """
    phases = dict(timings if timings is not None else result.metrics["timings_s"])
    total = float(sum(phases.values()))
    n = max(result.metrics["n_particles"], 1)
    return {
        **result.metrics,
        **(exported or {}),
        "timings_s": {**phases, "total": total},
        "wall_time_s": total,
        "time_per_particle_s": phases.get("placement", math.nan) / n,
        "shapes": result.shape_reports,
        "version": versions()["scarlet-aggregates"],
        "versions": versions(),
        "config": result.config.to_dict(),
        **(extra or {}),
        "complete": complete,
    }


def write_pictures(result: BuildResult, out: Path) -> None:
    """``aggregate.png`` and ``porosity.png`` of a finished build."""
    from scarlet.config.units import length_unit_label
    from scarlet.plotting.history import plot_history
    from scarlet.plotting.render import plot_placements

    growth = result.metrics.get("growth")
    what = (
        f"{growth['monomers']} monomers, {growth['pairing']} cluster-cluster"
        if growth
        else f"{result.metrics['n_particles']} particles"
    )
    title = f"{what}, porosity {result.metrics['porosity']:.3f} ({result.backend.name} backend)"
    unit = length_unit_label(result.config.material.length_unit)
    with _progress.task("drawing pictures", total=2, unit="picture") as bar:
        plot_placements(
            result.aggregate, result.shapes, out / "aggregate.png", title=title, unit=unit
        )
        bar.advance()
        plot_history(
            result.history, out / "porosity.png", title=title, unit=unit, per_merge=bool(growth)
        )
        bar.advance()


def export_step(result: BuildResult, out: Path) -> dict[str, Any]:
    """The export phase: the backend's files (``aggregate.stl``, ...); returns its facts.

    A separate step of its own, run after ``metrics.json`` (marked unfinished) and the
    pictures are written, so an interruption here never loses the placement.
    """
    with _progress.task(f"exporting ({result.backend.name} backend)", total=1, unit="step") as bar:
        exported = result.backend.export(result.aggregate, result.bodies, out, result.config.print)
        bar.advance()
    return exported


def write_outputs(
    result: BuildResult, out_dir: str | Path, timings: Mapping[str, float] | None = None
) -> dict[str, Any]:
    """Write the full output folder of a finished build; return the metrics document.

    The phases, in the one order every build uses: ``placements.json``,
    ``history.csv`` and ``metrics.json`` marked ``"complete": false``; the pictures;
    the export; ``metrics.json`` again with the export's facts and ``"complete": true``.

    Parameters
    ----------
    result
        The finished placement.
    out_dir
        Output folder (created if needed).
    timings
        Seconds per phase so far (default: the result's preprocessing and placement).
    """
    out = atomic.make_folder(out_dir)
    phases = dict(timings if timings is not None else result.metrics["timings_s"])
    started = time.perf_counter()
    result.aggregate.save(out / "placements.json")
    atomic.write_text(out / "history.csv", history_csv(result.history))
    write_checked_json(out / METRICS_NAME, metrics_document(result, complete=False, timings=phases))
    phases["outputs"] = time.perf_counter() - started
    if result.config.output.pictures:
        started = time.perf_counter()
        write_pictures(result, out)
        phases["pictures"] = time.perf_counter() - started
    exported: dict[str, Any] = {}
    if result.config.output.stl:
        started = time.perf_counter()
        exported = export_step(result, out)
        phases["export"] = time.perf_counter() - started
    doc = metrics_document(result, complete=True, exported=exported, timings=phases)
    write_checked_json(out / METRICS_NAME, doc)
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

    Placement saves ``checkpoint.json`` as it goes and once more when it ends; the
    outputs follow in the order of :func:`write_outputs`; the checkpoint is removed
    last. An interruption at any point therefore loses no placement, and ``--resume``
    after placement only writes the outputs.

    Parameters
    ----------
    config
        Validated build config.
    out_dir
        Output folder (created if needed).
    resume
        Continue the unfinished build in ``out_dir`` (an error if there is none).
    overwrite
        Start over, replacing whatever build ``out_dir`` holds.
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
        If ``out_dir`` holds a finished build and ``overwrite`` is not given, an
        unfinished one and neither flag is given, or nothing to resume with ``resume``
        (see :func:`scarlet.output.folder_state.prepare_build_folder`), or another
        build is running in it (:func:`scarlet.output.lock.folder_lock`).
    ConfigError
        If ``out_dir`` holds a saved aggregate that the build uses as a shape.
    FileWriteError
        If a file cannot be written (the disk full, a read-only folder); the files
        already written stay whole and the build resumes once the cause is fixed.
    """
    out = Path(out_dir)
    refuse_source_folder([config.core.shape, *(c.shape for c in config.coating)], out)
    with folder_lock(out, "build"):
        resuming = prepare_build_folder(out, resume=resume, overwrite=overwrite)
        return _build(config, out, resuming, progress, cache_root)


def _build(
    config: BuildConfig,
    out: Path,
    resuming: bool,
    progress: ProgressCallback | None,
    cache_root: str | Path | bool | None,
) -> dict[str, Any]:
    """:func:`build_to_folder` in a checked, locked folder."""
    checkpoint = out / CHECKPOINT_NAME
    grower = start(config, checkpoint, resuming, cache_root)
    description, unit = grower.step_label
    with _progress.task(description, total=grower.total_steps, unit=unit) as bar:
        bar.advance(grower.steps_done)

        def placed(done: int, of: int, porosity: float) -> None:
            bar.advance()
            if progress is not None:
                progress(done, of, porosity)

        result = grower.run(checkpoint, placed)
    timings = dict(grower.timings)
    # The placement scene (collision trees, envelope) is not needed by the outputs: free
    # it before the export, whose union needs the memory (2 GB at 5,000 exact particles).
    del grower
    doc = write_outputs(result, out, timings)
    checkpoint.unlink(missing_ok=True)
    return doc

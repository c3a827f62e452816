"""Running the builds of a sweep: run folders, the worker task, and the Dask client.

Each run lives in its own folder, ``runs/pPPP-rRR/``: the normal output folder of
``scarlet build`` plus ``run.json``, which records what the run is (its build config
document, base folder and seed) and, once it has finished, how long it took. A folder is

* **complete** when its ``metrics.json`` says ``"complete": true`` (the marker every
  build writes last, :mod:`scarlet.output.folder_state`) — it is never built again;
* **interrupted** when it has ``checkpoint.json`` — the build resumes from it;
* **new** otherwise.

The worker task, :func:`execute_run`, takes and returns plain data (dicts of config
documents, paths and numbers) so that it runs on any Dask worker that has scarlet
installed and sees the same file system. It checks the folder's state itself, so a
task that Dask runs twice (e.g. after a worker was lost) does not build twice.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from scarlet.errors import DamagedFileError, ScarletError
from scarlet.files.json_read import read_json, write_checked_json
from scarlet.output.folder_state import (
    CHECKPOINT_NAME,
    METRICS_NAME,
    is_complete,
    prepare_build_folder,
)

RUN_RECORD = "run.json"
#: Fields of ``run.json`` that identify a run; a folder whose record differs is another run.
IDENTITY = ("seed", "base_dir", "document")


def numeric_metrics(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """The top-level numbers of a ``metrics.json`` document (``None`` where undefined).

    The seed is left out (results.csv has its own column); nested tables (per-shape
    facts, versions, the config) and strings are left out too.
    """
    return {
        key: value
        for key, value in metrics.items()
        if key != "seed" and (value is None or isinstance(value, int | float))
    }


def has_build(folder: Path) -> bool:
    """True if a build has started writing into ``folder`` (checkpoint or outputs)."""
    return any((folder / name).is_file() for name in (METRICS_NAME, CHECKPOINT_NAME))


def discard_damaged(folder: Path) -> str | None:
    """Empty a run folder whose ``run.json``, ``metrics.json`` or checkpoint is damaged.

    Such a run cannot be trusted nor resumed; built again from the start, it gives the
    same aggregate (its seed is in the sweep), so nothing is lost but time.

    Returns
    -------
    str or None
        The message naming the damaged file, or ``None`` if nothing was damaged (and
        nothing removed).
    """
    try:
        for name in (RUN_RECORD, CHECKPOINT_NAME):
            if (folder / name).is_file():
                read_json(folder / name, name)
        is_complete(folder)  # reads metrics.json
    except DamagedFileError as exc:
        prepare_build_folder(folder, resume=False, overwrite=True)
        (folder / RUN_RECORD).unlink(missing_ok=True)
        return str(exc)
    return None


def check_folder(folder: Path, record: Mapping[str, Any]) -> bool:
    """Check that ``folder`` holds this run, or nothing yet; write nothing.

    Returns
    -------
    bool
        True if the folder must get ``record`` as its ``run.json`` (it is new, or it
        holds only the record of a run that never started).

    Raises
    ------
    ScarletError
        If the folder holds a build of another run (different config, base folder or
        seed: the sweep file or the base config changed), or a build without a
        ``run.json``.
    """
    record_file = folder / RUN_RECORD
    if not record_file.is_file():
        if has_build(folder):
            raise ScarletError(
                f"{folder} holds a build that this sweep did not make (no {RUN_RECORD}); "
                "use a new --out folder"
            )
        return True
    saved = read_json(record_file)
    expected = json.loads(json.dumps({k: record[k] for k in IDENTITY}))
    changed = [k for k in IDENTITY if saved.get(k) != expected[k]]
    if not changed:
        return False
    if not has_build(folder):
        return True
    raise ScarletError(
        f"{folder} holds a run made with other settings ({', '.join(changed)} changed: "
        "the sweep file or its base config was edited since). Run the sweep with the "
        "settings it was started with, or use a new --out folder"
    )


def execute_run(task: Mapping[str, Any]) -> dict[str, Any]:
    """Build one run into its folder (the Dask task); never raises for a failed build.

    Parameters
    ----------
    task
        Plain data: ``folder`` (absolute path), ``document`` (the run's build config),
        ``base_dir`` (for its relative paths) and ``cache_root`` (preprocessing cache).

    Returns
    -------
    dict
        ``status`` (``"ok"`` or ``"failed"``), ``error`` (``"Type: message"`` or ``""``),
        ``run_time_s`` (wall time of this execution, or of the original one for a run
        found complete), ``metrics`` (the numbers of ``metrics.json``) and ``built``
        (False if the folder was already complete).
    """
    from scarlet.config.build_config import BuildConfig
    from scarlet.output.writing import build_to_folder

    folder = Path(task["folder"])
    started = time.perf_counter()
    try:
        if is_complete(folder):
            record = read_json(folder / RUN_RECORD)
            metrics = read_json(folder / METRICS_NAME)
            return _outcome("ok", "", record.get("run_time_s"), metrics, built=False)
        config = BuildConfig.from_dict(task["document"], task["base_dir"])
        resume = (folder / CHECKPOINT_NAME).is_file()
        # Not complete and nothing to resume: whatever build files are left, start over.
        metrics = build_to_folder(
            config, folder, resume=resume, overwrite=not resume, cache_root=task["cache_root"]
        )
        elapsed = time.perf_counter() - started
        record = read_json(folder / RUN_RECORD)
        write_checked_json(folder / RUN_RECORD, {**record, "run_time_s": elapsed})
        return _outcome("ok", "", elapsed, metrics, built=True)
    except Exception as exc:  # a failed run is recorded and the sweep goes on
        elapsed = time.perf_counter() - started
        return _outcome("failed", f"{type(exc).__name__}: {exc}", elapsed, {}, built=True)


def _outcome(
    status: str, error: str, run_time: float | None, metrics: Mapping[str, Any], *, built: bool
) -> dict[str, Any]:
    return {
        "status": status,
        "error": error,
        "run_time_s": run_time,
        "metrics": numeric_metrics(metrics),
        "built": built,
    }

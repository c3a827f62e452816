"""What an output folder holds, and whether a build may write into it.

A build writes its files in one order (see :mod:`scarlet.output.writing`); ``metrics.json``
carries ``"complete": false`` until the last phase has written its files and
``"complete": true`` after. That marker is the one meaning of "finished" for
``scarlet build`` (``--resume``, ``--overwrite``), sweeps and the validation.
``checkpoint.json`` holds an unfinished build: the particles placed so far (all of
them once placement has ended), the random state and the time spent.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from scarlet.errors import ScarletError
from scarlet.files.json_read import read_json

CHECKPOINT_NAME = "checkpoint.json"
METRICS_NAME = "metrics.json"
#: Files a build writes (removed by ``--overwrite`` before it starts over).
BUILD_FILES = (
    METRICS_NAME,
    "placements.json",
    "history.csv",
    "spheres.csv",
    "aggregate.stl",
    "aggregate.png",
    "porosity.png",
    CHECKPOINT_NAME,
)


def read_metrics(folder: Path) -> dict[str, Any] | None:
    """``folder/metrics.json`` as a dict, or ``None`` if there is none.

    Raises
    ------
    DamagedFileError
        If it is truncated or damaged (its checksum does not match).
    """
    file = Path(folder) / METRICS_NAME
    if not file.is_file():
        return None
    return read_json(file, METRICS_NAME, "build the folder again with --overwrite")


def is_complete(folder: str | Path) -> bool:
    """True if ``folder`` holds a finished build (``metrics.json`` marked complete).

    A ``metrics.json`` without the marker (written by scarlet 0.1) counts as finished
    when no checkpoint is left beside it. A damaged one raises
    :class:`~scarlet.errors.DamagedFileError` (see :func:`read_metrics`).
    """
    base = Path(folder)
    doc = read_metrics(base)
    if doc is None:
        return False
    if "complete" in doc:
        return doc["complete"] is True
    return not (base / CHECKPOINT_NAME).is_file()


def prepare_build_folder(folder: str | Path, *, resume: bool, overwrite: bool) -> bool:
    """Check that a build may write into ``folder``; clear it for ``overwrite``.

    Parameters
    ----------
    folder
        The output folder (it need not exist).
    resume
        Continue the unfinished build the folder holds.
    overwrite
        Start over: the build files of whatever the folder holds are removed first
        (other files are left alone).

    Returns
    -------
    bool
        True if the build continues from ``folder/checkpoint.json``.

    Raises
    ------
    ScarletError
        If the folder holds a finished build (without ``overwrite``), an unfinished one
        (without ``resume`` or ``overwrite``), nothing to resume (with ``resume``), both
        flags are given, or the path is not a folder.
    """
    out = Path(folder)
    if resume and overwrite:
        raise ScarletError("--resume and --overwrite exclude each other: give one")
    if out.exists() and not out.is_dir():
        raise ScarletError(f"--out {out}: exists and is not a folder")
    checkpoint = out / CHECKPOINT_NAME
    if overwrite:
        for name in BUILD_FILES:  # metrics.json first: the folder is unfinished from now on
            (out / name).unlink(missing_ok=True)
        return False
    if is_complete(out):
        raise ScarletError(
            f"{out} holds a finished aggregate; add --overwrite to replace it, "
            "or give another --out folder"
        )
    if checkpoint.is_file():
        if not resume:
            raise ScarletError(
                f"{out} holds an unfinished build: add --resume to continue it "
                "or --overwrite to start over"
            )
        return True
    if resume:
        raise ScarletError(
            f"--resume: {out} holds no unfinished build (no {CHECKPOINT_NAME}); "
            "run without --resume to start one"
        )
    if (out / METRICS_NAME).is_file() or (out / "placements.json").is_file():
        raise ScarletError(
            f"{out} holds the files of an earlier build; add --overwrite to replace them, "
            "or give another --out folder"
        )
    return False

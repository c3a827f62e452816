"""The example files shipped with scarlet: build and sweep configs, shapes and size tables.

The repository's ``examples/`` folder is installed once, inside the package, as
``scarlet/examples`` (package data); the built-in demo and the validation suite read it
there, and ``scarlet examples DIR`` copies it for the user, so that the README's
``scarlet build examples/...`` lines work from any folder. In a source checkout that is
not installed as a wheel, the checkout's ``examples/`` is the same folder.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from scarlet.errors import ScarletError

#: The installed ``scarlet`` package (this module is in ``scarlet/files``).
_PACKAGE = Path(__file__).resolve().parents[1]


def examples_dir() -> Path:
    """The folder of the shipped examples (``demo.toml``, ``shapes/``, ``data/``, ...).

    Raises
    ------
    ScarletError
        If this installation has no examples (a broken install).
    """
    for candidate in (_PACKAGE / "examples", _PACKAGE.parent / "examples"):
        if (candidate / "demo.toml").is_file():
            return candidate
    raise ScarletError(
        f"the example files are missing from this installation ({_PACKAGE / 'examples'}); "
        "reinstall scarlet with pip"
    )


def example_file(relative: str) -> Path:
    """One shipped example file, e.g. ``"shapes/particle.stl"`` or ``"data/...csv"``."""
    path = examples_dir() / relative
    if not path.is_file():
        raise ScarletError(f"{path}: no such example file in this installation")
    return path


def copy_examples(target: str | Path) -> list[Path]:
    """Copy the shipped examples into ``target`` (a new or empty folder).

    Returns
    -------
    list of Path
        The files written, relative to ``target``.

    Raises
    ------
    ScarletError
        If ``target`` exists and is not an empty folder (nothing is overwritten).
    """
    out = Path(target)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ScarletError(
            f"{out} already exists and is not an empty folder; give a new folder "
            "(nothing is overwritten)"
        )
    source = examples_dir()
    files = sorted(
        p.relative_to(source)
        for p in source.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    )
    staging = out.with_name(f".{out.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    for relative in files:
        (staging / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source / relative, staging / relative)
    if out.exists():
        out.rmdir()
    staging.rename(out)  # all or nothing: never a half-copied examples folder
    return files

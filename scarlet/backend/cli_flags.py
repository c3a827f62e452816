"""Command-line flags contributed by the installed backends.

A backend lists its flags in :meth:`~scarlet.backend.interface.Backend.cli_flags` (e.g. the exact
backend's ``--bond``); each sets one declared option, so its type and help text come
from the option's declaration. ``scarlet build`` and ``scarlet export`` add the flags of
every installed backend with :func:`add_backend_flags` and read them back with
:func:`backend_flag_values`.
"""

from __future__ import annotations

import argparse
from typing import Any

from scarlet.errors import BackendError

_DEST = "backend_flag:{backend}.{option}"


def _installed_flags(command: str) -> list[tuple[str, Any, Any]]:
    """(backend name, flag, declared option) of every flag that ``command`` takes."""
    from scarlet.backend.registry import available_backends, get_backend

    found = []
    for name in available_backends():
        try:
            cls = get_backend(name)
        except BackendError:  # a broken plug-in: its error shows when it is used
            continue
        for flag in cls.cli_flags():
            if command in flag.commands:
                found.append((name, flag, cls.option_table[flag.option]))
    return found


def add_backend_flags(p: argparse.ArgumentParser, command: str) -> None:
    """Add the flags every installed backend contributes to ``command``."""
    for name, flag, option in _installed_flags(command):
        kind = {bool: _boolean}.get(option.kind, option.kind)
        p.add_argument(
            flag.flag,
            type=kind,
            dest=_DEST.format(backend=name, option=option.name),
            metavar=option.name.upper(),
            help=f"{name} backend: {option.doc} ({name}.{option.name})",
        )


def backend_flag_values(args: argparse.Namespace) -> dict[str, Any]:
    """The backend flags given on the command line, as dotted keys (``{"exact.bond": 0.02}``)."""
    prefix = _DEST.split("{")[0]
    return {
        key[len(prefix) :]: value
        for key, value in vars(args).items()
        if key.startswith(prefix) and value is not None
    }


def _boolean(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered not in ("true", "false"):
        raise argparse.ArgumentTypeError(f"{text!r}: give true or false")
    return lowered == "true"

"""``KEY=VALUE`` command-line values (``--set``, ``--param``), parsed as TOML."""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from typing import Any

from scarlet.errors import ScarletError


def parse_value(text: str) -> Any:
    """Parse a command-line value as TOML (numbers, lists, booleans), else a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def key_values(pairs: Sequence[str], flag: str) -> dict[str, Any]:
    """The ``KEY=VALUE`` pairs given to ``flag``, as a dict.

    The ``KEY=VALUE`` pairs given to ``flag`` as a dict (a pair without ``=`` or key
    is a :class:`~scarlet.errors.ScarletError` naming the flag).
    """
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ScarletError(f"{flag} {pair!r}: use KEY=VALUE")
        out[key.strip()] = parse_value(value.strip())
    return out

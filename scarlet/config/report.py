"""``scarlet config CONFIG``: the resolved config, and where each value came from.

Every field of the validated config is listed as a dotted key with its value and its
source: ``flag`` (a command-line flag or ``--set``), ``file`` (written in the config
file), ``preset`` (filled in by the config's preset, see :mod:`scarlet.config.preset`) or
``default``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from scarlet.config.build_config import apply_overrides, load_config, read_document
from scarlet.config.documents import lookup
from scarlet.config.moved_fields import MOVED, move_fields
from scarlet.config.preset import preset_fills


def _flatten(node: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    if isinstance(node, Mapping):
        for key, value in node.items():
            yield from _flatten(value, f"{prefix}{key}.")
    elif isinstance(node, list) and node and all(isinstance(v, Mapping) for v in node):
        for index, value in enumerate(node):
            yield from _flatten(value, f"{prefix}{index}.")
    else:
        yield prefix[:-1], node


def resolved_sources(
    path: str | Path, overrides: Mapping[str, Any] | None = None, preset: str | None = None
) -> list[tuple[str, Any, str]]:
    """(dotted key, resolved value, source) of every field of a config.

    Parameters
    ----------
    path
        The build config file.
    overrides
        Dotted keys set by flags.
    preset
        A preset given as a flag (it replaces the file's ``preset``).

    Raises
    ------
    ConfigError
        If the config (with the flags) is invalid.
    """
    overrides = dict(overrides or {})
    config = load_config(path, overrides, preset)
    written = move_fields(read_document(path), warn=False)
    doc = apply_overrides(written, overrides)
    flagged = set(overrides) | {
        f"{new}.{name}" for (old, name), new in MOVED.items() if f"{old}.{name}" in overrides
    }
    if preset is not None:
        doc["preset"] = preset
    filled = preset_fills(doc)
    rows = []
    for key, value in _flatten(config.to_dict()):
        if key in flagged or (key == "preset" and preset is not None):
            source = "flag"
        elif lookup(written, key) is not None:
            source = "file"
        elif key in filled:
            source = "preset"
        else:
            source = "default"
        rows.append((key, value, source))
    return rows


def configure_config_parser(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``scarlet config`` to ``p``."""
    p.add_argument("config", type=Path, help="build config (TOML)")
    p.add_argument("--preset", help="a preset of defaults, e.g. scarlet-1.0")
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="override a config field as `scarlet build --set` does (repeatable)",
    )  # fmt: skip


def run_config_command(args: argparse.Namespace) -> int:
    """Print the resolved config of ``scarlet config``, one field per line."""
    from scarlet.cli.values import key_values

    rows = resolved_sources(args.config, key_values(args.set, "--set"), args.preset)
    width = max(len(key) for key, _, _ in rows)
    for key, value, source in rows:
        print(f"{key:<{width}}  {json.dumps(value, ensure_ascii=False):<30}  {source}")
    return 0

"""Config documents as plain data: dotted keys into them and their shape-table keys.

A config document is the TOML file as a dict (tables, and a list of ``[[coating]]``
tables). The config, presets, per-shape options and sweeps all address fields by dotted
keys (``"placement.n_rays"``, ``"coating.0.shape"``); this module is the one place that
reads and writes them.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from scarlet.errors import ConfigError

#: Keys of a ``[core]`` or ``[[coating]]`` table that are not parameters of its shape.
SHAPE_TABLE_KEYS = {"shape", "size", "kind", "size_range", "weight", "size_as"}


def lookup(doc: Mapping[str, Any], dotted: str) -> Any:
    """The value at a dotted key of a config document, or ``None`` if it is not set."""
    node: Any = doc
    for part in dotted.split("."):
        if isinstance(node, list):
            try:
                node = node[int(part)]
            except (ValueError, IndexError):
                return None
        elif isinstance(node, Mapping) and part in node:
            node = node[part]
        else:
            return None
    return node


def apply_overrides(doc: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Return a copy of ``doc`` with dotted keys set, e.g. ``{"placement.n_rays": 10}``.

    Keys name a table and a field (``"spheres.n_spheres"``); a key into the list of
    coating tables takes an index: ``"coating.0.shape"``.
    """
    out = copy.deepcopy(dict(doc))
    for dotted, value in overrides.items():
        parts = str(dotted).split(".")
        if len(parts) < 2:
            raise ConfigError(f"override {dotted!r}: use 'table.field', e.g. 'placement.n_rays'")
        node: Any = out
        for part in parts[:-1]:
            if isinstance(node, list):
                try:
                    node = node[int(part)]
                except (ValueError, IndexError):
                    raise ConfigError(f"override {dotted!r}: no list entry {part!r}") from None
            else:
                node = node.setdefault(part, {})
            if not isinstance(node, dict | list):
                raise ConfigError(f"override {dotted!r}: {part!r} is not a table")
        if isinstance(node, list):
            raise ConfigError(f"override {dotted!r}: give a list index before the field")
        node[parts[-1]] = value
    return out

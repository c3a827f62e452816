"""Config fields that moved to another table, still read from their old place.

Config fields that moved to another table: still read from their old place, with a
deprecation warning that says where they live now.

``[exact] bond`` is ``[print] bond``: the necks belong to the print export, which is
backend-neutral (:mod:`scarlet.printing`) and also prints aggregates grown by the sphere
backend.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

from scarlet.errors import ConfigError, ScarletDeprecationWarning

#: (old table, field) -> the table it moved to.
MOVED = {("exact", "bond"): "print"}


def move_fields(doc: Mapping[str, Any], warn: bool = True) -> dict[str, Any]:
    """``doc`` with every moved field taken from its old table into its new one.

    Parameters
    ----------
    doc
        A config document (tables by name; tables that are not tables are left for the
        table checks to report).
    warn
        Warn (:class:`~scarlet.errors.ScarletDeprecationWarning`) for every field found
        in its old place; ``False`` for documents the user did not write (the config
        saved in an older output folder).

    Raises
    ------
    ConfigError
        If a field is given in both places with different values.
    """
    out = dict(doc)
    for (old, name), new in MOVED.items():
        table, target = out.get(old), out.get(new, {})
        if not isinstance(table, Mapping) or name not in table or not isinstance(target, Mapping):
            continue
        table, target = dict(table), dict(target)
        value = table.pop(name)
        if name in target and target[name] != value:
            raise ConfigError(
                f"[{old}] {name} = {value!r} and [{new}] {name} = {target[name]!r}: give it "
                f"once, as [{new}] {name} ([{old}] {name} is deprecated)"
            )
        target.setdefault(name, value)
        out[old], out[new] = table, target
        if warn:
            warnings.warn(
                f"[{old}] {name} is deprecated and will be removed: write it as "
                f"[{new}] {name} = {value!r} (on the command line --set {new}.{name}=…); "
                f"it is used as [{new}] {name} now",
                ScarletDeprecationWarning,
                stacklevel=3,
            )
    return out

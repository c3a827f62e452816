"""Public names of a package imported on first use (PEP 562).

A package's ``__init__`` that re-exports names from heavy modules would import them all
(and the geometry libraries behind them) whenever any of its modules is imported.
:func:`lazy_exports` gives the package a module ``__getattr__`` and ``__dir__`` that
import each name from its module when it is first looked up, so that importing, say,
``scarlet.printing.target`` does not load trimesh.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any


def lazy_exports(
    namespace: dict[str, Any], exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package whose names load on first use.

    Parameters
    ----------
    namespace
        The package's ``globals()``; a name, once imported, is stored there, so that
        later look-ups are ordinary attribute reads.
    exports
        Public name -> the module (absolute dotted path) that defines it.

    Returns
    -------
    getattr_, dir_
        Assign them to the package's ``__getattr__`` and ``__dir__``.
    """
    package = namespace["__name__"]

    def getattr_(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(exports[name]), name)
        namespace[name] = value
        return value

    def dir_() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return getattr_, dir_

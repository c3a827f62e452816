"""Find collision backends by name through the ``scarlet.backends`` entry points.

A package adds a backend by declaring, in its ``pyproject.toml``::

    [project.entry-points."scarlet.backends"]
    mybackend = "my_package.backend:MyBackend"

The registry checks what it loads: the entry point must name a
:class:`~scarlet.backend.interface.Backend` subclass whose ``name`` is the entry-point name; a
plug-in that fails to import is reported with its error (whatever it raised), and two
distributions registering the same name are reported instead of one silently winning.
:func:`get_backend` also accepts a Backend class, and :func:`register_backend` adds a
class to this process's registry without an entry point (a backend under development,
or :class:`scarlet.testing.MinimalBackend`), so that configs can name it.
"""

from __future__ import annotations

from functools import cache
from importlib.metadata import EntryPoint, entry_points

from scarlet.backend.interface import Backend
from scarlet.errors import BackendError

GROUP = "scarlet.backends"
#: Backends registered in this process by :func:`register_backend`.
_REGISTERED: dict[str, type[Backend]] = {}


@cache
def _entry_points() -> dict[str, list[EntryPoint]]:
    found: dict[str, list[EntryPoint]] = {}
    for ep in entry_points(group=GROUP):
        if all(other.value != ep.value for other in found.get(ep.name, [])):
            found.setdefault(ep.name, []).append(ep)
    return found


def available_backends() -> list[str]:
    """Names of the installed backends (and those registered in this process), sorted."""
    return sorted(set(_entry_points()) | set(_REGISTERED))


def register_backend(cls: type[Backend]) -> type[Backend]:
    """Make a Backend class available by its name in this process (no entry point).

    Returns the class, so it can decorate one. Registering the same class again is
    allowed; :func:`unregister_backend` removes it.

    Raises
    ------
    BackendError
        If it is not a named Backend, or another backend already has its name.
    """
    _checked(cls, getattr(cls, "name", None), f"class {cls.__qualname__}")
    if cls.name in _entry_points() or _REGISTERED.get(cls.name, cls) is not cls:
        raise BackendError(f"backend '{cls.name}' is already registered; choose another name")
    _REGISTERED[cls.name] = cls
    return cls


def unregister_backend(name: str) -> None:
    """Forget a backend added by :func:`register_backend` (no-op for unknown names)."""
    _REGISTERED.pop(name, None)


def _distribution(ep: EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return f"{dist.name} {dist.version}" if dist is not None else ep.value


def get_backend(name: str | type[Backend]) -> type[Backend]:
    """Return the backend class registered as ``name`` (or ``name`` itself if it is one).

    Raises
    ------
    BackendError
        If no backend of that name is installed (the message lists those that are), two
        installed packages register it, it fails to import (the message quotes the
        error), or the entry point is not a Backend whose ``name`` is the entry-point
        name.
    """
    if isinstance(name, type):
        return _checked(name, getattr(name, "name", None), f"class {name.__qualname__}")
    if name in _REGISTERED:
        return _REGISTERED[name]
    eps = _entry_points()
    if name not in eps:
        installed = ", ".join(available_backends()) or "none"
        raise BackendError(f"unknown backend '{name}' (installed backends: {installed})")
    if len(eps[name]) > 1:
        where = "; ".join(f"{ep.value} ({_distribution(ep)})" for ep in eps[name])
        raise BackendError(
            f"backend '{name}' is registered twice in {GROUP}: {where}; uninstall one"
        )
    ep = eps[name][0]
    try:
        cls = ep.load()
    except Exception as exc:  # a plug-in may fail in any way while importing
        raise BackendError(
            f"backend '{name}' is installed ({ep.value}) but cannot be imported: "
            f"{type(exc).__name__}: {exc}"
        ) from None
    return _checked(cls, name, f"entry point '{name}' ({ep.value}) in group {GROUP}")


def _checked(cls: object, name: str | None, what: str) -> type[Backend]:
    if not (isinstance(cls, type) and issubclass(cls, Backend)):
        raise BackendError(f"{what} is not a scarlet Backend")
    declared = getattr(cls, "name", None)
    if not isinstance(declared, str) or not declared:
        raise BackendError(f"{what}: the backend class sets no name")
    if declared != name:
        raise BackendError(
            f"{what}: the backend class is named '{declared}', not '{name}'; make its "
            "name attribute and the entry-point name the same"
        )
    return cls

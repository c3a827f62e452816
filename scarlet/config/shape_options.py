"""Per-shape backend options: a backend's sub-table under ``[core]`` or ``[[coating]]``.

A shape table may hold a table named after an installed backend, e.g.::

    [[coating]]
    shape = "fine_ash"
    [coating.spheres]
    n_spheres = 15

Its fields override that backend's options (the top-level ``[spheres]`` table) for this
shape only. A shape has one body per backend, so the same shape given twice (say as the
core and as a coating shape) must have the same per-shape options. Bodies are prepared
by a backend instance per distinct option set, and the on-disk preprocessing caches are
keyed by shape and options, so two shapes never share a body by mistake.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scarlet.config.documents import SHAPE_TABLE_KEYS
from scarlet.errors import ConfigError
from scarlet.runtime import progress

if TYPE_CHECKING:
    from scarlet.backend.interface import Backend, Body
    from scarlet.placements import ShapeSpec
    from scarlet.shapes.shape import Shape

#: Per-shape options: backend name -> the option fields given for this shape.
ShapeOptions = Mapping[str, Mapping[str, Any]]


def take_shape_options(
    table: dict[str, Any], section: str, doc: Mapping[str, Any], installed: tuple[str, ...]
) -> dict[str, dict[str, Any]]:
    """Pop the backend sub-tables of a shape table and validate them.

    Parameters
    ----------
    table
        The shape table (``[core]`` or one ``[[coating]]`` entry); the sub-tables are
        removed from it, so that what is left are the shape's own fields.
    section
        The table's name in messages (``"core"``, ``"coating 2"``).
    doc
        The whole config document (its top-level backend tables are the base options).
    installed
        Names of the installed backends.

    Returns
    -------
    dict
        Backend name -> the fields given for this shape (as written; checked against
        the backend's options merged over its top-level table).

    Raises
    ------
    ConfigError
        Naming the sub-table, for an unknown option or a bad value.
    """
    from scarlet.backend.registry import get_backend

    found: dict[str, dict[str, Any]] = {}
    for name in [k for k in table if k in installed]:
        sub = table.pop(name)
        if not isinstance(sub, Mapping):
            raise ConfigError(
                f"[{section}] {name} = {sub!r}: a backend's per-shape options are a table, "
                f"e.g. [{section.split()[0]}.{name}]"
            )
        base = doc.get(name, {})
        try:
            get_backend(name).validate_options({**(base if isinstance(base, Mapping) else {}),
                                                **sub})  # fmt: skip
        except ConfigError as exc:
            raise ConfigError(f"[{section}] per-shape [{name}] options: {exc}") from None
        found[name] = dict(sub)
    return found


def collect(
    entries: list[tuple[str, ShapeSpec, ShapeOptions]],
) -> dict[ShapeSpec, dict[str, dict[str, Any]]]:
    """The per-shape options of every shape, checked for consistency.

    Parameters
    ----------
    entries
        (section name, shape, its per-shape options) of the core and each coating table.

    Raises
    ------
    ConfigError
        If one shape is given different per-shape options in two tables.
    """
    out: dict[ShapeSpec, dict[str, dict[str, Any]]] = {}
    where: dict[ShapeSpec, str] = {}
    for section, spec, options in entries:
        options = {k: dict(v) for k, v in options.items()}
        if spec in out and out[spec] != options:
            raise ConfigError(
                f"[{section}] shape {spec.label!r} has other per-shape backend options than "
                f"in [{where[spec]}]; one shape has one body per backend: give both tables "
                "the same sub-tables"
            )
        out.setdefault(spec, options)
        where.setdefault(spec, section)
    return out


def from_document(doc: Mapping[str, Any]) -> dict[ShapeSpec, dict[str, dict[str, Any]]]:
    """The per-shape options of a resolved config document.

    The document is ``BuildConfig.to_dict()`` as saved in ``metrics.json``; the options
    are keyed by the shapes its placements name.
    """
    from scarlet.backend.registry import available_backends
    from scarlet.placements import ShapeSpec

    installed = set(available_backends())
    coating = doc.get("coating", [])
    tables = [doc.get("core", {}), *(coating if isinstance(coating, list) else [coating])]
    out: dict[ShapeSpec, dict[str, dict[str, Any]]] = {}
    for table in tables:
        if not isinstance(table, Mapping) or not isinstance(table.get("shape"), str):
            continue
        own = {k: dict(v) for k, v in table.items() if k in installed and isinstance(v, Mapping)}
        params = {k: v for k, v in table.items() if k not in SHAPE_TABLE_KEYS | set(own)}
        if own:
            out[ShapeSpec.of(table["shape"], params)] = own
    return out


def envelope_bodies(
    name: str,
    backend_options: Mapping[str, Mapping[str, Any]],
    shapes: Mapping[ShapeSpec, Shape],
    per_shape: Mapping[ShapeSpec, ShapeOptions],
    cache_root: str | Path | bool | None = None,
) -> dict[ShapeSpec, Body]:
    """Bodies of backend ``name`` for its envelope, with the per-shape options.

    Empty for the mesh envelope or when no shape has its own options for ``name`` (the
    envelope then prepares its bodies itself).
    """
    from scarlet.backend.registry import get_backend

    if name == "mesh" or not any(name in options for options in per_shape.values()):
        return {}
    backend = get_backend(name)(backend_options.get(name, {}), cache_root)
    return prepare_bodies(backend, shapes, per_shape, cache_root)


def prepare_bodies(
    backend: Backend,
    shapes: Mapping[ShapeSpec, Shape],
    per_shape: Mapping[ShapeSpec, ShapeOptions],
    cache_root: str | Path | bool | None = None,
) -> dict[ShapeSpec, Body]:
    """Prepare every shape's body with ``backend``'s options and the shape's own.

    Shapes without per-shape options for this backend use ``backend`` itself; the others
    use one instance of the backend's class per distinct merged option set.
    """
    instances: dict[tuple, Backend] = {}
    bodies: dict[ShapeSpec, Body] = {}
    with progress.task("preparing shapes", total=len(shapes), unit="shape") as bar:
        for spec, shape in shapes.items():
            own = per_shape.get(spec, {}).get(backend.name)
            if own:
                merged = {**backend.options, **own}
                key = tuple(sorted(merged.items()))
                if key not in instances:
                    instances[key] = type(backend)(merged, cache_root)
                bodies[spec] = instances[key].prepare(shape)
            else:
                bodies[spec] = backend.prepare(shape)
            bar.advance()
    return bodies

"""Declared options: one description per field, used to check it and to document it.

An :class:`Option` says what a field is (type, default, bounds or choices, unit, a
one-line doc); an :class:`OptionTable` is the set of fields of one config table, one
backend's options or one built-in shape's parameters. :meth:`OptionTable.resolve` checks
a user's table against the declarations and fills in the defaults, raising
:class:`~scarlet.errors.ConfigError` naming the table and field; :meth:`Option.summary`
and :func:`markdown_reference` turn the same declarations into ``scarlet backends``
output and the README's config reference, so the documentation cannot drift from the
checks.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from scarlet.errors import ConfigError


class _Required:
    """Marker default of an option that must be given."""

    def __repr__(self) -> str:
        return "required"


#: Default of an option without a default (the table must give it).
REQUIRED: Any = _Required()

#: A check across the fields of a table: (resolved fields, how a message names a field)
#: → an error message, or ``None`` when the fields are consistent.
TableRule = Callable[[Mapping[str, Any], Callable[[str], str]], str | None]

_KIND_NAMES = {bool: "bool", int: "int", float: "float", str: "str", list: "list"}


@dataclass(frozen=True)
class Option:
    """One declared field.

    Parameters
    ----------
    name
        Field name as written in the TOML table.
    kind
        ``bool``, ``int``, ``float`` (ints accepted), ``str`` or ``list``.
    default
        Value when the field is absent; ``None`` for "not set", :data:`REQUIRED` when it
        must be given.
    doc
        One line: what the field means.
    unit
        Unit of the value (``"deg"``, ``"kg/m³"``, ``"fraction of size"``), or ``""``.
    low, high
        Bounds of a number (``None``: unbounded); ``low_open``/``high_open`` exclude them.
    choices
        The allowed values of a string.
    also
        Values accepted outside the bounds (e.g. ``-1`` for "no cap").
    rule
        How the bounds read in an error message (generated from the bounds when empty).
    convert
        For a list: checks and converts the value; returns ``None`` when it is bad (the
        error then quotes ``rule``).
    """

    name: str
    kind: type
    default: Any
    doc: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[Any, ...] = ()
    also: tuple[Any, ...] = ()
    rule: str = ""
    convert: Callable[[Any], Any] | None = field(default=None, compare=False)

    @property
    def required(self) -> bool:
        """True when the field has no default."""
        return self.default is REQUIRED

    def bounds_text(self) -> str:
        """The accepted values in words, e.g. ``"in (0, 1]"`` or ``"at least 1"``."""
        if self.choices:
            return "one of " + ", ".join(toml_value(c) for c in self.choices)
        if self.low is not None and self.high is not None:
            left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
            text = f"in {left}{_number(self.low)}, {_number(self.high)}{right}"
        elif self.low is not None:
            text = f"{'above' if self.low_open else 'at least'} {_number(self.low)}"
        elif self.high is not None:
            text = f"{'below' if self.high_open else 'at most'} {_number(self.high)}"
        else:
            return self.rule
        extra = " or ".join(repr(a) for a in self.also)
        return f"{extra} or {text}" if extra else text

    def check(self, value: Any, where: str) -> Any:
        """Return ``value`` converted to this option's type, or raise ConfigError.

        ``where`` names the field in the message, e.g. ``"[placement] n_rays"``. ``None``
        is accepted for an option whose default is ``None`` (not set).
        """
        if value is None and self.default is None:
            return None
        kind = self.kind
        real = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if kind is float and real:
            value = float(value)
        elif kind is int and isinstance(value, numbers.Integral) and not isinstance(value, bool):
            value = int(value)
        elif kind is list and isinstance(value, tuple):  # frozen shape parameters
            value = list(value)
        elif not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise ConfigError(f"{where} = {value!r}: expected {_KIND_NAMES.get(kind, kind)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where} = {value!r}: must be a finite number")
        if self.convert is not None:
            converted = self.convert(value)
            if converted is None:
                raise ConfigError(f"{where} = {value!r}: {self.rule}")
            return converted
        if self.choices and value not in self.choices:
            raise ConfigError(f"{where} = {value!r}: {self.error_rule()}")
        if value in self.also or kind not in (int, float):
            return value
        low_bad = self.low is not None and (
            value <= self.low if self.low_open else value < self.low
        )
        high_bad = self.high is not None and (
            value >= self.high if self.high_open else value > self.high
        )
        if low_bad or high_bad:
            raise ConfigError(f"{where} = {value!r}: {self.error_rule()}")
        return value

    def error_rule(self) -> str:
        """What an error message says about a bad value (``rule``, or the bounds)."""
        return self.rule or f"must be {self.bounds_text()}"

    def summary(self) -> str:
        """One line for listings: ``name = default  (type, bounds, unit) doc``."""
        facts = [_KIND_NAMES.get(self.kind, str(self.kind))]
        if self.bounds_text():
            facts.append(self.bounds_text())
        if self.unit:
            facts.append(self.unit)
        return f"{self.name} = {toml_value(self.default)}  ({'; '.join(facts)}) {self.doc}"


def toml_value(value: Any) -> str:
    """A value as it is written in a TOML config (``true``, ``"mesh"``, ``[1, 2]``)."""
    if value is REQUIRED:
        return "required"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if value is None:
        return "not set"
    return repr(value)


def _number(value: float) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class OptionTable:
    """The declared fields of one table.

    Parameters
    ----------
    title
        How messages name the table: ``"[placement]"``, ``"[spheres]"``,
        ``"shape 'menger'"``.
    options
        The declared fields, in documentation order.
    doc
        One line about the table (for the generated reference).
    noun
        ``"field"`` (config tables: an unknown key is listed with the known ones),
        ``"option"`` (backends) or ``"parameter"`` (built-in shapes).
    rules
        Checks across fields, run by :meth:`resolve` after the field checks: each takes
        the resolved fields and how to name a field in a message, and returns an error
        message or ``None``.
    """

    title: str
    options: tuple[Option, ...]
    doc: str = ""
    noun: str = "field"
    rules: tuple[TableRule, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        names = [o.name for o in self.options]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.title}: an option is declared twice ({names})")

    def __iter__(self):
        return iter(self.options)

    def __contains__(self, name: object) -> bool:
        return any(o.name == name for o in self.options)

    def __getitem__(self, name: str) -> Option:
        for option in self.options:
            if option.name == name:
                return option
        raise KeyError(name)

    def titled(self, title: str) -> OptionTable:
        """The same fields under another title (e.g. ``"[coating 2]"``)."""
        return replace(self, title=title)

    @property
    def names(self) -> list[str]:
        """The field names, in declaration order."""
        return [o.name for o in self.options]

    def defaults(self) -> dict[str, Any]:
        """Every field with a default, by name."""
        return {o.name: o.default for o in self.options if not o.required}

    def where(self, name: str, labels: Mapping[str, str] | None = None) -> str:
        """How a message names one field (``labels[name]`` when given, e.g. a flag)."""
        if labels and name in labels:
            return labels[name]
        if self.noun == "parameter":
            return f"{self.title}: parameter {name!r}"
        return f"{self.title} {name}"

    def resolve(
        self,
        table: Mapping[str, Any],
        fill: bool = True,
        labels: Mapping[str, str] | None = None,
    ) -> dict[str, Any]:
        """Check a table against the declarations.

        Parameters
        ----------
        table
            The user's fields.
        fill
            Add the defaults of absent fields (``False``: return only the given ones).
        labels
            How messages name some fields instead of ``[table] field``, for values that
            came from elsewhere (e.g. ``{"size_mm": "--print-size"}``).

        Raises
        ------
        ConfigError
            For an unknown field, a missing required one, or a bad value (the message
            names the table and the field).
        """
        unknown = sorted(set(table) - set(self.names))
        if unknown:
            raise ConfigError(self._unknown_message(unknown))
        resolved = {}
        for option in self.options:
            if option.name in table:
                where = self.where(option.name, labels)
                resolved[option.name] = option.check(table[option.name], where)
            elif option.required:
                accepted = option.bounds_text()
                raise ConfigError(
                    f"{self.title} needs {self.noun} {option.name!r}"
                    + (f" ({accepted})" if accepted else "")
                )
            elif fill:
                resolved[option.name] = option.default
        for rule in self.rules:
            message = rule(resolved, lambda name: self.where(name, labels))
            if message is not None:
                raise ConfigError(message)
        return resolved

    def _unknown_message(self, unknown: list[str]) -> str:
        known = ", ".join(sorted(self.names)) or "none"
        if self.noun == "option":
            return f"{self.title} has no option {unknown[0]!r} (options of this backend: {known})"
        if self.noun == "parameter":
            return (
                f"{self.title}: unknown parameter {', '.join(map(repr, unknown))} "
                f"(accepted: {', '.join(map(repr, sorted(self.names))) or 'none'})"
            )
        return (
            f"{self.title} unknown field(s): {', '.join(map(repr, unknown))} "
            f"(known fields: {known})"
        )


def options_from_defaults(
    title: str, defaults: Mapping[str, Any], choices: Mapping[str, Iterable[str]]
) -> OptionTable:
    """An undocumented table from 0.1.0-style ``defaults`` and ``choices`` mappings."""
    return OptionTable(
        title,
        tuple(
            Option(name, type(value), value, "", choices=tuple(choices.get(name, ())))
            for name, value in defaults.items()
        ),
        noun="option",
    )


def markdown_reference(tables: Iterable[OptionTable]) -> str:
    """A Markdown reference of the given tables: one heading and one field table each."""
    blocks = []
    for table in tables:
        lines = [f"### `{table.title}`", ""]
        if table.doc:
            lines += [table.doc, ""]
        if not table.options:
            blocks.append("\n".join([*lines, f"No {table.noun}s."]))
            continue
        lines += [
            f"| {table.noun} | type | default | accepted | unit | meaning |",
            "|---|---|---|---|---|---|",
        ]
        for option in table.options:
            default = toml_value(option.default)
            if option.default is not None and not option.required:
                default = f"`{default}`"
            accepted = option.bounds_text().replace("|", "\\|")
            lines.append(
                f"| `{option.name}` | {_KIND_NAMES.get(option.kind, option.kind)} | {default} "
                f"| {accepted} | {option.unit} | {option.doc} |"
            )
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks) + "\n"

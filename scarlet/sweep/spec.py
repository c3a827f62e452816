"""The sweep file: a base build config, parameter sets and repetitions, validated.

A sweep file (TOML) names a base build config and the overrides that make each run::

    base = "build.toml"          # the build config every run starts from (relative to this file)
    repetitions = 5              # runs per parameter set, each with its own seed
    seed = 1                     # base seed (default: the base config's placement.seed)
    title = "N_r study"          # optional, for the summary plots

    [set]                        # optional: overrides applied to every run
    "output.pictures" = false

    [grid]                       # parameter sets: the product of these lists
    "placement.n_rays" = [1, 10, 30]
    "sizes.order" = ["random", "sequential"]

    [[runs]]                     # optional list form: one table of overrides per entry
    label = "loose"
    "placement.cone_aperture_deg" = 1.0

Keys are dotted config keys (``table.field``, or ``coating.0.shape`` for a coating
table), quoted or written as nested TOML keys. With both ``[grid]`` and ``[[runs]]`` the
parameter sets are every ``[[runs]]`` entry combined with every grid point. Each run's seed
is derived from ``(seed, parameter-set index, repetition)`` alone, so it never depends on
the order in which runs execute or on how many workers run them. Shape-file and size-table
paths given in the sweep file are relative to the sweep file.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.config.build_config import BuildConfig, read_document
from scarlet.config.documents import apply_overrides, lookup
from scarlet.errors import ConfigError, ScarletError

#: Keys of a sweep file.
SWEEP_KEYS = ("base", "repetitions", "seed", "title", "set", "grid", "runs")
#: The seed key that a sweep sets itself for every run.
SEED_KEY = "placement.seed"
STL_KEY = "output.stl"
#: The key of a ``[[runs]]`` entry that names it (not a config key).
LABEL_KEY = "label"


def run_seed(base_seed: int, set_index: int, repetition: int) -> int:
    """The placement seed of one run: a hash of (base seed, set index, repetition).

    Parameters
    ----------
    base_seed
        The sweep's ``seed``.
    set_index, repetition
        Which parameter set and which repetition of it.

    Returns
    -------
    int
        A non-negative 63-bit integer from :class:`numpy.random.SeedSequence`; distinct
        runs get statistically independent seeds, and the value depends on nothing else
        (not on execution order, worker count, or the sweep's size).
    """
    word = np.random.SeedSequence([base_seed, set_index, repetition]).generate_state(1, np.uint64)
    return int(word[0]) >> 1


def run_name(set_index: int, repetition: int) -> str:
    """Folder name of a run, e.g. ``p003-r02``."""
    return f"p{set_index:03d}-r{repetition:02d}"


@dataclass(frozen=True)
class ParameterSet:
    """One combination of overrides; the sweep runs it ``repetitions`` times.

    Attributes
    ----------
    index
        Position in the sweep (``p`` in the run names).
    label
        The ``label`` of its ``[[runs]]`` entry, if any.
    values
        Dotted key → value as written in the sweep file (what results.csv shows).
    overrides
        The same with relative file paths resolved against the sweep file.
    entry_keys
        The keys set by its ``[[runs]]`` entry (the rest come from the grid).
    """

    index: int
    label: str | None
    values: Mapping[str, Any]
    overrides: Mapping[str, Any]
    entry_keys: tuple[str, ...] = ()

    def describe(self, keys: tuple[str, ...], all_keys: tuple[str, ...]) -> str:
        """A legend text: the label and ``field=value`` of those ``keys`` this set sets.

        A labelled set's label stands for the keys of its ``[[runs]]`` entry; ``all_keys``
        (every swept key) decides when a field name alone is ambiguous.
        """
        named = set(self.entry_keys) if self.label else set()
        parts = [self.label] if self.label else []
        parts += [
            f"{short_key(k, all_keys)}={format_value(self.values[k])}"
            for k in keys
            if k in self.values and k not in named
        ]
        return ", ".join(parts) or "base config"


@dataclass(frozen=True)
class RunPlan:
    """One run of a sweep: a parameter set, a repetition and its derived seed."""

    name: str
    set_index: int
    repetition: int
    seed: int


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file.

    Use :func:`load_sweep` for a file or :meth:`from_dict` for a parsed document.

    Attributes
    ----------
    source
        The sweep file (``None`` if built from a dict without one).
    base
        The base build config file.
    base_document
        Its parsed TOML document.
    seed, repetitions
        Base seed and runs per parameter set.
    fixed
        Overrides applied to every run (``[set]``), paths resolved.
    sets
        The parameter sets, in order.
    keys
        Every swept dotted key, in order of first appearance.
    title
        Title of the summary plots.
    """

    source: Path | None
    base: Path
    base_document: Mapping[str, Any]
    seed: int
    repetitions: int
    fixed: Mapping[str, Any]
    sets: tuple[ParameterSet, ...]
    keys: tuple[str, ...]
    title: str

    @classmethod
    def from_dict(
        cls, doc: Mapping[str, Any], sweep_dir: str | Path = ".", source: str | Path | None = None
    ) -> SweepSpec:
        """Validate a parsed sweep document.

        Parameters
        ----------
        doc
            The sweep file as a dict.
        sweep_dir
            Folder against which ``base`` and file paths in overrides are resolved.
        source
            The sweep file, for messages and the default title.

        Raises
        ------
        ConfigError
            Naming the sweep file and the bad key: unknown keys, a missing or unreadable
            base, a grid value that is not a non-empty list, repetitions < 1, a negative
            seed, ``placement.seed`` among the overrides, or a key set twice.
        """
        where = f"{source}: " if source is not None else "sweep: "
        folder = Path(sweep_dir).resolve()
        unknown = sorted(set(doc) - set(SWEEP_KEYS))
        if unknown:
            raise ConfigError(
                f"{where}unknown key(s) {', '.join(unknown)} (a sweep file takes "
                f"{', '.join(SWEEP_KEYS)}; config fields go in [grid], [[runs]] or [set])"
            )
        base = _base_path(doc, folder, where)
        base_document = _read_base(base, where)

        repetitions = doc.get("repetitions", 1)
        if not _is_int(repetitions) or repetitions < 1:
            raise ConfigError(f"{where}repetitions = {repetitions!r}: give a whole number ≥ 1")
        default_seed = lookup(base_document, SEED_KEY)
        seed = doc.get("seed", default_seed if default_seed is not None else 1)
        if not _is_int(seed) or seed < 0:
            raise ConfigError(f"{where}seed = {seed!r}: give a non-negative whole number")
        title = doc.get("title", Path(source).stem if source is not None else "sweep")
        if not isinstance(title, str):
            raise ConfigError(f"{where}title = {title!r}: must be a string")

        fixed = _overrides_table(doc.get("set", {}), "[set]", where)
        grid = _overrides_table(doc.get("grid", {}), "[grid]", where)
        for key, values in grid.items():
            if not isinstance(values, list) or not values:
                raise ConfigError(
                    f"{where}[grid] {key} = {values!r}: give a non-empty list of values, "
                    f"e.g. {key} = [{format_value(values)}]"
                )
        entries = _runs_entries(doc.get("runs", [{}]), where)
        _check_overlaps(fixed, grid, entries, where)

        grid_points = [
            dict(zip(grid, combo, strict=True)) for combo in itertools.product(*grid.values())
        ]
        sets = []
        for label, entry in entries:
            for point in grid_points:
                values = {**entry, **point}
                resolved = _resolve_paths(values, folder)
                sets.append(ParameterSet(len(sets), label, values, resolved, tuple(entry)))
        keys = tuple(dict.fromkeys(k for s in sets for k in s.values))
        return cls(
            Path(source).resolve() if source is not None else None,
            base,
            base_document,
            int(seed),
            int(repetitions),
            _resolve_paths(fixed, folder),
            tuple(sets),
            keys,
            title,
        )

    @property
    def base_dir(self) -> Path:
        """Folder against which the base config's own relative paths are resolved."""
        return self.base.parent

    def runs(self) -> list[RunPlan]:
        """Every run of the sweep, parameter set by parameter set."""
        return [
            RunPlan(run_name(s.index, r), s.index, r, run_seed(self.seed, s.index, r))
            for s in self.sets
            for r in range(self.repetitions)
        ]

    def document(self, set_index: int, seed: int) -> dict[str, Any]:
        """The build config document of a run of parameter set ``set_index``."""
        overrides = {**self.fixed, **self.sets[set_index].overrides, SEED_KEY: seed}
        if lookup(self.base_document, STL_KEY) is None:
            # A sweep needs the numbers; its runs write no STL unless asked for.
            overrides.setdefault(STL_KEY, False)
        return apply_overrides(self.base_document, overrides)

    def validate(self) -> dict[int, str]:
        """Validate every parameter set's build config.

        Returns
        -------
        dict
            Set index → error message (``"ConfigError: ..."``) of the sets whose config
            is invalid; the valid ones are absent.
        """
        errors = {}
        for s in self.sets:
            try:
                BuildConfig.from_dict(self.document(s.index, run_seed(self.seed, s.index, 0)),
                                      self.base_dir)  # fmt: skip
            except ScarletError as exc:
                errors[s.index] = f"{type(exc).__name__}: {exc}"
        return errors

    def value(self, set_index: int, key: str) -> Any:
        """A swept key's value in a set: as written, else the base (or ``[set]``) value."""
        values = self.sets[set_index].values
        if key in values:
            return values[key]
        if key in self.fixed:
            return self.fixed[key]
        return copy.deepcopy(lookup(self.base_document, key))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file.

    Raises
    ------
    ConfigError
        Naming the file: bad TOML, or any problem listed in :meth:`SweepSpec.from_dict`.
    """
    file = Path(path)
    doc = read_document(file)
    return SweepSpec.from_dict(doc, file.resolve().parent, file)


def short_key(key: str, keys: tuple[str, ...]) -> str:
    """The last part of a dotted key (``n_rays``), or the whole key if that is ambiguous."""
    last = key.rsplit(".", 1)[-1]
    clashes = [k for k in keys if k.rsplit(".", 1)[-1] == last]
    return last if len(clashes) <= 1 else key


def format_value(value: Any) -> str:
    """A parameter value as short text (TOML-like: ``true``, ``[3, 2, 1]``, ``name``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, str) and ("/" in value or "\\" in value):
        return Path(value).name
    return str(value)


# ----------------------------------------------------------------------------- helpers
def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _base_path(doc: Mapping[str, Any], folder: Path, where: str) -> Path:
    base = doc.get("base")
    if base is None:
        raise ConfigError(
            f"{where}base is missing: name the build config the runs start from, "
            'e.g. base = "build.toml" (a path relative to the sweep file)'
        )
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{where}base = {base!r}: give the path of a build config file")
    path = Path(base).expanduser()
    path = path if path.is_absolute() else folder / path
    if not path.is_file():
        raise ConfigError(f"{where}base = {base!r}: no such build config file ({path})")
    return path.resolve()


def _read_base(base: Path, where: str) -> dict[str, Any]:
    try:
        return read_document(base)
    except ConfigError as exc:
        raise ConfigError(f"{where}base: {exc}") from None


def _flatten(table: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Nested TOML tables (``placement.n_rays = ...`` unquoted) as dotted keys."""
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            yield from _flatten(value, dotted)
        else:
            yield dotted, value


def _overrides_table(table: Any, name: str, where: str) -> dict[str, Any]:
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}{name} must be a table of dotted config keys")
    out = dict(_flatten(table))
    for key in out:
        _check_key(key, name, where)
    return out


def _check_key(key: str, name: str, where: str) -> None:
    if key.count(".") < 1 or "" in key.split("."):
        raise ConfigError(
            f"{where}{name} {key!r}: use a dotted config key 'table.field', "
            "e.g. 'placement.n_rays' or 'coating.0.shape'"
        )
    if key == SEED_KEY:
        raise ConfigError(
            f"{where}{name} {SEED_KEY}: the sweep gives every run its own seed, derived "
            "from the sweep's `seed`; remove placement.seed and set `seed = ...` instead"
        )


def _runs_entries(raw: Any, where: str) -> list[tuple[str | None, dict[str, Any]]]:
    if not isinstance(raw, list) or not all(isinstance(e, Mapping) for e in raw):
        raise ConfigError(f"{where}runs must be a list of tables ([[runs]] entries)")
    if not raw:
        raise ConfigError(f"{where}runs is empty: give at least one [[runs]] table, or none")
    entries = []
    for i, entry in enumerate(raw):
        table = dict(entry)
        label = table.pop(LABEL_KEY, None)
        if label is not None and (not isinstance(label, str) or not label):
            raise ConfigError(f"{where}[[runs]] entry {i + 1}: label = {label!r} must be a name")
        entries.append((label, _overrides_table(table, f"[[runs]] entry {i + 1}:", where)))
    labels = [label for label, _ in entries if label is not None]
    duplicates = sorted({label for label in labels if labels.count(label) > 1})
    if duplicates:
        raise ConfigError(f"{where}[[runs]] labels must differ: {', '.join(duplicates)} repeated")
    return entries


def _check_overlaps(
    fixed: Mapping[str, Any],
    grid: Mapping[str, Any],
    entries: list[tuple[str | None, dict[str, Any]]],
    where: str,
) -> None:
    run_keys = {k for _, entry in entries for k in entry}
    for key in sorted(set(fixed) & (set(grid) | run_keys)):
        raise ConfigError(f"{where}{key} is set in [set] and swept too: keep one of them")
    for key in sorted(set(grid) & run_keys):
        raise ConfigError(f"{where}{key} is set in both [grid] and [[runs]]: keep one of them")


def _is_path_key(key: str) -> bool:
    parts = key.split(".")
    return parts[-1] == "shape" or key == "sizes.file"


def _resolve_paths(values: Mapping[str, Any], folder: Path) -> dict[str, Any]:
    """Shape files and size tables given in the sweep file, made absolute."""
    from scarlet.shapes.shape import builtin_names

    builtins = set(builtin_names())
    out = {}
    for key, value in values.items():
        if _is_path_key(key) and isinstance(value, str) and value not in builtins:
            path = Path(value).expanduser()
            value = str(path if path.is_absolute() else (folder / path).resolve())
        out[key] = value
    return out

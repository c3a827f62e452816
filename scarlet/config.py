"""Build configuration: the TOML file of SPEC §7, validated into dataclasses.

Every field is checked when the config is read, and a bad one raises
:class:`~scarlet.errors.ConfigError` naming the table and field. Relative paths (shape
files, size tables) are resolved against the folder of the config file.
"""

from __future__ import annotations

import copy
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from scarlet.aggregate import ShapeSpec
from scarlet.errors import ConfigError
from scarlet.print_target import PrintTarget

SIZE_KINDS = ("max_length", "equivalent_diameter")
ORDERS = ("random", "sequential")
ORIENTATIONS = ("uniform", "paper")
APEXES = ("core_cm", "random_member")
SELECTIONS = ("aggregate_cm", "core_cm")

#: Fields of a shape table that are not parameters of the shape itself.
_SHAPE_TABLE_KEYS = {"shape", "size", "kind", "size_range", "weight"}


def _section(doc: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = doc.get(name, {})
    if not isinstance(value, Mapping):
        raise ConfigError(f"[{name}] must be a table")
    return dict(value)


def _take(table: dict[str, Any], section: str, key: str, default: Any, kind: type | tuple) -> Any:
    """Pop ``key`` from ``table`` and check its type (ints accepted where floats are)."""
    if key not in table:
        return default
    value = table.pop(key)
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if float in kinds and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    ok = isinstance(value, kinds) and not (isinstance(value, bool) and bool not in kinds)
    if not ok:
        names = " or ".join(k.__name__ for k in kinds)
        raise ConfigError(f"[{section}] {key} = {value!r}: expected {names}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"[{section}] {key} = {value!r}: must be a finite number")
    return value


def _choice(
    table: dict[str, Any], section: str, key: str, default: str, allowed: Sequence[str]
) -> str:
    value = _take(table, section, key, default, str)
    if value not in allowed:
        options = ", ".join(repr(a) for a in allowed)
        raise ConfigError(f"[{section}] {key} = {value!r}: must be one of {options}")
    return value


def _no_leftovers(table: Mapping[str, Any], section: str, known: Sequence[str]) -> None:
    if table:
        unknown = ", ".join(sorted(table))
        raise ConfigError(
            f"[{section}] unknown field(s): {unknown} (known fields: {', '.join(sorted(known))})"
        )


def _shape_spec(table: Mapping[str, Any], section: str, base_dir: Path) -> ShapeSpec:
    name = table.get("shape")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"[{section}] shape: give a built-in shape name or a mesh file path")
    params = {k: v for k, v in table.items() if k not in _SHAPE_TABLE_KEYS}
    from scarlet.shapes import builtin_names

    if name not in builtin_names():
        path = Path(name).expanduser()
        if not path.is_absolute():
            path = base_dir / path
        if not path.exists():
            raise ConfigError(
                f"[{section}] shape = {name!r}: not a built-in shape "
                f"({', '.join(builtin_names())}) and no such file ({path})"
            )
        name = str(path.resolve())
    return ShapeSpec.of(name, params)


@dataclass(frozen=True)
class CoreConfig:
    """The core particle: its shape and its size."""

    shape: ShapeSpec
    size: float
    kind: str = "max_length"


@dataclass(frozen=True)
class CoatingConfig:
    """One coating shape, optionally restricted to sizes in ``[lo, hi)``."""

    shape: ShapeSpec
    size_range: tuple[float, float] | None = None
    weight: float = 1.0


@dataclass(frozen=True)
class SizesConfig:
    """The coating size list (explicit or from a table) and how to use it."""

    values: tuple[float, ...] = ()
    file: str | None = None
    column: str | None = None
    replicate: int = 1
    min: float | None = None
    max: float | None = None
    kind: str = "max_length"
    order: str = "random"


@dataclass(frozen=True)
class PlacementConfig:
    """Parameters of the placement algorithm (SPEC §3)."""

    backend: str = "spheres"
    cone_aperture_deg: float = 1.0
    n_rays: int = 1
    n_orientations: int = 1
    seed: int = 1
    orientation: str = "uniform"
    apex: str = "core_cm"
    select: str = "aggregate_cm"
    direction: tuple[float, float, float] | None = None
    contact_tolerance: float = 1e-4
    envelope: str = "mesh"
    max_attempts: int = 100


@dataclass(frozen=True)
class MaterialConfig:
    """Particle density ρ_p and the length unit (for the mass in kg)."""

    density: float = 2500.0
    length_unit: float = 1e-6


@dataclass(frozen=True)
class OutputConfig:
    """What to write besides the standard files."""

    pictures: bool = True
    checkpoint_seconds: float = 5.0


@dataclass(frozen=True)
class BuildConfig:
    """A fully validated build configuration.

    Use :func:`load_config` for a TOML file or :meth:`from_dict` for a parsed document.
    """

    core: CoreConfig
    coating: tuple[CoatingConfig, ...]
    sizes: SizesConfig
    placement: PlacementConfig = field(default_factory=PlacementConfig)
    material: MaterialConfig = field(default_factory=MaterialConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    backend_options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    base_dir: Path = Path(".")
    print: PrintTarget = field(default_factory=PrintTarget)

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], base_dir: str | Path = ".") -> BuildConfig:
        """Validate a parsed config document.

        Parameters
        ----------
        doc
            The TOML document as a dict.
        base_dir
            Folder against which relative file paths are resolved.

        Raises
        ------
        ConfigError
            Naming the first bad table or field.
        """
        from scarlet.registry import available_backends, get_backend

        base = Path(base_dir).resolve()
        doc = dict(doc)

        core_table = _section(doc, "core")
        if not core_table:
            raise ConfigError("[core] is missing: give the core's shape and size")
        core_spec = _shape_spec(core_table, "core", base)
        size = _take(core_table, "core", "size", None, float)
        if size is None or not size > 0:
            raise ConfigError(f"[core] size = {size!r}: give a positive core size")
        core_kind = _choice(core_table, "core", "kind", "max_length", SIZE_KINDS)
        core = CoreConfig(core_spec, size, core_kind)

        coating_tables = doc.get("coating", [])
        if isinstance(coating_tables, Mapping):
            coating_tables = [coating_tables]
        if not isinstance(coating_tables, list):
            raise ConfigError("[[coating]] must be one or more tables")
        coating = []
        for i, raw in enumerate(coating_tables):
            section = f"coating {i + 1}"
            if not isinstance(raw, Mapping):
                raise ConfigError(f"[[coating]] entry {i + 1} must be a table")
            table = dict(raw)
            spec = _shape_spec(table, section, base)
            size_range = table.get("size_range")
            if size_range is not None:
                if (
                    not isinstance(size_range, list)
                    or len(size_range) != 2
                    or not all(isinstance(v, int | float) for v in size_range)
                    or not size_range[0] < size_range[1]
                ):
                    raise ConfigError(
                        f"[{section}] size_range = {size_range!r}: give [lo, hi] with lo < hi"
                    )
                size_range = (float(size_range[0]), float(size_range[1]))
            weight = table.get("weight", 1.0)
            if not isinstance(weight, int | float) or isinstance(weight, bool) or not weight > 0:
                raise ConfigError(f"[{section}] weight = {weight!r}: must be a positive number")
            coating.append(CoatingConfig(spec, size_range, float(weight)))

        sizes = _sizes_config(_section(doc, "sizes"), base)
        if (sizes.values or sizes.file) and not coating:
            raise ConfigError("[[coating]] is missing: the size list needs a coating shape")

        placement = _placement_config(_section(doc, "placement"))
        material = _material_config(_section(doc, "material"))
        output = _output_config(_section(doc, "output"))
        print_target = _print_config(_section(doc, "print"))

        installed = available_backends()
        backend_cls = get_backend(placement.backend)
        known_tables = {"core", "coating", "sizes", "placement", "material", "output", "print"}
        options: dict[str, dict[str, Any]] = {}
        for name in doc:
            if name in known_tables:
                continue
            if name not in installed:
                raise ConfigError(
                    f"unknown table [{name}] (tables: {', '.join(sorted(known_tables))}, "
                    f"or the options of an installed backend: {', '.join(installed)})"
                )
            table = _section(doc, name)
            options[name] = get_backend(name).validate_options(table)
        options.setdefault(placement.backend, backend_cls.validate_options({}))
        if placement.envelope not in ("auto", "mesh", *installed):
            raise ConfigError(
                f"[placement] envelope = {placement.envelope!r}: must be 'auto', 'mesh' "
                f"or a backend name ({', '.join(installed)})"
            )
        return cls(
            core, tuple(coating), sizes, placement, material, output, options, base, print_target
        )

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as a plain document (all defaults filled in)."""

        def shape_table(spec: ShapeSpec) -> dict[str, Any]:
            return {"shape": spec.name, **spec.param_dict}

        doc: dict[str, Any] = {
            "core": {
                **shape_table(self.core.shape),
                "size": self.core.size,
                "kind": self.core.kind,
            },
            "coating": [
                {
                    **shape_table(c.shape),
                    **({"size_range": list(c.size_range)} if c.size_range else {}),
                    "weight": c.weight,
                }
                for c in self.coating
            ],
            "sizes": {k: v for k, v in asdict(self.sizes).items() if v is not None},
            "placement": {k: v for k, v in asdict(self.placement).items() if v is not None},
            "material": asdict(self.material),
            "output": asdict(self.output),
            "print": asdict(self.print),
        }
        doc["sizes"]["values"] = list(self.sizes.values)
        if self.placement.direction is not None:
            doc["placement"]["direction"] = list(self.placement.direction)
        for name, opts in self.backend_options.items():
            doc[name] = dict(opts)
        return doc

    @property
    def backend_name(self) -> str:
        """Name of the collision backend."""
        return self.placement.backend

    @property
    def envelope(self) -> str:
        """The envelope the porosity uses (``auto`` resolved to the backend's own)."""
        if self.placement.envelope != "auto":
            return self.placement.envelope
        from scarlet.registry import get_backend

        return get_backend(self.backend_name).envelope


def _sizes_config(table: dict[str, Any], base: Path) -> SizesConfig:
    s = "sizes"
    values = table.pop("values", [])
    if not isinstance(values, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in values
    ):
        raise ConfigError(f"[{s}] values must be a list of numbers")
    bad = [v for v in values if not (math.isfinite(v) and v > 0)]
    if bad:
        raise ConfigError(f"[{s}] values: sizes must be positive and finite (got {bad[:5]})")
    file = _take(table, s, "file", None, str)
    if file is not None:
        path = Path(file).expanduser()
        path = path if path.is_absolute() else base / path
        if not path.is_file():
            raise ConfigError(f"[{s}] file = {file!r}: no such file ({path})")
        file = str(path.resolve())
    if file and values:
        raise ConfigError(f"[{s}] give either values or file, not both")
    column = _take(table, s, "column", None, str)
    replicate = _take(table, s, "replicate", 1, int)
    if replicate < 1:
        raise ConfigError(f"[{s}] replicate = {replicate}: must be at least 1")
    lo = _take(table, s, "min", None, float)
    hi = _take(table, s, "max", None, float)
    if lo is not None and hi is not None and not lo < hi:
        raise ConfigError(f"[{s}] min = {lo} must be below max = {hi}")
    kind = _choice(table, s, "kind", "max_length", SIZE_KINDS)
    order = _choice(table, s, "order", "random", ORDERS)
    _no_leftovers(table, s, [f.name for f in SizesConfig.__dataclass_fields__.values()])
    return SizesConfig(
        tuple(float(v) for v in values), file, column, replicate, lo, hi, kind, order
    )


def _placement_config(table: dict[str, Any]) -> PlacementConfig:
    s = "placement"
    d = PlacementConfig()
    backend = _take(table, s, "backend", d.backend, str)
    cone = _take(table, s, "cone_aperture_deg", d.cone_aperture_deg, float)
    if not 0.0 <= cone <= 180.0:
        raise ConfigError(f"[{s}] cone_aperture_deg = {cone}: Ω must be between 0 and 180 degrees")
    n_rays = _take(table, s, "n_rays", d.n_rays, int)
    n_orient = _take(table, s, "n_orientations", d.n_orientations, int)
    for key, value in (("n_rays", n_rays), ("n_orientations", n_orient)):
        if value < 1:
            raise ConfigError(f"[{s}] {key} = {value}: must be at least 1")
    seed = _take(table, s, "seed", d.seed, int)
    if seed < 0:
        raise ConfigError(f"[{s}] seed = {seed}: must be a non-negative integer")
    orientation = _choice(table, s, "orientation", d.orientation, ORIENTATIONS)
    apex = _choice(table, s, "apex", d.apex, APEXES)
    select = _choice(table, s, "select", d.select, SELECTIONS)
    direction = table.pop("direction", None)
    if direction is not None:
        if (
            not isinstance(direction, list)
            or len(direction) != 3
            or not all(isinstance(v, int | float) and math.isfinite(v) for v in direction)
            or math.hypot(*direction) == 0
        ):
            raise ConfigError(f"[{s}] direction = {direction!r}: give a non-zero vector [x, y, z]")
        norm = math.hypot(*direction)
        direction = tuple(float(v) / norm for v in direction)
    tolerance = _take(table, s, "contact_tolerance", d.contact_tolerance, float)
    if not 0 < tolerance < 0.1:
        raise ConfigError(
            f"[{s}] contact_tolerance = {tolerance}: must be in (0, 0.1) (a fraction of size)"
        )
    envelope = _take(table, s, "envelope", d.envelope, str)
    attempts = _take(table, s, "max_attempts", d.max_attempts, int)
    if attempts < 1:
        raise ConfigError(f"[{s}] max_attempts = {attempts}: must be at least 1")
    _no_leftovers(table, s, list(PlacementConfig.__dataclass_fields__))
    return PlacementConfig(
        backend, cone, n_rays, n_orient, seed, orientation, apex, select, direction,
        tolerance, envelope, attempts,
    )  # fmt: skip


def _material_config(table: dict[str, Any]) -> MaterialConfig:
    s = "material"
    density = _take(table, s, "density", MaterialConfig.density, float)
    unit = _take(table, s, "length_unit", MaterialConfig.length_unit, float)
    if not density > 0:
        raise ConfigError(f"[{s}] density = {density}: must be positive (kg/m³)")
    if not unit > 0:
        raise ConfigError(f"[{s}] length_unit = {unit}: must be positive (metres per unit)")
    _no_leftovers(table, s, ["density", "length_unit"])
    return MaterialConfig(density, unit)


def _output_config(table: dict[str, Any]) -> OutputConfig:
    s = "output"
    pictures = _take(table, s, "pictures", True, bool)
    every = _take(table, s, "checkpoint_seconds", OutputConfig.checkpoint_seconds, float)
    if not every >= 0:
        raise ConfigError(f"[{s}] checkpoint_seconds = {every}: must be ≥ 0")
    _no_leftovers(table, s, ["pictures", "checkpoint_seconds"])
    return OutputConfig(pictures, every)


def _print_config(table: dict[str, Any]) -> PrintTarget:
    s, d = "print", PrintTarget
    target = PrintTarget(
        size_mm=_take(table, s, "size_mm", d.size_mm, float),
        min_feature_mm=_take(table, s, "min_feature_mm", d.min_feature_mm, float),
        enabled=_take(table, s, "enabled", d.enabled, bool),
        density=_take(table, s, "density", d.density, float),
    )
    _no_leftovers(table, s, ["size_mm", "min_feature_mm", "enabled", "density"])
    return target


def read_document(path: str | Path) -> dict[str, Any]:
    """Parse a TOML config file (raises ConfigError naming the file on bad TOML)."""
    file = Path(path)
    try:
        with file.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"{file}: no such config file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{file}: cannot read the config ({exc})") from None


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


def load_config(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> BuildConfig:
    """Read and validate a build config file, applying dotted-key overrides.

    Parameters
    ----------
    path
        TOML file; ``None`` gives the built-in demo config.
    overrides
        Dotted keys to set before validation (command-line flags, sweep grids).
    """
    if path is None:
        doc, base = demo_document(), Path.cwd()
    else:
        doc, base = read_document(path), Path(path).resolve().parent
    return BuildConfig.from_dict(apply_overrides(doc, overrides or {}), base)


def demo_document() -> dict[str, Any]:
    """The built-in demo: a coarse ash core coated with fine ash (no files needed)."""
    from importlib.resources import files

    table = files("scarlet") / "data" / "27Sk21_coating_counts.csv"
    return {
        "core": {"shape": "coarse_ash", "size": 270.0, "kind": "equivalent_diameter"},
        "coating": [{"shape": "fine_ash", "subdivisions": 3}],
        "sizes": {
            "file": str(table),
            "kind": "equivalent_diameter",
            "min": 32.0,
            "replicate": 2,
            "order": "random",
        },
        "placement": {
            "backend": "spheres",
            "cone_aperture_deg": 1.0,
            "n_rays": 1,
            "n_orientations": 1,
            "seed": 1,
        },
        "spheres": {"n_spheres": 100},
    }

"""Build configuration: the TOML file of specification §7, validated into dataclasses.

Every field is checked when the config is read, and a bad one raises
:class:`~scarlet.errors.ConfigError` naming the table and field. Relative paths (shape
files, size tables) are resolved against the folder of the config file.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import MISSING, asdict, dataclass, field
from pathlib import Path
from typing import Any

from scarlet.config.documents import SHAPE_TABLE_KEYS, apply_overrides
from scarlet.config.growth_options import GROWTH, GrowthConfig, growth_config
from scarlet.config.options import REQUIRED, Option, OptionTable
from scarlet.errors import ConfigError, ScarletError
from scarlet.placements import CLUSTER, ShapeSpec
from scarlet.printing.target import FDM_MIN_FEATURE_MM, RESIN_MIN_FEATURE_MM, PrintTarget
from scarlet.settling.options import SETTLING, SettlingConfig, settling_config

SIZE_KINDS = ("max_length", "equivalent_diameter")
ORDERS = ("random", "sequential")
ORIENTATIONS = ("uniform", "paper", "paper_half_spin")
APEXES = ("core_cm", "random_member")
SELECTIONS = ("aggregate_cm", "core_cm")


#: Fields of a shape table that are not parameters of the shape itself.
def _section(doc: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = doc.get(name, {})
    if not isinstance(value, Mapping):
        raise ConfigError(f"[{name}] must be a table")
    return dict(value)


def _shape_spec(table: Mapping[str, Any], section: str, base_dir: Path) -> ShapeSpec:
    name = table.get("shape")
    if not isinstance(name, str) or not name:
        raise ConfigError(
            f"[{section}] shape: give a built-in shape name, a mesh file path or an output folder"
        )
    params = {k: v for k, v in table.items() if k not in SHAPE_TABLE_KEYS}
    from scarlet.shapes.builtin import is_builtin
    from scarlet.shapes.reading import shape_file_stat, shape_path

    if name == CLUSTER:  # a cluster written out in full (members as placement entries)
        try:
            return ShapeSpec.of(CLUSTER, params)
        except ScarletError as exc:
            raise ConfigError(f"[{section}] shape = {name!r}: {exc}") from None
    if not is_builtin(name):
        path = shape_path(ShapeSpec.of(name), base_dir)
        try:
            if path.is_dir():  # a saved aggregate, one rigid cluster of its particles
                from scarlet.shapes.cluster import resolve_shape

                spec = resolve_shape(str(path), params, base_dir)
                assert spec is not None
                return spec
            shape_file_stat(path)
        except ScarletError as exc:
            raise ConfigError(f"[{section}] shape = {name!r}: {exc}") from None
        name = str(path)
    return ShapeSpec.of(name, params)


@dataclass(frozen=True)
class CoreConfig:
    """The core particle: its shape and its size."""

    shape: ShapeSpec
    size: float
    kind: str = "max_length"
    #: Per-shape backend options (:mod:`scarlet.config.shape_options`).
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, hash=False)


@dataclass(frozen=True)
class CoatingConfig:
    """One coating shape, optionally restricted to sizes in ``[lo, hi)``."""

    shape: ShapeSpec
    size_range: tuple[float, float] | None = None
    weight: float = 1.0
    #: Built-in shape whose proportions turn this entry's sizes into maximum lengths
    #: (emulates SCARLET-1.0's shape-by-size defect); ``None``: the entry's own shape.
    size_as: str | None = None
    #: Per-shape backend options (:mod:`scarlet.config.shape_options`).
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, hash=False)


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
    """Parameters of the placement algorithm (specification §3)."""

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
    #: Write the backend's export (``aggregate.stl`` and the like); ``False`` for numbers
    #: only (sweeps, validation, fits): no STL, no union, no sphere table.
    stl: bool = True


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
    #: The preset the defaults came from (:mod:`scarlet.config.preset`), or None.
    preset: str | None = None
    print: PrintTarget = field(default_factory=PrintTarget)
    settling: SettlingConfig = field(default_factory=SettlingConfig)
    growth: GrowthConfig = field(default_factory=GrowthConfig)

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
        from scarlet.backend.registry import available_backends, get_backend
        from scarlet.config.moved_fields import move_fields
        from scarlet.config.preset import apply_preset
        from scarlet.config.shape_options import take_shape_options

        base = Path(base_dir).resolve()
        preset = doc.get("preset")
        doc = move_fields(apply_preset(doc))
        installed = available_backends()

        core_table = _section(doc, "core")
        if not core_table:
            raise ConfigError("[core] is missing: give the core's shape and size")
        core_options = take_shape_options(core_table, "core", doc, installed)
        core_spec = _shape_spec(core_table, "core", base)
        core_fields = _declared_fields(CORE, core_table)
        core = CoreConfig(core_spec, core_fields["size"], core_fields["kind"], core_options)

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
            shape_options = take_shape_options(table, section, doc, installed)
            spec = _shape_spec(table, section, base)
            fields = _declared_fields(COATING.titled(f"[{section}]"), table)
            coating.append(
                CoatingConfig(
                    spec, fields["size_range"], fields["weight"], fields["size_as"], shape_options
                )
            )

        sizes = _sizes_config(_section(doc, "sizes"), base)
        if (sizes.values or sizes.file) and not coating:
            raise ConfigError("[[coating]] is missing: the size list needs a coating shape")

        placement = _placement_config(_section(doc, "placement"))
        material = _material_config(_section(doc, "material"))
        output = _output_config(_section(doc, "output"))
        target = print_target(_section(doc, "print"))
        settling = settling_config(_section(doc, "settling"))
        growth = growth_config(_section(doc, "growth"))

        backend_cls = get_backend(placement.backend)
        known_tables = {
            "core", "coating", "sizes", "placement", "material", "output", "print", "preset",
            "settling", "growth",
        }  # fmt: skip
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
        config = cls(core, tuple(coating), sizes, placement, material, output, options, base,
                     preset, target, settling, growth)  # fmt: skip
        config.shape_options()  # one shape, one set of per-shape options
        return config

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as a plain document (all defaults filled in)."""

        def shape_table(spec: ShapeSpec) -> dict[str, Any]:
            source = dict(spec.params).get("source") if spec.is_cluster else None
            return {"shape": source} if source else {"shape": spec.name, **spec.param_dict}

        doc: dict[str, Any] = {
            "core": {
                **shape_table(self.core.shape),
                "size": self.core.size,
                "kind": self.core.kind,
                **{name: dict(opts) for name, opts in self.core.options.items()},
            },
            "coating": [
                {
                    **shape_table(c.shape),
                    **({"size_range": list(c.size_range)} if c.size_range else {}),
                    "weight": c.weight,
                    **({"size_as": c.size_as} if c.size_as else {}),
                    **{name: dict(opts) for name, opts in c.options.items()},
                }
                for c in self.coating
            ],
            "sizes": {k: v for k, v in asdict(self.sizes).items() if v is not None},
            "placement": {k: v for k, v in asdict(self.placement).items() if v is not None},
            "material": asdict(self.material),
            "output": asdict(self.output),
            "print": asdict(self.print),
            "settling": {k: v for k, v in asdict(self.settling).items() if v is not None},
        }
        if self.growth.clusters:  # a particle-cluster config's document stays as before
            doc["growth"] = asdict(self.growth)
        doc["sizes"]["values"] = list(self.sizes.values)
        if self.placement.direction is not None:
            doc["placement"]["direction"] = list(self.placement.direction)
        for name, opts in self.backend_options.items():
            doc[name] = dict(opts)
        if self.preset is not None:
            doc["preset"] = self.preset
        return doc

    def shape_options(self) -> dict[ShapeSpec, dict[str, dict[str, Any]]]:
        """Per-shape backend options of every shape (see :mod:`scarlet.config.shape_options`)."""
        from scarlet.config.shape_options import collect

        tables = [("core", self.core.shape, self.core.options)]
        tables += [(f"coating {i + 1}", c.shape, c.options) for i, c in enumerate(self.coating)]
        return collect(tables)

    @property
    def backend_name(self) -> str:
        """Name of the collision backend."""
        return self.placement.backend

    @property
    def envelope(self) -> str:
        """The envelope the porosity uses (``auto`` resolved to the backend's own)."""
        if self.placement.envelope != "auto":
            return self.placement.envelope
        from scarlet.backend.registry import get_backend

        return get_backend(self.backend_name).envelope


def _declared(cls: type, name: str, kind: type, doc: str, **facts: Any) -> Option:
    """The declaration of field ``name`` of config dataclass ``cls`` (default from it)."""
    default = cls.__dataclass_fields__[name].default
    if default is MISSING:
        default = REQUIRED
    return Option(name, kind, default, doc, **facts)


def _positive_sizes(values: list) -> tuple[float, ...] | None:
    ok = all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0
        for v in values
    )
    return tuple(float(v) for v in values) if ok else None


def _unit_vector(values: list) -> tuple[float, float, float] | None:
    if len(values) != 3 or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values
    ):
        return None
    norm = math.hypot(*values)
    return tuple(float(v) / norm for v in values) if norm > 0 else None  # type: ignore[return-value]


def _builtin_name(value: str) -> str | None:
    from scarlet.shapes.builtin import is_builtin

    return value if is_builtin(value) else None


def _size_range(values: list) -> tuple[float, float] | None:
    if (
        len(values) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        or not values[0] < values[1]
    ):
        return None
    return float(values[0]), float(values[1])


_SIZE_KIND_DOC = "what the size measures: the maximum length or the volume-equivalent diameter"

#: The declared fields of every config table (the README's config reference is made
#: from these: ``python -m scarlet.config.reference``).
CORE = OptionTable(
    "[core]",
    (
        Option("shape", str, REQUIRED, "a built-in shape name, a mesh file path, or a "
               "finished build's output folder (its aggregate as one rigid cluster)"),
        _declared(CoreConfig, "size", float, "size of the core", unit="length unit",
                  low=0.0, low_open=True, rule="give a positive core size"),
        _declared(CoreConfig, "kind", str, _SIZE_KIND_DOC, choices=SIZE_KINDS),
    ),
    "The core particle; other keys are parameters of its shape (e.g. `subdivisions`).",
)  # fmt: skip
COATING = OptionTable(
    "[[coating]]",
    (
        Option("shape", str, REQUIRED, "a built-in shape name, a mesh file path, or a "
               "finished build's output folder (its aggregate as one rigid cluster)"),
        _declared(CoatingConfig, "size_range", list, "use this shape only for sizes in [lo, hi)",
                  unit="length unit", convert=_size_range, rule="give [lo, hi] with lo < hi"),
        _declared(CoatingConfig, "weight", float, "relative frequency among shapes that fit",
                  low=0.0, low_open=True, rule="must be a positive number"),
        _declared(CoatingConfig, "size_as", str, "convert this entry's sizes to maximum "
                  "lengths with another built-in shape's proportions (emulates SCARLET-1.0's "
                  "shape-by-size defect: its ≥ 63 µm particles got the coarse-ash length and "
                  "the fine-ash shape)", convert=_builtin_name,
                  rule="must be the name of a built-in shape"),
    ),
    "One coating shape (repeatable); other keys are parameters of its shape.",
)  # fmt: skip
SIZES = OptionTable(
    "[sizes]",
    (
        _declared(SizesConfig, "values", list, "explicit list of coating sizes",
                  unit="length unit", convert=_positive_sizes,
                  rule="sizes must be positive and finite"),
        _declared(SizesConfig, "file", str, "size table (CSV: a size column, optional counts)"),
        _declared(SizesConfig, "column", str, "size column of the table (default: the first)"),
        _declared(SizesConfig, "replicate", int, "use every size this many times", low=1),
        _declared(SizesConfig, "min", float, "drop sizes below", unit="length unit"),
        _declared(SizesConfig, "max", float, "drop sizes above", unit="length unit"),
        _declared(SizesConfig, "kind", str, _SIZE_KIND_DOC, choices=SIZE_KINDS),
        _declared(SizesConfig, "order", str, "collide in random order or as listed",
                  choices=ORDERS),
    ),
    "The coating particles' sizes: `values` or `file`.",
)  # fmt: skip
PLACEMENT = OptionTable(
    "[placement]",
    (
        _declared(PlacementConfig, "backend", str, "collision backend (see `scarlet backends`)"),
        _declared(PlacementConfig, "cone_aperture_deg", float, "cone half-angle Ω", unit="deg",
                  low=0.0, high=180.0, rule="Ω must be between 0 and 180 degrees"),
        _declared(PlacementConfig, "n_rays", int, "rays per cone N_r", low=1),
        _declared(PlacementConfig, "n_orientations", int, "orientations per ray N_o", low=1),
        _declared(PlacementConfig, "seed", int, "random seed (same seed, same aggregate)",
                  low=0, rule="must be a non-negative integer"),
        _declared(PlacementConfig, "orientation", str,
                  "particle orientations: uniform on SO(3), the paper's Z-X-Z Euler "
                  "angles, or those of its figure scripts (the body's own spin over half "
                  "a turn)",
                  choices=ORIENTATIONS),
        _declared(PlacementConfig, "apex", str, "cone apex: core centre or a random member",
                  choices=APEXES),
        _declared(PlacementConfig, "select", str,
                  "winning candidate: closest to the aggregate's or the core's centre",
                  choices=SELECTIONS),
        _declared(PlacementConfig, "direction", list, "fixed cone axis [x, y, z] (default: random)",
                  convert=_unit_vector, rule="give a non-zero vector [x, y, z]"),
        _declared(PlacementConfig, "contact_tolerance", float, "largest gap counted as contact",
                  unit="fraction of size", low=0.0, high=0.1, low_open=True, high_open=True,
                  rule="must be in (0, 0.1) (a fraction of size)"),
        _declared(PlacementConfig, "envelope", str,
                  "porosity envelope: 'auto', 'mesh' or a backend name"),
        _declared(PlacementConfig, "max_attempts", int, "cones tried before giving up", low=1),
    ),
    "The placement algorithm (specification §3).",
)  # fmt: skip
MATERIAL = OptionTable(
    "[material]",
    (
        _declared(MaterialConfig, "density", float, "particle density ρ_p", unit="kg/m³",
                  low=0.0, low_open=True, rule="must be positive (kg/m³)"),
        _declared(MaterialConfig, "length_unit", float, "metres per length unit of the sizes",
                  unit="m", low=0.0, low_open=True, rule="must be positive (metres per unit)"),
    ),
    "Material and units (for mass and density).",
)  # fmt: skip
OUTPUT = OptionTable(
    "[output]",
    (
        _declared(OutputConfig, "pictures", bool, "write the PNG pictures"),
        _declared(OutputConfig, "checkpoint_seconds", float, "save a checkpoint this often",
                  unit="s", low=0.0, rule="must be ≥ 0"),
        _declared(OutputConfig, "stl", bool, "write the backend's export (aggregate.stl, the "
                  "print files); false for numbers only: no STL, no union"),
    ),
    "What to write besides the standard files.",
)  # fmt: skip


def _feature_below_size(fields: Mapping[str, Any], name: Callable[[str], str]) -> str | None:
    """``[print]``: the smallest feature must be smaller than the print itself."""
    if "min_feature_mm" not in fields or "size_mm" not in fields:
        return None
    if fields["min_feature_mm"] < fields["size_mm"]:
        return None
    return (
        f"{name('min_feature_mm')} = {fields['min_feature_mm']}: must be smaller than "
        f"{name('size_mm')} = {fields['size_mm']}"
    )


PRINT = OptionTable(
    "[print]",
    (
        _declared(PrintTarget, "size_mm", float, "longest side of the print's bounding box "
                  "(as a slicer shows it)", unit="mm", low=0.0, low_open=True,
                  rule="must be positive (the print's longest side in millimetres)"),
        _declared(PrintTarget, "min_feature_mm", float, "the printer's smallest printable "
                  f"feature: {FDM_MIN_FEATURE_MM} for a 0.4 mm FDM nozzle, about "
                  f"{RESIN_MIN_FEATURE_MM} for a resin printer", unit="mm", low=0.0,
                  low_open=True, rule="must be positive (the printer's smallest feature in mm)"),
        _declared(PrintTarget, "enabled", bool, "write aggregate_print.stl (and .3mf) in mm"),
        _declared(PrintTarget, "density", float, "print material density, for the printed "
                  "mass (PLA 1240; resins about 1100-1200)", unit="kg/m³", low=0.0,
                  low_open=True, rule="must be positive (the print material's density)"),
        _declared(PrintTarget, "bond", float, "diameter of the neck printed at every contact, "
                  "never below min_feature_mm (0: touching parts stay unjoined)",
                  unit="fraction of the smaller particle's length", low=0.0, high=1.0,
                  high_open=True, rule="must be in [0, 1) (0: no bonding necks)"),
    ),
    "The physical print of an aggregate (`scarlet export` and the exact backend's export).",
    rules=(_feature_below_size,),
)  # fmt: skip
#: Every config table, in documentation order.
TABLES = (CORE, COATING, SIZES, PLACEMENT, GROWTH, MATERIAL, OUTPUT, PRINT, SETTLING)


def _declared_fields(declared: OptionTable, table: Mapping[str, Any]) -> dict[str, Any]:
    """The declared fields of a shape table (its other keys are shape parameters)."""
    return declared.resolve({k: v for k, v in table.items() if k in declared})


def _resolve_path(value: str, base: Path) -> Path:
    path = Path(value).expanduser()
    return path if path.is_absolute() else base / path


def _sizes_config(table: dict[str, Any], base: Path) -> SizesConfig:
    fields = SIZES.resolve(table)
    if fields["file"] is not None:
        path = _resolve_path(fields["file"], base)
        if not path.is_file():
            raise ConfigError(f"[sizes] file = {fields['file']!r}: no such file ({path})")
        fields["file"] = str(path.resolve())
    if fields["file"] and fields["values"]:
        raise ConfigError("[sizes] give either values or file, not both")
    lo, hi = fields["min"], fields["max"]
    if lo is not None and hi is not None and not lo < hi:
        raise ConfigError(f"[sizes] min = {lo} must be below max = {hi}")
    return SizesConfig(**fields)


def _placement_config(table: dict[str, Any]) -> PlacementConfig:
    return PlacementConfig(**PLACEMENT.resolve(table))


def _material_config(table: dict[str, Any]) -> MaterialConfig:
    return MaterialConfig(**MATERIAL.resolve(table))


def _output_config(table: dict[str, Any]) -> OutputConfig:
    return OutputConfig(**OUTPUT.resolve(table))


def print_target(table: Mapping[str, Any], labels: Mapping[str, str] | None = None) -> PrintTarget:
    """The print target of a ``[print]`` table, checked against :data:`PRINT`.

    Parameters
    ----------
    table
        The ``[print]`` fields (absent ones take their defaults).
    labels
        How error messages name fields whose values came from elsewhere, e.g.
        ``{"size_mm": "--print-size"}`` for command-line flags.

    Raises
    ------
    ConfigError
        Naming the field (or its label) for an unknown field or a bad value.
    """
    return PrintTarget(**PRINT.resolve(table, labels=labels))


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


def load_config(
    path: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    preset: str | None = None,
) -> BuildConfig:
    """Read and validate a build config file, applying dotted-key overrides.

    Parameters
    ----------
    path
        TOML file; ``None`` gives the built-in demo config (the shipped ``demo.toml``).
    overrides
        Dotted keys to set before validation (command-line flags, sweep grids).
    preset
        A preset (``--preset``) replacing the file's top-level ``preset`` key.
    """
    if path is None:
        from scarlet.files.examples import example_file

        path = example_file("demo.toml")
    doc, base = read_document(path), Path(path).resolve().parent
    doc = apply_overrides(doc, overrides or {})
    if preset is not None:
        doc["preset"] = preset
    return BuildConfig.from_dict(doc, base)

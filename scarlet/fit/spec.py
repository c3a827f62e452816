"""The fit file of ``scarlet fit``: base config, observed aggregate, settings to search.

::

    base = "../27Sk21_loose.toml"   # build config every run starts from (relative to this file)
    repetitions = 5                 # builds per tried setting, each with its own seed
    budget = 200                    # builds at most
    # seed = 2021                   # base seed (default: the base config's placement.seed)

    [observed]                      # each quantity with its uncertainty (one s.d.)
    size = 635.0                    # D_agg, in the config's length unit
    size_sd = 50.0
    porosity = 0.86
    porosity_sd = 0.04
    # density = 310.0               # kg/m³
    # density_sd = 50.0
    # settling_velocity = 1.2       # m/s, in the base config's [settling] fluid (air)
    # settling_velocity_sd = 0.2

    [search]                        # dotted config keys: a range, or a list of choices
    "placement.cone_aperture_deg" = { lo = 1.0, hi = 90.0 }
    "sizes.replicate" = { lo = 2, hi = 10 }        # integers: an integer range
    "sizes.order" = ["random", "sequential"]

    [set]                           # optional: overrides applied to every run

:func:`design` draws the settings: a Latin hypercube over the search space, then points
around the best settings found (:func:`refine`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.config.build_config import read_document
from scarlet.errors import ConfigError
from scarlet.sweep.spec import SEED_KEY, lookup

FIT_KEYS = ("base", "repetitions", "budget", "seed", "observed", "search", "set")
#: Observed quantity -> the metrics.json number it is compared with.
QUANTITIES = {
    "size": "size",
    "porosity": "porosity",
    "density": "density",
    "settling_velocity": "settling_velocity",
}
#: Share of the budget spent on the space-filling design; the rest refines.
EXPLORE_SHARE = 0.6
#: Refinement boxes: half-width as a fraction of each range, per refinement round.
REFINE_WIDTH = 0.15


@dataclass(frozen=True)
class Dimension:
    """One searched key: a range ``[lo, hi]`` (integer or real) or a list of choices."""

    key: str
    lo: float | None = None
    hi: float | None = None
    integer: bool = False
    choices: tuple[Any, ...] = ()

    def value(self, u: float) -> Any:
        """The value at the unit coordinate ``u`` in [0, 1)."""
        if self.choices:
            return self.choices[min(int(u * len(self.choices)), len(self.choices) - 1)]
        assert self.lo is not None and self.hi is not None
        if self.integer:
            return int(min(self.lo + math.floor(u * (self.hi - self.lo + 1)), self.hi))
        return float(self.lo + u * (self.hi - self.lo))

    def unit(self, value: Any) -> float:
        """The unit coordinate (centre of its cell for integers and choices) of ``value``."""
        if self.choices:
            return (self.choices.index(value) + 0.5) / len(self.choices)
        assert self.lo is not None and self.hi is not None
        if self.integer:
            return (value - self.lo + 0.5) / (self.hi - self.lo + 1)
        return 0.0 if self.hi == self.lo else (value - self.lo) / (self.hi - self.lo)


@dataclass(frozen=True)
class Observation:
    """An observed quantity: value and standard deviation."""

    name: str
    value: float
    sd: float


@dataclass(frozen=True)
class FitSpec:
    """A validated fit file."""

    source: Path
    base: Path
    base_document: Mapping[str, Any]
    repetitions: int
    budget: int
    seed: int
    observed: tuple[Observation, ...]
    dimensions: tuple[Dimension, ...]
    fixed: Mapping[str, Any]

    @property
    def max_points(self) -> int:
        """Settings that fit in the budget."""
        return self.budget // self.repetitions


def _number(table: Mapping[str, Any], key: str, where: str) -> float:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where}{key} = {value!r}: give a finite number")
    return float(value)


def _observed(raw: Any, where: str) -> tuple[Observation, ...]:
    if not isinstance(raw, Mapping) or not raw:
        raise ConfigError(f"{where}[observed] is missing: give size, porosity, density "
                          "and/or settling_velocity")  # fmt: skip
    names = set(QUANTITIES) | {f"{q}_sd" for q in QUANTITIES}
    unknown = sorted(set(raw) - names)
    if unknown:
        raise ConfigError(
            f"{where}[observed] unknown field(s) {', '.join(unknown)} "
            f"(fields: {', '.join(sorted(names))})"
        )
    found = []
    for name in QUANTITIES:
        if name not in raw and f"{name}_sd" not in raw:
            continue
        if name not in raw or f"{name}_sd" not in raw:
            raise ConfigError(f"{where}[observed] give both {name} and {name}_sd")
        value, sd = _number(raw, name, where), _number(raw, f"{name}_sd", where)
        if not sd > 0:
            raise ConfigError(f"{where}[observed] {name}_sd = {sd}: must be positive")
        found.append(Observation(name, value, sd))
    return tuple(found)


def _dimension(key: str, raw: Any, where: str) -> Dimension:
    if key == SEED_KEY:
        raise ConfigError(f"{where}[search] {key}: the seeds are set by the fit, not searched")
    if isinstance(raw, list):
        if not raw:
            raise ConfigError(f"{where}[search] {key} = []: give at least one choice")
        return Dimension(key, choices=tuple(raw))
    if not isinstance(raw, Mapping) or set(raw) != {"lo", "hi"}:
        raise ConfigError(
            f"{where}[search] {key} = {raw!r}: give a range {{ lo = …, hi = … }} or a list"
        )
    lo, hi = _number(raw, "lo", where), _number(raw, "hi", where)
    if not lo <= hi:
        raise ConfigError(f"{where}[search] {key}: lo = {lo:g} must not exceed hi = {hi:g}")
    integer = all(isinstance(raw[k], int) and not isinstance(raw[k], bool) for k in ("lo", "hi"))
    return Dimension(key, lo, hi, integer)


def _flat_keys(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a [search] or [set] table written as nested TOML keys."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and not {"lo", "hi"} <= set(value) and "." not in key:
            out.update(_flat_keys(value, f"{dotted}."))
        else:
            out[dotted] = value
    return out


def load_fit(path: str | Path) -> FitSpec:
    """Read and validate a fit file (ConfigError naming the file and the bad key)."""
    source = Path(path).resolve()
    doc = read_document(source)
    where = f"{path}: "
    unknown = sorted(set(doc) - set(FIT_KEYS))
    if unknown:
        raise ConfigError(
            f"{where}unknown key(s) {', '.join(unknown)} (a fit file takes {', '.join(FIT_KEYS)})"
        )
    if not isinstance(doc.get("base"), str):
        raise ConfigError(f"{where}base: give the build config file the fit starts from")
    base = (source.parent / Path(doc["base"]).expanduser()).resolve()
    if not base.is_file():
        raise ConfigError(f"{where}base = {doc['base']!r}: no such file ({base})")
    base_document = read_document(base)
    repetitions = doc.get("repetitions", 3)
    budget = doc.get("budget")
    for key, value in (("repetitions", repetitions), ("budget", budget)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ConfigError(f"{where}{key} = {value!r}: give a whole number ≥ 1")
    if budget < repetitions:
        raise ConfigError(
            f"{where}budget = {budget} is below repetitions = {repetitions}: "
            "the budget counts builds and must hold at least one setting"
        )
    default_seed = lookup(base_document, SEED_KEY)
    seed = doc.get("seed", default_seed if default_seed is not None else 1)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{where}seed = {seed!r}: give a non-negative whole number")
    search = doc.get("search")
    if not isinstance(search, Mapping) or not search:
        raise ConfigError(f"{where}[search] is missing: give the dotted keys to search")
    dimensions = tuple(_dimension(k, v, where) for k, v in _flat_keys(search).items())
    fixed = doc.get("set", {})
    if not isinstance(fixed, Mapping):
        raise ConfigError(f"{where}[set] must be a table of dotted keys")
    fixed = _flat_keys(fixed)
    both = sorted(set(fixed) & {d.key for d in dimensions})
    if both:
        raise ConfigError(f"{where}{both[0]} is in [set] and [search]: keep one of them")
    observed = _observed(doc.get("observed"), where)
    return FitSpec(
        source, base, base_document, repetitions, budget, seed, observed, dimensions, fixed
    )


def _point(dimensions: Sequence[Dimension], units: np.ndarray) -> dict[str, Any]:
    return {d.key: d.value(float(u)) for d, u in zip(dimensions, units, strict=True)}


def _key(point: Mapping[str, Any]) -> str:
    return repr(sorted(point.items()))


def design(spec: FitSpec) -> list[dict[str, Any]]:
    """The space-filling settings: a Latin hypercube of the search space.

    Duplicates (integer ranges and choices can make them) are dropped; the number of
    settings is :data:`EXPLORE_SHARE` of what the budget holds (at least one).
    """
    from scipy.stats import qmc

    count = max(1, math.ceil(EXPLORE_SHARE * spec.max_points))
    sampler = qmc.LatinHypercube(d=len(spec.dimensions), seed=np.random.default_rng(spec.seed))
    points: dict[str, dict[str, Any]] = {}
    for units in sampler.random(count):
        point = _point(spec.dimensions, units)
        points.setdefault(_key(point), point)
    return list(points.values())


def refine(
    spec: FitSpec,
    tried: Sequence[Mapping[str, Any]],
    misfits: Sequence[float],
    count: int,
    round_index: int,
) -> list[dict[str, Any]]:
    """Up to ``count`` new settings around the best ones tried so far.

    New points are drawn uniformly in boxes of half-width :data:`REFINE_WIDTH` (halved
    each round) of every range, about the three settings with the lowest misfit (choices
    are kept). Settings already tried are not proposed again.
    """
    finite = [i for i, m in enumerate(misfits) if math.isfinite(m)]
    if not finite or count <= 0:
        return []
    best = sorted(finite, key=lambda i: misfits[i])[:3]
    rng = np.random.default_rng([spec.seed, 7, round_index])
    width = REFINE_WIDTH * 0.5**round_index
    seen = {_key(p) for p in tried}
    points: dict[str, dict[str, Any]] = {}
    for attempt in range(20 * count):
        if len(points) >= count:
            break
        parent = tried[best[attempt % len(best)]]
        point = {}
        for d in spec.dimensions:
            if d.choices:
                point[d.key] = parent[d.key]
                continue
            u = d.unit(parent[d.key]) + rng.uniform(-width, width)
            point[d.key] = d.value(min(max(u, 0.0), np.nextafter(1.0, 0.0)))
        key = _key(point)
        if key not in seen:
            seen.add(key)
            points[key] = point
    return list(points.values())

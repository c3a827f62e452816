"""The original SCARLET-1.0 code's own figures, measured by running it under GNU Octave.

The reference harness ``benchmarks/original/harness.py`` runs the original's published
figure scripts (``scriptFig16.m``: 27Sk21, ``scriptFig17.m``: EJ15), changed only by the
patch ``benchmarks/original/scarlet-1.0-octave.patch``, one seed per Octave process, and
dumps each final aggregate. What it measured is stored with its provenance in the package
data file ``data/original_code.json`` (:func:`stored_cases`), so that the ``paper``
family, the report and the tests have the original code's numbers where Octave is
missing. :func:`read_dump` reads one dump (the original's final sphere list, its
particles' hull vertices and volumes, and its own porosity figures); :func:`agreement`
applies the like-for-like criteria of the comparison: mean porosity within
max(0.01, 2 combined standard errors), mean D_agg within 2 %, mean V_int within 1 %.

Units are the original's: µm and µm³.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from scarlet.errors import ScarletError

if TYPE_CHECKING:
    from scarlet.placements import Aggregate

#: Package data file of the stored measurements.
STORE_NAME = "original_code.json"
#: Format of the stored measurements (bumped when the layout changes).
STORE_FORMAT = 1
#: Agreement criteria: porosity floor, relative D_agg and V_int tolerances.
POROSITY_FLOOR = 0.01
D_AGG_TOLERANCE = 0.02
V_INT_TOLERANCE = 0.01


@dataclass(frozen=True)
class OriginalCase:
    """One setup of the original code the harness runs.

    Attributes
    ----------
    name
        Case name, as in the ``paper`` family (``"27Sk21 loose"``).
    script
        The original's figure script (without ``.m``).
    cone, rays, euler
        Ω in degrees, N_r and N_o (environment ``SCARLET_CONE`` / ``_RAYS`` / ``_EULER``
        of the patched script).
    example
        Our example config of the same case (``examples/<example>.toml``).
    as_ran
        Config overrides (``--set`` form) that make our example run as the original's
        script ran, defects included: for 27Sk21 its shape-by-size test gave the
        ≥ 63 µm particles the fine-ash shape at the coarse-ash length.
    setup
        Config overrides that give our example the case's setup (always applied).
    environment
        Further settings of the patched script, as environment variables (the pair
        script's ``SCARLET_RATIO`` and ``SCARLET_PARTICLE``).
    fills_per_run
        The script fills its particle with spheres anew in every run (a random draw:
        ``fromStlToSpheres``), so ours takes a filling of its own for every seed
        (:attr:`per_seed`).
    """

    name: str
    script: str
    cone: float
    rays: int
    euler: int
    example: str
    as_ran: tuple[str, ...] = ()
    setup: tuple[str, ...] = ()
    environment: tuple[tuple[str, str], ...] = ()
    fills_per_run: bool = False

    def per_seed(self, seed: int) -> tuple[str, ...]:
        """Config overrides of ours for one seed.

        Seed k takes the k-th packing variant when the original fills anew in every run;
        nothing otherwise.
        """
        return (f"spheres.packing_variant={seed}",) if self.fills_per_run else ()

    @property
    def key(self) -> str:
        """File-name form of the name (``"27sk21_loose"``)."""
        return self.name.lower().replace(" ", "_")

    @property
    def figure_folder(self) -> str:
        """The original's folder of the script (``"code_Fig16"``)."""
        return "code_" + self.script.removeprefix("script")


#: The pair script's case: its own particle (``ParticleParticle16.stl``, a sphere) at size
#: ratio 3, one sphere per particle (its ``fromStlToSpheres(…, 1, 1, 1, 0)``).
PAIR_SCRIPT = (("SCARLET_PARTICLE", "ParticleParticle16"), ("SCARLET_RATIO", "3"))

#: Fig. 12's setup of the pair script (Fig. 13's is the loose one).
PAIR_DENSE = (
    "placement.cone_aperture_deg=90",
    "placement.n_rays=30",
    "placement.n_orientations=10",
)

#: The cases of the harness. EJ15 tight is Fig17's script with the study's tight settings
#: (no script of the original has them); under Octave it takes about 75 minutes a run.
CASES: dict[str, OriginalCase] = {
    case.name: case
    for case in (
        OriginalCase(
            "27Sk21 loose",
            "scriptFig16",
            1.0,
            1,
            1,
            "27Sk21_loose",
            ("coating.1.shape=fine_ash", "coating.1.size_as=coarse_ash"),
        ),
        OriginalCase("EJ15 loose", "scriptFig17", 1.0, 1, 1, "EJ15_loose"),
        OriginalCase("EJ15 tight", "scriptFig17", 50.0, 30, 10, "EJ15_tight"),
        OriginalCase(
            "pair loose",
            "scriptFig12_13",
            1.0,
            1,
            1,
            "pair_spheres",
            environment=PAIR_SCRIPT,
            fills_per_run=True,
        ),
        OriginalCase(
            "pair dense",
            "scriptFig12_13",
            90.0,
            30,
            10,
            "pair_spheres",
            setup=PAIR_DENSE,
            environment=PAIR_SCRIPT,
            fills_per_run=True,
        ),
        OriginalCase(
            "packing limit",
            "scriptFig10",
            90.0,
            10,
            1,
            "packing_limit_spheres",
            fills_per_run=True,
        ),
    )
}


@dataclass(frozen=True)
class RunFigures:
    """What one run measured (the original's or ours), in µm and µm³.

    Attributes
    ----------
    seed
        The seed (``rand``/``randn`` state of the original; ``placement.seed`` of ours).
    porosity
        1 − V_int / V_ext.
    v_int, v_ext
        Solid volume and envelope volume.
    wall_s
        Wall time of the run in seconds (``nan`` if unknown).
    v_spheres, v_sampled
        Volume of the same aggregate's hull of the spheres (our ``"spheres"``
        envelope) and of SCARLET-1.0's sampled envelope (``nan`` where not measured).
    """

    seed: int
    porosity: float
    v_int: float
    v_ext: float
    wall_s: float = math.nan
    v_spheres: float = math.nan
    v_sampled: float = math.nan

    def in_envelope(self, envelope: str) -> RunFigures:
        """The same run measured in another envelope.

        ``"spheres"``: the hull of the spheres; ``"sampled"``: the original's; ``"own"``:
        as it is.
        """
        if envelope == "own":
            return self
        volume = {"spheres": self.v_spheres, "sampled": self.v_sampled}[envelope]
        return RunFigures(self.seed, 1.0 - self.v_int / volume, self.v_int, volume, self.wall_s)

    @property
    def d_agg(self) -> float:
        """D_agg = (6 V_ext / π)^(1/3)."""
        return (6.0 * self.v_ext / math.pi) ** (1.0 / 3.0)

    def as_dict(self) -> dict[str, float | int]:
        """JSON form (D_agg included for readers of the file)."""
        out: dict[str, float | int] = {
            "seed": self.seed,
            "porosity": self.porosity,
            "d_agg_um": self.d_agg,
            "v_int_um3": self.v_int,
            "v_ext_um3": self.v_ext,
            "wall_s": self.wall_s,
        }
        for key, value in (("v_spheres_um3", self.v_spheres), ("v_sampled_um3", self.v_sampled)):
            if math.isfinite(value):
                out[key] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunFigures:
        """Inverse of :meth:`as_dict`."""
        return cls(
            int(data["seed"]),
            float(data["porosity"]),
            float(data["v_int_um3"]),
            float(data["v_ext_um3"]),
            float(data.get("wall_s", math.nan)),
            float(data.get("v_spheres_um3", math.nan)),
            float(data.get("v_sampled_um3", math.nan)),
        )


@dataclass(frozen=True)
class Summary:
    """Mean, sample standard deviation, standard error and range of one figure."""

    mean: float
    sd: float
    n: int
    low: float
    high: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Summary:
        """Summary of ``values`` (finite values only)."""
        data = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
        if len(data) == 0:
            return cls(math.nan, math.nan, 0, math.nan, math.nan)
        sd = float(data.std(ddof=1)) if len(data) > 1 else 0.0
        return cls(float(data.mean()), sd, len(data), float(data.min()), float(data.max()))

    @property
    def se(self) -> float:
        """Standard error of the mean."""
        return self.sd / math.sqrt(self.n) if self.n else math.nan


def summaries(runs: Sequence[RunFigures]) -> dict[str, Summary]:
    """Per-figure summaries (porosity, d_agg, v_int, v_ext, wall_s) of a set of runs."""
    return {
        name: Summary.of([float(getattr(run, name)) for run in runs])
        for name in ("porosity", "d_agg", "v_int", "v_ext", "wall_s")
    }


@dataclass(frozen=True)
class Agreement:
    """The like-for-like verdict of ours against the original (see :func:`agreement`)."""

    porosity_gap: float
    porosity_allowed: float
    d_agg_ratio: float
    v_int_ratio: float

    @property
    def porosity_ok(self) -> bool:
        """Mean porosities within max(0.01, 2 combined standard errors)."""
        return abs(self.porosity_gap) <= self.porosity_allowed

    @property
    def d_agg_ok(self) -> bool:
        """Mean D_agg within 2 %."""
        return abs(self.d_agg_ratio - 1.0) <= D_AGG_TOLERANCE

    @property
    def v_int_ok(self) -> bool:
        """Mean V_int within 1 %."""
        return abs(self.v_int_ratio - 1.0) <= V_INT_TOLERANCE

    @property
    def ok(self) -> bool:
        """All three criteria hold."""
        return self.porosity_ok and self.d_agg_ok and self.v_int_ok


def agreement(ours: Sequence[RunFigures], original: Sequence[RunFigures]) -> Agreement:
    """Compare two sets of runs of the same case.

    Parameters
    ----------
    ours, original
        Runs of each side (at least two each, for the standard errors).

    Returns
    -------
    Agreement
        Gap of the mean porosities (ours − original) and the gap allowed,
        max(0.01, 2·√(SE₁² + SE₂²)); ratios ours / original of the mean D_agg and V_int.
    """
    if len(ours) < 2 or len(original) < 2:
        raise ValueError("agreement needs at least two runs on each side")
    mine, theirs = summaries(ours), summaries(original)
    combined = math.hypot(mine["porosity"].se, theirs["porosity"].se)
    return Agreement(
        porosity_gap=mine["porosity"].mean - theirs["porosity"].mean,
        porosity_allowed=max(POROSITY_FLOOR, 2.0 * combined),
        d_agg_ratio=mine["d_agg"].mean / theirs["d_agg"].mean,
        v_int_ratio=mine["v_int"].mean / theirs["v_int"].mean,
    )


@dataclass(frozen=True)
class StoredCase:
    """The stored runs of one case of the original code and how they were made."""

    case: OriginalCase
    runs: tuple[RunFigures, ...]
    provenance: dict[str, Any]

    @property
    def summary(self) -> dict[str, Summary]:
        """Per-figure summaries of the runs."""
        return summaries(self.runs)


def store_path() -> Path:
    """The package data file of the stored measurements (may not exist yet)."""
    return Path(str(resources.files("scarlet_validation") / "data" / STORE_NAME))


def read_store(path: str | Path | None = None) -> dict[str, Any]:
    """The stored measurements as a JSON document (an empty one if there is no file).

    Raises
    ------
    ScarletError
        If the file is not a measurement store of this format.
    """
    path = Path(path) if path is not None else store_path()
    if not path.exists():
        return {"format": STORE_FORMAT, "cases": {}}
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ScarletError(f"{path}: not valid JSON ({exc})") from exc
    if doc.get("format") != STORE_FORMAT or not isinstance(doc.get("cases"), dict):
        raise ScarletError(
            f"{path}: not an original-code measurement store of format {STORE_FORMAT}"
        )
    return doc


def stored_cases(path: str | Path | None = None) -> dict[str, StoredCase]:
    """Every stored case with at least one run, by case name."""
    out = {}
    for name, entry in read_store(path)["cases"].items():
        if name not in CASES or not entry.get("runs"):
            continue
        runs = tuple(RunFigures.from_dict(run) for run in entry["runs"])
        out[name] = StoredCase(CASES[name], runs, dict(entry.get("provenance", {})))
    return out


@dataclass(frozen=True)
class OriginalDump:
    """The final aggregate of one run of the original code (harness dump).

    Attributes
    ----------
    owner
        (N,) particle index of each sphere (0 = the core).
    centres, radii
        (N, 3) centres and (N,) radii of every sphere, µm.
    hull_owner, hull_points
        Particle index and (M, 3) coordinates of the vertices of each particle mesh's
        convex hull.
    particle_volumes
        Mesh volume of each particle, µm³.
    figures
        The original's own porosity, V_int and V_ext (its sampled sphere envelope).
    octave_version
        Version of the Octave that ran it.
    """

    owner: np.ndarray
    centres: np.ndarray
    radii: np.ndarray
    hull_owner: np.ndarray
    hull_points: np.ndarray
    particle_volumes: np.ndarray
    figures: RunFigures
    octave_version: str

    @property
    def n_particles(self) -> int:
        """Particles, core included."""
        return len(self.particle_volumes)


def read_dump(path: str | Path) -> OriginalDump:
    """Read a dump written by the harness's Octave driver (MAT v7).

    Raises
    ------
    ScarletError
        If the file is missing or not a complete harness dump.
    """
    from scipy.io import loadmat
    from scipy.io.matlab import MatReadError

    path = Path(path)
    try:
        data = loadmat(path)
    except (OSError, ValueError, MatReadError) as exc:
        raise ScarletError(f"{path}: cannot read the dump ({exc})") from exc
    fields = ("spheres", "hull_points", "particle_volume", "porosity", "vol_int", "vol_ext")
    missing = [name for name in fields if name not in data]
    if missing:
        raise ScarletError(f"{path}: not a harness dump (missing {', '.join(missing)})")
    spheres = np.asarray(data["spheres"], dtype=float).reshape(-1, 5)
    hull = np.asarray(data["hull_points"], dtype=float).reshape(-1, 4)
    volumes = np.asarray(data["particle_volume"], dtype=float).ravel()

    def scalar(name: str) -> float:
        return float(np.asarray(data.get(name, [[math.nan]])).ravel()[0])

    figures = RunFigures(
        int(scalar("seed")) if "seed" in data else 0,
        scalar("porosity"),
        scalar("vol_int"),
        scalar("vol_ext"),
        scalar("wall_s"),
    )
    version = data.get("octave_version")
    return OriginalDump(
        owner=spheres[:, 0].astype(int) - 1,
        centres=spheres[:, 1:4],
        radii=spheres[:, 4],
        hull_owner=hull[:, 0].astype(int) - 1,
        hull_points=hull[:, 1:4],
        particle_volumes=volumes,
        figures=figures,
        octave_version=str(np.asarray(version).ravel()[0]) if version is not None else "",
    )


def saved_sphere_list(folder: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Every sphere of a saved sphere-backend build (``scarlet build`` output folder).

    Returns
    -------
    (centres, radii)
        (N, 3) and (N,), in the config's length unit (see :func:`saved_body_spheres`).
    """
    placed = saved_body_spheres(folder)[1]
    return np.concatenate([c for c, _ in placed]), np.concatenate([r for _, r in placed])


def saved_body_spheres(
    folder: str | Path,
) -> tuple[Aggregate, list[tuple[np.ndarray, np.ndarray]]]:
    """A saved sphere-backend build's placements and the spheres of each placed body.

    The bodies are prepared again from the build's resolved config (its per-shape
    options included, e.g. the stored fillings of the preset), so the spheres are the
    ones the build collided.

    Returns
    -------
    (aggregate, spheres)
        The build's :class:`~scarlet.placements.Aggregate` and, for each of its
        placements (core first), the (K, 3) centres and (K,) radii of its spheres.
    """
    from scarlet.backend.registry import get_backend
    from scarlet.config.build_config import BuildConfig
    from scarlet.config.shape_options import prepare_bodies
    from scarlet.output.saved import load_saved
    from scarlet_spheres.body import placed_spheres

    aggregate, config, shapes = load_saved(folder)
    if not config:
        raise ScarletError(f"{folder}: no metrics.json with the build's config")
    built = BuildConfig.from_dict(config, base_dir=folder)
    backend = get_backend("spheres")(built.backend_options.get("spheres", {}), None)
    bodies = prepare_bodies(backend, shapes, built.shape_options())
    return aggregate, [placed_spheres(bodies[p.shape], p) for p in aggregate.placements]


def swapped_volumes(
    centres: np.ndarray, radii: np.ndarray, rng: np.random.Generator
) -> tuple[float, float]:
    """A final sphere list's hull-of-spheres volume and one draw of the original's.

    See :mod:`scarlet_spheres.sampled_envelope`.
    """
    from scarlet_spheres.sampled_envelope import sampled_hull_volume, sphere_hull_volume

    return sphere_hull_volume(centres, radii), sampled_hull_volume(centres, radii, rng)

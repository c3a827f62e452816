"""Compare backends on one build config: ``scarlet compare CONFIG.toml --out DIR``.

The config is grown with every backend setting (by default the sphere backend with the
config's ``[spheres]`` table and the exact backend with its ``[exact]`` table) for the
same seeds, each result is evaluated with both envelopes, the sphere backend's meshes are
measured for interpenetration, and every build is checked for the invariants. Every
build of the validation suite goes through the same :func:`scarlet_validation.runs.run_one`, and
its real-aggregate case is made of the same studies (:func:`study_specs`,
:func:`study_from_records`) as this command.

The reference is the exact backend with the mesh envelope (exact geometry). A backend ×
envelope agrees with it when the difference of the mean porosities is within the
tolerance: by default twice the standard error of that difference over the repetitions
(the difference cannot be told from seed-to-seed scatter), each backend's standard
deviation being that of its runs or, where the caller recorded one (the validation's real
aggregates), the seed-to-seed σ measured over many seeds; or a fixed tolerance.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scarlet.config.build_config import read_document
from scarlet_validation.invariants import invariant_rows
from scarlet_validation.record_store import RecordStore
from scarlet_validation.report import markdown_table, number, write_report
from scarlet_validation.results import Figure, Row, Section
from scarlet_validation.run_types import (
    DEFAULT_ENVELOPES,
    EnvelopeChoice,
    RunRecord,
    RunSpec,
    Setting,
)
from scarlet_validation.runs import mean_std, print_progress, run_all

#: The backend whose mesh-envelope porosity is the reference of a comparison.
REFERENCE_BACKEND = "exact"
REFERENCE_ENVELOPE = "mesh"


#: The settings a comparison runs by default: the sphere backend and the exact backend,
#: each with the config's own options table.
DEFAULT_SETTINGS = (Setting.of("spheres"), Setting.of("exact"))


@dataclass
class Study:
    """The runs of one configuration under several backend settings, and their summary."""

    label: str
    records: list[RunRecord]
    rows: list[Row] = field(default_factory=list)
    table: str = ""
    figures: list[Figure] = field(default_factory=list)


def study_specs(
    document: Mapping[str, Any],
    base_dir: str | Path,
    label: str,
    settings: Sequence[Setting],
    seeds: Sequence[int],
    *,
    envelopes: tuple[EnvelopeChoice, ...] = DEFAULT_ENVELOPES,
    measure_overlap: bool = True,
    check_repeat: bool = True,
    save_root: str | Path | None = None,
) -> list[RunSpec]:
    """The runs of a study: every setting × every seed (the same seeds for all).

    The first seed of each setting is grown twice (same seed → same aggregate); the
    meshes of every non-exact backend's builds are measured for interpenetration.
    """
    specs = []
    for setting in settings:
        for k, seed in enumerate(seeds):
            save = None
            if save_root is not None:
                tag = setting.label(document).replace(" ", "").replace("=", "")
                save = str(Path(save_root) / f"{setting.backend}-{tag}-seed{seed}")
            specs.append(
                RunSpec(
                    group=label,
                    setting=setting,
                    seed=int(seed),
                    document=dict(document),
                    base_dir=str(base_dir),
                    envelopes=envelopes,
                    measure_overlap=measure_overlap and setting.backend != REFERENCE_BACKEND,
                    check_repeat=check_repeat and k == 0,
                    save_dir=save,
                )
            )
    return specs


def _difference_tolerance(
    a: Sequence[float],
    b: Sequence[float],
    sigma_a: float | None = None,
    sigma_b: float | None = None,
) -> float:
    """Twice the standard error of mean(a) − mean(b).

    Each side's seed-to-seed standard deviation is ``sigma_a`` / ``sigma_b`` when given
    (measured over many seeds), else the standard deviation of its values; ∞ when a side
    has no values, or fewer than 2 and no given σ.
    """

    def variance_of_mean(values: Sequence[float], sigma: float | None) -> float:
        if not values or (sigma is None and len(values) < 2):
            return math.inf
        std = sigma if sigma is not None else mean_std(values)[1]
        return std * std / len(values)

    return 2.0 * math.sqrt(variance_of_mean(a, sigma_a) + variance_of_mean(b, sigma_b))


def summarise(
    label: str,
    records: Sequence[RunRecord],
    tolerance: float | None = None,
    envelopes: Sequence[str] = ("mesh", "spheres"),
    scatter: Mapping[str, float] | None = None,
) -> tuple[list[Row], str]:
    """Porosity rows against the reference and a table of mean ± std for one study.

    Parameters
    ----------
    label
        Case name of the rows.
    records
        The study's runs.
    tolerance
        Fixed tolerance on the mean porosity difference; ``None`` for twice its
        standard error over the repetitions.
    envelopes
        Envelope labels to report.
    scatter
        Seed-to-seed standard deviation of the porosity by backend, measured over many
        seeds, for the default tolerance (a backend not in it: the σ of its runs).
    """
    by_setting: dict[tuple[str, str], list[RunRecord]] = {}
    for record in records:
        by_setting.setdefault((record.backend, record.setting), []).append(record)
    reference_key = next((k for k in by_setting if k[0] == REFERENCE_BACKEND), None)
    if reference_key is None:
        reference_key = next(iter(by_setting))
    reference = [r.porosity[REFERENCE_ENVELOPE] for r in by_setting[reference_key] if r.ok]
    ref_mean, _ = mean_std(reference)
    source = f"{reference_key[0]} backend, {REFERENCE_ENVELOPE} envelope (mean of {len(reference)})"
    rows: list[Row] = []
    table_rows = []
    for (backend, setting), runs in by_setting.items():
        done = [r for r in runs if r.ok]
        overlap_mean, _ = mean_std([r.overlap_fraction for r in done])
        seconds, _ = mean_std([r.grow_seconds for r in done])
        size_mean, _ = mean_std([r.size for r in done])
        for envelope in envelopes:
            values = [r.porosity[envelope] for r in done if envelope in r.porosity]
            mean, std = mean_std(values)
            table_rows.append(
                [
                    backend,
                    setting,
                    envelope,
                    f"{number(mean, 4)} ± {number(std, 2)}",
                    str(len(values)),
                    number(size_mean, 4),
                    "—" if math.isnan(overlap_mean) else f"{100 * overlap_mean:.3g} %",
                    number(seconds, 3),
                ]
            )
            if (backend, setting) == reference_key and envelope == REFERENCE_ENVELOPE:
                continue
            sigmas = scatter or {}
            bound = (
                tolerance
                if tolerance is not None
                else _difference_tolerance(
                    values, reference, sigmas.get(backend), sigmas.get(reference_key[0])
                )
            )
            rows.append(
                Row(
                    f"{label}: porosity",
                    backend,
                    envelope,
                    f"{setting}; mean of {len(values)}",
                    ref_mean,
                    mean if values else math.nan,
                    bound,
                    source=source,
                    kind="comparison",
                )
            )
        if not math.isnan(overlap_mean):
            rows.append(
                Row(
                    f"{label}: mesh interpenetration / ΣV",
                    backend,
                    "-",
                    f"{setting}; mean of {len(done)}",
                    0.0,
                    overlap_mean,
                    source="exact overlap volume (manifold3d)",
                )
            )
    table = markdown_table(
        [
            "backend",
            "setting",
            "envelope",
            "porosity mean ± std",
            "runs",
            "D_agg (mesh)",
            "mesh interpenetration",
            "s per build",
        ],
        table_rows,
    )
    return rows, f"**{label}**\n\n{table}"


def band_curves(
    records: Sequence[RunRecord], envelopes: Sequence[str] = ("mesh",)
) -> dict[str, list[list[float]]]:
    """Porosity-vs-collisions curves per (backend, setting, envelope).

    The curves are for bands; builds with no coating particle have no curve.
    """
    curves: dict[str, list[list[float]]] = {}
    for record in records:
        if not record.ok:
            continue
        for envelope in envelopes:
            if record.history.get(envelope):
                key = f"{record.backend} {record.setting}, {envelope} envelope"
                curves.setdefault(key, []).append(record.history[envelope])
    return curves


def seeds_for(document: Mapping[str, Any], repetitions: int) -> list[int]:
    """The document's seed (default 1) and the next ``repetitions − 1``."""
    first = int(document.get("placement", {}).get("seed", 1))
    return [first + k for k in range(repetitions)]


def study_from_records(
    label: str,
    records: Sequence[RunRecord],
    out_dir: str | Path,
    figure_name: str,
    tolerance: float | None = None,
    scatter: Mapping[str, float] | None = None,
) -> Study:
    """Rows, table and porosity band plot of one study's finished runs.

    Parameters
    ----------
    label
        Name of the study (rows' case prefix).
    records
        Its runs (every setting and seed).
    out_dir
        Report folder the figure is written to.
    figure_name
        File name of the porosity band plot.
    tolerance, scatter
        See :func:`summarise`.
    """
    from scarlet.plotting.charts import plot_bands

    rows, table = summarise(label, records, tolerance, scatter=scatter)
    study = Study(label, list(records), rows, table)
    curves = band_curves(records, ("mesh",))
    curves.update(
        {k: v for k, v in band_curves(records, ("spheres",)).items() if k.startswith("spheres")}
    )
    if curves:
        plot_bands(curves, Path(out_dir) / figure_name, title=label)
        study.figures.append(
            Figure(figure_name, f"{label}: porosity vs collisions, mean and 68 % band")
        )
    return study


def compare_study(
    document: Mapping[str, Any],
    base_dir: str | Path,
    label: str,
    out_dir: str | Path,
    figure_name: str,
    *,
    settings: Sequence[Setting] | None = None,
    repetitions: int = 3,
    tolerance: float | None = None,
    workers: int = 1,
    save_runs: bool = False,
    store: RecordStore | None = None,
    scheduler: str | None = None,
) -> Study:
    """Grow one configuration with every setting and seed; rows, table and band plot.

    Parameters
    ----------
    document, base_dir
        The config document and the folder its relative paths are relative to.
    label
        Name of the study (rows' case prefix).
    out_dir
        Report folder (figures go here; runs under ``runs/`` when ``save_runs``).
    figure_name
        File name of the porosity band plot.
    settings
        Backend settings (default: :data:`DEFAULT_SETTINGS`).
    repetitions
        Number of seeds: the document's seed and the next ``repetitions − 1``.
    tolerance
        See :func:`summarise`.
    workers
        Local worker processes (ignored with ``scheduler``).
    save_runs
        Write every build's placements, history and metrics.
    store
        Finished builds to reuse and to add to (see :mod:`scarlet_validation.record_store`).
    scheduler
        Address of a Dask scheduler to run the builds on (``None``: local workers).
    """
    out = Path(out_dir)
    specs = study_specs(
        document,
        base_dir,
        label,
        list(settings or DEFAULT_SETTINGS),
        seeds_for(document, repetitions),
        save_root=out / "runs" / figure_name.removesuffix(".png") if save_runs else None,
    )
    records = run_all(specs, workers, print_progress("compare"), store, scheduler)
    return study_from_records(label, records, out, figure_name, tolerance)


def compare_config(
    config_path: str | Path,
    out_dir: str | Path,
    repetitions: int = 3,
    tolerance: float | None = None,
    workers: int = 1,
    fresh: bool = False,
    scheduler: str | None = None,
) -> tuple[list[Section], Path]:
    """``scarlet compare``: run a user's config with both backends and write the report.

    Builds finished by an earlier run into the same ``out_dir`` are reused (an
    interrupted comparison resumes) unless ``fresh``.

    Returns
    -------
    sections, report
        The report's sections and the path of ``report.md``.
    """
    started = time.perf_counter()
    path = Path(config_path)
    document = read_document(path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    store = RecordStore.of_report(out, fresh)
    study = compare_study(
        document,
        path.resolve().parent,
        path.stem,
        out,
        "porosity_bands.png",
        repetitions=repetitions,
        tolerance=tolerance,
        workers=workers,
        save_runs=True,
        store=store,
        scheduler=scheduler,
    )
    rule = (
        f"a fixed tolerance of {tolerance:g}"
        if tolerance is not None
        else "twice the standard error of the difference of the means (the difference "
        "is within the seed-to-seed scatter)"
    )
    porosity = Section(
        "porosity",
        "Porosity: both backends, both envelopes",
        intro=(
            f"`{path}` grown with each backend for seeds "
            f"{', '.join(str(s) for s in sorted({r.seed for r in study.records}))} "
            "(the same seeds for every backend). Expected value: the exact backend's "
            "porosity in the mesh envelope (exact geometry). A row passes when the mean "
            f"differs from it by at most {rule}. The builds are in `runs/` (each folder "
            "works with `scarlet evaluate` and `scarlet export`)."
        ),
        rows=study.rows,
        tables=[study.table],
        figures=study.figures,
        advice=_advice(study),
    )
    invariants = Section(
        "invariants",
        "Invariants of every build",
        intro=(
            "No interpenetration of the backend's own geometry (replayed into a fresh "
            "scene), a contact for every arrival, mean coordination 2(N − 1)/N, porosity "
            "in [0, 1] after every collision, and the first seed of each backend grown "
            "twice to check that the same seed gives the same aggregate."
        ),
        rows=invariant_rows(study.records),
    )
    sections = [porosity, invariants]
    elapsed = time.perf_counter() - started
    porosity.elapsed_s = elapsed
    report = write_report(out, f"scarlet compare: {path.name}", sections, elapsed_s=elapsed)
    return sections, report


def _advice(study: Study) -> str:
    """A plain-language reading of a comparison."""
    lines = []
    for row in study.rows:
        if row.case.endswith("porosity") and row.envelope == "mesh":
            agree = "agrees with" if row.passed else "differs from"
            lines.append(
                f"the {row.backend} backend ({row.setting.split(';')[0]}) gives φ = "
                f"{number(row.value, 4)}, which {agree} exact geometry "
                f"({number(row.expected, 4)}) by {number(row.error, 2)}"
            )
        if row.case.endswith("interpenetration / ΣV"):
            lines.append(
                f"its meshes interpenetrate by {100 * row.value:.2g} % of the solid volume "
                "(where only its spheres touch), so its STL is not a physical solid"
            )
    if not lines:
        return "No build finished; see the invariant rows for the errors."
    return (
        "; ".join(lines)
        + ". Use the exact backend where the particles' real contacts matter (printing, "
        "non-convex shapes, contact statistics); the sphere backend where its porosity "
        "agrees and speed matters."
    )

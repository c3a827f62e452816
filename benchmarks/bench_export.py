"""Export benchmark (not a test): ``python benchmarks/bench_export.py [--work DIR]``.

Times the print export alone (``scarlet export``: simplification to the print scale,
necks, the union in pieces, the clean-up, checks, both files) of 27Sk21 loose aggregates
of 750 and 5,210 particles (the example config with ``replicate = 6``, and with
``replicate = 10, min = 0``), grown by each backend (``--backends``; spheres overlap or
leave gaps where the exact meshes touch, so the seams differ). The aggregates are grown
once (cached in ``--work``), or taken from saved folders (``--folder NAME=DIR``); the
exports go to ``--work``. Each export runs in its own process, so that its peak resident
memory is its own, and records every phase it shows progress for (simplification, neck
search, union pieces and necks, each clean-up pass and fill, the checks, the writes):
wall time, CPU time (all threads; less sensitive than the wall time to a shared
machine's load) and the peak resident set during the phase (Linux: the peak is reset at
each phase start). Reports time, time per particle and its ratio (5,210 / 750, same run
and backend), the phases grouped (union, clean-up, checks, writes), peak memory against
the export's own estimate, triangles and file sizes; writes them to
``bench_export.json`` and a bar plot of the phases to ``bench_export.png`` beside this
script (unless ``--no-plot``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import resource
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from figures import Figures

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "750": ["--set", "sizes.replicate=6"],
    "5210": ["--set", "sizes.replicate=10", "--set", "sizes.min=0"],
}
BACKENDS = ("spheres", "exact")
#: The export's phases (progress tasks) by the part of the export they belong to.
GROUPS = {
    "simplifying meshes": "preparation",
    "finding necks": "preparation",
    "uniting particles": "union",
    "joining necks": "union",
    "removing slivers": "clean-up",
    "filling tangles": "clean-up",
    "finding touching faces": "checks",
    "checking the print file": "checks",
    "writing the files": "writes",
}
_STATUS = Path("/proc/self/status")


def _scarlet(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "scarlet", *args], check=True, cwd=ROOT)


def _grown(work: Path, name: str, backend: str) -> Path:
    folder = work / f"27Sk21_loose_{name}" if backend == "spheres" else (
        work / f"27Sk21_loose_{name}_{backend}"
    )  # fmt: skip
    if not (folder / "placements.json").is_file():
        _scarlet(
            "build", "examples/27Sk21_loose.toml", "--backend", backend, *CASES[name],
            "--set", "output.pictures=false", "--set", "output.stl=false",
            "--out", str(folder), "--overwrite",
            "--no-progress",
        )  # fmt: skip
    return folder


def _peak_gb() -> float | None:
    """Peak resident set since the last reset (``VmHWM``), GB; None off Linux."""
    if not _STATUS.is_file():
        return None
    for line in _STATUS.read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 2**20
    return None


def _reset_peak() -> None:
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")


def child(folder: Path, out: Path, phases_file: Path) -> None:
    """Run the export of ``folder`` into ``out``, timing each progress phase."""
    from scarlet.output.saved import export_folder
    from scarlet.runtime import progress

    phases: list[dict] = []
    original = progress.task

    @contextlib.contextmanager
    def timed(description: str, total: int | None = None, unit: str = "step") -> Iterator:
        _reset_peak()
        began, cpu = time.perf_counter(), time.process_time()
        with original(description, total, unit) as bar:
            yield bar
        phases.append(
            {
                "phase": description,
                "s": time.perf_counter() - began,
                "cpu_s": time.process_time() - cpu,
                "peak_gb": _peak_gb(),
            }
        )

    progress.task = timed
    export_folder(folder, "exact", {}, out)
    phases_file.write_text(json.dumps(phases, indent=2), encoding="utf-8")


def warm_up(work: Path) -> None:
    """Export a small real aggregate once, so that the compiled kernels are on disk.

    numba compiles them on their first use after an install or a change of their source
    (about a minute) and caches them: the exports measured then load them, as a user's
    every later run does.
    """
    from scarlet.placements import Aggregate
    from scarlet.printing import export_print
    from scarlet.shapes.shape import load_shape

    aggregate = Aggregate.load(ROOT / "tests" / "data" / "27Sk21_loose_exact_100.json")
    shapes = {spec: load_shape(spec, ROOT) for spec in aggregate.shapes()}
    began = time.perf_counter()
    export_print(aggregate, shapes, work / "warm-up")
    print(f"warm-up export (compiles the kernels if needed): {time.perf_counter() - began:.1f} s")


def _export(folder: Path, out: Path) -> dict:
    phases_file = out.with_name(f"{out.name}-phases.json")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    began = time.perf_counter()
    subprocess.run(
        [sys.executable, __file__, "--child", str(folder), str(out), str(phases_file)],
        check=True,
        cwd=ROOT,
    )
    elapsed = time.perf_counter() - began
    peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    report = json.loads((out / "export.json").read_text())["printable"]
    phases = json.loads(phases_file.read_text())
    groups: dict[str, float] = {}
    for phase in phases:
        group = GROUPS.get(phase["phase"], "other")
        groups[group] = groups.get(group, 0.0) + phase["s"]
    # Resetting the phase peaks (clear_refs) resets the one rusage reports too: the
    # export's peak is the largest of the phases' and what rusage saw after the last.
    peaks = [p["peak_gb"] for p in phases if p["peak_gb"] is not None]
    if peak_kb > before:
        peaks.append(peak_kb / 2**20)
    return {
        "folder": str(folder),
        "n_particles": report["n_particles"],
        "export_s": elapsed,
        "per_particle_ms": 1e3 * elapsed / report["n_particles"],
        "peak_rss_gb": max(peaks) if peaks else None,
        "memory_estimate_gb": report["memory_estimate_bytes"] / 2**30,
        "phases": phases,
        "groups_s": groups,
        "n_triangles": report["n_triangles"],
        "n_bonds": report["n_bonds"],
        "stl_mb": (out / "aggregate_print.stl").stat().st_size / 1e6,
        "printable": report["printable"],
        "n_bodies": report["n_bodies"],
        "self_intersections": report["self_intersections"],
        "slivers": report["slivers"],
        "neck_diameter_mm": report["print"]["neck_diameter_mm"],
    }


def plot(results: dict, path: Path) -> None:
    """Stacked bars of each export's phases (grouped), one bar per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(results)
    groups = list(dict.fromkeys([*GROUPS.values(), "other"]))
    fig, ax = plt.subplots(figsize=(6.5, 0.6 * len(names) + 1.5))
    left = [0.0] * len(names)
    for group in groups:
        widths = [results[name]["groups_s"].get(group, 0.0) for name in names]
        ax.barh(names, widths, left=left, label=group)
        left = [a + b for a, b in zip(left, widths, strict=True)]
    ax.set_xlabel("export wall time (s)")
    ax.legend(fontsize=7, ncols=3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"plot in {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=Path("bench-export-work"))
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--backends", nargs="+", default=list(BACKENDS), choices=BACKENDS)
    parser.add_argument(
        "--folder", action="append", default=[], metavar="NAME=DIR",
        help="export this saved aggregate as case NAME instead of growing it",
    )  # fmt: skip
    parser.add_argument("--json", type=Path, default=None, help="figures file")
    parser.add_argument("--no-plot", action="store_true", help="no plot")
    parser.add_argument(
        "--cold", action="store_true", help="no warm-up: the first export compiles the kernels"
    )
    parser.add_argument("--child", nargs=3, type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    args.work.mkdir(parents=True, exist_ok=True)
    given = dict(item.split("=", 1) for item in args.folder)
    folders = {name: Path(path) for name, path in given.items()} or {
        f"{name} {backend}": _grown(args.work, name, backend)
        for backend in args.backends
        for name in args.cases
    }
    if not args.cold:
        warm_up(args.work)
    results = {
        name: _export(folder, args.work / f"export-{name.replace(' ', '-')}")
        for name, folder in folders.items()
    }
    for name, row in results.items():
        print(
            f"{name}: {row['n_particles']:>5} particles: export {row['export_s']:7.1f} s "
            f"({row['per_particle_ms']:.1f} ms/particle), peak {row['peak_rss_gb']} GB "
            f"(estimated {row['memory_estimate_gb']:.2f}), {row['n_triangles']:,} triangles, "
            f"{row['stl_mb']:.1f} MB, printable {row['printable']}"
        )
        for phase in row["phases"]:
            print(
                f"    {phase['phase']:<28} {phase['s']:7.1f} s (CPU {phase['cpu_s']:6.1f} s)  "
                f"peak {phase['peak_gb']} GB"
            )
        print("    " + ", ".join(f"{group} {s:.1f} s" for group, s in row["groups_s"].items()))
    figures = Figures(__file__)
    if args.json is not None:
        figures.path = args.json
    figures["exports"] = results
    for backend in args.backends:
        small, large = results.get(f"750 {backend}"), results.get(f"5210 {backend}")
        if small and large:
            ratio = large["per_particle_ms"] / small["per_particle_ms"]
            figures[f"ratio_per_particle_5210_over_750_{backend}"] = ratio
            print(f"{backend}: time per particle, 5,210 / 750: {ratio:.2f}")
    figures.save()
    if not args.no_plot:
        plot(results, figures.path.with_suffix(".png"))


if __name__ == "__main__":
    main()

"""Export benchmark (not a test): ``python benchmarks/bench_export.py [--work DIR]``.

Times the exact backend's print export alone (``scarlet export``: simplification to the
print scale, necks, the union in pieces, checks, both files) of 27Sk21 loose aggregates
of 750 and 5,210 particles (the example config with ``replicate = 6``, and with
``replicate = 10, min = 0``). The aggregates are grown once with the sphere backend
(fast; cached in ``--work``), or taken from saved folders (``--folder NAME=DIR``, e.g.
exact-backend builds); the exports go to ``--work``. Each export runs in its own process,
so that its peak resident memory is its own, and records every phase it shows progress
for (simplification, neck search, union pieces and merges, necks, slivers, checks): wall
time and the peak resident set during the phase (Linux: the peak is reset at each phase
start). Reports
time, time per particle and its ratio (5,210 / 750, same run), peak memory against the
export's own estimate, triangles and file sizes; writes them to ``bench_export.json``
beside the printout.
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

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "750": ["--set", "sizes.replicate=6"],
    "5210": ["--set", "sizes.replicate=10", "--set", "sizes.min=0"],
}
_STATUS = Path("/proc/self/status")


def _scarlet(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "scarlet", *args], check=True, cwd=ROOT)


def _grown(work: Path, name: str, overrides: list[str]) -> Path:
    folder = work / f"27Sk21_loose_{name}"
    if not (folder / "placements.json").is_file():
        _scarlet(
            "build", "examples/27Sk21_loose.toml", "--backend", "spheres", *overrides,
            "--set", "output.pictures=false", "--out", str(folder), "--overwrite",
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
        began = time.perf_counter()
        with original(description, total, unit) as bar:
            yield bar
        phases.append(
            {"phase": description, "s": time.perf_counter() - began, "peak_gb": _peak_gb()}
        )

    progress.task = timed
    export_folder(folder, "exact", {}, out)
    phases_file.write_text(json.dumps(phases, indent=2), encoding="utf-8")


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
        "n_triangles": report["n_triangles"],
        "n_bonds": report["n_bonds"],
        "stl_mb": (out / "aggregate_print.stl").stat().st_size / 1e6,
        "printable": report["printable"],
        "n_bodies": report["n_bodies"],
        "self_intersections": report["self_intersections"],
        "slivers": report["slivers"],
        "neck_diameter_mm": report["print"]["neck_diameter_mm"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=Path("bench-export-work"))
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument(
        "--folder", action="append", default=[], metavar="NAME=DIR",
        help="export this saved aggregate as case NAME instead of growing it",
    )  # fmt: skip
    parser.add_argument("--child", nargs=3, type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    args.work.mkdir(parents=True, exist_ok=True)
    given = dict(item.split("=", 1) for item in args.folder)
    folders = {name: Path(path) for name, path in given.items()} or {
        name: _grown(args.work, name, CASES[name]) for name in args.cases
    }
    results = {
        name: _export(folder, args.work / f"export-{name}") for name, folder in folders.items()
    }
    for name, row in results.items():
        print(
            f"{name}: {row['n_particles']:>5} particles: export {row['export_s']:7.1f} s "
            f"({row['per_particle_ms']:.1f} ms/particle), peak {row['peak_rss_gb']} GB "
            f"(estimated {row['memory_estimate_gb']:.2f}), {row['n_triangles']:,} triangles, "
            f"{row['stl_mb']:.1f} MB, printable {row['printable']}"
        )
        for phase in row["phases"]:
            print(f"    {phase['phase']:<28} {phase['s']:7.1f} s  peak {phase['peak_gb']} GB")
    if {"750", "5210"} <= set(results):
        ratio = results["5210"]["per_particle_ms"] / results["750"]["per_particle_ms"]
        results["ratio_per_particle_5210_over_750"] = ratio
        print(f"time per particle, 5,210 / 750: {ratio:.2f}")
    path = Path(__file__).with_suffix(".json")
    path.write_text(json.dumps(results, indent=2), encoding="utf-8")
    print(f"figures in {path}")


if __name__ == "__main__":
    main()

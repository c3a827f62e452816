"""Export benchmark (not a test): ``python benchmarks/bench_export.py [--work DIR]``.

Times the exact backend's print export alone (``scarlet export``: simplification to the
print scale, necks, the union in pieces, checks, both files) of 27Sk21 loose aggregates
of 750 and about 5,000 particles (the example config with ``replicate = 6``, and with
``replicate = 10, min = 0``: 5,210). The aggregates are grown once with the sphere
backend (fast; cached in ``--work``); each export runs in its own process so that its
peak resident memory is its own. Reports time, time per particle and its ratio
(5,000 / 750, same run), peak memory, triangles and file sizes; writes them to
``bench_export.json`` beside the printout.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "750": ["--set", "sizes.replicate=6"],
    "5210": ["--set", "sizes.replicate=10", "--set", "sizes.min=0"],
}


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


def _export(folder: Path) -> dict:
    out = folder / "export-exact"
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    began = time.perf_counter()
    _scarlet("export", str(folder), "--out", str(out), "--no-progress")
    elapsed = time.perf_counter() - began
    peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    report = json.loads((out / "export.json").read_text())["printable"]
    return {
        "n_particles": report["n_particles"],
        "export_s": elapsed,
        "per_particle_ms": 1e3 * elapsed / report["n_particles"],
        "peak_rss_gb": peak_kb / 2**20 if peak_kb > before else None,
        "memory_estimate_gb": report["memory_estimate_bytes"] / 2**30,
        "n_triangles": report["n_triangles"],
        "stl_mb": (out / "aggregate_print.stl").stat().st_size / 1e6,
        "printable": report["printable"],
        "self_intersections": report["self_intersections"],
        "slivers": report["slivers"],
        "neck_diameter_mm": report["print"]["neck_diameter_mm"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=Path("bench-export-work"))
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    results = {name: _export(_grown(args.work, name, CASES[name])) for name in args.cases}
    for row in results.values():
        print(
            f"{row['n_particles']:>5} particles: export {row['export_s']:7.1f} s "
            f"({row['per_particle_ms']:.1f} ms/particle), peak {row['peak_rss_gb']} GB "
            f"(estimated {row['memory_estimate_gb']:.2f}), {row['n_triangles']:,} triangles, "
            f"{row['stl_mb']:.1f} MB, printable {row['printable']}"
        )
    if {"750", "5210"} <= set(results):
        ratio = results["5210"]["per_particle_ms"] / results["750"]["per_particle_ms"]
        results["ratio_per_particle_5210_over_750"] = ratio
        print(f"time per particle, 5,210 / 750: {ratio:.2f}")
    path = Path(__file__).with_suffix(".json")
    path.write_text(json.dumps(results, indent=2), encoding="utf-8")
    print(f"figures in {path}")


if __name__ == "__main__":
    main()

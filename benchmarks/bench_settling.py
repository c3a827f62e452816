"""Cost of the settling metrics (not a test): `python benchmarks/bench_settling.py`.

Measures, in one run, on the recommended 27Sk21 loose config (750 particles, sphere
backend, seed 1, pictures and export off):

1. the build itself (``scarlet.grow``: placement and the metrics, descriptors and
   settling included) — the baseline;
2. the shape descriptors of its envelope (:func:`scarlet.settling.aggregate.shape_descriptors`
   on the hull points the build tracked);
3. the settling block (terminal velocity under the three laws);
4. the solid's sampled mean projected area (``scarlet settle --shadow``: 64 directions,
   160² rays each, on every placed mesh).

Each is given in CPU seconds (``time.process_time``) and as a fraction of the build.
Figures go to ``--json`` (default ``bench_settling.json``) and to the printout.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from scarlet.config.build_config import load_config
from scarlet.files.examples import examples_dir
from scarlet.growth.driver import grow
from scarlet.metrics.envelope import HullTracker
from scarlet.settling.aggregate import mesh_points, settling_metrics, shape_descriptors
from scarlet.settling.descriptors import mean_projected_area
from scarlet.shapes.placed_meshes import placed_meshes


def _timed(function):
    started = time.process_time()
    value = function()
    return value, time.process_time() - started


def main() -> None:
    """Run the benchmark and write its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, default=Path("bench_settling.json"))
    args = parser.parse_args()
    config = load_config(
        examples_dir() / "recommended_27Sk21_loose.toml",
        {"output.pictures": False, "output.stl": False},
    )
    grow(load_config(examples_dir() / "demo.toml", {"sizes.replicate": 1}))  # one-time costs
    result, build = _timed(lambda: grow(config))
    hull = HullTracker()
    hull.add(mesh_points(result.aggregate, result.shapes))
    shape, descriptors = _timed(lambda: shape_descriptors(result.aggregate, result.shapes,
                                                          hull.points))  # fmt: skip
    metrics = {**result.metrics, "shape": shape}
    _, settling = _timed(lambda: settling_metrics(metrics, config.settling,
                                                  config.material.length_unit))  # fmt: skip
    meshes = placed_meshes(result.aggregate, result.shapes)
    _, shadow = _timed(lambda: mean_projected_area(meshes))
    figures = {
        "particles": len(result.aggregate.particles),
        "hull_vertices": len(hull.points),
        "triangles": sum(len(m.faces) for m in meshes),
        "build_cpu_s": build,
        "descriptors_cpu_s": descriptors,
        "settling_cpu_s": settling,
        "shadow_cpu_s": shadow,
        "descriptors_per_build": descriptors / build,
        "settling_per_build": settling / build,
        "shadow_per_build": shadow / build,
    }
    for key, value in figures.items():
        print(f"{key:<22} {value:.4g}" if isinstance(value, float) else f"{key:<22} {value}")
    args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()

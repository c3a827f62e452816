"""Exact-backend benchmarks (not tests): run `python benchmarks/bench_exact_contact.py`.

Measures, in one run so that the ratios compare like with like:

* time per ``first_contact`` query with N = 100, 500 and 1000 ellipsoids placed around a
  sphere (rays aimed at the centre from random directions; the moving body's geometry is
  built once per batch, as in a build where N_r × N_o candidates share one particle);
  target: N = 1000 within 2× of N = 100;
* CoACD decomposition time, number of parts and part-volume ratios of L_shaped.stl (and
  of the scanned particle.stl with ``--scanned``, about a minute);
* time of the printable union (bond 0.01) of the first 100 and 500 placed particles.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from scarlet.aggregate import Aggregate, Placement, ShapeSpec
from scarlet.shapes import load_shape
from scarlet_exact.backend import ExactBackend
from scarlet_exact.printable import export_aggregate

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "stl"
QUERIES = 200


def _ray(rng: np.random.Generator, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    return reach * direction, -direction, Rotation.random(random_state=rng).as_matrix()


def contact_scaling(
    subdivisions: int | None, sizes: tuple[int, ...]
) -> tuple[Aggregate, dict, list[float]]:
    """Grow one aggregate; time a batch of queries when it holds each of ``sizes``."""
    backend = ExactBackend()
    core_shape = load_shape(ShapeSpec.of("sphere"))
    params = {} if subdivisions is None else {"subdivisions": subdivisions}
    particle_shape = load_shape(ShapeSpec.of("fine_ash", params))
    core, particle = backend.prepare(core_shape), backend.prepare(particle_shape)
    scene = backend.new_scene()
    aggregate = Aggregate(Placement(core_shape.spec, 100.0, np.eye(3), np.zeros(3)))
    scene.add(core, aggregate.core)
    scale = particle_shape.scale_for(10.0)
    radius = scale * particle.radius
    tolerance = 1e-4 * 10.0
    rng = np.random.default_rng(1)
    reach = 50.0 + radius
    placing = time.perf_counter()
    times = []
    for target in sizes:
        while len(aggregate.particles) < target:
            start, direction, rotation = _ray(rng, 1.01 * (reach + radius))
            contact = scene.first_contact(
                particle, scale, rotation, start, direction, 2 * (reach + radius), tolerance
            )
            if contact is None:
                continue
            placement = Placement(
                particle_shape.spec, scale, rotation, start + contact.travel * direction
            )
            scene.add(particle, placement)
            aggregate.particles.append(placement)
            reach = max(reach, float(np.linalg.norm(placement.translation)) + radius)
        per_particle = (time.perf_counter() - placing) / len(aggregate.particles)
        began = time.perf_counter()
        hits = 0
        for _ in range(QUERIES):
            start, direction, rotation = _ray(rng, 1.01 * (reach + radius))
            hits += (
                scene.first_contact(
                    particle,
                    scale * 1.0001,
                    rotation,
                    start,
                    direction,
                    2 * (reach + radius),
                    tolerance,
                )
                is not None
            )
        query = (time.perf_counter() - began) / QUERIES
        print(
            f"  N = {target:5d}: {query * 1e3:6.2f} ms per query ({hits}/{QUERIES} hits), "
            f"{per_particle * 1e3:6.1f} ms per placed particle so far (with geometry build)"
        )
        times.append(query)
    shapes = {core_shape.spec: core_shape, particle_shape.spec: particle_shape}
    return aggregate, shapes, times


def decomposition(path: Path) -> None:
    with tempfile.TemporaryDirectory() as cache:
        backend = ExactBackend(cache_root=cache)
        shape = load_shape(ShapeSpec.of(str(path)))
        began = time.perf_counter()
        body = backend.prepare(shape)
        elapsed = time.perf_counter() - began
        facts = backend.describe(body)
    print(
        f"  {path.name}: {elapsed:6.1f} s, {facts['n_parts']} parts, "
        f"Σ part volume / V = {facts['hull_volume_ratio']:.4f}, "
        f"union of parts / V = {facts['union_volume_ratio']:.4f}"
    )


def union(aggregate: Aggregate, shapes: dict, count: int) -> None:
    part = Aggregate(aggregate.core, aggregate.particles[:count])
    with tempfile.TemporaryDirectory() as out:
        began = time.perf_counter()
        report = export_aggregate(part, shapes, Path(out))
        elapsed = time.perf_counter() - began
    print(
        f"  {count} particles: {elapsed:6.2f} s, {report.n_triangles} triangles, "
        f"{report.n_bonds} necks, printable = {report.printable} {list(report.reasons)}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--subdivisions", type=int, default=None, help="ellipsoid mesh level (default: built-in)"
    )
    parser.add_argument("--scanned", action="store_true", help="also decompose particle.stl")
    args = parser.parse_args()
    sizes = (100, 500, 1000)
    level = args.subdivisions if args.subdivisions is not None else "built-in default"
    print(f"first_contact, fine-ash ellipsoids (subdivisions: {level}):")
    aggregate, shapes, times = contact_scaling(args.subdivisions, sizes)
    print(f"  ratio N = 1000 / N = 100: {times[-1] / times[0]:.2f} (target ≤ 2)")
    print("CoACD decomposition (threshold 0.05, no cache):")
    decomposition(DATA / "L_shaped.stl")
    if args.scanned:
        decomposition(DATA / "particle.stl")
    print("printable union (bond 0.01):")
    for count in (100, 500):
        union(aggregate, shapes, count)


if __name__ == "__main__":
    main()

"""Sphere-backend contact benchmark (not a test): run `python benchmarks/bench_spheres_contact.py`.

Grows one aggregate (a sphere core of size 100 and fine-ash coating particles of size 10,
300 spheres per shape) the way the placement driver does — rays towards the core's
centre from just outside the aggregate's bounding sphere — and measures, in one run:

* analytic vs stepping contact on the same sequence of queries against the aggregate at
  a few hundred bodies (target: analytic ≥ 50× faster), with the stepping search's
  mean number of overlap tests and how well the two agree;
* for context, the cost of one overlap test done as the paper did it (every moving
  sphere against every sphere of the aggregate, no culling), times the mean number of
  tests per stepping query;
* analytic time per query at 100, 500 and 1000 bodies (target: 1000 within 2× of 100).

Sphere packings are cached (``$SCARLET_CACHE_DIR``); the first run packs them.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from figures import Figures

from scarlet.growth.shooting import RayGrowth
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet_spheres.backend import SphereBackend
from scarlet_spheres.body import moving_spheres
from scarlet_spheres.contact import analytic_contact, stepping_contact
from scarlet_spheres.scene import SphereScene

CORE_SIZE = 100.0
PARTICLE_SIZE = 10.0
TOLERANCE = 1e-6


class Grown:
    """An aggregate grown by analytic contact, queried like the driver queries it."""

    def __init__(self, n_spheres: int) -> None:
        backend = SphereBackend({"n_spheres": n_spheres})
        core = backend.prepare(load_shape(ShapeSpec.of("sphere")))
        self.particle = backend.prepare(load_shape(ShapeSpec.of("fine_ash")))
        self.scale = PARTICLE_SIZE / self.particle.shape.feret
        self.growth = RayGrowth(
            backend.new_scene(), core, CORE_SIZE / core.shape.feret, self.particle,
            np.random.default_rng(1), scales=(self.scale, self.scale),
            tolerance=TOLERANCE / PARTICLE_SIZE,
        )  # fmt: skip
        self.scene: SphereScene = self.growth.scene

    def query(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """A driver-like query: rotation, start, direction, max travel."""
        _, rotation, start, ray, reach = self.growth.random_shot()
        return rotation, start, -ray, 2.0 * reach

    def grow_to(self, n_bodies: int) -> None:
        """Place particles until the scene holds ``n_bodies`` bodies."""
        self.growth.grow_to(n_bodies - 1)

    def moving(self, query: tuple) -> tuple:
        rotation, start, direction, max_travel = query
        return moving_spheres(self.particle, self.scale, rotation, start, direction), max_travel


def seconds_per_call(function, items: list) -> float:
    start = time.perf_counter()
    for item in items:
        function(item)
    return (time.perf_counter() - start) / len(items)


def paper_overlap_test(grown: Grown, moving, travel: float) -> bool:
    """The paper's cost model: every moving sphere against every aggregate sphere."""
    spheres = grown.scene.spheres
    centres = moving.centres + travel * moving.direction
    hit = False
    for start in range(0, len(moving.radii), 32):
        block = centres[start : start + 32]
        distance = np.linalg.norm(block[:, None, :] - spheres.centres[None], axis=2)
        reach = moving.radii[start : start + 32, None] + spheres.radii[None]
        hit |= bool((distance < reach).any())
    return hit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spheres", type=int, default=300, help="spheres per shape")
    parser.add_argument("--queries", type=int, default=200, help="queries per measurement")
    parser.add_argument("--compare-at", type=int, default=300, help="bodies for the ratio")
    args = parser.parse_args()

    grown = Grown(args.spheres)
    size = grown.particle.shape.feret * grown.scale
    spheres = grown.scene.spheres
    timings = {}
    for n_bodies in sorted({100, args.compare_at, 500, 1000}):
        grown.grow_to(n_bodies)
        queries = [grown.moving(grown.query()) for _ in range(args.queries)]
        timings[n_bodies] = seconds_per_call(
            lambda q: analytic_contact(spheres, q[0], q[1], TOLERANCE), queries
        )
        print(f"analytic at {n_bodies:5d} bodies: {1e3 * timings[n_bodies]:8.3f} ms/query")
        if n_bodies == args.compare_at:
            comparison = compare(grown, queries, timings[n_bodies], size)
    print(f"ratio 1000 / 100 bodies: {timings[1000] / timings[100]:.2f} (target <= 2)")
    figures = Figures(__file__)
    figures["analytic_ms_per_query"] = {str(n): 1e3 * t for n, t in timings.items()}
    figures["n1000_over_n100"] = timings[1000] / timings[100]
    figures.update(comparison)
    figures.save()


def compare(grown: Grown, queries: list, analytic: float, size: float) -> dict[str, float]:
    """Stepping against analytic contact on the same queries; returns the figures."""
    spheres = grown.scene.spheres
    stepped = []
    stepping = seconds_per_call(
        lambda q: stepped.append(
            stepping_contact(spheres, q[0], q[1], TOLERANCE, size, 0.05, 0.0005)
        ),
        queries,
    )
    exact = [analytic_contact(spheres, q[0], q[1], TOLERANCE) for q in queries]
    pairs = [(e, s) for e, s in zip(exact, stepped, strict=True) if e is not None and s]
    tests = float(np.mean([s.n_tests for _, s in pairs]))
    within = np.mean(
        [-1e-9 <= e.travel - s.contact.travel <= s.resolution + 1e-9 for e, s in pairs]
    )
    lag = np.array([e.travel - s.contact.travel for e, s in pairs]) / size
    print(f"  aggregate of {len(grown.scene)} bodies, {len(spheres.radii)} spheres")
    print(
        f"  stepping contact {1e3 * stepping:8.3f} ms/query "
        f"({tests:.1f} overlap tests per query, δ = 0.05, δ₂ = 0.0005)"
    )
    print(f"  ratio stepping / analytic: {stepping / analytic:.1f}x (target >= 50x)")
    print(
        f"  agreement: {100 * within:.0f}% of {len(pairs)} contacts within the stepping "
        f"resolution; exact - stepped travel = {lag.mean():.4f} ± {lag.std():.4f} sizes"
    )
    sample = [(q[0], 0.5 * q[1]) for q in queries[:10]]
    paper = seconds_per_call(lambda q: paper_overlap_test(grown, q[0], q[1]), sample)
    print(
        f"  paper-style unculled overlap test {1e3 * paper:.1f} ms -> stepping as the paper "
        f"did it ~{1e3 * paper * tests:.0f} ms/query ({paper * tests / analytic:.0f}x analytic)"
    )
    return {
        "stepping_ms_per_query": 1e3 * stepping,
        "stepping_over_analytic": stepping / analytic,
        "overlap_tests_per_stepping_query": tests,
        "agreement_fraction": float(within),
    }


if __name__ == "__main__":
    main()

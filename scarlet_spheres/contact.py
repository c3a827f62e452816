"""First contact of a sphere cluster with the aggregate.

By exact time of impact, or by
the paper's stepping search.

Analytic first contact (:func:`analytic_contact`)
    The exact first impact over all sphere pairs (:meth:`SphereSet.impact
    <scarlet_spheres.sphere_set.SphereSet.impact>`), backed off by round-off so that no
    pair overlaps, with the bodies within the tolerance as partners.

Stepping (the paper's method, for reproduction and as the benchmark baseline)
    Step inward with growing steps n·δ·size (n = 1, 2, ...) until the clusters overlap,
    then outward with fine steps of δ₂·size until they are free again (specification §3).
    Two choices say where the search starts and how it backs out:

    ``start = "bounding_sphere"`` (ours)
        :data:`PAPER_START_OFFSET` sizes before the body's bounding sphere first meets
        the aggregate, so the first overlap found is the first contact (to within a step).
    ``start = "ray_exit"`` (SCARLET-1.0 as coded, ``intersectionLineSphere``)
        One size beyond the point where the body's centre line leaves the outermost
        sphere of the aggregate. That start can already overlap parts of the aggregate
        beside the line; the outward search then ends at a free place a body arriving
        from far away could not reach.
    ``outward = "constant"`` (ours) or ``"growing"`` (as coded)
        Outward steps of δ₂·size, or growing ones, m·δ₂·size at the m-th step, which
        coarsens the result to the last step taken.

    ``overlap = "penetration"`` (ours) or ``"surfaces_cross"`` (as coded)
        Our overlap test compares centre distances with radius sums, so a sphere lying
        entirely inside another counts as overlapping; the original's intersection-circle
        test (``countIntersections2020``) counts a pair only when the two surfaces cross,
        so a particle whose overlapping spheres all lie inside spheres of the aggregate
        (or hold them) counts as free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scarlet.backend.interface import Contact
from scarlet_spheres.clusters import MovingSpheres
from scarlet_spheres.rule_choices import OUTWARD_STEPS, OVERLAP_TESTS, STEPPING_STARTS
from scarlet_spheres.sphere_set import SphereSet

#: The paper starts the stepping search this many particle sizes before the aggregate
#: (``closet.in_const`` in SCARLET-1.0).
PAPER_START_OFFSET = 1.1


@dataclass(frozen=True)
class SteppingResult:
    """Outcome of the paper's stepping search.

    Attributes
    ----------
    contact
        Final position and touching bodies.
    resolution
        Length of the last outward step (δ₂·size, or m·δ₂·size with growing steps): the
        final gap is below it (unless a coarse inward step jumped over a thin part of the
        aggregate, the paper's tunnelling).
    n_tests
        Number of overlap tests made.
    """

    contact: Contact
    resolution: float
    n_tests: int


def analytic_contact(
    scene: SphereSet,
    moving: MovingSpheres,
    max_travel: float,
    tolerance: float,
    min_travel: float = 0.0,
) -> Contact | None:
    """First contact by exact time of impact.

    The returned travel is the impact travel backed off by a few units of round-off, so
    that every sphere gap at the final position is ≥ 0 in floating point; it is then also
    ≤ ``tolerance`` for the touching pair. If the cluster is found to stop before
    ``min_travel``, that earlier impact is returned at once, without partners (the
    caller discards it).

    Raises
    ------
    ValueError
        If ``moving`` already overlaps the set at travel 0 (the caller must start it
        outside the aggregate).
    """
    travel, k, j = scene.impact(moving, max_travel, tolerance, min_travel)
    if not np.isfinite(travel):
        return None
    if travel < min_travel:
        return Contact(travel=travel, partners=())
    magnitude = float(np.abs(moving.centres).max()) + moving.max_radius + travel
    backoff = 64.0 * np.finfo(float).eps * magnitude
    while True:
        final = max(travel - backoff, 0.0)
        gaps = scene.pair_gaps(moving, k, j, final)
        if gaps.min() >= 0.0:
            break
        if final == 0.0:
            raise ValueError("the moving body overlaps the aggregate at its start position")
        backoff *= 4.0
    partners = np.unique(scene.owner[j[gaps <= tolerance]])
    return Contact(travel=final, partners=tuple(int(p) for p in partners))


def ray_exit_travel(scene: SphereSet, point: np.ndarray, direction: np.ndarray) -> float:
    """Travel from ``point`` along ``direction`` to the first sphere surface of the scene.

    The line ``point + t·direction`` (all t) is cut with every sphere; the result is the
    smallest entry parameter, i.e. where the line, seen from the other side, leaves the
    outermost sphere (SCARLET-1.0's ``intersectionLineSphere``). ``inf`` if the line
    misses every sphere. One line of :func:`ray_exit_travels`.
    """
    return float(
        ray_exit_travels(
            scene,
            np.asarray(point, dtype=float).reshape(1, 3),
            np.asarray(direction, dtype=float).reshape(1, 3),
        )[0]
    )


#: Most line × sphere entries :func:`ray_exit_travels` holds at once.
_RAY_BLOCK = 1 << 21


def ray_exit_travels(scene: SphereSet, points: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """:func:`ray_exit_travel` of L lines at once: (L, 3) points and unit directions.

    Every line is computed with the same operations (one stacked matrix product for the
    projections), so a line's travel is the same alone or among others.
    """
    centres, radii = scene.centres, scene.radii
    points = np.ascontiguousarray(points, dtype=float)
    directions = np.ascontiguousarray(directions, dtype=float)
    out = np.full(len(points), np.inf)
    if len(radii) == 0:
        return out
    block = max(1, _RAY_BLOCK // len(radii))
    for first in range(0, len(points), block):
        rows = slice(first, first + block)
        offsets = centres[None] - points[rows, None, :]
        along = np.matmul(offsets, directions[rows, :, None])[..., 0]
        chord = radii**2 - (np.einsum("lij,lij->li", offsets, offsets) - along**2)
        hit = chord >= 0.0
        entry = np.where(hit, along - np.sqrt(np.where(hit, chord, 0.0)), np.inf)
        out[rows] = entry.min(axis=1)
    return out


def stepping_contact(
    scene: SphereSet,
    moving: MovingSpheres,
    max_travel: float,
    tolerance: float,
    size: float,
    step: float,
    fine_step: float,
    start: str = "bounding_sphere",
    outward: str = "constant",
    line_point: np.ndarray | None = None,
    overlap: str = "penetration",
) -> SteppingResult | None:
    """First contact by the paper's stepping search.

    The search of SCARLET-1.0's ``moveObjectInward`` and ``moveObjectOutward``.

    With ``start="bounding_sphere"`` the search starts :data:`PAPER_START_OFFSET` particle
    sizes before the travel at which the body's bounding sphere first meets a sphere of
    the aggregate (a body whose bounding sphere meets nothing misses); with
    ``start="ray_exit"`` one size before the travel at which the body's centre line
    (through ``line_point``) enters the outermost sphere of the aggregate, as the
    original does (falling back to the bounding-sphere start when the line misses every
    sphere). It then moves inward by n·``step``·``size`` at the n-th step until the body
    overlaps, and outward until it is free: by ``fine_step``·``size`` per step
    (``outward="constant"``, the result lies within one such step outside the exact
    contact) or by m·``fine_step``·``size`` at the m-th step (``"growing"``, as coded).
    A coarse inward step can jump over a thin part of the aggregate (the paper's
    tunnelling).

    Parameters
    ----------
    scene, moving
        The aggregate and the incoming body.
    max_travel
        Give up (return ``None``) when an inward step goes beyond this travel.
    tolerance
        Partners are the bodies within ``max(tolerance, resolution)`` at the end.
    size
        Particle size (maximum length) that the steps are relative to.
    step, fine_step
        δ and δ₂ of the paper.
    start, outward
        One of :data:`STEPPING_STARTS` and one of :data:`OUTWARD_STEPS`.
    line_point
        A point of the body's centre line at travel 0 (its centre of mass); needed for
        ``start="ray_exit"``.
    overlap
        One of :data:`OVERLAP_TESTS` (:meth:`SphereSet.overlaps
        <scarlet_spheres.sphere_set.SphereSet.overlaps>`).
    """
    if start not in STEPPING_STARTS or outward not in OUTWARD_STEPS or overlap not in OVERLAP_TESTS:
        raise ValueError(
            f"stepping start {start!r} / outward {outward!r} / overlap {overlap!r}: unknown"
        )
    n_tests = 0

    def overlaps(travel: float) -> bool:
        nonlocal n_tests
        n_tests += 1
        return scene.overlaps(moving, travel, overlap)

    travel = float("inf")
    if start == "ray_exit":
        if line_point is None:
            raise ValueError("start='ray_exit' needs the body's line_point")
        travel = ray_exit_travel(scene, line_point, moving.direction) - size
    if not np.isfinite(travel):
        bound = MovingSpheres(
            moving.bound_centre[None],
            np.array([moving.bound_radius]),
            np.array([0, 1]),
            moving.direction,
        )
        front, _, _ = scene.impact(bound, max_travel, 0.0)
        if not np.isfinite(front):
            return None
        travel = max(front - PAPER_START_OFFSET * size, 0.0)
    count = 1
    while not overlaps(travel):
        travel += count * step * size
        count += 1
        if travel > max_travel:
            return None
    resolution = fine_step * size
    count = 1
    while overlaps(travel):
        travel -= count * resolution if outward == "growing" else resolution
        if start == "bounding_sphere":
            travel = max(travel, 0.0)
        count += 1
    final_step = (count - 1) * resolution if outward == "growing" else resolution
    _, j, _ = scene.close_pairs(moving, travel, max(tolerance, final_step))
    partners = np.unique(scene.owner[j])
    contact = Contact(travel=travel, partners=tuple(int(p) for p in partners))
    return SteppingResult(contact=contact, resolution=final_step, n_tests=n_tests)

"""First contact of a sphere cluster with the aggregate.

By exact time of impact, or by
the paper's stepping search.

Analytic first contact (:func:`analytic_contact`)
    The exact first impact over all sphere pairs (:meth:`SphereSet.impact
    <scarlet_spheres.sphere_set.SphereSet.impact>`), backed off by round-off so that no
    pair overlaps, with the bodies within the tolerance as partners.

Stepping (the paper's method, for reproduction and as the benchmark baseline)
    Step inward with growing steps n·δ·size (n = 1, 2, ...) until the clusters overlap,
    then outward with fine steps of δ₂·size until they are free again (specification §3; the
    MATLAB code grew the outward steps too, m·δ₂·size, which coarsens the result to the
    last step taken). Its overlap test
    compares centre distances with radius sums, so a sphere lying entirely inside
    another counts as overlapping (the paper's intersection-circle test missed that
    case).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scarlet.backend.interface import Contact
from scarlet_spheres.clusters import MovingSpheres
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
        Length of an outward step, δ₂·size: the final gap is below it (unless a coarse
        inward step jumped over a thin part of the aggregate, the paper's tunnelling).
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


def stepping_contact(
    scene: SphereSet,
    moving: MovingSpheres,
    max_travel: float,
    tolerance: float,
    size: float,
    step: float,
    fine_step: float,
) -> SteppingResult | None:
    """First contact by the paper's stepping search.

    The search of SCARLET-1.0's ``moveObjectInward`` and ``moveObjectOutward``.

    The search starts :data:`PAPER_START_OFFSET` particle sizes before the travel at
    which the body's bounding sphere first meets a sphere of the aggregate (the paper
    used the point where the body's centre line meets the aggregate, which can jump past
    obstacles beside that line; a body whose bounding sphere meets nothing misses). It
    then moves inward by n·``step``·``size`` at the n-th step until the body overlaps, and
    outward by ``fine_step``·``size`` per step until it is free, so the result lies within
    ``fine_step``·``size`` outside the exact contact (unless a coarse inward step jumped
    over a thin part of the aggregate, the paper's tunnelling).

    Parameters
    ----------
    scene, moving
        The aggregate and the incoming body (at travel 0 it must not overlap).
    max_travel
        Give up (return ``None``) when an inward step goes beyond this travel.
    tolerance
        Partners are the bodies within ``max(tolerance, resolution)`` at the end.
    size
        Particle size (maximum length) that the steps are relative to.
    step, fine_step
        δ and δ₂ of the paper.
    """
    n_tests = 0

    def overlaps(travel: float) -> bool:
        nonlocal n_tests
        n_tests += 1
        return scene.overlaps(moving, travel)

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
    while overlaps(travel):
        travel = max(travel - resolution, 0.0)
    _, j, _ = scene.close_pairs(moving, travel, max(tolerance, resolution))
    partners = np.unique(scene.owner[j])
    contact = Contact(travel=travel, partners=tuple(int(p) for p in partners))
    return SteppingResult(contact=contact, resolution=resolution, n_tests=n_tests)

"""The paper's stepping search for all candidates of a cone at once.

:func:`stepping_contacts` runs :func:`scarlet_spheres.contact.stepping_contact` for every
candidate of a :class:`~scarlet.backend.interface.ContactQuery` in lockstep: each round
makes one overlap test per candidate still searching, all of them in a few array
operations, and moves each candidate by its own next step (inward by n·δ·size until it
overlaps, then outward until it is free). A candidate's sequence of travels and tests is
exactly the one-candidate search's, and every test computes the same numbers with the
same element-wise operations (:meth:`SphereSet.close_pairs
<scarlet_spheres.sphere_set.SphereSet.close_pairs>`: bodies' bounding spheres, then
groups', then the sphere pairs), so the contacts are the same bits.

Before the rounds, each candidate keeps only the fixed bodies that come near its line of
motion at some travel (a conservative cut, which changes no test's answer). The caller's
candidate bound is consulted whenever candidates finish: a candidate on its way out whose
travel is already below its bound can only stop lower, so it cannot win and is dropped.
Only the candidates that can still win get their partners named (one at a time: they
are the winner and its ties). The ray-exit start is computed for all of the cone's lines
at once (:func:`~scarlet_spheres.contact.ray_exit_travels`; the N_o orientations of a
ray share its line). The bounding-sphere start (not the preset's) asks
:meth:`SphereSet.impact <scarlet_spheres.sphere_set.SphereSet.impact>` for each
candidate's bounding sphere in turn, as the one-candidate search does, so that its start
is the same bits; so does a ray-exit candidate whose line misses every sphere.

With numba installed, each round's overlap tests run in a compiled kernel
(:mod:`scarlet_spheres.compiled_overlaps`) that stops at a candidate's first overlapping
pair; the numpy path, which evaluates every pair, is the reference and gives the same
answers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scarlet.backend.interface import CandidateBound, ContactQuery, Contacts
from scarlet.runtime.jit import AVAILABLE
from scarlet_spheres.body import SphereBody, moving_spheres
from scarlet_spheres.clusters import MovingSpheres
from scarlet_spheres.contact import PAPER_START_OFFSET, ray_exit_travels
from scarlet_spheres.impacts import (
    crossing_floor,
    dot_rows,
    pair_ranges,
    ranges,
    sphere_gaps,
    transform_points,
)
from scarlet_spheres.rule_choices import OUTWARD_STEPS, OVERLAP_TESTS, STEPPING_STARTS
from scarlet_spheres.sphere_set import SphereSet

# Phases of a candidate's search (the first two are still searching).
_INWARD, _OUTWARD, _DONE, _MISS, _DROPPED = 0, 1, 2, 3, 4

#: Relative slack of the line-of-motion cut of fixed bodies (far above round-off).
_LINE_SLACK = 1e-6


@dataclass(frozen=True)
class SteppingRule:
    """The stepping search's parameters (see :func:`scarlet_spheres.contact.stepping_contact`).

    Attributes
    ----------
    step, fine_step
        δ and δ₂, as fractions of the particle size.
    start, outward, overlap
        One of :data:`~scarlet_spheres.rule_choices.STEPPING_STARTS`, of
        :data:`~scarlet_spheres.rule_choices.OUTWARD_STEPS` and of
        :data:`~scarlet_spheres.rule_choices.OVERLAP_TESTS`.
    """

    step: float
    fine_step: float
    start: str = "bounding_sphere"
    outward: str = "constant"
    overlap: str = "penetration"

    def __post_init__(self) -> None:
        if (
            self.start not in STEPPING_STARTS
            or self.outward not in OUTWARD_STEPS
            or self.overlap not in OVERLAP_TESTS
        ):
            raise ValueError(
                f"stepping start {self.start!r} / outward {self.outward!r} / overlap "
                f"{self.overlap!r}: unknown"
            )


def compiled_kernel() -> Any:
    """The compiled overlap test (:func:`scarlet_spheres.compiled_overlaps.overlaps`), or ``None``.

    ``None`` without numba. Its module, and numba with it, is imported on the first
    batch.
    """
    if not AVAILABLE:
        return None
    from scarlet_spheres.compiled_overlaps import overlaps

    return overlaps


class _Cone:
    """The candidates of one query, placed, with the fixed bodies near each one's line."""

    def __init__(self, spheres: SphereSet, query: ContactQuery) -> None:
        body: SphereBody = query.body
        m, scale = len(query), query.scale
        self.spheres, self.tree, self.body, self.query = spheres, spheres.hierarchy(), body, query
        self.rotations = np.asarray(query.rotations, dtype=float).reshape(m, 3, 3)
        self.starts = np.asarray(query.starts, dtype=float).reshape(m, 3)
        given = np.asarray(query.directions, dtype=float).reshape(m, 3)
        self.given = given
        self.unit = given / np.sqrt(dot_rows(given, given))[:, None]
        bounds = body.bounds
        self.centres = transform_points(body.centres, scale, self.rotations, self.starts)
        self.radii = scale * body.radii
        self.group_centre = transform_points(
            bounds.group_centre, scale, self.rotations, self.starts
        )
        self.group_radius = scale * bounds.group_radius
        self.bound_centre = transform_points(
            bounds.centre[None], scale, self.rotations, self.starts
        )[:, 0]
        self.bound_radius = scale * bounds.radius
        self.group_start = body.group_starts[:-1]
        self.group_count = np.diff(body.group_starts)
        self.near_candidate, self.near_body = self._near_line()
        self.near_start = np.searchsorted(self.near_candidate, np.arange(m + 1))
        self.kernel = compiled_kernel()

    def _near_line(self) -> tuple[np.ndarray, np.ndarray]:
        """(candidate, fixed body) pairs whose bounding spheres can meet on the line."""
        nb = len(self.spheres)
        offset = self.tree.body_centre[None, :nb] - self.bound_centre[:, None]
        along = dot_rows(offset, self.unit[:, None])
        square = dot_rows(offset, offset)
        reach = self.bound_radius + self.tree.body_radius[None, :nb]
        reach = reach + _LINE_SLACK * (np.sqrt(square) + reach)
        candidate, body = np.nonzero(square - along * along < reach * reach)
        return candidate, body

    def moving(self, i: int) -> MovingSpheres:
        """Candidate ``i`` as the one-candidate search sees it."""
        q = self.query
        return moving_spheres(self.body, q.scale, self.rotations[i], self.starts[i], self.given[i])

    def overlapping(self, live: np.ndarray, travel: np.ndarray, test: str) -> np.ndarray:
        """Whether each candidate of ``live`` overlaps the aggregate at its ``travel``.

        The test of :meth:`SphereSet.overlaps
        <scarlet_spheres.sphere_set.SphereSet.overlaps>` (``test``: every gap < 0 at the
        sphere level, or only surfaces that cross, after culling by bodies and groups),
        for all of ``live`` at once; ``travel`` holds every candidate's travel.
        """
        tree, spheres = self.tree, self.spheres
        crossing = test == "surfaces_cross"
        if self.kernel is not None:
            out = np.zeros(len(live), dtype=bool)
            self.kernel(
                live, travel, crossing, self.unit, self.bound_centre, self.bound_radius,
                self.group_centre, self.group_radius, self.group_start, self.group_count,
                self.centres, self.radii, self.near_start, self.near_body, tree.body_centre,
                tree.body_radius, tree.body_groups, tree.group_centre, tree.group_radius,
                tree.group_start, tree.group_count, spheres.centres, spheres.radii, out,
            )  # fmt: skip
            return out
        wanted = np.zeros(len(travel), dtype=bool)
        wanted[live] = True
        keep = wanted[self.near_candidate]
        candidate, body = self.near_candidate[keep], self.near_body[keep]
        shift = travel[candidate, None] * self.unit[candidate]
        body_gap = (
            np.linalg.norm(tree.body_centre[body] - (self.bound_centre[candidate] + shift), axis=1)
            - self.bound_radius
            - tree.body_radius[body]
        )
        close = body_gap < 0.0
        candidate, body = candidate[close], body[close]
        span = tree.body_groups[body]
        group = ranges(span[:, 0], span[:, 1])
        candidate = np.repeat(candidate, span[:, 1])
        shift = travel[candidate, None] * self.unit[candidate]
        offset = (self.group_centre[candidate] + shift[:, None, :]) - tree.group_centre[group][
            :, None, :
        ]
        group_gap = (
            np.linalg.norm(offset, axis=2)
            - self.group_radius[None, :]
            - tree.group_radius[group][:, None]
        )
        row, moving_group = np.nonzero(group_gap < 0.0)
        candidate, group = candidate[row], group[row]
        k, j, which = pair_ranges(
            self.group_start[moving_group],
            self.group_count[moving_group],
            tree.group_start[group],
            tree.group_count[group],
        )
        candidate = candidate[which]
        position = self.centres[candidate, k] + travel[candidate, None] * self.unit[candidate]
        gaps = sphere_gaps(position - spheres.centres[j], self.radii[k] + spheres.radii[j])
        counted = gaps < 0.0
        if crossing:
            counted &= gaps >= crossing_floor(self.radii[k], spheres.radii[j])
        hit = np.zeros(len(travel), dtype=bool)
        hit[candidate[counted]] = True
        return hit[live]

    def start_travels(self, rule: SteppingRule, size: float) -> np.ndarray:
        """Each candidate's first travel (``inf`` for one that meets nothing)."""
        travel = np.full(len(self.starts), np.inf)
        if rule.start == "ray_exit":
            # The exit depends on the line only: the N_o orientations of a ray share it.
            # Through each candidate's reference point, as the one-candidate search's line.
            points = transform_points(
                self.body.reference[None], self.query.scale, self.rotations, self.starts
            )[:, 0]
            lines, inverse = np.unique(np.hstack((points, self.unit)), axis=0, return_inverse=True)
            exits = ray_exit_travels(self.spheres, lines[:, :3], lines[:, 3:])
            travel = exits[inverse.reshape(-1)] - size
        for i in np.flatnonzero(~np.isfinite(travel)):
            front = self._bounding_front(i)
            if np.isfinite(front):
                travel[i] = max(front - PAPER_START_OFFSET * size, 0.0)
        return travel

    def _bounding_front(self, i: int) -> float:
        """Travel at which candidate ``i``'s bounding sphere first meets a sphere."""
        moving = self.moving(i)
        bound = MovingSpheres(
            moving.bound_centre[None],
            np.array([moving.bound_radius]),
            np.array([0, 1]),
            moving.direction,
        )
        return float(self.spheres.impact(bound, self.query.max_travel, 0.0)[0])


def stepping_contacts(
    spheres: SphereSet,
    query: ContactQuery,
    rule: SteppingRule,
    size: float,
    bound: CandidateBound | None = None,
) -> Contacts:
    """First contacts of every candidate of ``query`` by the stepping search.

    The same contacts, bit for bit, as :func:`scarlet_spheres.contact.stepping_contact`
    gives for each candidate alone (see the module notes).

    Parameters
    ----------
    spheres
        The aggregate.
    query
        The moving sphere composite (a :class:`~scarlet_spheres.body.SphereBody`), its
        scale and every candidate's rotation, start and direction; the travel limit and
        the tolerance.
    rule
        δ, δ₂, the start rule, the outward steps and the overlap test.
    size
        Particle size (maximum length) that the steps are relative to.
    bound
        The caller's candidate bound (:data:`scarlet.backend.interface.CandidateBound`)
        or ``None``.

    Returns
    -------
    Contacts
        Per candidate: the travel (``inf`` for a miss; below its bound for one that
        cannot win) and the partners (``None`` for a miss or a candidate that cannot win).
    """
    m = len(query)
    if len(spheres) == 0:
        return Contacts(np.full(m, np.inf), (None,) * m)
    cone = _Cone(spheres, query)
    travel = cone.start_travels(rule, size)
    phase = np.where(np.isfinite(travel), _INWARD, _MISS)
    count = np.ones(m, dtype=np.int64)
    resolution = rule.fine_step * size
    growing = rule.outward == "growing"
    limits = np.zeros(m)
    while True:
        live = np.flatnonzero(phase <= _OUTWARD)
        if not len(live):
            break
        over = cone.overlapping(live, travel, rule.overlap)
        inward = phase[live] == _INWARD
        ahead = live[inward & ~over]
        travel[ahead] = travel[ahead] + count[ahead] * rule.step * size
        count[ahead] += 1
        phase[ahead[travel[ahead] > query.max_travel]] = _MISS
        turned = live[inward & over]
        phase[turned] = _OUTWARD
        count[turned] = 1
        back = np.sort(np.concatenate((turned, live[~inward & over])))
        travel[back] = travel[back] - (count[back] * resolution if growing else resolution)
        if rule.start == "bounding_sphere":
            travel[back] = np.maximum(travel[back], 0.0)
        count[back] += 1
        freed = live[~inward & ~over]
        phase[freed] = _DONE
        if bound is not None and len(freed):
            limits = _limits(bound, travel, phase)
            phase[back[travel[back] < limits[back]]] = _DROPPED
    dropped = phase == _DROPPED
    done = phase == _DONE
    if bound is not None:
        limits = _limits(bound, travel, phase)
        dropped |= done & (travel < limits)
    travel[phase == _MISS] = np.inf
    partners: list[tuple[int, ...] | None] = [None] * m
    final_step = (count - 1) * resolution if growing else np.full(m, resolution)
    for i in np.flatnonzero(done & ~dropped):
        moving = cone.moving(i)
        _, j, _ = spheres.close_pairs(moving, travel[i], max(query.tolerance, final_step[i]))
        partners[i] = tuple(int(p) for p in np.unique(spheres.owner[j]))
    return Contacts(travel, tuple(partners))


def _limits(bound: CandidateBound, travel: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """The caller's bound given the finished candidates' travels (misses ``inf``)."""
    exact = np.where(phase == _DONE, travel, np.where(phase == _MISS, np.inf, np.nan))
    return np.broadcast_to(np.asarray(bound(exact), dtype=float), travel.shape)

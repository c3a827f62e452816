"""Exact first contact of a whole batch of candidates (all candidates of one cone) at once.

Every candidate is the same sphere composite at its own rotation, start and direction.
Two searches give the same travels, bit for bit, as the one-candidate search
(:func:`scarlet_spheres.contact.analytic_contact`), since every sphere-pair impact is
computed with the same element-wise operations:

Pure numpy (the reference; always available)
    The search of :meth:`scarlet_spheres.sphere_set.SphereSet.impact` — bounding spheres of
    bodies, then of groups, then the spheres themselves, each level a lower bound on the
    time of impact of everything inside it — made breadth-first over the batch:

    1. the moving body's bounding sphere against every fixed body's (one dense pass:
       the swept capsule of each candidate culls the bodies its path never comes near);
    2. rounds with a travel threshold θ per candidate: every pending item (candidate ×
       fixed body, candidate × fixed group, candidate × moving group × fixed group)
       whose lower bound is at most θ is expanded to the next level, and the sphere
       pairs of the group pairs so reached are solved in closed form
       (:func:`scarlet_spheres.impacts.impact_times`) — until a candidate has a hit,
       only its closest group pairs;
    3. a candidate is done once its best impact U is no later than the lowest bound
       still pending; otherwise θ becomes U, or widens if nothing has hit yet.

    Each round is a handful of array operations over every candidate at once; the
    number of rounds is small, and no Python loop runs over candidates, spheres or
    pairs. The caller's candidate bound is consulted after every round: a candidate
    whose best impact so far lies before its bound cannot win and is dropped unrefined.
    The contacts are backed off by round-off and given their partners in one pass.

Compiled (:mod:`scarlet_spheres.compiled`, when numba is installed)
    A compiled best-first search finds every candidate's impact, a block of candidates
    at a time: the candidate bound, updated between blocks, stops a candidate as soon as
    it is known not to win. The bound then drops every candidate that cannot win, and
    the few left are refined (backed off, partners named) by the one-candidate search.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from scarlet.backend.interface import CandidateBound, ContactQuery, Contacts
from scarlet.runtime.jit import AVAILABLE
from scarlet_spheres.body import SphereBody, moving_spheres
from scarlet_spheres.contact import analytic_contact
from scarlet_spheres.impacts import (
    dot_rows,
    impact_times,
    pair_ranges,
    ranges,
    sphere_gaps,
    transform_points,
)
from scarlet_spheres.sphere_set import SphereSet

#: The first travel threshold of a candidate: its lower bound plus this fraction of the
#: moving body's bounding diameter.
FIRST_WINDOW = 0.25

#: Candidates per call of the compiled kernel: the caller's bound is updated between
#: calls.
KERNEL_BLOCK = 32

#: Until a candidate has a hit, a round solves only its group pairs whose bound is within
#: this fraction of the moving body's bounding diameter of its lowest pending one.
SLAB = 0.05


class _Pending:
    """Items waiting to be expanded: a candidate, item indices and a lower bound each."""

    def __init__(self, arity: int) -> None:
        self.candidate = np.empty(0, dtype=np.int64)
        self.items: tuple[np.ndarray, ...] = (self.candidate,) * arity
        self.bound = np.empty(0)

    def push(self, candidate: np.ndarray, items: tuple[np.ndarray, ...], bound: np.ndarray,
             max_travel: float) -> None:  # fmt: skip
        keep = bound <= max_travel
        self.candidate = np.concatenate((self.candidate, candidate[keep]))
        self.items = tuple(
            np.concatenate((old, new[keep])) for old, new in zip(self.items, items, strict=True)
        )
        self.bound = np.concatenate((self.bound, bound[keep]))

    def pop(self, threshold: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, ...]:
        """Remove and return the items of active candidates with bound ≤ their threshold.

        The items of finished candidates are dropped.
        """
        live = active[self.candidate]
        take = live & (self.bound <= threshold[self.candidate])
        out = (self.candidate[take], *(a[take] for a in self.items))
        rest = live & ~take
        self.candidate = self.candidate[rest]
        self.items = tuple(a[rest] for a in self.items)
        self.bound = self.bound[rest]
        return out

    def lowest(self, n: int) -> np.ndarray:
        """Per candidate, the lowest bound pending (``inf`` if none)."""
        out = np.full(n, np.inf)
        np.minimum.at(out, self.candidate, self.bound)
        return out


def compiled_kernel() -> Any:
    """The compiled search (:func:`scarlet_spheres.compiled.first_impacts`), or ``None``.

    ``None`` without numba. Its module, and numba with it, is imported on the first
    batch.
    """
    if not AVAILABLE:
        return None
    from scarlet_spheres.compiled import first_impacts

    return first_impacts


def batched_contacts(
    spheres: SphereSet,
    query: ContactQuery,
    bound: CandidateBound | None = None,
    compiled: bool | None = None,
) -> Contacts:
    """First contacts of ``body`` at every candidate placement (see the module notes).

    Parameters
    ----------
    spheres
        The aggregate.
    query
        The moving sphere composite (shape frame, a :class:`SphereBody`), its scale, and
        the rotation, start and direction of motion of each candidate (directions need
        not be unit); the travel limit and the tolerance (as in
        :meth:`scarlet.backend.interface.Scene.first_contact`).
    bound
        The caller's candidate bound (:data:`scarlet.backend.interface.CandidateBound`) or None.
    compiled
        Use the compiled kernel (:mod:`scarlet_spheres.compiled`) for the search:
        ``None`` when numba is installed, ``False`` for the pure-numpy reference.

    Returns
    -------
    Contacts
        Per candidate: the travel (``inf`` for a miss) and partners (``None`` for a miss
        or a candidate dropped by the bound).

    Raises
    ------
    ValueError
        If a candidate overlaps the aggregate at its start.
    """
    m = len(query)
    given = np.asarray(query.directions, dtype=float).reshape(m, 3)
    query = replace(
        query,
        rotations=np.asarray(query.rotations, dtype=float).reshape(m, 3, 3),
        starts=np.asarray(query.starts, dtype=float).reshape(m, 3),
        directions=given / np.sqrt(dot_rows(given, given))[:, None],
    )
    if compiled is None:
        compiled = compiled_kernel() is not None
    if not compiled or len(spheres) == 0:
        search = _Search(spheres, query)
        search.run(bound)
        return search.contacts()
    # The compiled kernel finds every candidate's impact (or that it cannot win); the
    # one-candidate search then refines (backs off and names the partners of) only
    # those that can still win.
    travel, dropped = compiled_impacts(spheres, query, bound)
    if bound is not None:
        exact = np.where(dropped, np.nan, travel)
        dropped |= np.isfinite(travel) & (travel < bound(exact))
    partners: list[tuple[int, ...] | None] = [None] * m
    body, scale = query.body, query.scale
    for i in np.flatnonzero(np.isfinite(travel) & ~dropped):
        moving = moving_spheres(body, scale, query.rotations[i], query.starts[i], given[i])
        contact = analytic_contact(spheres, moving, query.max_travel, query.tolerance)
        if contact is None:  # pragma: no cover - the kernel and the reference disagree
            raise AssertionError("the compiled search found an impact the reference does not")
        travel[i], partners[i] = contact.travel, contact.partners
    return Contacts(travel, tuple(partners))


def compiled_impacts(
    spheres: SphereSet, query: ContactQuery, bound: CandidateBound | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Every candidate's first impact by the compiled kernel, and the ones cut early.

    Every candidate's first impact (``inf`` for a miss) by the compiled kernel
    (arguments as for :func:`batched_contacts`, directions unit), and which candidates
    it stopped early as unable to win.

    The candidates go to the kernel in blocks of :data:`KERNEL_BLOCK`; before each block
    the caller's bound, given the exact travels so far, sets the travel under which a
    candidate of the block is stopped as soon as it has an impact there.
    """
    first_impacts = compiled_kernel()
    if first_impacts is None:
        raise RuntimeError("the compiled kernel needs numba (pip install numba)")
    m = len(query)
    body, scale = query.body, query.scale
    tree, bounds = spheres.hierarchy(), body.bounds
    fixed = (
        scale * body.centres, scale * body.radii, scale * bounds.centre[None],
        scale * bounds.radius, scale * bounds.group_centre, scale * bounds.group_radius,
        body.group_starts[:-1], np.diff(body.group_starts), query.rotations, query.starts,
        query.directions, spheres.centres, spheres.radii, tree.body_centre, tree.body_radius,
        tree.body_groups, tree.group_centre, tree.group_radius, tree.group_start,
        tree.group_count, query.max_travel, query.tolerance,
    )  # fmt: skip
    travel = np.full(m, np.nan)
    cut = np.zeros(m, dtype=bool)
    limits = np.zeros(m)
    for first in range(0, m, KERNEL_BLOCK):
        if bound is not None and first:
            limits = np.array(bound(np.where(cut, np.nan, travel)), dtype=float)
        first_impacts(*fixed, limits, travel, cut, first, min(m, first + KERNEL_BLOCK))
    return travel, cut


class _Search:
    """State of one batched search (see :func:`batched_contacts`)."""

    def __init__(self, spheres: SphereSet, query: ContactQuery) -> None:
        body: SphereBody = query.body
        scale, rotations, starts = query.scale, query.rotations, query.starts
        self.spheres, self.tree = spheres, spheres.hierarchy()
        self.m, self.k = len(starts), len(body.radii)
        self.directions, self.max_travel = query.directions, query.max_travel
        self.tolerance = query.tolerance
        bounds = body.bounds
        self.centres = transform_points(body.centres, scale, rotations, starts).reshape(-1, 3)
        self.radii = scale * body.radii
        self.bound_centre = transform_points(bounds.centre[None], scale, rotations, starts)[:, 0]
        self.bound_radius = scale * bounds.radius
        # Moving group centres relative to the moving bounding centre, (M, G, 3).
        self.group_offset = (
            transform_points(bounds.group_centre, scale, rotations, starts)
            - self.bound_centre[:, None, :]
        )
        self.group_radius = scale * bounds.group_radius
        self.group_start = body.group_starts[:-1]
        self.group_count = np.diff(body.group_starts)
        self.best = np.full(self.m, np.inf)
        self.dropped = np.zeros(self.m, dtype=bool)
        self.found: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    # ------------------------------------------------------------------ rounds
    def run(self, bound: CandidateBound | None) -> None:
        """Search until every candidate is done, then drop those that cannot win.

        Search until every candidate is done; then drop, by the caller's bound, every
        candidate that cannot win, so that only the others are refined.
        """
        m, tree = self.m, self.tree
        bodies, groups, pairs = _Pending(1), _Pending(1), _Pending(2)
        t = impact_times(
            self.bound_centre[:, None, :] - tree.body_centre[None],
            self.bound_radius + tree.body_radius[None, :] + self.tolerance,
            self.directions[:, None, :],
        )
        candidate, body = np.nonzero(t <= self.max_travel)
        bodies.push(candidate, (body,), t[candidate, body], self.max_travel)
        lowest = np.full(m, np.inf)
        np.minimum.at(lowest, bodies.candidate, bodies.bound)
        active = np.isfinite(lowest)
        exact = np.where(active, np.nan, np.inf)
        threshold = lowest + FIRST_WINDOW * 2.0 * self.bound_radius
        slab = SLAB * 2.0 * self.bound_radius
        while active.any():
            self._expand_bodies(*bodies.pop(threshold, active), groups)
            self._expand_groups(*groups.pop(threshold, active), pairs)
            # Until a candidate has a hit, solve only its closest group pairs.
            near = np.full(m, np.inf)
            np.minimum.at(near, pairs.candidate, pairs.bound)
            limit = np.where(np.isfinite(self.best), threshold, np.minimum(threshold, near + slab))
            self._solve_pairs(*pairs.pop(limit, active))
            frontier = np.minimum(np.minimum(bodies.lowest(m), groups.lowest(m)), pairs.lowest(m))
            done = active & (self.best <= frontier)
            exact[done] = np.where(self.best[done] <= self.max_travel, self.best[done], np.inf)
            if bound is not None:
                drop = active & ~done & (self.best < bound(exact))
                self.dropped |= drop
                done |= drop
            active &= ~done
            with np.errstate(invalid="ignore"):  # inf − inf for finished candidates
                widened = lowest + 2.0 * (threshold - lowest)
            threshold = np.where(np.isfinite(self.best), self.best, widened)
        if bound is not None:
            self.dropped |= np.isfinite(exact) & (exact < bound(exact))

    def _expand_bodies(self, candidate: np.ndarray, body: np.ndarray, out: _Pending) -> None:
        tree = self.tree
        span = tree.body_groups.take(body, axis=0)
        group = ranges(span[:, 0], span[:, 1])
        candidate = np.repeat(candidate, span[:, 1])
        t = impact_times(
            self.bound_centre.take(candidate, axis=0) - tree.group_centre.take(group, axis=0),
            self.bound_radius + tree.group_radius.take(group) + self.tolerance,
            self.directions.take(candidate, axis=0),
        )
        out.push(candidate, (group,), t, self.max_travel)

    def _expand_groups(self, candidate: np.ndarray, group: np.ndarray, out: _Pending) -> None:
        """Bounds of every moving group against each fixed group, one dense block."""
        tree = self.tree
        # (n, 1, 3) + (n, G, 3): moving group centre minus fixed group centre.
        offset = (
            self.bound_centre.take(candidate, axis=0) - tree.group_centre.take(group, axis=0)
        )[:, None, :] + self.group_offset.take(candidate, axis=0)
        t = impact_times(
            offset,
            self.group_radius[None, :] + (tree.group_radius.take(group) + self.tolerance)[:, None],
            self.directions.take(candidate, axis=0)[:, None, :],
        )
        row, moving = np.nonzero(t <= self.max_travel)
        out.push(candidate[row], (moving, group[row]), t[row, moving], self.max_travel)

    def _solve_pairs(self, candidate: np.ndarray, moving: np.ndarray, group: np.ndarray) -> None:
        if not len(candidate):
            return
        tree, spheres = self.tree, self.spheres
        k, j, which = pair_ranges(
            self.group_start.take(moving),
            self.group_count.take(moving),
            tree.group_start.take(group),
            tree.group_count.take(group),
        )
        candidate = candidate.take(which)
        flat = candidate * self.k + k
        t = impact_times(
            self.centres.take(flat, axis=0) - spheres.centres.take(j, axis=0),
            self.radii.take(k) + spheres.radii.take(j),
            self.directions.take(candidate, axis=0),
        )
        np.minimum.at(self.best, candidate, t)
        self.found.append((candidate, flat, j))

    # ----------------------------------------------------------------- answers
    def contacts(self) -> Contacts:
        """Back off every finished hit by round-off and name its partners."""
        m = self.m
        hit = ~self.dropped & (self.best <= self.max_travel)
        travel = np.where(hit | self.dropped, self.best, np.inf)
        partners: list[tuple[int, ...] | None] = [None] * m
        if not hit.any():
            return Contacts(travel, tuple(partners))
        candidate, flat, j = (np.concatenate(col) for col in zip(*self.found, strict=True))
        keep = hit[candidate]
        candidate, flat, j = candidate[keep], flat[keep], j[keep]
        magnitude = np.abs(self.centres).reshape(m, -1).max(axis=1) + self.radii.max() + travel
        backoff = 64.0 * np.finfo(float).eps * magnitude
        reach = self.radii[flat % self.k] + self.spheres.radii[j]
        final = travel.copy()
        final[hit] = np.maximum(travel[hit] - backoff[hit], 0.0)
        gaps = self._gaps(candidate, flat, j, reach, final)
        while True:
            lowest = np.full(m, np.inf)
            np.minimum.at(lowest, candidate, gaps)
            bad = hit & (lowest < 0.0)
            if not bad.any():
                break
            if (final[bad] == 0.0).any():
                raise ValueError("the moving body overlaps the aggregate at its start position")
            backoff[bad] *= 4.0
            final[bad] = np.maximum(travel[bad] - backoff[bad], 0.0)
            redo = bad[candidate]
            gaps[redo] = self._gaps(candidate[redo], flat[redo], j[redo], reach[redo], final)
        touching = gaps <= self.tolerance
        owner = self.spheres.owner[j[touching]]
        nb = len(self.spheres)
        keys = np.unique(candidate[touching] * nb + owner)
        which, body = np.divmod(keys, nb)
        cuts = np.searchsorted(which, np.arange(m + 1))
        for i in np.flatnonzero(hit):
            partners[i] = tuple(body[cuts[i] : cuts[i + 1]].tolist())
        travel[hit] = final[hit]
        return Contacts(travel, tuple(partners))

    def _gaps(
        self, candidate: np.ndarray, flat: np.ndarray, j: np.ndarray, reach: np.ndarray,
        final: np.ndarray,
    ) -> np.ndarray:  # fmt: skip
        position = self.centres[flat] + final[candidate, None] * self.directions[candidate]
        return sphere_gaps(position - self.spheres.centres[j], reach)

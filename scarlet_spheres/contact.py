"""Contact between sphere clusters: exact time of impact, the paper's stepping search,
and overlap tests.

The aggregate is a :class:`SphereSet`: every placed sphere (world centre, radius, owning
body) in growing arrays. Each body's spheres are stored in compact spatial groups
(:func:`group_spheres`), and bodies and groups carry bounding spheres, a three-level
hierarchy (body → group → sphere) fixed in the body frame, so it survives rotation. A
body on its way in is a :class:`MovingSpheres`: its spheres at the start position and the
unit direction of motion, grouped the same way.

Analytic first contact
    For a moving sphere (centre c, radius r₁) and a fixed one (p, r₂) the time of impact
    along the unit direction d is the smallest t ≥ 0 with |c + t·d − p| = r₁ + r₂, a
    quadratic. The cluster's first contact is the minimum over all pairs. The time at
    which two bounding spheres meet is a lower bound for everything inside them, so
    bodies and then group pairs are visited in order of that bound and the search stops
    once the bound passes the best impact found: the answer is the exact minimum over
    all pairs, at a cost that does not grow with the aggregate.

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
from typing import TYPE_CHECKING

import numpy as np

from scarlet.backend.interface import Contact

if TYPE_CHECKING:
    from scarlet_spheres.backend import SphereBody

_EMPTY_INT = np.empty(0, dtype=np.int64)
_EMPTY_FLOAT = np.empty(0)

#: The paper starts the stepping search this many particle sizes before the aggregate
#: (``closet.in_const`` in SCARLET-1.0).
PAPER_START_OFFSET = 1.1

#: Number of group pairs whose spheres are solved first; later batches double in size
#: and are culled against the best impact found so far.
_FIRST_GROUP_PAIRS = 16

#: Most bodies whose groups are paired with the moving body's groups at once.
_MAX_BODIES_PER_WINDOW = 16


def impact_times(
    offset: np.ndarray, reach: np.ndarray | float, direction: np.ndarray
) -> np.ndarray:
    """Times of impact of translating spheres, row-wise.

    Parameters
    ----------
    offset
        (n, 3) moving centre minus fixed centre, at t = 0 (or any (..., 3) shape).
    reach
        (n,) or scalar sum of the radii (the distance at which the pair touches);
        broadcast against the rows.
    direction
        Unit vector of motion of the moving spheres, (3,), or one per row, (n, 3)
        (broadcast against the rows).

    Returns
    -------
    numpy.ndarray
        (n,) (the shape of the rows) smallest t ≥ 0 with ``|offset + t·direction| =
        reach``: ``inf`` when the pair never touches (it misses, or moves apart), ``0``
        when it already touches or overlaps at t = 0.

    Notes
    -----
    Every row is computed with the same element-wise operations whatever the shape of
    ``direction``, so one candidate's impacts are the same bits alone or in a batch.
    """
    b = dot_rows(offset, direction)
    c = dot_rows(offset, offset) - np.asarray(reach) ** 2
    disc = b * b - c
    hit = (disc >= 0.0) & (b < 0.0) & (c > 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        # c / (-b + sqrt(disc)) equals -b - sqrt(disc) without the cancellation.
        t = np.where(hit, c / (-b + np.sqrt(disc)), np.inf)
    return np.where(c <= 0.0, 0.0, t)


def dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (..., 3) arrays (broadcast), summed in a fixed order."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def sphere_gaps(offset: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Gaps ``|offset| − reach`` of sphere pairs (negative = penetration)."""
    return np.sqrt(dot_rows(offset, offset)) - reach


def transform_points(
    points: np.ndarray, scale: float, rotation: np.ndarray, shift: np.ndarray
) -> np.ndarray:
    """``scale · rotation · x + shift`` for every point x.

    Parameters
    ----------
    points
        (K, 3) points.
    scale
        Scale factor.
    rotation, shift
        (3, 3) and (3,), or a batch of them, (M, 3, 3) and (M, 3).

    Returns
    -------
    numpy.ndarray
        (K, 3), or (M, K, 3) for a batch; the same bits for a transform alone or in a
        batch (element-wise operations in a fixed order).
    """
    scaled = scale * np.asarray(points, dtype=float)
    rotation = np.asarray(rotation, dtype=float)[..., None, :, :]
    return (
        scaled[:, 0, None] * rotation[..., 0]
        + scaled[:, 1, None] * rotation[..., 1]
        + scaled[:, 2, None] * rotation[..., 2]
        + np.asarray(shift, dtype=float)[..., None, :]
    )


def group_spheres(centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a body's spheres into compact groups for culling.

    Spheres more than twice the median radius (a packing's first, largest spheres) are
    groups of their own, so that they do not loosen the bounds of their small
    neighbours; the others are split by recursive median cuts along the longest extent
    (a kd-tree's leaves) into groups of about √K/2 spheres. Deterministic.

    Parameters
    ----------
    centres, radii
        The spheres, (K, 3) and (K,).

    Returns
    -------
    order, starts
        A permutation of the spheres that makes every group contiguous, and the (G + 1,)
        offsets of the groups in that order.
    """
    centres = np.asarray(centres, dtype=float)
    radii = np.asarray(radii, dtype=float)
    big = radii > 2.0 * np.median(radii)
    groups: list[np.ndarray] = [np.array([i]) for i in np.flatnonzero(big)]
    small = np.flatnonzero(~big)
    leaf = max(4, round(0.5 * float(np.sqrt(len(radii)))))
    pending = [small] if len(small) else []
    while pending:
        members = pending.pop()
        if len(members) <= leaf:
            groups.append(members)
            continue
        points = centres[members]
        axis = int(np.argmax(np.ptp(points, axis=0)))
        ranked = members[np.argsort(points[:, axis], kind="stable")]
        half = len(ranked) // 2
        pending.extend((ranked[half:], ranked[:half]))
    order = np.concatenate(groups)
    starts = np.concatenate(([0], np.cumsum([len(g) for g in groups]))).astype(np.int64)
    return order, starts


def _bounds(
    centres: np.ndarray, radii: np.ndarray, starts: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Bounding spheres of the contiguous groups ``starts`` (centred on their boxes)."""
    heads = starts[:-1]
    low = np.minimum.reduceat(centres - radii[:, None], heads, axis=0)
    high = np.maximum.reduceat(centres + radii[:, None], heads, axis=0)
    middle = 0.5 * (low + high)
    owner = np.repeat(np.arange(len(heads)), np.diff(starts))
    reach = np.linalg.norm(centres - middle[owner], axis=1) + radii
    return middle, np.maximum.reduceat(reach, heads)


def ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + n)`` for every (s, n)."""
    total = int(counts.sum())
    return np.repeat(starts - (np.cumsum(counts) - counts), counts) + np.arange(total)


def pair_ranges(
    start_a: np.ndarray, count_a: np.ndarray, start_b: np.ndarray, count_b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All index pairs (i, j) with i in range a and j in range b, for every range pair.

    Returns
    -------
    i, j, which
        The pairs and the range pair each comes from.
    """
    sizes = count_a * count_b
    local = ranges(np.zeros_like(sizes), sizes)
    which = np.repeat(np.arange(len(sizes)), sizes)
    width = count_b[which]
    return start_a[which] + local // width, start_b[which] + local % width, which


class MovingSpheres:
    """A grouped sphere cluster at its start position, translating along a unit direction.

    Parameters
    ----------
    centres, radii
        World centres (K, 3) and radii (K,) at travel 0.
    group_starts
        (G + 1,) offsets of the contiguous groups (see :func:`group_spheres`).
    direction
        Unit vector of motion.
    """

    def __init__(
        self,
        centres: np.ndarray,
        radii: np.ndarray,
        group_starts: np.ndarray,
        direction: np.ndarray,
        bounds: ClusterBounds | None = None,
    ) -> None:
        self.centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        self.radii = np.asarray(radii, dtype=float).reshape(-1)
        self.direction = np.asarray(direction, dtype=float).reshape(3)
        starts = np.asarray(group_starts, dtype=np.int64)
        self.group_start = starts[:-1]
        self.group_count = np.diff(starts)
        bounds = bounds or ClusterBounds.of(self.centres, self.radii, starts)
        self.group_centre, self.group_radius = bounds.group_centre, bounds.group_radius
        self.bound_centre, self.bound_radius = bounds.centre, bounds.radius
        self.max_radius = float(self.radii.max())


def moving_spheres(
    body: SphereBody, scale: float, rotation: np.ndarray, start: np.ndarray, direction: np.ndarray
) -> MovingSpheres:
    """``body``'s spheres scaled, rotated and moved to ``start``, moving along ``direction``."""
    rotation = np.asarray(rotation, dtype=float).reshape(3, 3)
    start = np.asarray(start, dtype=float).reshape(3)
    direction = np.asarray(direction, dtype=float).reshape(3)
    centres = transform_points(body.centres, scale, rotation, start)
    unit = direction / np.sqrt(dot_rows(direction, direction))
    bounds = body.bounds.moved(scale, rotation, start)
    return MovingSpheres(centres, scale * body.radii, body.group_starts, unit, bounds)


@dataclass(frozen=True)
class ClusterBounds:
    """Bounding spheres of a grouped cluster: one per group and one for the whole.

    A similarity transform of the cluster maps them to bounding spheres of the moved
    cluster, so a body's bounds are computed once in its own frame (:meth:`moved`)
    instead of for every candidate placement.
    """

    group_centre: np.ndarray
    group_radius: np.ndarray
    centre: np.ndarray
    radius: float

    @classmethod
    def of(cls, centres: np.ndarray, radii: np.ndarray, group_starts: np.ndarray) -> ClusterBounds:
        """Box-centred bounding spheres of the groups ``group_starts`` and of all."""
        group_centre, group_radius = _bounds(centres, radii, group_starts)
        centre, radius = _bounds(centres, radii, np.array([0, len(radii)]))
        return cls(group_centre, group_radius, centre[0], float(radius[0]))

    def moved(self, scale: float, rotation: np.ndarray, shift: np.ndarray) -> ClusterBounds:
        """The bounds after ``x → scale · rotation · x + shift``."""
        return ClusterBounds(
            transform_points(self.group_centre, scale, rotation, shift),
            scale * self.group_radius,
            transform_points(self.centre[None], scale, rotation, shift)[0],
            scale * self.radius,
        )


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


class _Growing:
    """Rows of a fixed trailing shape, appended with amortised doubling."""

    def __init__(self, shape: tuple[int, ...], dtype: type, capacity: int) -> None:
        self.data = np.empty((capacity, *shape), dtype=dtype)
        self.size = 0

    def extend(self, rows: np.ndarray) -> None:
        need = self.size + len(rows)
        if need > len(self.data):
            grown = np.empty((max(2 * len(self.data), need), *self.data.shape[1:]), self.data.dtype)
            grown[: self.size] = self.data[: self.size]
            self.data = grown
        self.data[self.size : need] = rows
        self.size = need

    def view(self) -> np.ndarray:
        out = self.data[: self.size]
        out.flags.writeable = False
        return out


@dataclass(frozen=True)
class Hierarchy:
    """Bounding spheres of a :class:`SphereSet`'s bodies and groups (read-only views).

    Attributes
    ----------
    body_centre, body_radius
        (B, 3) and (B,) bounding spheres of the bodies.
    body_groups
        (B, 2) first group and number of groups of each body.
    group_centre, group_radius
        (G, 3) and (G,) bounding spheres of the groups.
    group_start, group_count
        (G,) first sphere and number of spheres of each group.
    """

    body_centre: np.ndarray
    body_radius: np.ndarray
    body_groups: np.ndarray
    group_centre: np.ndarray
    group_radius: np.ndarray
    group_start: np.ndarray
    group_count: np.ndarray


class SphereSet:
    """The spheres of a growing aggregate, grouped by body and by spatial group.

    Storage grows by doubling, so adding a body costs amortised O(its spheres).
    """

    def __init__(self) -> None:
        self._centres = _Growing((3,), float, 4096)
        self._radii = _Growing((), float, 4096)
        self._owner = _Growing((), np.int64, 4096)
        self._group_centre = _Growing((3,), float, 256)
        self._group_radius = _Growing((), float, 256)
        self._group_start = _Growing((), np.int64, 256)
        self._group_count = _Growing((), np.int64, 256)
        self._body_centre = _Growing((3,), float, 64)
        self._body_radius = _Growing((), float, 64)
        self._body_groups = _Growing((2,), np.int64, 64)

    def __len__(self) -> int:
        return self._body_radius.size

    @property
    def centres(self) -> np.ndarray:
        """(N, 3) world centres of all spheres (read-only)."""
        return self._centres.view()

    @property
    def radii(self) -> np.ndarray:
        """(N,) radii of all spheres (read-only)."""
        return self._radii.view()

    @property
    def owner(self) -> np.ndarray:
        """(N,) body index of each sphere (read-only)."""
        return self._owner.view()

    def hierarchy(self) -> Hierarchy:
        """Read-only views of the bodies' and groups' bounding spheres and extents."""
        return Hierarchy(
            self._body_centre.view(),
            self._body_radius.view(),
            self._body_groups.view(),
            self._group_centre.view(),
            self._group_radius.view(),
            self._group_start.view(),
            self._group_count.view(),
        )

    def add(self, centres: np.ndarray, radii: np.ndarray, group_starts: np.ndarray) -> int:
        """Append one body's world spheres, grouped by ``group_starts``; return its index."""
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        radii = np.asarray(radii, dtype=float).reshape(-1)
        starts = np.asarray(group_starts, dtype=np.int64)
        if len(radii) == 0 or len(centres) != len(radii) or starts[-1] != len(radii):
            raise ValueError("a body needs spheres, a radius per centre and groups covering them")
        body = len(self)
        first_sphere, first_group = self._radii.size, self._group_radius.size
        group_centre, group_radius = _bounds(centres, radii, starts)
        whole_centre, whole_radius = _bounds(centres, radii, np.array([0, len(radii)]))
        self._centres.extend(centres)
        self._radii.extend(radii)
        self._owner.extend(np.full(len(radii), body))
        self._group_centre.extend(group_centre)
        self._group_radius.extend(group_radius)
        self._group_start.extend(first_sphere + starts[:-1])
        self._group_count.extend(np.diff(starts))
        self._body_centre.extend(whole_centre)
        self._body_radius.extend(whole_radius)
        self._body_groups.extend(np.array([[first_group, len(group_radius)]]))
        return body

    def _groups_of(self, bodies: np.ndarray) -> np.ndarray:
        span = self._body_groups.data[bodies]
        return ranges(span[:, 0], span[:, 1])

    def _sphere_pairs(
        self, moving: MovingSpheres, moving_groups: np.ndarray, groups: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        k, j, _ = pair_ranges(
            moving.group_start[moving_groups],
            moving.group_count[moving_groups],
            self._group_start.data[groups],
            self._group_count.data[groups],
        )
        return k, j

    def impact(
        self, moving: MovingSpheres, max_travel: float, margin: float, stop_below: float = 0.0
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """Exact first time of impact of ``moving`` with the set.

        Parameters
        ----------
        moving
            The translating cluster.
        max_travel
            Ignore impacts beyond this travel.
        margin
            Also collect every sphere pair that comes within this gap no later than the
            impact (the candidates for contact partners).
        stop_below
            Stop as soon as an impact before this travel is found: the travel returned
            is then that impact (the first impact is no later), not the exact minimum.

        Returns
        -------
        travel, moving_index, fixed_index
            The impact travel (``inf`` if none within ``max_travel``) and the collected
            sphere pairs (indices into ``moving`` and into this set).
        """
        nb = len(self)
        if nb == 0:
            return np.inf, _EMPTY_INT, _EMPTY_INT
        d = moving.direction
        t_body = impact_times(
            moving.bound_centre - self._body_centre.data[:nb],
            moving.bound_radius + self._body_radius.data[:nb] + margin,
            d,
        )
        order = np.flatnonzero(np.isfinite(t_body) & (t_body <= max_travel))
        order = order[np.argsort(t_body[order], kind="stable")]
        t_sorted = t_body[order]
        window = 2.0 * moving.bound_radius
        best = np.inf
        found_k: list[np.ndarray] = [_EMPTY_INT]
        found_j: list[np.ndarray] = [_EMPTY_INT]
        pos = 0
        # Bodies in order of their lower bound, a window at a time, while they can still
        # beat the best impact found.
        while pos < len(order) and t_sorted[pos] <= best and not best < stop_below:
            reach_until = min(best, t_sorted[pos] + window)
            end = int(np.searchsorted(t_sorted, reach_until, side="right"))
            end = min(max(end, pos + 1), pos + _MAX_BODIES_PER_WINDOW)
            best = self._impact_in(
                moving, order[pos:end], best, margin, found_k, found_j, stop_below
            )
            pos = end
        if best > max_travel:
            best = np.inf
        return best, np.concatenate(found_k), np.concatenate(found_j)

    def _impact_in(
        self,
        moving: MovingSpheres,
        bodies: np.ndarray,
        best: float,
        margin: float,
        found_k: list[np.ndarray],
        found_j: list[np.ndarray],
        stop_below: float = 0.0,
    ) -> float:
        """Lower the best impact with the spheres of ``bodies``; collect the pairs solved.

        Returns early once the best impact is below ``stop_below``."""
        d = moving.direction
        groups = self._groups_of(bodies)
        # Fixed groups that the whole moving cluster cannot reach before ``best`` hold no
        # sphere that any moving sphere can.
        t_reach = impact_times(
            moving.bound_centre - self._group_centre.data[groups],
            moving.bound_radius + self._group_radius.data[groups] + margin,
            d,
        )
        groups = groups[np.isfinite(t_reach) & (t_reach <= best)]
        if len(groups) == 0:
            return best
        offset = moving.group_centre[:, None, :] - self._group_centre.data[groups][None, :, :]
        reach = moving.group_radius[:, None] + self._group_radius.data[groups][None, :] + margin
        t_group = impact_times(offset.reshape(-1, 3), reach.ravel(), d)
        live = np.flatnonzero(np.isfinite(t_group) & (t_group <= best))
        live = live[np.argsort(t_group[live], kind="stable")]
        # Group pairs in order of their lower bound, in geometrically growing batches,
        # each culled against the best impact found so far.
        pos, size = 0, _FIRST_GROUP_PAIRS
        while pos < len(live):
            batch = live[pos : pos + size]
            pos += size
            size *= 2
            batch = batch[t_group[batch] <= best]
            if len(batch) == 0:
                break
            k, j = self._sphere_pairs(moving, batch // len(groups), groups[batch % len(groups)])
            t = impact_times(
                moving.centres[k] - self._centres.data[j],
                moving.radii[k] + self._radii.data[j],
                d,
            )
            found_k.append(k)
            found_j.append(j)
            best = min(best, float(t.min(initial=np.inf)))
            if best < stop_below:
                break
        return best

    def close_pairs(
        self, moving: MovingSpheres, travel: float, within: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sphere pairs whose gap is below ``within`` with ``moving`` moved by ``travel``.

        Returns
        -------
        moving_index, fixed_index, gap
            Pairs (indices into ``moving`` and into this set) and their gaps
            ``|c − p| − (r₁ + r₂)`` (negative = penetration). A sphere inside another
            has a negative gap, so it is always reported.
        """
        nb = len(self)
        if nb == 0:
            return _EMPTY_INT, _EMPTY_INT, _EMPTY_FLOAT
        shift = travel * moving.direction
        body_gap = (
            np.linalg.norm(self._body_centre.data[:nb] - (moving.bound_centre + shift), axis=1)
            - moving.bound_radius
            - self._body_radius.data[:nb]
        )
        bodies = np.flatnonzero(body_gap < within)
        if len(bodies) == 0:
            return _EMPTY_INT, _EMPTY_INT, _EMPTY_FLOAT
        groups = self._groups_of(bodies)
        offset = (moving.group_centre + shift)[:, None, :] - self._group_centre.data[groups][None]
        group_gap = (
            np.linalg.norm(offset, axis=2)
            - moving.group_radius[:, None]
            - self._group_radius.data[groups][None, :]
        )
        near_moving, near_fixed = np.nonzero(group_gap < within)
        if len(near_moving) == 0:
            return _EMPTY_INT, _EMPTY_INT, _EMPTY_FLOAT
        k, j = self._sphere_pairs(moving, near_moving, groups[near_fixed])
        gap = self.pair_gaps(moving, k, j, travel)
        ok = gap < within
        return k[ok], j[ok], gap[ok]

    def pair_gaps(
        self, moving: MovingSpheres, k: np.ndarray, j: np.ndarray, travel: float
    ) -> np.ndarray:
        """Gaps of the pairs (moving sphere ``k``, set sphere ``j``) after ``travel``."""
        position = moving.centres[k] + travel * moving.direction
        return sphere_gaps(position - self._centres.data[j], moving.radii[k] + self._radii.data[j])

    def overlaps(self, moving: MovingSpheres, travel: float) -> bool:
        """True if ``moving`` moved by ``travel`` penetrates any sphere (gap < 0)."""
        return len(self.close_pairs(moving, travel, 0.0)[0]) > 0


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
    """First contact by the paper's stepping search (SCARLET-1.0 ``moveObjectInward`` /
    ``moveObjectOutward``).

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

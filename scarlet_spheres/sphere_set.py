"""The spheres of a growing aggregate, and the exact first impact of a cluster with them.

The aggregate is a :class:`SphereSet`: every placed sphere (world centre, radius, owning
body) in growing arrays (:class:`~scarlet.backend.rows.GrowingRows`), grouped by body and
by compact spatial group (:func:`~scarlet_spheres.clusters.group_spheres`) and by
section (runs of consecutive groups, :func:`~scarlet_spheres.clusters.section_starts`),
with the bounding spheres of all three.

The time at which two bounding spheres meet is a lower bound for everything inside them,
so :meth:`SphereSet.impact` visits bodies, then section pairs, then group pairs in order
of that bound and stops once the bound passes the best impact found: the answer is the
exact minimum over all sphere pairs, at a cost that does not grow with the aggregate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scarlet.backend.rows import GrowingRows
from scarlet_spheres.clusters import MovingSpheres, bounding_spheres, section_starts
from scarlet_spheres.impacts import crossing_floor, impact_times, pair_ranges, ranges, sphere_gaps

_EMPTY_INT = np.empty(0, dtype=np.int64)
_EMPTY_FLOAT = np.empty(0)

#: Number of group pairs whose spheres are solved first; later batches double in size
#: and are culled against the best impact found so far.
_FIRST_GROUP_PAIRS = 16

#: Most bodies whose groups are paired with the moving body's groups at once.
_MAX_BODIES_PER_WINDOW = 16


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
        self._centres = GrowingRows((3,), float, 4096)
        self._radii = GrowingRows((), float, 4096)
        self._owner = GrowingRows((), np.int64, 4096)
        self._group_centre = GrowingRows((3,), float, 256)
        self._group_radius = GrowingRows((), float, 256)
        self._group_start = GrowingRows((), np.int64, 256)
        self._group_count = GrowingRows((), np.int64, 256)
        self._section_centre = GrowingRows((3,), float, 64)
        self._section_radius = GrowingRows((), float, 64)
        self._section_groups = GrowingRows((2,), np.int64, 64)
        self._body_sections = GrowingRows((2,), np.int64, 64)
        self._body_centre = GrowingRows((3,), float, 64)
        self._body_radius = GrowingRows((), float, 64)
        self._body_groups = GrowingRows((2,), np.int64, 64)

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
        group_centre, group_radius = bounding_spheres(centres, radii, starts)
        whole_centre, whole_radius = bounding_spheres(centres, radii, np.array([0, len(radii)]))
        sections = section_starts(starts)
        section_centre, section_radius = bounding_spheres(centres, radii, starts[sections])
        first_section = self._section_radius.size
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
        self._section_centre.extend(section_centre)
        self._section_radius.extend(section_radius)
        self._section_groups.extend(
            np.column_stack((first_group + sections[:-1], np.diff(sections)))
        )
        self._body_sections.extend(np.array([[first_section, len(section_radius)]]))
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

    def _section_pairs(
        self, moving: MovingSpheres, bodies: np.ndarray, best: float, margin: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(moving group, section of ``bodies``) pairs whose bounds meet before ``best``.

        Only the sections that the whole moving body reaches before ``best`` are paired.

        Returns
        -------
        t, moving_group, section
            Each pair's lower bound, its moving group and its fixed section (moving
            group major, then set order).
        """
        d = moving.direction
        span = self._body_sections.data[bodies]
        sections = ranges(span[:, 0], span[:, 1])
        centre, radius = self._section_centre.data, self._section_radius.data
        t_reach = impact_times(
            moving.bound_centre - centre[sections],
            moving.bound_radius + radius[sections] + margin,
            d,
        )
        sections = sections[np.isfinite(t_reach) & (t_reach <= best)]
        offset = moving.group_centre[:, None, :] - centre[sections][None, :, :]
        reach = moving.group_radius[:, None] + radius[sections][None, :] + margin
        t_section = impact_times(offset.reshape(-1, 3), reach.ravel(), d)
        live = np.flatnonzero(np.isfinite(t_section) & (t_section <= best))
        return t_section[live], live // len(sections), sections[live % len(sections)]

    def _group_pairs(
        self,
        moving: MovingSpheres,
        moving_section: tuple[np.ndarray, np.ndarray],
        best: float,
        margin: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The group pairs of (moving group, fixed section) pairs that meet before ``best``.

        Returns
        -------
        t, moving_group, fixed_group
            Each pair's lower bound on its spheres' impact, its moving group and its
            fixed group, sorted by the bound (stable).
        """
        mine, sections = moving_section
        groups = self._section_groups.data[sections]
        moving_group = np.repeat(mine, groups[:, 1])
        fixed_group = ranges(groups[:, 0], groups[:, 1])
        t_group = impact_times(
            moving.group_centre[moving_group] - self._group_centre.data[fixed_group],
            moving.group_radius[moving_group] + self._group_radius.data[fixed_group] + margin,
            moving.direction,
        )
        live = np.flatnonzero(np.isfinite(t_group) & (t_group <= best))
        live = live[np.argsort(t_group[live], kind="stable")]
        return t_group[live], moving_group[live], fixed_group[live]

    def _solve(
        self,
        moving: MovingSpheres,
        moving_group: np.ndarray,
        fixed_group: np.ndarray,
        best: float,
        found_k: list[np.ndarray],
        found_j: list[np.ndarray],
    ) -> float:
        """``best`` lowered by the sphere pairs of the group pairs given; collect them."""
        k, j = self._sphere_pairs(moving, moving_group, fixed_group)
        t = impact_times(
            moving.centres[k] - self._centres.data[j],
            moving.radii[k] + self._radii.data[j],
            moving.direction,
        )
        found_k.append(k)
        found_j.append(j)
        return min(best, float(t.min(initial=np.inf)))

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

        Returns early once the best impact is below ``stop_below``.
        """
        t_section, mine, sections = self._section_pairs(moving, bodies, best, margin)
        if len(t_section) and not np.isfinite(best):
            # No impact known yet: the spheres of the group pair with the lowest bound
            # give one (most often), and the pairs are culled against it from the start.
            first = np.argmin(t_section)
            t, g, f = self._group_pairs(moving, (mine[[first]], sections[[first]]), best, margin)
            if len(t):
                best = self._solve(moving, g[:1], f[:1], best, found_k, found_j)
            near = t_section <= best
            mine, sections = mine[near], sections[near]
        t_group, moving_group, fixed_group = self._group_pairs(
            moving, (mine, sections), best, margin
        )
        # Group pairs in order of their lower bound, in geometrically growing batches,
        # each culled against the best impact found so far.
        pos, size = 0, _FIRST_GROUP_PAIRS
        while pos < len(t_group) and not best < stop_below:
            batch = np.arange(pos, min(pos + size, len(t_group)))
            pos += size
            size *= 2
            batch = batch[t_group[batch] <= best]
            if len(batch) == 0:
                break
            best = self._solve(
                moving, moving_group[batch], fixed_group[batch], best, found_k, found_j
            )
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

    def overlaps(self, moving: MovingSpheres, travel: float, test: str = "penetration") -> bool:
        """True if ``moving`` moved by ``travel`` overlaps any sphere.

        ``test`` is one of :data:`~scarlet_spheres.rule_choices.OVERLAP_TESTS`:
        ``"penetration"``, any pair with gap < 0 (a sphere inside another included), or
        ``"surfaces_cross"``, only pairs whose surfaces cross, |r₁ − r₂| ≤ d < r₁ + r₂,
        i.e. −2·min(r₁, r₂) ≤ gap < 0 (SCARLET-1.0's ``countIntersections2020``).
        """
        k, j, gap = self.close_pairs(moving, travel, 0.0)
        if test == "surfaces_cross":
            return bool((gap >= crossing_floor(moving.radii[k], self._radii.data[j])).any())
        return len(k) > 0

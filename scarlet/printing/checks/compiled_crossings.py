"""Optional compiled kernel of the crossing and contact checks.

Compiled with numba where it is installed (:mod:`scarlet.runtime.jit`).

:func:`crossing_flags` descends the box tree of :mod:`scarlet.printing.checks.crossings` against
itself depth first (a stack of node pairs) and tests each candidate pair as it is
found, so no list of pairs is ever held (:func:`subset_flags`: the crossing pairs of a
few faces).
Its triangle–triangle tests perform the operations of
:func:`scarlet.printing.checks.crossings.crossing` (faces that cross) and, with ``touch``, of
:func:`scarlet.printing.checks.contacts.pair_contacts` (faces that touch) one pair at a time
(:func:`pairs_cross` and :func:`pairs_touch` expose them for the tests); the numpy
functions stay the reference and are what runs without numba or with
``SCARLET_NO_JIT=1``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scarlet.printing.checks.crossings import ANGLE_TOL, PARALLEL
from scarlet.runtime.jit import AVAILABLE, compiled


def _plane_distances(tri: np.ndarray, a: int, other: np.ndarray, b: int, out: np.ndarray):
    """Unit normal of one triangle and the distances of another's corners to its plane.

    Unit normal of ``tri[a]`` and the signed distances of ``other[b]``'s corners to its
    plane (into ``out``); the normal is NaN for a degenerate triangle.
    """
    ux, uy, uz = (
        tri[a, 1, 0] - tri[a, 0, 0],
        tri[a, 1, 1] - tri[a, 0, 1],
        tri[a, 1, 2] - tri[a, 0, 2],
    )
    vx, vy, vz = (
        tri[a, 2, 0] - tri[a, 0, 0],
        tri[a, 2, 1] - tri[a, 0, 1],
        tri[a, 2, 2] - tri[a, 0, 2],
    )
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    norm = np.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / norm, ny / norm, nz / norm
    for k in range(3):
        out[k] = (
            (other[b, k, 0] - tri[a, 0, 0]) * nx
            + (other[b, k, 1] - tri[a, 0, 1]) * ny
            + (other[b, k, 2] - tri[a, 0, 2]) * nz
        )
    return nx, ny, nz


def _pierces(distance: np.ndarray, tol: float) -> bool:
    above = distance[0] > tol or distance[1] > tol or distance[2] > tol
    below = distance[0] < -tol or distance[1] < -tol or distance[2] < -tol
    return above and below


def _span(tri: np.ndarray, a: int, distance: np.ndarray, ax: float, ay: float, az: float):
    """(low, high) of the line's interval covered by ``tri[a]`` on the other plane."""
    low, high = np.inf, -np.inf
    for k in range(3):
        e = (k + 1) % 3
        if distance[k] == 0.0:
            p = tri[a, k, 0] * ax + tri[a, k, 1] * ay + tri[a, k, 2] * az
            low, high = min(low, p), max(high, p)
        if distance[k] * distance[e] < 0.0:
            t = distance[k] / (distance[k] - distance[e])
            px = tri[a, k, 0] + t * (tri[a, e, 0] - tri[a, k, 0])
            py = tri[a, k, 1] + t * (tri[a, e, 1] - tri[a, k, 1])
            pz = tri[a, k, 2] + t * (tri[a, e, 2] - tri[a, k, 2])
            p = px * ax + py * ay + pz * az
            low, high = min(low, p), max(high, p)
    return low, high


def _pair_crosses(
    first: np.ndarray, a: int, second: np.ndarray, b: int, tol: float, work: np.ndarray
) -> bool:
    """Whether ``first[a]`` and ``second[b]`` cross by more than ``tol``."""
    n1x, n1y, n1z = _plane_distances(first, a, second, b, work[0])
    if not _pierces(work[0], tol):
        return False
    n2x, n2y, n2z = _plane_distances(second, b, first, a, work[1])
    if not _pierces(work[1], tol):
        return False
    ax, ay, az = n1y * n2z - n1z * n2y, n1z * n2x - n1x * n2z, n1x * n2y - n1y * n2x
    length = np.sqrt(ax * ax + ay * ay + az * az)
    if not length > PARALLEL:
        return False
    ax, ay, az = ax / length, ay / length, az / length
    low_1, high_1 = _span(first, a, work[1], ax, ay, az)
    low_2, high_2 = _span(second, b, work[0], ax, ay, az)
    return min(high_1, high_2) - max(low_1, low_2) > tol


def _pairs_cross(first: np.ndarray, second: np.ndarray, tol: float) -> np.ndarray:
    """The compiled crossing test of every pair (for comparison with the reference).

    :func:`_pair_crosses` of every pair (P, 3, 3): the kernel compared with the
    reference :func:`scarlet.printing.checks.crossings.crossing`.
    """
    out = np.zeros(first.shape[0], dtype=np.bool_)
    work = np.empty((2, 3))
    for p in range(first.shape[0]):
        out[p] = _pair_crosses(first, p, second, p, tol, work)
    return out


def _snap(distance: np.ndarray, tol: float) -> None:
    """Distances within ``tol`` of a plane set to 0 (the corner is on it)."""
    for k in range(3):
        if abs(distance[k]) <= tol:
            distance[k] = 0.0


def _one_side(distance: np.ndarray) -> bool:
    above = distance[0] > 0.0 and distance[1] > 0.0 and distance[2] > 0.0
    below = distance[0] < 0.0 and distance[1] < 0.0 and distance[2] < 0.0
    return above or below


def _side(sx: float, sy: float, ex: float, ey: float, px: float, py: float) -> float:
    """Signed distance of (px, py) from the line through (sx, sy) and (ex, ey)."""
    dx, dy = ex - sx, ey - sy
    length = np.sqrt(dx * dx + dy * dy)
    if not length > 0.0:
        length = 1.0
    return (dx * (py - sy) - dy * (px - sx)) / length


def _holds(t: np.ndarray, px: float, py: float, tol: float) -> bool:
    """Whether the 2-D triangle ``t`` (3, 2) holds the point (within ``tol``)."""
    turn = (t[1, 0] - t[0, 0]) * (t[2, 1] - t[0, 1]) - (t[1, 1] - t[0, 1]) * (t[2, 0] - t[0, 0])
    orientation = 1.0 if turn > 0.0 else (-1.0 if turn < 0.0 else 0.0)
    for k in range(3):
        e = (k + 1) % 3
        if _side(t[k, 0], t[k, 1], t[e, 0], t[e, 1], px, py) * orientation < -tol:
            return False
    return True


def _edges_meet(a: np.ndarray, i: int, b: np.ndarray, j: int, tol: float) -> bool:
    """Whether edge i of 2-D triangle ``a`` and edge j of ``b`` meet (within ``tol``)."""
    p0x, p0y, p1x, p1y = a[i, 0], a[i, 1], a[(i + 1) % 3, 0], a[(i + 1) % 3, 1]
    q0x, q0y, q1x, q1y = b[j, 0], b[j, 1], b[(j + 1) % 3, 0], b[(j + 1) % 3, 1]
    s0, s1 = _side(p0x, p0y, p1x, p1y, q0x, q0y), _side(p0x, p0y, p1x, p1y, q1x, q1y)
    if min(s0, s1) > tol or max(s0, s1) < -tol:
        return False
    s0, s1 = _side(q0x, q0y, q1x, q1y, p0x, p0y), _side(q0x, q0y, q1x, q1y, p1x, p1y)
    if min(s0, s1) > tol or max(s0, s1) < -tol:
        return False
    return (
        min(p0x, p1x) <= max(q0x, q1x) + tol
        and min(q0x, q1x) <= max(p0x, p1x) + tol
        and min(p0y, p1y) <= max(q0y, q1y) + tol
        and min(q0y, q1y) <= max(p0y, p1y) + tol
    )


def _arc(t: np.ndarray, corner: int) -> tuple[float, float]:
    """Start angle and size of the 2-D triangle's angle at ``corner``."""
    u, v = (corner + 1) % 3, (corner + 2) % 3
    angle_u = np.arctan2(t[u, 1] - t[corner, 1], t[u, 0] - t[corner, 0])
    angle_v = np.arctan2(t[v, 1] - t[corner, 1], t[v, 0] - t[corner, 0])
    size = (angle_v - angle_u) % (2.0 * np.pi)
    if size <= np.pi:
        return angle_u, size
    return angle_v, 2.0 * np.pi - size


def _coplanar_touch(
    first, a, second, b, faces_a, faces_b, drop: int, tol: float, flat: np.ndarray
) -> bool:
    """The coplanar contact test of two triangles in 2-D.

    The coplanar test of :func:`scarlet.printing.checks.contacts.pair_contacts` (in the plane
    without axis ``drop``; ``flat`` (2, 3, 2) holds the 2-D triangles).
    """
    keep_0, keep_1 = (1, 2) if drop == 0 else ((0, 2) if drop == 1 else (0, 1))
    for k in range(3):
        flat[0, k, 0], flat[0, k, 1] = first[a, k, keep_0], first[a, k, keep_1]
        flat[1, k, 0], flat[1, k, 1] = second[b, k, keep_0], second[b, k, keep_1]
    for k in range(3):
        for m in range(3):
            if faces_a[k] == faces_b[m]:  # a shared corner: do the angles there overlap?
                start_a, size_a = _arc(flat[0], k)
                start_b, size_b = _arc(flat[1], m)
                offset = (start_b - start_a) % (2.0 * np.pi)
                overlap = max(
                    min(size_a - offset, size_b), min(offset + size_b - 2.0 * np.pi, size_a)
                )
                return overlap >= -ANGLE_TOL
    for k in range(3):
        for m in range(3):
            if _edges_meet(flat[0], k, flat[1], m, tol):
                return True
    return _holds(flat[0], flat[1, 0, 0], flat[1, 0, 1], tol) or _holds(
        flat[1], flat[0, 0, 0], flat[0, 0, 1], tol
    )


def _pair_touches(
    first: np.ndarray,
    a: int,
    second: np.ndarray,
    b: int,
    faces_a: np.ndarray,
    faces_b: np.ndarray,
    tol: float,
    work: np.ndarray,
    flat: np.ndarray,
) -> bool:
    """Whether two triangles meet beyond the corners they share.

    Whether ``first[a]`` and ``second[b]`` (corners ``faces_a``, ``faces_b``) meet beyond
    the corners they share: :func:`scarlet.printing.checks.contacts.pair_contacts` of one pair.
    """
    n1x, n1y, n1z = _plane_distances(first, a, second, b, work[0])
    _snap(work[0], tol)
    if _one_side(work[0]):
        return False
    n2x, n2y, n2z = _plane_distances(second, b, first, a, work[1])
    _snap(work[1], tol)
    if _one_side(work[1]):
        return False
    if not (abs(n1x) >= 0.0 and abs(n2x) >= 0.0):  # a degenerate triangle: NaN normal
        return False
    shares = False
    for k in range(3):
        for m in range(3):
            shares = shares or faces_a[k] == faces_b[m]
    ax, ay, az = n1y * n2z - n1z * n2y, n1z * n2x - n1x * n2z, n1x * n2y - n1y * n2x
    length = np.sqrt(ax * ax + ay * ay + az * az)
    if not length > PARALLEL:
        drop, largest = 0, abs(n1x)  # the axis of the normal's largest component
        if abs(n1y) > largest:
            drop, largest = 1, abs(n1y)
        if abs(n1z) > largest:
            drop = 2
        return _coplanar_touch(first, a, second, b, faces_a, faces_b, drop, tol, flat)
    ax, ay, az = ax / length, ay / length, az / length
    low_1, high_1 = _span(first, a, work[1], ax, ay, az)
    low_2, high_2 = _span(second, b, work[0], ax, ay, az)
    return min(high_1, high_2) - max(low_1, low_2) > (tol if shares else -tol)


def _pairs_touch(
    first: np.ndarray, second: np.ndarray, first_ids: np.ndarray, second_ids: np.ndarray, tol
) -> np.ndarray:
    """The compiled contact test of every pair (for comparison with the reference).

    :func:`_pair_touches` of every pair: the kernel compared with the reference
    :func:`scarlet.printing.checks.contacts.pair_contacts`.
    """
    out = np.zeros(first.shape[0], dtype=np.bool_)
    work = np.empty((2, 3))
    flat = np.empty((2, 3, 2))
    for p in range(first.shape[0]):
        out[p] = _pair_touches(first, p, second, p, first_ids[p], second_ids[p], tol, work, flat)
    return out


def _share_edge(faces: np.ndarray, i: int, j: int) -> bool:
    """Whether faces i and j share two vertices (an edge)."""
    shared = 0
    for k in range(3):
        for m in range(3):
            shared += faces[i, k] == faces[j, m]
    return shared >= 2


def _boxes_meet(low_a: np.ndarray, high_a: np.ndarray, low_b: np.ndarray, high_b: np.ndarray):
    meet = True
    for d in range(3):
        meet &= low_a[d] <= high_b[d] and low_b[d] <= high_a[d]
    return meet


def _leaf_pair(mesh, tol, touch, bad, work, other_low, other_high, slots_a, slots_b) -> None:
    """Test the triangles of two leaf-slot ranges against each other and flag them.

    Test the triangles in two ranges of leaf slots (each pair once when the ranges
    are one leaf) and flag those that cross (``touch``: that touch,
    :func:`_pair_touches`); a triangle of the first leaf is paired only if its box
    meets the other leaf's box (``other_low``, ``other_high``).
    """
    tri, faces, order, box_low, box_high, is_query, flat = mesh
    same = slots_a[0] == slots_b[0]
    for si in range(slots_a[0], slots_a[1]):
        if not _boxes_meet(box_low[si], box_high[si], other_low, other_high):
            continue
        i = order[si]
        for sj in range(si + 1 if same else slots_b[0], slots_b[1]):
            j = order[sj]
            if not (is_query[i] or is_query[j]):
                continue
            if not _boxes_meet(box_low[si], box_high[si], box_low[sj], box_high[sj]):
                continue
            if _share_edge(faces, i, j) or not _pair_meets(
                tri, i, j, faces, tol, touch, work, flat
            ):
                continue
            bad[i] = True
            bad[j] = True


def _pair_meets(tri, i, j, faces, tol, touch, work, flat) -> bool:
    """The contact or the crossing test of triangles i and j.

    :func:`_pair_touches` of triangles i and j if ``touch``, else
    :func:`_pair_crosses`.
    """
    if touch:
        return _pair_touches(tri, i, tri, j, faces[i], faces[j], tol, work, flat)
    return _pair_crosses(tri, i, tri, j, tol, work)


def _crossing_flags(
    tri: np.ndarray,
    faces: np.ndarray,
    order: np.ndarray,
    node_low: np.ndarray,
    node_high: np.ndarray,
    n_leaves: int,
    leaf_size: int,
    is_query: np.ndarray,
    active: np.ndarray,
    tol: float,
    touch: bool,
) -> np.ndarray:
    """Mask of the triangles crossing (or touching) another, by a depth-first descent.

    Mask of the triangles crossing another (``touch``: touching another, their boxes
    grown by ``tol``): the tree descended against itself depth first (node pairs
    a ≤ b), each candidate pair tested as it is found.
    """
    m = tri.shape[0]
    grow = tol if touch else 0.0
    box_low = np.empty((m, 3))  # triangle boxes in leaf-slot order
    box_high = np.empty((m, 3))
    for s in range(m):
        t = order[s]
        for d in range(3):
            box_low[s, d] = min(tri[t, 0, d], tri[t, 1, d], tri[t, 2, d]) - grow
            box_high[s, d] = max(tri[t, 0, d], tri[t, 1, d], tri[t, 2, d]) + grow
    bad = np.zeros(m, dtype=np.bool_)
    work = np.empty((2, 3))
    mesh = (tri, faces, order, box_low, box_high, is_query, np.empty((2, 3, 2)))
    stack = np.empty((256, 2), dtype=np.int64)  # ≤ 4 pairs per level of the tree
    top = 0
    if active[1]:
        stack[0, 0], stack[0, 1] = 1, 1
        top = 1
    while top > 0:
        top -= 1
        a, b = stack[top, 0], stack[top, 1]
        if not (active[a] or active[b]):
            continue
        if not _boxes_meet(node_low[a], node_high[a], node_low[b], node_high[b]):
            continue
        if a < n_leaves:  # both on one level: push the child pairs
            for ca in range(2 * a, 2 * a + 2):
                for cb in range(2 * b, 2 * b + 2):
                    if a < b or ca <= cb:
                        stack[top, 0], stack[top, 1] = ca, cb
                        top += 1
            continue
        first_a, first_b = (a - n_leaves) * leaf_size, (b - n_leaves) * leaf_size
        slots_a = (first_a, min(first_a + leaf_size, m))
        slots_b = (first_b, min(first_b + leaf_size, m))
        _leaf_pair(mesh, tol, touch, bad, work, node_low[b], node_high[b], slots_a, slots_b)
    return bad


def _subset_flags(
    tri: np.ndarray,
    faces: np.ndarray,
    subset: np.ndarray,
    node_low: np.ndarray,
    node_high: np.ndarray,
    n_leaves: int,
    leaf_size: int,
    is_query: np.ndarray,
    tol: float,
) -> np.ndarray:
    """Mask of the triangles crossing another, for pairs with a triangle of ``subset``.

    Mask of the triangles crossing another, for the pairs with a triangle of a small
    ``subset``: every triangle descends the tree of the subset's triangles (``subset``
    in leaf order) and is tested against those whose boxes meet its own (each pair of two
    subset triangles once).
    """
    m, k = tri.shape[0], subset.shape[0]
    bad = np.zeros(m, dtype=np.bool_)
    work = np.empty((2, 3))
    low, high = np.empty(3), np.empty(3)
    other_low, other_high = np.empty(3), np.empty(3)
    stack = np.empty(64, dtype=np.int64)
    for j in range(m):
        for d in range(3):
            low[d] = min(tri[j, 0, d], tri[j, 1, d], tri[j, 2, d])
            high[d] = max(tri[j, 0, d], tri[j, 1, d], tri[j, 2, d])
        stack[0] = 1
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if not _boxes_meet(low, high, node_low[node], node_high[node]):
                continue
            if node < n_leaves:
                stack[top], stack[top + 1] = 2 * node, 2 * node + 1
                top += 2
                continue
            first = (node - n_leaves) * leaf_size
            for slot in range(first, min(first + leaf_size, k)):
                i = subset[slot]
                if i == j or (is_query[j] and j < i):
                    continue
                for d in range(3):
                    other_low[d] = min(tri[i, 0, d], tri[i, 1, d], tri[i, 2, d])
                    other_high[d] = max(tri[i, 0, d], tri[i, 1, d], tri[i, 2, d])
                if not _boxes_meet(low, high, other_low, other_high):
                    continue
                if _share_edge(faces, i, j) or not _pair_crosses(tri, i, tri, j, tol, work):
                    continue
                bad[i] = True
                bad[j] = True
    return bad


crossing_flags: Any = None
subset_flags: Any = None
pairs_cross: Any = None
pairs_touch: Any = None
if AVAILABLE:
    # error_model="numpy": a degenerate triangle's normal is NaN (no crossing), as in numpy.
    def _inline(function: Any) -> Any:
        return compiled(function, error_model="numpy", inline="always")

    def _compiled(function: Any) -> Any:
        return compiled(function, error_model="numpy")

    _plane_distances = _inline(_plane_distances)
    _pierces = _inline(_pierces)
    _span = _inline(_span)
    _share_edge = _inline(_share_edge)
    _boxes_meet = _inline(_boxes_meet)
    _snap = _inline(_snap)
    _one_side = _inline(_one_side)
    _side = _inline(_side)
    _holds = _inline(_holds)
    _edges_meet = _inline(_edges_meet)
    _arc = _inline(_arc)
    _coplanar_touch = _compiled(_coplanar_touch)
    _leaf_pair = _inline(_leaf_pair)
    _pair_crosses = _compiled(_pair_crosses)
    _pair_touches = _compiled(_pair_touches)
    _pair_meets = _inline(_pair_meets)
    crossing_flags = _compiled(_crossing_flags)
    subset_flags = _compiled(_subset_flags)
    pairs_cross = _compiled(_pairs_cross)
    pairs_touch = _compiled(_pairs_touch)

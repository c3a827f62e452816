"""Faces of a closed mesh that touch another face: the test of a pair for contact.

The crossing check (:mod:`scarlet.printing.checks.crossings`) flags faces that pass through each
other; faces that only *touch* are within its tolerance and pass. A strict mesh checker
(MeshLab's self-intersection filter) flags those too, and a slicer may read them as
surfaces that meet with no material between: a face whose edge lies on another face, a
corner on another face, coplanar faces that overlap (a face folded back onto another).
This module tells whether two faces meet anywhere but at the corners and edges they
share.

Pairs come from the box tree of :mod:`scarlet.printing.checks.crossings` (boxes grown by the
tolerance), pairs sharing an edge left out. A pair is in contact when:

* **its planes are not parallel**: each triangle reaches the other's plane (a corner
  within the tolerance of a plane counts as on it), and the intervals the two cover on
  the line where the planes meet overlap: by more than the tolerance when they share a
  corner (they always meet there), by at least minus the tolerance when they share none;
* **they lie in one plane** (parallel planes, every corner within the tolerance of the
  other's plane), in that plane: when they share a corner, the angles the two make at it
  overlap (or share a side); when they share none, an edge of one meets an edge of the
  other, or a corner of one lies in the other.

Vectorised over the candidate pairs (numpy); the coplanar tests run on the few pairs
that need them. This is the reference: :func:`scarlet.printing.checks.mesh_checks.touching_faces`
finds the faces, with this test on the candidate pairs of the crossing check's numpy
broad phase (:func:`scarlet.printing.checks.crossings.flagged_faces_numpy`), or with the compiled
kernel of :mod:`scarlet.printing.checks.compiled_crossings`, which performs the same operations
one pair at a time, when numba is installed.
"""

from __future__ import annotations

import numpy as np

from scarlet.printing.checks import crossings


def pair_contacts(
    first: np.ndarray,
    second: np.ndarray,
    first_ids: np.ndarray,
    second_ids: np.ndarray,
    tol: float,
) -> np.ndarray:
    """Which triangle pairs meet beyond the corners they share (module doc).

    Parameters
    ----------
    first, second
        (P, 3, 3) float64 triangles, sharing no edge.
    first_ids, second_ids
        (P, 3) their vertex indices (a corner with the same index in both is shared).
    tol
        Distances up to this count as contact.

    Returns
    -------
    numpy.ndarray
        (P,) bool mask.
    """
    normal_1, distance_2, _ = crossings.plane_side(first, second, tol)
    normal_2, distance_1, _ = crossings.plane_side(second, first, tol)
    distance_1 = np.where(np.abs(distance_1) <= tol, 0.0, distance_1)
    distance_2 = np.where(np.abs(distance_2) <= tol, 0.0, distance_2)
    apart = _one_side(distance_1) | _one_side(distance_2)
    shares = (first_ids[:, :, None] == second_ids[:, None, :]).any(axis=(1, 2))
    axis = np.cross(normal_1, normal_2)
    length = np.linalg.norm(axis, axis=1)
    skew = length > crossings.PARALLEL
    axis = axis / np.where(skew, length, 1.0)[:, None]
    span_1 = crossings.line_interval(first, distance_1, axis)
    span_2 = crossings.line_interval(second, distance_2, axis)
    overlap = np.minimum(span_1[:, 1], span_2[:, 1]) - np.maximum(span_1[:, 0], span_2[:, 0])
    # A degenerate triangle (NaN normal) touches nothing, as it crosses nothing.
    valid = np.isfinite(normal_1).all(axis=1) & np.isfinite(normal_2).all(axis=1)
    contact = valid & ~apart & skew & (overlap > np.where(shares, tol, -tol))
    flat = np.flatnonzero(valid & ~apart & ~skew)
    if len(flat):
        contact[flat] = _coplanar_contacts(
            first[flat], second[flat], first_ids[flat], second_ids[flat], normal_1[flat], tol
        )
    return contact


def _one_side(distance: np.ndarray) -> np.ndarray:
    """Whether every corner is strictly on one side of the plane (snapped distances)."""
    return (distance > 0.0).all(axis=1) | (distance < 0.0).all(axis=1)


def _in_plane(tri: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2-D coordinates of triangles in the plane of their normal.

    2-D coordinates of (P, 3, 3) triangles in the plane of ``normal`` (P, 3): the axis
    along its largest component dropped.
    """
    drop = np.argmax(np.abs(normal), axis=1)
    keep = np.array([[1, 2], [0, 2], [0, 1]])[drop]
    return np.take_along_axis(tri, keep[:, None, :], axis=2)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _coplanar_contacts(
    first: np.ndarray,
    second: np.ndarray,
    first_ids: np.ndarray,
    second_ids: np.ndarray,
    normal: np.ndarray,
    tol: float,
) -> np.ndarray:
    """:func:`pair_contacts` of pairs lying in one plane (module doc)."""
    a, b = _in_plane(first, normal), _in_plane(second, normal)
    match = first_ids[:, :, None] == second_ids[:, None, :]
    shared = match.any(axis=2)
    contact = np.zeros(len(a), dtype=bool)
    one = np.flatnonzero(shared.any(axis=1))
    if len(one):
        corner_a = np.argmax(shared[one], axis=1)
        corner_b = np.argmax(match[one, corner_a], axis=1)
        contact[one] = _angles_overlap(a[one], corner_a, b[one], corner_b)
    none = np.flatnonzero(~shared.any(axis=1))
    if len(none):
        contact[none] = _triangles_meet(a[none], b[none], tol)
    return contact


def _arc(tri: np.ndarray, corner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start angle and (positive) size of each 2-D triangle's angle at ``corner``."""
    rows = np.arange(len(tri))
    apex = tri[rows, corner]
    u = tri[rows, (corner + 1) % 3] - apex
    v = tri[rows, (corner + 2) % 3] - apex
    angle_u, angle_v = np.arctan2(u[:, 1], u[:, 0]), np.arctan2(v[:, 1], v[:, 0])
    size = np.mod(angle_v - angle_u, 2.0 * np.pi)
    start = np.where(size <= np.pi, angle_u, angle_v)  # the arc runs counter-clockwise
    return start, np.minimum(size, 2.0 * np.pi - size)


def _angles_overlap(
    a: np.ndarray, corner_a: np.ndarray, b: np.ndarray, corner_b: np.ndarray
) -> np.ndarray:
    """Whether the angles of two 2-D triangles at their shared corner overlap.

    Overlapping includes sharing a side. Each triangle lies in its angle, so triangles
    whose angles are apart meet only at the corner.
    """
    start_a, size_a = _arc(a, corner_a)
    start_b, size_b = _arc(b, corner_b)
    offset = np.mod(start_b - start_a, 2.0 * np.pi)  # where b's arc starts, within a's frame
    overlap = np.maximum(
        np.minimum(size_a - offset, size_b), np.minimum(offset + size_b - 2.0 * np.pi, size_a)
    )
    return overlap >= -crossings.ANGLE_TOL


def _side(start: np.ndarray, end: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Signed distance of ``point`` from the line through ``start`` and ``end`` (2-D)."""
    edge = end - start
    length = np.linalg.norm(edge, axis=-1)
    return _cross(edge, point - start) / np.where(length > 0.0, length, 1.0)


def _triangles_meet(a: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """Whether 2-D triangles sharing no corner meet (within ``tol``).

    Two edges meet, or
    one triangle holds a corner of the other.
    """
    p0, p1 = a[:, :, None, :], np.roll(a, -1, axis=1)[:, :, None, :]  # (P, 3, 1, 2)
    q0, q1 = b[:, None, :, :], np.roll(b, -1, axis=1)[:, None, :, :]  # (P, 1, 3, 2)
    side_q0, side_q1 = _side(p0, p1, q0), _side(p0, p1, q1)
    side_p0, side_p1 = _side(q0, q1, p0), _side(q0, q1, p1)
    straddle_q = (np.minimum(side_q0, side_q1) <= tol) & (np.maximum(side_q0, side_q1) >= -tol)
    straddle_p = (np.minimum(side_p0, side_p1) <= tol) & (np.maximum(side_p0, side_p1) >= -tol)
    low_p, high_p = np.minimum(p0, p1), np.maximum(p0, p1)
    low_q, high_q = np.minimum(q0, q1), np.maximum(q0, q1)
    boxes = ((low_p <= high_q + tol) & (low_q <= high_p + tol)).all(axis=-1)
    edges = (straddle_q & straddle_p & boxes).any(axis=(1, 2))
    return edges | _holds(a, b[:, 0], tol) | _holds(b, a[:, 0], tol)


def _holds(tri: np.ndarray, point: np.ndarray, tol: float) -> np.ndarray:
    """Whether the 2-D triangles hold the points (within ``tol`` of them counts)."""
    ends = np.roll(tri, -1, axis=1)
    side = _side(tri, ends, point[:, None, :])
    orientation = np.sign(_cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))[:, None]
    return (side * orientation >= -tol).all(axis=1)

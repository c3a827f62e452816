"""Edge flips that remove the "cap" slivers edge collapses cannot.

A cap is a triangle (a, b, c) with an angle near 180° at c and no short edge: c lies
almost on the edge ab. Flipping the longest edge ab with the neighbour (b, a, d) across
it gives the triangles (c, a, d) and (d, b, c), which share the new edge cd. A flip is
proposed only if

* the surface stays a closed 2-manifold: the neighbour exists, c ≠ d and the edge cd
  is not already there;
* the surface moves by at most the tolerance: both pairs of triangles lie in the
  tetrahedron (a, b, c, d). As ab is the longest edge, the foot of c on the line ab is
  inside the segment, so c is within its height h over ab of the triangle abd, and by
  convexity every point of the tetrahedron is within h of abd (new to old surface); the
  new triangles cover the projection of abd but for a strip of width h along ab, so
  the old surface is within 2h of the new one: 2h must not exceed the tolerance;
* nothing folds: both new triangles face the way the neighbour faced (and each other);
* the pair gets better: the smallest angle of the two new triangles exceeds that of the
  two old ones (so repeated rounds end).

The proposals of a round share no vertex (worst triangles first), so they are applied at
once; the caller checks them for crossings (:mod:`scarlet_exact.slivers`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scarlet_exact.mesh_checks import triangle_shape


@dataclass(frozen=True)
class Flips:
    """Independent edge flips: ``faces[face]`` and ``faces[neighbour]`` (sharing the
    flipped edge, keyed ``edge`` = min · n + max of its vertices) become ``new_face``
    and ``new_neighbour``."""

    face: np.ndarray
    neighbour: np.ndarray
    new_face: np.ndarray
    new_neighbour: np.ndarray
    edge: np.ndarray


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Normals of the faces (length twice the area), by the right-hand rule."""
    tri = vertices[faces]
    return np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("pd,pd->p", u, v)


def _find(sorted_keys: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions of ``keys`` in ``sorted_keys``, and whether each is there."""
    position = np.searchsorted(sorted_keys, keys).clip(max=len(sorted_keys) - 1)
    return position, sorted_keys[position] == keys


def disjoint(owner: np.ndarray, vertex: np.ndarray, n_changes: int, n_vertices: int):
    """Mask of the changes that keep all their vertices when each vertex goes to the
    lowest-numbered change using it (``owner[k]`` uses ``vertex[k]``): a set of changes
    sharing no vertex."""
    claim = np.full(n_vertices, n_changes, dtype=np.int64)
    np.minimum.at(claim, vertex, owner)
    lost = np.zeros(n_changes, dtype=bool)
    lost[owner[claim[vertex] != owner]] = True
    return ~lost


def sliver_flips(
    vertices: np.ndarray,
    faces: np.ndarray,
    slivers: np.ndarray,
    tolerance: float,
    refused: np.ndarray,
) -> Flips:
    """Independent flips of the longest edges of the triangles ``slivers`` (see the
    module doc), leaving out the edges keyed in ``refused``."""
    n = np.int64(len(vertices))
    corner = faces[slivers]
    tri = vertices[corner]
    lengths = np.linalg.norm(np.roll(tri, -1, axis=1) - tri, axis=2)  # edge k: k -> k+1
    k = np.argmax(lengths, axis=1)
    row = np.arange(len(slivers))
    a, b, c = corner[row, k], corner[row, (k + 1) % 3], corner[row, (k + 2) % 3]
    directed = (faces * n + np.roll(faces, -1, axis=1)).reshape(-1)
    order = np.argsort(directed)
    known = directed[order]
    position, found = _find(known, b * n + a)
    neighbour = order[position] // 3
    d = faces[neighbour, (order[position] % 3 + 2) % 3]
    edge = np.minimum(a, b) * n + np.maximum(a, b)
    ok = found & (c != d) & ~_find(known, c * n + d)[1] & ~_find(known, d * n + c)[1]
    ok &= ~np.isin(edge, refused)
    ab, ac = vertices[b] - vertices[a], vertices[c] - vertices[a]
    with np.errstate(divide="ignore", invalid="ignore"):
        height = np.linalg.norm(np.cross(ab, ac), axis=1) / np.linalg.norm(ab, axis=1)
    ok &= 2.0 * height <= tolerance
    new_face, new_neighbour = np.column_stack([c, a, d]), np.column_stack([d, b, c])
    reference = face_normals(vertices, faces[neighbour])
    normal_1, normal_2 = face_normals(vertices, new_face), face_normals(vertices, new_neighbour)
    ok &= (_dot(normal_1, reference) > 0) & (_dot(normal_2, reference) > 0)
    ok &= _dot(normal_1, normal_2) > 0
    old = np.minimum(triangle_shape(tri)[0], triangle_shape(vertices[faces[neighbour]])[0])
    new = np.minimum(
        triangle_shape(vertices[new_face])[0], triangle_shape(vertices[new_neighbour])[0]
    )
    ok &= new > old
    chosen = np.flatnonzero(ok)[np.argsort(old[ok], kind="stable")]  # worst first
    quad = np.column_stack([a, b, c, d])[chosen]
    owner = np.repeat(np.arange(len(chosen)), 4)
    chosen = chosen[disjoint(owner, quad.reshape(-1), len(chosen), int(n))]
    return Flips(
        slivers[chosen], neighbour[chosen], new_face[chosen], new_neighbour[chosen], edge[chosen]
    )

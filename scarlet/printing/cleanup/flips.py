"""Edge flips that remove the "cap" slivers edge collapses cannot.

A cap is a triangle (a, b, c) with an angle near 180° at c and no short edge: c lies
almost on the edge ab. Flipping the longest edge ab with the neighbour (b, a, d) across
it gives the triangles (c, a, d) and (d, b, c), which share the new edge cd. A flip is
proposed only if

* the surface stays a closed 2-manifold: the neighbour exists, c ≠ d and the edge cd
  is not already there;
* nothing folds and the surface moves by at most the tolerance: either all four
  triangles face the direction "up" of the old pair's mean normal, so both pairs are
  graphs over the same region of the plane normal to it (bounded by the loop a c b d),
  and the distance between them, at most the spread of a, b, c, d along "up", does not
  exceed the tolerance; or the pair is a hinge (:func:`_hinge`): c lies within the
  tolerance of the edge ab, as a cap's corner does, and both new triangles face the way
  the neighbour does (a cap on a crease);
* the pair gets better: the worse quality of the two new triangles (smallest angle and
  area over their limits, :func:`~scarlet.printing.checks.mesh_checks.triangle_quality`) exceeds
  that of the two old ones (so repeated rounds end).

The proposals of a round share no vertex (worst triangles first), so they are applied at
once; the caller checks them for crossings (:mod:`scarlet.printing.cleanup.slivers`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix

from scarlet.printing.checks.mesh_checks import triangle_quality, vertex_faces


@dataclass(frozen=True)
class Flips:
    """Independent edge flips.

    ``faces[face]`` and ``faces[neighbour]`` (sharing the
    flipped edge, keyed ``edge`` = min · n + max of its vertices) become ``new_face``
    and ``new_neighbour``.
    """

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


def _directed_edges(faces: np.ndarray, n: np.int64) -> tuple[np.ndarray, np.ndarray]:
    """Sorted keys of the directed edges of ``faces`` and their corner slots.

    Sorted keys (start · n + end) of the directed edges of ``faces`` (corner k to
    k + 1 of each face), and the corner slot (3 · face + k) of each sorted key.
    """
    directed = (faces * n + np.roll(faces, -1, axis=1)).reshape(-1)
    order = np.argsort(directed)
    return directed[order], order


def _has_face(
    faces: np.ndarray, known: np.ndarray, order: np.ndarray, triangles: np.ndarray, n: np.int64
) -> np.ndarray:
    """Mask of the ``triangles`` whose three vertices are those of a face.

    Mask of the ``triangles`` (T, 3) whose three vertices are those of a face (in
    either orientation): on a closed oriented surface that face holds the edge of the
    first two corners one way or the other, with the third corner opposite it.
    """
    a, b, c = triangles.T
    result = np.zeros(len(triangles), dtype=bool)
    for start, end in ((a, b), (b, a)):
        position, found = _find(known, start * n + end)
        slot = order[position]
        result |= found & (faces[slot // 3, (slot % 3 + 2) % 3] == c)
    return result


def disjoint(owner: np.ndarray, vertex: np.ndarray, n_changes: int, n_vertices: int):
    """Mask of a set of changes sharing no vertex.

    Mask of the changes that keep all their vertices when each vertex goes to the
    lowest-numbered change using it (``owner[k]`` uses ``vertex[k]``): a set of changes
    sharing no vertex.
    """
    claim = np.full(n_vertices, n_changes, dtype=np.int64)
    np.minimum.at(claim, vertex, owner)
    lost = np.zeros(n_changes, dtype=bool)
    lost[owner[claim[vertex] != owner]] = True
    return ~lost


def _proposals(
    vertices: np.ndarray,
    faces: np.ndarray,
    face: np.ndarray,
    k: np.ndarray,
    tolerance: float,
    refused: np.ndarray,
    editable_from: int,
    limits: tuple[float, float],
):
    """The flips of edge k of each ``faces[face]``, which of them are allowed, and their quality.

    Flips of edge k (corner k to k + 1) of each ``faces[face]`` that keep the surface a
    2-manifold, fold nothing, move it by at most ``tolerance`` (module doc) and change
    no face before row ``editable_from``: the flips, a mask of the allowed ones, and the
    pair's quality before and after (the worse of its two triangles,
    :func:`~scarlet.printing.checks.mesh_checks.triangle_quality` with ``limits`` = (smallest
    angle sine, smallest area)).
    """
    n = np.int64(len(vertices))
    a, b, c = faces[face, k], faces[face, (k + 1) % 3], faces[face, (k + 2) % 3]
    known, order = _directed_edges(faces, n)
    position, found = _find(known, b * n + a)
    neighbour = order[position] // 3
    d = faces[neighbour, (order[position] % 3 + 2) % 3]
    edge = np.minimum(a, b) * n + np.maximum(a, b)
    ok = found & (c != d) & ~_find(known, c * n + d)[1] & ~_find(known, d * n + c)[1]
    ok &= (face >= editable_from) & (neighbour >= editable_from) & ~np.isin(edge, refused)
    new_face, new_neighbour = np.column_stack([c, a, d]), np.column_stack([d, b, c])
    triangles = [faces[face], faces[neighbour], new_face, new_neighbour]
    normals = [face_normals(vertices, t) for t in triangles]
    ok &= _graph(vertices, (a, b, c, d), normals, tolerance) | _hinge(
        vertices, (a, b, c), normals, tolerance
    )
    old, new = (
        np.minimum(triangle_quality(vertices[t1], *limits), triangle_quality(vertices[t2], *limits))
        for t1, t2 in (triangles[:2], triangles[2:])
    )
    flips = Flips(face, neighbour, new_face, new_neighbour, edge)
    return flips, np.column_stack([a, b, c, d]), ok, old, new


def _graph(vertices: np.ndarray, quad, normals, tolerance: float) -> np.ndarray:
    """Flips whose two pairs are graphs over one plane and move the surface little.

    Flips whose four triangles all face the old pair's mean normal "up" (both pairs
    are graphs over one region of the plane normal to it) with a, b, c, d spread by at
    most ``tolerance`` along it (the most the surface moves).
    """
    up = normals[0] + normals[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        up /= np.linalg.norm(up, axis=1, keepdims=True)
    ok = np.ones(len(up), dtype=bool)
    for normal in normals:
        ok &= _dot(normal, up) > 0
    level = np.column_stack([_dot(vertices[v], up) for v in quad])
    return ok & (np.ptp(level, axis=1) <= tolerance)


def _hinge(vertices: np.ndarray, corners, normals, tolerance: float) -> np.ndarray:
    """Flips of a cap.

    The corner c lies within ``tolerance`` of the flipped edge ab, between a
    and b, and both new triangles face the way the neighbour (b, a, d) does. Every
    point of the new pair is then within that distance of the (convex) neighbour, and
    every point of the old pair within it of the new one: the surface moves no more,
    even across a crease, where the two old triangles face different ways.
    """
    a, b, c = (vertices[v] for v in corners)
    edge = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _dot(c - a, edge) / _dot(edge, edge)
    foot = a + t[:, None] * edge
    ok = (t > 0.0) & (t < 1.0) & (np.linalg.norm(c - foot, axis=1) <= tolerance)
    return ok & (_dot(normals[2], normals[1]) > 0) & (_dot(normals[3], normals[1]) > 0)


def _independent_flips(flips: Flips, quad, chosen: np.ndarray, n_vertices: int) -> Flips:
    """The flips ``chosen`` (in order of priority) that share no vertex."""
    owner = np.repeat(np.arange(len(chosen)), 4)
    chosen = chosen[disjoint(owner, quad[chosen].reshape(-1), len(chosen), n_vertices)]
    return Flips(*(getattr(flips, name)[chosen] for name in Flips.__dataclass_fields__))


def merge(first: Flips, second: Flips, n_vertices: int) -> Flips:
    """The flips of ``first`` and those of ``second`` sharing no vertex with them."""
    both = Flips(
        *(
            np.concatenate([getattr(first, k), getattr(second, k)])
            for k in Flips.__dataclass_fields__
        )
    )
    quad = np.column_stack([both.new_face, both.new_neighbour[:, 1:2]])  # c, a, d, b
    return _independent_flips(both, quad, np.arange(len(both.face)), n_vertices)


def sliver_flips(
    vertices: np.ndarray,
    faces: np.ndarray,
    slivers: np.ndarray,
    tolerance: float,
    refused: np.ndarray,
    editable_from: int = 0,
    limits: tuple[float, float] = (np.sin(np.radians(1.0)), 0.0),
) -> Flips:
    """Independent flips of the longest edges of slivers that make the pair better.

    Independent flips of the longest edges of the triangles ``slivers`` that make the
    pair better (see the module doc; ``limits``: the smallest angle sine and area of a
    triangle that is no sliver), leaving out the edges keyed in ``refused`` and the
    faces before row ``editable_from``.
    """
    tri = vertices[faces[slivers]]
    k = np.argmax(np.linalg.norm(np.roll(tri, -1, axis=1) - tri, axis=2), axis=1)
    flips, quad, ok, old, new = _proposals(
        vertices, faces, slivers, k, tolerance, refused, editable_from, limits
    )
    ok &= new > old
    chosen = np.flatnonzero(ok)[np.argsort(old[ok], kind="stable")]  # worst first
    return _independent_flips(flips, quad, chosen, len(vertices))


def unblocking_flips(
    vertices: np.ndarray,
    faces: np.ndarray,
    blocked: np.ndarray,
    tolerance: float,
    refused: np.ndarray,
    editable_from: int = 0,
    limits: tuple[float, float] = (np.sin(np.radians(1.0)), 0.0),
) -> Flips:
    """Independent flips that open blocked collapses.

    For each edge (u, w) of ``blocked``
    whose ends have a third common neighbour x (the triangle u w x not being a face, the
    collapse would pinch the surface), a flip of edge ux or wx, so that x is no longer a
    common neighbour. Flips making a sliver (``limits``: the smallest angle sine and
    area of a triangle that is no sliver), or changing a face before row
    ``editable_from``, are left out.
    """
    n = np.int64(len(vertices))
    start = faces.reshape(-1)
    end = np.roll(faces, -1, axis=1).reshape(-1)
    known, order = _directed_edges(faces, n)
    neighbours = coo_matrix(
        (np.ones(len(start), dtype=np.int8), (start, end)), (len(vertices),) * 2
    ).tocsr()
    common = neighbours[blocked[:, 0]].multiply(neighbours[blocked[:, 1]]).tocoo()
    u, w, x = blocked[common.row, 0], blocked[common.row, 1], common.col
    # x is an opposite corner of edge uw when u w x is a face.
    beside = _has_face(faces, known, order, np.column_stack([u, w, x]), n)
    u, w, x = u[~beside], w[~beside], x[~beside]
    ends = np.concatenate([np.column_stack([u, x]), np.column_stack([w, x])])
    position, found = _find(known, ends[:, 0] * n + ends[:, 1])
    corner = order[position[found]]
    flips, quad, ok, _, new = _proposals(
        vertices, faces, corner // 3, corner % 3, tolerance, refused, editable_from, limits
    )
    ok &= new >= 1.0
    chosen = np.flatnonzero(ok)[np.argsort(-new[ok], kind="stable")]  # best first
    return _independent_flips(flips, quad, chosen, len(vertices))


@dataclass(frozen=True)
class Removals:
    """Independent removals of vertices of valence 3.

    The three faces ``faces[fan]``
    (F, 3) around each are replaced by the one face ``new_face`` (F, 3) on its ring.
    """

    vertex: np.ndarray
    fan: np.ndarray
    new_face: np.ndarray


def valence3_removals(
    vertices: np.ndarray,
    faces: np.ndarray,
    slivers: np.ndarray,
    tolerance: float,
    refused: np.ndarray,
) -> Removals:
    """Independent removals of the valence-3 vertices on or next to slivers.

    Independent removals of the valence-3 vertices on or next to the triangles
    ``slivers`` (a valence-3 vertex beside an edge blocks its collapse: the edge's ends
    would keep three common neighbours), leaving out the vertices in ``refused``.

    A removal is made only if the ring's triangle (p, q, r) is not a face already (the
    surface stays a 2-manifold), none of the three faces turns over against it, and the
    vertex is within ``tolerance`` of its plane: the three faces and the new one bound
    a tetrahedron whose every point lies within that distance of the new face, which the
    fan covers (nothing folds).
    """
    n = len(vertices)
    incidence = vertex_faces(faces, n)
    valence = np.diff(incidence.indptr)  # faces around a vertex = its valence (closed)
    near = np.unique(faces[incidence[faces[slivers].reshape(-1)].tocoo().col])
    vertex = np.setdiff1d(near[valence[near] == 3], refused)
    fan = incidence[vertex].tocoo()
    fan = fan.col[np.argsort(fan.row, kind="stable")].reshape(-1, 3)
    rotate = np.argmax(faces[fan] == vertex[:, None, None], axis=2)  # where the vertex sits
    p = faces[fan, (rotate + 1) % 3]  # each face is (vertex, p, q): the ring p -> q
    q0 = faces[fan[:, 0], (rotate[:, 0] + 2) % 3]
    new_face = np.column_stack([p[:, 0], q0, p[:, 1] + p[:, 2] - q0])  # the third: p1 + p2 - q0
    known, order = _directed_edges(faces, np.int64(n))
    ok = ~_has_face(faces, known, order, new_face, np.int64(n))
    normal = face_normals(vertices, new_face)
    for k in range(3):
        ok &= _dot(face_normals(vertices, faces[fan[:, k]]), normal) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        height = np.abs(_dot(vertices[vertex] - vertices[new_face[:, 0]], normal))
        height /= np.linalg.norm(normal, axis=1)
    ok &= height <= tolerance
    chosen = np.flatnonzero(ok)
    group = np.column_stack([vertex, new_face])[chosen]
    owner = np.repeat(np.arange(len(chosen)), 4)
    chosen = chosen[disjoint(owner, group.reshape(-1), len(chosen), n)]
    return Removals(vertex[chosen], fan[chosen], new_face[chosen])

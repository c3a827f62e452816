"""Removal of the sliver triangles a boolean union leaves where surfaces cut each other.

Where a neck's ball cuts a particle face, the union's new vertices (on the intersection
curve) can fall very close to an old vertex or edge: triangles with a tiny angle or area
that a strict mesh checker re-orients or flags. Each round applies, at once (vectorised),
sets of changes that share no vertex (ring), each moving the surface by less than the
tolerance:

* **edge collapses** of the short edges of slivers (:func:`_collapses`): edge (u, v)
  keeps u and moves v onto it, the two faces on the edge vanish; allowed only if u and v
  have exactly two common neighbours (the link condition: the surface stays a closed
  2-manifold), the edge is no longer than the tolerance, and no face around v turns over;
* **edge flips** (:mod:`scarlet_exact.flips`): the longest edge of a "cap" (an angle
  near 180°, no short edge) when the pair gets better, and edges whose flip opens a
  collapse the link condition blocked;
* **vertex removals**: a vertex of valence 3 next to a sliver, whose three faces become
  one (it blocks collapses of the edges beside it).

After each set the changed faces are tested for crossings with the independent
triangle–triangle test (:func:`scarlet_exact.mesh_checks.self_intersections`), and the
changes that made one are undone (and not tried again). Rounds go on until no change is
left; the slivers that remain are blocked (every change would cross a face, pinch the
surface or move it too far).

On the neck seams of a 101-particle aggregate at 40 mm (f = 0.4 mm) this leaves 18 of
5,952 slivers; on 27Sk21 loose (750 particles) at 50 mm, see the export notes.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix

from scarlet_exact import flips, mesh_checks

#: Rounds of independent collapses (each removes most of the slivers left).
MAX_ROUNDS = 30
#: Times a round is re-checked after undoing the collapses that made a crossing.
_ATTEMPTS = 4


def _adjacency(faces: np.ndarray, n_vertices: int) -> csr_matrix:
    """Vertex–vertex adjacency (1 where an edge joins them)."""
    rows = faces[:, [0, 1, 2, 1, 2, 0]].reshape(-1)
    cols = faces[:, [1, 2, 0, 0, 1, 2]].reshape(-1)
    matrix = coo_matrix((np.ones(len(rows), dtype=np.int32), (rows, cols)), (n_vertices,) * 2)
    matrix = matrix.tocsr()
    matrix.data[:] = 1
    return matrix


def _short_edges(vertices: np.ndarray, faces: np.ndarray, longest: float) -> np.ndarray:
    """Every edge of ``faces`` no longer than ``longest``, both ways round, as (keep, move)
    vertex pairs, shortest first."""
    tri = vertices[faces]
    lengths = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2).reshape(-1)  # k -> k+1
    pairs = np.column_stack([faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)])
    short = lengths <= longest
    pairs, lengths = pairs[short], lengths[short]
    order = np.argsort(lengths, kind="stable")
    both = np.vstack([pairs[order], pairs[order][:, ::-1]])
    rank = np.concatenate([np.arange(len(order))] * 2)
    _, first = np.unique(both, axis=0, return_index=True)
    first = first[np.argsort(rank[first], kind="stable")]
    return both[first]


def _turns_no_face(vertices: np.ndarray, faces: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Mask of the collapses (move pairs[:, 1] onto pairs[:, 0]) after which every face
    left around the moved vertex keeps its orientation (positive normal dot product)."""
    incidence = coo_matrix(
        (
            np.ones(faces.size, dtype=np.int8),
            (faces.reshape(-1), np.repeat(np.arange(len(faces)), 3)),
        ),
        (len(vertices), len(faces)),
    ).tocsr()
    ring = incidence[pairs[:, 1]].tocoo()
    old = faces[ring.col]
    new = np.where(old == pairs[ring.row, 1][:, None], pairs[ring.row, 0][:, None], old)
    kept = (new[:, 0] != new[:, 1]) & (new[:, 1] != new[:, 2]) & (new[:, 2] != new[:, 0])
    dot = np.einsum(
        "ij,ij->i", flips.face_normals(vertices, old[kept]), flips.face_normals(vertices, new[kept])
    )
    ok = np.ones(len(pairs), dtype=bool)
    ok[ring.row[kept][dot <= 0.0]] = False
    return ok


def _independent(pairs: np.ndarray, adjacency: csr_matrix, n_vertices: int) -> np.ndarray:
    """A subset of collapses whose closed vertex rings are disjoint (mask)."""
    ring = (adjacency[pairs[:, 0]] + adjacency[pairs[:, 1]]).tocoo()
    owner = np.concatenate([ring.row, np.arange(len(pairs)), np.arange(len(pairs))])
    vertex = np.concatenate([ring.col, pairs[:, 0], pairs[:, 1]])
    return flips.disjoint(owner, vertex, len(pairs), n_vertices)


def _collapses(
    vertices: np.ndarray, faces: np.ndarray, slivers: np.ndarray, tolerance: float, refused
) -> np.ndarray:
    """Independent collapses (keep, move) of the short edges of ``slivers`` (module doc),
    and the short edges whose collapse the link condition blocks."""
    n = len(vertices)
    pairs = _short_edges(vertices, faces[slivers], tolerance)
    pairs = pairs[~np.isin(pairs[:, 0] * n + pairs[:, 1], refused)]
    if len(pairs) == 0:
        return pairs, pairs
    adjacency = _adjacency(faces, n)
    common = np.asarray(adjacency[pairs[:, 0]].multiply(adjacency[pairs[:, 1]]).sum(axis=1))
    blocked = pairs[common.ravel() > 2]
    pairs = pairs[common.ravel() == 2]
    pairs = pairs[_turns_no_face(vertices, faces, pairs)]
    return pairs[_independent(pairs, adjacency, n)], blocked


def remove_slivers(
    vertices: np.ndarray,
    faces: np.ndarray,
    min_angle_deg: float,
    min_area: float,
    tolerance: float,
    crossing_tol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The closed mesh with its sliver triangles collapsed or flipped away (see the
    module doc).

    Parameters
    ----------
    vertices, faces
        A closed, consistently wound 2-manifold (float64 coordinates).
    min_angle_deg, min_area
        A face with an angle or an area below these is a sliver.
    tolerance
        Longest edge collapsed (the farthest any vertex moves), and the most a flip may
        move the surface.
    crossing_tol
        Tolerance of the triangle–triangle test (distances below it count as touching).

    Returns
    -------
    vertices, faces
        The mesh without the slivers that could be removed (unused vertices dropped).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).copy()
    n = len(vertices)
    refused_collapses = refused_flips = refused_vertices = np.zeros(0, dtype=np.int64)
    for _ in range(MAX_ROUNDS):
        bad = mesh_checks.sliver_faces(vertices, faces, min_angle_deg, min_area)
        if len(bad) == 0:
            break
        pairs, blocked = _collapses(vertices, faces, bad, tolerance, refused_collapses)
        faces, undone = _collapse(vertices, faces, pairs, crossing_tol)
        refused_collapses = np.union1d(refused_collapses, pairs[undone] @ [n, 1])
        if (~undone).any():
            bad = mesh_checks.sliver_faces(vertices, faces, min_angle_deg, min_area)
        flip = flips.sliver_flips(vertices, faces, bad, tolerance, refused_flips)
        if (~undone).any():  # the blocked edges may have changed: open them next round
            blocked = blocked[:0]
        unblock = flips.unblocking_flips(
            vertices, faces, blocked, tolerance, refused_flips, np.sin(np.radians(min_angle_deg))
        )
        flip = flips.merge(flip, unblock, len(vertices))
        faces, unflipped = _apply_checked(
            vertices,
            faces,
            np.concatenate([flip.face, flip.neighbour]),
            np.vstack([flip.new_face, flip.new_neighbour]),
            np.tile(np.arange(len(flip.face)), 2),
            crossing_tol,
        )
        refused_flips = np.union1d(refused_flips, flip.edge[unflipped])
        if (~unflipped).any():
            bad = mesh_checks.sliver_faces(vertices, faces, min_angle_deg, min_area)
        removal = flips.valence3_removals(vertices, faces, bad, tolerance, refused_vertices)
        faces, kept = _apply_checked(
            vertices,
            faces,
            removal.fan.reshape(-1),
            # The first face of each fan becomes the new face; the other two (given
            # equal corners) are dropped.
            np.stack(
                [removal.new_face, removal.new_face[:, [0, 0, 0]], removal.new_face[:, [0, 0, 0]]],
                axis=1,
            ).reshape(-1, 3),
            np.repeat(np.arange(len(removal.vertex)), 3),
            crossing_tol,
        )
        refused_vertices = np.union1d(refused_vertices, removal.vertex[kept])
        if undone.all() and unflipped.all() and kept.all():
            break
    used, compact = np.unique(faces, return_inverse=True)
    return vertices[used], compact.reshape(-1, 3)


def _collapse(
    vertices: np.ndarray, faces: np.ndarray, pairs: np.ndarray, crossing_tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Apply independent collapses (move pairs[:, 1] onto pairs[:, 0]) that make no
    crossing; return the new faces and a mask of the collapses undone."""
    target = np.arange(len(vertices))
    collapse_of = np.full(len(vertices), -1)
    collapse_of[pairs[:, 1]] = np.arange(len(pairs))
    target[pairs[:, 1]] = pairs[:, 0]
    owner = collapse_of[faces].max(axis=1)  # the collapse moving a corner (or -1)
    rows = np.flatnonzero(owner >= 0)
    return _apply_checked(vertices, faces, rows, target[faces[rows]], owner[rows], crossing_tol)


def _apply_checked(
    vertices: np.ndarray,
    faces: np.ndarray,
    rows: np.ndarray,
    new_rows: np.ndarray,
    owner: np.ndarray,
    crossing_tol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Apply changes (``faces[rows[k]]`` becomes ``new_rows[k]``, a row with two equal
    corners is dropped, ``owner[k]`` is the change it belongs to), undoing those that
    make a crossing (up to :data:`_ATTEMPTS` checks); return the faces and a mask of
    the changes undone."""
    n_changes = int(owner.max()) + 1 if len(owner) else 0
    rejected = np.zeros(n_changes, dtype=bool)
    degenerate = (
        (new_rows[:, 0] == new_rows[:, 1])
        | (new_rows[:, 1] == new_rows[:, 2])
        | (new_rows[:, 2] == new_rows[:, 0])
    )
    for _ in range(_ATTEMPTS):
        take = ~rejected[owner]
        if not take.any():
            break
        result = faces.copy()
        result[rows[take]] = new_rows[take]
        alive = np.ones(len(faces), dtype=bool)
        alive[rows[take & degenerate]] = False
        changed = take & ~degenerate
        moved = (np.cumsum(alive) - 1)[rows[changed]]  # their rows in the result
        owner_of = np.full(int(alive.sum()), -1)
        owner_of[moved] = owner[changed]
        result = result[alive]
        crossing = mesh_checks.self_intersections(vertices, result, crossing_tol, moved)
        culprits = owner_of[crossing]
        if not (culprits >= 0).any():
            return result, rejected
        rejected[culprits[culprits >= 0]] = True
    return faces, np.ones(n_changes, dtype=bool)

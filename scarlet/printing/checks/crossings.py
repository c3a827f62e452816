"""Faces of a triangle mesh that cross each other: an independent check of a print mesh.

Works on the triangle arrays alone (no mesh library), in float64 with a tolerance:

* **Broad phase.** A bounding-volume tree of axis-aligned boxes: the triangles sorted
  along a Z-order (Morton) curve of their centroids, grouped in leaves of
  :data:`LEAF_SIZE` consecutive triangles, leaves paired level by level into a complete
  binary tree (node ``k`` has children ``2k`` and ``2k + 1``; the root is node 1). The
  tree is descended against itself, pairs of nodes whose boxes meet giving pairs of
  their children, down to pairs of leaves, whose triangles are paired when their own
  boxes overlap (only pairs with a query triangle are kept: a node without one is not
  descended against another such). Two triangles that cross share a point, so their
  boxes and those of all their ancestors overlap: no crossing is missed.
* **Narrow phase** (:func:`crossing`): each triangle's corners against the other's
  plane, then the intervals both cover on the line where the planes meet. A pair
  crosses only where both triangles pierce the other's plane by more than ``tol`` and
  the intervals overlap by more than ``tol``; nearer than that they touch. Pairs
  sharing an edge are not tested (they meet along it); pairs sharing one vertex are
  (the vertex lies on both planes, so they cross only if they overlap beyond it).

Two implementations give the same answer: the pure-numpy path (the reference: node pairs
descended a level at a time in batches of at most :data:`NODE_BATCH`, candidate pairs
tested in batches of at most :data:`PAIR_BATCH`), and the compiled kernel of
:mod:`scarlet.printing.checks.compiled_crossings` (numba), which descends the same node pairs
depth first and tests each candidate as it is found, holding no pair list. Both use
memory bounded by the mesh size plus a fixed batch.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

#: Consecutive triangles (along the Z-order curve) per leaf of the tree.
LEAF_SIZE = 8
#: Most node pairs the numpy path descends at once.
NODE_BATCH = 100_000
#: Most candidate pairs the numpy path tests at once (bounds its memory).
PAIR_BATCH = 400_000
#: Planes whose unit normals' cross product is shorter than this are parallel: their
#: triangles touch at most (a crossing needs the other triangle to pierce the plane).
PARALLEL = 1e-9
#: Angles (radians) by which the angles two coplanar faces make at a shared corner may
#: miss each other and still count as touching (:mod:`scarlet.printing.checks.contacts`; float64
#: noise of the angle computation).
ANGLE_TOL = 1e-12


@dataclass(frozen=True)
class BoxTree:
    """A complete binary tree of axis-aligned boxes over a mesh's triangles.

    Attributes
    ----------
    order
        Triangle indices in leaf order (Z-order of the centroids).
    low, high
        (2 L, 3) box corners of the nodes (node 0 unused; leaves are nodes L .. 2L - 1,
        empty leaves have an empty box).
    n_leaves
        L, a power of two.
    """

    order: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n_leaves: int


def _spread_bits(cells: np.ndarray) -> np.ndarray:
    """Interleave two zero bits after each of the 21 low bits of ``cells`` (uint64)."""
    x = cells & np.uint64(0x1FFFFF)
    for shift, mask in (
        (32, 0x1F00000000FFFF),
        (16, 0x1F0000FF0000FF),
        (8, 0x100F00F00F00F00F),
        (4, 0x10C30C30C30C30C3),
        (2, 0x1249249249249249),
    ):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def z_order(points: np.ndarray) -> np.ndarray:
    """Indices sorting ``points`` (N, 3) along a Z-order curve of 2^21 cells per axis."""
    columns = np.ascontiguousarray(points.T)  # reductions along rows are much faster
    low, high = columns.min(axis=1), columns.max(axis=1)
    span = float((high - low).max())
    cells = ((columns - low[:, None]) * ((2**21 - 1) / (span if span > 0 else 1.0))).astype(
        np.uint64
    )
    code = _spread_bits(cells[0]) | (_spread_bits(cells[1]) << np.uint64(1))
    code |= _spread_bits(cells[2]) << np.uint64(2)
    return np.argsort(code, kind="stable")


def box_tree(low: np.ndarray, high: np.ndarray) -> BoxTree:
    """The tree over triangles with boxes ``low``/``high`` (M, 3), M ≥ 1."""
    order = z_order(0.5 * (low + high))
    n_leaves = 1 << max(0, int(np.ceil(np.log2(-(-len(order) // LEAF_SIZE)))))
    level_low = np.full((n_leaves * LEAF_SIZE, 3), np.inf)
    level_high = np.full((n_leaves * LEAF_SIZE, 3), -np.inf)
    level_low[: len(order)], level_high[: len(order)] = low[order], high[order]
    node_low = np.empty((2 * n_leaves, 3))
    node_high = np.empty((2 * n_leaves, 3))
    while len(level_low) > 1:  # pairs of slots, then of nodes, merged a level at a time
        level_low = np.minimum(level_low[0::2], level_low[1::2])
        level_high = np.maximum(level_high[0::2], level_high[1::2])
        if len(level_low) <= n_leaves:
            node_low[len(level_low) : 2 * len(level_low)] = level_low
            node_high[len(level_low) : 2 * len(level_low)] = level_high
    if n_leaves == 1:
        node_low[1], node_high[1] = level_low[0], level_high[0]
    node_low[0], node_high[0] = np.inf, -np.inf
    return BoxTree(order, node_low, node_high, n_leaves)


def triangle_boxes(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners (M, 3) of the triangles' (M, 3, 3) bounding boxes."""
    low = np.minimum(np.minimum(tri[:, 0], tri[:, 1]), tri[:, 2])
    high = np.maximum(np.maximum(tri[:, 0], tri[:, 1]), tri[:, 2])
    return low, high


def meeting_pairs(
    tree: BoxTree,
    low: np.ndarray,
    high: np.ndarray,
    query_low: np.ndarray,
    query_high: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Every (query box, triangle) pair whose boxes meet.

    The tree is descended with all the query boxes at once, a level at a time.

    Parameters
    ----------
    tree, low, high
        The tree over the triangles and their boxes (:func:`box_tree`,
        :func:`triangle_boxes`).
    query_low, query_high
        (Q, 3) corners of the query boxes.

    Returns
    -------
    query, triangle
        Index pairs (P,) of a query box and a triangle whose box meets it.
    """
    query = np.arange(len(query_low))
    node = np.ones(len(query), dtype=np.int64)
    while len(node):
        keep = _boxes_meet(query_low[query], query_high[query], tree.low[node], tree.high[node])
        query, node = query[keep], node[keep]
        if len(node) == 0 or node[0] >= tree.n_leaves:  # every pair is on one level
            break
        query, node = np.repeat(query, 2), (2 * node[:, None] + np.arange(2)).reshape(-1)
    slots = (node - tree.n_leaves)[:, None] * LEAF_SIZE + np.arange(LEAF_SIZE)
    real = slots < len(tree.order)
    query = np.broadcast_to(query[:, None], slots.shape)[real]
    triangle = tree.order[slots[real]]
    hit = _boxes_meet(query_low[query], query_high[query], low[triangle], high[triangle])
    return query[hit], triangle[hit]


def active_nodes(tree: BoxTree, is_query: np.ndarray) -> np.ndarray:
    """(2 L,) mask of the nodes holding at least one query triangle."""
    slots = np.zeros(tree.n_leaves * LEAF_SIZE, dtype=bool)
    slots[: len(tree.order)] = is_query[tree.order]
    active = np.zeros(2 * tree.n_leaves, dtype=bool)
    active[tree.n_leaves :] = slots.reshape(tree.n_leaves, LEAF_SIZE).any(axis=1)
    size = tree.n_leaves
    while size > 1:
        active[size // 2 : size] = active[size : 2 * size].reshape(-1, 2).any(axis=1)
        size //= 2
    return active


def _boxes_meet(low_a, high_a, low_b, high_b) -> np.ndarray:
    return ((low_a <= high_b) & (low_b <= high_a)).all(axis=-1)


#: Child pairs of a node pair (a, b): offsets added to (2a, 2b), for a = b (each
#: unordered pair once) and for a < b.
_SAME_CHILDREN = np.array([[0, 0], [0, 1], [1, 1]])
_OTHER_CHILDREN = np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
#: Slot pairs within one leaf tested (each pair once).
_UPPER = np.triu(np.ones((LEAF_SIZE, LEAF_SIZE), dtype=bool), 1)


def _child_pairs(pairs: np.ndarray) -> np.ndarray:
    """The pairs of children of node pairs (a ≤ b), each unordered pair once."""
    equal = pairs[:, 0] == pairs[:, 1]
    return np.vstack(
        [
            (2 * pairs[equal][:, None, :] + _SAME_CHILDREN).reshape(-1, 2),
            (2 * pairs[~equal][:, None, :] + _OTHER_CHILDREN).reshape(-1, 2),
        ]
    )


def leaf_pairs(tree: BoxTree, active: np.ndarray) -> Iterator[np.ndarray]:
    """Pairs of leaves whose boxes meet and which hold a query triangle.

    Pairs (a ≤ b) of leaves whose boxes meet and which hold a query triangle, found by
    descending the tree against itself, in batches of at most :data:`NODE_BATCH`.
    """
    stack = [np.array([[1, 1]])] if active[1] else []
    while stack:
        pairs = stack.pop()
        if len(pairs) > NODE_BATCH:
            stack.extend(np.array_split(pairs, -(-len(pairs) // NODE_BATCH)))
        elif len(pairs) == 0:
            continue
        elif pairs[0, 0] >= tree.n_leaves:  # all pairs of one batch are on one level
            yield pairs
        else:
            children = _child_pairs(pairs)
            a, b = children[:, 0], children[:, 1]
            keep = _boxes_meet(tree.low[a], tree.high[a], tree.low[b], tree.high[b])
            stack.append(children[keep & (active[a] | active[b])])


def candidate_pairs(
    tree: BoxTree,
    low: np.ndarray,
    high: np.ndarray,
    faces: np.ndarray,
    is_query: np.ndarray,
) -> Iterator[np.ndarray]:
    """Pairs of triangles, one of them a query, whose boxes overlap.

    Pairs that share an edge are left out; each unordered pair comes once, in batches
    (the numpy broad phase).

    Parameters
    ----------
    tree, low, high
        The tree and the triangles' boxes.
    faces
        (M, 3) vertex indices (pairs sharing two, an edge, are left out).
    is_query
        (M,) mask of the triangles whose pairs are wanted.

    Yields
    ------
    numpy.ndarray
        (P, 2) triangle index pairs, P ≤ :data:`PAIR_BATCH`.
    """
    rows = PAIR_BATCH // LEAF_SIZE**2
    slot_low, slot_high = low[tree.order], high[tree.order]
    for leaves in leaf_pairs(tree, active_nodes(tree, is_query)):
        for start in range(0, len(leaves), rows):
            slot_a, slot_b = _paired_slots(tree, slot_low, slot_high, leaves[start : start + rows])
            first, second = tree.order[slot_a], tree.order[slot_b]
            keep = is_query[first] | is_query[second]
            keep &= _boxes_meet(
                slot_low[slot_a], slot_high[slot_a], slot_low[slot_b], slot_high[slot_b]
            )
            first, second = first[keep], second[keep]
            shared = (faces[first][:, :, None] == faces[second][:, None, :]).sum(axis=(1, 2))
            yield np.column_stack([first[shared < 2], second[shared < 2]])


def _paired_slots(
    tree: BoxTree, slot_low: np.ndarray, slot_high: np.ndarray, leaves: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Slot pairs of leaf pairs whose triangles' boxes meet the other leaf's box.

    Slot pairs of leaf pairs (each pair once within one leaf) whose triangles' boxes
    each meet the other leaf's box.
    """
    slots = (leaves - tree.n_leaves)[:, :, None] * LEAF_SIZE + np.arange(LEAF_SIZE)
    real = slots < len(tree.order)
    slots = np.minimum(slots, len(tree.order) - 1)
    other = leaves[:, ::-1, None]  # the leaf each slot is paired against
    near = real & _boxes_meet(slot_low[slots], slot_high[slots], tree.low[other], tree.high[other])
    pair = near[:, 0, :, None] & near[:, 1, None, :]
    pair[leaves[:, 0] == leaves[:, 1]] &= _UPPER
    row, k_a, k_b = np.nonzero(pair)
    return slots[row, 0, k_a], slots[row, 1, k_b]


def plane_side(tri: np.ndarray, other: np.ndarray, tol: float) -> tuple[np.ndarray, ...]:
    """Plane normals, corner distances, and whether ``other`` misses each plane.

    Unit normals of ``tri``, signed distances of ``other``'s corners to their planes,
    and whether ``other`` fails to pierce the plane: it does only with corners farther
    than ``tol`` on both sides (a corner within ``tol`` touches).
    """
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    distance = np.einsum("pkd,pd->pk", other - tri[:, None, 0], normal)
    one_side = ~((distance > tol).any(axis=1) & (distance < -tol).any(axis=1))
    return normal, distance, one_side


def line_interval(tri: np.ndarray, distance: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Interval of the line ``axis`` covered by each triangle.

    The interval is where the triangle meets the other triangle's plane: its corners on
    the plane and its edges crossing it.
    """
    ends = np.roll(tri, -1, axis=1)
    d_end = np.roll(distance, -1, axis=1)
    crosses = distance * d_end < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(crosses, distance / (distance - d_end), 0.0)
    points = np.concatenate([tri, tri + t[..., None] * (ends - tri)], axis=1)
    valid = np.concatenate([distance == 0, crosses], axis=1)
    position = np.einsum("pkd,pd->pk", points, axis)
    low = np.where(valid, position, np.inf).min(axis=1)
    high = np.where(valid, position, -np.inf).max(axis=1)
    return np.column_stack([low, high])


def crossing(first: np.ndarray, second: np.ndarray, tol: float) -> np.ndarray:
    """Which triangle pairs cross each other by more than ``tol`` (the reference test).

    Parameters
    ----------
    first, second
        (P, 3, 3) float64 triangles.
    tol
        Distances below this count as touching.

    Returns
    -------
    numpy.ndarray
        (P,) bool mask.
    """
    normal_1, distance_2, apart_2 = plane_side(first, second, tol)
    normal_2, distance_1, apart_1 = plane_side(second, first, tol)
    axis = np.cross(normal_1, normal_2)
    length = np.linalg.norm(axis, axis=1)
    skew = length > PARALLEL
    hit = ~(apart_1 | apart_2) & skew
    axis = axis / np.where(skew, length, 1.0)[:, None]
    span_1 = line_interval(first, distance_1, axis)
    span_2 = line_interval(second, distance_2, axis)
    overlap = np.minimum(span_1[:, 1], span_2[:, 1]) - np.maximum(span_1[:, 0], span_2[:, 0])
    return hit & (overlap > tol)


def flagged_faces_numpy(
    tree: BoxTree,
    low: np.ndarray,
    high: np.ndarray,
    faces: np.ndarray,
    is_query: np.ndarray,
    meets: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> np.ndarray:
    """Mask of the triangles in a candidate pair for which ``meets`` holds.

    Mask of the triangles in a candidate pair (:func:`candidate_pairs` of the tree
    over the boxes ``low``/``high``) for which ``meets`` holds: the numpy path, of the
    crossing check (``meets`` = :func:`crossing`) and of the contact check
    (:func:`scarlet.printing.checks.contacts.pair_contacts`).

    ``meets(first, second)`` takes the index arrays of a batch of pairs and returns the
    mask of those that meet.
    """
    bad = np.zeros(len(faces), dtype=bool)
    for pairs in candidate_pairs(tree, low, high, faces, is_query):
        hit = pairs[meets(pairs[:, 0], pairs[:, 1])]
        bad[hit.reshape(-1)] = True
    return bad

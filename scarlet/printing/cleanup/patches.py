"""Local patches of a large closed mesh, to edit a few regions without touching the rest.

The sliver clean-up (:mod:`scarlet.printing.cleanup.slivers`) changes the mesh only near its
slivers, a few thousand faces of millions. It works on a :class:`Patch`: a small mesh
cut out around the seed faces, made of

* **editable faces**: every face with a corner within ``rings`` edges of a seed's
  corners;
* **frozen faces**, never changed: the other faces around the editable faces' corners,
  so that every corner of an editable face sees all its faces (its valence, its
  neighbours and its edges are those of the whole mesh).

An edit that moves only vertices whose faces are all editable (:attr:`Patch.movable`)
and changes only editable faces keeps the frozen faces as they are; :func:`splice` puts
the edited faces back in place of the old ones. Vertex positions never change (edits
change faces only), so the patch's vertices index the whole mesh's. The faces outside
the patch do not change during an edit either: :class:`Outside` tests new faces for
crossings with them (none shares a corner with a new face, whose corners are all
corners of editable faces).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix

from scarlet.printing.checks import compiled_crossings, crossings, mesh_checks

#: Most new faces tested against the outside at once (bounds the pair lists).
QUERY_BATCH = 20_000


@dataclass(frozen=True)
class Patch:
    """A small mesh cut out of a large one (module doc).

    Attributes
    ----------
    vertex_ids
        (V,) index in the whole mesh of each patch vertex.
    faces
        (S, 3) patch faces (indexing ``vertex_ids``): the frozen faces first, then the
        editable ones.
    n_frozen
        Number of frozen faces (rows ``0 .. n_frozen - 1`` of ``faces``).
    movable
        (V,) mask of the vertices all of whose faces are editable.
    editable_ids, frozen_ids
        Indices in the whole mesh of the editable and the frozen faces.
    """

    vertex_ids: np.ndarray
    faces: np.ndarray
    n_frozen: int
    movable: np.ndarray
    editable_ids: np.ndarray
    frozen_ids: np.ndarray


def _faces_of(incidence: csr_matrix, vertex_mask: np.ndarray) -> np.ndarray:
    """Mask of the faces with a corner in ``vertex_mask``."""
    touched = np.zeros(incidence.shape[1], dtype=bool)
    touched[incidence[np.flatnonzero(vertex_mask)].indices] = True
    return touched


def local_patch(vertices: np.ndarray, faces: np.ndarray, seeds: np.ndarray, rings: int) -> Patch:
    """The patch around the faces ``seeds`` of a closed mesh (module doc).

    Parameters
    ----------
    vertices, faces
        The whole mesh.
    seeds
        Indices of the faces to edit around.
    rings
        Editable faces reach this many edges beyond the seeds' corners.
    """
    n_vertices = len(vertices)
    incidence = mesh_checks.vertex_faces(faces, n_vertices)
    near = np.zeros(n_vertices, dtype=bool)
    near[faces[seeds].reshape(-1)] = True
    for _ in range(rings):
        near[faces[_faces_of(incidence, near)].reshape(-1)] = True
    editable = _faces_of(incidence, near)
    corners = np.zeros(n_vertices, dtype=bool)
    corners[faces[editable].reshape(-1)] = True
    frozen = _faces_of(incidence, corners) & ~editable
    frozen_ids, editable_ids = np.flatnonzero(frozen), np.flatnonzero(editable)
    vertex_ids, compact = np.unique(
        faces[np.concatenate([frozen_ids, editable_ids])].reshape(-1), return_inverse=True
    )
    # A vertex is movable when no frozen face and no face outside the patch uses it.
    valence = np.diff(incidence.indptr)[vertex_ids]
    in_editable = np.bincount(compact[3 * len(frozen_ids) :].reshape(-1), minlength=len(vertex_ids))
    return Patch(
        vertex_ids=vertex_ids,
        faces=compact.reshape(-1, 3),
        n_frozen=len(frozen_ids),
        movable=in_editable == valence,
        editable_ids=editable_ids,
        frozen_ids=frozen_ids,
    )


def splice(faces: np.ndarray, patch: Patch, edited: np.ndarray) -> np.ndarray:
    """The whole mesh's faces with the patch's editable faces replaced.

    Parameters
    ----------
    faces
        The whole mesh's faces (as given to :func:`local_patch`).
    patch
        The patch cut from them.
    edited
        The patch's faces after the edit: the ``patch.n_frozen`` frozen rows first,
        unchanged, then the edited faces.
    """
    kept = np.ones(len(faces), dtype=bool)
    kept[patch.editable_ids] = False
    return np.vstack([faces[kept], patch.vertex_ids[edited[patch.n_frozen :]]])


class Outside:
    """The faces of a mesh outside a patch, to test the patch's new faces against.

    Parameters
    ----------
    vertices, faces
        The whole mesh.
    patch
        The patch being edited: its faces (editable and frozen) are left out.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, patch: Patch) -> None:
        inside = np.zeros(len(faces), dtype=bool)
        inside[patch.editable_ids] = inside[patch.frozen_ids] = True
        self._tri = vertices[faces[~inside]]
        self._low, self._high = crossings.triangle_boxes(self._tri)
        self._tree = crossings.box_tree(self._low, self._high) if len(self._tri) else None

    def crossing(self, tri: np.ndarray, tol: float) -> np.ndarray:
        """Mask of the triangles ``tri`` that cross an outside face.

        Mask of the triangles ``tri`` (Q, 3, 3) that cross an outside face by more
        than ``tol`` (:func:`scarlet.printing.checks.crossings.crossing`).
        """
        bad = np.zeros(len(tri), dtype=bool)
        if self._tree is None:
            return bad
        for start in range(0, len(tri), QUERY_BATCH):
            batch = tri[start : start + QUERY_BATCH]
            query_low, query_high = crossings.triangle_boxes(batch)
            query, other = crossings.meeting_pairs(
                self._tree, self._low, self._high, query_low - tol, query_high + tol
            )
            if compiled_crossings.AVAILABLE:
                hit = compiled_crossings.pairs_cross(batch[query], self._tri[other], tol)
            else:
                hit = crossings.crossing(batch[query], self._tri[other], tol)
            bad[start + query[hit]] = True
        return bad

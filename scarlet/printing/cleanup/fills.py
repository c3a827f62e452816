"""Fills of the few places where the sliver clean-up is stuck or the surface touches itself.

Where several particles and necks meet within a fraction of the minimum feature f, the
union can leave a tangle the clean-up cannot undo (:mod:`scarlet.printing.cleanup.slivers`): slivers
at sharp folds whose every collapse is blocked by the link condition (a micro-tunnel) or
would move the surface more than f / 10, and faces that touch another face with no
material between (:mod:`scarlet.printing.checks.contacts`). Such detail is far below what a printer
makes. Each tangle is filled: the faces left are grouped into clusters (faces within f of
each other), and each cluster gets a *fill*, the convex hull of its faces grown by
``margin`` (a copy of the neck's icosahedron at every corner), united with the solid. The
tangle is then inside the solid, at least ``margin`` below its new surface (the
icosahedron's hull holds the ball of that radius), and the fill's cut through the surface
around it is ordinary: the clean-up removes its slivers.

On the full coating of 27Sk21 (5,210 particles at 50 mm, f = 0.4 mm), 29 fills with a
margin of f / 4 add 0.13 mm³ to a print of 7,407 mm³ and leave no sliver and no touching
face (without fills, the clean-up left 77 slivers there).
"""

from __future__ import annotations

from collections.abc import Sequence

import manifold3d
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from scarlet.printing.necks import UNIT_BALL


def clusters(vertices: np.ndarray, faces: np.ndarray, reach: float) -> list[np.ndarray]:
    """Groups of faces whose centroids lie within ``reach`` of each other (chained).

    Groups of faces whose centroids lie within ``reach`` of another face of the group
    (chained).

    Parameters
    ----------
    vertices
        (N, 3) coordinates.
    faces
        (M, 3) the faces to group.
    reach
        Largest step between faces of one group.

    Returns
    -------
    list of numpy.ndarray
        Row indices into ``faces``, one array per group.
    """
    if len(faces) == 0:
        return []
    centres = np.asarray(vertices, dtype=np.float64)[faces].mean(axis=1)
    pairs = cKDTree(centres).query_pairs(reach, output_type="ndarray")
    graph = coo_matrix(
        (np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(faces), len(faces))
    )
    _, label = connected_components(graph, directed=False)
    order = np.argsort(label, kind="stable")
    return np.split(order, np.flatnonzero(np.diff(label[order])) + 1)


def fill_solids(
    vertices: np.ndarray, faces: np.ndarray, reach: float, margin: float
) -> list[manifold3d.Manifold]:
    """One convex fill per cluster of ``faces``.

    One fill per cluster of ``faces`` (:func:`clusters` within ``reach``): the convex
    hull of the cluster's faces grown by ``margin`` (module doc).
    """
    points = np.asarray(vertices, dtype=np.float64)
    solids = []
    for group in clusters(points, faces, reach):  # a few dozen clusters per aggregate
        corners = points[np.unique(faces[group])]
        grown = (corners[:, None, :] + margin * UNIT_BALL[None, :, :]).reshape(-1, 3)
        solids.append(manifold3d.Manifold.hull_points(grown))
    return solids


def filled(
    solid: manifold3d.Manifold, fills: Sequence[manifold3d.Manifold]
) -> tuple[manifold3d.Manifold, float]:
    """``solid`` united with the ``fills``, and the volume they add."""
    united = manifold3d.Manifold.batch_boolean([solid, *fills], manifold3d.OpType.Add)
    return united, float(united.volume() - solid.volume())

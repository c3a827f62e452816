"""Triangle soups of many bodies, and their simplification for a picture.

A soup holds the triangles of every body of an aggregate in one set of arrays, so that
the renderer (:mod:`scarlet.plotting.raster`) works on all of them at once. Above a
triangle budget the soup is simplified by vertex clustering on a grid that starts at one
output pixel: :func:`simplify` on placed meshes, :func:`placement_soup` once per shape
and size class of an aggregate's placements.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import trimesh

if TYPE_CHECKING:
    from scarlet.placements import Aggregate, ShapeSpec
    from scarlet.shapes.shape import Shape

_SAMPLE_BODIES = 64


class Soup(NamedTuple):
    """Triangles of many bodies in one set of arrays (faces index ``vertices``)."""

    vertices: np.ndarray
    faces: np.ndarray
    vertex_body: np.ndarray
    face_body: np.ndarray


def gather(meshes: Sequence[trimesh.Trimesh]) -> Soup:
    """Concatenate meshes into one soup, body i being ``meshes[i]``."""
    vertex_arrays = [np.asarray(m.vertices, dtype=float).reshape(-1, 3) for m in meshes]
    face_arrays = [np.asarray(m.faces, dtype=np.int64).reshape(-1, 3) for m in meshes]
    n_vertices = np.array([len(v) for v in vertex_arrays], dtype=np.int64)
    n_faces = np.array([len(f) for f in face_arrays], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(n_vertices)[:-1]])
    vertices = np.concatenate(vertex_arrays)
    faces = np.concatenate([f + o for f, o in zip(face_arrays, offsets, strict=True)])
    vertex_body = np.repeat(np.arange(len(meshes)), n_vertices)
    face_body = np.repeat(np.arange(len(meshes)), n_faces)
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        bad = np.unique(vertex_body[~finite]).tolist()
        raise ValueError(f"meshes {bad} have NaN or infinite vertex coordinates")
    return Soup(vertices, faces, vertex_body, face_body)


def orient_outward(soup: Soup, n_bodies: int) -> Soup:
    """The soup with the winding of every inside-out body (negative volume) reversed."""
    a, b, c = (soup.vertices[soup.faces[:, k]].T for k in range(3))
    signed = (
        a[0] * (b[1] * c[2] - b[2] * c[1])
        + a[1] * (b[2] * c[0] - b[0] * c[2])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
    )
    volume = np.bincount(soup.face_body, weights=signed, minlength=n_bodies)
    flip = volume[soup.face_body] < 0
    faces = soup.faces.copy()
    faces[flip] = faces[flip][:, ::-1]
    return soup._replace(faces=faces)


def cluster_vertices(soup: Soup, cell: float) -> Soup:
    """Simplify by vertex clustering: merge each body's vertices that share a grid cell.

    Each cluster becomes the mean of its vertices and faces that collapse (two corners in
    one cell) are dropped. Vertices of different bodies are never merged.
    """
    cells = np.floor((soup.vertices - soup.vertices.min(axis=0)) / cell).astype(np.int64)
    shape = (int(soup.vertex_body.max()) + 1, *(cells.max(axis=0) + 1).tolist())
    try:
        key = np.ravel_multi_index((soup.vertex_body, *cells.T), shape)
        _, cluster = np.unique(key, return_inverse=True)
    except ValueError:  # more cells than an integer index can count: compare rows
        rows = np.column_stack([soup.vertex_body, cells])
        _, cluster = np.unique(rows, axis=0, return_inverse=True)
    cluster = cluster.reshape(-1)
    n_clusters = int(cluster.max()) + 1
    weight = np.bincount(cluster, minlength=n_clusters).astype(float)
    merged = np.column_stack(
        [np.bincount(cluster, weights=soup.vertices[:, k], minlength=n_clusters) for k in (0, 1, 2)]
    )
    merged_body = np.empty(n_clusters, dtype=soup.vertex_body.dtype)
    merged_body[cluster] = soup.vertex_body
    faces = cluster[soup.faces]
    keep = (
        (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    )
    return Soup(merged / weight[:, None], faces[keep], merged_body, soup.face_body[keep])


def _fit_cell(soup: Soup, cell: float, max_triangles: int) -> tuple[Soup, float]:
    """Cluster with cells from ``cell`` upwards until at most ``max_triangles`` faces remain.

    The cell grows by the square root of the excess (a surface's face count goes as
    1/cell²), plus 5 %. Returns the simplified soup and the cell that produced it (the
    soup itself and ``cell`` if it is already within budget).
    """
    out, used = soup, cell
    while len(out.faces) > max_triangles:
        out, used = cluster_vertices(soup, cell), cell
        cell *= max(1.05 * np.sqrt(len(out.faces) / max_triangles), 1.05)
    return out, used


def _subsoup(soup: Soup, bodies: np.ndarray) -> Soup:
    """The part of the soup that belongs to ``bodies``."""
    vertex_mask = np.isin(soup.vertex_body, bodies)
    face_mask = np.isin(soup.face_body, bodies)
    index = np.cumsum(vertex_mask) - 1
    return Soup(
        soup.vertices[vertex_mask],
        index[soup.faces[face_mask]],
        soup.vertex_body[vertex_mask],
        soup.face_body[face_mask],
    )


def simplify(soup: Soup, pixel: float, max_triangles: int) -> Soup:
    """Reduce the soup to at most ``max_triangles`` faces by vertex clustering.

    The first cell is one output pixel, so that a simplification the budget allows
    cannot be seen. For many bodies the cell that meets the budget is first found on a
    sample of 64 bodies (with the proportional share of the budget), so that the full
    soup is usually clustered once.
    """
    if len(soup.faces) <= max_triangles:
        return soup
    cell = pixel
    bodies = np.unique(soup.face_body)
    if len(bodies) > 2 * _SAMPLE_BODIES:
        chosen = np.random.default_rng(0).choice(bodies, _SAMPLE_BODIES, replace=False)
        sample = _subsoup(soup, chosen)
        share = max(1, round(max_triangles * len(sample.faces) / len(soup.faces)))
        cell = _fit_cell(sample, pixel, share)[1]
    return _fit_cell(soup, cell, max_triangles)[0]


def placement_soup(
    aggregate: Aggregate, shapes: Mapping[ShapeSpec, Shape], pixel: float, max_triangles: int
) -> Soup:
    """World-position soup of an aggregate, each shape simplified once per size class.

    Placements of one shape whose scales fall in the same quarter octave share one
    clustering of the shape mesh, with the cell (in the shape's frame) that gives the
    largest of them the common cell in pixels; that cell starts at one pixel and grows
    until the whole aggregate is within ``max_triangles``.
    """
    placements = aggregate.placements
    groups: dict[tuple[ShapeSpec, int], list[int]] = {}
    for index, placement in enumerate(placements):
        size_class = int(np.floor(4.0 * np.log2(placement.scale)))
        groups.setdefault((placement.shape, size_class), []).append(index)
    base = {}
    finest = {}
    for key, members in groups.items():
        mesh = shapes[key[0]].mesh
        zeros = np.zeros(len(mesh.vertices), dtype=np.int64)
        base[key] = Soup(
            np.asarray(mesh.vertices, dtype=float),
            np.asarray(mesh.faces, dtype=np.int64),
            zeros,
            np.zeros(len(mesh.faces), dtype=np.int64),
        )
        finest[key] = max(placements[i].scale for i in members)
    cell_pixels = 1.0
    while True:
        simplified = {k: cluster_vertices(base[k], cell_pixels * pixel / finest[k]) for k in base}
        total = sum(len(simplified[k].faces) * len(groups[k]) for k in groups)
        if total <= max_triangles:
            break
        cell_pixels *= max(1.05 * np.sqrt(total / max_triangles), 1.05)

    parts: list[Soup] = []
    offset = 0
    for key, members in groups.items():
        part = simplified[key]
        n_vertices, n_faces = len(part.vertices), len(part.faces)
        linear = np.stack([placements[i].scale * placements[i].rotation for i in members])
        shift = np.stack([placements[i].translation for i in members])
        world = np.einsum("pij,vj->pvi", linear, part.vertices) + shift[:, None, :]
        copies = offset + n_vertices * np.arange(len(members))
        body = np.asarray(members, dtype=np.int64)
        parts.append(
            Soup(
                world.reshape(-1, 3),
                (part.faces[None, :, :] + copies[:, None, None]).reshape(-1, 3),
                np.repeat(body, n_vertices),
                np.repeat(body, n_faces),
            )
        )
        offset += n_vertices * len(members)
    return Soup(*(np.concatenate(arrays) for arrays in zip(*parts, strict=True)))

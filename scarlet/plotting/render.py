"""The shaded picture of an aggregate, seen from one or more sides.

The picture is not drawn with ``mplot3d`` (which sorts whole polygons, is slow, and gets
the depth order of interlocking particles wrong) but rasterised here with a vectorised
z-buffer and shown on an Agg figure (:mod:`scarlet.plotting.figure`): triangles with the
same bounding-box shape are scan-converted together in numpy, the nearest surface wins
each pixel, surfaces are Lambert-shaded from a key and a weak fill light with normals
interpolated across each face (sharp creases, as on cubes and sponges, keep their face
normals), farther surfaces are slightly darkened (depth cue), each particle's outline is
inked where the visible particle changes, and the image is supersampled 2× for smooth
edges. Above ``max_triangles`` faces the meshes are simplified by vertex clustering on a
grid that starts at one output pixel: :func:`plot_placements` does this once per shape
and size class, :func:`plot_aggregate` on the placed meshes themselves.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import trimesh
from matplotlib.axes import Axes
from matplotlib.patches import Patch
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from scarlet.plotting.figure import new_figure, save_figure

if TYPE_CHECKING:
    from scarlet.placements import Aggregate, ShapeSpec
    from scarlet.shapes.shape import Shape

CORE_COLOUR = (0.80, 0.40, 0.20)
"""Base RGB colour of the core (burnt orange)."""

COATING_COLOUR = (0.70, 0.70, 0.67)
"""Base RGB colour of the coating particles (ash grey); each particle's lightness varies
by a few per cent so that neighbours can be told apart."""

DEFAULT_VIEWS = ((25.0, -60.0), (-25.0, 120.0))
"""(elevation, azimuth) in degrees of the default views: a front-oblique view and the
view from the diametrically opposite side, so that the whole surface is seen."""

_AMBIENT = 0.30
_KEY_LIGHT = 0.62
_FILL_LIGHT = 0.18
_KEY_DIRECTION = (-0.45, 0.65, 0.62)  # (right, up, towards the viewer)
_DEPTH_CUE = 0.25
_OUTLINE = 0.42
_LIGHTNESS_SPREAD = 0.10
_SUPERSAMPLE = 2
_CREASE_DEG = 35.0
_CHUNK_CANDIDATES = 1 << 22
_SAMPLE_BODIES = 64
_TRIAD_POINTS = 18.0
_LEGEND_STRIP = 0.32  # room below each view for the scale bar and the triad


# ----------------------------------------------------------------------------------------
# Aggregate picture: geometry
# ----------------------------------------------------------------------------------------


class _Soup(NamedTuple):
    """Triangles of many bodies in one set of arrays (faces index ``vertices``)."""

    vertices: np.ndarray
    faces: np.ndarray
    vertex_body: np.ndarray
    face_body: np.ndarray


def _gather(meshes: Sequence[trimesh.Trimesh]) -> _Soup:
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
    return _Soup(vertices, faces, vertex_body, face_body)


def _orient_outward(soup: _Soup, n_bodies: int) -> _Soup:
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


def _cluster_vertices(soup: _Soup, cell: float) -> _Soup:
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
    return _Soup(merged / weight[:, None], faces[keep], merged_body, soup.face_body[keep])


def _fit_cell(soup: _Soup, cell: float, max_triangles: int) -> tuple[_Soup, float]:
    """Cluster with cells from ``cell`` upwards until at most ``max_triangles`` faces remain.

    The cell grows by the square root of the excess (a surface's face count goes as
    1/cell²), plus 5 %. Returns the simplified soup and the cell that produced it (the
    soup itself and ``cell`` if it is already within budget).
    """
    out, used = soup, cell
    while len(out.faces) > max_triangles:
        out, used = _cluster_vertices(soup, cell), cell
        cell *= max(1.05 * np.sqrt(len(out.faces) / max_triangles), 1.05)
    return out, used


def _subsoup(soup: _Soup, bodies: np.ndarray) -> _Soup:
    """The part of the soup that belongs to ``bodies``."""
    vertex_mask = np.isin(soup.vertex_body, bodies)
    face_mask = np.isin(soup.face_body, bodies)
    index = np.cumsum(vertex_mask) - 1
    return _Soup(
        soup.vertices[vertex_mask],
        index[soup.faces[face_mask]],
        soup.vertex_body[vertex_mask],
        soup.face_body[face_mask],
    )


def _simplify(soup: _Soup, pixel: float, max_triangles: int) -> _Soup:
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


def _view_basis(elevation: float, azimuth: float) -> np.ndarray:
    """Rows: screen right, screen up and the direction towards the viewer (world, z up).

    The angles follow matplotlib's 3-D convention: azimuth about +z from +x, elevation
    above the xy-plane.
    """
    el, az = np.radians(elevation), np.radians(azimuth)
    toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    up = np.cross(toward, right)
    return np.stack([right, up, toward])


# ----------------------------------------------------------------------------------------
# Aggregate picture: rasterisation
# ----------------------------------------------------------------------------------------


def _rasterise(
    u: np.ndarray, v: np.ndarray, depth: np.ndarray, faces: np.ndarray, size: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Z-buffer scan conversion of front-facing triangles into a ``size``² raster.

    Parameters
    ----------
    u, v
        Vertex positions in pixels (column to the right, row downwards).
    depth
        Vertex depth, larger = nearer the viewer.
    faces
        (F, 3) vertex indices, counter-clockwise seen from outside.
    size
        Raster width and height in pixels.

    Returns
    -------
    depth_buffer, face_buffer, weights
        Flat (size²,) nearest depth (``-inf`` where empty) and index into ``faces`` of
        the visible triangle (``-1`` where empty); (H, 3) float32 barycentric weights of
        the visible triangle's corners at the centres of the H covered pixels, in pixel
        order.
    """
    tu, tv, tz = u[faces], v[faces], depth[faces]
    u0, u1, u2 = tu.T
    v0, v1, v2 = tv.T
    area2 = (u1 - u0) * (v2 - v0) - (u2 - u0) * (v1 - v0)
    jmin = np.clip(np.ceil(tu.min(axis=1) - 0.5), 0, size).astype(np.int64)
    jmax = np.clip(np.floor(tu.max(axis=1) - 0.5), -1, size - 1).astype(np.int64)
    imin = np.clip(np.ceil(tv.min(axis=1) - 0.5), 0, size).astype(np.int64)
    imax = np.clip(np.floor(tv.max(axis=1) - 0.5), -1, size - 1).astype(np.int64)
    width = np.maximum(jmax - jmin + 1, 0)
    height = np.maximum(imax - imin + 1, 0)
    # The row axis points down, so a face wound counter-clockwise seen from the viewer has
    # a negative screen area: keep those (back faces of closed bodies are hidden anyway).
    visible = np.nonzero((area2 < -1e-12) & (width > 0) & (height > 0))[0]
    depth_buffer = np.full(size * size, -np.inf)
    face_buffer = np.full(size * size, -1, dtype=np.int64)
    if len(visible) == 0:
        return depth_buffer, face_buffer, np.zeros((0, 3), dtype=np.float32)
    inv = 1.0 / area2[visible]
    u0, u1, u2, v0, v1, v2 = (a[visible] for a in (u0, u1, u2, v0, v1, v2))
    z0, z1, z2 = tz[visible].T
    # Barycentric weights of corners 0 and 1, and the depth, as planes a·u + b·v + c.
    a0, b0, c0 = -(v2 - v1) * inv, (u2 - u1) * inv, ((v2 - v1) * u1 - (u2 - u1) * v1) * inv
    a1, b1, c1 = -(v0 - v2) * inv, (u0 - u2) * inv, ((v0 - v2) * u2 - (u0 - u2) * v2) * inv
    dz0, dz1 = z0 - z2, z1 - z2
    az, bz, cz = a0 * dz0 + a1 * dz1, b0 * dz0 + b1 * dz1, z2 + c0 * dz0 + c1 * dz1
    jmin, imin = jmin[visible], imin[visible]
    width, height = width[visible], height[visible]

    # Triangles with the same bounding-box shape (h, w) are scanned together as one dense
    # (n, h, w) block of pixel centres: pure broadcasting, no per-pixel gathers.
    local_buffer = np.full(size * size, -1, dtype=np.int64)
    box = height * (size + 1) + width
    order = np.argsort(box, kind="stable")
    sorted_box = box[order]
    starts = np.flatnonzero(np.r_[True, sorted_box[1:] != sorted_box[:-1]])
    for group in np.split(order, starts[1:]):
        h, w = int(height[group[0]]), int(width[group[0]])
        step = max(1, _CHUNK_CANDIDATES // (h * w))
        for first in range(0, len(group), step):
            tri = group[first : first + step]
            pu = (jmin[tri] + 0.5)[:, None, None] + np.arange(w)[None, None, :]
            pv = (imin[tri] + 0.5)[:, None, None] + np.arange(h)[None, :, None]
            w0 = a0[tri, None, None] * pu + b0[tri, None, None] * pv + c0[tri, None, None]
            w1 = a1[tri, None, None] * pu + b1[tri, None, None] * pv + c1[tri, None, None]
            inside = (w0 >= -1e-9) & (w1 >= -1e-9) & (w0 + w1 <= 1.0 + 1e-9)
            k, row, col = np.nonzero(inside)
            z = (az[tri, None, None] * pu + bz[tri, None, None] * pv + cz[tri, None, None])[inside]
            pixel = (imin[tri[k]] + row) * size + jmin[tri[k]] + col
            np.maximum.at(depth_buffer, pixel, z)
            wins = z >= depth_buffer[pixel]
            local_buffer[pixel[wins]] = tri[k[wins]]

    hit = np.nonzero(local_buffer >= 0)[0]
    tri = local_buffer[hit]
    pu, pv = hit % size + 0.5, hit // size + 0.5
    w0 = a0[tri] * pu + b0[tri] * pv + c0[tri]
    w1 = a1[tri] * pu + b1[tri] * pv + c1[tri]
    weights = np.clip(np.column_stack([w0, w1, 1.0 - w0 - w1]), 0.0, 1.0).astype(np.float32)
    face_buffer[hit] = visible[tri]
    return depth_buffer, face_buffer, weights


def _corner_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3, 3) unit normals at the corners of every face, for smooth shading.

    A corner takes the area-weighted mean normal of the faces around its vertex, unless
    that vertex lies on a crease (some face around it deviates from the mean by more
    than the crease angle): then the face's own normal, so that the edges of cubes,
    sponges and crystals stay sharp and their flat faces evenly lit.
    """
    tri = vertices[faces]
    area_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    face_normals = _unit(area_normals)
    corner_vertex = faces.reshape(-1)
    vertex_normals = _unit(
        np.column_stack(
            [
                np.bincount(
                    corner_vertex,
                    weights=np.repeat(area_normals[:, k], 3),
                    minlength=len(vertices),
                )
                for k in range(3)
            ]
        )
    )
    corners = vertex_normals[faces]
    agreement = np.einsum("fck,fk->fc", corners, face_normals).reshape(-1)
    least = np.ones(len(vertices))
    np.minimum.at(least, corner_vertex, agreement)
    smooth = (least >= np.cos(np.radians(_CREASE_DEG)))[faces]
    return np.where(smooth[:, :, None], corners, face_normals[:, None, :]).astype(np.float32)


def _unit(vectors: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length (zero rows stay zero)."""
    norm = np.linalg.norm(vectors, axis=1)
    return vectors / np.where(norm > 0, norm, 1.0)[:, None]


def _body_colours(n_bodies: int, core_count: int) -> np.ndarray:
    """(B, 3) base colours: the core colour, then ash grey with a little lightness jitter."""
    jitter = np.random.default_rng(20210607).uniform(-1.0, 1.0, n_bodies)
    colours = np.asarray(COATING_COLOUR)[None, :] * (1.0 + _LIGHTNESS_SPREAD * jitter[:, None])
    colours[:core_count] = CORE_COLOUR
    return np.clip(colours, 0.0, 1.0).astype(np.float32)


def _shade_view(
    screen: np.ndarray,
    faces: np.ndarray,
    face_body: np.ndarray,
    corner_normals: np.ndarray,
    colours: np.ndarray,
    basis: np.ndarray,
    centre: np.ndarray,
    half_width: float,
    resolution: int,
) -> np.ndarray:
    """Render one view to a (resolution, resolution, 3) RGB image in [0, 1].

    ``screen`` holds the vertices in view coordinates (``vertices @ basis.T``); the
    image spans ``centre ± half_width`` in the first two of them.
    """
    size = resolution * _SUPERSAMPLE
    scale = size / (2.0 * half_width)
    u = (screen[:, 0] - centre[0] + half_width) * scale
    v = (centre[1] + half_width - screen[:, 1]) * scale
    depth_buffer, face_buffer, weights = _rasterise(u, v, screen[:, 2], faces, size)

    image = np.ones((size * size, 3), dtype=np.float32)
    hit = np.nonzero(face_buffer >= 0)[0]
    if len(hit):
        face = face_buffer[hit]
        normal = _unit(
            weights[:, 0:1] * corner_normals[face, 0]
            + weights[:, 1:2] * corner_normals[face, 1]
            + weights[:, 2:3] * corner_normals[face, 2]
        )
        key = np.asarray(_KEY_DIRECTION) @ basis
        key = (key / np.linalg.norm(key)).astype(np.float32)
        light = (
            _AMBIENT
            + _KEY_LIGHT * np.clip(normal @ key, 0.0, None)
            + _FILL_LIGHT * np.clip(normal @ basis[2].astype(np.float32), 0.0, None)
        )
        depth = depth_buffer[hit]
        span = depth.max() - depth.min()
        cue = 1.0 - _DEPTH_CUE * (depth.max() - depth) / (span if span > 0 else 1.0)
        image[hit] = colours[face_body[face]] * (light * cue.astype(np.float32))[:, None]

    # Ink the outline of every particle: where the visible body changes between two
    # neighbouring pixels, darken the farther one (background counts as farthest).
    body = np.where(face_buffer >= 0, face_body[face_buffer], -1).reshape(size, size)
    zbuf = depth_buffer.reshape(size, size)
    edge = np.zeros((size, size), dtype=bool)
    for a, b in (
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
        ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
    ):
        differs = body[a] != body[b]
        a_farther = zbuf[a] < zbuf[b]
        edge[a] |= differs & a_farther
        edge[b] |= differs & ~a_farther
    image = image.reshape(size, size, 3)
    image[edge] *= _OUTLINE
    return image.reshape(resolution, _SUPERSAMPLE, resolution, _SUPERSAMPLE, 3).mean(axis=(1, 3))


def _nice_length(target: float) -> float:
    """The largest 1, 2 or 5 × 10^k not above ``target`` (a scale-bar length)."""
    decade = 10.0 ** np.floor(np.log10(target))
    return float(max(m for m in (1.0, 2.0, 5.0) if m * decade <= target) * decade)


def _draw_triad(ax: Axes, basis: np.ndarray) -> None:
    """A small x/y/z orientation glyph in the lower-left corner of ``ax``."""
    origin = (0.06, 0.07)
    for k, (name, colour) in enumerate((("x", "tab:red"), ("y", "tab:green"), ("z", "tab:blue"))):
        offset = _TRIAD_POINTS * basis[:2, k]
        ax.annotate(
            "",
            xy=origin,
            xycoords="axes fraction",
            xytext=offset,
            textcoords="offset points",
            arrowprops={
                "arrowstyle": "<|-",
                "color": colour,
                "lw": 1.2,
                "shrinkA": 0,
                "shrinkB": 0,
            },
        )
        ax.annotate(
            name,
            xy=origin,
            xycoords="axes fraction",
            xytext=1.4 * offset,
            textcoords="offset points",
            color=colour,
            fontsize=8,
            ha="center",
            va="center",
        )


def _check_picture_options(
    max_triangles: int, resolution: int, views: Sequence[tuple[float, float]]
) -> None:
    if max_triangles < 1:
        raise ValueError(f"max_triangles={max_triangles}: must be at least 1")
    if resolution < 16:
        raise ValueError(f"resolution={resolution}: must be at least 16 pixels")
    if not views:
        raise ValueError("views: give at least one (elevation, azimuth) pair")


def _render(
    soup: _Soup,
    n_bodies: int,
    core_count: int,
    path: str | Path,
    *,
    title: str | None,
    unit: str,
    views: Sequence[tuple[float, float]],
    resolution: int,
) -> None:
    """Shade the (already simplified) soup from every view and save the figure."""
    soup = _orient_outward(soup, n_bodies)
    # Every view is centred on the aggregate's outline; all share one scale.
    bases = [_view_basis(elevation, azimuth) for elevation, azimuth in views]
    screens = [soup.vertices @ basis.T for basis in bases]
    lows = [screen[:, :2].min(axis=0) for screen in screens]
    highs = [screen[:, :2].max(axis=0) for screen in screens]
    half_width = 0.52 * max(float((hi - lo).max()) for lo, hi in zip(lows, highs, strict=True))
    half_width = half_width if half_width > 0 else 1.0
    corner_normals = _corner_normals(soup.vertices, soup.faces)
    colours = _body_colours(n_bodies, core_count)

    n_coating = n_bodies - core_count
    fig = new_figure(5.6 * len(views), 6.2)
    axes = fig.subplots(1, len(views), squeeze=False)[0]
    bar = _nice_length(0.4 * half_width)
    for k, (ax, (elevation, azimuth)) in enumerate(zip(axes, views, strict=True)):
        centre = 0.5 * (lows[k] + highs[k])
        image = _shade_view(
            screens[k],
            soup.faces,
            soup.face_body,
            corner_normals,
            colours,
            bases[k],
            centre,
            half_width,
            resolution,
        )
        ax.imshow(
            image,
            extent=(
                centre[0] - half_width,
                centre[0] + half_width,
                centre[1] - half_width,
                centre[1] + half_width,
            ),
            interpolation="antialiased",
        )
        ax.set_xlim(centre[0] - half_width, centre[0] + half_width)
        ax.set_ylim(centre[1] - (1.0 + _LEGEND_STRIP) * half_width, centre[1] + half_width)
        ax.set_axis_off()
        ax.set_title(f"elevation {elevation:g}°, azimuth {azimuth:g}°", fontsize=9)
        ax.add_artist(
            AnchoredSizeBar(
                ax.transData,
                bar,
                f"{bar:g} {unit}".strip(),
                loc="lower right",
                frameon=False,
                size_vertical=half_width * 0.012,
                pad=0.6,
                sep=4,
            )
        )
        _draw_triad(ax, bases[k])
    fig.suptitle(title if title is not None else f"aggregate: {n_coating} coating particles")
    handles = [Patch(color=CORE_COLOUR, label="core")] if core_count else []
    if n_coating:
        handles.append(Patch(color=COATING_COLOUR, label=f"coating particles ({n_coating})"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False)
    save_figure(fig, path)


def plot_aggregate(
    meshes: Sequence[trimesh.Trimesh],
    path: str | Path,
    *,
    title: str | None = None,
    core_count: int = 1,
    max_triangles: int = 200_000,
    unit: str = "",
    views: Sequence[tuple[float, float]] = DEFAULT_VIEWS,
    resolution: int = 800,
) -> None:
    """Write a shaded picture of meshes in world position, seen from one or more sides.

    For an :class:`~scarlet.placements.Aggregate` prefer :func:`plot_placements`, which
    simplifies each shape once instead of every placed copy and is several times faster
    for big aggregates of finely meshed shapes.

    Parameters
    ----------
    meshes
        Closed meshes in world position (e.g. from
        :func:`scarlet.shapes.placed_meshes.placed_meshes`), core(s) first. Inside-out
        bodies are re-oriented; the back faces of each body are culled, so an open mesh
        shows holes where its inside would be seen.
    path
        Output image (format from the suffix, normally ``.png``), written atomically.
    title
        Figure title; by default the number of coating particles.
    core_count
        How many of the leading meshes are core (drawn in :data:`CORE_COLOUR`; the rest
        in ash grey, :data:`COATING_COLOUR`).
    max_triangles
        Face budget for display: above it the meshes are simplified by vertex clustering
        (cell of one output pixel, enlarged until the budget is met).
    unit
        Length unit of the mesh coordinates, shown on the scale bar (e.g. ``"µm"``, see
        :func:`~scarlet.plotting.figure.length_unit_label`).
    views
        (elevation, azimuth) in degrees of each panel, matplotlib's 3-D convention
        (z up). The default shows the aggregate from two opposite sides.
    resolution
        Width and height of each panel's image in pixels (rendered at twice that and
        averaged down, for smooth edges).

    Raises
    ------
    ValueError
        If there is nothing to draw, a vertex is not finite, or an option is out of
        range.
    ScarletError
        If the suffix of ``path`` names no image format matplotlib can write.
    """
    if not meshes:
        raise ValueError("plot_aggregate needs at least one mesh")
    if not 0 <= core_count <= len(meshes):
        raise ValueError(f"core_count={core_count} is not between 0 and {len(meshes)}")
    _check_picture_options(max_triangles, resolution, views)
    soup = _gather(meshes)
    if len(soup.faces) == 0:
        raise ValueError("plot_aggregate: the meshes have no triangles")
    # A lower bound of the framing radius (exact for a ball): the first clustering cell
    # is then at most one pixel.
    diagonal = float(np.linalg.norm(np.ptp(soup.vertices, axis=0)))
    pixel = (diagonal / np.sqrt(3.0) if diagonal > 0 else 1.0) / resolution
    soup = _simplify(soup, pixel, max_triangles)
    _render(
        soup,
        len(meshes),
        core_count,
        path,
        title=title,
        unit=unit,
        views=views,
        resolution=resolution,
    )


def _placement_soup(
    aggregate: Aggregate, shapes: Mapping[ShapeSpec, Shape], pixel: float, max_triangles: int
) -> _Soup:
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
        base[key] = _Soup(
            np.asarray(mesh.vertices, dtype=float),
            np.asarray(mesh.faces, dtype=np.int64),
            zeros,
            np.zeros(len(mesh.faces), dtype=np.int64),
        )
        finest[key] = max(placements[i].scale for i in members)
    cell_pixels = 1.0
    while True:
        simplified = {k: _cluster_vertices(base[k], cell_pixels * pixel / finest[k]) for k in base}
        total = sum(len(simplified[k].faces) * len(groups[k]) for k in groups)
        if total <= max_triangles:
            break
        cell_pixels *= max(1.05 * np.sqrt(total / max_triangles), 1.05)

    parts: list[_Soup] = []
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
            _Soup(
                world.reshape(-1, 3),
                (part.faces[None, :, :] + copies[:, None, None]).reshape(-1, 3),
                np.repeat(body, n_vertices),
                np.repeat(body, n_faces),
            )
        )
        offset += n_vertices * len(members)
    return _Soup(*(np.concatenate(arrays) for arrays in zip(*parts, strict=True)))


def plot_placements(
    aggregate: Aggregate,
    shapes: Mapping[ShapeSpec, Shape],
    path: str | Path,
    *,
    title: str | None = None,
    max_triangles: int = 200_000,
    unit: str = "",
    views: Sequence[tuple[float, float]] = DEFAULT_VIEWS,
    resolution: int = 800,
) -> None:
    """Write a shaded picture of an aggregate from its placement record.

    The same picture as :func:`plot_aggregate` of the placed meshes (core in
    :data:`CORE_COLOUR`, coating in ash grey), but each shape is simplified once per
    size class and the copies are transformed in bulk, so the cost follows the pixels
    drawn rather than the triangles of the shape files.

    Parameters
    ----------
    aggregate
        The core and its coating particles.
    shapes
        The loaded shape of every :class:`~scarlet.placements.ShapeSpec` the aggregate
        uses (as for :func:`scarlet.shapes.placed_meshes.placed_meshes`).
    path, title, max_triangles, unit, views, resolution
        As for :func:`plot_aggregate`.

    Raises
    ------
    ValueError
        If a shape of the aggregate is missing from ``shapes`` or an option is out of
        range.
    ScarletError
        If the suffix of ``path`` names no image format matplotlib can write.
    """
    _check_picture_options(max_triangles, resolution, views)
    missing = [spec.label for spec in aggregate.shapes() if spec not in shapes]
    if missing:
        raise ValueError(f"plot_placements: no loaded shape for {', '.join(missing)}")
    placements = aggregate.placements
    reach = np.array([shapes[p.shape].radius * p.scale for p in placements])
    positions = np.stack([p.translation for p in placements])
    centre = 0.5 * (
        (positions - reach[:, None]).min(axis=0) + (positions + reach[:, None]).max(axis=0)
    )
    radius = float((np.linalg.norm(positions - centre, axis=1) + reach).max())
    soup = _placement_soup(aggregate, shapes, 2.0 * radius / resolution, max_triangles)
    _render(
        soup,
        len(placements),
        1,
        path,
        title=title,
        unit=unit,
        views=views,
        resolution=resolution,
    )

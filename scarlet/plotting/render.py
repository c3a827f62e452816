"""The shaded picture of an aggregate, seen from one or more sides.

The picture is not drawn with ``mplot3d`` (which sorts whole polygons, is slow, and gets
the depth order of interlocking particles wrong) but rasterised with a vectorised
z-buffer (:mod:`scarlet.plotting.raster`) and laid out pixel for pixel on a page
(:mod:`scarlet.plotting.page`) with a heading, an axis triad and a scale bar per view and
a legend of the colours.
Above ``max_triangles`` faces the meshes are simplified (:mod:`scarlet.plotting.soup`):
:func:`plot_placements` once per shape and size class, :func:`plot_aggregate` on the
placed meshes themselves.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from scarlet.plotting.images import image_format
from scarlet.plotting.page import Panel, write_page
from scarlet.plotting.raster import (
    COATING_COLOUR,
    CORE_COLOUR,
    body_colours,
    corner_normals,
    shade_view,
    to_view,
    view_basis,
)
from scarlet.plotting.soup import Soup, gather, orient_outward, placement_soup, simplify

if TYPE_CHECKING:
    from scarlet.placements import Aggregate, ShapeSpec
    from scarlet.shapes.shape import Shape

DEFAULT_VIEWS = ((25.0, -60.0), (-25.0, 120.0))
"""(elevation, azimuth) in degrees of the default views: a front-oblique view and the
view from the diametrically opposite side, so that the whole surface is seen."""


def _nice_length(target: float) -> float:
    """The largest 1, 2 or 5 × 10^k not above ``target`` (a scale-bar length)."""
    decade = 10.0 ** np.floor(np.log10(target))
    return float(max(m for m in (1.0, 2.0, 5.0) if m * decade <= target) * decade)


def _check_picture_options(
    path: str | Path, max_triangles: int, resolution: int, views: Sequence[tuple[float, float]]
) -> None:
    image_format(path)
    if max_triangles < 1:
        raise ValueError(f"max_triangles={max_triangles}: must be at least 1")
    if resolution < 16:
        raise ValueError(f"resolution={resolution}: must be at least 16 pixels")
    if not views:
        raise ValueError("views: give at least one (elevation, azimuth) pair")


def _render(
    soup: Soup,
    n_bodies: int,
    core_count: int,
    path: str | Path,
    *,
    title: str | None,
    unit: str,
    views: Sequence[tuple[float, float]],
    resolution: int,
) -> None:
    """Shade the (already simplified) soup from every view and write the page."""
    soup = orient_outward(soup, n_bodies)
    # Every view is centred on the aggregate's outline; all share one scale.
    bases = [view_basis(elevation, azimuth) for elevation, azimuth in views]
    screens = [to_view(soup.vertices, basis) for basis in bases]
    lows = [screen[:, :2].min(axis=0) for screen in screens]
    highs = [screen[:, :2].max(axis=0) for screen in screens]
    half_width = 0.52 * max(float((hi - lo).max()) for lo, hi in zip(lows, highs, strict=True))
    half_width = half_width if half_width > 0 else 1.0
    normals = corner_normals(soup.vertices, soup.faces)
    colours = body_colours(n_bodies, core_count)

    bar = _nice_length(0.4 * half_width)
    panels = [
        Panel(
            shade_view(
                screens[k],
                soup.faces,
                soup.face_body,
                normals,
                colours,
                bases[k],
                0.5 * (lows[k] + highs[k]),
                half_width,
                resolution,
            ),
            f"elevation {elevation:g}°, azimuth {azimuth:g}°",
            bar * resolution / (2.0 * half_width),
            f"{bar:g} {unit}".strip(),
            bases[k][:2],
        )
        for k, (elevation, azimuth) in enumerate(views)
    ]
    n_coating = n_bodies - core_count
    legend = [(CORE_COLOUR, "core")] if core_count else []
    if n_coating:
        legend.append((COATING_COLOUR, f"coating particles ({n_coating})"))
    write_page(
        path,
        panels,
        title if title is not None else f"aggregate: {n_coating} coating particles",
        legend,
    )


def plot_aggregate(
    meshes: Sequence[trimesh.Trimesh],
    path: str | Path,
    *,
    title: str | None = None,
    core_count: int = 1,
    max_triangles: int = 200_000,
    unit: str = "",
    views: Sequence[tuple[float, float]] = DEFAULT_VIEWS,
    resolution: int = 700,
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
        Output image (format from the suffix, normally ``.png``; any raster format
        Pillow writes), written atomically.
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
        :func:`~scarlet.config.units.length_unit_label`).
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
        If the suffix of ``path`` names no image format Pillow writes.
    """
    if not meshes:
        raise ValueError("plot_aggregate needs at least one mesh")
    if not 0 <= core_count <= len(meshes):
        raise ValueError(f"core_count={core_count} is not between 0 and {len(meshes)}")
    _check_picture_options(path, max_triangles, resolution, views)
    soup = gather(meshes)
    if len(soup.faces) == 0:
        raise ValueError("plot_aggregate: the meshes have no triangles")
    # A lower bound of the framing radius (exact for a ball): the first clustering cell
    # is then at most one pixel.
    diagonal = float(np.linalg.norm(np.ptp(soup.vertices, axis=0)))
    pixel = (diagonal / np.sqrt(3.0) if diagonal > 0 else 1.0) / resolution
    soup = simplify(soup, pixel, max_triangles)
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


def plot_placements(
    aggregate: Aggregate,
    shapes: Mapping[ShapeSpec, Shape],
    path: str | Path,
    *,
    title: str | None = None,
    max_triangles: int = 200_000,
    unit: str = "",
    views: Sequence[tuple[float, float]] = DEFAULT_VIEWS,
    resolution: int = 700,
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
        If the suffix of ``path`` names no image format Pillow writes.
    """
    _check_picture_options(path, max_triangles, resolution, views)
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
    soup = placement_soup(aggregate, shapes, 2.0 * radius / resolution, max_triangles)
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

"""The page of an aggregate's picture: its views side by side with their labels (Pillow).

The shaded views (:mod:`scarlet.plotting.raster`) are placed pixel for pixel, one panel
per view, under a title; each panel has its heading above, and below it an axis triad
(lower left) and a scale bar with its length (lower right); a legend of the colours runs
along the bottom. Text is set in DejaVu Sans (the font of the charts, shipped with
matplotlib), the triad is drawn four times over and averaged down so that its slanted
strokes are smooth. The page is composed with Pillow rather than on a matplotlib figure:
no resampling of the views, and none of matplotlib's import and layout time, which made
up half of the picture's cost.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from scarlet.plotting.images import font, image_format, save_image

AXIS_COLOURS = ((214, 39, 40), (44, 160, 44), (31, 119, 180))
"""RGB of the triad's x, y and z arrows (matplotlib's tab:red, tab:green, tab:blue)."""

_REFERENCE_PANEL = 700  # panel width at which the type sizes below hold, in pixels
_TITLE_PX = 25
_HEADING_PX = 19
_LABEL_PX = 20
_TRIAD_LABEL_PX = 16
_TRIAD_PX = 38  # arrow length
_MARGIN_PX = 24
_STRIP_PX = 96  # room below each view for the triad and the scale bar
_SUPERSAMPLE = 4  # of the triad
_INK = (0, 0, 0)
_TEXT = (25, 25, 25)


@dataclass(frozen=True)
class Panel:
    """One view of the page.

    Attributes
    ----------
    image
        (n, n, 3) RGB in [0, 1], the shaded view (:func:`scarlet.plotting.raster.shade_view`).
    heading
        The text above it.
    bar_pixels
        Length of the scale bar in pixels of ``image``.
    bar_label
        The text under the scale bar (its length and unit).
    axes
        (2, 3) screen components (right, up) of the world's x, y and z axes: the first two
        rows of the view's basis.
    """

    image: np.ndarray
    heading: str
    bar_pixels: float
    bar_label: str
    axes: np.ndarray


def write_page(
    path: str | Path,
    panels: Sequence[Panel],
    title: str,
    legend: Sequence[tuple[tuple[float, float, float], str]],
) -> None:
    """Compose the views with their labels and write the picture to ``path`` atomically.

    Parameters
    ----------
    path
        The picture file; its suffix names the format (``.png`` normally; any format
        Pillow writes).
    panels
        The views, left to right, all of the same size.
    title
        The text across the top.
    legend
        (RGB in [0, 1], label) of each colour shown, in order.

    Raises
    ------
    ScarletError
        If the suffix names no format Pillow writes (checked before anything is drawn).
    """
    image_format(path)
    save_image(compose(panels, title, legend), path)


def compose(
    panels: Sequence[Panel],
    title: str,
    legend: Sequence[tuple[tuple[float, float, float], str]],
) -> Image.Image:
    """The page as an RGB image (see :func:`write_page`)."""
    if not panels:
        raise ValueError("compose: give at least one panel")
    n = panels[0].image.shape[0]
    scale = max(n / _REFERENCE_PANEL, 0.35)

    def px(length: float) -> int:
        return max(round(length * scale), 1)

    margin, strip = px(_MARGIN_PX), px(_STRIP_PX)
    title_px, heading_px = px(_TITLE_PX), px(_HEADING_PX)
    title_band, heading_band, legend_band = 2 * title_px, 2 * heading_px, 2 * px(_LABEL_PX)
    width = len(panels) * n + (len(panels) + 1) * margin
    height = title_band + heading_band + n + strip + legend_band
    page = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(page)
    draw.text((width / 2, title_band / 2), title, fill=_TEXT, font=font(title_px), anchor="mm")
    top = title_band + heading_band
    for k, panel in enumerate(panels):
        left = margin + k * (n + margin)
        pixels = np.clip(panel.image * 255.0 + 0.5, 0.0, 255.0).astype(np.uint8)
        page.paste(Image.fromarray(pixels), (left, top))
        draw.text(
            (left + n / 2, title_band + heading_band / 2),
            panel.heading,
            fill=_TEXT,
            font=font(heading_px),
            anchor="mm",
        )
        _scale_bar(draw, panel, right=left + n - px(8), top=top + n + px(16), scale=scale)
        page.paste(_triad(panel.axes, scale, strip), (left, top + n))
    _legend(draw, legend, centre=width / 2, middle=height - legend_band / 2, scale=scale)
    return page


def _scale_bar(draw: ImageDraw.ImageDraw, panel: Panel, right: int, top: int, scale: float) -> None:
    """The scale bar, right-aligned at ``right``, and its label centred under it."""
    length = round(panel.bar_pixels)
    thickness = max(round(5 * scale), 2)
    draw.rectangle((right - length, top, right - 1, top + thickness - 1), fill=_INK)
    draw.text(
        (right - length / 2, top + thickness + round(6 * scale)),
        panel.bar_label,
        fill=_TEXT,
        font=font(max(round(_LABEL_PX * scale), 6)),
        anchor="mt",
    )


def _triad(axes: np.ndarray, scale: float, strip: int) -> Image.Image:
    """The x/y/z glyph on a white tile as high as the strip under a view.

    The arrows start at a point near the tile's lower left and show the world's axes as
    seen in the view, each labelled beyond its tip. Drawn at :data:`_SUPERSAMPLE` times
    the size and reduced (a box filter), so that the slanted strokes and arrowheads are
    smooth.
    """
    s = _SUPERSAMPLE
    arrow = _TRIAD_PX * scale * s
    reach = 1.45 * arrow + _TRIAD_LABEL_PX * scale * s
    tile = Image.new("RGB", (round(2 * reach), strip * s), "white")
    draw = ImageDraw.Draw(tile)
    origin = np.array([reach, strip * s - 0.45 * reach])
    stroke = max(round(2.4 * scale * s), s)
    head_length, head_width = 9.0 * scale * s, 3.6 * scale * s
    label_font = font(max(round(_TRIAD_LABEL_PX * scale), 6) * s)
    screen = np.asarray(axes, dtype=float)[:2] * np.array([[1.0], [-1.0]])  # right, down
    for k in range(3):
        direction = screen[:, k]
        length = float(np.hypot(*direction))
        tip = origin + arrow * direction
        if length * arrow > head_length:
            unit = direction / length
            normal = np.array([-unit[1], unit[0]])
            base = tip - head_length * unit
            draw.line([tuple(origin), tuple(base)], fill=AXIS_COLOURS[k], width=stroke)
            draw.polygon(
                [tuple(tip), tuple(base + head_width * normal), tuple(base - head_width * normal)],
                fill=AXIS_COLOURS[k],
            )
        label = origin + 1.45 * arrow * direction
        draw.text(tuple(label), "xyz"[k], fill=AXIS_COLOURS[k], font=label_font, anchor="mm")
    return tile.reduce(s)


def _legend(
    draw: ImageDraw.ImageDraw,
    entries: Sequence[tuple[tuple[float, float, float], str]],
    centre: float,
    middle: float,
    scale: float,
) -> None:
    """Colour patches with their labels, in one row centred at ``centre``."""
    label_font = font(max(round(_LABEL_PX * scale), 6))
    patch_w, patch_h = round(40 * scale), round(16 * scale)
    gap, spacing = round(12 * scale), round(36 * scale)
    widths = [patch_w + gap + draw.textlength(label, font=label_font) for _, label in entries]
    x = centre - (sum(widths) + spacing * (len(entries) - 1)) / 2
    for (colour, label), entry_width in zip(entries, widths, strict=True):
        rgb = tuple(round(255 * c) for c in colour)
        draw.rectangle((x, middle - patch_h / 2, x + patch_w, middle + patch_h / 2), fill=rgb)
        draw.text((x + patch_w + gap, middle), label, fill=_TEXT, font=label_font, anchor="lm")
        x += entry_width + spacing

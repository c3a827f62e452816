"""Line charts of panels stacked over one x axis, drawn with Pillow (no matplotlib).

A build's ``porosity.png`` is drawn here rather than with matplotlib: a build then never
loads matplotlib, whose import and layout cost half a second, four times the chart's own
drawing. The look follows the other charts (:mod:`scarlet.plotting.charts`): the same
150-dpi sizes, DejaVu Sans, matplotlib's tab colours, outward ticks at round values
(steps of 1, 2, 2.5 or 5 × 10^k), a light grid, tick labels on the bottom panel only.
Everything is drawn at twice the size and reduced, so lines and text are antialiased.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from scarlet.plotting.images import font, image_format, save_image

DPI = 150
"""Pixels per inch of the chart (as :data:`scarlet.plotting.figure.DPI`)."""

MARKERS_UP_TO = 40
"""Curves of at most this many points are drawn with a marker at each point."""

_SUPERSAMPLE = 2
_TEXT = (25, 25, 25)
_NOTE = (89, 89, 89)
_INK = (0, 0, 0)
_GRID = (231, 231, 231)
_POINT = DPI / 72.0  # pixels per typographic point
_TICK = 3.5  # tick length, points
_PAD = 3.5  # between a tick and its label, points


@dataclass(frozen=True)
class LinePanel:
    """One panel of a chart: a curve and its y axis.

    Attributes
    ----------
    y
        The curve's values, one per x.
    colour
        Its RGB colour (0–255).
    label
        The y axis label.
    limits
        Fixed (low, high) of the y axis, or ``None`` for the data's range and 5 % more
        on each side.
    corner
        Text above the panel's top right corner ("" for none).
    """

    y: np.ndarray
    colour: tuple[int, int, int]
    label: str
    limits: tuple[float, float] | None = None
    corner: str = ""


def nice_ticks(
    low: float, high: float, most: int = 8, *, integer: bool = False
) -> tuple[np.ndarray, int]:
    """Round tick values within [low, high] and the decimals that print them.

    Parameters
    ----------
    low, high
        The axis range.
    most
        The most intervals between ticks over the range.
    integer
        Whole-number steps only (an axis that counts things).

    Returns
    -------
    ticks, decimals
        The ticks: the multiples within the range of the smallest step of 1, 2, 2.5 or
        5 × 10^k (1, 2 or 5 × 10^k and at least 1 when ``integer``) that needs at most
        ``most`` intervals; and the decimals that print the step exactly.
    """
    span = high - low if high > low else 1.0
    raw = span / most
    magnitude = 10.0 ** math.floor(math.log10(raw))
    multiples = (1.0, 2.0, 5.0, 10.0) if integer else (1.0, 2.0, 2.5, 5.0, 10.0)
    step = next(m * magnitude for m in multiples if m * magnitude >= raw * (1 - 1e-9))
    if integer:
        step = max(step, 1.0)
    first = math.ceil(low / step - 1e-9)
    last = math.floor(high / step + 1e-9)
    ticks = np.arange(first, last + 1) * step
    decimals = next(d for d in range(10) if abs(round(step, d) - step) <= 1e-9 * step)
    return ticks, decimals


def tick_label(value: float, decimals: int) -> str:
    """``value`` with ``decimals`` decimals and a true minus sign (no "−0")."""
    text = f"{value:.{decimals}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")
    return text.replace("-", "\N{MINUS SIGN}")


@dataclass(frozen=True)
class _Box:
    """A panel's axes box on the canvas (pixels) and the data range it shows."""

    left: float
    right: float
    top: float
    bottom: float
    x_limits: tuple[float, float]
    y_limits: tuple[float, float]
    x_log: bool = False

    def u(self, x: np.ndarray) -> np.ndarray:
        low, high = self.x_limits
        if self.x_log:
            x, low, high = np.log10(x), math.log10(low), math.log10(high)
        return self.left + (x - low) / (high - low) * (self.right - self.left)

    def v(self, y: np.ndarray) -> np.ndarray:
        low, high = self.y_limits
        return self.bottom - (y - low) / (high - low) * (self.bottom - self.top)


def draw_line_chart(
    path: str | Path,
    x: np.ndarray,
    panels: Sequence[LinePanel],
    *,
    x_limits: tuple[float, float],
    x_label: str,
    title: str | None = None,
    note: str = "",
    x_log: bool = False,
    connect: bool = True,
    width_in: float = 7.0,
    panel_in: float = 2.4,
) -> None:
    """Write a chart of ``panels`` stacked over the shared axis ``x`` to ``path``.

    Parameters
    ----------
    path
        The picture file (PNG normally; any raster format Pillow writes), written
        atomically.
    x
        The x of every curve (integer ticks: the x axis counts things).
    panels
        The panels, top to bottom.
    x_limits, x_label
        The x axis's range and label (the label under the bottom panel).
    title
        Text across the top.
    note
        Text in the middle of the top panel (e.g. why it is empty).
    x_log
        A logarithmic x axis (ticks at the powers of ten; ``x_limits`` positive).
    connect
        Join the points by lines; otherwise each point is a marker of its own.
    width_in, panel_in
        Width of the chart and height of each panel's share, in inches (the chart is
        3 inches plus ``panel_in`` per panel high).

    Raises
    ------
    ScarletError
        If the suffix of ``path`` names no format Pillow writes.
    """
    image_format(path)
    scale = DPI * _SUPERSAMPLE  # canvas pixels per inch
    width, height = round(width_in * scale), round((3.0 + panel_in * len(panels)) * scale)
    left, right = round(1.0 * scale), width - round(0.25 * scale)
    top = round((0.75 if title else 0.4) * scale)
    bottom, gap = height - round(0.6 * scale), round(0.2 * scale)
    box_height = (bottom - top - gap * (len(panels) - 1)) / len(panels)
    canvas = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(canvas)
    pt = _POINT * _SUPERSAMPLE  # canvas pixels per point
    if title:
        draw.text((width / 2, top / 2), title, fill=_TEXT, font=font(round(12 * pt)), anchor="mm")
    if x_log:
        decades = np.arange(
            math.ceil(math.log10(x_limits[0])), math.floor(math.log10(x_limits[1])) + 1
        )
        x_ticks, x_decimals = 10.0**decades, 0
    else:
        x_ticks, x_decimals = nice_ticks(*x_limits, most=9, integer=True)
    for k, panel in enumerate(panels):
        box_top = top + k * (box_height + gap)
        box = _Box(
            left,
            right,
            box_top,
            box_top + box_height,
            x_limits,
            panel.limits or _data_limits(panel.y),
            x_log,
        )
        _draw_panel(canvas, box, x, panel, x_ticks, connect)
        if k == 0 and note:
            draw.multiline_text(
                ((left + right) / 2, box.top + box_height / 2),
                note,
                fill=_NOTE,
                font=font(round(10 * pt)),
                anchor="mm",
                align="center",
            )
    label_font = font(round(10 * pt))
    under = bottom + _TICK * pt + _PAD * pt
    for value, u in zip(x_ticks, box.u(x_ticks), strict=True):
        draw.text(
            (u, under), tick_label(value, x_decimals), fill=_TEXT, font=label_font, anchor="mt"
        )
    draw.text(
        ((left + right) / 2, under + 14 * pt), x_label, fill=_TEXT, font=label_font, anchor="mt"
    )
    save_image(canvas.reduce(_SUPERSAMPLE), path)


def _draw_panel(
    canvas: Image.Image,
    box: _Box,
    x: np.ndarray,
    panel: LinePanel,
    x_ticks: np.ndarray,
    connect: bool,
) -> None:
    """Grid, curve, frame, y ticks and labels of one panel; x ticks without labels."""
    draw = ImageDraw.Draw(canvas)
    pt = _POINT * _SUPERSAMPLE
    thin, tick = max(round(0.8 * pt), 1), _TICK * pt
    label_font = font(round(10 * pt))
    y_ticks, y_decimals = nice_ticks(*box.y_limits, most=6)
    for u in box.u(x_ticks):
        draw.line([(u, box.top), (u, box.bottom)], fill=_GRID, width=thin)
    for v in box.v(y_ticks):
        draw.line([(box.left, v), (box.right, v)], fill=_GRID, width=thin)
    for run in _finite_runs(x, panel.y):
        points = list(zip(box.u(x[run]).tolist(), box.v(panel.y[run]).tolist(), strict=True))
        if connect:
            draw.line(points, fill=panel.colour, width=round(1.4 * pt), joint="curve")
        if not connect or len(x) <= MARKERS_UP_TO:
            r = 1.5 * pt
            for u, v in points:
                draw.ellipse((u - r, v - r, u + r, v + r), fill=panel.colour)
    draw.rectangle((box.left, box.top, box.right, box.bottom), outline=_INK, width=thin)
    labels = [tick_label(value, y_decimals) for value in y_ticks]
    for text, v in zip(labels, box.v(y_ticks), strict=True):
        draw.line([(box.left - tick, v), (box.left, v)], fill=_INK, width=thin)
        draw.text((box.left - tick - _PAD * pt, v), text, fill=_TEXT, font=label_font, anchor="rm")
    for u in box.u(x_ticks):
        draw.line([(u, box.bottom), (u, box.bottom + tick)], fill=_INK, width=thin)
    widest = max((draw.textlength(text, font=label_font) for text in labels), default=0.0)
    _vertical_text(
        canvas,
        panel.label,
        label_font,
        right_edge=box.left - tick - 2 * _PAD * pt - widest,
        middle=(box.top + box.bottom) / 2,
    )
    if panel.corner:
        draw.text(
            (box.right, box.top - 3 * pt),
            panel.corner,
            fill=_TEXT,
            font=font(round(9 * pt)),
            anchor="rd",
        )


def _finite_runs(x: np.ndarray, y: np.ndarray) -> list[slice]:
    """The stretches of consecutive points where x and y are finite (a curve breaks at NaN)."""
    finite = np.isfinite(x) & np.isfinite(y)
    edges = np.flatnonzero(np.diff(np.r_[False, finite, False].astype(np.int8)))
    return [slice(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _data_limits(y: np.ndarray) -> tuple[float, float]:
    """The range of ``y`` and 5 % of it more on each side (a unit around a constant)."""
    finite = y[np.isfinite(y)]
    if len(finite) == 0:
        return 0.0, 1.0
    low, high = float(finite.min()), float(finite.max())
    margin = 0.05 * (high - low) if high > low else max(0.05 * abs(low), 0.5)
    return low - margin, high + margin


def _vertical_text(
    canvas: Image.Image,
    text: str,
    font_: ImageFont.FreeTypeFont,
    right_edge: float,
    middle: float,
) -> None:
    """``text`` turned a quarter left, its right edge at ``right_edge``, centred on ``middle``."""
    draw = ImageDraw.Draw(canvas)
    left, top, right, bottom = draw.textbbox((0, 0), text, font=font_)
    tile = Image.new("L", (right - left + 2, bottom - top + 2), 0)
    ImageDraw.Draw(tile).text((1 - left, 1 - top), text, fill=255, font=font_)
    tile = tile.rotate(90, expand=True)
    ink = Image.new("RGB", tile.size, _TEXT)
    canvas.paste(ink, (round(right_edge - tile.width), round(middle - tile.height / 2)), tile)

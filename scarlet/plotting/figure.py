"""Figures on the Agg canvas, saved atomically: where every plot is created and written.

Everything is drawn with matplotlib's object-oriented API on the Agg canvas, so no
display is needed and the caller's pyplot state (or backend) is never touched. Every
file is written through :func:`scarlet.files.atomic.atomic_path`; the format follows the
file suffix (PNG for ``.png``).
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from scarlet.errors import ScarletError
from scarlet.files import atomic

DPI = 150
"""Resolution of every figure written by scarlet, in dots per inch."""

PNG_COMPRESSION = 1
"""zlib level of the PNG files: level 1 encodes the demo's pictures 2.4 times faster than
Pillow's default 6, for files about a sixth larger (the same pixels)."""


def new_figure(width: float, height: float, *, constrained: bool = True) -> Figure:
    """A figure of ``width`` × ``height`` inches on the Agg canvas (no pyplot, no display).

    Laid out by matplotlib's constrained layout, unless ``constrained`` is false: then
    the caller places the axes (:func:`set_margins`), which saves the layout's text
    measurements (about a tenth of a second a figure).
    """
    return Figure(figsize=(width, height), dpi=DPI, layout="constrained" if constrained else None)


def set_margins(
    fig: Figure, *, left: float, right: float, top: float, bottom: float, gap: float
) -> None:
    """Place the axes of ``fig``, one above the other, by margins and the gaps between them.

    All lengths in inches.
    """
    width, height = fig.get_size_inches()
    rows = len(fig.axes)
    panel = (height - top - bottom - (rows - 1) * gap) / rows
    fig.subplots_adjust(
        left=left / width,
        right=1.0 - right / width,
        top=1.0 - top / height,
        bottom=bottom / height,
        hspace=gap / panel,
    )


def save_figure(fig: Figure, path: str | Path) -> None:
    """Write ``fig`` to ``path`` atomically, in the format named by its suffix."""
    target = Path(path)
    fmt = target.suffix.lstrip(".").lower() or "png"
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise ScarletError(
            f"{target}: cannot write a figure as {fmt!r}; use one of "
            + ", ".join(f".{ext}" for ext in sorted(supported))
        )
    with atomic.atomic_path(target) as tmp:
        png = {"pil_kwargs": {"compress_level": PNG_COMPRESSION}} if fmt == "png" else {}
        fig.savefig(tmp, format=fmt, dpi=DPI, facecolor="white", **png)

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
from scarlet.plotting.images import PNG_COMPRESSION

DPI = 150
"""Resolution of every figure written by scarlet, in dots per inch."""


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` × ``height`` inches on the Agg canvas (no pyplot, no display)."""
    return Figure(figsize=(width, height), dpi=DPI, layout="constrained")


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

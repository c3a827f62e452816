"""Raster image files of the pictures and charts: format, font and atomic writing (Pillow).

The pictures (:mod:`scarlet.plotting.page`) and the build's chart
(:mod:`scarlet.plotting.line_chart`) are drawn with Pillow; the other charts with
matplotlib (:mod:`scarlet.plotting.figure`), which writes its PNG files at the same zlib
level.
"""

from __future__ import annotations

from functools import cache
from importlib.util import find_spec
from pathlib import Path

from PIL import Image, ImageFont

from scarlet.errors import ScarletError
from scarlet.files import atomic

PNG_COMPRESSION = 1
"""zlib level of the PNG files: level 1 encodes the pictures about 2.4 times faster than
Pillow's default 6, for files about a sixth larger (the same pixels)."""


def image_format(path: str | Path) -> str:
    """The Pillow format that the suffix of ``path`` names.

    Raises
    ------
    ScarletError
        If Pillow writes no image format of that suffix.
    """
    suffix = Path(path).suffix.lower() or ".png"
    # The common formats first (loading all of Pillow's plugins takes a tenth of a second).
    Image.preinit()
    if Image.EXTENSION.get(suffix) not in Image.SAVE:
        Image.init()
    formats = {ext: fmt for ext, fmt in Image.EXTENSION.items() if fmt in Image.SAVE}
    if suffix not in formats:
        raise ScarletError(
            f"{path}: cannot write a figure as {suffix.lstrip('.')!r}; use one of "
            + ", ".join(sorted(formats))
        )
    return formats[suffix]


def save_image(image: Image.Image, path: str | Path) -> None:
    """Write ``image`` to ``path`` atomically, in the format its suffix names.

    Raises
    ------
    ScarletError
        If the suffix names no format Pillow writes.
    """
    fmt = image_format(path)
    options = {"compress_level": PNG_COMPRESSION} if fmt == "PNG" else {}
    with atomic.atomic_path(path) as tmp:
        image.save(tmp, format=fmt, **options)


@cache
def font(size: int) -> ImageFont.FreeTypeFont:
    """DejaVu Sans at ``size`` pixels, from matplotlib's fonts (found without importing it).

    The charts' font, so that the pictures and the charts are set alike.
    """
    spec = find_spec("matplotlib")
    folder = Path(next(iter(spec.submodule_search_locations)))
    return ImageFont.truetype(str(folder / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"), size)

"""The picture's page: views placed pixel for pixel, scale bar, triad, legend, formats."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from scarlet.errors import ScarletError
from scarlet.plotting import images, page
from scarlet.plotting.raster import CORE_COLOUR, view_basis

GREY = 0.5


def panel(n: int = 120, bar_pixels: float = 40.0, elevation: float = 0.0) -> page.Panel:
    image = np.full((n, n, 3), GREY, dtype=np.float32)
    image[n // 4 : n // 2, n // 4 : n // 2] = (0.9, 0.9, 0.1)  # a mark to find it by
    return page.Panel(image, "a view", bar_pixels, "10 µm", view_basis(elevation, 0.0)[:2])


def rgb(picture: Image.Image) -> np.ndarray:
    return np.asarray(picture.convert("RGB")).astype(int)


def test_the_views_are_placed_pixel_for_pixel_side_by_side():
    views = [panel(), panel()]
    pixels = rgb(page.compose(views, "title", [(CORE_COLOUR, "core")]))
    # Both panels appear unscaled: the exact 120 × 120 block of each, left to right.
    expected = np.round(views[0].image * 255.0).astype(int)
    hits = []
    for top in range(pixels.shape[0] - 120):
        row = pixels[top, :, 0]
        for left in np.flatnonzero(row == round(GREY * 255)):
            block = pixels[top : top + 120, left : left + 120]
            if block.shape == expected.shape and np.array_equal(block, expected):
                hits.append((top, left))
        if hits:
            break
    assert len(hits) == 2 and hits[0][0] == hits[1][0] and hits[1][1] - hits[0][1] >= 120


def test_the_scale_bar_is_as_long_as_asked():
    view = panel(bar_pixels=47.0)
    pixels = rgb(page.compose([view], "title", []))
    black = (pixels.max(axis=2) < 30).astype(int)
    # The longest run of black pixels along a row is the bar (text strokes are short).
    runs = [np.diff(np.flatnonzero(np.diff(np.r_[0, row, 0]))) for row in black]
    longest = max(int(r[::2].max()) if len(r) else 0 for r in runs)
    assert longest == 47


def test_the_triad_shows_the_axes_as_seen():
    # Seen from +x with z up: y points to the right, z up, x at the viewer (no arrow).
    pixels = rgb(page.compose([panel(700)], "title", []))
    red, green, blue = (
        np.all(np.abs(pixels - np.array(colour)) < 40, axis=2) for colour in page.AXIS_COLOURS
    )
    assert green.sum() > 20 and blue.sum() > 20
    green_rows, green_cols = np.nonzero(green)
    blue_rows, blue_cols = np.nonzero(blue)
    assert green_cols.mean() > blue_cols.mean() + 5  # y to the right of the origin
    assert blue_rows.mean() < green_rows.mean() - 5  # z above it
    assert red.sum() < green.sum() / 2  # only the label x, no arrow


def test_the_legend_shows_each_colour():
    pixels = rgb(page.compose([panel()], "title", [(CORE_COLOUR, "core")]))
    core = np.round(np.asarray(CORE_COLOUR) * 255).astype(int)
    assert np.all(pixels == core, axis=2).sum() > 100


@pytest.mark.parametrize(("name", "fmt"), [("a.png", "PNG"), ("a.JPG", "JPEG"), ("a", "PNG")])
def test_the_suffix_names_the_format(name, fmt):
    assert images.image_format(name) == fmt


def test_an_unknown_suffix_is_refused_with_the_choices(tmp_path):
    with pytest.raises(ScarletError, match=r"cannot write a figure as 'xyz'; use one of .*\.png"):
        page.write_page(tmp_path / "a.xyz", [panel()], "title", [])
    assert list(tmp_path.iterdir()) == []


def test_write_page_writes_the_composed_page(tmp_path):
    views = [panel(64)]
    page.write_page(tmp_path / "a.png", views, "title", [(CORE_COLOUR, "core")])
    written = rgb(Image.open(tmp_path / "a.png"))
    assert np.array_equal(written, rgb(page.compose(views, "title", [(CORE_COLOUR, "core")])))

"""The build's chart drawn with Pillow: round ticks, curves where their values say."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from scarlet.plotting import history, line_chart


@pytest.mark.parametrize(
    ("low", "high", "integer", "expected", "decimals"),
    [
        (0.0, 1.0, False, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], 1),
        (258.0, 547.0, False, [300.0, 350.0, 400.0, 450.0, 500.0], 0),
        (0.0, 255.25, True, [0.0, 50.0, 100.0, 150.0, 200.0, 250.0], 0),
        (0.0, 3.3, True, [0.0, 1.0, 2.0, 3.0], 0),
        (0.31, 0.42, False, [0.32, 0.34, 0.36, 0.38, 0.40, 0.42], 2),
        (0.0, 10.0, False, [0.0, 2.0, 4.0, 6.0, 8.0, 10.0], 0),
        (0.0, 15.0, False, [0.0, 2.5, 5.0, 7.5, 10.0, 12.5, 15.0], 1),
    ],
)
def test_ticks_are_round_and_inside(low, high, integer, expected, decimals):
    most = 9 if integer else 6
    ticks, places = line_chart.nice_ticks(low, high, most, integer=integer)
    assert np.allclose(ticks, expected) and places == decimals
    assert ticks.min() >= low - 1e-12 and ticks.max() <= high + 1e-12


def test_tick_labels_have_a_true_minus_and_no_negative_zero():
    assert line_chart.tick_label(-0.00001, 2) == "0.00"
    assert line_chart.tick_label(-2.5, 1) == "\N{MINUS SIGN}2.5"
    assert line_chart.tick_label(300.0, 0) == "300"


def read_rgb(path) -> np.ndarray:
    """The picture's pixels as (rows, columns, 3) integers."""
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def coloured(image: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    """Mask of the pixels close to ``colour``."""
    return np.all(np.abs(image - np.array(colour)) < 30, axis=2)


def blue_rows(image: np.ndarray) -> np.ndarray:
    """Rows holding pixels of the porosity curve's colour."""
    return np.flatnonzero(coloured(image, history.POROSITY_COLOUR).any(axis=1))


def frame_rows(image: np.ndarray) -> np.ndarray:
    """Rows where a panel's frame runs across most of the width."""
    dark = image.max(axis=2) < 140
    return np.flatnonzero(dark.sum(axis=1) > 0.5 * image.shape[1])


def size_panel(tmp_path, rows, unit: str) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Draw ``rows``; the picture, its size-curve mask and the lower panel's top and bottom."""
    out = tmp_path / "p.png"
    history.plot_history(rows, out, unit=unit)
    image = read_rgb(out)
    frames = frame_rows(image)
    top, bottom = frames[frames > image.shape[0] / 2][[0, -1]]
    return image, coloured(image, history.SIZE_COLOUR), int(top), int(bottom)


def test_a_constant_curve_runs_along_its_value(tmp_path):
    rows = [{"n_particles": k, "porosity": 0.25} for k in range(1, 101)]
    out = tmp_path / "p.png"
    history.plot_history(rows, out)
    image = read_rgb(out)
    top, bottom = frame_rows(image)[[0, -1]]  # the one panel's frame
    line = blue_rows(image)
    assert line.size <= 6  # a line a few pixels thick, no markers on 100 points
    assert abs(line.mean() - (bottom - 0.25 * (bottom - top))) < 2.0


def test_short_curves_get_markers(tmp_path):
    def thickness(n: int) -> int:
        rows = [{"n_particles": k, "porosity": 0.5} for k in range(1, n + 1)]
        history.plot_history(rows, tmp_path / f"{n}.png")
        return blue_rows(read_rgb(tmp_path / f"{n}.png")).size

    # The markers of a short curve are taller than the line of a long one.
    assert thickness(line_chart.MARKERS_UP_TO) > thickness(line_chart.MARKERS_UP_TO + 1) + 1


def test_the_size_panel_spans_its_data(tmp_path):
    rows = [{"n_particles": k, "porosity": 0.5, "size": 100.0 + 2.0 * k} for k in range(1, 51)]
    _, brown, lower_top, lower_bottom = size_panel(tmp_path, rows, "µm")
    ys = np.flatnonzero(brown.any(axis=1))
    # 5 % of the range as margin at each end: the curve spans 1/1.1 of the box.
    assert (ys.max() - ys.min()) / (lower_bottom - lower_top) == pytest.approx(1 / 1.1, abs=0.03)


def test_a_curve_breaks_at_missing_values_and_stays_in_its_panel(tmp_path):
    rows = [
        {"n_particles": k, "porosity": 0.5, "size": np.nan if k in (1, 2, 6) else 10.0 + k}
        for k in range(1, 10)
    ]
    image, brown, lower_top, lower_bottom = size_panel(tmp_path, rows, "mm")
    rows_hit = np.nonzero(brown)[0]
    assert rows_hit.min() >= lower_top and rows_hit.max() <= lower_bottom
    # Nothing drawn between the points 5 and 7, on either side of the missing 6.
    left, right = np.flatnonzero(frame_rows(image.transpose(1, 0, 2)))[[0, -1]]
    u6 = left + (6 - 0.0) / (9 * 1.02 + 0.25) * (right - left)
    assert not brown[:, round(u6) - 3 : round(u6) + 4].any()


def test_a_cluster_growth_history_is_points_on_a_log_axis(tmp_path):
    rows = [
        {"n_particles": n, "porosity": p}
        for n, p in ((2, 0.2), (2, 0.3), (4, 0.4), (4, 0.45), (8, 0.6), (16, 0.7))
    ]
    out = tmp_path / "p.png"
    history.plot_history(rows, out, per_merge=True)
    image = read_rgb(out)
    blue = coloured(image, history.POROSITY_COLOUR)
    columns = np.flatnonzero(blue.any(axis=0))
    groups = np.split(columns, np.flatnonzero(np.diff(columns) > 1) + 1)
    centres = np.array([g.mean() for g in groups])
    assert len(groups) == 4  # one column of points per size, nothing drawn between them
    # Equal steps on a logarithmic axis: 2, 4, 8, 16 are evenly spaced.
    assert np.allclose(np.diff(centres), np.diff(centres).mean(), atol=1.5)

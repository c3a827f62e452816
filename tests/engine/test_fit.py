"""``scarlet fit``: misfit, the fit file, TOML output and recovery of a known setting."""

from __future__ import annotations

import csv
import math
import tomllib
from pathlib import Path

import pytest

from scarlet.config.build_config import load_config
from scarlet.errors import ConfigError
from scarlet.files.toml_write import dumps
from scarlet.fit.search import run_fit, score
from scarlet.fit.spec import Observation, design, load_fit

BASE = """
[core]
shape = "sphere"
size = 10.0
[[coating]]
shape = "sphere"
[sizes]
values = [4.0, 3.0, 3.0, 2.0, 2.0]
replicate = 4
[placement]
seed = 5
[spheres]
n_spheres = 1
"""


def write_fit(folder: Path, body: str) -> Path:
    (folder / "base.toml").write_text(BASE, encoding="utf-8")
    path = folder / "fit.toml"
    path.write_text('base = "base.toml"\n' + body, encoding="utf-8")
    return path


def test_misfit_and_agreement_follow_the_definition():
    observed = [Observation("size", 10.0, 1.0), Observation("porosity", 0.5, 0.1)]
    stats, misfit, agrees = score(observed, {"size": [11.0, 13.0], "porosity": [0.5, 0.5]})
    sd = math.sqrt(2.0)
    assert stats["size"] == pytest.approx((12.0, sd, 2))
    assert misfit == pytest.approx(4.0 / (1.0 + sd**2 / 2))  # porosity term is 0
    assert not agrees  # |12 − 10| = 2 > √2
    _, _, agrees = score(observed, {"size": [10.5, 11.5], "porosity": [0.45, 0.55]})
    assert agrees
    assert score(observed, {"size": []})[1] == math.inf


def test_fit_file_is_validated(tmp_path: Path):
    good = "budget = 6\nrepetitions = 2\n[observed]\nporosity = 0.5\nporosity_sd = 0.1\n"
    spec = load_fit(
        write_fit(tmp_path, good + '[search]\n"sizes.replicate" = { lo = 1, hi = 9 }\n')
    )
    assert spec.dimensions[0].integer and spec.max_points == 3
    points = design(spec)
    assert 1 <= len(points) <= 3 and all(isinstance(p["sizes.replicate"], int) for p in points)
    bad = {
        "size_sd": good.replace("porosity_sd = 0.1\n", "")
        + '[search]\n"sizes.order" = ["random"]\n',
        "lo = 5": good + '[search]\n"placement.n_rays" = { lo = 5, hi = 1 }\n',
        "seeds": good + '[search]\n"placement.seed" = [1, 2]\n',
        "budget": good.replace("budget = 6", "budget = 1")
        + '[search]\n"sizes.order" = ["random"]\n',
    }
    for message, body in bad.items():
        with pytest.raises(ConfigError, match="porosity" if message == "size_sd" else message):
            load_fit(write_fit(tmp_path, body))


def test_toml_text_round_trips_a_config(tmp_path: Path):
    config = load_config(None)
    doc = config.to_dict()
    doc["coating"][0]["spheres"] = {"n_spheres": 7}
    assert tomllib.loads(dumps(doc, "a comment\nover two lines")) == doc


@pytest.mark.slow
def test_fit_recovers_a_known_setting(tmp_path: Path):
    # The "observation" is the mean of builds with replicate = 4 (measured: size 15.4,
    # porosity 0.578 for seed 5); the fit must land next to it within its budget.
    reference = load_config(write_fit(tmp_path, "").parent / "base.toml")
    assert reference.sizes.replicate == 4
    path = write_fit(
        tmp_path,
        "repetitions = 2\nbudget = 10\n[observed]\nsize = 15.4\nsize_sd = 0.3\n"
        'porosity = 0.578\nporosity_sd = 0.03\n[search]\n"sizes.replicate" = { lo = 2, hi = 7 }\n',
    )
    ranked = run_fit(path, tmp_path / "out", n_workers=1)
    assert abs(ranked[0].point["sizes.replicate"] - 4) <= 1
    assert ranked[0].misfit <= min(s.misfit for s in ranked)
    with (tmp_path / "out" / "fit.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(ranked) <= 5  # budget 10 builds, 2 per setting
    assert len(list((tmp_path / "out" / "runs").iterdir())) <= 10
    assert (tmp_path / "out" / "fit.png").stat().st_size > 0
    best = load_config(tmp_path / "out" / "best.toml")
    assert best.sizes.replicate == ranked[0].point["sizes.replicate"]
    assert best.output.pictures  # ready for scarlet build: pictures back on
    # Resuming builds nothing new and gives the same ranking.
    again = run_fit(path, tmp_path / "out", n_workers=1)
    assert [s.point for s in again] == [s.point for s in ranked]

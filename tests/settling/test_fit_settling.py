"""``scarlet fit`` with an observed settling velocity, and the 27Sk21 example's value."""

import csv
import tomllib
from pathlib import Path

import pytest
from matplotlib.image import imread

from scarlet.files.examples import examples_dir
from scarlet.fit.search import run_fit
from scarlet.settling.descriptors import Descriptors
from scarlet.settling.fluid import air
from scarlet.settling.observed import implied_velocity

BASE = """
[core]
shape = "sphere"
size = 100.0
[[coating]]
shape = "sphere"
[sizes]
values = [40.0, 30.0, 30.0, 20.0]
[placement]
seed = 5
[spheres]
n_spheres = 1
"""


def test_fit_scores_and_plots_an_observed_settling_velocity(tmp_path: Path):
    (tmp_path / "base.toml").write_text(BASE, encoding="utf-8")
    fit = tmp_path / "fit.toml"
    fit.write_text(
        'base = "base.toml"\nrepetitions = 1\nbudget = 2\n'
        "[observed]\nsize = 150.0\nsize_sd = 20.0\n"
        "settling_velocity = 0.9\nsettling_velocity_sd = 0.1\n"
        '[search]\n"sizes.replicate" = { lo = 1, hi = 2 }\n',
        encoding="utf-8",
    )
    ranked = run_fit(fit, tmp_path / "out", n_workers=1)
    assert all("settling_velocity" in s.stats for s in ranked)
    with (tmp_path / "out" / "fit.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        assert 0.05 < float(row["settling_velocity_mean"]) < 5.0  # m/s of 0.1–0.2 mm in air
    picture = imread(tmp_path / "out" / "fit.png")
    assert picture.shape[1] > 1.8 * picture.shape[0]  # two panels side by side


def test_the_27sk21_example_velocity_is_the_one_its_size_and_density_imply():
    doc = tomllib.loads((examples_dir() / "fits" / "27Sk21.toml").read_text(encoding="utf-8"))
    observed = doc["observed"]
    # The base config's aggregate (seed 1), as the example's comment gives it.
    shape = Descriptors.of(953.4, 863.3, 797.8, 255_927_000.0, 2_037_330.0)
    velocity, sd = implied_velocity(
        observed["size"] * 1e-6, observed["size_sd"] * 1e-6, observed["density"],
        observed["density_sd"], shape, air(), porosity=observed["porosity"],
    )  # fmt: skip
    assert observed["settling_velocity"] == pytest.approx(velocity, abs=0.005)
    assert observed["settling_velocity_sd"] == pytest.approx(sd, abs=0.005)


def test_implied_velocity_uncertainty_matches_a_monte_carlo_estimate():
    import numpy as np

    shape = Descriptors.of(953.4, 863.3, 797.8, 255_927_000.0, 2_037_330.0)
    velocity, sd = implied_velocity(635e-6, 50e-6, 310.0, 50.0, shape, air())
    rng = np.random.default_rng(0)
    sizes, densities = rng.normal(635e-6, 50e-6, 400), rng.normal(310.0, 50.0, 400)
    pairs = zip(sizes, densities, strict=True)
    sample = [implied_velocity(d, 0.0, r, 0.0, shape, air())[0] for d, r in pairs]
    assert np.mean(sample) == pytest.approx(velocity, rel=0.03)
    assert np.std(sample, ddof=1) == pytest.approx(sd, rel=0.15)

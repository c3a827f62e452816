"""The batched stepping search (scarlet_spheres.batched_stepping) against the
one-candidate stepping search, and the engine's placements with it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import scarlet_spheres.batched_stepping
from scarlet.backend.interface import Scene
from scarlet.config.build_config import BuildConfig
from scarlet.growth.driver import grow
from scarlet_spheres.batched_stepping import SteppingRule, stepping_contacts
from scarlet_spheres.body import moving_spheres
from scarlet_spheres.contact import stepping_contact
from scarlet_spheres.scene import SphereScene
from tests.spheres.test_batched import MODES, _inward_cone, random_scene  # noqa: F401 (fixture)

SIZE = 1.6
RULES = [
    SteppingRule(0.05, 5e-3),
    SteppingRule(0.01, 5e-4, "ray_exit", "growing"),
    SteppingRule(0.05, 5e-3, "ray_exit", "constant"),
    SteppingRule(0.02, 1e-3, "bounding_sphere", "growing"),
    SteppingRule(0.01, 5e-4, "ray_exit", "growing", "surfaces_cross"),
]


@pytest.fixture(params=MODES, ids=["numpy", "compiled"])
def overlap_test(request, monkeypatch) -> bool:
    """Run the overlap tests with the compiled kernel (numba) or the numpy reference."""
    if not request.param:
        monkeypatch.setattr(scarlet_spheres.batched_stepping, "compiled_kernel", lambda: None)
    return request.param


def _one_by_one(scene, query, rule: SteppingRule) -> list:
    out = []
    for i in range(len(query)):
        moving = moving_spheres(
            query.body, query.scale, query.rotations[i], query.starts[i], query.directions[i]
        )
        steps = (rule.step, rule.fine_step, rule.start, rule.outward)
        limits = (query.max_travel, query.tolerance, SIZE)
        out.append(
            stepping_contact(
                scene, moving, *limits, *steps, line_point=query.starts[i], overlap=rule.overlap
            )
        )
    return out


@pytest.mark.parametrize("rule", RULES, ids=lambda r: f"{r.start}-{r.outward}-{r.step}-{r.overlap}")
def test_every_candidate_steps_exactly_as_alone(random_scene, rule, overlap_test) -> None:  # noqa: F811
    (scene, query), _ = _inward_cone(random_scene, 24, seed=21)
    batch = stepping_contacts(scene, query, rule, SIZE)
    hits = 0
    for i, result in enumerate(_one_by_one(scene, query, rule)):
        if result is None:
            assert batch.travel[i] == np.inf and batch.partners[i] is None
            continue
        hits += 1
        assert batch.travel[i] == result.contact.travel  # the same bits
        assert batch.partners[i] == result.contact.partners
    assert hits > 18


@pytest.mark.parametrize("rule", RULES[:2], ids=lambda r: r.start)
def test_the_bound_drops_only_candidates_that_cannot_win(
    random_scene,  # noqa: F811
    rule,
    overlap_test,
) -> None:
    (scene, query), bound = _inward_cone(random_scene, 60, seed=22)
    full = stepping_contacts(scene, query, rule, SIZE)
    pruned = stepping_contacts(scene, query, rule, SIZE, bound)
    winner = bound.winner(full)
    assert winner is not None and bound.winner(pruned) == winner
    assert pruned.travel[winner] == full.travel[winner]
    assert pruned.partners[winner] == full.partners[winner]
    cut = np.array([p is None for p in pruned.partners]) & np.isfinite(pruned.travel)
    assert cut.sum() > 60 // 2  # most candidates are dropped without partners
    assert (pruned.travel[cut] < bound(full.travel)[cut]).all()
    np.testing.assert_array_equal(np.isinf(pruned.travel), np.isinf(full.travel))


def _stepping_doc(start: str, outward: str, fine_step: float, **spheres: str) -> dict:
    return {
        "core": {"shape": "ellipsoid", "axes": [10.0, 7.0, 5.0], "size": 10.0},
        "coating": [{"shape": "fine_ash"}],
        "sizes": {"values": [2.0, 3.0, 4.0, 2.5] * 2},
        "placement": {"seed": 3, "cone_aperture_deg": 50.0, "n_rays": 6, "n_orientations": 4},
        "spheres": {
            "n_spheres": 40, "contact": "stepping", "step": 0.01, "fine_step": fine_step,
            "stepping_start": start, "outward_steps": outward, **spheres,
        },
        "output": {"pictures": False},
    }  # fmt: skip


@pytest.mark.parametrize(
    ("start", "outward", "fine_step", "spheres"),
    [
        ("ray_exit", "growing", 5e-4, {}),
        ("bounding_sphere", "constant", 2e-3, {}),
        # SCARLET-1.0's overlap test and reference points: the lines of the ray-exit
        # start go through the particles' sphere centres of mass.
        ("ray_exit", "growing", 5e-4, {"overlap_test": "surfaces_cross", "reference": "spheres"}),
    ],
)
def test_engine_places_exactly_as_the_one_by_one_loop(
    monkeypatch, start, outward, fine_step, spheres, overlap_test
) -> None:
    doc = _stepping_doc(start, outward, fine_step, **spheres)
    batched = grow(BuildConfig.from_dict(doc)).aggregate.to_json()
    monkeypatch.setattr(SphereScene, "first_contacts", Scene.first_contacts)
    looped = grow(BuildConfig.from_dict(doc)).aggregate.to_json()
    assert json.dumps(batched) == json.dumps(looped)

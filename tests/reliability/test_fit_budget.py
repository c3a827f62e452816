"""A fit interrupted after some of its builds failed (a lost worker) continues with the
settings it had planned (without the stored plan it would plan others, and find the
refinement's finished build in their way): it never uses more builds than its budget.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import scarlet.sweep.driver
from scarlet.errors import ScarletError
from scarlet.files.toml_write import dumps
from scarlet.fit.search import PLAN_FILE, run_fit
from scarlet.fit.spec import design, load_fit
from scarlet.sweep.run_folders import execute_run
from tests.support.faults import small_document

FIT = """base = "base.toml"
repetitions = 2
budget = 12
seed = 3
[observed]
porosity = 0.66
porosity_sd = 0.02
[search]
"sizes.replicate" = { lo = 2, hi = 9 }
"placement.cone_aperture_deg" = { lo = 0.0, hi = 60.0 }
"""


def set_of(task) -> int:
    return int(Path(task["folder"]).name[1:4])


def test_an_interrupted_fit_with_lost_builds_stays_within_its_budget(tmp_path, monkeypatch):
    document = small_document(coating={"shape": "sphere", "subdivisions": 2})
    document["spheres"]["n_spheres"] = 1
    (tmp_path / "base.toml").write_text(dumps(document), encoding="utf-8")
    fit = tmp_path / "fit.toml"
    fit.write_text(FIT, encoding="utf-8")
    spec = load_fit(fit)
    explored = len(design(spec))
    assert 1 < explored < spec.max_points
    out = tmp_path / "out"

    def first_session(task):
        if set_of(task) == 3:  # the best setting: its builds were lost with their workers
            return {"status": "failed", "error": "KilledWorker: lost", "metrics": {}}
        if set_of(task) >= explored and task["folder"].endswith("r01"):
            raise KeyboardInterrupt  # one build of the refinement is done: interrupted
        return execute_run(task)

    monkeypatch.setattr(scarlet.sweep.driver, "execute_run", first_session)
    with pytest.raises(KeyboardInterrupt):
        run_fit(fit, out, n_workers=1)
    planned = json.loads((out / PLAN_FILE).read_text())
    assert len(planned["design"]) == explored and len(planned["rounds"]) == 1

    monkeypatch.setattr(scarlet.sweep.driver, "execute_run", execute_run)
    ranked = run_fit(fit, out, n_workers=1)  # the lost build now succeeds: other misfits
    runs = sorted(p.name for p in (out / "runs").iterdir())
    assert len(runs) <= spec.budget
    assert {int(name[1:4]) for name in runs} == set(range(len(ranked)))
    again = json.loads((out / PLAN_FILE).read_text())
    assert again["rounds"][0] == planned["rounds"][0]  # the settings planned before
    assert all(s.stats["porosity"][2] == spec.repetitions for s in ranked)

    edited = fit.read_text().replace("seed = 3", "seed = 4")
    fit.write_text(edited, encoding="utf-8")
    with pytest.raises(ScarletError, match="holds a fit made with other settings"):
        run_fit(fit, out, n_workers=1)

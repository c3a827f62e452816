"""The ``paper`` validation family: its configurations and where it runs."""

from __future__ import annotations

from scarlet.config.build_config import BuildConfig
from scarlet_validation import paper, suite
from scarlet_validation.context import QUICK
from tests.support.paths import EXAMPLES


class _Context:
    profile = QUICK
    examples = EXAMPLES


def test_paper_family_runs_in_the_full_set_only():
    assert "paper" in suite.CASES and "paper" in suite.FULL_ONLY


def test_paper_configurations_are_the_study_cases():
    cases = paper._cases(_Context())
    assert len(cases) == len(paper.STUDY) * len(paper.METHODS) + 1
    for case, method, envelope, doc in cases:
        config = BuildConfig.from_dict(doc, _Context.examples)
        assert (config.preset == "scarlet-1.0") == (method == "preset")
        assert config.envelope == envelope
        assert config.core.kind == "max_length"  # the study's cores: 270, 40 and 30 µm long
        if case.startswith("pair"):
            assert config.core.size == 3 * config.sizes.values[0]
            assert config.placement.n_rays == (30 if case == "pair dense" else 1)
        elif "defect" in case:
            assert [c.shape.name for c in config.coating] == ["fine_ash", "fine_ash"]
            assert [c.size_as for c in config.coating] == [None, "coarse_ash"]
        elif case.startswith("27Sk21"):
            assert [c.shape.name for c in config.coating] == ["fine_ash", "coarse_ash"]
    assert paper._verdict(0.75, (0.73, 0.76)) == "(within the study's range)"
    assert paper._verdict(0.80, (0.71, 0.75)).startswith("(above the study's range by 0.05")


def test_paper_table_has_the_original_codes_stored_figures():
    from scarlet_validation.original_code import stored_cases

    stored = stored_cases()
    text = paper._original_text(stored, "EJ15 loose")
    mean = stored["EJ15 loose"].summary["porosity"].mean
    assert text.startswith(f"{mean:.3f} ± ") and text.endswith(
        f"({len(stored['EJ15 loose'].runs)} runs)"
    )
    runs = len(stored["EJ15 tight"].runs)
    assert paper._original_text(stored, "EJ15 tight").endswith(
        "(1 run)" if runs == 1 else f"({runs} runs)"
    )
    assert paper._original_text({}, "EJ15 tight") == "not run"
    assert paper._original_text(stored, "all fine ash") == "–"  # not a case of the harness

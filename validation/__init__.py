"""The validation suite: both backends against each other and against known answers.

The validation suite: how far the sphere method is from exact geometry, and both
against known answers.

``scarlet validate --out DIR [--quick]`` (``python -m scarlet_validation``, or ``python -m
validation`` in a checkout) runs every case family and writes ``DIR/report.md``,
``DIR/results.csv`` and the figures; ``scarlet compare CONFIG.toml`` runs the same
comparison on a user's own config.

The repository's ``validation/`` folder is installed as the package
``scarlet_validation`` (a top-level ``validation`` would collide with other projects of
that name); import it by that name.

Python API::

    from scarlet_validation import run_suite, compare_config

    result = run_suite("validation-out", quick=True)
    assert result.n_failed == 0
"""

from scarlet_validation.compare import compare_config, compare_study
from scarlet_validation.results import CSV_COLUMNS, Row, Section
from scarlet_validation.suite import CASES, SuiteResult, run_suite

__all__ = [
    "CASES",
    "CSV_COLUMNS",
    "Row",
    "Section",
    "SuiteResult",
    "compare_config",
    "compare_study",
    "run_suite",
]

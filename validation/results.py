"""Validation results: one :class:`Row` per checked number, grouped in sections (:class:`Section`).

A row is one (case, backend, envelope, setting) with the expected value, the measured
value, their difference and the tolerance; ``results.csv`` has one line per row. A row
with an infinite tolerance is a *measurement*: the number is reported (e.g. how far the
sphere method is from exact geometry at one sphere per particle) but no bound is claimed,
so it always passes. Every other row is either a *check* — a claim about the software
(an analytic value, an invariant), which fails when its bound is exceeded — or a
*comparison* of two methods (does the sphere backend's mean porosity agree with exact
geometry within the seed-to-seed scatter?), whose outcome, agree or differ, is a finding
about the method and not a failure of the suite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

#: Columns of ``results.csv``, in order.
CSV_COLUMNS = (
    "case",
    "backend",
    "envelope",
    "setting",
    "expected",
    "value",
    "error",
    "tolerance",
    "passed",
)

#: How a row's error is compared with its tolerance.
CHECKS = {
    "abs": "|error| ≤ tolerance",
    "upper": "error ≤ tolerance",
    "lower": "error ≥ −tolerance",
}


#: What a row with a finite tolerance is.
KINDS = ("check", "comparison")


@dataclass(frozen=True)
class Row:
    """One checked (or measured) number.

    Parameters
    ----------
    case
        What is checked, e.g. ``"two equal spheres (grown)"``.
    backend
        The backend that produced the geometry (``"spheres"``, ``"exact"``), or
        ``"given"`` for an arrangement evaluated as given.
    envelope
        The porosity envelope (``"mesh"``, ``"spheres"``), or ``"-"`` when none is used.
    setting
        The parameters that matter for this row (``"N_sp=300, loose"``).
    expected
        Reference value.
    value
        Measured value (NaN when the run failed: the row then fails).
    tolerance
        Bound on the error (``math.inf`` for a measurement without a claim).
    check
        ``"abs"`` (abs(error) ≤ tolerance), ``"upper"`` (error ≤ tolerance, for quantities
        that may only fall below the reference) or ``"lower"`` (error ≥ −tolerance).
    source
        Where the expected value comes from (shown in the report).
    kind
        ``"check"`` (a claim about the software: a failure is a defect) or
        ``"comparison"`` (agreement of two methods: a finding either way).
    """

    case: str
    backend: str
    envelope: str
    setting: str
    expected: float
    value: float
    tolerance: float = math.inf
    check: str = "abs"
    source: str = ""
    kind: str = "check"

    def __post_init__(self) -> None:
        if self.check not in CHECKS:
            raise ValueError(f"unknown check {self.check!r} (one of {', '.join(CHECKS)})")
        if self.kind not in KINDS:
            raise ValueError(f"unknown kind {self.kind!r} (one of {', '.join(KINDS)})")

    @property
    def error(self) -> float:
        """``value − expected``."""
        return float(self.value) - float(self.expected)

    @property
    def measured_only(self) -> bool:
        """True when no bound is claimed (infinite tolerance)."""
        return math.isinf(self.tolerance)

    @property
    def is_comparison(self) -> bool:
        """True for a comparison of two methods with a stated agreement bound."""
        return self.kind == "comparison" and not self.measured_only

    @property
    def failed(self) -> bool:
        """True for a check (not a comparison) that did not pass."""
        return not self.passed and not self.is_comparison

    @property
    def passed(self) -> bool:
        """Whether the error is within the tolerance (a failed run never passes)."""
        error = self.error
        if not math.isfinite(error):
            return False
        if self.check == "abs":
            return abs(error) <= self.tolerance
        if self.check == "upper":
            return error <= self.tolerance
        return error >= -self.tolerance

    def csv_record(self) -> dict[str, Any]:
        """The row as a ``results.csv`` record (full-precision numbers)."""
        return {
            "case": self.case,
            "backend": self.backend,
            "envelope": self.envelope,
            "setting": self.setting,
            "expected": repr(float(self.expected)),
            "value": repr(float(self.value)),
            "error": repr(self.error),
            "tolerance": repr(float(self.tolerance)),
            "passed": str(self.passed),
        }


@dataclass(frozen=True)
class Figure:
    """A PNG written by a case, with its caption (``path`` is relative to the report)."""

    path: str
    caption: str


@dataclass
class Section:
    """One case family of the report.

    Attributes
    ----------
    key
        Short identifier (``"analytic"``); also the prefix of its figure files.
    title
        Heading in the report.
    intro
        Markdown: what is computed, the sources of the expected values, derivations.
    rows
        The checked numbers.
    advice
        Markdown: what the numbers mean for a user choosing a backend.
    figures
        Figures shown after the rows.
    tables
        Extra Markdown tables (e.g. porosity mean ± std of every configuration).
    elapsed_s
        Wall time the section took.
    show_measured
        Show the measured rows in the report too (``False`` for sections with hundreds
        of configurations: the report then lists the checks, and ``results.csv`` every
        row).
    """

    key: str
    title: str
    intro: str = ""
    rows: list[Row] = field(default_factory=list)
    advice: str = ""
    figures: list[Figure] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)
    elapsed_s: float = math.nan
    show_measured: bool = True

    @property
    def n_failed(self) -> int:
        """Checks that failed (comparisons that differ are findings, not failures)."""
        return sum(r.failed for r in self.rows)

    @property
    def n_claims(self) -> int:
        """Checks: rows that claim a bound about the software."""
        return sum(not r.measured_only and not r.is_comparison for r in self.rows)

    @property
    def n_comparisons(self) -> int:
        """Comparisons of two methods with an agreement bound."""
        return sum(r.is_comparison for r in self.rows)

    @property
    def n_differ(self) -> int:
        """Comparisons whose methods differ beyond the bound."""
        return sum(r.is_comparison and not r.passed for r in self.rows)

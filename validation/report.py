"""Write a validation report: ``report.md`` (tables, figures inline) and ``results.csv``."""

from __future__ import annotations

import csv
import io
import math
import os
import platform
import time
from collections.abc import Sequence
from pathlib import Path

from scarlet.files import atomic
from scarlet.output.writing import versions
from scarlet_validation.results import CHECKS, CSV_COLUMNS, Row, Section


def number(value: float, digits: int = 5) -> str:
    """A number for a table: ``digits`` significant digits, ``—`` for NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table."""

    def clean(cell: str) -> str:
        return str(cell).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(clean(h) for h in header) + " |"]
    lines.append("|" + "|".join("---" for _ in header) + "|")
    lines.extend("| " + " | ".join(clean(c) for c in row) + " |" for row in rows)
    return "\n".join(lines)


def verdict(row: Row) -> str:
    """``pass``, ``FAIL``, ``agrees``, ``differs`` or ``measured`` for a row."""
    if row.is_comparison:
        return "agrees" if row.passed else "**differs**"
    if not row.passed:
        return "**FAIL**"
    return "measured" if row.measured_only else "pass"


def rows_table(rows: Sequence[Row]) -> str:
    """The rows of a section as a Markdown table."""
    show_source = any(r.source for r in rows)
    header = ["case", "backend", "envelope", "setting", "expected"]
    if show_source:
        header.append("source")
    header += ["value", "error", "tolerance", "result"]
    body = []
    for row in rows:
        tolerance = "—" if row.measured_only else number(row.tolerance, 3)
        if not row.measured_only and row.check != "abs":
            tolerance = f"{CHECKS[row.check].split(' ')[1]} {tolerance}"
        cells = [row.case, row.backend, row.envelope, row.setting, number(row.expected)]
        if show_source:
            cells.append(row.source)
        cells += [number(row.value), number(row.error, 3), tolerance, verdict(row)]
        body.append(cells)
    return markdown_table(header, body)


def results_csv(rows: Sequence[Row]) -> str:
    """``results.csv`` text: the header of :data:`CSV_COLUMNS`, one line per row."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(row.csv_record())
    return buffer.getvalue()


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "—"
    if seconds < 120:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} min"


def write_report(
    out_dir: str | Path,
    title: str,
    sections: Sequence[Section],
    preamble: str = "",
    elapsed_s: float = math.nan,
) -> Path:
    """Write ``report.md`` and ``results.csv`` for ``sections`` into ``out_dir``.

    Returns
    -------
    Path
        The report file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    all_rows = [row for section in sections for row in section.rows]
    atomic.write_text(out / "results.csv", results_csv(all_rows))
    failed = sum(r.failed for r in all_rows)
    comparisons = [r for r in all_rows if r.is_comparison]
    differ = sum(not r.passed for r in comparisons)
    v = versions()
    lines = [
        f"# {title}",
        "",
        f"Generated {time.strftime('%Y-%m-%d %H:%M')} with scarlet {v['scarlet-aggregates']} "
        f"on {platform.platform()} ({os.cpu_count()} cores), total time {_duration(elapsed_s)}. "
        "Library versions: "
        + ", ".join(f"{k} {val}" for k, val in v.items() if k != "scarlet-aggregates")
        + ".",
        "",
    ]
    if preamble:
        lines += [preamble.strip(), ""]
    status = "every check passed" if failed == 0 else f"{failed} check(s) FAILED"
    n_checks = sum(s.n_claims for s in sections)
    n_measured = sum(r.measured_only for r in all_rows)
    compared = (
        f"; {len(comparisons) - differ} of {len(comparisons)} backend comparisons agree "
        f"within the seed-to-seed scatter, {differ} differ"
        if comparisons
        else ""
    )
    lines += [
        f"**Result: {status}{compared}** ({len(all_rows)} rows in `results.csv`: "
        f"{n_checks} checks against a stated tolerance, {len(comparisons)} comparisons, "
        f"{n_measured} measurements reported without a bound).",
        "",
        "A row compares a value with its expected value: *error* = value − expected. A "
        "*check* is a claim about the software — an analytic value, an invariant — and "
        "passes when |error| ≤ tolerance (unless the column says ≤ or ≥); a failed check is "
        "a defect. A *comparison* asks whether a backend's mean porosity agrees with exact "
        "geometry within the scatter of the repetitions: *agrees* or *differs* is a finding "
        "about the method, which the section's text explains. A row marked *measured* "
        "reports a number without claiming a bound.",
        "",
    ]
    summary = [
        [
            s.title,
            str(s.n_claims),
            f"{s.n_comparisons - s.n_differ} / {s.n_comparisons}" if s.n_comparisons else "—",
            str(len(s.rows) - s.n_claims - s.n_comparisons),
            str(s.n_failed),
            _duration(s.elapsed_s),
        ]
        for s in sections
    ]
    header = ["section", "checks", "comparisons agreeing", "measurements", "failed", "time"]
    lines += [markdown_table(header, summary), ""]
    for number_, section in enumerate(sections, start=1):
        lines += [f"## {number_}. {section.title}", ""]
        if section.intro:
            lines += [section.intro.strip(), ""]
        shown = [
            r for r in section.rows if section.show_measured or not r.measured_only or r.failed
        ]
        if shown:
            lines += [rows_table(shown), ""]
        if len(shown) < len(section.rows):
            lines += [
                f"*{len(section.rows) - len(shown)} measured rows of this section are in "
                "`results.csv` only.*",
                "",
            ]
        for table in section.tables:
            lines += [table.strip(), ""]
        for figure in section.figures:
            lines += [f"![{figure.caption}]({figure.path})", "", f"*{figure.caption}*", ""]
        if section.advice:
            lines += ["**What this means for choosing a backend.** " + section.advice.strip(), ""]
    report = out / "report.md"
    atomic.write_text(report, "\n".join(lines))
    return report

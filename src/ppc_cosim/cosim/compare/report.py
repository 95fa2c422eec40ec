"""The comparison as text (what was matched, the time grids, the tolerance, one line per signal,
a summary line) and as a per-signal CSV table."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .comparison import FileComparison, SignalComparison
from .grids import median_step

__all__ = ["TABLE_COLUMNS", "format_comparison", "summary_line", "table_rows", "write_table", "time_digits"]

TABLE_COLUMNS = (
    "reference_file",
    "compared_file",
    "signal",
    "compared_signal",
    "match",
    "samples",
    "max_abs_diff",
    "time_of_max_s",
    "max_rel_diff",
    "first_out_s",
    "samples_out",
    "atol",
    "rtol",
    "tube_s",
    "verdict",
)
"""--csv columns; first_out_s is empty when the signal never leaves its tolerance."""


def time_digits(comparison: FileComparison) -> int:
    """Decimals that resolve the reference's step (at least 3): 1 ms -> 3, 0.1 ms -> 4."""
    step = median_step(comparison.reference.times[0])
    if not math.isfinite(step) or step <= 0:
        return 3
    return max(3, min(9, math.ceil(-math.log10(step) - 1e-9)))


def _seconds(value: float | None, digits: int) -> str:
    if value is None:
        return "never"
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def _number(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:.3e}"


def _names(items: Sequence[str], empty: str = "none") -> str:
    return ", ".join(items) if items else empty


def _tube_text(comparison: FileComparison) -> str:
    counts: dict[float, int] = {}
    for s in comparison.signals:
        counts[s.tube] = counts.get(s.tube, 0) + 1

    def one(tube: float) -> str:
        return f"time tube +-{tube:g} s" if tube else "no time tube"

    if len(counts) <= 1:
        return one(next(iter(counts), 0.0))
    return "; ".join(f"{one(tube)} for {n} signals" for tube, n in sorted(counts.items()))


def _tolerance_line(comparison: FileComparison) -> str:
    atols = sorted({s.atol for s in comparison.signals})
    rtols = sorted({s.rtol for s in comparison.signals})
    atol = f"{atols[0]:g}" if len(atols) == 1 else f"{atols[0]:g} to {atols[-1]:g} (per signal)"
    rtol = f"{rtols[0]:g}" if len(rtols) == 1 else f"{rtols[0]:g} to {rtols[-1]:g} (per signal)"
    return (
        f"tolerance: |b - a| <= atol + rtol |a| with atol = {atol}, rtol = {rtol}; {_tube_text(comparison)}"
    )


def _matching_lines(comparison: FileComparison) -> list[str]:
    matching = comparison.matching
    other = str(comparison.other.path)
    by_rule: dict[str, int] = {}
    for pair in matching.pairs:
        by_rule[pair.how] = by_rule.get(pair.how, 0) + 1
    rules = ", ".join(f"{how}: {count}" for how, count in by_rule.items())
    lines = [f"  matched: {len(matching.pairs)} signals ({rules or 'none'})"]
    for pair in matching.pairs:
        if pair.how != "same name":
            header = comparison.other.signals[pair.other].header
            lines.append(f"    {header} -> {pair.reference}  ({pair.how})")
    lines.append(f"  only in the reference: {_names(matching.only_reference)}")
    lines.append(f"  only in {other}: {_names(matching.only_other)}")
    for name, candidates in matching.ambiguous.items():
        lines.append(f"  ambiguous in {other}: {name} could be {' or '.join(candidates)}; use --map")
    for file in (comparison.reference, comparison.other):
        if file.set_aside:
            lines.append(f"  not compared in {file.path}: {_names(file.set_aside)}")
    return lines


def _signal_lines(signals: Sequence[SignalComparison], digits: int) -> list[str]:
    width = max([24, *(len(s.name) for s in signals)])
    lines = [
        f"  {'signal':<{width}} {'max |b-a|':>10} {'at t [s]':>{digits + 6}} {'max rel':>10} "
        f"{'first out [s]':>{max(13, digits + 6)}}  verdict"
    ]
    for s in signals:
        verdict = "ok" if s.ok else ("FAIL" if s.samples else "FAIL (no common time range)")
        lines.append(
            f"  {s.name:<{width}} {_number(s.max_abs):>10} {_seconds(s.time_of_max, digits):>{digits + 6}} "
            f"{_number(s.max_rel):>10} {_seconds(s.first_out, digits):>{max(13, digits + 6)}}  {verdict}"
        )
    return lines


def summary_line(comparison: FileComparison) -> str:
    """The one-line verdict of one compared file."""
    digits = time_digits(comparison)
    total, failed = len(comparison.signals), comparison.failed
    other, ref = comparison.other.path, comparison.reference.path
    if not failed:
        return f"summary: {total} of {total} signals within tolerance: {other} agrees with {ref}"
    shown = ", ".join(f"{s.name} (from t = {_seconds(s.first_out, digits)} s)" for s in failed[:5])
    more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
    passed = total - len(failed)
    return f"summary: {passed} of {total} signals within tolerance, {len(failed)} outside: {shown}{more}"


def format_comparison(comparison: FileComparison, only_failing: bool = False) -> str:
    """The report of one compared file against the reference."""
    ref, other = comparison.reference, comparison.other
    lines = [
        f"{other.path} against the reference {ref.path}",
        *_matching_lines(comparison),
        *(f"  time: {grid.describe()}" for grid in comparison.grids),
        f"  {_tolerance_line(comparison)}",
    ]
    shown = comparison.failed if only_failing else comparison.signals
    if shown:
        lines.extend(_signal_lines(shown, time_digits(comparison)))
    lines.append(summary_line(comparison))
    return "\n".join(lines)


def table_rows(comparison: FileComparison) -> list[dict[str, object]]:
    """The per-signal rows of TABLE_COLUMNS."""
    rows = []
    for s in comparison.signals:
        rows.append(
            {
                "reference_file": str(comparison.reference.path),
                "compared_file": str(comparison.other.path),
                "signal": s.name,
                "compared_signal": s.other,
                "match": s.how,
                "samples": s.samples,
                "max_abs_diff": s.max_abs,
                "time_of_max_s": s.time_of_max,
                "max_rel_diff": s.max_rel,
                "first_out_s": np.nan if s.first_out is None else s.first_out,
                "samples_out": s.samples_out,
                "atol": s.atol,
                "rtol": s.rtol,
                "tube_s": s.tube,
                "verdict": "ok" if s.ok else "fail",
            }
        )
    return rows


def write_table(path: str | Path, comparisons: Sequence[FileComparison]) -> Path:
    """Write every compared signal of ``comparisons`` to the CSV ``path`` (TABLE_COLUMNS)."""
    from ..results import write_rows_csv

    rows = [row for comparison in comparisons for row in table_rows(comparison)]
    return write_rows_csv(path, TABLE_COLUMNS, rows)

"""The benchmark's report: repeated measurements, Markdown tables, the CSV and benchmarks/RESULTS.md."""

from __future__ import annotations

import csv
import os
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS_DIR = ROOT / "benchmarks" / "results"
RESULTS_MD = ROOT / "benchmarks" / "RESULTS.md"
HISTORY_LINE = (
    "Earlier measurements, each with its date: [HISTORY.md](HISTORY.md) (written by hand, never regenerated)."
)
CHANGES_HEADING = "## Before and after each change"
"""RESULTS.md from this heading on is compare_revisions.py's, kept when run.py rewrites the rest."""
CSV_HEADER = ["section", "case", "quantity", "unit", "median", "min", "max", "repeats", "values"]


@dataclass
class Stat:
    """Repeated measurements of one quantity; the table shows the median (min-max in the CSV)."""

    values: list[float] = field(default_factory=list)

    def add(self, value: float) -> None:
        """Append one measurement."""
        self.values.append(float(value))

    @property
    def median(self) -> float:
        """The median of the measurements (NaN if there are none)."""
        return statistics.median(self.values) if self.values else float("nan")


@dataclass
class Row:
    """One CSV row: section, case, quantity, unit and the repeated values."""

    section: str
    case: str
    quantity: str
    unit: str
    stat: Stat

    def cells(self) -> list[str | int]:
        """The row's CSV cells: the labels, median, min, max, count and every value."""
        v = self.stat.values
        return [
            self.section,
            self.case,
            self.quantity,
            self.unit,
            f"{self.stat.median:.6g}",
            f"{min(v):.6g}" if v else "",
            f"{max(v):.6g}" if v else "",
            len(v),
            " ".join(f"{x:.6g}" for x in v),
        ]


class Report:
    """Collects the rows (CSV) and the formatted tables (stdout and RESULTS.md)."""

    def __init__(self) -> None:
        self.rows: list[Row] = []
        self.tables: list[str] = []

    def add(self, section: str, case: str, quantity: str, unit: str, stat: Stat) -> None:
        """One CSV row."""
        self.rows.append(Row(section, case, quantity, unit, stat))

    def table(self, title: str, header: list[str], lines: list[list[str]], note: str = "") -> None:
        """A Markdown table (first column left-aligned, numbers right-aligned), printed and kept."""
        widths = [max(len(str(x)) for x in col) for col in zip(header, *lines, strict=True)]
        rule = [":" + "-" * (widths[0] + 1)] + ["-" * (w + 1) + ":" for w in widths[1:]]
        text = [f"### {title}", "", _table_line(header, widths), "|" + "|".join(rule) + "|"]
        text += [_table_line(line, widths) for line in lines]
        if note:
            text += ["", note]
        block = "\n".join(text) + "\n"
        self.tables.append(block)
        print(block, flush=True)


def _table_line(cells: list[str], widths: list[int]) -> str:
    padded = [
        str(c).ljust(w) if i == 0 else str(c).rjust(w)
        for i, (c, w) in enumerate(zip(cells, widths, strict=True))
    ]
    return "| " + " | ".join(padded) + " |"


def fmt(value: float, digits: int = 3) -> str:
    """A table figure: '-' for NaN, no decimals from 100, else ``digits`` significant figures."""
    if value != value:  # NaN
        return "-"
    if abs(value) >= 100:
        return f"{value:.0f}"
    return f"{value:.{digits}g}" if abs(value) < 1 else f"{value:.{digits - 1}f}"


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, two decimals each."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def write_csv(report: Report, machine: dict[str, str], quick: bool) -> Path:
    """benchmarks/results/bench-<time>[-quick].csv: the machine, then every row; returns its path."""
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path = RESULTS_DIR / f"bench-{stamp}{'-quick' if quick else ''}.csv"
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_HEADER)
        for key, value in machine.items():
            writer.writerow(["machine", key, "", "", "", "", "", "", value])
        for row in report.rows:
            writer.writerow(row.cells())
    return path


def write_markdown(
    report: Report, machine: dict[str, str], csv_path: Path, quick: bool, repeats: int, elapsed: float
) -> None:
    """benchmarks/RESULTS.md: how it was run, the machine, then every table."""
    header = [
        "# Benchmark results",
        "",
        f"`make bench` (`.venv/bin/python benchmarks/run.py{' --quick' if quick else ''}`), "
        f"{time.strftime('%Y-%m-%d %H:%M')}, {repeats} repeats, medians; {elapsed / 60:.1f} min. "
        f"Raw values: `benchmarks/results/{csv_path.name}` on the machine that ran it (the folder is not"
        " committed: every `make bench` writes a new file there).",
        "",
        HISTORY_LINE,
        "",
        "Machine:",
        "",
        *(f"- {k}: {v}" for k, v in machine.items()),
        f"- load average at the end: {load_average()} (other processes "
        "may share the cores: wall times are then noisy, CPU times less so)",
        "",
    ]
    text = "\n".join(header) + "\n" + "\n".join(report.tables)
    RESULTS_MD.write_text(text + changes_section(), encoding="utf-8")


def changes_section() -> str:
    """The before/after part of RESULTS.md as it stands (from CHANGES_HEADING on), or nothing."""
    old = RESULTS_MD.read_text(encoding="utf-8") if RESULTS_MD.exists() else ""
    start = old.find(CHANGES_HEADING)
    return "" if start < 0 else "\n" + old[start:]

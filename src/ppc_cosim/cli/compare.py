"""``ppc-cosim compare DIR...``: the summaries of several result folders side by side.

Reads DIR/summary.csv of each folder (or, without one, computes the
metrics from the run CSVs in DIR with the default roles plant, reference,
controller and the paper's envelope).
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "compare"
HELP = "print the summaries of several result folders side by side"

DEFAULT_METRICS = (
    "rms_x",
    "rms_y",
    "rms_z",
    "max_abs_e_after_transient",
    "envelope_violations",
    "envelope_worst_margin",
    "convergence_time_s",
    "max_abs_tau",
    "chattering",
    "status",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "dirs", nargs="+", metavar="DIR", help="result folders (with summary.csv or run CSVs)"
    )
    parser.add_argument(
        "--metrics",
        default=",".join(DEFAULT_METRICS),
        help="comma-separated summary.csv columns to show (default: %(default)s)",
    )


def load_dir(folder: Path) -> list[dict]:
    """The summary rows of one result folder."""
    from ..cosim.results import read_run_csv, read_summary, summary_row
    from ..cosim.scenario import MetricsSpec
    from ..errors import PpcCosimError

    if not folder.is_dir():
        raise PpcCosimError(f"{folder}: no such result folder")
    summary = folder / "summary.csv"
    if summary.is_file():
        return read_summary(summary)
    runs = sorted(p for p in folder.glob("*.csv") if not p.name.endswith(".failed.csv"))
    if not runs:
        raise PpcCosimError(f"{folder}: neither summary.csv nor run CSVs; expected a ppc-cosim result folder")
    spec = MetricsSpec(plant="plant", reference="reference", controller="controller")
    rows = []
    for path in runs:
        frame = read_run_csv(path)
        rows.append(summary_row(path.stem, "ok", "", {c: frame[c].to_numpy() for c in frame.columns}, spec))
    return rows


def run(args: argparse.Namespace) -> int:
    from ..cosim.results import SUMMARY_COLUMNS, format_comparison
    from ..errors import PpcCosimError

    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()]
    unknown = [m for m in metrics if m not in SUMMARY_COLUMNS]
    if unknown:
        raise PpcCosimError(
            f"--metrics: unknown column(s) {', '.join(unknown)}; "
            f"expected some of {', '.join(SUMMARY_COLUMNS)}"
        )
    summaries = {folder: load_dir(Path(folder)) for folder in args.dirs}
    print(format_comparison(summaries, metrics))
    return 0

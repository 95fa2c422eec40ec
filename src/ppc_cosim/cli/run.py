"""``ppc-cosim run SCENARIO``: run a scenario file (every run it declares) and write its results.

Builds the package's FMUs the scenario names but lacks (for its ``robot``).
Writes one CSV per run (NAME.csv, or NAME.failed.csv if the run ended
early), summary.csv and, with --figures, figures/ into --out (default
results/<scenario name>). Exits 1 if a run failed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..cosim.scenario import ALGORITHMS
from ._options import add_start_options, start_settings

NAME = "run"
HELP = "run a scenario file and write its CSVs and summary.csv"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML, see docs/scenarios.md)")
    add_scenario_options(parser)
    add_start_options(parser)
    parser.add_argument("--figures", action="store_true", help="also draw the figures into OUT/figures")
    from ._options import add_figure_options

    add_figure_options(parser)


def add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """--out, --master, --stop, --fmus and --engine: the options of a command that runs a scenario."""
    from ..cosim.engines import ENGINES

    parser.add_argument("--out", metavar="DIR", help="output folder (default: results/<scenario name>)")
    parser.add_argument(
        "--master", choices=ALGORITHMS, help="master algorithm, overriding the scenario's (default: its own)"
    )
    parser.add_argument(
        "--stop",
        type=float,
        metavar="SECONDS",
        help="stop time in s, overriding the scenario's (for a quick look)",
    )
    parser.add_argument(
        "--fmus", metavar="DIR", help="take every FMU file from DIR instead of the scenario's paths"
    )
    parser.add_argument(
        "--engine",
        default="fmpy",
        help=f"co-simulation engine: {' or '.join(sorted(ENGINES))} (default: fmpy)",
    )


def add_cluster_options(parser: argparse.ArgumentParser, task: str = "task") -> None:
    """--workers or --scheduler (one of them), --retries: where a command's Dask tasks run."""
    from ..cosim.sweep import DEFAULT_RETRIES

    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="LocalCluster worker processes (default: the cores)"
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (default: a LocalCluster on this machine)",
    )
    parser.add_argument(
        "--retries",
        type=int,
        default=DEFAULT_RETRIES,
        metavar="N",
        help=f"Dask retries of a {task} whose worker died or that raised (default: {DEFAULT_RETRIES})",
    )


def cluster_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of the cluster options, --engine, --no-figures and the figure options
    (--figure-format, --dpi) for run_sweep/run_tune."""
    from ._options import figure_options

    return {
        "scheduler": args.scheduler,
        "workers": args.workers,
        "engine": args.engine,
        "retries": args.retries,
        "figures": not args.no_figures,
        "figure_options": figure_options(args),
    }


def cluster_summary(args: argparse.Namespace, workers: int, figures: list[Path], out: Path) -> str:
    """'N worker(s) of <cluster>' and, if any were drawn, ', K figures in OUT/figures'."""
    where = f"the Dask cluster at {args.scheduler}" if args.scheduler else "a LocalCluster"
    drawn = f", {len(figures)} figures in {out / 'figures'}" if figures else ""
    return f"{workers} worker(s) of {where}{drawn}"


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..cosim.engines import engine_named
    from ..cosim.provenance import Invocation
    from ..cosim.run_report import format_run_report
    from ..cosim.runner import build_missing_fmus, run_scenario
    from ..cosim.scenario import load_scenario
    from . import paper as paper_command
    from ._options import figure_options

    options = figure_options(args)  # a bad --figure-format is refused before anything runs
    scenario = load_scenario(args.scenario).with_options(
        algorithm=args.master, stop=args.stop, fmu_dir=args.fmus, **start_settings(args)
    )
    engine_named(args.engine).check_scenario(scenario)  # an engine that cannot run it says so first
    out = Path(args.out) if args.out else Path("results") / scenario.name
    build_missing_fmus([scenario])  # the package's FMUs, for the scenario's robot (as paper, tune)
    results = run_scenario(scenario, out, engine=args.engine, invocation=Invocation.from_args(args))
    if args.figures:
        paper_command.draw_figures(results, out / "figures", scenario, options)
    print(f"{scenario.name}: {len(results)} run(s) into {out} ({scenario.algorithm})")
    print(format_run_report(scenario, results))
    failed = [r for r in results if not r.ok]
    for r in failed:
        print(f"ppc-cosim run: {r.message}", file=sys.stderr)
    if failed:
        print(
            f"ppc-cosim run: {scenario.path}: {len(failed)} of {len(results)} run(s) did not complete "
            f"(summary.csv in {out})",
            file=sys.stderr,
        )
    return 1 if failed else 0

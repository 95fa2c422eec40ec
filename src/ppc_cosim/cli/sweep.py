"""``ppc-cosim sweep SCENARIO``: run the scenario's [sweep] (a grid or a seeded Monte Carlo over
start values, for each of its runs) on Dask.

Every (point, run) is validated against the FMUs before anything is
submitted. The runs go to a LocalCluster of --workers processes (default:
this machine's cores, one thread each), or with --scheduler ADDRESS to an
existing Dask cluster, whose workers need ppc-cosim installed and the FMU
files at the same paths. Writes into --out (default results/<scenario
name>): sweep.csv (one row per run: point, run, the swept values, the
summary metrics, the status), sweep.log (the FMUs' messages),
figures/rms_vs_LABEL.png and figures/envelope_map.png, and with --run-csvs every
run's CSV in runs/. A run that fails is a row with status failed: the sweep
still completes and exits 0; it exits 1 only if it could not run
(docs/robustness.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..cosim.plotting import FigureOptions
    from ..cosim.scenario import Scenario

NAME = "sweep"
HELP = "run a scenario's [sweep] table (grid or Monte Carlo over start values) on Dask"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ._options import add_deprecated_alias, add_figure_options, add_start_options
    from .run import add_cluster_options, add_scenario_options

    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file with a [sweep] table")
    add_scenario_options(parser)
    add_start_options(parser)
    add_cluster_options(parser)
    parser.add_argument("--run-csvs", action="store_true", help="also write every run's CSV into OUT/runs")
    add_deprecated_alias(parser, "--csv", "--run-csvs", dest="run_csvs", flag=True)
    parser.add_argument("--no-figures", action="store_true", help="do not draw the figures")
    add_figure_options(parser)
    parser.add_argument(
        "--replot",
        action="store_true",
        help="run nothing: redraw the figures and print the tables from OUT/sweep.csv",
    )


def run(args: argparse.Namespace) -> int:
    from ..cosim.engines import engine_named
    from ..cosim.runner import build_missing_fmus
    from ..cosim.scenario import load_scenario, plan_sweep
    from ..cosim.sweep import format_sweep_tables, run_sweep
    from ._options import figure_options, start_settings
    from .run import cluster_settings, cluster_summary

    _check_options(args)
    options = figure_options(args)  # a bad --figure-format or --dpi is refused before anything runs
    scenario = load_scenario(args.scenario).with_options(
        algorithm=args.master, stop=args.stop, fmu_dir=args.fmus, **start_settings(args)
    )
    if scenario.sweep is None:
        plan_sweep(scenario)  # raises the one-line "no [sweep] table" error
    out = Path(args.out) if args.out else Path("results") / scenario.name
    if args.replot:
        return _replot(scenario, out, options)
    engine_named(args.engine)  # an unknown engine is refused before anything is built or started
    build_missing_fmus([scenario])
    result = run_sweep(scenario, out, keep_csv=args.run_csvs, **cluster_settings(args))
    print(format_sweep_tables(result.rows, result.spec))
    print()
    cluster = cluster_summary(args, result.workers, result.figures, out)
    print(f"{scenario.name}: {len(result.rows)} run(s), {len(result.failed)} did not complete; on {cluster}")
    print(f"sweep.csv: {result.csv}")
    return 0


SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss")
"""The Dask address schemes a scheduler on another process or machine can have."""


def _check_options(args: argparse.Namespace) -> None:
    """Refuse --retries < 0, --workers < 1 and a --scheduler that is no Dask address, before anything."""
    from ..errors import PpcCosimError

    if args.retries < 0:
        raise PpcCosimError(f"--retries {args.retries}: expected an integer >= 0")
    if args.workers is not None and args.workers < 1:
        raise PpcCosimError(f"--workers {args.workers}: expected at least 1 worker")
    if args.scheduler is not None:
        problem = _address_problem(args.scheduler)
        if problem:
            raise PpcCosimError(
                f"--scheduler {args.scheduler!r}: {problem}; expected SCHEME://HOST:PORT with SCHEME one of "
                f"{', '.join(SCHEDULER_SCHEMES)} (e.g. tcp://10.0.0.5:8786)"
            )


def _address_problem(address: str) -> str:
    """Why ``address`` is no Dask scheduler address ("" if it is one); no scheme means tcp, as in Dask."""
    from urllib.parse import urlsplit

    scheme, found, _ = address.partition("://")
    if not found:
        address, scheme = f"tcp://{address}", "tcp"
    if scheme not in SCHEDULER_SCHEMES:
        return f"unknown address scheme {scheme!r}"
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError as exc:
        return f"not an address ({exc})"
    if not parts.hostname:
        return "no host"
    if port is None or port == 0:
        return "no port"
    if parts.path or parts.query or parts.fragment:
        return "more than HOST:PORT after the scheme"
    return ""


def _replot(scenario: Scenario, out: Path, options: FigureOptions) -> int:
    """Figures (in the formats of ``options``) and tables from an existing OUT/sweep.csv."""
    from ..cosim.sweep import format_sweep_tables, make_sweep_figures, read_sweep_csv, sweep_columns
    from ..errors import PpcCosimError, ScenarioError

    spec = scenario.sweep
    if spec is None:  # run() has refused such a scenario already
        raise ScenarioError(f"{scenario.path}: sweep: missing; expected a [sweep] table to replot")
    rows = read_sweep_csv(out / "sweep.csv")
    header = list(rows[0]) if rows else []
    expected = sweep_columns(spec.labels)
    if header != expected:
        raise PpcCosimError(
            f"{out / 'sweep.csv'}: its columns are not those of {scenario.path}'s [sweep]; "
            f"expected {', '.join(expected[: 2 + len(spec.labels)])}, ..."
        )
    figures = make_sweep_figures(rows, spec, out / "figures", scenario.experiment.stop, options)
    print(format_sweep_tables(rows, spec))
    print()
    print(f"{scenario.name}: {len(figures)} figures from {out / 'sweep.csv'} in {out / 'figures'}")
    return 0

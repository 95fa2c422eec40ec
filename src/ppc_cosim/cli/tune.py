"""``ppc-cosim tune SCENARIO``: tune every controller's gains with the same budget (the scenario's
[tune] table), each trial a co-simulation on Dask.

One seeded Optuna study per tuned run (TPE for one objective, NSGA-II for
two or more), the same number of trials each, trial 0 the default gains; the
constraints (peak |tau| budget, chattering bound, no failed run) are the same
for all. The trials run on a LocalCluster of --workers processes (default:
the cores) or on the Dask cluster at --scheduler. Writes into --out (default
results/<scenario name>_tune): study.journal (the studies; --resume goes on
from it without repeating a finished trial), trials.csv, best.toml (the
scenario with each run's best feasible gains: `ppc-cosim run best.toml`),
tune.log (the FMUs' messages) and figures/pareto.png, figures/history.png.
Ctrl-C keeps every finished trial and exits 130 (docs/tuning.md).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

NAME = "tune"
HELP = "tune every controller's gains with the same budget and limits (the scenario's [tune]) on Dask"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ._options import add_figure_options
    from .run import add_cluster_options, add_scenario_options

    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file with a [tune] table")
    add_scenario_options(parser)
    parser.add_argument(
        "--trials", type=int, metavar="N", help="trials per controller (default: the table's)"
    )
    parser.add_argument("--seed", type=int, metavar="K", help="the studies' seed (default: the table's)")
    parser.add_argument("--resume", action="store_true", help="continue the study in OUT (its study.journal)")
    add_cluster_options(parser, task="trial")
    parser.add_argument("--no-figures", action="store_true", help="do not draw the figures")
    add_figure_options(parser)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..cosim.engines import engine_named
    from ..cosim.runner import build_missing_fmus
    from ..cosim.scenario import load_scenario
    from ..cosim.tune import format_tune_summary, read_tune, run_tune
    from ..errors import PpcCosimError
    from ._options import figure_options
    from .run import cluster_settings, cluster_summary

    figure_options(args)  # a bad --figure-format or --dpi is refused before anything runs
    if args.retries < 0:
        raise PpcCosimError(f"--retries {args.retries}: expected an integer >= 0")
    if args.trials is not None and args.trials < 1:
        raise PpcCosimError(f"--trials {args.trials}: expected at least 1 trial per controller")
    if args.seed is not None and args.seed < 0:
        raise PpcCosimError(f"--seed {args.seed}: expected an integer >= 0")
    scenario = load_scenario(args.scenario).with_options(
        algorithm=args.master, stop=args.stop, fmu_dir=args.fmus
    )
    spec = read_tune(scenario)
    if args.seed is not None:
        spec = replace(spec, seed=args.seed)
    engine_named(args.engine)
    out = Path(args.out) if args.out else Path("results") / f"{scenario.name}_tune"
    build_missing_fmus([scenario])
    result = run_tune(scenario, spec, out, trials=args.trials, resume=args.resume, **cluster_settings(args))
    labels = {r.run: r.labels for r in spec.runs}
    print(format_tune_summary(result.rows, spec, labels, result.limits))
    print()
    rate = result.evaluated / result.wall_time_s * 60.0 if result.wall_time_s > 0 else 0.0
    cluster = cluster_summary(args, result.workers, result.figures, out)
    print(
        f"{scenario.name}: {result.evaluated} trial(s) in {result.wall_time_s:.0f} s ({rate:.1f} trials/min)"
    )
    print(f"on {cluster}; {result.csv}, {result.best_toml}")
    return 0

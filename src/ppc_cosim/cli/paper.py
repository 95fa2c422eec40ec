"""``ppc-cosim paper``: the paper's tracking comparison (Table 4), with the Euler and the RK4 plant.

Runs scenarios/paper.toml (explicit Euler plant at 1 ms, 20 s, the four
controllers) into --out (default results/paper): PPC_STSMC.csv, SMC.csv,
TSMC.csv, FTSMC.csv, summary.csv and figures/; then scenarios/paper_rk4.toml
(RK4 plant) into OUT/rk4. Prints Table 4 with the paper's numbers beside the
measured ones. The FMUs are taken from --fmus (default ./fmus: relative to the
current folder, like the results); missing ones are built there first. With --fmi 3 they are the
FMI 3.0 FMUs (default ./fmus3, built by ``ppc-cosim build --fmi 3``); an FMU of the other edition is
refused. The eight runs go to --workers
processes (default: the number of cores), each the same call as a sequential
run, so the results are identical; a scenario's figures are drawn as soon as
its last run ends, while the other scenario's runs go on. The two folders are locked while the
command runs (a second command into them is refused). On Ctrl-C or SIGTERM the runs going end as
``interrupted``, no further run starts, both summary.csv files list every run (``interrupted`` for
those that did not complete) and the exit status is 130.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ScenarioError
from ._fmi_edition import VERSIONS, add_fmi_option, check_edition, default_fmu_folder
from ._options import add_deprecated_alias, add_start_options, start_settings

if TYPE_CHECKING:
    from ..cosim.plotting import FigureOptions
    from ..cosim.runner import RunResult
    from ..cosim.scenario import RunPlan, Scenario

NAME = "paper"
HELP = "run the paper's comparison (Table 4) with the Euler and the RK4 plant"

SCENARIO_FILES = ("paper.toml", "paper_rk4.toml")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="results/paper", metavar="DIR", help="output folder (default: results/paper)"
    )
    parser.add_argument(
        "--fmus",
        default=None,
        metavar="DIR",
        help="FMU folder; missing FMUs are built there (default: fmus, or fmus3 with --fmi 3)",
    )
    add_fmi_option(parser)
    parser.add_argument(
        "--stop",
        type=float,
        metavar="SECONDS",
        help="stop time in s, overriding the scenarios' 20 s (a quick look)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="runs in parallel processes (default: the number of cores; 1 = sequential)",
    )
    add_deprecated_alias(parser, "--jobs", "--workers", dest="workers", type=int, metavar="N")
    add_start_options(parser)
    from ._options import add_figure_options

    add_figure_options(parser)


def scenarios_dir() -> Path:
    """The example scenarios: the installed package's copy (ppc_cosim/scenarios, in the wheel), else the
    repository's scenarios/ next to src/ (a source checkout)."""
    import ppc_cosim

    package = Path(ppc_cosim.__file__).resolve().parent
    candidates = [package / "scenarios", package.parents[1] / "scenarios"]
    for folder in candidates:
        if all((folder / name).is_file() for name in SCENARIO_FILES):
            return folder
    looked = " and ".join(str(c) for c in candidates)
    raise ScenarioError(
        f"cannot find {' and '.join(SCENARIO_FILES)}: looked in {looked}; reinstall ppc-cosim"
    )


def draw_figures(
    results: Sequence[RunResult], out_dir: Path, scenario: Scenario, options: FigureOptions | None = None
) -> list[Path]:
    """Figures of the completed runs among ``results`` into ``out_dir`` (PNG at 120 dpi by default)."""
    from ..cosim.figures import make_figures
    from ..cosim.results import read_run_csv

    frames = {r.name: read_run_csv(r.csv) for r in results if r.ok and r.csv is not None}
    return make_figures(frames, out_dir, scenario.metrics, options)


def run(args: argparse.Namespace) -> int:
    import os

    from ..cosim.interrupts import command_signals
    from ..cosim.output_dir import locked_output
    from ..cosim.provenance import Invocation, write_provenance
    from ..cosim.runner import build_missing_fmus, check_limits
    from ..cosim.scenario import load_scenario, plan_runs
    from ._options import figure_options

    options = figure_options(args)
    folder = scenarios_dir()
    fmus = args.fmus if args.fmus is not None else default_fmu_folder(args.fmi)
    scenarios = [
        load_scenario(folder / name).with_options(stop=args.stop, fmu_dir=fmus, **start_settings(args))
        for name in SCENARIO_FILES
    ]
    build_missing_fmus(scenarios, fmi_version=VERSIONS[args.fmi])
    check_edition(scenarios, args.fmi)
    plans = [plan_runs(s) for s in scenarios]  # every run of both is validated before any starts
    for plan in (p for runs in plans for p in runs):
        check_limits(plan)
    out = Path(args.out)
    targets = [out, out / "rk4"]
    jobs = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise ScenarioError(f"--workers {jobs}: expected at least 1 worker process")
    figures: dict[int, list[Path]] = {}
    tables = []
    failed = []
    with command_signals(), locked_output(*targets):
        for runs, target in zip(plans, targets, strict=True):
            write_provenance(target, runs, Invocation.from_args(args))
        if jobs > 1:
            per_scenario = _run_parallel(scenarios, plans, targets, jobs, figures, options)
        else:
            per_scenario = _run_sequential(scenarios, plans, targets)
        for k, (scenario, results, target) in enumerate(zip(scenarios, per_scenario, targets, strict=True)):
            drawn = (
                figures[k] if k in figures else draw_figures(results, target / "figures", scenario, options)
            )
            print(f"{scenario.name}: CSVs and summary.csv in {target}, {len(drawn)} figures in figures/")
            tables.append(_table4(scenario, results))
            failed += [r for r in results if not r.ok]
    print()
    print("\n\n".join(tables))
    for r in failed:
        print(f"ppc-cosim paper: {r.message}", file=sys.stderr)
    return 1 if failed else 0


def _table4(scenario: Scenario, results: Sequence[RunResult]) -> str:
    """Table 4 of one scenario's results, with its title (or what a run too short for it allows)."""
    from ..cosim.run_report import covers_window, format_run_report

    label = f"{scenario.path.name}: {scenario.description or scenario.name}"
    table4 = scenario.paper_table4 and covers_window(scenario)
    return format_run_report(scenario, results, f"Table 4 ({label})" if table4 else label)


def _run_parallel(
    scenarios: list[Scenario],
    plans: list[list[RunPlan]],
    targets: list[Path],
    jobs: int,
    figures: dict[int, list[Path]],
    options: FigureOptions,
) -> list[list[RunResult]]:
    """All runs in one pool of ``jobs`` processes (so both cores stay busy); each scenario's summary
    and figures as soon as its last run ends, while the other runs go on (no figures once
    interrupted). On Ctrl-C both summaries are written, and KeyboardInterrupt propagates."""
    from ..cosim.results import write_summary
    from ..cosim.runner import run_jobs_parallel

    pairs = [(plan, target) for runs, target in zip(plans, targets, strict=True) for plan in runs]
    owner = [k for k, runs in enumerate(plans) for _ in runs]
    remaining = [len(runs) for runs in plans]
    finished: dict[int, RunResult] = {}

    def scenario_done(index: int, result: RunResult) -> None:
        finished[index] = result
        k = owner[index]
        remaining[k] -= 1
        if remaining[k] == 0:
            chunk = [finished[i] for i, o in enumerate(owner) if o == k]
            write_summary(targets[k] / "summary.csv", [r.summary for r in chunk])
            if all(r.status != "interrupted" for r in chunk):
                figures[k] = draw_figures(chunk, targets[k] / "figures", scenarios[k], options)

    flat = run_jobs_parallel(pairs, jobs, label="paper", on_result=scenario_done)
    return [[r for r, o in zip(flat, owner, strict=True) if o == k] for k in range(len(plans))]


def _run_sequential(
    scenarios: list[Scenario], plans: list[list[RunPlan]], targets: list[Path]
) -> list[list[RunResult]]:
    """The scenarios one after the other; on Ctrl-C the scenarios not started get a summary of
    ``interrupted`` rows too, and KeyboardInterrupt propagates."""
    from ..cosim.results import write_summary
    from ..cosim.runner import not_started, run_plans

    done: list[list[RunResult]] = []
    try:
        for scenario, runs, target in zip(scenarios, plans, targets, strict=True):
            done.append(run_plans(runs, target, label=scenario.name))
    except KeyboardInterrupt:
        for runs, target in zip(plans[len(done) + 1 :], targets[len(done) + 1 :], strict=True):
            write_summary(target / "summary.csv", [not_started(plan).summary for plan in runs])
        raise
    return done

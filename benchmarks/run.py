"""Benchmark of the co-simulation (``make bench``; not part of ``make test``).

Measures, as medians over several repeats (``--quick``: fewer and shorter):

* paper runs: wall time and real-time factor of each controller with the paper's Euler plant
  (scenarios/paper.toml) and with the RK4 plant (scenarios/paper_rk4.toml) through the FMPy
  master, and the same models stepped in one in-process Python loop with no FMI in between, so
  the FMI overhead ratio (co-simulation wall / in-process wall) comes from the same run;
* the same paper runs with the FMI 3.0 FMUs, each right after its FMI 2.0 run, beside the FMI 2.0
  figures; each must end in the FMI 2.0 run's state, bit for bit;
* the cost of one communication step split into master transfer (fmi2SetReal/fmi2GetReal and
  the master's bookkeeping) and each FMU's fmi2DoStep, in an instrumented copy of the master's
  Gauss-Seidel loop, next to the in-process cost of the same models;
* one fresh `ppc-cosim run` of each paper run next to the naive loop of benchmarks/naive.py (the same
  models written the obvious way), both timed as whole processes, and the targets of issue 17;
* scaling with the number of joints (the paper's 3-DoF arm and a 6-DoF arm: plant + SMC with a
  constant joint-space reference) and with the communication step (1, 0.5, 0.1 ms).

Prints the tables, writes them as CSV to benchmarks/results/ (git-ignored) and the last tables
as benchmarks/RESULTS.md (benchmarks/HISTORY.md keeps the earlier figures, by hand). The FMUs of
both editions are built from the working tree into a temporary folder.

The pieces: report.py (tables, CSV, RESULTS.md), machine.py, derived_scenarios.py,
inprocess.py (the loops without FMI), naive.py (the naive loop), instrumented.py (the timed master
loop), measure.py (one co-simulation next to its in-process loop), and one module per group of
tables: paper_runs.py, editions.py (FMI 2.0 vs FMI 3.0), step_split.py, fresh_runs.py, scaling.py.
compare_revisions.py measures git revisions against each other (the before/after table of RESULTS.md).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from editions import editions_section, fmi3_runs
from fresh_runs import fresh_section
from machine import machine_info
from paper_runs import paper_section, targets_section
from report import RESULTS_MD, Report, write_csv, write_markdown
from scaling import joints_section, step_section
from step_split import split_section

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.cosim.build_fmi3 import build_fmi3_fmus
from ppc_cosim.models.robots import ARM_6DOF_URDF, PAPER_URDF


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats and shorter runs (a smoke test)")
    parser.add_argument(
        "--repeats", type=int, default=None, help="repeats per measurement (default 5; quick 3)"
    )
    parser.add_argument("--stop", type=float, default=None, help="simulated time of the paper runs, s (20)")
    parser.add_argument("--no-markdown", action="store_true", help="write the CSV only, not RESULTS.md")
    args = parser.parse_args(argv)
    args.repeats = args.repeats or (3 if args.quick else 5)
    return args


def _measure(report: Report, work: Path, repeats: int, stop: float, short: float) -> None:
    """Build the FMUs into ``work`` and run every section (paper runs of ``stop`` s, the rest ``short`` s)."""
    fmus3, fmus6, fmi3 = work / "fmus3", work / "fmus6", work / "fmi3_fmus3"
    print(f"building the FMUs from {Path(build_fmus.__code__.co_filename).parent} ...", flush=True)
    build_fmus(fmus3)
    build_fmus(fmus6, robot_urdf=ARM_6DOF_URDF, names=["Manipulator", "SMC"])
    build_fmi3_fmus(fmi3, PAPER_URDF)
    fmi3_paper = fmi3_runs(fmi3, stop)
    paper = paper_section(report, fmus3, repeats, stop, fmi3_paper)
    editions_section(report, {key: case.stats for key, case in paper.items()}, fmi3_paper)
    split_section(report, fmus3, repeats, stop)
    fresh_section(report, fmus3, repeats, stop, work, paper)
    joints_section(report, {3: fmus3, 6: fmus6}, repeats, short, work)
    step_section(report, fmus3, repeats, short, work)
    targets_section(report, paper)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the tables, write the CSV and (unless --no-markdown) RESULTS.md."""
    args = _arguments(argv)
    stop = args.stop or (2.0 if args.quick else 20.0)
    short = 0.5 if args.quick else 2.0
    started = time.perf_counter()
    machine = machine_info()
    print("\n".join(f"{k}: {v}" for k, v in machine.items()), flush=True)
    report = Report()
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_bench_") as tmp:
        _measure(report, Path(tmp), args.repeats, stop, short)
    path = write_csv(report, machine, args.quick)
    if not args.no_markdown:
        write_markdown(report, machine, path, args.quick, args.repeats, time.perf_counter() - started)
    print(f"written {path}" + ("" if args.no_markdown else f" and {RESULTS_MD}"), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The fresh-process section: one `ppc-cosim run` of each paper run next to the naive loop
(benchmarks/naive.py), each timed from its process's start to its exit; then the targets of issue 17.

A case is one controller with one plant integrator: scenarios/paper.toml (or paper_rk4.toml) cut to
that controller (PPC_STSMC with the paper's phi_max = 1e6, as the shipped file sets), written to the
benchmark's work folder. The ratio is ppc-cosim run wall / naive loop wall of the same repeat.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from derived_scenarios import SCENARIOS, single_run
from paper_runs import Cases
from report import Report, Stat, fmt

NAIVE = Path(__file__).resolve().parent / "naive.py"
CONTROLLERS = ("PPC_STSMC", "SMC", "TSMC", "FTSMC")
STEP_TARGET = 45.0
"""us: the co-simulation loop per step of every paper run at most this (issue 17)."""
FRESH_RTF_TARGET = 20.0
"""Real-time factor of one fresh `ppc-cosim run`, loading included, at least this (issue 17)."""
RATIO_TARGET = 0.5
"""`ppc-cosim run` wall / naive loop wall at most this (issue 17)."""
HEADER = [
    "controller",
    "plant",
    "ppc-cosim run s",
    "RTF (fresh)",
    "naive loop s",
    "run / naive",
    "max dq rad",
]
NOTE = (
    "Each figure is a whole process, from its start to its exit: `ppc-cosim run` of the one-run scenario "
    "(loading the FMUs, the run, its CSV and summary.csv) and `python benchmarks/naive.py` (the same models "
    "written the obvious way: numpy arrays, Pinocchio calls, no FMI, no caching, no precomputed reference; "
    "its rows written with np.savetxt). max dq: the largest |q naive - q co-simulation| over the run (the "
    "naive RK4 does not locate friction reversals, the project's does)."
)


def _timed(command: list[str]) -> tuple[float, str]:
    """(wall s, stdout) of one process; raises with its stderr if it fails."""
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()[-500:]}")
    return wall, done.stdout


def _deviation(naive_csv: Path, run_csv: Path) -> float:
    """The largest |q naive - q co-simulation| over the run, rad (the run's row k + 1 is the naive row k)."""
    naive = np.loadtxt(naive_csv, delimiter=",")
    with run_csv.open(encoding="utf-8") as stream:
        names = stream.readline().strip().split(",")
    columns = [names.index(f"plant.q[{i}]") for i in (1, 2, 3)]
    run = np.loadtxt(run_csv, delimiter=",", skiprows=2, usecols=columns)
    return float(np.max(np.abs(naive[: len(run), 1:4] - run)))


def _measure(case: tuple[str, str, Path, float], out: Path, stats: dict[str, Stat]) -> None:
    """One repeat: the CLI run, then the naive loop; the first repeat also compares their joint angles."""
    controller, integrator, scenario, stop = case
    wall, _ = _timed([sys.executable, "-m", "ppc_cosim.cli", "run", str(scenario), "--out", str(out)])
    naive = [
        sys.executable,
        str(NAIVE),
        controller,
        integrator,
        "--stop",
        f"{stop:g}",
        "--out",
        str(out / "naive.csv"),
    ]
    naive_wall, _ = _timed(naive)
    stats["wall"].add(wall)
    stats["naive"].add(naive_wall)
    stats["ratio"].add(wall / naive_wall)
    stats["rtf"].add(stop / wall)
    if not stats["deviation"].values:
        stats["deviation"].add(_deviation(out / "naive.csv", out / "fresh.csv"))


def _case_line(
    report: Report, case: tuple[str, str, Path, float], repeats: int, work: Path
) -> dict[str, Stat]:
    """Measure one case ``repeats`` times; its CSV rows; its statistics."""
    controller, integrator, _, _ = case
    stats = {key: Stat() for key in ("wall", "naive", "ratio", "rtf", "deviation")}
    for _ in range(repeats):
        _measure(case, work / f"fresh_{integrator}_{controller}", stats)
    for key, quantity, unit in (
        ("wall", "ppc-cosim run wall", "s"),
        ("rtf", "real-time factor (fresh)", "1"),
        ("naive", "naive loop wall", "s"),
        ("ratio", "run / naive", "1"),
        ("deviation", "max |q naive - q co-simulation|", "rad"),
    ):
        report.add("fresh", f"{controller} {integrator}", quantity, unit, stats[key])
    return stats


def fresh_section(report: Report, fmu_dir: Path, repeats: int, stop: float, work: Path, cases: Cases) -> None:
    """The fresh-process table of every paper run, then issue 17's targets (with the paper's us/step)."""
    lines, measured = [], {}
    for integrator, path in SCENARIOS.items():
        for controller in CONTROLLERS:
            case = (controller, integrator, single_run(path, controller, fmu_dir, work, stop), stop)
            stats = measured[(integrator, controller)] = _case_line(report, case, repeats, work)
            lines.append(
                [
                    controller,
                    integrator,
                    fmt(stats["wall"].median),
                    fmt(stats["rtf"].median, 3),
                    fmt(stats["naive"].median),
                    fmt(stats["ratio"].median),
                    f"{stats['deviation'].median:.2g}",
                ]
            )
    title = f"Fresh processes: `ppc-cosim run` against the naive loop ({stop:g} s simulated)"
    report.table(title, HEADER, lines, NOTE)
    _targets(report, cases, measured)


def _targets(report: Report, cases: Cases, measured: dict[tuple[str, str], dict[str, Stat]]) -> None:
    """Issue 17's three targets for each paper run: met or not met."""
    lines = []
    for (integrator, controller), stats in measured.items():
        rtf, ratio = stats["rtf"], stats["ratio"]
        step = cases[(integrator, controller)].stats["step"].median
        checks = (step <= STEP_TARGET, rtf.median >= FRESH_RTF_TARGET, ratio.median <= RATIO_TARGET)
        lines.append(
            [
                f"{controller} {integrator}",
                f"{fmt(step)} ({'met' if checks[0] else 'not met'})",
                f"{fmt(rtf.median, 3)} ({'met' if checks[1] else 'not met'})",
                f"{fmt(ratio.median)} ({'met' if checks[2] else 'not met'})",
            ]
        )
    report.table(
        "Targets (issue 17)",
        [
            "paper run",
            f"co-sim us/step <= {STEP_TARGET:g}",
            f"RTF fresh >= {FRESH_RTF_TARGET:g}",
            f"run / naive <= {RATIO_TARGET:g}",
        ],
        lines,
        "us/step: the steady co-simulation loop (paper runs table); RTF fresh, run / naive: the table above.",
    )

"""The paper runs section (each controller with the Euler and the RK4 plant, FMI 2.0; the FMI 3.0 runs
beside them) and the targets of issue 6."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from derived_scenarios import SCENARIOS, plans
from editions import Fmi3Runs
from inprocess import inprocess_paper_run
from measure import (
    add_pair,
    controller_start,
    measure_pair,
    new_stats,
    plant_settings,
    real_time_factors,
    report_stats,
)
from report import Report, Stat, fmt

from ppc_cosim.cosim.scenario import RunPlan

MEASURED = ("wall", "cpu", "step", "in_wall", "in_step", "ratio", "ratio_step")
REPORTED = ("wall", "cpu", "rtf", "rtf_cpu", "step", "in_wall", "in_step", "ratio", "ratio_step")
HEADER = [
    "controller",
    "plant",
    "co-sim wall s",
    "RTF",
    "RTF best",
    "RTF (CPU)",
    "co-sim us/step",
    "in-process wall s",
    "in-process us/step",
    "overhead (wall)",
    "overhead (step)",
]
NOTE = (
    "RTF = simulated time / wall time (best: of the repeats; CPU: / CPU time of the process). "
    "Wall times include loading "
    "and initialising the FMUs (co-sim) or building the models (in-process); us/step is the "
    "steady loop. Overhead = co-simulation / in-process of the same models (final states agree "
    "to 1e-9 rad)."
)
OVERHEAD_TARGET = 1.15
"""co-simulation wall / in-process wall of every paper run at most this (issue 6)."""
RTF_TARGET = 10.0
"""real-time factor of the PPC_STSMC paper run (Euler plant) at least this on one core (issue 6)."""


@dataclass
class PaperCase:
    """One paper run (a controller with one plant integrator) and its repeated measurements."""

    plan: RunPlan
    stats: dict[str, Stat] = field(default_factory=lambda: new_stats(MEASURED))

    @property
    def simulated(self) -> float:
        """Simulated time, s."""
        return self.plan.experiment.stop - self.plan.experiment.start

    def measure(self) -> np.ndarray:
        """One co-simulation and one in-process loop of the run (their final states must agree); returns
        the co-simulation's last recorded row."""
        e = self.plan.experiment
        integrator, substeps = plant_settings(self.plan)
        pair = measure_pair(
            self.plan,
            lambda: inprocess_paper_run(
                self.plan.name, integrator, substeps, e.stop, e.step, start=controller_start(self.plan)
            ),
            check_joints=3,
        )
        add_pair(self.stats, pair)
        return pair.final

    def table_line(self) -> list[str]:
        """The case's line of the paper table (medians; 'RTF best' is the largest)."""
        s = self.stats
        integrator, substeps = plant_settings(self.plan)
        return [
            self.plan.name,
            f"{integrator} x{substeps}",
            fmt(s["wall"].median),
            fmt(s["rtf"].median, 3),
            fmt(max(s["rtf"].values), 3),
            fmt(s["rtf_cpu"].median, 3),
            fmt(s["step"].median),
            fmt(s["in_wall"].median),
            fmt(s["in_step"].median),
            fmt(s["ratio"].median),
            fmt(s["ratio_step"].median),
        ]


Cases = dict[tuple[str, str], PaperCase]
"""The paper runs by (plant integrator of the scenario file, controller)."""


def paper_section(report: Report, fmu_dir: Path, repeats: int, stop: float, fmi3: Fmi3Runs) -> Cases:
    """The paper table; returns the measured cases. Each case of ``fmi3`` (same keys) is measured right
    after the FMI 2.0 run and must end in its state."""
    cases = {
        (integrator, plan.name): PaperCase(plan)
        for integrator, path in SCENARIOS.items()
        for plan in plans(path, stop, fmu_dir)
    }
    for _ in range(repeats):
        for key, case in cases.items():
            final = case.measure()
            if key in fmi3:
                fmi3[key].measure(final)
    for case in cases.values():
        real_time_factors(case.stats, case.simulated)
        integrator, substeps = plant_settings(case.plan)
        report_stats(report, "paper", f"{case.plan.name} {integrator}x{substeps}", case.stats, REPORTED)
    simulated = next(iter(cases.values())).simulated
    report.table(
        f"Paper runs ({simulated:g} s simulated, communication step 1 ms, FMPy master, Gauss-Seidel)",
        HEADER,
        [case.table_line() for case in cases.values()],
        NOTE,
    )
    return cases


def targets_section(report: Report, cases: Cases) -> None:
    """The targets of issue 6 against the paper runs' medians: met or not met."""
    ppc = cases[("euler", "PPC_STSMC")].stats
    ratios = [case.stats["ratio"].median for case in cases.values()]
    lines = [
        [
            f"FMI overhead, co-sim wall / in-process wall <= {OVERHEAD_TARGET:g}",
            f"{fmt(min(ratios))} to {fmt(max(ratios))} (PPC_STSMC Euler {fmt(ppc['ratio'].median)})",
            "met" if max(ratios) <= OVERHEAD_TARGET else "not met",
        ],
        [
            f"Paper run, PPC_STSMC: real-time factor >= {RTF_TARGET:g} on one core",
            f"{fmt(ppc['rtf'].median, 3)} (wall), {fmt(ppc['rtf_cpu'].median, 3)} (CPU), "
            f"{cases[('euler', 'PPC_STSMC')].simulated:g} s runs",
            "met" if ppc["rtf"].median >= RTF_TARGET else "not met",
        ],
    ]
    report.table("Targets (issue 6)", ["target", "measured (median)", ""], lines)

"""FMI 2.0 vs FMI 3.0: the paper runs with the FMI 3.0 FMUs (``ppc-cosim build --fmi 3``).

Each FMI 3.0 run is measured right after the FMI 2.0 run of the same case in the paper section's
repeat loop, so both editions see the same load, and must end in the same state bit for bit: its
last recorded row (every column, plant.q among them) byte-identical to the FMI 2.0 run's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from derived_scenarios import SCENARIOS, plans
from measure import cosim_run, new_stats, plant_q, plant_settings, real_time_factors, report_stats
from report import Report, Stat, fmt

from ppc_cosim.cosim.scenario import RunPlan

MEASURED = ("wall", "cpu", "step")
REPORTED = ("wall", "cpu", "rtf", "rtf_cpu", "step")
HEADER = [
    "controller",
    "plant",
    "FMI 2.0 wall s",
    "FMI 3.0 wall s",
    "FMI 2.0 RTF",
    "FMI 3.0 RTF",
    "FMI 2.0 us/step",
    "FMI 3.0 us/step",
    "3.0 / 2.0 (step)",
    "max dq rad",
]
NOTE = (
    "The same scenario files and master; each FMI 3.0 run right after the FMI 2.0 run of the same case "
    "(the paper runs table's FMI 2.0 figures). RTF = simulated time / wall time, loading included; us/step "
    "is the steady loop. max dq: the largest |q FMI 3.0 - q FMI 2.0| of the last row, over the joints; "
    "the benchmark stops unless the whole last row is bit-identical."
)


@dataclass
class Fmi3Run:
    """The FMI 3.0 co-simulation of one paper run and its repeated measurements."""

    plan: RunPlan
    stats: dict[str, Stat] = field(default_factory=lambda: new_stats(MEASURED))
    deviation: float = 0.0
    """rad: the largest |q FMI 3.0 - q FMI 2.0| of the last row seen so far."""

    def measure(self, fmi2_final: np.ndarray) -> None:
        """One co-simulation; its last row must be the FMI 2.0 run's ``fmi2_final``, bit for bit."""
        wall, cpu, per_step, final = cosim_run(self.plan)
        dq = float(np.max(np.abs(plant_q(self.plan, final, 3) - plant_q(self.plan, fmi2_final, 3))))
        self.deviation = max(self.deviation, dq)
        if final.tobytes() != fmi2_final.tobytes():
            differ = [n for n, a, b in zip(self.plan.column_names, final, fmi2_final, strict=True) if a != b]
            raise RuntimeError(
                f"{self.plan.name}: the FMI 3.0 run ends in another state than the FMI 2.0 run "
                f"(max |dq| {dq:g} rad; columns differing: {', '.join(differ) or 'sign of zero or NaN'})"
            )
        for key, value in zip(MEASURED, (wall, cpu, per_step * 1e6), strict=True):
            self.stats[key].add(value)


Fmi3Runs = dict[tuple[str, str], Fmi3Run]
"""The FMI 3.0 paper runs by (plant integrator of the scenario file, controller)."""


def fmi3_runs(fmu_dir: Path, stop: float) -> Fmi3Runs:
    """The paper runs (Euler and RK4 plant, every controller) with the FMI 3.0 FMUs of ``fmu_dir``."""
    return {
        (integrator, plan.name): Fmi3Run(plan)
        for integrator, path in SCENARIOS.items()
        for plan in plans(path, stop, fmu_dir)
    }


def editions_section(report: Report, fmi2: Mapping[tuple[str, str], dict[str, Stat]], runs: Fmi3Runs) -> None:
    """The FMI 2.0 vs FMI 3.0 table, a line per FMI 3.0 run; ``fmi2``: the paper section's statistics of
    the FMI 2.0 runs (real-time factors included), by the same keys."""
    lines = []
    for key, run in runs.items():
        old, new, plan = fmi2[key], run.stats, run.plan
        integrator, substeps = plant_settings(plan)
        case = f"{plan.name} {integrator}x{substeps}"
        real_time_factors(new, plan.experiment.stop - plan.experiment.start)
        report_stats(report, "fmi3", case, new, REPORTED)
        report.add("fmi3", case, "max |q FMI 3.0 - q FMI 2.0|", "rad", Stat([run.deviation]))
        lines.append(
            [
                plan.name,
                f"{integrator} x{substeps}",
                fmt(old["wall"].median),
                fmt(new["wall"].median),
                fmt(old["rtf"].median, 3),
                fmt(new["rtf"].median, 3),
                fmt(old["step"].median),
                fmt(new["step"].median),
                fmt(new["step"].median / old["step"].median),
                f"{run.deviation:.2g}",
            ]
        )
    report.table("FMI 2.0 vs FMI 3.0: paper runs", HEADER, lines, NOTE)

"""The scaling sections: cost per step against the number of joints and against the communication step."""

from __future__ import annotations

from pathlib import Path

import measure
from derived_scenarios import SCENARIOS, joint_scenario, plans, run_plan, with_step
from inprocess import InprocessRun, inprocess_joint_run, inprocess_paper_run
from report import Report, fmt

from ppc_cosim.models.robots import ARM_6DOF_URDF, PAPER_URDF

JOINT_URDFS = {3: PAPER_URDF, 6: ARM_6DOF_URDF}
JOINT_H = 1e-3
"""s: the communication step of the joint-scaling runs (the scenario's)."""
COMM_STEPS = (1.0e-3, 0.5e-3, 0.1e-3)
"""s: the communication steps of the PPC_STSMC paper run compared."""
JOINT_HEADER = [
    "joints",
    "FMI values/step",
    "co-sim us/step",
    "in-process us/step",
    "overhead (step)",
    "RTF (loop)",
]
STEP_HEADER = [
    "step ms",
    "steps",
    "co-sim wall s",
    "RTF",
    "co-sim us/step",
    "in-process us/step",
    "overhead (wall)",
]


def _joint_line(report: Report, n: int, fmu_dir: Path, repeats: int, stop: float, work: Path) -> list[str]:
    """Measure plant + SMC of ``n`` joints; its CSV rows and its table line."""
    (plan,) = plans(joint_scenario(work, fmu_dir, n), stop)
    stats = measure.new_stats(("wall", "step", "in_wall", "in_step", "ratio_step"))
    for _ in range(repeats):
        measure.add_pair(
            stats, measure.measure_pair(plan, lambda: inprocess_joint_run(JOINT_URDFS[n], stop, JOINT_H), n)
        )
    measure.report_stats(report, "joints", f"{n} joints", stats, stats)
    step = stats["step"].median  # us
    return [
        f"{n} ({JOINT_URDFS[n].name})",
        str(sum(len(i.reads) + len(i.inputs) for i in plan.instances)),
        fmt(step),
        fmt(stats["in_step"].median),
        fmt(stats["ratio_step"].median),
        fmt(stop / (step * 1e-6 * plan.experiment.steps), 3),
    ]


def joints_section(report: Report, fmu_dirs: dict[int, Path], repeats: int, stop: float, work: Path) -> None:
    """The joints table: Manipulator + SMC of 3 and 6 joints (FMUs built for each in ``fmu_dirs``)."""
    lines = [_joint_line(report, n, fmu_dir, repeats, stop, work) for n, fmu_dir in fmu_dirs.items()]
    report.table(
        f"Joints: Manipulator (Euler 1 ms) + SMC, constant reference, {stop:g} s",
        JOINT_HEADER,
        lines,
        "FMI values/step: the values the master sets and gets per step (every output is read for recording).",
    )


def _step_line(report: Report, h: float, fmu_dir: Path, repeats: int, stop: float, work: Path) -> list[str]:
    """Measure the PPC_STSMC paper run with communication step ``h`` s; its CSV rows and table line."""
    plan = run_plan(with_step(SCENARIOS["euler"], h, fmu_dir, work), stop)
    integrator, substeps = measure.plant_settings(plan)
    stats = measure.new_stats(("wall", "step", "in_wall", "in_step", "ratio"))

    def inprocess() -> InprocessRun:
        return inprocess_paper_run(
            "PPC_STSMC", integrator, substeps, stop, h, start=measure.controller_start(plan)
        )

    for _ in range(repeats):
        measure.add_pair(stats, measure.measure_pair(plan, inprocess))
    measure.real_time_factors(stats, stop)
    reported = ("wall", "rtf", "step", "in_wall", "in_step", "ratio")
    measure.report_stats(report, "communication step", f"h = {h * 1e3:g} ms", stats, reported)
    return [
        f"{h * 1e3:g}",
        str(plan.experiment.steps),
        fmt(stats["wall"].median),
        fmt(stats["rtf"].median, 3),
        fmt(stats["step"].median),
        fmt(stats["in_step"].median),
        fmt(stats["ratio"].median),
    ]


def step_section(report: Report, fmu_dir: Path, repeats: int, stop: float, work: Path) -> None:
    """The communication step table: the PPC_STSMC paper run (Euler plant) at each of COMM_STEPS."""
    lines = [_step_line(report, h, fmu_dir, repeats, stop, work) for h in COMM_STEPS]
    report.table(
        f"Communication step: PPC_STSMC paper run (Euler plant, 1 substep per step), {stop:g} s simulated",
        STEP_HEADER,
        lines,
    )

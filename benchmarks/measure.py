"""One measurement: a co-simulation through the FMPy master next to the in-process loop of the same models.

The quantities (wall times, loop time per step, overhead ratios, real-time factors) are named
once in QUANTITIES, so every table and CSV section labels them the same way.
"""

from __future__ import annotations

import contextlib
import io
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from inprocess import InprocessRun
from report import Report, Stat

from ppc_cosim.cosim.master import simulate
from ppc_cosim.cosim.scenario import RunPlan

QUANTITIES = {
    "wall": ("co-simulation wall", "s"),
    "cpu": ("co-simulation CPU", "s"),
    "rtf": ("real-time factor (wall)", "1"),
    "rtf_cpu": ("real-time factor (CPU)", "1"),
    "step": ("co-simulation loop per step", "us"),
    "in_wall": ("in-process wall", "s"),
    "in_step": ("in-process loop per step", "us"),
    "ratio": ("FMI overhead ratio (wall)", "1"),
    "ratio_step": ("FMI overhead ratio (per step)", "1"),
}
"""key: (CSV quantity, unit) of every quantity a section may report."""
AGREEMENT = 1e-9
"""rad: the largest difference allowed between the co-simulation's and the in-process loop's final q."""


class _StepClock:
    """progress() callback of the master: the loop's steady per-step time, from the chunk reports."""

    def __init__(self) -> None:
        self.marks: list[tuple[int, float]] = []

    def __call__(self, done: int, total: int) -> None:
        self.marks.append((done, time.perf_counter()))

    def per_step(self) -> float:
        """s per step between the first and the last chunk report (NaN with fewer than two)."""
        if len(self.marks) < 2:
            return float("nan")
        (k0, t0), (k1, t1) = self.marks[0], self.marks[-1]
        return (t1 - t0) / (k1 - k0)


def cosim_run(plan: RunPlan) -> tuple[float, float, float, np.ndarray]:
    """simulate(plan) once: (wall s, CPU s, loop s/step, the last recorded row)."""
    clock = _StepClock()
    cpu = time.process_time()
    started = time.perf_counter()
    with contextlib.redirect_stderr(io.StringIO()):  # the PPC FMU logs its Lemma 2 warning at every start
        outcome = simulate(plan, None, clock)
    wall = time.perf_counter() - started
    cpu = time.process_time() - cpu
    if not outcome.ok:
        raise RuntimeError(f"co-simulation {plan.name} failed: {outcome.message}")
    return wall, cpu, clock.per_step(), outcome.data[-1]


def plant_q(plan: RunPlan, row: np.ndarray, n: int, instance: str = "plant") -> np.ndarray:
    """The plant's q[1..n] in a recorded row of the plan, rad."""
    names = plan.column_names
    return np.array([row[names.index(f"{instance}.q[{i}]")] for i in range(1, n + 1)])


def plant_settings(plan: RunPlan) -> tuple[str, int]:
    """(integrator, substeps) of the plan's plant instance (the FMU's defaults: rk4, 1)."""
    plant = next(i for i in plan.instances if i.name == "plant")
    start = {var.name: value for var, value in plant.start_values}
    return str(start.get("integrator", "rk4")), int(start.get("substeps", 1))


def controller_start(plan: RunPlan) -> dict[str, Any]:
    """The start values the plan gives its controller instance, by variable name (e.g. phi_max)."""
    controller = next(i for i in plan.instances if i.name == "controller")
    return {var.name: value for var, value in controller.start_values}


@dataclass(frozen=True)
class Pair:
    """A co-simulation and the in-process loop of the same models, timed one after the other."""

    wall: float
    cpu: float
    per_step: float
    in_wall: float
    in_loop: float
    steps: int
    final: np.ndarray
    """The co-simulation's last recorded row."""

    def values(self) -> dict[str, float]:
        """The quantities of QUANTITIES this pair gives (all but the real-time factors); us per step."""
        in_per_step = self.in_loop / self.steps
        return {
            "wall": self.wall,
            "cpu": self.cpu,
            "step": self.per_step * 1e6,
            "in_wall": self.in_wall,
            "in_step": in_per_step * 1e6,
            "ratio": self.wall / self.in_wall,
            "ratio_step": self.per_step / in_per_step,
        }


def measure_pair(plan: RunPlan, inprocess: Callable[[], InprocessRun], check_joints: int = 0) -> Pair:
    """Run the plan and then ``inprocess()``; with ``check_joints`` = n, check their final q[1..n] agree."""
    wall, cpu, per_step, last = cosim_run(plan)
    in_wall, in_loop, q = inprocess()
    if check_joints:
        deviation = np.max(np.abs(plant_q(plan, last, check_joints) - q))
        if not deviation <= AGREEMENT:
            raise RuntimeError(f"{plan.name}: co-simulation and in-process loop differ by {deviation:g}")
    return Pair(wall, cpu, per_step, in_wall, in_loop, plan.experiment.steps, last)


def new_stats(keys: Iterable[str]) -> dict[str, Stat]:
    """An empty Stat per quantity key."""
    return {key: Stat() for key in keys}


def add_pair(stats: dict[str, Stat], pair: Pair) -> None:
    """Add the pair's value of each quantity in ``stats``."""
    values = pair.values()
    for key, stat in stats.items():
        stat.add(values[key])


def real_time_factors(stats: dict[str, Stat], simulated: float) -> None:
    """Add 'rtf' (and 'rtf_cpu' if 'cpu' was measured): simulated time / wall (CPU) time of each repeat."""
    stats["rtf"] = Stat([simulated / w for w in stats["wall"].values])
    if "cpu" in stats:
        stats["rtf_cpu"] = Stat([simulated / c for c in stats["cpu"].values])


def report_stats(
    report: Report, section: str, case: str, stats: dict[str, Stat], keys: Iterable[str]
) -> None:
    """One CSV row per quantity key, in the order of ``keys``, labelled from QUANTITIES."""
    for key in keys:
        quantity, unit = QUANTITIES[key]
        report.add(section, case, quantity, unit, stats[key])

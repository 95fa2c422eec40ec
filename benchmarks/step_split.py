"""The step split section: one communication step of the PPC_STSMC paper run, part by part.

Co-simulation parts come from the instrumented loop (fmi2SetReal, fmi2DoStep, fmi2GetReal of each
instance, the master's bookkeeping), in-process parts from the plain-Python loop of the same models.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
from derived_scenarios import SCENARIOS, run_plan
from inprocess import inprocess_paper_run
from instrumented import instrumented_run, timer_cost
from measure import controller_start, plant_settings
from report import Report, Stat, fmt

from ppc_cosim.cosim.scenario import RunPlan

ORDER = ("controller", "plant", "reference")
INPROCESS_PARTS = ("controller", "plant", "reference", "record")
"""The columns of the in-process loop's ``parts`` array."""
INPROCESS_LABELS = {
    "controller": "law.step: compute + advance",
    "plant": "plant step + measure + ee",
    "reference": "reference grid lookup",
}
SECTION = "step split"


def _us(values: np.ndarray) -> float:
    """Median of per-step times in ns, in us."""
    return float(np.median(values)) / 1000


def _add_cosim(cosim: dict[str, Stat], timings: dict[str, np.ndarray]) -> None:
    """Add the medians of one instrumented run, with all transfer and the rest of the loop (bookkeeping)."""
    for key, values in timings.items():
        cosim.setdefault(key, Stat()).add(_us(values))
    transfer = sum(timings[k] for k in timings if k.endswith(("set", "get")))
    stepping = sum(timings[k] for k in timings if k.endswith("doStep"))
    cosim.setdefault("transfer", Stat()).add(_us(transfer))
    cosim.setdefault("bookkeeping", Stat()).add(_us(timings["loop"] - transfer - stepping))


def _add_inprocess(inproc: dict[str, Stat], plan: RunPlan) -> None:
    """Add the medians of one in-process loop timed part by part, and of its whole step."""
    integrator, substeps = plant_settings(plan)
    e = plan.experiment
    parts = np.zeros((e.steps, len(INPROCESS_PARTS)))
    inprocess_paper_run("PPC_STSMC", integrator, substeps, e.stop, e.step, parts, controller_start(plan))
    for key, column in zip(INPROCESS_PARTS, parts.T, strict=True):
        inproc.setdefault(key, Stat()).add(_us(column))
    inproc.setdefault("total", Stat()).add(_us(parts.sum(axis=1)))


def _transfer_lines(
    report: Report, plan: RunPlan, cosim: dict[str, Stat], inproc: dict[str, Stat]
) -> list[list[str]]:
    """The transfer rows: each instance's set and get, the master's bookkeeping, the total."""
    counts = {i.name: (len(i.inputs), len(i.reads)) for i in plan.instances}
    lines = []
    for name in ORDER:
        n_in, n_read = counts[name]
        for part, label in (
            ("set", f"fmi2SetReal ({n_in} values)"),
            ("get", f"fmi2GetReal ({n_read} values)"),
        ):
            stat = cosim[f"{name} {part}"]
            report.add(SECTION, f"{name} {part}", label, "us", stat)
            if part == "set" and n_in == 0:
                continue
            lines.append([f"transfer: {name} {label}", fmt(stat.median), ""])
    report.add(SECTION, "master", "bookkeeping (np.take, record, loop)", "us", cosim["bookkeeping"])
    lines.append(["transfer: master bookkeeping (take, record, loop)", fmt(cosim["bookkeeping"].median), ""])
    report.add(SECTION, "transfer", "all transfer", "us", cosim["transfer"])
    total = cosim["transfer"].median + cosim["bookkeeping"].median
    lines.append(["**master transfer, total**", fmt(total), fmt(inproc["record"].median)])
    return lines


def _stepping_lines(report: Report, cosim: dict[str, Stat], inproc: dict[str, Stat]) -> list[list[str]]:
    """The rows of each instance's fmi2DoStep next to its in-process work, then the whole step."""
    lines = []
    for name in ORDER:
        stat, label = cosim[f"{name} doStep"], INPROCESS_LABELS[name]
        report.add(SECTION, f"{name} doStep", "fmi2DoStep", "us", stat)
        report.add(SECTION, f"{name} in-process", label, "us", inproc[name])
        lines.append([f"{name} fmi2DoStep (in-process: {label})", fmt(stat.median), fmt(inproc[name].median)])
    report.add(SECTION, "loop", "whole step", "us", cosim["loop"])
    report.add(SECTION, "in-process", "whole step", "us", inproc["total"])
    lines.append(["**whole step**", fmt(cosim["loop"].median), fmt(inproc["total"].median)])
    return lines


def split_section(report: Report, fmu_dir: Path, repeats: int, stop: float) -> None:
    """The step split table of the PPC_STSMC paper run (Euler plant)."""
    plan = run_plan(SCENARIOS["euler"], stop, fmu_dir)
    cosim: dict[str, Stat] = {}
    inproc: dict[str, Stat] = {}
    for _ in range(repeats):
        with contextlib.redirect_stderr(io.StringIO()):
            _add_cosim(cosim, instrumented_run(plan))
        _add_inprocess(inproc, plan)
    lines = _transfer_lines(report, plan, cosim, inproc) + _stepping_lines(report, cosim, inproc)
    integrator, _ = plant_settings(plan)
    report.table(
        f"One communication step, PPC_STSMC paper run ({integrator} plant), medians over the steps",
        ["part", "co-sim us", "in-process us"],
        lines,
        f"Instrumented copy of the master's Gauss-Seidel loop (same buffers and calls); each part "
        f"includes one perf_counter_ns() call ({timer_cost():.0f} ns). Medians of the parts need not "
        "add up to the median of the whole step. In-process 'record' is the row copy of the loop. The "
        "reference's medians leave out its block computation (1000 steps at a time, every 1000th step).",
    )

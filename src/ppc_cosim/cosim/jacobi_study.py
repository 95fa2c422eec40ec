"""The Jacobi study: does each controller keep the prescribed envelope under Jacobi coupling, at which step?

Under a Jacobi master (libcosim, FMPy's SSP runner and container FMU, most
FMI tools) the plant integrates over [t_k, t_k + h] with the torque computed
from the measurements of t_(k-1): one communication step of delay. This
module runs a scenario (by default ``scenarios/paper.toml``: the paper's 20 s
task, Euler plant with one substep per communication step) for every
controller of its varied instance under Jacobi at a list of communication
steps (the controllers sample at the communication step), plus the
Gauss-Seidel run at the scenario's own step as the reference, and extra
Jacobi rows with start values of the user's choosing (e.g. a bound on
PPC_STSMC's phi). For each run it reports whether the run completed, whether
the joint errors stayed inside the envelope of paper eqs. 12-13 at every
communication point, the first time one left it, and the RMS end-effector
error of paper eq. 34.

``scripts/jacobi_study.py`` is the command line; docs/other-tools.md has the
measured table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import PpcCosimError, ScenarioError
from .engines import engine_named
from .outcome import Failure
from .results import envelope_margins, run_metrics
from .runner import execute
from .scenario import Experiment, InstanceSpec, Scenario, plan_runs

__all__ = ["StudyCase", "StudyRow", "study_cases", "run_case", "run_study", "format_table", "kept_steps"]

DEFAULT_STEPS = (1e-3, 5e-4, 2.5e-4, 1e-4)
"""Communication steps tried by default, s."""

_RECORD = (("plant", ("q", "ee")), ("reference", ("q_ref", "ee_ref")), ("controller", ("tau",)))
"""What the study records (the metrics' columns only: a 0.1 ms run has 200 001 rows)."""


@dataclass(frozen=True)
class StudyCase:
    """One run of the study: a controller FMU, the master, the step and extra controller start values."""

    controller: str
    fmu: Path
    algorithm: str
    step: float
    start: tuple[tuple[str, float], ...] = ()

    @property
    def label(self) -> str:
        """E.g. 'PPC_STSMC jacobi 1 ms phi_max=20'."""
        extra = " ".join(f"{k}={v:g}" for k, v in self.start)
        return f"{self.controller} {self.algorithm} {self.step * 1e3:g} ms" + (f" {extra}" if extra else "")


@dataclass(frozen=True)
class StudyRow:
    """The measured outcome of one case (times in s, RMS in m); ``failure`` for a run that failed."""

    case: StudyCase
    status: str
    message: str
    rows: int
    end_time: float
    kept: bool
    first_exit: float
    worst_margin: float
    rms: tuple[float, float, float]
    wall_time: float
    failure: Failure | None = None


def study_cases(
    scenario: Scenario,
    steps: Sequence[float] = DEFAULT_STEPS,
    extras: Iterable[tuple[str, tuple[tuple[str, float], ...]]] = (),
    gauss_seidel: bool = True,
) -> list[StudyCase]:
    """The study's runs: Gauss-Seidel at the scenario's step (if asked), Jacobi at each step, extras.

    ``extras``: (controller name, start values) pairs, each run under Jacobi at every step.
    ScenarioError if the scenario has no controller instance (``[metrics] controller``).
    """
    role = scenario.metrics.controller or "controller"
    names = [i.name for i in scenario.instances]
    if role not in names:
        raise ScenarioError(
            f"{scenario.path}: the Jacobi study varies the controller instance {role!r}; "
            f"expected one of the instances {', '.join(names)} as [metrics] controller"
        )
    controller = scenario.instance(role)
    cases: list[StudyCase] = []
    by_name = {fmu.stem: fmu for fmu in controller.fmus}
    if gauss_seidel:
        cases += [StudyCase(n, f, "gauss-seidel", scenario.experiment.step) for n, f in by_name.items()]
    for step in steps:
        cases += [StudyCase(n, f, "jacobi", step) for n, f in by_name.items()]
        for name, start in extras:
            cases.append(StudyCase(name, by_name[name], "jacobi", step, tuple(start)))
    return cases


def _played_by(controller: InstanceSpec, case: StudyCase) -> InstanceSpec:
    """The controller instance played by the case's FMU: its run's start values, the case's replacing them."""
    alone = controller.for_run(case.fmu)
    replaced = {name for name, _ in case.start}
    return replace(alone, start=tuple((n, v) for n, v in alone.start if n not in replaced) + case.start)


def _case_scenario(scenario: Scenario, case: StudyCase) -> Scenario:
    e = scenario.experiment
    steps = round((e.stop - e.start) / case.step)
    experiment = Experiment(start=e.start, stop=e.start + steps * case.step, step=case.step, steps=steps)
    role = scenario.metrics.controller or "controller"
    instances = tuple(_played_by(i, case) if i.name == role else i for i in scenario.instances)
    names = {i.name for i in scenario.instances}
    record = tuple((inst, vars_) for inst, vars_ in _RECORD if inst in names)
    return replace(
        scenario, algorithm=case.algorithm, experiment=experiment, instances=instances, record=record
    )


def run_case(scenario: Scenario, case: StudyCase, engine: str = "fmpy") -> StudyRow:
    """Run one case in memory (no CSV) with :func:`~ppc_cosim.cosim.runner.execute` and measure it.

    Raises the one-line PpcCosimError of an engine that cannot run the case
    (an unknown engine, libcosim and Gauss-Seidel, a missing FMU).
    """
    (plan,) = plan_runs(_case_scenario(scenario, case))
    result = execute(plan, engine, keep_outcome=True)
    outcome = result.outcome
    if outcome is None:  # the engine did not run the plan: the study stops, as for a bad scenario
        raise PpcCosimError(result.message)
    table = outcome.table
    time = table["time"]
    margins = envelope_margins(table, plan.metrics)
    margin = margins.min(axis=1) if margins is not None else np.empty(0)
    outside = np.flatnonzero(margin <= 0.0)
    end_time = float(time[-1]) if time.size else math.nan
    failure = outcome.failure
    if failure is not None and failure.time is not None:  # the failing call's t (doStep(t_k): the last row's)
        end_time = failure.time
    metrics = run_metrics(table, plan.metrics) if outcome.ok else {}
    rms_x, rms_y, rms_z = (float(metrics.get(k, math.nan)) for k in ("rms_x", "rms_y", "rms_z"))
    return StudyRow(
        case=case,
        status=outcome.status,
        message=outcome.message,
        rows=len(time),
        end_time=end_time,
        kept=outcome.ok and not outside.size,
        first_exit=float(time[outside[0]]) if outside.size else math.nan,
        worst_margin=float(margin.min()) if margin.size else math.nan,
        rms=(rms_x, rms_y, rms_z),
        wall_time=outcome.wall_time,
        failure=failure,
    )


def _run_case_args(args: tuple[Scenario, StudyCase, str]) -> StudyRow:
    return run_case(*args)


def run_study(
    scenario: Scenario,
    cases: Sequence[StudyCase],
    engine: str = "fmpy",
    jobs: int = 1,
    progress: Callable[[StudyRow], None] | None = None,
) -> list[StudyRow]:
    """Run every case (``jobs`` processes at a time), in order; EngineError for an unknown engine."""
    engine_named(engine)
    if jobs <= 1:
        rows = []
        for case in cases:
            rows.append(run_case(scenario, case, engine))
            if progress:
                progress(rows[-1])
        return rows
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        rows = []
        for row in pool.map(_run_case_args, [(scenario, case, engine) for case in cases]):
            rows.append(row)
            if progress:
                progress(row)
        return rows


def _result(row: StudyRow) -> str:
    if row.status != "ok":
        envelope = row.failure.envelope if row.failure is not None else None
        detail = (
            f"joint {envelope.joint}, e/psi = {envelope.normalised_error:.6g}" if envelope else row.message
        )
        return f"{row.status} at t = {row.end_time:.6g} s ({detail})"
    if row.kept:
        return f"kept (worst margin {row.worst_margin:.3f})"
    return f"left at t = {row.first_exit:.6g} s (worst margin {row.worst_margin:.3f})"


def format_table(rows: Sequence[StudyRow]) -> str:
    """A Markdown table: controller, master, step, extra start values, result, RMS x/y/z, wall time."""
    lines = [
        "| controller | master | step | start values | envelope over the task | RMS x, y, z (m) | wall s |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        case = row.case
        rms = ", ".join("-" if math.isnan(v) else f"{v:.3g}" for v in row.rms)
        extra = ", ".join(f"{k} = {v:g}" for k, v in case.start) or "paper defaults"
        lines.append(
            f"| {case.controller} | {case.algorithm} | {case.step * 1e3:g} ms | {extra} | {_result(row)} "
            f"| {rms} | {row.wall_time:.0f} |"
        )
    return "\n".join(lines)


def kept_steps(rows: Sequence[StudyRow]) -> dict[str, float | None]:
    """{controller: the largest Jacobi step (s) at which it kept the envelope with the paper's defaults,
    and so did it at every smaller step tried} (None: not at the smallest step tried either)."""
    by_controller: dict[str, list[StudyRow]] = {}
    for row in rows:
        if row.case.algorithm == "jacobi" and not row.case.start:
            by_controller.setdefault(row.case.controller, []).append(row)
    result: dict[str, float | None] = {}
    for name, items in by_controller.items():
        result[name] = None
        for row in sorted(items, key=lambda r: r.case.step):
            if not row.kept:
                break
            result[name] = row.case.step
    return result

"""One trial: its co-simulation plan, and what its summary row means for the study.

A trial of run R with sampled values {label: x} is the scenario's run R with
those start values on its controller, built as a one-point ``[sweep]``
(:func:`~ppc_cosim.cosim.scenario.plan_sweep`, which validates every value
against the FMU), so that it runs as the sweep's Dask task
(:func:`~ppc_cosim.cosim.sweep.run_sweep_task`) and returns the sweep's row:
summary.csv's metrics plus rms_ee = |(rms_x, rms_y, rms_z)| (m).

Objectives are minimised (envelope_worst_margin maximised); a blank metric
(a failed run, or one that never converged) counts as the worst value, +inf
(-inf). Constraints, feasible when every value is <= 0 (Optuna's convention):
max_abs_tau / budget - 1, chattering / bound - 1, and 1 for a failed run; a
blank metric violates its constraint by 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from ..scenario import Scenario, SweepParameter, SweepRun, SweepSpec, plan_sweep
from .check import ResolvedRun
from .spec import MAXIMISED, OBJECTIVE_METRICS, Constraints

__all__ = ["RECORD_METRICS", "Limits", "TrialRecord", "constraint_values", "objective_values", "trial_run"]

RECORD_METRICS = (*OBJECTIVE_METRICS, "first_violation_s")
"""The metrics of a trial kept in the study and trials.csv."""


@dataclass(frozen=True)
class Limits:
    """The constraints' numbers: the peak |tau| budget (N m) and the chattering bound (N m/s, or None)."""

    max_abs_tau: float
    chattering: float | None

    @classmethod
    def of(cls, constraints: Constraints, budget: float) -> Limits:
        """The limits of ``constraints`` with ``budget`` for a budget given by a run."""
        peak = constraints.max_abs_tau if constraints.max_abs_tau is not None else budget
        return cls(peak, constraints.chattering)


@dataclass(frozen=True)
class TrialRecord:
    """A finished trial: run, number, sampled values, the kept metrics, status ("ok" or "failed"),
    the failure's message and the simulation's wall time (s)."""

    run: str
    number: int
    params: dict[str, float]
    metrics: dict[str, float]
    status: str
    message: str
    wall_time_s: float

    @classmethod
    def from_row(
        cls, run: str, number: int, params: Mapping[str, float], row: Mapping[str, Any]
    ) -> TrialRecord:
        """The record of a sweep task's row."""
        metrics = {name: _number(row.get(name)) for name in RECORD_METRICS}
        return cls(
            run,
            number,
            dict(params),
            metrics,
            str(row.get("status", "failed")),
            str(row.get("message", "")),
            _number(row.get("wall_time_s")),
        )

    @property
    def ok(self) -> bool:
        """True if the co-simulation reached the stop time."""
        return self.status == "ok"


def _number(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def objective_values(record: TrialRecord, objectives: tuple[str, ...]) -> list[float]:
    """The values Optuna is told: the metrics, a blank one as the worst (+inf, or -inf if maximised)."""
    values = []
    for name in objectives:
        value = record.metrics[name] if record.ok else math.nan
        if math.isnan(value):
            value = -math.inf if name in MAXIMISED else math.inf
        values.append(value)
    return values


def constraint_values(record: TrialRecord, limits: Limits) -> dict[str, float]:
    """{max_abs_tau: peak / budget - 1, chattering: rate / bound - 1 (with a bound), failed: 0 or 1}:
    feasible when all are <= 0."""
    values = {"max_abs_tau": _ratio(record.metrics["max_abs_tau"], limits.max_abs_tau)}
    if limits.chattering is not None:
        values["chattering"] = _ratio(record.metrics["chattering"], limits.chattering)
    values["failed"] = 0.0 if record.ok else 1.0
    return values


def _ratio(value: float, limit: float) -> float:
    return 1.0 if math.isnan(value) else value / limit - 1.0


def trial_run(
    scenario: Scenario, resolved: ResolvedRun, number: int, params: Mapping[str, float]
) -> SweepRun:
    """The co-simulation of trial ``number`` of ``resolved`` with ``params`` ({label: value}), named
    RUN_tNNNN; validated against the FMU (ScenarioError)."""
    sweep = SweepSpec(
        mode="grid",
        parameters=tuple(
            SweepParameter(
                target=f"{resolved.instance}.{p.spec.variable}",
                instance=resolved.instance,
                variable=p.spec.variable,
                apply=p.spec.apply,
                values=(float(params[p.spec.label]),),
                distribution=None,
                label=p.spec.label,
                key=p.spec.key,
            )
            for p in resolved.parameters
        ),
        runs=(resolved.tuned.run,),
    )
    (run,) = plan_sweep(replace(scenario, sweep=sweep))
    name = f"{resolved.tuned.run}_t{number:04d}"
    return replace(run, point=number, plan=replace(run.plan, name=name))

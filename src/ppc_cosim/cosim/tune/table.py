"""Reading a scenario's ``[tune]`` table (docs/tuning.md): its structure, without opening an FMU.

The parameters' names and bounds are checked against the FMUs later
(:mod:`.check`). Every error is one line: ``file: key: problem; expected what``.
"""

from __future__ import annotations

import tomllib
from typing import Any

from ..scenario import Scenario
from ..scenario.file_reader import FileReader, describe
from .spec import (
    DEFAULT_OBJECTIVE,
    OBJECTIVE_METRICS,
    SAMPLERS,
    Constraints,
    TunedParameter,
    TunedRun,
    TuneSpec,
)

__all__ = ["read_tune", "DEFAULT_BATCH", "DEFAULT_TRIALS"]

TUNE_KEYS = ("trials", "batch", "seed", "sampler", "objectives", "constraints", "parameters")
CONSTRAINT_KEYS = ("max_abs_tau", "chattering")
PARAMETER_KEYS = ("low", "high", "log", "apply")
APPLY = ("value", "scale")
DEFAULT_TRIALS = 100
DEFAULT_BATCH = 4
_RESERVED_LABELS = ("controller", "trial", "status", "feasible", "message", *OBJECTIVE_METRICS)


def read_tune(scenario: Scenario) -> TuneSpec:
    """The ``[tune]`` table of the scenario's file (ScenarioError if it is missing or malformed)."""
    f = FileReader(scenario.path)
    with scenario.path.open("rb") as stream:
        data = tomllib.load(stream)
    if "tune" not in data:
        raise f.error("tune", "missing", "a [tune] table (docs/tuning.md)")
    table = f.table(data["tune"], "tune")
    f.keys(table, TUNE_KEYS, "tune.")
    run_names = [name for name, _ in scenario.runs()]
    if scenario.varied is None:
        raise f.error("instances", "no instance has a list of FMUs", "one run per controller FMU to tune")
    runs = _runs(f, table, run_names)
    objectives = _objectives(f, table)
    sampler = f.choice(
        table.get("sampler", "tpe" if len(objectives) == 1 else "nsga2"), "tune.sampler", SAMPLERS
    )
    if sampler == "tpe" and len(objectives) > 1:
        raise f.error("tune.sampler", "'tpe' with more than one objective", "'nsga2' (or 'random')")
    return TuneSpec(
        runs=runs,
        objectives=objectives,
        constraints=_constraints(f, table.get("constraints", {}), run_names, [r.run for r in runs]),
        trials=f.integer(table.get("trials", DEFAULT_TRIALS), "tune.trials", 1),
        batch=f.integer(table.get("batch", DEFAULT_BATCH), "tune.batch", 1),
        seed=f.integer(table.get("seed", 0), "tune.seed", 0),
        sampler=sampler,
    )


def _objectives(f: FileReader, table: dict) -> tuple[str, ...]:
    """``tune.objectives``: distinct summary metrics (default: rms_ee)."""
    names = f.strings(table.get("objectives", [DEFAULT_OBJECTIVE]), "tune.objectives")
    for i, name in enumerate(names):
        if name not in OBJECTIVE_METRICS:
            raise f.error(
                f"tune.objectives[{i}]",
                f"{name!r} is not a summary metric",
                f"one of {', '.join(OBJECTIVE_METRICS)}",
            )
        if names.count(name) > 1:
            raise f.error("tune.objectives", f"{name!r} appears twice", "each objective once")
    return names


def _constraints(f: FileReader, value: Any, run_names: list[str], tuned: list[str]) -> Constraints:
    """``[tune.constraints]``: the peak-torque budget (a number or a run; default the first tuned run)
    and the chattering bound (default none)."""
    table = f.table(value, "tune.constraints")
    f.keys(table, CONSTRAINT_KEYS, "tune.constraints.")
    budget = table.get("max_abs_tau", tuned[0])
    peak: float | None = None
    budget_run: str | None = None
    if isinstance(budget, str):
        if budget not in tuned:
            raise f.error(
                "tune.constraints.max_abs_tau",
                f"names no tuned run ({budget!r})",
                f"a budget in N m or one of the tuned runs {', '.join(tuned)} (its default gains' peak)",
            )
        budget_run = budget
    else:
        peak = _positive(f, budget, "tune.constraints.max_abs_tau")
    chattering = table.get("chattering")
    bound = None if chattering is None else _positive(f, chattering, "tune.constraints.chattering")
    return Constraints(max_abs_tau=peak, budget_run=budget_run, chattering=bound)


def _positive(f: FileReader, value: Any, key: str) -> float:
    number = f.number(value, key)
    if number <= 0.0:
        raise f.error(key, f"is {describe(value)}", "a number > 0")
    return number


def _runs(f: FileReader, table: dict, run_names: list[str]) -> tuple[TunedRun, ...]:
    """``[tune.parameters.RUN]``: one table per tuned run, each with at least one parameter."""
    if "parameters" not in table:
        raise f.error(
            "tune.parameters", "missing", "a [tune.parameters.RUN] table per tuned run: VAR = { low, high }"
        )
    runs_table = f.table(table["parameters"], "tune.parameters")
    if not runs_table:
        raise f.error("tune.parameters", "is empty", "a [tune.parameters.RUN] table per tuned run")
    runs = []
    for run, params in runs_table.items():
        key = f"tune.parameters.{run}"
        if run not in run_names:
            raise f.error(key, f"names no run ({run!r})", f"one of the runs {', '.join(run_names)}")
        params = f.table(params, key)
        if not params:
            raise f.error(key, "is empty", "at least one tuned parameter: VAR = { low = ..., high = ... }")
        parameters = tuple(_parameter(f, f"{key}.{name}", name, spec) for name, spec in params.items())
        _check_labels(f, key, parameters)
        runs.append(TunedRun(run=run, parameters=parameters))
    return tuple(runs)


def _parameter(f: FileReader, key: str, variable: str, value: Any) -> TunedParameter:
    """One ``VAR = { low, high, log, apply }``: low < high, both > 0 on a log scale."""
    spec = f.table(value, key)
    f.keys(spec, PARAMETER_KEYS, f"{key}.")
    for bound in ("low", "high"):
        if bound not in spec:
            raise f.error(f"{key}.{bound}", "missing", "the search interval's bounds low < high")
    low, high = f.number(spec["low"], f"{key}.low"), f.number(spec["high"], f"{key}.high")
    if not low < high:
        raise f.error(key, f"the interval [{low:g}, {high:g}] is empty", "low < high")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise f.error(f"{key}.log", f"is {describe(log)}", "true or false")
    if log and low <= 0.0:
        raise f.error(f"{key}.low", f"is {low:g} on a log scale", "low > 0 with log = true")
    apply = f.choice(spec.get("apply", "value"), f"{key}.apply", APPLY)
    label = f"{variable}.scale" if apply == "scale" else variable
    return TunedParameter(variable=variable, apply=apply, low=low, high=high, log=log, label=label, key=key)


def _check_labels(f: FileReader, key: str, parameters: tuple[TunedParameter, ...]) -> None:
    """No parameter's trials.csv column may be one of the table's own columns."""
    for p in parameters:
        if p.label in _RESERVED_LABELS:
            raise f.error(p.key, f"the column name {p.label!r} is taken", "another variable")

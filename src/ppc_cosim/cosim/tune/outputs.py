"""What a tuning writes: trials.csv (one row per trial, from the study's journal), each run's best
feasible trial, and best.toml (the scenario with those gains as start values, runnable as it is)."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..results import write_rows_csv
from ..scenario import Scenario
from ..sweep import format_value
from ..toml_writer import dumps
from .check import ResolvedRun
from .spec import MAXIMISED, TuneSpec
from .trial import RECORD_METRICS, Limits

__all__ = ["best_rows", "trial_rows", "trials_columns", "write_best_toml", "write_trials_csv"]

Row = dict[str, object]


def trials_columns(runs: Sequence[ResolvedRun]) -> list[str]:
    """controller, trial, every run's parameter labels (first seen first), the metrics, the limits,
    feasible, best, status, message, wall_time_s."""
    labels: list[str] = []
    for r in runs:
        labels += [label for label in r.tuned.labels if label not in labels]
    limits = ["tau_budget", "chattering_bound"]
    return [
        "controller",
        "trial",
        *labels,
        *RECORD_METRICS,
        *limits,
        "feasible",
        "best",
        "status",
        "message",
        "wall_time_s",
    ]


def trial_rows(studies: Mapping[str, Sequence[Any]], limits: Limits | None, spec: TuneSpec) -> list[Row]:
    """One row per trial of each run's FrozenTrials (by run, then number); ``best`` marks each run's best
    feasible trial. A trial asked but not told is ``pending``."""
    rows: list[Row] = []
    for run, trials in studies.items():
        mine = [_row(run, trial, limits) for trial in trials]
        best = _best(mine, spec)
        for row in mine:
            row["best"] = row is best
        rows += mine
    return rows


def _row(run: str, trial: Any, limits: Limits | None) -> Row:
    told = trial.state.name == "COMPLETE"
    attrs = trial.user_attrs if told else {}
    metrics = attrs.get("metrics", {})
    row: Row = {"controller": run, "trial": trial.number, **trial.params}
    row.update({name: _float(metrics.get(name)) for name in RECORD_METRICS})
    row["tau_budget"] = limits.max_abs_tau if limits else math.nan
    row["chattering_bound"] = limits.chattering if limits and limits.chattering is not None else math.nan
    row["feasible"] = bool(attrs["feasible"]) if told else ""
    row["status"] = attrs.get("status", "failed") if told else "pending"
    row["message"] = attrs.get("message", "")
    row["wall_time_s"] = _float(attrs.get("wall_time_s"))
    return row


def _float(value: object) -> float:
    return math.nan if value is None else float(value)  # type: ignore[arg-type]


def _key(row: Row, objectives: tuple[str, ...]) -> tuple[float, ...]:
    """The row's objectives as numbers to minimise (a maximised one negated, a blank one the worst)."""
    values = []
    for name in objectives:
        value = float(row[name])  # type: ignore[arg-type]
        value = -value if name in MAXIMISED else value
        values.append(math.inf if math.isnan(value) else value)
    return tuple(values)


def _best(rows: Sequence[Row], spec: TuneSpec) -> Row | None:
    """The best feasible row: the least objective; with several objectives, the Pareto-optimal
    feasible row with the least first objective (ties: the earliest trial)."""
    feasible = [r for r in rows if r["feasible"] is True]
    if not feasible:
        return None
    keys = [_key(r, spec.objectives) for r in feasible]
    front = [
        r
        for r, k in zip(feasible, keys, strict=True)
        if not any(all(a <= b for a, b in zip(o, k, strict=True)) and o != k for o in keys)
    ]
    return min(front, key=lambda r: (_key(r, spec.objectives), r["trial"]))


def best_rows(rows: Sequence[Row]) -> dict[str, Row | None]:
    """{run: its best feasible row, or None} in the rows' run order."""
    best: dict[str, Row | None] = {}
    for row in rows:
        run = str(row["controller"])
        best.setdefault(run, None)
        if row["best"] is True:
            best[run] = row
    return best


def write_trials_csv(path: Path, rows: Sequence[Row], runs: Sequence[ResolvedRun]) -> Path:
    """Write trials.csv (NaN as an empty cell, booleans as true/false)."""
    return write_rows_csv(path, trials_columns(runs), rows, format_value)


def write_best_toml(
    path: Path, scenario: Scenario, runs: Sequence[ResolvedRun], best: Mapping[str, Row | None]
) -> Path:
    """best.toml: the scenario file less [tune], its FMU paths absolute, every tuned run's best feasible
    values added to its ``run_start`` (a run without a feasible trial keeps its defaults)."""
    with scenario.path.open("rb") as stream:
        data: dict[str, Any] = tomllib.load(stream)
    data.pop("tune", None)
    data.pop("sweep", None)
    untuned = [r.tuned.run for r in runs if best.get(r.tuned.run) is None]
    data["name"] = f"{scenario.name}_tuned"
    data["description"] = f"{scenario.name} with the best feasible gains of ppc-cosim tune" + (
        f" ({', '.join(untuned)}: no feasible trial, default gains)" if untuned else ""
    )
    data.setdefault("experiment", {})["stop"] = scenario.experiment.stop
    for inst in scenario.instances:
        fmus = [str(p) for p in inst.fmus]
        data["instances"][inst.name]["fmu"] = fmus[0] if len(fmus) == 1 else fmus
    varied = data["instances"][runs[0].instance]
    run_start = varied.setdefault("run_start", {})
    for r in runs:
        row = best.get(r.tuned.run)
        if row is None:
            continue
        values = run_start.setdefault(r.tuned.run, {})
        for p in r.parameters:
            values[p.spec.variable] = p.start_value(float(row[p.spec.label]))  # type: ignore[arg-type]
    path.write_text(
        f"# Written by ppc-cosim tune from {scenario.path.name}: run it with ppc-cosim run {path.name}\n"
        + dumps(data),
        encoding="utf-8",
    )
    return path

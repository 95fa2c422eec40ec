"""Checking a ``[tune]`` table against the FMUs, before anything runs: :func:`check_tune`.

For each tuned run: every parameter names start values of the run's controller
FMU (a parameter, Real, not connected), its default (trial 0: the scenario's
start value, else the FMU's; a scale factor 1) lies in [low, high], and both
bounds are accepted by the FMU: for the package's controller FMUs, by the law's
parameter dataclass that the FMU builds from its start values (the same
check, the same message). The run must also cover the metrics window, or the
objective would be blank for every trial.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import Any

from ...errors import ParameterError
from ...models.laws import LAWS
from ..fmu_loader import FmuVariable
from ..scenario import InstancePlan, RunPlan, Scenario, plan_runs
from ..scenario.file_reader import FileReader
from ..scenario.variables import ModelDescriptions, expand
from .spec import TunedParameter, TunedRun, TuneSpec

__all__ = ["ResolvedParameter", "ResolvedRun", "check_tune"]

_ELEMENT = re.compile(r"^(.*)\[(\d+)\]$")


@dataclass(frozen=True)
class ResolvedParameter:
    """A tuned parameter with its scalars and their base values (what a scale factor multiplies)."""

    spec: TunedParameter
    scalars: tuple[tuple[FmuVariable, float], ...]

    @property
    def default(self) -> float:
        """Its value in trial 0: a scale factor 1, else the (common) base value of its scalars."""
        return 1.0 if self.spec.apply == "scale" else self.scalars[0][1]

    def start_value(self, sampled: float) -> float | list[float]:
        """The start value(s) a sampled number means: the number, or the base values times it."""
        if self.spec.apply != "scale":
            return sampled
        values = [base * sampled for _, base in self.scalars]
        return values[0] if len(values) == 1 else values


@dataclass(frozen=True)
class ResolvedRun:
    """A tuned run resolved against its FMUs: its plan, its controller instance and parameters."""

    tuned: TunedRun
    plan: RunPlan
    instance: str
    parameters: tuple[ResolvedParameter, ...]

    @property
    def defaults(self) -> dict[str, float]:
        """{label: value} of trial 0 (the default gains)."""
        return {p.spec.label: p.default for p in self.parameters}


def check_tune(scenario: Scenario, spec: TuneSpec) -> list[ResolvedRun]:
    """Resolve and check every tuned run (ScenarioError naming the key on the first problem)."""
    f = FileReader(scenario.path)
    _check_window(f, scenario)
    descriptions = ModelDescriptions()
    plans = {plan.name: plan for plan in plan_runs(scenario)}
    varied = scenario.varied
    assert varied is not None  # read_tune refuses a scenario without one
    resolved = []
    for tuned in spec.runs:
        plan = plans[tuned.run]
        inst = next(i for i in plan.instances if i.name == varied.name)
        info = descriptions.read(inst.fmu)
        parameters = tuple(
            _resolve(f, inst, expand(f, info, p.variable, p.key, inst.name), p) for p in tuned.parameters
        )
        for p in parameters:
            _check_default(f, p)
        _check_law_bounds(f, inst, info.variables, parameters)
        resolved.append(ResolvedRun(tuned, plan, inst.name, parameters))
    return resolved


def _check_window(f: FileReader, scenario: Scenario) -> None:
    """The run reaches the end of the metrics window (the RMS and chattering window)."""
    start, stop = scenario.metrics.window
    if scenario.experiment.stop < stop - 1e-9 or scenario.experiment.start > start + 1e-9:
        raise f.error(
            "experiment.stop",
            f"the runs cover [{scenario.experiment.start:g}, {scenario.experiment.stop:g}] s, "
            f"not the metrics window [{start:g}, {stop:g}] s (the objective would be blank)",
            "a stop time at or after the window's end (or a [metrics] window inside the run)",
        )


def _base_value(inst: InstancePlan, var: FmuVariable) -> float | None:
    """The scenario's start value of ``var`` in this run, else the FMU's default (None: not a number)."""
    for known, value in inst.start_values:
        if known.name == var.name:
            return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None
    try:
        return float(str(var.start))
    except ValueError:
        return None


def _resolve(
    f: FileReader, inst: InstancePlan, scalars: list[FmuVariable], p: TunedParameter
) -> ResolvedParameter:
    """``p`` with its scalars: tunable Real parameters with numeric base values."""
    connected = {v.name for v in inst.inputs}
    found = []
    for var in scalars:
        if var.causality != "parameter" or var.variability == "constant" or var.type != "Real":
            raise f.error(
                p.key, f"{inst.name}.{var.name} is a {var.type} {var.causality}", "a Real parameter to tune"
            )
        if var.name in connected:
            raise f.error(p.key, f"{inst.name}.{var.name} is fed by a connection", "a parameter")
        base = _base_value(inst, var)
        if base is None:
            raise f.error(
                p.key, f"{inst.name}.{var.name} has no numeric default", "a parameter with a default"
            )
        found.append((var, base))
    bases = {base for _, base in found}
    if p.apply == "value" and len(bases) > 1:
        raise f.error(
            p.key,
            f"the elements of {p.variable} have different defaults {[b for _, b in found]}",
            f"apply = 'scale' (one factor for the vector) or one element, e.g. {p.variable}[1]",
        )
    return ResolvedParameter(p, tuple(found))


def _check_default(f: FileReader, p: ResolvedParameter) -> None:
    """Trial 0 is the default: it must lie in [low, high]."""
    s = p.spec
    if not s.low <= p.default <= s.high:
        what = "the scale factor 1 (the default)" if s.apply == "scale" else f"the default {p.default:g}"
        raise f.error(
            s.key, f"{what} is outside [{s.low:g}, {s.high:g}]", "bounds that contain the default (trial 0)"
        )


def _check_law_bounds(
    f: FileReader,
    inst: InstancePlan,
    variables: tuple[FmuVariable, ...],
    parameters: tuple[ResolvedParameter, ...],
) -> None:
    """Each bound, the others at their defaults, through the law's parameter dataclass (package FMUs only)."""
    law = LAWS.get(inst.model_identifier)
    if law is None:
        return  # a foreign FMU: its own initialisation is the check (a refused trial is a failed run)
    fields = {item.name for item in dataclasses.fields(law.parameters_class)}
    base = _field_values(inst, variables, fields)
    for p in parameters:
        for side, bound in (("low", p.spec.low), ("high", p.spec.high)):
            values = dict(base)
            for (var, _), value in zip(p.scalars, _elements(p, bound), strict=True):
                _assign(values, var.name, value)
            try:
                law.parameters_class(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
            except ParameterError as exc:
                raise f.error(
                    f"{p.spec.key}.{side}",
                    f"{inst.model_identifier} refuses {p.spec.label} = {bound:g}: {exc}",
                    "bounds the FMU accepts (docs/controllers.md)",
                ) from None


def _elements(p: ResolvedParameter, sampled: float) -> list[float]:
    value = p.start_value(sampled)
    return value if isinstance(value, list) else [value] * len(p.scalars)


def _field_values(inst: InstancePlan, variables: tuple[FmuVariable, ...], fields: set[str]) -> dict[str, Any]:
    """{dataclass field: the run's value} from the FMU's Real parameters (vectors as lists)."""
    values: dict[str, Any] = {}
    for var in variables:
        if var.causality == "parameter" and var.type == "Real":
            base = _base_value(inst, var)
            match = _ELEMENT.match(var.name)
            if (match.group(1) if match else var.name) in fields and base is not None:
                _assign(values, var.name, base)
    return values


def _assign(values: dict[str, Any], name: str, value: float) -> None:
    """Set scalar ``name`` (or element ``name[i]``, 1-based) in ``values``."""
    match = _ELEMENT.match(name)
    if match is None:
        values[name] = value
        return
    vector = values.setdefault(match.group(1), [])
    index = int(match.group(2)) - 1
    vector.extend([0.0] * (index + 1 - len(vector)))
    vector[index] = value

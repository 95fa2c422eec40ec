"""Resolving a scenario's ``[sweep]`` against the FMUs: :func:`plan_sweep`.

Every swept variable is checked in the FMU of every swept run, then each
(point, run) becomes a :class:`~.model.SweepRun` whose plan is the run's
:class:`~.model.RunPlan` with the swept start values set.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from ...errors import ScenarioError
from ..fmu_loader import FmuInfo, FmuVariable
from .file_reader import FileReader, describe, is_finite_number
from .model import InstancePlan, RunPlan, Scenario, SweepParameter, SweepRun, SweepSpec
from .resolve import resolve_runs
from .variables import ModelDescriptions, check_takes_start, expand, per_element, typed_value

__all__ = ["plan_sweep"]

# One swept variable: the scalar and its base value (the value a scale factor multiplies; None for "value").
_Elements = list[tuple[FmuVariable, Any]]
# A parameter resolved in one run: the index of its instance in the run's plan, and its elements.
_Resolved = tuple[int, _Elements]


def plan_sweep(scenario: Scenario) -> list[SweepRun]:
    """Every (point, run) of the scenario's ``[sweep]``, resolved and validated against the FMUs.

    Runs :func:`~ppc_cosim.cosim.scenario.plan_runs` first (the whole scenario is validated), then checks
    every swept variable in the FMU of every swept run: it exists, takes a
    start value (a parameter or an unconnected input), each value has the
    variable's type and size; ``apply = "scale"``, ``linspace``, ``uniform``
    and ``normal`` need Real variables. Order: point by point, the runs in the
    scenario's order within a point. ScenarioError on the first problem.
    """
    spec = scenario.sweep
    if spec is None:
        raise ScenarioError(f"{scenario.path}: sweep: missing; expected a [sweep] table (docs/robustness.md)")
    f = FileReader(scenario.path)
    descriptions = ModelDescriptions()
    chosen = spec.runs or tuple(name for name, _ in scenario.runs())
    base = {plan.name: plan for plan in resolve_runs(scenario, descriptions)}
    plans = [base[name] for name in chosen]
    resolved = {plan.name: _resolve_parameters(f, spec, plan, plans, descriptions) for plan in plans}
    points = spec.points()
    width = max(2, len(str(len(points) - 1)))
    return [
        SweepRun(
            point=number,
            run=plan.name,
            values=point,
            plan=_swept_plan(f, spec, plan, point, resolved[plan.name], f"{plan.name}_p{number:0{width}d}"),
        )
        for number, point in enumerate(points)
        for plan in plans
    ]


# --- the swept variables, in one run --------------------------------------------------
def _resolve_parameters(
    f: FileReader, spec: SweepSpec, plan: RunPlan, plans: list[RunPlan], descriptions: ModelDescriptions
) -> list[_Resolved]:
    """Each parameter of ``spec`` in the run ``plan``; a listed value is checked against the variables."""
    resolved = []
    taken: dict[tuple[str, str], str] = {}
    for p in spec.parameters:
        index = next(i for i, inst in enumerate(plan.instances) if inst.name == p.instance)
        inst = plan.instances[index]
        starts = {var.name: value for var, value in inst.start_values}
        connected = {var.name for var in inst.inputs}
        elements = [
            _swept_element(f, p, var, starts, connected, taken)
            for var in _swept_scalars(f, p, plan, index, plans, descriptions)
        ]
        if p.values is not None:
            for i, item in enumerate(p.values):
                _element_values(f, p, f"{p.key}.values[{i}]", item, elements)
        resolved.append((index, elements))
    return resolved


def _swept_scalars(
    f: FileReader,
    p: SweepParameter,
    plan: RunPlan,
    index: int,
    plans: list[RunPlan],
    descriptions: ModelDescriptions,
) -> list[FmuVariable]:
    """The scalars of ``p`` in the FMU of instance ``index`` of ``plan``.

    A variable missing from this run's FMU but present in another swept
    run's is named as such (sweep.runs can leave this run out).
    """
    inst = plan.instances[index]
    info = descriptions.read(inst.fmu)
    try:
        return expand(f, info, p.variable, p.key, p.instance)
    except ScenarioError:
        if len(plans) > 1 and any(
            _has_variable(descriptions.read(other.instances[index].fmu), p.variable) for other in plans
        ):
            raise f.error(
                p.key,
                f"{p.target}: no variable {p.variable!r} in {inst.fmu.name} (run {plan.name})",
                "a variable of every swept run's FMU (sweep.runs lists the runs to sweep)",
            ) from None
        raise


def _has_variable(info: FmuInfo, name: str) -> bool:
    """Whether the FMU has the scalar ``name`` or the vector elements ``name[i]``."""
    return name in info.by_name() or any(v.name.startswith(f"{name}[") for v in info.variables)


def _swept_element(
    f: FileReader,
    p: SweepParameter,
    var: FmuVariable,
    starts: dict[str, Any],
    connected: set[str],
    taken: dict[tuple[str, str], str],
) -> tuple[FmuVariable, Any]:
    """(var, base value) once ``var`` is found sweepable by ``p``; records it in ``taken``."""
    check_takes_start(f, p.key, p.instance, var)
    if var.name in connected:
        raise f.error(
            p.key,
            f"{p.instance}.{var.name} is fed by a connection",
            "a parameter or an unconnected input (the connection would override it)",
        )
    if (p.instance, var.name) in taken:
        raise f.error(
            p.key,
            f"{p.instance}.{var.name} is also swept by {taken[(p.instance, var.name)]}",
            "each variable swept once",
        )
    taken[(p.instance, var.name)] = p.key
    real_only = p.apply == "scale" or p.kind != "values"
    if real_only and var.type != "Real":
        what = "apply = 'scale'" if p.apply == "scale" else p.kind
        raise f.error(p.key, f"{p.instance}.{var.name} is {var.type}", f"a Real variable (for {what})")
    return var, (_scale_base(f, p, var, starts) if p.apply == "scale" else None)


def _scale_base(f: FileReader, p: SweepParameter, var: FmuVariable, starts: dict[str, Any]) -> float:
    """The value a scale factor multiplies: the scenario's start value, else the FMU's default."""
    try:
        return float(starts.get(var.name, var.start))
    except (TypeError, ValueError):
        raise f.error(
            p.key,
            f"{p.instance}.{var.name} has no default start value to scale",
            "apply = 'value' (or a start value in the scenario)",
        ) from None


# --- the swept start values of one point ----------------------------------------------
def _element_values(f: FileReader, p: SweepParameter, key: str, item: Any, elements: _Elements) -> list[Any]:
    """The start value of each element for one swept value (checked against the types)."""
    items = per_element(f, key, item, len(elements), p.target)
    result = []
    for (var, base_value), value in zip(elements, items, strict=True):
        if p.apply != "scale":
            result.append(typed_value(f, key, p.instance, var, value))
        elif isinstance(value, bool) or not isinstance(value, int | float):
            raise f.error(key, f"the scale factor is {describe(value)}", "a number")
        else:
            result.append(_scaled(f, key, p, var, value, base_value))
    return result


def _scaled(
    f: FileReader, key: str, p: SweepParameter, var: FmuVariable, factor: float, base: float
) -> float:
    """factor * base, the start value of a scaled element; ScenarioError unless it is a finite number."""
    scaled = float(factor) * base if is_finite_number(factor) else math.nan
    if not math.isfinite(scaled):
        raise f.error(
            key,
            f"the scale factor {describe(factor)} times {p.instance}.{var.name} = {base!r} is {scaled!r}",
            "a finite scale factor and product",
        )
    return scaled


def _swept_plan(
    f: FileReader,
    spec: SweepSpec,
    plan: RunPlan,
    point: tuple[Any, ...],
    resolved: list[_Resolved],
    name: str,
) -> RunPlan:
    """``plan`` renamed ``name``, with the start values of the swept ``point``."""
    instances = list(plan.instances)
    for p, item, (index, elements) in zip(spec.parameters, point, resolved, strict=True):
        values = _element_values(f, p, p.key, item, elements)
        swept = [(var, value) for (var, _), value in zip(elements, values, strict=True)]
        instances[index] = _with_start_values(instances[index], swept, p.key)
    return replace(plan, name=name, instances=tuple(instances))


def _with_start_values(inst: InstancePlan, values: list[tuple[FmuVariable, Any]], key: str) -> InstancePlan:
    """``inst`` with these start values (set by the scenario key ``key``): each replaces the variable's
    own, or is appended."""
    start = list(inst.start_values)
    position = {var.name: k for k, (var, _) in enumerate(start)}
    for var, value in values:
        if var.name in position:
            start[position[var.name]] = (var, value)
        else:
            start.append((var, value))
    swept = {var.name for var, _ in values}
    keys = tuple((n, k) for n, k in inst.start_keys if n not in swept) + tuple(
        (n, key) for n in sorted(swept)
    )
    return replace(inst, start_values=tuple(start), start_keys=keys)

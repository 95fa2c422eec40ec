"""The system FMU's variables and its model description (FMI 2.0), for FMPy's container FMU.

The container's binary reserves value reference 0 for the independent
variable ``time`` and maps value reference k >= 1 to ``variables[k - 1]`` of
its container.json. FMPy 0.3.32's ``create_container_fmu`` numbers the model
description's variables from 0 without a ``time`` variable, so every value
reference would be off by one: the model description written here starts
with ``time`` (valueReference 0, causality ``independent``) and numbers the
system's variables from 1, in the order of container.json.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ... import __version__
from ..scenario import InstancePlan, RunPlan, Scenario
from .common import literal

if TYPE_CHECKING:
    from fmpy.model_description import ModelDescription, ModelVariable, Unit

__all__ = ["SystemVariable", "container_model_description", "system_variables"]


@dataclass(frozen=True)
class SystemVariable:
    """One variable of the system FMU: ``instance.variable``, mapped to one variable of one inner FMU."""

    name: str
    instance: int
    inner: ModelVariable  # of the inner FMU
    causality: str
    start: object = None
    given: bool = False
    """True if the scenario sets the start value (only those are set by the container at instantiation)."""


def system_variables(plan: RunPlan, descriptions: list[ModelDescription]) -> list[SystemVariable]:
    """The system FMU's variables, in value-reference order from 1 (0 is ``time``).

    Outputs: the scenario's recorded columns (``instance.variable``, as in the
    run CSV). Parameters: every parameter of every inner FMU, its start value
    the scenario's or the FMU's own. Inputs: the inner inputs no connection
    feeds, with the scenario's start value or the FMU's.
    """
    recorded = {name for name, _ in plan.columns}
    result = _recorded_outputs(plan, descriptions)
    for i, spec in enumerate(plan.instances):
        result += [var for var in _settable_variables(i, spec, descriptions[i]) if var.name not in recorded]
    return result


def _recorded_outputs(plan: RunPlan, descriptions: list[ModelDescription]) -> list[SystemVariable]:
    index = {spec.name: i for i, spec in enumerate(plan.instances)}
    result = []
    for name, _ in plan.columns:
        instance, variable = name.split(".", 1)
        i = index[instance]
        inner = next(v for v in descriptions[i].modelVariables if v.name == variable)
        result.append(SystemVariable(name, i, inner, "output"))
    return result


def _settable_variables(i: int, spec: InstancePlan, description: ModelDescription) -> list[SystemVariable]:
    """Instance ``i``'s parameters and unconnected inputs, with the scenario's start value or the FMU's."""
    connected = {v.name for v in spec.inputs}
    starts = {var.name: value for var, value in spec.start_values}
    result = []
    for inner in description.modelVariables:
        free_input = inner.causality == "input" and inner.name not in connected
        if not (inner.causality == "parameter" or free_input):
            continue
        given = inner.name in starts
        start = starts[inner.name] if given else inner.start
        result.append(SystemVariable(f"{spec.name}.{inner.name}", i, inner, inner.causality, start, given))
    return result


def container_model_description(
    plan: RunPlan, scenario: Scenario, variables: list[SystemVariable], descriptions: list[ModelDescription]
) -> ModelDescription:
    """The system FMU's ``fmpy.model_description.ModelDescription``: ``time``, then ``variables`` from 1."""
    from fmpy.model_description import Unknown

    md = _header(plan, scenario)
    units = _inner_units(descriptions)
    md.modelVariables.append(_time_variable())
    used = {"s"}
    for vr, var in enumerate(variables, start=1):
        mv = _model_variable(vr, var)
        if mv.unit:
            used.add(mv.unit)
        md.modelVariables.append(mv)
    md.unitDefinitions = [units[name] for name in units if name in used]
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    md.outputs = [Unknown(variable=v, dependencies=[]) for v in outputs]
    md.initialUnknowns = [Unknown(variable=v) for v in outputs]
    return md


def _header(plan: RunPlan, scenario: Scenario) -> ModelDescription:
    """A model description without variables: names, a fresh GUID, co-simulation, the default experiment."""
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription

    e = plan.experiment
    md = ModelDescription()
    md.fmiVersion = "2.0"
    md.modelName = f"{scenario.name}_{plan.name}"
    md.guid = "{" + str(uuid.uuid4()) + "}"
    md.description = (
        f"{scenario.description or scenario.name}: run {plan.name} as one FMU "
        f"({', '.join(s.name for s in plan.instances)}), Jacobi at a fixed step of {e.step:g} s"
    )
    md.generationTool = f"ppc-cosim {__version__} export-system (FMPy 0.3.32 container_fmu)"
    md.variableNamingConvention = "structured"
    md.coSimulation = CoSimulation(modelIdentifier="container_fmu")
    md.coSimulation.fixedInternalStepSize = e.step
    md.defaultExperiment = DefaultExperiment(
        startTime=str(e.start), stopTime=str(e.stop), stepSize=str(e.step)
    )
    return md


def _inner_units(descriptions: list[ModelDescription]) -> dict[str, Unit]:
    """Every unit definition of the inner FMUs by name (the first one wins), and ``s`` for ``time``."""
    from fmpy.model_description import BaseUnit, Unit

    units: dict[str, Unit] = {}
    for description in descriptions:
        for unit in description.unitDefinitions:
            units.setdefault(unit.name, unit)
    if "s" not in units:
        units["s"] = Unit(name="s", baseUnit=BaseUnit(s=1))
    return units


def _time_variable() -> ModelVariable:
    from fmpy.model_description import ModelVariable

    time = ModelVariable(name="time", valueReference=0, type="Real", causality="independent")
    time.variability = "continuous"
    time.description = "Simulation time"
    time.unit = "s"
    return time


def _model_variable(vr: int, var: SystemVariable) -> ModelVariable:
    """The system's model variable for ``var`` at value reference ``vr``: the inner one's type and unit."""
    from fmpy.model_description import ModelVariable

    inner = var.inner
    mv = ModelVariable(name=var.name, valueReference=vr, type=inner.type, causality=var.causality)
    mv.variability = inner.variability
    mv.description = inner.description
    if inner.type == "Real" and inner.unit:
        mv.unit = inner.unit
    if var.causality == "parameter":
        mv.initial = "exact"
    if var.causality != "output":
        mv.start = literal(var.start) if var.start is not None else None
    return mv

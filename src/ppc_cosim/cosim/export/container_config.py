"""The container FMU's configuration (``resources/container.json``), written by FMPy 0.3.32.

FMPy's ``write_configuration`` emits a connection's ``variableType`` as the
FMI 2.0 type name (``"Real"``), which the container binary's JSON reader
rejects (``unknown variant `Real```; it knows the FMI 3.0 names ``Float64``,
``Int32``, ...): the connections' types are translated after writing.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import wiring
from ..scenario import RunPlan
from .common import ExportError
from .container_model import SystemVariable

if TYPE_CHECKING:
    from fmpy.container_fmu.config import Configuration
    from fmpy.model_description import ModelDescription

__all__ = ["CONTAINER_TYPES", "container_json"]

CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32"}
"""FMI 2.0 type name -> the container binary's type name (Boolean and String are spelled alike)."""


def container_json(
    plan: RunPlan, md: ModelDescription, variables: list[SystemVariable], descriptions: list[ModelDescription]
) -> dict[str, Any]:
    """container.json written by FMPy's ``write_configuration``, then adjusted for the container binary.

    Raises ExportError if FMPy's file does not have one entry per system
    variable or not the run's communication step.
    """
    from fmpy.container_fmu import write_configuration

    configuration = _configuration(plan, md, variables, descriptions)
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_container_") as tmp:
        path = Path(tmp) / "container.json"
        write_configuration(configuration, path)
        data = json.loads(path.read_text(encoding="utf-8"))
    _adjust(data, plan, variables)
    if len(data["variables"]) != len(variables) or not math.isclose(
        data["fixedStepSize"], plan.experiment.step
    ):
        raise ExportError("FMPy's container configuration does not have the expected variables and step")
    return data


def _configuration(
    plan: RunPlan, md: ModelDescription, variables: list[SystemVariable], descriptions: list[ModelDescription]
) -> Configuration:
    """FMPy's ``Configuration``: one component per instance, its connections and the variable mappings."""
    from fmpy.container_fmu.config import Component, Configuration, Connection

    components = [
        Component(name=spec.name, filename=Path(spec.fmu), modelDescription=descriptions[i])
        for i, spec in enumerate(plan.instances)
    ]
    by_name = [{v.name: v for v in d.modelVariables} for d in descriptions]
    connections = [
        Connection(
            startElement=components[wire.source],
            startConnectors=[by_name[wire.source][wire.source_var.name]],
            endElement=components[wire.target],
            endConnectors=[by_name[wire.target][wire.target_var.name]],
        )
        for wire in wiring.wires(plan)
    ]
    mappings = {
        mv: [(components[var.instance], var.inner)]
        for mv, var in zip(md.modelVariables[1:], variables, strict=True)
    }
    return Configuration(
        parallelDoStep=False,
        modelDescription=md,
        components=components,
        connections=connections,
        variableMappings=mappings,
    )


def _adjust(data: dict[str, Any], plan: RunPlan, variables: list[SystemVariable]) -> None:
    """Keep only the scenario's start values, translate the connection types, one folder per instance."""
    for entry, var in zip(data["variables"], variables, strict=True):
        # The other start values stay the inner FMU's own (pythonfmu writes Real start values with
        # 16 digits, which do not always round-trip).
        if not var.given:
            entry.pop("start", None)
    for connection in data["connections"]:  # FMPy 0.3.32 writes "Real"; the binary expects "Float64"
        connection["variableType"] = CONTAINER_TYPES.get(
            connection["variableType"], connection["variableType"]
        )
    for component, spec in zip(data["components"], plan.instances, strict=True):
        component["path"] = spec.name  # two instances may share an FMU file

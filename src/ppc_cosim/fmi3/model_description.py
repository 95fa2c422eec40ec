"""Complete pythonfmu3's modelDescription.xml (FMI 3.0): units, start values, capabilities, structure.

pythonfmu3 0.3.4 writes each variable's ``unit`` but no ``UnitDefinitions``
(unless given its own Unit objects, which always carry a BaseUnit, also for
the units with no integer SI decomposition: :data:`ppc_cosim.fmi.model_description.BASE_UNITS`);
start values with 16 significant digits (not always enough for a double to
read back the same) and, past 1000 characters, only the first character;
``canHandleVariableCommunicationStepSize="false"`` whatever it is told (its
to_xml reuses the last value of another loop); and ``Output`` elements
without ``dependencies``, which FMI 3.0 reads as "depends on every known".
The co-simulation outputs of these FMUs have no direct feedthrough (as in
FMI 2.0: docs/fmu-interface.md), so each ``Output`` gets ``dependencies=""``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any
from xml.etree.ElementTree import Element

from ..errors import FMUFileError
from ..fmi.model_description import BASE_UNITS, unit_definitions

__all__ = ["complete_fmi3_description", "check_fmi3_description"]

_BEFORE_UNITS = ("ModelExchange", "CoSimulation", "ScheduledExecution")
"""The elements UnitDefinitions follows in an FMI 3.0 model description."""


def _start_text(start: Any) -> str:
    """A start value as FMI 3.0 text: shortest round-trip reprs, space-separated for an array."""
    values = start if isinstance(start, list | tuple) else [start]
    return " ".join(repr(float(v)) for v in values)


def complete_fmi3_description(root: Element, variables: Iterable[Any]) -> Element:
    """Add UnitDefinitions, exact start values, the true step-size capability and Output dependencies.

    ``variables`` are pythonfmu3's variable objects (their ``start`` as pythonfmu3 computed it).
    """
    model_variables = root.find("ModelVariables")
    if model_variables is None:
        raise FMUFileError("the model description has no ModelVariables; expected pythonfmu3's")
    by_reference = {node.get("valueReference"): node for node in model_variables}
    used: list[str] = []
    for var in variables:
        node = by_reference[str(var.value_reference)]
        if node.tag == "Float64" and getattr(var, "start", None) is not None:
            node.set("start", _start_text(var.start))
        unit = node.get("unit")
        if unit is not None and unit not in used:
            if unit not in BASE_UNITS:
                raise KeyError(f"unit {unit!r} of {node.get('name')} has no BaseUnit definition")
            used.append(unit)
    if used:
        position = sum(1 for child in root if child.tag in _BEFORE_UNITS)
        root.insert(position, unit_definitions(used))
    cosimulation = root.find("CoSimulation")
    if cosimulation is not None:
        cosimulation.set("canHandleVariableCommunicationStepSize", "true")
    for output in root.iterfind("ModelStructure/Output"):
        output.set("dependencies", "")
    return root


def check_fmi3_description(root: Element) -> list[str]:
    """The project's own checks of an FMI 3.0 model description, one message per problem.

    Every variable has a description; no input or independent variable has
    an ``initial`` attribute; every Float64 has a
    ``unit`` declared in ``UnitDefinitions``; there is exactly one
    independent variable; every output is listed as ``Output`` with
    (empty) ``dependencies`` and as ``InitialUnknown``.
    """
    problems: list[str] = []
    if not (root.get("description") or "").strip():
        problems.append("the model has no description")
    declared = {unit.get("name") for unit in root.iterfind("UnitDefinitions/Unit")}
    variables = list(root.find("ModelVariables") or [])
    if not variables:
        problems.append("the model has no variables")
    for node in variables:
        problems += _variable_problems(node, declared)
    independent = [n for n in variables if n.get("causality") == "independent"]
    if len(independent) != 1:
        problems.append(f"expected exactly one independent variable, found {len(independent)}")
    outputs = {n.get("valueReference") for n in variables if n.get("causality") == "output"}
    listed = {o.get("valueReference"): o for o in root.iterfind("ModelStructure/Output")}
    unknowns = {u.get("valueReference") for u in root.iterfind("ModelStructure/InitialUnknown")}
    for reference in sorted(outputs, key=lambda r: int(r or 0)):
        output = listed.get(reference)
        if output is None or output.get("dependencies") is None:
            problems.append(f"output {reference} is not an Output with dependencies in ModelStructure")
        if reference not in unknowns:
            problems.append(f"output {reference} is not an InitialUnknown in ModelStructure")
    return problems


def _variable_problems(node: Element, declared: set[str | None]) -> list[str]:
    """The problems of one variable element (description, initial, unit)."""
    name, causality = node.get("name"), node.get("causality")
    problems = []
    if not (node.get("description") or "").strip():
        problems.append(f"variable {name} has no description")
    if causality in ("input", "independent") and node.get("initial") is not None:
        problems.append(f"variable {name} has causality {causality} and an initial attribute")
    if node.tag == "Float64":
        unit = node.get("unit")
        if not unit:
            problems.append(f"Float64 variable {name} has no unit")
        elif unit not in declared:
            problems.append(f"unit {unit!r} of {name} is not declared in UnitDefinitions")
    return problems

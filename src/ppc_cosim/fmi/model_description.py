"""Complete pythonfmu's modelDescription.xml: units and ModelStructure.

pythonfmu 0.7 writes no units and no ``ModelStructure/InitialUnknowns``;
FMI 2.0 (section 2.2.8) expects every output and every calculated start
value among the initial unknowns. Our co-simulation outputs have no direct
feedthrough (tau is computed inside doStep and held), so each output's
``dependencies`` is empty. pythonfmu also writes ``initial="exact"`` on
inputs, which FMI 2.0 does not allow: it is removed.
"""

from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from ..errors import FMUFileError

__all__ = ["complete_model_description", "check_model_description", "unit_definitions", "BASE_UNITS"]

BASE_UNITS: dict[str, dict[str, int] | None] = {
    "1": {},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "1/s3": {"s": -3},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    # Gains whose unit has a fractional or parameter-dependent exponent: FMI 2.0 BaseUnit
    # exponents are integers, so these are declared by name only (a Unit without BaseUnit).
    "1/s1.5": None,
    "1/s4.5": None,
    "rad^(1-kappa11)/s": None,
    "rad^(1-kappa22)/s": None,
}
"""SI decomposition of every unit the FMUs use (FMI 2.0 BaseUnit exponents; None: no BaseUnit)."""


_NO_INITIAL = ("input", "independent")
"""Causalities whose variables may not have an ``initial`` attribute (FMI 2.0 section 2.2.7)."""


def _required_child(root: Element, tag: str) -> Element:
    """The ``tag`` child of pythonfmu's model description (FMUFileError if it has none)."""
    child = root.find(tag)
    if child is None:
        raise FMUFileError(f"the model description has no {tag} element; expected pythonfmu's {tag}")
    return child


def unit_definitions(used: list[str]) -> Element:
    """The ``UnitDefinitions`` element of the units ``used`` (keys of :data:`BASE_UNITS`), in that order.

    Its layout is the same in FMI 2.0 and 3.0: ``Unit name`` with an optional ``BaseUnit``.
    """
    definitions = Element("UnitDefinitions")
    for unit in used:
        unit_node = SubElement(definitions, "Unit", {"name": unit})
        base = BASE_UNITS[unit]
        if base is not None:
            SubElement(unit_node, "BaseUnit", {k: str(v) for k, v in base.items()})
    return definitions


def complete_model_description(root: Element, units: dict[str, str]) -> Element:
    """Add UnitDefinitions, ``unit`` attributes, output dependencies and InitialUnknowns."""
    variables = _required_child(root, "ModelVariables")
    used: list[str] = []
    indices: dict[str, int] = {}
    for index, scalar in enumerate(variables, start=1):
        name = scalar.attrib["name"]  # FMI 2.0 requires it on every ScalarVariable
        indices[name] = index
        if scalar.get("causality") in _NO_INITIAL:
            # pythonfmu writes initial="exact" on inputs; FMI 2.0 (2.2.7, case D) allows no
            # initial there, and FMI Library (libcosim's importer) logs an error per variable.
            scalar.attrib.pop("initial", None)
        unit = units.get(name)
        real = scalar.find("Real")
        if unit is not None and real is not None:
            if unit not in BASE_UNITS:
                raise KeyError(f"unit {unit!r} of {name} has no BaseUnit definition")
            real.set("unit", unit)
            if unit not in used:
                used.append(unit)
    if used:
        position = 1 if root[0].tag in ("CoSimulation", "ModelExchange") else 0
        root.insert(position, unit_definitions(used))

    structure = _required_child(root, "ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = [s for s in variables if s.get("causality") == "output"]
    calculated = [
        s
        for s in variables
        if s.get("causality") == "output" or (s.get("causality") == "calculatedParameter")
    ]
    if outputs:
        node = SubElement(structure, "Outputs")
        for scalar in outputs:
            SubElement(node, "Unknown", {"index": str(indices[scalar.attrib["name"]]), "dependencies": ""})
    if calculated:
        node = SubElement(structure, "InitialUnknowns")
        for scalar in calculated:
            SubElement(node, "Unknown", {"index": str(indices[scalar.attrib["name"]])})
    return root


def check_model_description(root: Element) -> list[str]:
    """The project's own checks beyond fmpy's validation, one message per problem.

    Every variable has a description; no input has an ``initial`` attribute
    (fmpy does not check it, FMI Library does); every Real has a ``unit`` declared in
    ``UnitDefinitions``; ``ModelStructure`` has ``InitialUnknowns`` (and
    ``Outputs``) when the model has outputs.
    """
    problems: list[str] = []
    if not (root.get("description") or "").strip():
        problems.append("the model has no description")
    declared = {unit.get("name") for unit in root.iterfind("UnitDefinitions/Unit")}
    variables = root.find("ModelVariables")
    scalars = [] if variables is None else list(variables.iterfind("ScalarVariable"))
    if not scalars:
        problems.append("the model has no ScalarVariable")
    for scalar in scalars:
        name = scalar.get("name")
        if not (scalar.get("description") or "").strip():
            problems.append(f"variable {name} has no description")
        if scalar.get("causality") in _NO_INITIAL and scalar.get("initial") is not None:
            problems.append(
                f"variable {name} has causality {scalar.get('causality')} and initial="
                f"{scalar.get('initial')!r}; FMI 2.0 allows no initial attribute there"
            )
        real = scalar.find("Real")
        if real is None:
            continue
        unit = real.get("unit")
        if not unit:
            problems.append(f"Real variable {name} has no unit")
        elif unit not in declared:
            problems.append(f"unit {unit!r} of {name} is not declared in UnitDefinitions")
    has_outputs = any(s.get("causality") == "output" for s in scalars)
    structure = root.find("ModelStructure")
    if has_outputs:
        if structure is None or structure.find("Outputs") is None:
            problems.append("ModelStructure has no Outputs although the model has outputs")
        if structure is None or structure.find("InitialUnknowns") is None:
            problems.append("ModelStructure has no InitialUnknowns although the model has outputs")
    return problems

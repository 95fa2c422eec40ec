"""``export_ssp``: one run of a scenario as an SSP 1.0 archive (``.ssp``), and FMPy's view of its bindings.

The archive holds ``SystemStructure.ssd`` (one component per instance, its
connectors, the connections, the units, the default experiment and the
scenario's master as an annotation), one SSV file of start values per
instance that has any, bound to its component, and the FMUs under
``resources/``. It contains no master algorithm (SSP 1.0 has none); FMPy's
``simulate_ssp`` runs it with a fixed-step Jacobi loop.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING
from xml.etree.ElementTree import Element, ElementTree, SubElement, indent, register_namespace

from ... import __version__
from .. import wiring
from ..archive import atomic_zip
from ..scenario import InstancePlan, RunPlan, Scenario
from .common import ExportError, literal, read_descriptions, select_run

if TYPE_CHECKING:
    from fmpy.model_description import BaseUnit, ModelDescription
    from fmpy.ssp.ssd import ParameterSet

__all__ = ["export_ssp", "fmpy_parameter_set", "start_values_path"]

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
PPC_NS = "urn:ppc-cosim:ssp"

_SSP_TYPES = {
    "Real": "Real",
    "Integer": "Integer",
    "Enumeration": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}
_BASE_UNIT_KEYS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _q(namespace: str, tag: str) -> str:
    return f"{{{namespace}}}{tag}"


def start_values_path(instance: str) -> str:
    """The archive path of one instance's start values (an SSV ParameterSet, names as in its FMU)."""
    return f"resources/{instance}_start_values.ssv"


def export_ssp(scenario: Scenario, out: str | Path, controller: str | None = None) -> tuple[Path, RunPlan]:
    """Write one run of ``scenario`` as an SSP 1.0 archive at ``out``; return (path, the run).

    SystemStructure.ssd: one Component per instance (``source`` =
    ``resources/<FMU file>``) with a Connector for each input, output and
    parameter of its FMU (kind and type from the model description, the unit
    when it has an SI decomposition) and, if the scenario sets start values
    for it, a ParameterBinding to ``start_values_path(instance)``; one
    Connection per scalar connection; the SSD's Units; the DefaultExperiment
    (start, stop) and an annotation with the scenario's master, order and
    communication step (SSP 1.0 has no element for them).
    """
    for prefix, namespace in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS), ("ppc", PPC_NS)):
        register_namespace(prefix, namespace)
    plan = select_run(scenario, controller)
    descriptions = read_descriptions(plan)
    units = _si_units(descriptions)
    root = Element(
        _q(SSD_NS, "SystemStructureDescription"),
        {
            "version": "1.0",
            "name": f"{scenario.name}_{plan.name}",
            "generationTool": f"ppc-cosim {__version__} export-ssp",
        },
    )
    system = SubElement(root, _q(SSD_NS, "System"), {"name": scenario.name})
    if scenario.description:
        system.set("description", scenario.description)
    files, value_sets = _add_components(system, scenario, plan, descriptions, units)
    _add_connections(system, plan)
    if units:
        _add_units(root, units)
    _add_experiment(root, plan)
    out = Path(out)
    with atomic_zip(out) as archive:
        archive.writestr("SystemStructure.ssd", _xml(root))
        for name, values in value_sets.items():
            archive.writestr(name, _xml(values))
        for name, path in files.items():
            archive.write(path, name)
    return out, plan


def _si_units(descriptions: list[ModelDescription]) -> dict[str, BaseUnit]:
    """Unit name -> its ``BaseUnit``, for every unit of the FMUs that has an SI decomposition."""
    units: dict[str, BaseUnit] = {}
    for description in descriptions:
        for unit in description.unitDefinitions:
            if unit.baseUnit is not None:
                units.setdefault(unit.name, unit.baseUnit)
    return units


def _add_components(
    system: Element,
    scenario: Scenario,
    plan: RunPlan,
    descriptions: list[ModelDescription],
    units: dict[str, BaseUnit],
) -> tuple[dict[str, Path], dict[str, Element]]:
    """The Elements: one Component per instance; return (archive name -> FMU file, SSV name -> its XML)."""
    elements = SubElement(system, _q(SSD_NS, "Elements"))
    files: dict[str, Path] = {}
    value_sets: dict[str, Element] = {}
    for spec, description in zip(plan.instances, descriptions, strict=True):
        source = f"resources/{spec.fmu.name}"
        if files.setdefault(source, spec.fmu) != spec.fmu:
            raise ExportError(
                f"{scenario.path}: two different FMU files named {spec.fmu.name} ({files[source]}, "
                f"{spec.fmu}); expected distinct file names (they name the SSP's resources)"
            )
        component = SubElement(
            elements,
            _q(SSD_NS, "Component"),
            {"name": spec.name, "type": "application/x-fmu-sharedlibrary", "source": source},
        )
        _add_connectors(component, description, units)
        if spec.start_values:
            ssv = start_values_path(spec.name)
            bindings = SubElement(component, _q(SSD_NS, "ParameterBindings"))
            SubElement(bindings, _q(SSD_NS, "ParameterBinding"), {"source": ssv})
            value_sets[ssv] = _parameter_set(spec)
    return files, value_sets


def _add_connectors(component: Element, description: ModelDescription, units: dict[str, BaseUnit]) -> None:
    """A Connector per input, output and parameter: kind = causality, the type, the unit if in ``units``."""
    connectors = SubElement(component, _q(SSD_NS, "Connectors"))
    for var in description.modelVariables:
        if var.causality not in ("input", "output", "parameter") or var.type not in _SSP_TYPES:
            continue
        connector = SubElement(connectors, _q(SSD_NS, "Connector"), {"name": var.name, "kind": var.causality})
        attributes = {"unit": var.unit} if var.type == "Real" and var.unit in units else {}
        SubElement(connector, _q(SSC_NS, _SSP_TYPES[var.type]), attributes)


def _add_connections(system: Element, plan: RunPlan) -> None:
    connections = SubElement(system, _q(SSD_NS, "Connections"))
    for wire in wiring.wires(plan):
        SubElement(
            connections,
            _q(SSD_NS, "Connection"),
            {
                "startElement": plan.instances[wire.source].name,
                "startConnector": wire.source_var.name,
                "endElement": plan.instances[wire.target].name,
                "endConnector": wire.target_var.name,
            },
        )


def _add_units(root: Element, units: dict[str, BaseUnit]) -> None:
    """The Units: each unit's SI exponents, and its factor and offset when they are not 1 and 0."""
    unit_list = SubElement(root, _q(SSD_NS, "Units"))
    for name, base in units.items():
        unit = SubElement(unit_list, _q(SSC_NS, "Unit"), {"name": name})
        exponents = {key: str(getattr(base, key)) for key in _BASE_UNIT_KEYS if getattr(base, key)}
        if base.factor != 1.0:
            exponents["factor"] = repr(base.factor)
        if base.offset != 0.0:
            exponents["offset"] = repr(base.offset)
        SubElement(unit, _q(SSC_NS, "BaseUnit"), exponents)


def _add_experiment(root: Element, plan: RunPlan) -> None:
    """The DefaultExperiment (start, stop) and the master's annotation (algorithm, step, order)."""
    e = plan.experiment
    SubElement(root, _q(SSD_NS, "DefaultExperiment"), {"startTime": repr(e.start), "stopTime": repr(e.stop)})
    annotations = SubElement(root, _q(SSD_NS, "Annotations"))
    annotation = SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": "org.ppc-cosim.master"})
    SubElement(
        annotation,
        _q(PPC_NS, "Master"),
        {
            "algorithm": plan.algorithm,
            "stepSize": repr(e.step),
            "order": " ".join(plan.instances[k].name for k in plan.order),
        },
    )


def _parameter_set(spec: InstancePlan) -> Element:
    """The SSV ParameterSet of one instance's start values, named as in its FMU."""
    values = Element(_q(SSV_NS, "ParameterSet"), {"version": "1.0", "name": f"{spec.name}_start_values"})
    parameters = SubElement(values, _q(SSV_NS, "Parameters"))
    for var, value in spec.start_values:
        parameter = SubElement(parameters, _q(SSV_NS, "Parameter"), {"name": var.name})
        SubElement(parameter, _q(SSV_NS, _SSP_TYPES[var.type]), {"value": literal(value)})
    return values


def fmpy_parameter_set(ssp: str | Path) -> ParameterSet:
    """The start values of an SSP's component bindings as one ``fmpy.ssp.ssd.ParameterSet``.

    For ``fmpy.ssp.simulation.simulate_ssp(..., parameter_set=...)``: FMPy
    0.3.32 applies no binding of the SSD itself, only this argument, with the
    names prefixed by the component (``plant.substeps``).
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(str(ssp))
    parameters = [
        Parameter(name=f"{element.name}.{p.name}", type=p.type, value=p.value)
        for element in ssd.system.elements
        for binding in element.parameterBindings
        for values in binding.parameterValues
        for p in values.parameters
    ]
    return ParameterSet(name="start_values", parameters=parameters)


def _xml(root: Element) -> bytes:
    """``root`` indented, as UTF-8 bytes with an XML declaration."""
    indent(root)
    buffer = io.BytesIO()
    ElementTree(root).write(buffer, encoding="utf-8", xml_declaration=True)
    return buffer.getvalue()

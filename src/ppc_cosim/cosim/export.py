"""Export a scenario for other tools: one system FMU (FMPy's container FMU) or an SSP archive.

:func:`export_system` writes a single FMI 2.0 co-simulation FMU that holds
every FMU of one run of a scenario (reference, controller, plant), their
start values and connections, built on FMPy 0.3.32's container FMU
(``fmpy.container_fmu``: a prebuilt binary that reads
``resources/container.json``). Two defects of that FMPy release are worked
around here, and nowhere else:

* its configuration writer (``write_configuration``) emits a connection's
  ``variableType`` as the FMI 2.0 type name (``"Real"``), which the binary's
  JSON reader rejects (``unknown variant `Real```; it knows the FMI 3.0 names
  ``Float64``, ``Int32``, ...): the connections' types are translated after
  writing;
* the binary reserves value reference 0 for the independent variable
  ``time`` and maps value reference k >= 1 to ``variables[k - 1]`` of
  container.json, but ``create_container_fmu`` numbers the model
  description's variables from 0 without a ``time`` variable, so every
  value reference would be off by one: the model description written here
  starts with ``time`` (valueReference 0, causality ``independent``) and
  numbers the system's variables from 1, in the order of container.json.

The container steps its FMUs Jacobi-style at a fixed internal step (the
scenario's communication step): at t_n = t0 + n h every FMU does
``doStep(t_n, h)``, then every connection is transferred; before
initialisation ends it transfers once. That is the project's Jacobi master
step for step, so :func:`export_system` refuses a Gauss-Seidel scenario
unless ``algorithm="jacobi"`` is passed.

:func:`export_ssp` writes an SSP 1.0 archive (``.ssp``): ``SystemStructure.ssd``
with one component per instance, its connectors, the connections and the
start values as parameter bindings to an SSV file, and the FMUs under
``resources/``. It contains no master algorithm (SSP 1.0 has none); FMPy's
``simulate_ssp`` runs it with a fixed-step Jacobi loop.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree.ElementTree import Element, ElementTree, SubElement, indent

from .. import __version__
from ..errors import PpcCosimError
from .scenario import RunPlan, Scenario, plan_runs

__all__ = [
    "ExportError",
    "SystemVariable",
    "export_ssp",
    "export_system",
    "fmpy_parameter_set",
    "select_run",
    "start_values_path",
    "system_variables",
]

CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32"}
"""FMI 2.0 type name -> the container binary's type name (Boolean and String are spelled alike)."""


class ExportError(PpcCosimError):
    """A scenario cannot be exported as asked."""


@dataclass(frozen=True)
class SystemVariable:
    """One variable of the system FMU: ``instance.variable``, mapped to one variable of one inner FMU."""

    name: str
    instance: int
    inner: object  # fmpy.model_description.ModelVariable of the inner FMU
    causality: str
    start: object = None
    given: bool = False
    """True if the scenario sets the start value (only those are set by the container at instantiation)."""


def select_run(scenario: Scenario, controller: str | None = None) -> RunPlan:
    """The run of ``scenario`` named ``controller`` (its FMU's file stem), or the first one."""
    plans = plan_runs(scenario)
    if controller is None:
        return plans[0]
    names = [plan.name for plan in plans]
    if controller not in names:
        raise ExportError(f"{scenario.path}: no run named {controller!r}; expected one of {', '.join(names)}")
    return plans[names.index(controller)]


def _descriptions(plan: RunPlan) -> list:
    from fmpy import read_model_description

    return [read_model_description(str(spec.fmu), validate=False) for spec in plan.instances]


def _literal(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def system_variables(plan: RunPlan, descriptions: list) -> list[SystemVariable]:
    """The system FMU's variables, in value-reference order from 1 (0 is ``time``).

    Outputs: the scenario's recorded columns (``instance.variable``, as in the
    run CSV). Parameters: every parameter of every inner FMU, its start value
    the scenario's or the FMU's own. Inputs: the inner inputs no connection
    feeds, with the scenario's start value or the FMU's.
    """
    connected = {(i, v.name) for i, spec in enumerate(plan.instances) for v in spec.inputs}
    index = {spec.name: i for i, spec in enumerate(plan.instances)}
    recorded = {name for name, _ in plan.columns}
    result: list[SystemVariable] = []
    for name, _ in plan.columns:
        instance, variable = name.split(".", 1)
        i = index[instance]
        inner = next(v for v in descriptions[i].modelVariables if v.name == variable)
        result.append(SystemVariable(name, i, inner, "output"))
    for i, spec in enumerate(plan.instances):
        starts = {var.name: value for var, value in spec.start_values}
        for inner in descriptions[i].modelVariables:
            name = f"{spec.name}.{inner.name}"
            free_input = inner.causality == "input" and (i, inner.name) not in connected
            if name in recorded or not (inner.causality == "parameter" or free_input):
                continue
            given = inner.name in starts
            start = starts[inner.name] if given else inner.start
            result.append(SystemVariable(name, i, inner, inner.causality, start, given))
    return result


def _container_model_description(
    plan: RunPlan, scenario: Scenario, variables: list[SystemVariable], descriptions
):
    from fmpy.model_description import (
        BaseUnit,
        CoSimulation,
        DefaultExperiment,
        ModelDescription,
        ModelVariable,
        Unit,
        Unknown,
    )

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
    units = {}
    for description in descriptions:
        for unit in description.unitDefinitions:
            units.setdefault(unit.name, unit)
    time = ModelVariable(name="time", valueReference=0, type="Real", causality="independent")
    time.variability = "continuous"
    time.description = "Simulation time"
    time.unit = "s"
    md.modelVariables.append(time)
    if "s" not in units:
        units["s"] = Unit(name="s", baseUnit=BaseUnit(s=1))
    used = {"s"}
    for vr, var in enumerate(variables, start=1):
        inner = var.inner
        mv = ModelVariable(name=var.name, valueReference=vr, type=inner.type, causality=var.causality)
        mv.variability = inner.variability
        mv.description = inner.description
        if inner.type == "Real" and inner.unit:
            mv.unit = inner.unit
            used.add(inner.unit)
        if var.causality == "parameter":
            mv.initial = "exact"
        if var.causality != "output":
            mv.start = _literal(var.start) if var.start is not None else None
        md.modelVariables.append(mv)
    md.unitDefinitions = [units[name] for name in units if name in used]
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    md.outputs = [Unknown(variable=v, dependencies=[]) for v in outputs]
    md.initialUnknowns = [Unknown(variable=v) for v in outputs]
    return md


def _container_json(plan: RunPlan, md, variables: list[SystemVariable], descriptions, step: float) -> dict:
    """container.json written by FMPy's ``write_configuration``, its connection types translated."""
    from fmpy.container_fmu import write_configuration
    from fmpy.container_fmu.config import Component, Configuration, Connection

    components = [
        Component(name=spec.name, filename=Path(spec.fmu), modelDescription=descriptions[i])
        for i, spec in enumerate(plan.instances)
    ]
    owners = []
    for i, spec in enumerate(plan.instances):
        owners += [(i, var) for var in spec.reads]
    by_name = [{v.name: v for v in d.modelVariables} for d in descriptions]
    connections = []
    for i, spec in enumerate(plan.instances):
        for var, source in zip(spec.inputs, plan.sources[i], strict=True):
            src, src_var = owners[source]
            connections.append(
                Connection(
                    startElement=components[src],
                    startConnectors=[by_name[src][src_var.name]],
                    endElement=components[i],
                    endConnectors=[by_name[i][var.name]],
                )
            )
    mappings = {
        mv: [(components[var.instance], var.inner)]
        for mv, var in zip(md.modelVariables[1:], variables, strict=True)
    }
    configuration = Configuration(
        parallelDoStep=False,
        modelDescription=md,
        components=components,
        connections=connections,
        variableMappings=mappings,
    )
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_container_") as tmp:
        path = Path(tmp) / "container.json"
        write_configuration(configuration, path)
        data = json.loads(path.read_text(encoding="utf-8"))
    for entry, var in zip(data["variables"], variables, strict=True):
        # Only the scenario's start values are set; the others stay the inner FMU's own values
        # (pythonfmu writes Real start values with 16 digits, which do not always round-trip).
        if not var.given:
            entry.pop("start", None)
    for connection in data["connections"]:  # FMPy 0.3.32 writes "Real"; the binary expects "Float64"
        connection["variableType"] = CONTAINER_TYPES.get(
            connection["variableType"], connection["variableType"]
        )
    for component, spec in zip(data["components"], plan.instances, strict=True):
        component["path"] = spec.name  # one folder per instance (two instances may share an FMU file)
    if len(data["variables"]) != len(variables) or not math.isclose(data["fixedStepSize"], step):
        raise ExportError("FMPy's container configuration does not have the expected variables and step")
    return data


def _platforms(plan: RunPlan) -> list[str]:
    """The FMI 2.0 platforms for which every inner FMU has a binary and FMPy ships the container's."""
    common = None
    for spec in plan.instances:
        with zipfile.ZipFile(spec.fmu) as archive:
            found = {
                n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/") and n.count("/") >= 2
            }
        common = found if common is None else common & found
    return sorted((common or set()) & set(_CONTAINER_BINARIES))


_CONTAINER_BINARIES = {
    "linux64": ("x86_64-linux", "container_fmu.so"),
    "win64": ("x86_64-windows", "container_fmu.dll"),
    "darwin64": ("x86_64-darwin", "container_fmu.dylib"),
}


def export_system(
    scenario: Scenario, out: str | Path, controller: str | None = None, algorithm: str | None = None
) -> tuple[Path, RunPlan]:
    """Write one run of ``scenario`` as a single co-simulation FMU at ``out``; return (path, the run).

    ``algorithm``: the master the user asks for; the container is Jacobi, so
    a Gauss-Seidel scenario is refused unless ``algorithm == "jacobi"``.
    """
    import fmpy.container_fmu
    from fmpy.model_description import write_model_description

    if (algorithm or scenario.algorithm) != "jacobi":
        raise ExportError(
            f"{scenario.path}: the container FMU steps its FMUs Jacobi-style (all step, then the outputs "
            f"are transferred) but this scenario's master is {scenario.algorithm}; "
            "pass --master jacobi to export it with Jacobi coupling"
        )
    plan = select_run(scenario, controller)
    descriptions = _descriptions(plan)
    variables = system_variables(plan, descriptions)
    md = _container_model_description(plan, scenario, variables, descriptions)
    data = _container_json(plan, md, variables, descriptions, plan.experiment.step)
    platforms = _platforms(plan)
    if not platforms:
        raise ExportError(
            f"{scenario.path}: the FMUs of run {plan.name} share no platform with FMPy's container"
        )
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    binaries = Path(fmpy.container_fmu.__file__).parent / "binaries"
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_system_") as tmp:
        root = Path(tmp)
        for spec in plan.instances:
            with zipfile.ZipFile(spec.fmu) as archive:
                archive.extractall(root / "resources" / spec.name)
        (root / "resources" / "container.json").write_text(json.dumps(data, indent=2), encoding="utf-8")
        write_model_description(md, root / "modelDescription.xml")
        for platform in platforms:
            source_dir, library = _CONTAINER_BINARIES[platform]
            target = root / "binaries" / platform
            target.mkdir(parents=True)
            shutil.copyfile(binaries / source_dir / library, target / library)
        _zip_folder(root, out)
    return out, plan


def _zip_folder(root: Path, out: Path) -> None:
    partial = out.with_name(out.name + ".part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(root.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(root).as_posix())
    partial.replace(out)


# --- SSP ----------------------------------------------------------------------------------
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
    from xml.etree.ElementTree import register_namespace

    for prefix, namespace in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS), ("ppc", PPC_NS)):
        register_namespace(prefix, namespace)
    plan = select_run(scenario, controller)
    descriptions = _descriptions(plan)
    e = plan.experiment
    units: dict[str, object] = {}
    for description in descriptions:
        for unit in description.unitDefinitions:
            if unit.baseUnit is not None:
                units.setdefault(unit.name, unit.baseUnit)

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
    elements = SubElement(system, _q(SSD_NS, "Elements"))
    files: dict[str, Path] = {}
    value_sets: dict[str, Element] = {}
    for i, spec in enumerate(plan.instances):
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
        connectors = SubElement(component, _q(SSD_NS, "Connectors"))
        for var in descriptions[i].modelVariables:
            if var.causality not in ("input", "output", "parameter") or var.type not in _SSP_TYPES:
                continue
            connector = SubElement(
                connectors, _q(SSD_NS, "Connector"), {"name": var.name, "kind": var.causality}
            )
            attributes = {"unit": var.unit} if var.type == "Real" and var.unit in units else {}
            SubElement(connector, _q(SSC_NS, _SSP_TYPES[var.type]), attributes)
        if spec.start_values:
            ssv = start_values_path(spec.name)
            bindings = SubElement(component, _q(SSD_NS, "ParameterBindings"))
            SubElement(bindings, _q(SSD_NS, "ParameterBinding"), {"source": ssv})
            value_sets[ssv] = _parameter_set(spec.name, spec.start_values)
    connections = SubElement(system, _q(SSD_NS, "Connections"))
    owners = []
    for i, spec in enumerate(plan.instances):
        owners += [(i, var) for var in spec.reads]
    for i, spec in enumerate(plan.instances):
        for var, source in zip(spec.inputs, plan.sources[i], strict=True):
            src, src_var = owners[source]
            SubElement(
                connections,
                _q(SSD_NS, "Connection"),
                {
                    "startElement": plan.instances[src].name,
                    "startConnector": src_var.name,
                    "endElement": spec.name,
                    "endConnector": var.name,
                },
            )
    if units:
        unit_list = SubElement(root, _q(SSD_NS, "Units"))
        for name, base in units.items():
            unit = SubElement(unit_list, _q(SSC_NS, "Unit"), {"name": name})
            exponents = {key: str(getattr(base, key)) for key in _BASE_UNIT_KEYS if getattr(base, key)}
            if base.factor != 1.0:
                exponents["factor"] = repr(base.factor)
            if base.offset != 0.0:
                exponents["offset"] = repr(base.offset)
            SubElement(unit, _q(SSC_NS, "BaseUnit"), exponents)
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

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", _xml(root))
        for name, values in value_sets.items():
            archive.writestr(name, _xml(values))
        for name, path in files.items():
            archive.write(path, name)
    partial.replace(out)
    return out, plan


def _parameter_set(instance: str, start_values) -> Element:
    values = Element(_q(SSV_NS, "ParameterSet"), {"version": "1.0", "name": f"{instance}_start_values"})
    parameters = SubElement(values, _q(SSV_NS, "Parameters"))
    for var, value in start_values:
        parameter = SubElement(parameters, _q(SSV_NS, "Parameter"), {"name": var.name})
        SubElement(parameter, _q(SSV_NS, _SSP_TYPES[var.type]), {"value": _literal(value)})
    return values


def fmpy_parameter_set(ssp: str | Path):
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
    import io

    indent(root)
    buffer = io.BytesIO()
    ElementTree(root).write(buffer, encoding="utf-8", xml_declaration=True)
    return buffer.getvalue()

"""What an FMU declares, read from its modelDescription.xml alone: ``ppc-cosim info`` and the FMUs'
documentation/index.html (:mod:`.fmu_documentation`).

Works on any FMU (FMI 2.0 ScalarVariables; also FMI 3.0's typed variables), from any tool: the
XML is parsed here, nothing is loaded or extracted. The variables come parameters first, then
inputs, outputs and the others, each group in the model description's order.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree
from xml.etree.ElementTree import Element

from ..errors import FMUFileError
from .limits import MAX_XML_BYTES, LimitError

__all__ = ["GROUPS", "FmuSummary", "Variable", "format_info", "read_fmu_summary", "summary_from_xml"]

GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("parameters", ("parameter", "structuralParameter", "calculatedParameter")),
    ("inputs", ("input",)),
    ("outputs", ("output",)),
    ("others", ("local", "independent")),
)
"""The groups of ``ppc-cosim info``, in order, by causality (any other causality goes to the last)."""

_TYPES_2 = ("Real", "Integer", "Boolean", "String", "Enumeration")


@dataclass(frozen=True)
class Variable:
    """One variable of a model description (start: the text of its start attribute, "" if none)."""

    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: str
    description: str


@dataclass(frozen=True)
class FmuSummary:
    """The model description's header, default experiment and variables (grouped, :data:`GROUPS`)."""

    path: Path
    fmi_version: str
    model_name: str
    kinds: tuple[tuple[str, str], ...]
    """(interface, model identifier): ("co-simulation", "SMC"), ("model exchange", ...)."""
    generation_tool: str
    description: str
    guid: str
    default_experiment: tuple[tuple[str, str], ...]
    """(attribute, value) of DefaultExperiment: startTime, stopTime, stepSize, tolerance."""
    variables: tuple[Variable, ...]

    def groups(self) -> list[tuple[str, list[Variable]]]:
        """(group name, its variables) for each non-empty group of :data:`GROUPS`."""
        known = {c for _, causalities in GROUPS[:-1] for c in causalities}
        result = []
        for name, causalities in GROUPS:
            last = name == GROUPS[-1][0]
            chosen = [
                v for v in self.variables if v.causality in causalities or (last and v.causality not in known)
            ]
            if chosen:
                result.append((name, chosen))
        return result


def read_fmu_summary(path: str | Path) -> FmuSummary:
    """The summary of the FMU file at ``path`` (FMUFileError, one line, if it is no readable FMU)."""
    path = Path(path)
    if not path.is_file():
        raise FMUFileError(f"{path}: no such FMU file")
    if not zipfile.is_zipfile(path):
        raise FMUFileError(f"{path}: not an FMU (not a zip archive); expected an FMU file")
    try:
        with zipfile.ZipFile(path) as archive:
            info = archive.getinfo("modelDescription.xml")
            MAX_XML_BYTES.check(info.file_size, f"{path}: modelDescription.xml refused before reading it")
            xml = archive.read(info)
    except KeyError:
        raise FMUFileError(
            f"{path}: not an FMU (no modelDescription.xml at the top of the archive)"
        ) from None
    except LimitError as exc:
        raise FMUFileError(str(exc)) from None
    except (zipfile.BadZipFile, OSError) as exc:
        raise FMUFileError(f"{path}: not a readable FMU: {exc}") from None
    return summary_from_xml(xml, path)


def summary_from_xml(xml: bytes, path: Path) -> FmuSummary:
    """The summary of a modelDescription.xml (FMUFileError if it is not one)."""
    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as exc:
        raise FMUFileError(f"{path}: modelDescription.xml is not well-formed XML: {exc}") from None
    if root.tag != "fmiModelDescription":
        raise FMUFileError(
            f"{path}: modelDescription.xml has root <{root.tag}>; expected <fmiModelDescription>"
        )
    kinds = tuple(
        (label, node.get("modelIdentifier", ""))
        for tag, label in (("CoSimulation", "co-simulation"), ("ModelExchange", "model exchange"))
        for node in root.iterfind(tag)
    )
    experiment = root.find("DefaultExperiment")
    return FmuSummary(
        path=path,
        fmi_version=root.get("fmiVersion", "?"),
        model_name=root.get("modelName", ""),
        kinds=kinds,
        generation_tool=root.get("generationTool", ""),
        description=root.get("description", ""),
        guid=root.get("guid", root.get("instantiationToken", "")),
        default_experiment=tuple(experiment.attrib.items()) if experiment is not None else (),
        variables=tuple(_variables(root)),
    )


def _declared_units(root: Element) -> dict[str, str]:
    """{type name: its unit} of TypeDefinitions (FMI 2.0 SimpleType/Real, FMI 3.0 Float64Type, ...)."""
    units = {}
    for node in root.iterfind("TypeDefinitions/*"):
        typed = next(iter(node), None) if node.tag == "SimpleType" else node
        if typed is not None and typed.get("unit"):
            units[node.get("name", "")] = typed.get("unit", "")
    return units


def _variables(root: Element) -> list[Variable]:
    """Every variable of ModelVariables, in file order."""
    units = _declared_units(root)
    result = []
    for node in root.iterfind("ModelVariables/*"):
        if node.tag == "ScalarVariable":  # FMI 1.0/2.0: the type is a child element
            typed = next((child for child in node if child.tag in _TYPES_2), None)
            kind = typed.tag if typed is not None else "?"
        else:  # FMI 3.0: the element is the type (Float64, Int32, ...)
            typed, kind = node, node.tag
        attrs = typed.attrib if typed is not None else {}
        unit = attrs.get("unit") or units.get(attrs.get("declaredType", ""), "")
        result.append(
            Variable(
                name=node.get("name", "?"),
                causality=node.get("causality", "local"),
                variability=node.get("variability", ""),
                type=kind,
                unit=unit,
                start=attrs.get("start", ""),
                description=" ".join(node.get("description", "").split()),
            )
        )
    return result


def _experiment_text(summary: FmuSummary) -> str:
    """``0 to 20 s, step 0.001 s`` from DefaultExperiment ("none" if the FMU has none)."""
    e = dict(summary.default_experiment)
    if not e:
        return "none"
    text = f"{e.get('startTime', '0')} to {e.get('stopTime', '?')} s"
    if "stepSize" in e:
        text += f", step {e['stepSize']} s"
    return text + (f", tolerance {e['tolerance']}" if "tolerance" in e else "")


COLUMNS = ("variable", "causality", "type", "unit", "start", "description")


def format_info(summary: FmuSummary) -> str:
    """The summary as text: a header, then one table of the variables, a heading per group."""
    kinds = ", ".join(f"{label} ({identifier})" for label, identifier in summary.kinds) or "no interface"
    lines = [
        f"{summary.path}: {summary.model_name or '?'}, FMI {summary.fmi_version} {kinds}",
        *([f"  {summary.description}"] if summary.description else []),
        f"  generated by: {summary.generation_tool or '?'}; default experiment: {_experiment_text(summary)}",
    ]
    groups = summary.groups()
    counts = ", ".join(f"{len(variables)} {name}" for name, variables in groups)
    lines.append(f"  {len(summary.variables)} variables: {counts or 'none'}")
    rows = [[v.name, v.causality, v.type, v.unit, v.start, v.description] for v in summary.variables]
    widths = [max([len(c), *(len(r[i]) for r in rows)]) for i, c in enumerate(COLUMNS[:-1])]

    def line(cells: list[str]) -> str:
        return "  ".join(c.ljust(w) for c, w in zip(cells[:-1], widths, strict=True)) + "  " + cells[-1]

    for name, variables in groups:
        lines += ["", f"{name.capitalize()}:", line(list(COLUMNS))]
        lines += [line([v.name, v.causality, v.type, v.unit, v.start, v.description]) for v in variables]
    return "\n".join(line.rstrip() for line in lines)

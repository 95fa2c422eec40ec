"""The FMI 3.0 model descriptions: the FMI 2.0 interface as arrays, valid for fmpy and the project's rules."""

from __future__ import annotations

import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cli.validate import problems_of
from ppc_cosim.cosim.build import RECIPES

NAMES = [r.name for r in RECIPES]
_ELEMENT = re.compile(r"^(.+)\[(\d+)\]$")
_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "String": "String"}


def description(fmu: Path) -> ElementTree.Element:
    """The parsed modelDescription.xml of an FMU file."""
    with zipfile.ZipFile(fmu) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def fmi2_variables(root: ElementTree.Element) -> dict[str, tuple[str, dict[str, str], ElementTree.Element]]:
    """{name: (type tag, ScalarVariable attributes, type element)} of an FMI 2.0 description."""
    return {
        v.get("name", ""): (v[0].tag, dict(v.attrib), v[0])
        for v in root.iterfind("ModelVariables/ScalarVariable")
    }


def fmi3_start(node: ElementTree.Element) -> list[str] | None:
    """An FMI 3.0 variable's start values (a String's Start element), as texts."""
    if node.tag == "String":
        start = node.find("Start")
        return None if start is None else [start.get("value", "")]
    text = node.get("start")
    return None if text is None else text.split()


@pytest.mark.parametrize("name", NAMES)
def test_every_fmi2_variable_has_its_fmi3_counterpart(name, built_fmus, fmi3_fmus) -> None:
    """Each FMI 2.0 variable ``v[i]`` (or scalar ``v``) is element i of the FMI 3.0 array ``v`` (or ``v``)
    with the same type, unit, causality, variability and start; FMI 3.0 adds only ``time``."""
    fmi2 = fmi2_variables(description(built_fmus[name]))
    fmi3 = {v.get("name"): v for v in description(fmi3_fmus[name]).find("ModelVariables")}
    matched = set()
    for variable, (tag, attributes, typed) in fmi2.items():
        element = _ELEMENT.match(variable)
        base, index = (element[1], int(element[2]) - 1) if element else (variable, 0)
        node = fmi3[base]
        matched.add(base)
        assert node.tag == _FMI3_TYPE[tag], variable
        size = [int(d.get("start", "0")) for d in node.iterfind("Dimension")]
        assert size == ([sum(1 for v in fmi2 if v.startswith(base + "["))] if element else []), variable
        assert node.get("unit") == typed.get("unit"), variable
        for key in ("causality", "variability"):
            assert node.get(key) == attributes.get(key), (variable, key)
        assert attributes.get("description", "").startswith(node.get("description", "?")), variable
        start = fmi3_start(node)
        if typed.get("start") is None:
            assert start is None, variable
        elif tag == "String":
            assert start == [typed.get("start")], variable
        else:  # pythonfmu 0.7 writes 16 significant digits, not always the double's exact text
            assert float(start[index]) == pytest.approx(float(typed.get("start")), rel=1e-15), variable
    assert set(fmi3) - matched == {"time"}


@pytest.mark.parametrize("name", NAMES)
def test_fmi3_start_values_read_back_exactly(name, fmi3_fmus, open_fmu_instance) -> None:
    """Every Float64 start value in the FMI 3.0 XML is exactly the FMU's own value (fmi3GetFloat64 after
    instantiation): pythonfmu3's 16-digit texts are replaced by round-trip ones."""
    from .conftest import Fmi3Instance

    instance = open_fmu_instance(fmi3_fmus[name], "start", opener=Fmi3Instance, initialise=False)
    floats = [n for n in description(fmi3_fmus[name]).find("ModelVariables") if n.tag == "Float64"]
    with_start = [n for n in floats if n.get("start") is not None]
    assert with_start
    for node in with_start:
        assert [float(v) for v in fmi3_start(node)] == instance.get(node.get("name")).tolist(), node.get(
            "name"
        )


@pytest.mark.parametrize("name", NAMES)
def test_fmi3_fmu_validates_clean(name, fmi3_fmus) -> None:
    """fmpy's validation (schema and rules of FMI 3.0) and the project's rules find no problem."""
    from fmpy import read_model_description

    read_model_description(str(fmi3_fmus[name]), validate=True)  # raises on any problem
    assert problems_of(fmi3_fmus[name]) == []


def test_validate_command_on_the_fmi3_fmus(fmi3_fmus, capsys) -> None:
    """``ppc-cosim validate`` prints ok for each of the six FMI 3.0 FMUs and exits 0."""
    assert main(["validate", *map(str, fmi3_fmus.values())]) == 0
    assert capsys.readouterr().out.count(": ok") == len(NAMES)


def test_project_rules_catch_a_broken_fmi3_description(fmi3_fmus, tmp_path) -> None:
    """A description without a unit, an output's dependencies, a description and the time variable is
    refused, one message per problem."""
    broken = tmp_path / "Manipulator.fmu"
    with zipfile.ZipFile(fmi3_fmus["Manipulator"]) as zin, zipfile.ZipFile(broken, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                root = ElementTree.fromstring(data)
                variables = {v.get("name"): v for v in root.find("ModelVariables")}
                del variables["q"].attrib["unit"]
                del variables["dq"].attrib["description"]
                root.find("ModelVariables").remove(variables["time"])
                del root.find("ModelStructure/Output").attrib["dependencies"]
                data = ElementTree.tostring(root, encoding="utf-8", xml_declaration=True)
            zout.writestr(info, data)
    problems = problems_of(broken)
    project = [p for p in problems if not p.startswith("fmpy:")]
    assert "Float64 variable q has no unit" in project
    assert "variable dq has no description" in project
    assert "expected exactly one independent variable, found 0" in project
    assert any(p.startswith("output ") and "dependencies" in p for p in project)
    assert any(p.startswith("fmpy:") for p in problems)  # fmpy too wants exactly one independent variable


def test_six_joint_robot_gives_six_element_arrays(tmp_path, robot6, open_fmu_instance) -> None:
    """Built for the 6-DoF arm, the plant's and PPC_STSMC's per-joint arrays have 6 elements (ee keeps
    3), the FMUs validate clean, and the plant steps."""
    from ppc_cosim.cosim.build_fmi3 import build_fmi3_fmus
    from ppc_cosim.models.robots import ARM_6DOF_URDF

    from .conftest import Fmi3Instance

    paths = build_fmi3_fmus(tmp_path, ARM_6DOF_URDF, names=["Manipulator", "PPC_STSMC"])
    for path in paths:
        assert problems_of(path) == []
        for node in description(path).find("ModelVariables"):
            for dimension in node.iterfind("Dimension"):
                expected = 3 if node.get("name") == "ee" else robot6.n
                assert dimension.get("start") == str(expected), node.get("name")
    plant = open_fmu_instance(paths[0], "plant6", opener=Fmi3Instance)
    plant.slave.doStep(0.0, 1e-3)
    assert plant.get("q").shape == (robot6.n,) and plant.messages() == []

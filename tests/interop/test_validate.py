"""``ppc-cosim validate``: the built FMUs pass it, a broken model description does not."""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cli.validate import problems_of
from ppc_cosim.cosim.build import RECIPES


@pytest.mark.parametrize("name", [r.name for r in RECIPES])
def test_built_fmu_has_no_problem(built_fmus, name):
    """fmpy's validate_fmu and the project's checks find no problem in the built FMU."""
    assert problems_of(built_fmus[name]) == []


def rewrite_description(source: Path, target: Path, edit) -> None:
    """Copy an FMU, passing its modelDescription.xml root through ``edit``."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                root = ElementTree.fromstring(data)
                edit(root)
                data = ElementTree.tostring(root, encoding="utf-8", xml_declaration=True)
            zout.writestr(info, data)


def break_description(root) -> None:
    """Drop a description, a unit, declare an unknown unit and delete InitialUnknowns."""
    variables = {v.get("name"): v for v in root.iter("ScalarVariable")}
    del variables["tau[1]"].attrib["description"]
    del variables["q[2]"].find("Real").attrib["unit"]
    variables["dq[3]"].find("Real").set("unit", "furlong/fortnight")
    structure = root.find("ModelStructure")
    structure.remove(structure.find("InitialUnknowns"))


def test_validate_reports_a_broken_description(built_fmus, tmp_path, capsys):
    """A copy of the Manipulator with a missing description, unit and InitialUnknowns fails, naming each."""
    intact = tmp_path / "Intact.fmu"
    broken = tmp_path / "Broken.fmu"
    rewrite_description(built_fmus["Manipulator"], intact, lambda root: None)
    rewrite_description(built_fmus["Manipulator"], broken, break_description)

    assert main(["validate", str(intact)]) == 0
    assert f"{intact}: ok" in capsys.readouterr().out

    assert main(["validate", str(intact), str(broken)]) == 1
    out = capsys.readouterr().out
    assert f"{intact}: ok" in out
    assert "variable tau[1] has no description" in out
    assert "Real variable q[2] has no unit" in out
    assert "unit 'furlong/fortnight' of dq[3] is not declared in UnitDefinitions" in out
    assert "ModelStructure has no InitialUnknowns although the model has outputs" in out
    assert "fmpy: " in out  # fmpy's own validation complains too (InitialUnknowns, unit)
    assert "1 of 2 FMU(s) have problems" in out


def test_validate_rejects_a_file_that_is_no_fmu(tmp_path, capsys):
    """A file that is not a zip archive is reported, not a traceback."""
    junk = tmp_path / "junk.fmu"
    junk.write_text("not a zip")
    assert main(["validate", str(junk)]) == 1
    assert "not a readable FMU" in capsys.readouterr().out


def test_validate_reports_initial_on_an_input(built_fmus, tmp_path):
    """The built inputs carry no initial attribute (FMI 2.0 2.2.7), and validate reports one put back."""
    with zipfile.ZipFile(built_fmus["Manipulator"]) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    inputs = [v for v in root.iter("ScalarVariable") if v.get("causality") == "input"]
    assert inputs and all(v.get("initial") is None for v in inputs)
    broken = tmp_path / "Manipulator.fmu"

    def put_back(r) -> None:
        next(v for v in r.iter("ScalarVariable") if v.get("name") == "tau[1]").set("initial", "exact")

    rewrite_description(built_fmus["Manipulator"], broken, put_back)
    assert problems_of(broken) == [
        "variable tau[1] has causality input and initial='exact'; FMI 2.0 allows no initial attribute there"
    ]

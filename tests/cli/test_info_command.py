"""``ppc-cosim info FMU``: every variable, parameters first, for the package's FMUs and any other tool's."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from ppc_cosim.cli import main

FOREIGN_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Drive.Motor" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  generationTool="OtherTool 9.1" description="A DC motor from another tool">
  <CoSimulation modelIdentifier="Drive_Motor" canHandleVariableCommunicationStepSize="true"/>
  <ModelExchange modelIdentifier="Drive_Motor"/>
  <UnitDefinitions><Unit name="A"><BaseUnit A="1"/></Unit><Unit name="Ohm"/></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Modelica.SIunits.Resistance"><Real quantity="Resistance" unit="Ohm"/></SimpleType>
    <SimpleType name="Mode">
      <Enumeration><Item name="off" value="1"/><Item name="on" value="2"/></Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2.5" tolerance="1e-06"/>
  <ModelVariables>
    <ScalarVariable name="der(motor.phi)" valueReference="1"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="current" valueReference="2" causality="output" description="Armature current">
      <Real unit="A"/></ScalarVariable>
    <ScalarVariable name="motor.phi" valueReference="3" causality="local"><Real/></ScalarVariable>
    <ScalarVariable name="voltage" valueReference="4" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="motor.R" valueReference="5" causality="parameter" variability="fixed"
      description="Armature   resistance"><Real declaredType="Modelica.SIunits.Resistance" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="6" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>
"""
"""A model description in another tool's style: Modelica names, units by declaredType, an enumeration,
two interfaces, a tolerance, variables in no particular causality order, no binary for this platform."""


def _zip(path: Path, files: dict[str, bytes | str]) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    return path


def _rows(text: str) -> dict[str, list[str]]:
    """{variable: its table cells split on runs of 2+ spaces} of the printed tables."""
    import re

    rows = {}
    for line in text.splitlines():
        cells = re.split(r"\s{2,}", line.strip())
        if len(cells) >= 3 and cells[1] in ("parameter", "input", "output", "local", "independent"):
            rows[cells[0]] = cells
    return rows


def test_info_lists_every_variable_of_a_built_fmu_parameters_first(built_fmus, capsys):
    """Every variable fmpy reads from PPC_STSMC.fmu is printed once, with its causality, unit and start,
    the parameters before the inputs before the outputs."""
    from fmpy import read_model_description

    path = built_fmus["PPC_STSMC"]
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    rows = _rows(out)
    md = read_model_description(str(path), validate=False)
    assert sorted(rows) == sorted(v.name for v in md.modelVariables)
    for v in md.modelVariables:
        assert rows[v.name][1] == v.causality
        if v.unit:
            assert v.unit in rows[v.name]
    assert rows["phi_max"][2:5] == ["Real", "1", "20"]
    order = [rows[name][1] for name in rows]  # dicts keep the printed order
    assert order == sorted(order, key=["parameter", "input", "output"].index)
    assert "default experiment: 0.0 to 20.0 s, step 0.001 s" in out


def test_info_reads_another_tools_fmu(tmp_path, capsys):
    """A foreign FMU (no binary for this platform) is listed: units from its declared types, its
    enumeration, its locals last, its default experiment with the tolerance, its description's spaces
    folded."""
    path = _zip(tmp_path / "Motor.fmu", {"modelDescription.xml": FOREIGN_XML})
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    rows = _rows(out)
    assert list(rows) == ["motor.R", "mode", "voltage", "current", "der(motor.phi)", "motor.phi"]
    assert rows["motor.R"] == ["motor.R", "parameter", "Real", "Ohm", "0.5", "Armature resistance"]
    assert rows["mode"][:3] == ["mode", "parameter", "Enumeration"] and rows["mode"][-1] == "2"
    assert rows["current"][3] == "A"
    assert "FMI 2.0 co-simulation (Drive_Motor), model exchange (Drive_Motor)" in out
    assert "0 to 2.5 s, tolerance 1e-06" in out and "OtherTool 9.1" in out


def test_info_reads_a_pythonfmu_test_fixture(test_fmus, capsys):
    """TinyIntegrator.fmu (pythonfmu's own output: no units, no DefaultExperiment) lists its String and
    Boolean parameters and says it has no default experiment."""
    assert main(["info", str(test_fmus / "TinyIntegrator.fmu")]) == 0
    out = capsys.readouterr().out
    rows = _rows(out)
    assert rows["label"][:3] == ["label", "parameter", "String"]
    assert rows["flag"][:3] == ["flag", "parameter", "Boolean"]
    assert rows["u"][1] == "input" and rows["x"][1] == "output"
    assert "default experiment: none" in out


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        (None, "not an FMU (not a zip archive)"),
        ({"other.txt": "x"}, "no modelDescription.xml"),
        ({"modelDescription.xml": "<fmiModelDescription"}, "not well-formed XML"),
        ({"modelDescription.xml": "<html/>"}, "expected <fmiModelDescription>"),
    ],
)
def test_info_of_a_broken_file_is_one_line(tmp_path, capsys, files, expected):
    """Random bytes, a zip without a model description, broken XML, another XML: exit 1, one line."""
    path = tmp_path / "broken.fmu"
    if files is None:
        path.write_bytes(bytes(range(256)) * 8)
    else:
        _zip(path, files)
    assert main(["info", str(path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and str(path) in err[0], err

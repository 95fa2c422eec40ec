"""Every FMU's parameters are its parameters dataclass's fields: names, types, units, texts, defaults."""

from __future__ import annotations

import typing
from dataclasses import MISSING, fields

import numpy as np
import pytest
from fmpy import read_model_description

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.cosim.fmu_loader import open_fmu
from ppc_cosim.models.laws import LAWS
from ppc_cosim.models.plant import PAPER_DISTURBANCE_AMPLITUDE, PlantParameters
from ppc_cosim.models.reference import CartesianPath
from ppc_cosim.models.robots import ARM_6DOF_URDF

PARAMETERS: dict[str, type] = {
    "Manipulator": PlantParameters,
    "Reference": CartesianPath,
    **{name: law.parameters_class for name, law in LAWS.items()},
}
"""The parameters dataclass of each FMU."""

OWN_PARAMETERS = {"Manipulator": ("q0", "dq0")}
"""Per-joint parameters an FMU declares beyond its dataclass (before the dataclass's fields)."""

DEPENDS_ON_JOINTS = {(PlantParameters, "disturbance_amplitude"): {3: PAPER_DISTURBANCE_AMPLITUDE}}
"""Defaults of None that the dataclass's docstring resolves per joint count (0 for other counts)."""


def fmi_type(annotation: object) -> str:
    """The FMI type of a field's annotation: int -> Integer, a Literal of strings -> String, else Real."""
    if annotation is int:
        return "Integer"
    if typing.get_origin(annotation) is typing.Literal:
        assert all(isinstance(choice, str) for choice in typing.get_args(annotation))
        return "String"
    return "Real"


def expected_parameters(parameters: type, n: int) -> dict[str, tuple[str, str | None, str, object]]:
    """{variable: (type, unit, description, start)} from the dataclass alone, for an n-joint FMU."""
    hints = typing.get_type_hints(parameters, include_extras=False)
    expected: dict[str, tuple[str, str | None, str, object]] = {}
    for item in fields(parameters):
        kind, unit, doc = fmi_type(hints[item.name]), item.metadata["unit"], item.metadata["doc"]
        assert item.default is not MISSING, item.name
        if not item.metadata["per_joint"]:
            expected[item.name] = (kind, unit if kind == "Real" else None, doc, item.default)
            continue
        default = item.default
        if default is None:
            default = DEPENDS_ON_JOINTS[parameters, item.name].get(n, 0.0)
        starts = np.broadcast_to(np.asarray(default, dtype=float), (n,))
        for i, start in enumerate(starts.tolist(), start=1):
            expected[f"{item.name}[{i}]"] = ("Real", unit, f"{doc} [{i}]", start)
    return expected


def declared_parameters(path) -> dict[str, tuple[str, str | None, str, object]]:
    """{variable: (type, unit, description, start)} of the FMU's fixed parameters, as fmpy reads them."""
    convert = {"Real": float, "Integer": int, "String": str}
    variables = [v for v in read_model_description(str(path)).modelVariables if v.causality == "parameter"]
    assert {v.variability for v in variables} == {"fixed"}
    return {v.name: (v.type, v.unit, v.description, convert[v.type](v.start)) for v in variables}


@pytest.mark.parametrize("name", list(PARAMETERS))
def test_fmu_parameters_are_the_dataclass_fields(built_fmus, name):
    """Each dataclass field is a fixed parameter with its type, unit, text and default, in field order."""
    declared = declared_parameters(built_fmus[name])
    expected = expected_parameters(PARAMETERS[name], 3)
    own = [variable for variable in declared if variable.split("[")[0] in OWN_PARAMETERS.get(name, ())]
    assert list(declared) == [*own, *expected, "robot_description"]
    assert {variable: declared[variable] for variable in expected} == expected
    assert declared["robot_description"] == (
        "String",
        None,
        "URDF file, relative to the resources folder",
        "robot.urdf",
    )


def test_manipulator_on_a_six_joint_arm_takes_the_defaults_of_six_joints(tmp_path):
    """Built for the 6-joint arm, the Manipulator broadcasts its scalar defaults and has no disturbance."""
    (path,) = build_fmus(tmp_path, robot_urdf=ARM_6DOF_URDF, names=["Manipulator"])
    declared = declared_parameters(path)
    expected = expected_parameters(PlantParameters, 6)
    assert {variable: declared[variable] for variable in expected} == expected
    assert [declared[f"disturbance_amplitude[{i}]"][3] for i in range(1, 7)] == [0.0] * 6
    assert list(declared)[-1] == "robot_description"


@pytest.mark.parametrize("name", list(PARAMETERS))
def test_fmu_refuses_a_robot_of_another_joint_count(built_fmus, name):
    """Every FMU refuses, at initialisation, a robot_description with another joint count than its own."""
    loaded = open_fmu(built_fmus[name], "joints", echo_level=9)
    try:
        vr = {v.name: v.vr for v in loaded.info.variables}
        loaded.fmu.setupExperiment(startTime=0.0)
        loaded.fmu.enterInitializationMode()
        loaded.fmu.setString([vr["robot_description"]], [str(ARM_6DOF_URDF)])
        loaded.fmu.exitInitializationMode()
        messages = [record.message for record in loaded.log]
        assert messages == [
            f"joints: robot_description = {str(ARM_6DOF_URDF)!r} is invalid:"
            " expected a URDF with 3 joints (this FMU's size)"
        ]
    finally:
        loaded.close()

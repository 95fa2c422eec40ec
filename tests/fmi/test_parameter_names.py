"""A model slave refuses a parameters field whose name the slave already uses (ppc_cosim.fmi.model_slave)."""

from __future__ import annotations

import shutil
from dataclasses import dataclass

import numpy as np
import pytest

from ppc_cosim.errors import PpcCosimError
from ppc_cosim.fmi.model_slave import ModelSlave
from ppc_cosim.fmi.slave import ROBOT_RESOURCE
from ppc_cosim.models.params import parameter
from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import PAPER_URDF


@dataclass(frozen=True)
class _Shadowing:
    gain: float = parameter(1.0, "1", "A gain")
    phase: float = parameter(0.0, "rad", "A name the slave's life cycle uses for its state")


@dataclass(frozen=True)
class _Distinct:
    gain: float = parameter(1.0, "1", "A gain")
    phase_angle: float = parameter(0.0, "rad", "A name of its own")


def _slave_class(parameters: type) -> type[ModelSlave]:
    class Probe(ModelSlave):
        parameters_class = parameters

        def declare_variables(self, robot: RobotModel) -> None:
            self.y = np.zeros(robot.n)
            self.vector("y", "output", "1", "An output")

    return Probe


def test_a_field_named_like_a_slave_attribute_is_refused_naming_it(tmp_path):
    """A field called ``phase`` (the slave's life-cycle state) fails in one line naming class and field."""
    shutil.copy(PAPER_URDF, tmp_path / ROBOT_RESOURCE)
    expected = r"_Shadowing\.phase: the name is already used by the slave Probe"
    with pytest.raises(PpcCosimError, match=expected):
        _slave_class(_Shadowing)(instance_name="probe", resources=str(tmp_path))


def test_fields_with_names_of_their_own_become_parameters(tmp_path):
    """The same slave with distinct names registers both fields as parameters at their defaults."""
    shutil.copy(PAPER_URDF, tmp_path / ROBOT_RESOURCE)
    slave = _slave_class(_Distinct)(instance_name="probe", resources=str(tmp_path))
    names = {var.name for var in slave.vars.values()}
    assert {"gain", "phase_angle", "y[1]", "robot_description"} <= names
    assert slave.phase_angle == 0.0

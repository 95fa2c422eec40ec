"""The binding of a script's class to the FMI 3.0 base: what it keeps, and what it refuses in one line."""

from __future__ import annotations

import pytest

from ppc_cosim.cosim import build, build_fmi3
from ppc_cosim.cosim.build import FmuRecipe
from ppc_cosim.errors import PpcCosimError
from ppc_cosim.models.robots import PAPER_URDF

BAD_SCRIPT = '''\
from ppc_cosim.fmi.model_slave import ModelSlave
from ppc_cosim.models.plant import PlantParameters


class Manipulator(ModelSlave):
    """Calls super() without arguments in its own method."""

    parameters_class = PlantParameters

    def declare_variables(self, robot):
        super().declare_variables(robot)
'''


def test_binding_keeps_the_scripts_namespace_on_the_fmi3_base() -> None:
    """The FMI 3.0 class of PPC_STSMC has the script class's name, law and description, and derives from
    the FMI 3.0 controller base, not from pythonfmu's Fmi2Slave."""
    from pythonfmu import Fmi2Slave
    from pythonfmu3 import Fmi3Slave

    from controller_fmu.ppc_stsmc_slave import PPC_STSMC
    from ppc_cosim.fmi3.bases import Fmi3ControllerSlave, fmi3_edition

    bound = fmi3_edition(PPC_STSMC)
    assert bound.__name__ == "PPC_STSMC" and bound.__bases__ == (Fmi3ControllerSlave,)
    assert bound.law_class is PPC_STSMC.law_class and bound.description == PPC_STSMC.description
    assert bound.parameters_class is PPC_STSMC.parameters_class
    assert issubclass(bound, Fmi3Slave) and not issubclass(bound, Fmi2Slave)


def test_binding_refuses_other_bases() -> None:
    """A class that does not derive from ModelSlave or ControllerSlave by single inheritance is refused in
    one line."""
    from ppc_cosim.fmi.slave import VectorSlave
    from ppc_cosim.fmi3.bases import fmi3_edition

    class Other(VectorSlave):
        pass

    with pytest.raises(PpcCosimError, match="expected single inheritance from ControllerSlave or ModelSlave"):
        fmi3_edition(Other)


def test_build_refuses_a_script_that_calls_super(tmp_path, monkeypatch) -> None:
    """A script whose class calls super() without arguments (bound to its FMI 2.0 class) makes
    ``build --fmi 3`` fail with one PpcCosimError naming the method."""
    script = tmp_path / "bad_manipulator_slave.py"
    script.write_text(BAD_SCRIPT)
    monkeypatch.setattr(build_fmi3, "script_path", lambda recipe: script)
    monkeypatch.setattr(build, "RECIPES", (FmuRecipe("Manipulator", "x", script.name),))
    with pytest.raises(
        PpcCosimError, match=r"Manipulator.declare_variables uses super\(\) without arguments"
    ):
        build_fmi3.build_fmi3_fmus(tmp_path / "out", PAPER_URDF)

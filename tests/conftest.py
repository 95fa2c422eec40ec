"""Fixtures shared by the whole test suite."""

from __future__ import annotations

from pathlib import Path

import pytest

from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import ARM_6DOF_URDF, PAPER_URDF


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    """The paper's nominal 3-DoF robot (Table 1)."""
    return RobotModel.from_urdf(PAPER_URDF)


@pytest.fixture(scope="session")
def robot6() -> RobotModel:
    """A generic 6-DoF arm, to show nothing is tied to three joints."""
    return RobotModel.from_urdf(ARM_6DOF_URDF)


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory) -> dict[str, Path]:
    """Every FMU of the package, built once per test session into a temporary folder."""
    from ppc_cosim.cosim.build import RECIPES, build_fmus, script_path

    names = [r.name for r in RECIPES if script_path(r).is_file()]
    paths = build_fmus(tmp_path_factory.mktemp("fmus"), names=names)
    return {path.stem: path for path in paths}


@pytest.fixture(autouse=True)
def _pin_fmpy_logger():
    """After each test, point fmpy's process-wide logger proxy back at a logger that never dies.

    fmpy's default FMU2Slave.instantiate() and simulate_fmu register a logger
    owned by their FMU object; once that object is gone, the next FMU message
    would call freed memory (ppc_cosim.cosim.fmu_loader.pin_logger).
    """
    yield
    from ppc_cosim.cosim.fmu_loader import pin_logger

    pin_logger()

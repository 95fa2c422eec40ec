"""Fixtures shared by the whole test suite."""

from __future__ import annotations

from pathlib import Path

import pytest

from ppc_cosim.robot import RobotModel
from ppc_cosim.robots import ARM_6DOF_URDF, PAPER_URDF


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
    from ppc_cosim.build import RECIPES, build_fmus, script_path

    names = [r.name for r in RECIPES if script_path(r).is_file()]
    paths = build_fmus(tmp_path_factory.mktemp("fmus"), names=names)
    return {path.stem: path for path in paths}


@pytest.fixture(autouse=True)
def _pin_fmpy_logger():
    """After each test, point fmpy's process-wide logger proxy back at a logger that never dies.

    fmpy's default FMU2Slave.instantiate() and simulate_fmu register a logger
    owned by their FMU object; once that object is gone, the next FMU message
    would call freed memory (ppc_cosim.fmu_loader.pin_logger).
    """
    yield
    from ppc_cosim.fmu_loader import pin_logger

    pin_logger()


_EXIT_STATUS: list[int] = []


def pytest_sessionfinish(session, exitstatus):
    """Remember the session's exit status for pytest_unconfigure."""
    _EXIT_STATUS.append(int(exitstatus))


def pytest_unconfigure(config):
    """End the test process without interpreter finalisation (known issue, docs/known-issues.md).

    After a full session (hundreds of pythonfmu instances of a dozen FMU kinds,
    libcosim and FMPy's container in one process) CPython's final garbage
    collection of module dictionaries hits a heap corruption ("corrupted
    double-linked list", SIGABRT) that every test before it did not see. The
    results and the summary are complete at this point; the exit status is
    pytest's. Set PPC_COSIM_TEST_FINALIZE=1 to finalise normally and reproduce.
    """
    import os
    import sys

    if _EXIT_STATUS and os.environ.get("PPC_COSIM_TEST_FINALIZE") != "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS[-1])

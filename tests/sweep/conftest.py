"""Fixtures of the sweep tests: a 2-worker LocalCluster, the package's FMUs, test FMUs, scenario text."""

from __future__ import annotations

import contextlib
import io
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SCENARIO_FMUS = HERE.parent / "scenario" / "fmus"


@pytest.fixture(scope="session")
def client():
    """A dask.distributed Client of a LocalCluster: 2 worker processes, 1 thread each, no dashboard."""
    from ppc_cosim.cosim.sweep import dask_client

    with dask_client(workers=2) as dask:
        yield dask


@pytest.fixture(scope="session")
def paper_fmus(built_fmus) -> Path:
    """The folder of the package's FMUs, built once per session (tests/conftest.py)."""
    needed = {"Manipulator", "Reference", "PPC_STSMC", "SMC", "TSMC", "FTSMC"}
    missing = needed - set(built_fmus)
    if missing:
        pytest.fail(f"FMUs not built: {sorted(missing)}")
    return built_fmus["Manipulator"].parent


def _build(scripts: list[Path], out: Path) -> Path:
    from pythonfmu.builder import FmuBuilder

    for script in scripts:
        with contextlib.redirect_stdout(io.StringIO()):
            FmuBuilder.build_FMU(script, dest=out)
        sys.modules.pop(script.stem, None)
    return out


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory) -> Path:
    """TinyIntegrator.fmu, TinyGain.fmu (tests/scenario/fmus) and CrashOnce.fmu (tests/sweep/fmus)."""
    scripts = [
        SCENARIO_FMUS / "tiny_integrator_slave.py",
        SCENARIO_FMUS / "tiny_gain_slave.py",
        HERE / "fmus" / "crash_once_slave.py",
    ]
    return _build(scripts, tmp_path_factory.mktemp("sweep_test_fmus"))


@pytest.fixture
def write_scenario(tmp_path) -> Callable[..., Path]:
    """write_scenario(text, name="scenario.toml") -> path of a scenario file in tmp_path."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write


def paper_loop(
    fmus: Path,
    controllers: tuple[str, ...] = ("PPC_STSMC", "SMC"),
    stop: float = 0.3,
    plant_start: str = 'integrator = "euler", substeps = 1',
) -> str:
    """Scenario text: the paper loop (Euler plant) with the given controllers, short, window 0.1-stop s."""
    files = ", ".join(f'"{fmus / f"{c}.fmu"}"' for c in controllers)
    return f"""
        name = "short"
        [experiment]
        stop = {stop}
        step = 0.001
        [master]
        order = ["controller", "plant", "reference"]
        [instances.plant]
        fmu = "{fmus / "Manipulator.fmu"}"
        start = {{ {plant_start} }}
        [instances.reference]
        fmu = "{fmus / "Reference.fmu"}"
        [instances.controller]
        fmu = [{files}]
        [[connections]]
        from = "plant.q"
        to = "controller.q"
        [[connections]]
        from = "plant.dq"
        to = "controller.dq"
        [[connections]]
        from = "reference.q_ref"
        to = "controller.q_ref"
        [[connections]]
        from = "reference.dq_ref"
        to = "controller.dq_ref"
        [[connections]]
        from = "reference.ddq_ref"
        to = "controller.ddq_ref"
        [[connections]]
        from = "controller.tau"
        to = "plant.tau"
        [metrics]
        window = [0.1, {stop}]
    """


def tiny_loop(fmus: Path, stop: float = 0.1) -> str:
    """Scenario text: TinyGain feeding TinyIntegrator (y = -k x)."""
    return f"""
        name = "tiny"
        [experiment]
        stop = {stop}
        step = 0.01
        [instances.gain]
        fmu = "{fmus / "TinyGain.fmu"}"
        start = {{ k = 2.0 }}
        [instances.integrator]
        fmu = "{fmus / "TinyIntegrator.fmu"}"
        start = {{ x0 = 1.0 }}
        [[connections]]
        from = "integrator.x"
        to = "gain.x"
        [[connections]]
        from = "gain.y"
        to = "integrator.u"
    """


@pytest.fixture(scope="session")
def paper_loop_text(paper_fmus) -> Callable[..., str]:
    """paper_loop_text(controllers=..., stop=..., plant_start=...): the short paper-loop scenario text."""
    return lambda **options: paper_loop(paper_fmus, **options)


@pytest.fixture(scope="session")
def tiny_loop_text(test_fmus) -> Callable[..., str]:
    """tiny_loop_text(stop=...): the TinyGain/TinyIntegrator loop scenario text."""
    return lambda **options: tiny_loop(test_fmus, **options)

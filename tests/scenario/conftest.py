"""Fixtures of the scenario/master tests: tiny test FMUs, the package's FMUs, scenario files."""

from __future__ import annotations

import contextlib
import io
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


@pytest.fixture(scope="session")
def tiny_dir(tmp_path_factory) -> Path:
    """TinyIntegrator.fmu and TinyGain.fmu (tests/scenario/fmus), built once per session."""
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("tiny_fmus")
    for script in ("tiny_integrator_slave.py", "tiny_gain_slave.py"):
        with contextlib.redirect_stdout(io.StringIO()):
            FmuBuilder.build_FMU(HERE / "fmus" / script, dest=out)
        sys.modules.pop(script[:-3], None)
    return out


@pytest.fixture(scope="session")
def fmu_dir(built_fmus) -> Path:
    """The folder of the package's FMUs built once per session (tests/conftest.py)."""
    needed = {"Manipulator", "Reference", "PPC_STSMC", "SMC", "TSMC", "FTSMC"}
    missing = needed - set(built_fmus)
    if missing:
        pytest.fail(f"FMUs not built: {sorted(missing)}")
    return next(iter(built_fmus.values())).parent


@pytest.fixture
def write_scenario(tmp_path) -> Callable[..., Path]:
    """write_scenario(text, name="scenario.toml") -> path of a scenario file in tmp_path."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write


def tiny_loop(tiny: Path, algorithm: str, stop: float = 1.0, step: float = 0.01, k: float = 2.0) -> str:
    """Scenario text: TinyGain feeding TinyIntegrator (y = -k x), gain first, recording u too."""
    return f"""
        name = "tiny"
        master = "{algorithm}"
        [experiment]
        stop = {stop}
        step = {step}
        [instances.gain]
        fmu = "{tiny / "TinyGain.fmu"}"
        start = {{ k = {k} }}
        [instances.integrator]
        fmu = "{tiny / "TinyIntegrator.fmu"}"
        start = {{ x0 = 1.0 }}
        [[connections]]
        from = "integrator.x"
        to = "gain.x"
        [[connections]]
        from = "gain.y"
        to = "integrator.u"
        [record]
        integrator = ["x", "u", "t_seen"]
        gain = ["y"]
    """


@pytest.fixture
def tiny_loop_text(tiny_dir) -> Callable[..., str]:
    """tiny_loop_text(algorithm, **options): the TinyGain/TinyIntegrator loop scenario."""
    return lambda algorithm, **options: tiny_loop(tiny_dir, algorithm, **options)


def paper_like(
    fmus: Path, controller: str = "PPC_STSMC", algorithm: str = "gauss-seidel", stop: float = 0.5
) -> str:
    """Scenario text: the paper loop with one controller (Euler plant), short, recording plant.tau too."""
    return f"""
        name = "short"
        [experiment]
        stop = {stop}
        step = 0.001
        [master]
        algorithm = "{algorithm}"
        order = ["controller", "plant", "reference"]
        [instances.plant]
        fmu = "{fmus / "Manipulator.fmu"}"
        start = {{ integrator = "euler", substeps = 1 }}
        [instances.reference]
        fmu = "{fmus / "Reference.fmu"}"
        [instances.controller]
        fmu = "{fmus / f"{controller}.fmu"}"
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
        [record]
        plant = ["q", "dq", "ee", "tau"]
    """


@pytest.fixture
def paper_like_text(fmu_dir) -> Callable[..., str]:
    """paper_like_text(controller=..., algorithm=..., stop=...): a short paper-loop scenario."""
    return lambda **options: paper_like(fmu_dir, **options)


@pytest.fixture(scope="session")
def paper_run(fmu_dir, tmp_path_factory):
    """``ppc-cosim paper --out DIR --fmus FMUS`` run once per session: (DIR, exit code, stdout)."""
    from ppc_cosim.cli import main

    out = tmp_path_factory.mktemp("paper") / "results"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["paper", "--out", str(out), "--fmus", str(fmu_dir)])
    return out, code, stdout.getvalue()

"""Fixtures of the scenario/master tests: the tiny test FMUs, short scenarios, one paper run."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def tiny_dir(test_fmus) -> Path:
    """The folder of TinyIntegrator.fmu and TinyGain.fmu (tests/scenario/fmus), built once per session."""
    return test_fmus


@pytest.fixture
def tiny_loop_text(tiny_dir, tiny_scenario_text) -> Callable[..., str]:
    """tiny_loop_text(algorithm, stop=1.0, step=0.01, k=2.0): TinyGain feeding TinyIntegrator (y = -k x),
    x0 = 1, gain first, recording integrator x, u, t_seen and gain y."""

    def text(algorithm: str, stop: float = 1.0, step: float = 0.01, k: float = 2.0) -> str:
        gain, integrator = {"k": k}, {"x0": 1.0}
        return tiny_scenario_text(
            tiny_dir, algorithm=algorithm, stop=stop, step=step, gain=gain, integrator=integrator, record=True
        )

    return text


@pytest.fixture
def paper_like_text(fmu_dir, paper_scenario_text) -> Callable[..., str]:
    """paper_like_text(controller="PPC_STSMC", algorithm="gauss-seidel", stop=0.5): scenarios/paper.toml
    with one controller (one run named "short"), recording plant q, dq, ee and tau."""

    def text(controller: str = "PPC_STSMC", algorithm: str = "gauss-seidel", stop: float = 0.5) -> str:
        record = {"plant": ["q", "dq", "ee", "tau"]}
        return paper_scenario_text(
            fmu_dir, controller, name="short", stop=stop, algorithm=algorithm, record=record
        )

    return text


@pytest.fixture(scope="session")
def paper_run(fmu_dir, tmp_path_factory):
    """``ppc-cosim paper --out DIR --fmus FMUS`` run once per session: (DIR, exit code, stdout)."""
    from ppc_cosim.cli import main

    out = tmp_path_factory.mktemp("paper") / "results"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["paper", "--out", str(out), "--fmus", str(fmu_dir)])
    return out, code, stdout.getvalue()

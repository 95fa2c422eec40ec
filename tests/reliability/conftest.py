"""Fixtures of the reliability tests (issue 12): ppc-cosim as a real process, a slow-stepping FMU,
short scenario files, and waiting for a process to reach a point."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SLOW_STEP_SCRIPT = HERE / "fmus" / "slow_step_slave.py"
SHARED_MODULE = HERE.parent / "scenario" / "fmus" / "slave_variables.py"


@pytest.fixture(scope="session")
def slow_fmu(tmp_path_factory) -> Path:
    """SlowStep.fmu (tests/reliability/fmus): x' = -x, every doStep sleeps ``delay`` s and appends its t
    to the file ``marker``."""
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("slow_fmu")
    sys.path.insert(0, str(SHARED_MODULE.parent))
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            FmuBuilder.build_FMU(SLOW_STEP_SCRIPT, dest=out, project_files=[SHARED_MODULE])
    finally:
        sys.path.remove(str(SHARED_MODULE.parent))
        sys.modules.pop(SHARED_MODULE.stem, None)
        sys.modules.pop(SLOW_STEP_SCRIPT.stem, None)
    return out / "SlowStep.fmu"


@pytest.fixture
def slow_scenario(slow_fmu, tmp_path) -> Callable[..., Path]:
    """slow_scenario(delay=0.05, stop=100.0, step=0.01) -> a scenario file running SlowStep (run "slow")
    whose steps append to tmp_path/marker.txt."""

    def write(delay: float = 0.05, stop: float = 100.0, step: float = 0.01) -> Path:
        path = tmp_path / "slow.toml"
        path.write_text(
            f'name = "slow"\n[experiment]\nstop = {stop!r}\nstep = {step!r}\n'
            f'[instances.slow]\nfmu = "{slow_fmu}"\n'
            f'start = {{ delay = {delay!r}, marker = "{tmp_path / "marker.txt"}" }}\n',
            encoding="utf-8",
        )
        return path

    return write


@pytest.fixture
def tiny_file(test_fmus, tiny_scenario_text, write_scenario) -> Callable[..., Path]:
    """tiny_file(stop=1.0, step=0.001, name="tiny", **integrator) -> a scenario file: TinyGain (k = 2)
    feeding TinyIntegrator (x0 = 1 and ``integrator`` start values), recording x, u, t_seen and y."""

    def write(stop: float = 1.0, step: float = 0.001, name: str = "tiny", **integrator: object) -> Path:
        text = tiny_scenario_text(
            test_fmus,
            name=name,
            stop=stop,
            step=step,
            gain={"k": 2.0},
            integrator={"x0": 1.0, **integrator},
            record=True,
        )
        return write_scenario(text, f"{name}.toml")

    return write


def _command(args: tuple[object, ...]) -> list[str]:
    return [sys.executable, "-m", "ppc_cosim.cli", *map(str, args)]


def _environment(env: Mapping[str, str] | None) -> dict[str, str]:
    return {**os.environ, **(env or {})}


@pytest.fixture
def ppc_cosim() -> Callable[..., subprocess.CompletedProcess]:
    """ppc_cosim(*args, env=None, timeout=300, **popen) -> the finished ``ppc-cosim ARGS`` process
    (text output captured; ``env`` is added to this process's environment)."""

    def run(*args: object, env: Mapping[str, str] | None = None, timeout: float = 300, **popen: object):
        return subprocess.run(
            _command(args), capture_output=True, text=True, env=_environment(env), timeout=timeout, **popen
        )

    return run


@pytest.fixture
def start_ppc_cosim() -> Callable[..., subprocess.Popen]:
    """start_ppc_cosim(*args, env=None, **popen) -> a running ``ppc-cosim ARGS`` process (pipes for
    stdout and stderr); killed after the test if it still runs."""
    started: list[subprocess.Popen] = []

    def start(*args: object, env: Mapping[str, str] | None = None, **popen: object) -> subprocess.Popen:
        process = subprocess.Popen(
            _command(args),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=_environment(env),
            **popen,
        )
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
            process.communicate(timeout=60)


@pytest.fixture(scope="session")
def wait_until() -> Callable[..., None]:
    """wait_until(condition, what, timeout=120): poll ``condition()`` every 50 ms; fail the test with
    ``what`` if it is not true within ``timeout`` s."""

    def wait(condition: Callable[[], bool], what: str, timeout: float = 120.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with contextlib.suppress(OSError):
                if condition():
                    return
            time.sleep(0.05)
        pytest.fail(f"timed out after {timeout:g} s waiting until {what}")

    return wait


def marker_lines(path: Path) -> int:
    """The lines SlowStep appended to its marker file (one per doStep), 0 before the first."""
    try:
        return len(path.read_text(encoding="utf-8").splitlines())
    except FileNotFoundError:
        return 0


@pytest.fixture(scope="session")
def steps_taken() -> Callable[[Path], int]:
    """steps_taken(marker file) -> the doSteps SlowStep has begun."""
    return marker_lines

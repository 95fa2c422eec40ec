"""The FMPy master on tiny FMUs with known answers: Gauss-Seidel vs Jacobi, the time grid,
failures, initialisation errors, interruption and the result files."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.outcome import Failure
from ppc_cosim.cosim.results import read_summary
from ppc_cosim.cosim.runner import run_one, run_scenario
from ppc_cosim.cosim.scenario import load_scenario, plan_runs

H, K, STOP = 0.01, 2.0, 1.0
N = round(STOP / H)


def _run(path, out):
    (result,) = run_scenario(load_scenario(path), out, show_progress=False)
    return result, pd.read_csv(result.csv)


def test_gauss_seidel_matches_the_analytic_recursion(tiny_loop_text, write_scenario, tmp_path):
    """Gauss-Seidel (gain, then integrator): x_k = x0 (1 - k h)^k exactly as the recursion predicts."""
    result, frame = _run(write_scenario(tiny_loop_text("gauss-seidel")), tmp_path)
    assert result.ok and len(frame) == N + 1
    k = np.arange(N + 1)
    np.testing.assert_allclose(frame["integrator.x"], (1.0 - K * H) ** k, rtol=1e-12, atol=0)


def test_jacobi_matches_the_analytic_recursion(tiny_loop_text, write_scenario, tmp_path):
    """Jacobi: x_(k+1) = x_k - k h x_(k-1), x_1 = x_0 (the feedback arrives one step late), in closed form."""
    result, frame = _run(write_scenario(tiny_loop_text("jacobi")), tmp_path)
    assert result.ok
    disc = math.sqrt(1.0 - 4.0 * K * H)
    r1, r2 = (1.0 + disc) / 2.0, (1.0 - disc) / 2.0
    a = (1.0 - r2) / (r1 - r2)  # x0 = a + b = 1, x1 = a r1 + b r2 = 1
    k = np.arange(N + 1)
    expected = a * r1**k + (1.0 - a) * r2**k
    np.testing.assert_allclose(frame["integrator.x"], expected, rtol=1e-11, atol=0)
    gs = (1.0 - K * H) ** k
    assert np.max(np.abs(frame["integrator.x"] - gs)) > 1e-3  # the two masters really differ


@pytest.mark.parametrize(("algorithm", "delay"), [("gauss-seidel", 0), ("jacobi", 1)])
def test_input_used_by_the_receiver_shows_the_jacobi_delay(
    tiny_loop_text, write_scenario, tmp_path, algorithm, delay
):
    """The input the integrator held in the step ending at t_k is gain.y of row k (GS) or row k-1 (Jacobi)."""
    _, frame = _run(write_scenario(tiny_loop_text(algorithm)), tmp_path)
    u = frame["integrator.u"].to_numpy()
    y = frame["gain.y"].to_numpy()
    assert y[0] == 0.0  # a sampled-data output before its first doStep
    np.testing.assert_array_equal(u[1 + delay :], y[1 : len(y) - delay])
    if delay:
        assert u[1] == 0.0 and np.any(u[2:] != y[2:])


def test_time_grid_is_an_integer_counter(tiny_dir, tiny_scenario_text, write_scenario, tmp_path):
    """Communication points are t0 + k h from an integer k, both in the CSV and in the doStep calls."""
    text = tiny_scenario_text(tiny_dir, start=0.3, stop=100.3, step=0.1)
    _, frame = _run(write_scenario(text), tmp_path)
    k = np.arange(1001)
    grid = 0.3 + k * 0.1
    np.testing.assert_array_equal(frame["time"].to_numpy(), grid)
    np.testing.assert_array_equal(frame["integrator.t_seen"].to_numpy()[1:], grid[:-1])
    accumulated = np.cumsum(np.r_[0.3, np.full(1000, 0.1)])
    assert np.any(accumulated != grid)  # an accumulating master would fail this test


@pytest.mark.parametrize(
    ("mode", "label", "logged"), [(1, "DISCARD", "discard requested"), (2, "FATAL", "failure requested")]
)
def test_failing_fmu_keeps_rows_and_exits_non_zero(
    tiny_dir, tiny_scenario_text, write_scenario, tmp_path, capsys, mode, label, logged
):
    """Discard or fatal (a pythonfmu exception) mid-run ends the run, keeping the rows up to t_k; exit 1."""
    start = {"fail_at": 0.05, "fail_mode": mode, "u": 1.0}
    text = tiny_scenario_text(tiny_dir, name="failing", stop=1.0, integrator=start)
    out = tmp_path / "out"
    code = main(["run", str(write_scenario(text)), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert sorted(p.name for p in out.iterdir()) == ["failing.failed.csv", "provenance.toml", "summary.csv"]
    frame = pd.read_csv(out / "failing.failed.csv")
    np.testing.assert_allclose(frame["time"], np.arange(6) * 0.01, rtol=0, atol=1e-15)
    np.testing.assert_allclose(frame["integrator.x"], 1.0 + np.arange(6) * 0.01, rtol=1e-14)
    (row,) = read_summary(out / "summary.csv")
    assert row["status"] == "failed"
    for part in ("instance integrator", "TinyIntegrator.fmu", "fmi2DoStep at t = 0.05 s", label, logged):
        assert part in row["message"]
    assert f"ppc-cosim run: {row['message']}" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("mode", "status", "integrator_calls"),
    [(1, "DISCARD", ["terminate", "free"]), (2, "FATAL", [])],
    ids=["discard", "fatal"],
)
def test_fmus_are_ended_as_fmi_allows_after_a_failure(
    tiny_dir, tiny_scenario_text, write_scenario, tmp_path, monkeypatch, mode, status, integrator_calls
):
    """After a failure a healthy or discarding FMU is terminated and freed, a fatal one is left alone;
    the outcome's failure fields name the integrator's fmi2DoStep at t = 0.2 s and its status."""
    from fmpy.fmi2 import FMU2Slave

    calls: dict[str, list[str]] = {}
    for method, label in (("terminate", "terminate"), ("freeInstance", "free")):
        original = getattr(FMU2Slave, method)

        def spy(self, _original=original, _label=label):
            calls.setdefault(self.instanceName, []).append(_label)
            return _original(self)

        monkeypatch.setattr(FMU2Slave, method, spy)
    start = {"fail_at": 0.2, "fail_mode": mode}
    text = tiny_scenario_text(tiny_dir, stop=1.0, gain={}, integrator=start)
    result, frame = _run(write_scenario(text), tmp_path)
    assert result.status == "failed" and len(frame) == 21
    assert result.failure is not None and math.isclose(result.failure.time, 0.2, rel_tol=1e-12)
    assert result.failure == Failure(result.failure.time, "integrator", "fmi2DoStep", status, None)
    assert f"fmi2DoStep at t = 0.2 s returned {status}" in result.message  # the same facts, as text
    assert calls.get("gain") == ["terminate", "free"]
    assert calls.get("integrator", []) == integrator_calls


def test_rejected_start_value_is_a_one_line_error_naming_instance_and_variable(
    tiny_dir, tiny_scenario_text, write_scenario, tmp_path
):
    """A start value the FMU rejects in initialisation fails the run with the FMU's message and no rows;
    the failure's fields: no time (initialisation), fmi2Fatal (what pythonfmu returns for a raise)."""
    text = tiny_scenario_text(tiny_dir, integrator={"x0": -1.0})
    result, frame = _run(write_scenario(text), tmp_path)
    assert result.status == "failed" and len(frame) == 0
    assert "\n" not in result.message
    for part in (
        "instance integrator",
        "fmi2ExitInitializationMode during initialisation",
        "x0 = -1.0 is invalid",
    ):
        assert part in result.message
    assert result.failure == Failure(None, "integrator", "fmi2ExitInitializationMode", "FATAL", None)


def test_plant_rejecting_its_integrator_through_the_cli(
    fmu_dir, paper_scenario_text, write_scenario, tmp_path, capsys
):
    """The Manipulator rejecting integrator = 'bogus' gives exit 1 and a line naming plant and value."""
    text = paper_scenario_text(fmu_dir, "PPC_STSMC", stop=0.5, plant_start={"integrator": "bogus"})
    code = main(["run", str(write_scenario(text)), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1
    line = next(line for line in err.splitlines() if line.startswith("ppc-cosim run:"))
    assert "instance plant (Manipulator.fmu): fmi2ExitInitializationMode during initialisation" in line
    assert "integrator = 'bogus' is invalid" in line


def test_csv_has_the_contract_columns_and_reads_in_pandas_and_fmpy(paper_like_text, write_scenario, tmp_path):
    """The run CSV has time then instance.variable columns, and pandas and fmpy read the same numbers."""
    from fmpy.util import read_csv

    result, frame = _run(write_scenario(paper_like_text(stop=0.05)), tmp_path)
    assert result.ok
    expected = ["time"]
    expected += [f"plant.{v}[{i}]" for v in ("q", "dq", "ee", "tau") for i in (1, 2, 3)]
    expected += [f"reference.{v}[{i}]" for v in ("q_ref", "dq_ref", "ddq_ref", "ee_ref") for i in (1, 2, 3)]
    expected += [f"controller.{v}[{i}]" for v in ("tau", "e", "S", "psi", "phi") for i in (1, 2, 3)]
    assert list(frame.columns) == expected
    traj = read_csv(result.csv)
    assert list(traj.dtype.names) == expected
    for name in expected:
        np.testing.assert_array_equal(traj[name], frame[name].to_numpy())


def test_crash_leaves_only_the_part_file(tiny_loop_text, write_scenario, tmp_path, monkeypatch):
    """An engine that crashes (not an FMU failure) leaves NAME.csv.PID-XXXXXX.part, never NAME.csv."""
    from ppc_cosim.cosim import runner

    def crashing(plan, recorder, progress):
        recorder.write(np.zeros((3, len(plan.column_names))))
        raise RuntimeError("simulated crash")

    monkeypatch.setitem(runner.ENGINES, "crashing", crashing)
    (plan,) = plan_runs(load_scenario(write_scenario(tiny_loop_text("jacobi"))))
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_one(plan, tmp_path / "out", engine="crashing")
    (part,) = (tmp_path / "out").iterdir()
    assert re.fullmatch(rf"tiny\.csv\.{os.getpid()}-[0-9a-f]{{6}}\.part", part.name)
    assert len(part.read_text().splitlines()) == 4


def test_sigint_flushes_rows_and_exits_130(tiny_dir, tiny_scenario_text, write_scenario, tmp_path):
    """Ctrl-C during a run keeps the rows so far in NAME.failed.csv, writes the summary and exits 130."""
    text = tiny_scenario_text(tiny_dir, name="long", stop=1000.0, step=0.001)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "ppc_cosim.cli", "run", str(write_scenario(text)), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(
        p.stat().st_size > 10_000 for p in out.glob("long.csv.*.part") if p.exists()
    ):
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert sorted(p.name for p in out.iterdir()) == ["long.failed.csv", "provenance.toml", "summary.csv"]
    frame = pd.read_csv(out / "long.failed.csv")
    assert 10 < len(frame) < 1_000_001
    np.testing.assert_allclose(frame["time"], np.arange(len(frame)) * 0.001, rtol=0, atol=1e-9)
    (row,) = read_summary(out / "summary.csv")
    assert row["status"] == "interrupted"

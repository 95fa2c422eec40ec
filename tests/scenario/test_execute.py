"""One way to run a plan: runner.execute behind run_one, the sweep's task and the Jacobi study; engines
found by name in one place; a failed run's Outcome carries its failure as fields."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim import engines, jacobi_study, runner
from ppc_cosim.cosim.jacobi_study import StudyCase, format_table, run_case, run_study
from ppc_cosim.cosim.outcome import Failure, Outcome
from ppc_cosim.cosim.runner import run_one, run_scenario
from ppc_cosim.cosim.scenario import load_scenario, plan_runs, plan_sweep
from ppc_cosim.cosim.sweep import run_sweep, task
from ppc_cosim.errors import PpcCosimError

REPO = Path(__file__).resolve().parents[2]
UNKNOWN = "unknown engine 'bogus': expected one of fmpy, libcosim"
SCRIPTED = Failure(0.01, "integrator", "fmi2DoStep", "DISCARD")


def _scripted_engine(plan, recorder, progress):
    """An engine that 'runs' two rows of zeros and fails at t = 0.01 s with SCRIPTED."""
    data = np.zeros((2, len(plan.column_names)))
    data[:, 0] = (0.0, 0.01)
    if recorder is not None:
        recorder.write(data)
    return Outcome(plan.name, "failed", "scripted failure", data, plan.column_names, 0.5, {}, SCRIPTED)


SWEEP = """
    [sweep]
    [sweep.parameters]
    "integrator.x0" = { values = [1.0] }
"""


def test_run_one_the_sweep_task_and_the_study_all_run_through_execute(
    tiny_loop_text, tiny_dir, write_scenario, tmp_path, monkeypatch
):
    """Each of the three paths calls runner.execute once and carries the engine's failure through as is."""
    calls: list[str] = []
    real = runner.execute

    def spy(plan, *args, **kwargs):
        calls.append(plan.name)
        return real(plan, *args, **kwargs)

    for module in (runner, task, jacobi_study):
        monkeypatch.setattr(module, "execute", spy)
    monkeypatch.setitem(engines.ENGINES, "scripted", _scripted_engine)
    scenario = load_scenario(write_scenario(tiny_loop_text("jacobi") + SWEEP))

    (plan,) = plan_runs(scenario)
    result = run_one(plan, tmp_path / "out", engine="scripted")
    assert calls == ["tiny"]
    assert result.failure == SCRIPTED and result.summary["message"] == "scripted failure"
    assert result.csv.name == "tiny.failed.csv" and len(pd.read_csv(result.csv)) == 2

    (sweep_run,) = plan_sweep(scenario)
    done = task.run_sweep_task(sweep_run, ["integrator.x0"], engine="scripted")
    assert calls[1:] == [sweep_run.plan.name]
    assert (done.row["status"], done.row["message"], done.row["end_s"]) == (
        "failed",
        "scripted failure",
        0.01,
    )

    case = StudyCase("TinyGain", tiny_dir / "TinyGain.fmu", "jacobi", 0.01)
    row = run_case(scenario, case, engine="scripted")
    assert len(calls) == 3
    assert row.failure == SCRIPTED and row.end_time == 0.01 and row.rows == 2 and not row.kept
    assert "| failed at t = 0.01 s (scripted failure) |" in format_table([row])


def test_an_unknown_engine_is_one_line_in_every_entry_point(
    tiny_loop_text, tiny_dir, write_scenario, tmp_path, capsys
):
    """run_one, run_scenario, run_sweep, run_study, run_case, ppc-cosim run/sweep and the study script
    refuse engine 'bogus' with the same one line, before any file or cluster is made."""
    path = write_scenario(tiny_loop_text("jacobi") + SWEEP)
    scenario = load_scenario(path)
    (plan,) = plan_runs(scenario)
    case = StudyCase("TinyGain", tiny_dir / "TinyGain.fmu", "jacobi", 0.01)
    out = tmp_path / "out"
    for call in (
        lambda: run_one(plan, out, engine="bogus"),
        lambda: run_scenario(scenario, out, engine="bogus", show_progress=False),
        lambda: run_sweep(scenario, out, engine="bogus", show_progress=False),
        lambda: run_study(scenario, [case], engine="bogus"),
        lambda: run_case(scenario, case, engine="bogus"),
    ):
        with pytest.raises(PpcCosimError) as caught:
            call()
        assert str(caught.value) == UNKNOWN
    assert not out.exists()
    for command in ("run", "sweep"):
        assert main([command, str(path), "--engine", "bogus", "--out", str(out)]) == 1
        assert capsys.readouterr().err == f"ppc-cosim {command}: error: {UNKNOWN}\n"
    assert not out.exists()
    script = [sys.executable, str(REPO / "scripts" / "jacobi_study.py"), "--engine", "bogus"]  # paper.toml
    done = subprocess.run(script, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and done.stderr == f"jacobi_study: error: {UNKNOWN}\n"


def test_an_ok_run_has_no_failure_and_execute_keeps_its_rows_when_asked(tiny_loop_text, write_scenario):
    """execute(keep_outcome=True) without a recorder: no CSV, the rows in memory, their summary."""
    (plan,) = plan_runs(load_scenario(write_scenario(tiny_loop_text("gauss-seidel"))))
    result = runner.execute(plan, keep_outcome=True)
    assert result.ok and result.failure is None and result.csv is None
    assert result.outcome.data.shape == (101, len(plan.column_names)) and result.summary["rows"] == 101
    k = np.arange(101)
    np.testing.assert_allclose(result.outcome.table["integrator.x"], (1.0 - 2.0 * 0.01) ** k, rtol=1e-12)

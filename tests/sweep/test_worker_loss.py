"""A worker process that dies under a run: Dask reschedules the task, and a task that kills every
worker it runs on ends as a failed row instead of stopping the sweep."""

from __future__ import annotations

import pytest

from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.sweep import dask_client, run_sweep


@pytest.fixture(scope="module")
def crash_client():
    """Its own 2-worker LocalCluster (workers get killed here), rescheduling a lost task once."""
    with dask_client(workers=2, retries=1) as client:
        yield client


def _scenario(write_scenario, fmus, marker, mode: int) -> object:
    text = f"""
        name = "crash"
        [experiment]
        stop = 0.1
        step = 0.01
        [instances.crasher]
        fmu = "{fmus / "CrashOnce.fmu"}"
        start = {{ crash_mode = {mode}, marker = "{marker}" }}
        [sweep]
        [sweep.parameters]
        "crasher.crash_at" = {{ values = [1.0, 0.05] }}
    """
    return load_scenario(write_scenario(text))


def test_a_task_whose_worker_died_is_rescheduled_and_completes(
    test_fmus, write_scenario, crash_client, tmp_path
):
    """The run that kills its worker once (CrashOnce, marker file) is rerun on a new worker and is ok."""
    marker = tmp_path / "crashed.txt"
    scenario = _scenario(write_scenario, test_fmus, marker, mode=1)
    result = run_sweep(scenario, tmp_path / "out", client=crash_client, show_progress=False, figures=False)
    assert marker.read_text().count("crashed pid") == 1, "the worker must have died once"
    assert [r["status"] for r in result.rows] == ["ok", "ok"]
    assert [r["rows"] for r in result.rows] == [11, 11]


def test_a_task_that_kills_every_worker_becomes_a_failed_row(
    test_fmus, write_scenario, crash_client, tmp_path
):
    """A run that kills every worker it gets ends as a failed row naming KilledWorker; the other is ok."""
    marker = tmp_path / "crashed.txt"
    scenario = _scenario(write_scenario, test_fmus, marker, mode=2)
    result = run_sweep(scenario, tmp_path / "out", client=crash_client, show_progress=False, figures=False)
    ok, killed = result.rows
    assert ok["status"] == "ok"
    assert killed["status"] == "failed"
    assert "KilledWorker" in killed["message"] and "crash_p01" in killed["message"]
    assert marker.read_text().count("crashed pid") == 2, "first attempt and one reschedule (retries = 1)"

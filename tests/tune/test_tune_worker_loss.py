"""A worker process killed in the middle of a study: Dask reschedules its trial, and the study ends
with every trial told and the same table as on an undisturbed cluster."""

from __future__ import annotations

import os
import signal

import pytest

from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.sweep import dask_client
from ppc_cosim.cosim.tune import read_tune, run_tune


@pytest.fixture(scope="module")
def doomed_client():
    """Its own 2-worker LocalCluster (a worker gets killed here)."""
    with dask_client(workers=2) as client:
        yield client


def _tune(path, out, client, **options):
    scenario = load_scenario(path)
    return run_tune(
        scenario, read_tune(scenario), out, client=client, show_progress=False, figures=False, **options
    )


def test_a_killed_worker_loses_no_trial(short_fair, tmp_path, doomed_client, tune_client, read_trials):
    """SIGKILL of a worker that runs a trial, after the first trial is told: all 8 trials are ok and
    their table equals that of the same study on an undisturbed cluster."""
    path = short_fair()
    killed: list[tuple[str, list[str]]] = []

    def kill_a_busy_worker(record):
        if killed:
            return
        busy = {w: list(keys) for w, keys in doomed_client.processing().items() if keys}
        assert busy, "a worker must be running a trial when it is killed"
        worker, keys = sorted(busy.items())[0]
        pid = doomed_client.run(os.getpid, workers=[worker])[worker]
        os.kill(pid, signal.SIGKILL)
        killed.append((worker, keys))

    disturbed = _tune(path, tmp_path / "disturbed", doomed_client, on_trial=kill_a_busy_worker)
    assert killed and any("ppc-cosim-tune" in key for key in killed[0][1])
    rows = read_trials(disturbed.csv)
    assert [r["status"] for r in rows] == ["ok"] * 8
    undisturbed = _tune(path, tmp_path / "undisturbed", tune_client)
    assert rows == read_trials(undisturbed.csv)

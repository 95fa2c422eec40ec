"""Ctrl-C and SIGTERM sent to real processes (issue 12, item 6): a second Ctrl-C inside an FMU's step,
SIGTERM during a run, and ``ppc-cosim paper`` interrupted with its runs in a pool or one by one."""

from __future__ import annotations

import os
import signal

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cosim import engines
from ppc_cosim.cosim.results import read_summary
from ppc_cosim.cosim.runner import run_plans
from ppc_cosim.cosim.scenario import load_scenario, plan_runs

PAPER_RUNS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]


def _no_traceback(stderr: str) -> None:
    assert "Traceback" not in stderr and "Fatal py exception" not in stderr, stderr


def test_a_second_ctrl_c_inside_an_fmu_step_is_an_interrupted_run(
    slow_scenario, start_ppc_cosim, wait_until, steps_taken, tmp_path
):
    """Ctrl-C, then Ctrl-C again while SlowStep sleeps in its doStep: status ``interrupted`` with a
    one-line message (not ``failed`` with the FMU's "Fatal py exception ... KeyboardInterrupt()"),
    the rows so far in NAME.failed.csv, exit 130."""
    marker = tmp_path / "marker.txt"
    out = tmp_path / "out"
    process = start_ppc_cosim("run", slow_scenario(delay=0.05), "--out", out)
    wait_until(lambda: steps_taken(marker) >= 3, "the run steps")
    process.send_signal(signal.SIGINT)
    first = steps_taken(marker)
    wait_until(lambda: steps_taken(marker) >= first + 3, "the run goes on after the first Ctrl-C")
    process.send_signal(signal.SIGINT)  # SlowStep sleeps in doStep almost all the time
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    _no_traceback(err)
    (row,) = read_summary(out / "summary.csv")
    assert row["status"] == "interrupted"
    assert str(row["message"]).startswith("run slow: interrupted at t = ") and "\n" not in str(row["message"])
    assert sorted(p.name for p in out.iterdir()) == ["provenance.toml", "slow.failed.csv", "summary.csv"]
    assert len(pd.read_csv(out / "slow.failed.csv")) == row["rows"]
    assert row["rows"] < 250  # it stopped at once, not at the end of the chunk


def test_sigterm_during_a_run_stops_it_like_a_first_ctrl_c(tiny_file, start_ppc_cosim, wait_until, tmp_path):
    """SIGTERM ends the run at the next chunk: NAME.failed.csv with the rows so far, an ``interrupted``
    summary row, exit 130 (not a process killed by the signal with nothing but a .part file)."""
    out = tmp_path / "out"
    process = start_ppc_cosim("run", tiny_file(stop=1000.0, step=0.001, name="long"), "--out", out)

    def written() -> bool:
        return any(p.stat().st_size > 10_000 for p in out.glob("long.csv.*.part"))

    wait_until(written, "rows are written")
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    _no_traceback(err)
    assert sorted(p.name for p in out.iterdir()) == ["long.failed.csv", "provenance.toml", "summary.csv"]
    (row,) = read_summary(out / "summary.csv")
    assert row["status"] == "interrupted" and row["rows"] == len(pd.read_csv(out / "long.failed.csv"))
    assert 10 < row["rows"] < 1_000_001


def _check_paper_folders(out, started_at_most: int) -> None:
    """Both summary.csv files list the four runs; a run that did not start has no file; an interrupted
    run that started has NAME.failed.csv with its rows; at most ``started_at_most`` runs started."""
    started = 0
    for folder in (out, out / "rk4"):
        rows = read_summary(folder / "summary.csv")
        assert [r["run"] for r in rows] == PAPER_RUNS
        for row in rows:
            name = str(row["run"])
            files = sorted(p.name for p in folder.glob(f"{name}.*"))
            assert row["status"] in ("ok", "interrupted"), row
            if str(row["message"]).endswith("not started (interrupted)"):
                assert files == [] and row["rows"] == 0
            elif row["status"] == "interrupted":
                started += 1
                assert files == [f"{name}.failed.csv"]
                assert len(pd.read_csv(folder / files[0])) == row["rows"]
            else:
                started += 1
                assert files == [f"{name}.csv"]
        assert not list(folder.glob("*.part"))
    assert 0 < started <= started_at_most


def test_paper_on_ctrl_c_stops_its_pool_and_writes_both_summaries(
    fmu_dir, start_ppc_cosim, wait_until, tmp_path
):
    """Ctrl-C to the whole process group (as a terminal sends it) during ``paper --jobs 2``: the two
    runs going end ``interrupted``, none of the six queued ones starts, both summary.csv files are
    written, exit 130."""
    out = tmp_path / "paper"
    args = ("paper", "--out", out, "--fmus", fmu_dir, "--jobs", "2")
    process = start_ppc_cosim(*args, start_new_session=True)
    wait_until(lambda: len(list(out.glob("*.part")) + list((out / "rk4").glob("*.part"))) >= 2, "two run")
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=180)
    assert process.returncode == 130, err
    _no_traceback(err)
    assert err.strip().splitlines()[-1] == "ppc-cosim paper: interrupted"
    _check_paper_folders(out, started_at_most=2)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_paper_on_sigterm_stops_like_ctrl_c(fmu_dir, start_ppc_cosim, wait_until, tmp_path, jobs):
    """SIGTERM to the paper process alone (sequential or with a pool): the run(s) going end
    ``interrupted``, no further run starts, both summaries are written, exit 130."""
    out = tmp_path / "paper"
    process = start_ppc_cosim("paper", "--out", out, "--fmus", fmu_dir, "--jobs", jobs)
    wait_until(lambda: any(out.glob("*.part")) or any((out / "rk4").glob("*.part")), "a run writes")
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=180)
    assert process.returncode == 130, err
    _no_traceback(err)
    _check_paper_folders(out, started_at_most=int(jobs))


def test_an_interrupt_that_escapes_the_engine_still_leaves_interrupted_rows(tiny_file, tmp_path, monkeypatch):
    """An engine that raises KeyboardInterrupt after three rows: run_plans keeps them in NAME.failed.csv,
    writes summary.csv with that run ``interrupted`` (3 rows) and the next ``not started``, and raises
    KeyboardInterrupt (exit 130 on the command line)."""

    def interrupted_engine(plan, recorder, progress):
        rows = np.zeros((3, len(plan.column_names)))
        rows[:, 0] = (0.0, 0.001, 0.002)
        recorder.write(rows)
        raise KeyboardInterrupt

    monkeypatch.setitem(engines.ENGINES, "interrupted", interrupted_engine)
    plans = [plan_runs(load_scenario(tiny_file(name=name)))[0] for name in ("first", "second")]
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_plans(plans, out, engine="interrupted", show_progress=False)
    first, second = read_summary(out / "summary.csv")
    assert (first["run"], first["status"], first["rows"]) == ("first", "interrupted", 3)
    assert (second["run"], second["status"], second["message"]) == (
        "second",
        "interrupted",
        "run second: not started (interrupted)",
    )
    assert sorted(p.name for p in out.iterdir()) == ["first.failed.csv", "summary.csv"]
    assert len(pd.read_csv(out / "first.failed.csv")) == 3

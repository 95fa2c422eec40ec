"""Sweeps on a 2-worker LocalCluster: the same rows as sequential runs, failures as marked rows,
Monte Carlo draws, progress and the output files."""

from __future__ import annotations

import contextlib
import io
import math
import textwrap

import numpy as np
import pandas as pd
import pytest

import ppc_cosim
import ppc_cosim.cosim.sweep as sweep_package
from ppc_cosim.cosim.results import SUMMARY_COLUMNS
from ppc_cosim.cosim.runner import run_one, run_scenario
from ppc_cosim.cosim.scenario import load_scenario, plan_sweep
from ppc_cosim.cosim.sweep import dask_client, read_sweep_csv, run_sweep

GRID = """
    [sweep]
    [sweep.parameters]
    "plant.mismatch" = { values = [0.0, 0.6] }
    "plant.disturbance_amplitude" = { apply = "scale", values = [0.0, 2.0] }
"""


SUMMARY_HEADER = (
    "run,rms_x,rms_y,rms_z,max_abs_e_after_transient,transient_s,envelope_violations,envelope_worst_margin,"
    "convergence_time_s,max_abs_tau,control_energy,chattering,status,message,algorithm,rows,wall_time_s"
)
"""summary.csv's first line (docs/scenarios.md)."""
METRICS = SUMMARY_HEADER.split(",")[1:12]
SWEEP_HEADER = (
    "point,run,plant.mismatch,plant.disturbance_amplitude.scale,status,rms_ee,rms_x,rms_y,rms_z,"
    "max_abs_e_after_transient,envelope_violations,envelope_worst_margin,first_violation_s,"
    "convergence_time_s,max_abs_tau,control_energy,chattering,transient_s,end_s,message,algorithm,rows,"
    "wall_time_s"
)
"""sweep.csv's first line for the grid below (docs/robustness.md): point, run, the swept values, metrics."""


def _same(a: object, b: object) -> bool:
    """Equal, bit for bit for floats (NaN equals NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory, paper_loop_text, client):
    """A 2 x 2 grid (mismatch 0, 0.6 by disturbance scale 0, 2) for PPC_STSMC and SMC, 0.5 s, on Dask."""
    folder = tmp_path_factory.mktemp("grid_sweep")
    path = folder / "grid.toml"
    path.write_text(textwrap.dedent(paper_loop_text(stop=0.5)) + textwrap.dedent(GRID), encoding="utf-8")
    scenario = load_scenario(path)
    stream = io.StringIO()
    result = run_sweep(scenario, folder / "out", client=client, keep_csv=True, stream=stream)
    return scenario, result, folder, stream.getvalue()


def test_dask_sweep_gives_exactly_the_rows_of_sequential_runs(grid_sweep, tmp_path):
    """Every sweep row's metrics equal, bit for bit, those of run_one on the same plan in this process."""
    scenario, result, _, _ = grid_sweep
    runs = plan_sweep(scenario)
    assert len(result.rows) == len(runs) == 8
    assert [(r["point"], r["run"]) for r in result.rows] == [(r.point, r.run) for r in runs]
    for row, run in zip(result.rows, runs, strict=True):
        sequential = run_one(run.plan, tmp_path).summary
        assert sequential["status"] == row["status"] == "ok", sequential["message"]
        for column in SUMMARY_COLUMNS:
            if column not in ("run", "wall_time_s"):
                assert _same(row[column], sequential[column]), (run.plan.name, column)
        assert (row["plant.mismatch"], row["plant.disturbance_amplitude.scale"]) == run.values
    rms = {(r["run"], r["point"]): r["rms_ee"] for r in result.rows}
    assert len(set(rms.values())) == len(rms), "every point must give a different run"


def test_a_scaled_point_equals_the_scenario_with_the_literal_start_values(
    grid_sweep, paper_loop_text, write_scenario, tmp_path
):
    """Point (mismatch 0.6, disturbance scale 2) equals a plain run with mismatch 0.6, A = [8, 10, 12] N m."""
    _, result, _, _ = grid_sweep
    amplitude = [8.0, 10.0, 12.0]
    start = {"integrator": "euler", "substeps": 1, "mismatch": 0.6, "disturbance_amplitude": amplitude}
    literal = load_scenario(write_scenario(paper_loop_text(stop=0.5, plant_start=start)))
    plain = {r.name: r.summary for r in run_scenario(literal, tmp_path, show_progress=False)}
    rows = [
        r for r in result.rows if r["plant.mismatch"] == 0.6 and r["plant.disturbance_amplitude.scale"] == 2.0
    ]
    assert sorted(r["run"] for r in rows) == ["PPC_STSMC", "SMC"]
    for row in rows:
        for column in METRICS:
            assert _same(row[column], plain[row["run"]][column]), (row["run"], column)


def test_sweep_csv_holds_every_row_and_round_trips(grid_sweep):
    """sweep.csv has the documented header and gives back every value of the rows exactly."""
    _, result, folder, _ = grid_sweep
    frame = pd.read_csv(result.csv)
    assert result.csv.read_text(encoding="utf-8").splitlines()[0] == SWEEP_HEADER
    read = read_sweep_csv(result.csv)
    assert len(read) == len(result.rows)
    for a, b in zip(read, result.rows, strict=True):
        for column in frame.columns:
            expected = b[column]
            if column in ("point", "rows"):
                expected = float(expected)
            if column in ("message", "status", "run", "algorithm"):
                assert a[column] == str(expected)
            else:
                assert _same(a[column], float(expected)), column
    names = sorted(p.name for p in (folder / "out" / "figures").iterdir())
    assert names == [
        "envelope_map.png",
        "rms_vs_plant.disturbance_amplitude.scale.png",
        "rms_vs_plant.mismatch.png",
    ]


def test_first_violation_time_and_kept_csvs_match_the_recorded_rows(grid_sweep):
    """first_violation_s is the first recorded t with |e_j| outside psi_j(t) (from the kept run CSV)."""
    _, result, folder, _ = grid_sweep
    left = 0
    for row in result.rows:
        name = f"{row['run']}_p{int(row['point']):02d}"
        frame = pd.read_csv(folder / "out" / "runs" / f"{name}.csv")
        assert len(frame) == row["rows"]
        t = frame["time"].to_numpy()
        e = np.column_stack([frame[f"plant.q[{j}]"] - frame[f"reference.q_ref[{j}]"] for j in (1, 2, 3)])
        psi = (np.array([0.34, 0.15, 0.30]) - 1e-3) * np.exp(-1.5 * t[:, None]) + 1e-3  # paper eq. 12
        outside = np.flatnonzero(np.any(np.abs(e) >= psi, axis=1))
        if outside.size:
            left += 1
            assert row["first_violation_s"] == t[outside[0]]
            assert row["envelope_violations"] > 0
        else:
            assert math.isnan(row["first_violation_s"])
            assert row["envelope_violations"] == 0
    assert left > 0, "SMC at 60% mismatch leaves the envelope: the column must show it"


def test_progress_reports_every_completed_run(grid_sweep):
    """The progress stream has one line per run, numbered up to the total."""
    _, result, _, progress = grid_sweep
    lines = progress.strip().splitlines()
    assert len(lines) == len(result.rows)
    assert lines[-1].startswith(f"[{len(result.rows)}/{len(result.rows)}] ")


def test_a_failing_run_is_a_marked_row_and_the_sweep_completes(
    paper_loop_text, write_scenario, client, tmp_path
):
    """A plant speed guard of 0.2 rad/s fails mid-run and -1 fails at initialisation; the others are ok."""
    text = (
        paper_loop_text(controllers=("SMC",))
        + """
        [sweep]
        [sweep.parameters]
        "plant.max_joint_speed" = { values = [1000.0, 0.2, -1.0] }
    """
    )
    scenario = load_scenario(write_scenario(text))
    result = run_sweep(scenario, tmp_path / "out", client=client, show_progress=False)
    status = [r["status"] for r in result.rows]
    assert status == ["ok", "failed", "failed"]
    ok, mid, init = result.rows
    assert ok["rows"] == 301 and ok["message"] == ""
    assert "diverged" in mid["message"] and "max_joint_speed" in mid["message"]
    assert mid["message"].startswith("run short_p01: instance plant (Manipulator.fmu): fmi2DoStep")
    assert 0.0 < mid["end_s"] < 0.3
    assert math.isnan(mid["rms_x"]) and math.isnan(mid["envelope_violations"])
    assert "max_joint_speed" in init["message"] and "initialisation" in init["message"]
    assert math.isnan(init["end_s"])
    read = read_sweep_csv(result.csv)
    assert [r["status"] for r in read] == status
    assert read[1]["message"] == mid["message"]


def test_monte_carlo_sweep_draws_the_seeded_values(tiny_loop_text, write_scenario, client, tmp_path):
    """A 5-sample Monte Carlo over x0 and k runs 5 rows whose values are the seeded draws, reproducibly."""
    text = (
        tiny_loop_text()
        + """
        [sweep]
        mode = "monte-carlo"
        samples = 5
        seed = 42
        [sweep.parameters]
        "integrator.x0" = { uniform = [0.5, 2.0] }
        "gain.k" = { normal = [2.0, 0.1] }
    """
    )
    scenario = load_scenario(write_scenario(text))
    rng = np.random.Generator(np.random.PCG64(42))
    expected = [(rng.uniform(0.5, 2.0), rng.normal(2.0, 0.1)) for _ in range(5)]
    assert scenario.sweep.points() == expected
    result = run_sweep(scenario, tmp_path / "out", client=client, show_progress=False)
    assert [(r["integrator.x0"], r["gain.k"]) for r in result.rows] == expected
    assert all(r["status"] == "ok" for r in result.rows)
    assert (tmp_path / "out" / "figures" / "envelope_map.png").is_file()


def test_sweep_command_runs_on_its_own_local_cluster(tiny_loop_text, write_scenario, tmp_path):
    """ppc-cosim sweep --workers 1 --csv exits 0 with sweep.csv, one CSV per run and the summary line."""
    from ppc_cosim.cli import main

    text = (
        tiny_loop_text()
        + """
        [sweep]
        [sweep.parameters]
        "gain.k" = { linspace = [1.0, 3.0, 3] }
    """
    )
    path = write_scenario(text)
    out = tmp_path / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["sweep", str(path), "--out", str(out), "--workers", "1", "--csv"])
    assert code == 0, stderr.getvalue()
    assert [r["gain.k"] for r in read_sweep_csv(out / "sweep.csv")] == [1.0, 2.0, 3.0]
    assert sorted(p.name for p in (out / "runs").iterdir()) == [
        "tiny_p00.csv",
        "tiny_p01.csv",
        "tiny_p02.csv",
    ]
    final = pd.read_csv(out / "runs" / "tiny_p02.csv")["integrator.x"].iloc[-1]
    assert final == pytest.approx((1 - 0.01 * 3.0) ** 10, rel=1e-12), "k = 3 must reach the FMU"
    assert "tiny: 3 run(s), 0 did not complete; on 1 worker(s) of a LocalCluster" in stdout.getvalue()


def test_replot_redraws_the_figures_from_sweep_csv(grid_sweep):
    """ppc-cosim sweep --replot rebuilds the figures from sweep.csv without running anything."""
    from ppc_cosim.cli import main

    scenario, _, folder, _ = grid_sweep
    figures = folder / "out" / "figures"
    for png in figures.iterdir():
        png.unlink()
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["sweep", str(scenario.path), "--out", str(folder / "out"), "--replot"])
    assert code == 0
    assert len(list(figures.iterdir())) == 3
    assert "**SMC**: rms_ee (m)" in stdout.getvalue()


def test_replot_writes_the_figure_formats_asked(grid_sweep):
    """--replot --figure-format svg,pdf draws the three figures as SVG and PDF, and no PNG."""
    from ppc_cosim.cli import main

    scenario, _, folder, _ = grid_sweep
    figures = folder / "out" / "figures"
    for drawn in figures.iterdir():
        drawn.unlink()
    out = str(folder / "out")
    argv = ["sweep", str(scenario.path), "--out", out, "--replot", "--figure-format", "svg,pdf"]
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(argv) == 0
    suffixes = sorted(p.suffix for p in figures.iterdir())
    assert suffixes == [".pdf"] * 3 + [".svg"] * 3


def _ppc_cosim_files() -> tuple[str, str]:
    """On a worker: the files ppc_cosim and ppc_cosim.cosim.sweep are imported from."""
    import ppc_cosim.cosim.sweep

    return ppc_cosim.__file__, ppc_cosim.cosim.sweep.__file__


def test_workers_import_the_clients_ppc_cosim_past_a_partial_copy_on_sys_path(tmp_path, monkeypatch):
    """A folder with a partial ppc_cosim ahead on sys.path (as pythonfmu leaves an FMU's resources) does
    not reach a LocalCluster's workers: they import ppc_cosim and its sweep package from the client's copy."""
    decoy = tmp_path / "resources"
    (decoy / "ppc_cosim").mkdir(parents=True)
    (decoy / "ppc_cosim" / "__init__.py").write_text(
        '"""A partial copy, as in an FMU."""\n', encoding="utf-8"
    )
    monkeypatch.syspath_prepend(str(decoy))
    with dask_client(workers=1) as client:
        (answer,) = client.run(_ppc_cosim_files).values()
    assert tuple(answer) == (ppc_cosim.__file__, sweep_package.__file__)

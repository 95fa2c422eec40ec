"""The paper comparison end to end through the command line, and the summary against independent
computations from the CSVs (the 20 s paper run happens once per session: the paper_run fixture)."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cli import main
from ppc_cosim.cli.paper import scenarios_dir
from ppc_cosim.cosim.results import read_summary
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.models.paper import TABLE4

README = Path(__file__).resolve().parents[2] / "README.md"
CONTROLLERS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]
FIGURES = [
    "ee_errors.png",
    "ee_tracking_3d.png",
    "ee_tracking_axes.png",
    "joint_error_1.png",
    "joint_error_2.png",
    "joint_error_3.png",
    "torques.png",
]


def _dirs(paper_run):
    out, _, _ = paper_run
    return [out, out / "rk4"]


def _matrix(frame: pd.DataFrame, name: str, count: int = 3) -> np.ndarray:
    return frame[[f"{name}[{i}]" for i in range(1, count + 1)]].to_numpy()


def test_paper_scenarios_are_the_paper_setup():
    """paper.toml: Euler 1 ms; paper_rk4.toml: RK4; both 20 s at 1 ms, controller-plant-reference, 4 runs."""
    euler, rk4 = (load_scenario(scenarios_dir() / name) for name in ("paper.toml", "paper_rk4.toml"))
    for scenario in (euler, rk4):
        assert (scenario.experiment.start, scenario.experiment.stop, scenario.experiment.step) == (
            0.0,
            20.0,
            0.001,
        )
        assert scenario.experiment.steps == 20000
        assert scenario.algorithm == "gauss-seidel"
        assert scenario.order == ("controller", "plant", "reference")
        assert [name for name, _ in scenario.runs()] == CONTROLLERS
    assert dict(euler.instance("plant").start) == {"integrator": "euler", "substeps": 1}
    assert dict(rk4.instance("plant").start) == {"integrator": "rk4", "substeps": 1}


def test_paper_command_writes_csvs_summary_and_figures(paper_run):
    """ppc-cosim paper exits 0 and writes the four run CSVs, summary.csv and figures for Euler and RK4."""
    _, code, _ = paper_run
    assert code == 0
    for folder in _dirs(paper_run):
        names = {p.name for p in folder.iterdir()}
        assert {f"{c}.csv" for c in CONTROLLERS} | {"summary.csv", "figures"} <= names
        assert not [n for n in names if n.endswith((".part", ".failed.csv"))]
        for figure in FIGURES:
            data = (folder / "figures" / figure).read_bytes()
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
        rows = read_summary(folder / "summary.csv")
        assert [r["run"] for r in rows] == CONTROLLERS
        assert all(r["status"] == "ok" and r["rows"] == 20001.0 for r in rows)


def test_summary_rms_equals_an_independent_computation(paper_run):
    """rms_x, rms_y, rms_z of summary.csv equal paper eq. 34 computed here from the CSV (6 <= t <= 20 s)."""
    for folder in _dirs(paper_run):
        for row in read_summary(folder / "summary.csv"):
            frame = pd.read_csv(folder / f"{row['run']}.csv")
            t = frame["time"].to_numpy()
            window = (t >= 6.0 - 1e-9) & (t <= 20.0 + 1e-9)
            assert window.sum() == 14001
            diff = _matrix(frame, "reference.ee_ref")[window] - _matrix(frame, "plant.ee")[window]
            rms = np.sqrt(np.mean(diff**2, axis=0))
            np.testing.assert_allclose([row["rms_x"], row["rms_y"], row["rms_z"]], rms, rtol=1e-12, atol=0)


def test_summary_envelope_torque_and_chattering_equal_independent_computations(paper_run):
    """Envelope violations (against psi of PPC_STSMC's defaults), max |tau| and chattering match the CSV."""
    for folder in _dirs(paper_run):
        for row in read_summary(folder / "summary.csv"):
            frame = pd.read_csv(folder / f"{row['run']}.csv")
            t = frame["time"].to_numpy()
            e = _matrix(frame, "plant.q") - _matrix(frame, "reference.q_ref")
            psi = (np.array([0.34, 0.15, 0.30]) - 0.001) * np.exp(-1.5 * t[:, None]) + 0.001
            outside = np.any((e >= psi) | (e <= -psi), axis=1)
            assert row["envelope_violations"] == outside.sum()
            tau = _matrix(frame, "controller.tau")
            assert row["max_abs_tau"] == np.max(np.abs(tau))
            late = t >= 6.0 - 1e-9
            tv = np.sum(np.abs(np.diff(tau[late], axis=0))) / (t[late][-1] - t[late][0])
            np.testing.assert_allclose(row["chattering"], tv, rtol=1e-12)
            after = np.max(np.abs(e[late]))
            np.testing.assert_allclose(row["max_abs_e_after_transient"], after, rtol=1e-12)


def test_paper_prints_table4_beside_the_measured_numbers(paper_run):
    """The printed Table 4 holds the paper's number and the measured one for every controller and axis."""
    _, _, stdout = paper_run
    assert stdout.count("measured/paper") == 2
    for folder in _dirs(paper_run):
        for row in read_summary(folder / "summary.csv"):
            for axis, key in enumerate(("rms_x", "rms_y", "rms_z")):
                line = f"{TABLE4[row['run']][axis]:11.4e} {row[key]:11.4e}"
                assert line in stdout, line


def readme_table4() -> dict[tuple[str, str], tuple[float, ...]]:
    """{(controller, axis): (paper, Euler 1 ms, RK4)}: the rows of README.md's Table 4."""
    rows, controller = {}, ""
    for line in README.read_text(encoding="utf-8").splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[1] in ("x", "y", "z"):
            controller = cells[0].split(" ")[0] or controller
            rows[(controller, cells[1])] = tuple(float(cell) for cell in cells[2:])
    return rows


def test_readme_table4_is_what_the_paper_command_measures(paper_run):
    """README.md's Table 4 holds the paper's numbers and this run's 24 RMS values to 3 significant digits."""
    table = readme_table4()
    assert sorted(table) == sorted((c, axis) for c in CONTROLLERS for axis in "xyz")
    for (controller, axis), (paper, *_) in table.items():
        assert paper == TABLE4[controller]["xyz".index(axis)], (controller, axis)
    for column, folder in enumerate(_dirs(paper_run), start=1):
        for row in read_summary(folder / "summary.csv"):
            for axis in "xyz":
                measured, printed = row[f"rms_{axis}"], table[(row["run"], axis)][column]
                assert f"{measured:.2e}" == f"{printed:.2e}", (folder.name, row["run"], axis)


def test_compare_prints_both_result_folders_side_by_side(paper_run, capsys):
    """ppc-cosim compare DIR DIR prints each run's metrics from both summaries in one table, then compares
    the runs signal by signal: RK4 against Euler is outside the default tolerance, so the exit code is 1."""
    euler, rk4 = _dirs(paper_run)
    assert main(["compare", str(euler), str(rk4), "--metrics", "rms_x,status"]) == 1
    text = capsys.readouterr().out
    for name in CONTROLLERS:
        assert f"{rk4 / name}.csv against the reference {euler / name}.csv" in text
    assert "overall: 0 of 4 comparisons within tolerance" in text
    rows_e, rows_r = read_summary(euler / "summary.csv"), read_summary(rk4 / "summary.csv")
    for a, b in zip(rows_e, rows_r, strict=True):
        assert f"{a['run']:<11} {'rms_x':<26}" in text
        assert f"{a['rms_x']:{len(str(rk4))}.4e} {b['rms_x']:{len(str(rk4))}.4e}" in text


def test_compare_rejects_a_folder_without_results(tmp_path, capsys):
    """compare on an empty folder is a one-line error, exit 1."""
    assert main(["compare", str(tmp_path)]) == 1
    assert "neither summary.csv nor run CSVs" in capsys.readouterr().err


@pytest.mark.filterwarnings("ignore::ppc_cosim.models.laws.GainConditionWarning")
def test_short_paper_scenario_end_to_end_through_the_cli(fmu_dir, tmp_path):
    """run scenarios/paper.toml --stop 0.2 --figures writes four 201-row CSVs, the summary and figures."""
    out = tmp_path / "short"
    args = ["run", str(scenarios_dir() / "paper.toml"), "--stop", "0.2", "--fmus", str(fmu_dir)]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main([*args, "--out", str(out), "--figures", "--master", "jacobi"])
    assert code == 0
    for controller in CONTROLLERS:
        frame = pd.read_csv(out / f"{controller}.csv")
        assert len(frame) == 201 and frame["time"].iloc[-1] == pytest.approx(0.2, abs=1e-12)
    rows = read_summary(out / "summary.csv")
    assert [r["run"] for r in rows] == CONTROLLERS and {r["algorithm"] for r in rows} == {"jacobi"}
    assert all(np.isnan(r["rms_x"]) for r in rows)  # the 6-20 s window is not covered by 0.2 s
    assert sorted(p.name for p in (out / "figures").iterdir()) == FIGURES
    assert "paper: 4 run(s)" in stdout.getvalue()


def test_missing_fmus_are_built_and_announced(tmp_path, capsys):
    """build_missing_fmus builds the FMUs the paper scenarios name but lack, and says so on stderr."""
    from ppc_cosim.cosim.runner import build_missing_fmus, missing_fmus

    folder = tmp_path / "fmus"
    scenarios = [
        load_scenario(scenarios_dir() / name).with_options(fmu_dir=folder)
        for name in ("paper.toml", "paper_rk4.toml")
    ]
    assert sorted(missing_fmus(scenarios)[folder.resolve()]) == sorted(
        ["Manipulator", "Reference", *CONTROLLERS]
    )
    built = build_missing_fmus(scenarios)
    assert sorted(p.name for p in built) == sorted(
        f"{n}.fmu" for n in ["Manipulator", "Reference", *CONTROLLERS]
    )
    assert missing_fmus(scenarios) == {}
    assert f"building missing FMUs Manipulator, Reference, PPC_STSMC, SMC, TSMC, FTSMC into {folder}" in (
        capsys.readouterr().err
    )

"""``ppc-cosim paper --fmi 3``: the FMI 3.0 FMUs reproduce the FMI 2.0 paper results byte for byte."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest

from ppc_cosim.cli import main

STOP = "0.5"
CSVS = [f"{folder}{name}.csv" for folder in ("", "rk4/") for name in ("PPC_STSMC", "SMC", "TSMC", "FTSMC")]
WALL_TIME = "wall_time_s"


def _paper(*args: str) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(["paper", "--stop", STOP, "--workers", "1", *args])
    return code, err.getvalue()


def _without_wall_time(path: Path) -> list[list[str]]:
    """summary.csv's rows without the wall_time_s column (a wall-clock time, the one column that differs)."""
    rows = [line.split(",") for line in path.read_text(encoding="utf-8").splitlines()]
    drop = rows[0].index(WALL_TIME)
    return [row[:drop] + row[drop + 1 :] for row in rows]


def test_paper_with_fmi3_fmus_equals_fmi2_byte_for_byte(built_fmus, fmi3_fmus, tmp_path):
    """The 8 short paper runs with the FMI 3.0 FMUs write the same CSV bytes (every column, plant.q
    included) as with the FMI 2.0 FMUs, and the same summaries but for the wall time."""
    fmi2, fmi3 = tmp_path / "fmi2", tmp_path / "fmi3"
    code2, err2 = _paper("--out", str(fmi2), "--fmus", str(built_fmus["Manipulator"].parent))
    code3, err3 = _paper("--out", str(fmi3), "--fmus", str(fmi3_fmus["Manipulator"].parent), "--fmi", "3")
    assert (code2, code3) == (0, 0), err2 + err3
    header = (fmi3 / "PPC_STSMC.csv").read_text(encoding="utf-8").split("\n", 1)[0]
    assert header.startswith("time,plant.q[1],plant.q[2],plant.q[3],")  # scalar columns as with FMI 2.0
    for name in CSVS:
        assert (fmi3 / name).read_bytes() == (fmi2 / name).read_bytes(), name
    for name in ("summary.csv", "rk4/summary.csv"):
        assert _without_wall_time(fmi3 / name) == _without_wall_time(fmi2 / name), name


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_an_fmu_of_the_other_edition_is_refused_in_one_line(built_fmus, fmi3_fmus, tmp_path, fmi):
    """``paper --fmi 3`` on the FMI 2.0 folder (and --fmi 2 on the FMI 3.0 one) exits 1 with one line
    naming an FMU of the wrong edition and the build that makes the right one."""
    other = fmi3_fmus if fmi == "2" else built_fmus
    code, err = _paper(
        "--out", str(tmp_path / "out"), "--fmus", str(other["Manipulator"].parent), "--fmi", fmi
    )
    assert code == 1 and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"expected FMI {fmi}.0 (--fmi {fmi})" in err and f"ppc-cosim build --fmi {fmi}" in err


def test_array_start_values_reach_both_editions_alike(built_fmus, fmi3_fmus, paper_scenario_text, tmp_path):
    """Element-wise and whole-array start values of the plant (q0[2], dq0, coulomb) and of the controller
    give the same rows with the FMI 3.0 FMUs as with the FMI 2.0 ones, and differ from the defaults."""
    from ppc_cosim.cosim.master import simulate
    from ppc_cosim.cosim.scenario import load_scenario, plan_runs

    plant = {"integrator": "rk4", "q0[2]": 1.0, "dq0": [0.1, -0.2, 0.3], "coulomb": [0.0, 0.2, 0.4]}
    tables = []
    for folder, start in ((built_fmus, plant), (fmi3_fmus, plant), (fmi3_fmus, {"integrator": "rk4"})):
        text = paper_scenario_text(
            folder["Manipulator"].parent, "SMC", name="starts", stop=0.05, plant_start=start
        )
        path = tmp_path / f"starts{len(tables)}.toml"
        path.write_text(text, encoding="utf-8")
        outcome = simulate(plan_runs(load_scenario(path))[0])
        assert outcome.ok, outcome.message
        tables.append(outcome.data)
    fmi2, fmi3, default = tables
    np.testing.assert_array_equal(fmi3, fmi2)
    assert fmi3[0, 2] == 1.0 and default[0, 2] != 1.0  # plant.q[2] at t0 is q0[2]

"""``ppc-cosim export-system``: one FMU (FMPy's container FMU) holding reference, controller and plant.

The container steps its FMUs at t0 + n h with h its fixed internal step, all of them on the outputs
of t_n, then transfers, and transfers once before initialisation ends: the project's Jacobi master
call for call. FMPy's simulate_fmu (output_interval = h) asks for one container step per
communication step, so its result must equal the Jacobi run's CSV exactly (measured: bit for bit).
"""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pandas as pd
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from ppc_cosim.cli import main
from ppc_cosim.cosim.runner import run_scenario
from ppc_cosim.cosim.scenario import load_scenario


@pytest.fixture
def exported(paper_scenario, tmp_path):
    """export(controller, stop, controller_start) -> (system FMU, the project's Jacobi run as a DataFrame)."""
    count = [0]

    def export(controller: str, stop: float, controller_start: dict | None = None):
        path = paper_scenario(
            [controller], stop=stop, master="gauss-seidel", controller_start=controller_start
        )
        count[0] += 1
        fmu = tmp_path / f"{controller}_{count[0]}_system.fmu"
        assert main(["export-system", str(path), "--master", "jacobi", "--file", str(fmu)]) == 0
        scenario = load_scenario(path).with_options(algorithm="jacobi")
        (run,) = run_scenario(scenario, tmp_path / f"jacobi_{count[0]}", show_progress=False)
        assert run.ok, run.message
        return fmu, pd.read_csv(run.csv)

    return export


def _simulate(fmu, frame: pd.DataFrame, **kwargs):
    stop = float(frame["time"].iloc[-1])
    columns = [c for c in frame.columns if c != "time"]
    return simulate_fmu(str(fmu), stop_time=stop, output_interval=1e-3, output=columns, **kwargs)


def test_system_fmu_equals_the_jacobi_run(exported):
    """simulate_fmu of the exported PPC_STSMC system gives every column of the Jacobi run's CSV, exactly."""
    fmu, frame = exported("PPC_STSMC", stop=1.0)
    assert validate_fmu(str(fmu)) == []
    result = _simulate(fmu, frame)
    assert len(result) == len(frame) == 1001
    for column in frame.columns:
        np.testing.assert_array_equal(result[column], frame[column].to_numpy(), err_msg=column)


def test_system_fmu_layout_works_around_fmpy_0_3_32(exported):
    """time has value reference 0, the variables follow from 1, and every connection is typed Float64."""
    fmu, _ = exported("SMC", stop=0.01)
    md = read_model_description(str(fmu))
    first = md.modelVariables[0]
    assert (first.name, first.valueReference, first.causality) == ("time", 0, "independent")
    assert [v.valueReference for v in md.modelVariables] == list(range(len(md.modelVariables)))
    with zipfile.ZipFile(fmu) as archive:
        config = json.loads(archive.read("resources/container.json"))
        names = set(archive.namelist())
    assert len(config["variables"]) == len(md.modelVariables) - 1
    assert len(config["connections"]) == 18
    assert {c["variableType"] for c in config["connections"]} == {"Float64"}
    assert [c["name"] for c in config["components"]] == ["plant", "reference", "controller"]
    assert "binaries/linux64/container_fmu.so" in names
    assert "resources/controller/binaries/linux64/SMC.so" in names
    # only the scenario's own start values are set by the container (the plant's integrator and substeps)
    starts = [v["start"] for v in config["variables"] if "start" in v]
    assert sorted(starts) == [["1"], ["euler"]]


def test_system_fmu_parameters_reach_the_inner_fmus(exported):
    """A gain set on the system FMU (controller.a40) acts like the same start value in the scenario."""
    fmu, default = exported("PPC_STSMC", stop=0.2)
    _, tuned = exported("PPC_STSMC", stop=0.2, controller_start={"a40": 120.0})
    assert not np.array_equal(tuned["controller.tau[1]"], default["controller.tau[1]"])
    result = _simulate(fmu, tuned, start_values={"controller.a40": 120.0})
    for column in ("controller.tau[1]", "controller.tau[3]", "plant.q[3]"):
        np.testing.assert_array_equal(result[column], tuned[column].to_numpy(), err_msg=column)


def test_export_system_refuses_gauss_seidel(paper_scenario, tmp_path, capsys):
    """A Gauss-Seidel scenario is refused without --master jacobi: one line, exit 1, no file."""
    path = paper_scenario(["SMC"], stop=0.01, master="gauss-seidel")
    out = tmp_path / "system.fmu"
    assert main(["export-system", str(path), "--file", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--master jacobi" in err
    assert not out.exists()

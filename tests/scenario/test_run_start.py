"""``run_start``: start values of one run of an instance with a list of FMUs (docs/scenarios.md)."""

import tomllib
from pathlib import Path

import pytest

from ppc_cosim.cosim.scenario import load_scenario, plan_runs
from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.errors import ScenarioError


def _scenario(tmp_path, paper_scenario_text, fmu_dir, run_start, controllers=("PPC_STSMC", "SMC")):
    data = tomllib.loads(paper_scenario_text(fmu_dir, controllers))
    data["instances"]["controller"]["run_start"] = run_start
    path = tmp_path / "runs.toml"
    path.write_text(dumps(data), encoding="utf-8")
    return path


def _starts(plan, instance="controller"):
    spec = next(i for i in plan.instances if i.name == instance)
    return {var.name: value for var, value in spec.start_values}


def test_a_run_start_value_overrides_the_instance_start_for_that_run_only(
    tmp_path, paper_scenario_text, fmu_dir
):
    """The instance-wide switching_gain holds for SMC; TSMC's run_start value replaces it for TSMC."""
    data = tomllib.loads(
        paper_scenario_text(fmu_dir, ("SMC", "TSMC"), controller_start={"switching_gain": 10.0})
    )
    data["instances"]["controller"]["run_start"] = {"TSMC": {"switching_gain": 12.0}}
    path = tmp_path / "runs.toml"
    path.write_text(dumps(data), encoding="utf-8")
    smc, tsmc = plan_runs(load_scenario(path))
    gains = [f"switching_gain[{i}]" for i in (1, 2, 3)]
    assert _starts(smc) == dict.fromkeys(gains, 10.0)
    assert _starts(tsmc) == dict.fromkeys(gains, 12.0)


def test_run_start_sets_values_the_other_runs_do_not_have(tmp_path, paper_scenario_text, fmu_dir):
    """A parameter only one FMU of the list has (phi_max) is set for its run alone."""
    data = tomllib.loads(paper_scenario_text(fmu_dir, ("PPC_STSMC", "SMC")))
    data["instances"]["controller"]["run_start"] = {"PPC_STSMC": {"phi_max": 1e6, "a40": 120.0}}
    path = tmp_path / "runs.toml"
    path.write_text(dumps(data), encoding="utf-8")
    ppc, smc = plan_runs(load_scenario(path))
    assert (ppc.name, smc.name) == ("PPC_STSMC", "SMC")
    assert _starts(ppc) == {"phi_max": 1e6, "a40": 120.0}
    assert _starts(smc) == {}


def test_run_start_naming_no_run_is_refused(tmp_path, paper_scenario_text, fmu_dir):
    """A run name that is not one of the FMU file names is a one-line error listing the runs."""
    path = _scenario(tmp_path, paper_scenario_text, fmu_dir, {"PPC_STSMCX": {"phi_max": 1e6}})
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert "instances.controller.run_start.PPC_STSMCX: names no run ('PPC_STSMCX')" in message
    assert "expected one of the runs PPC_STSMC, SMC (the FMU file names)" in message
    assert "\n" not in message


def test_run_start_needs_a_list_of_fmus(tmp_path, paper_scenario_text, fmu_dir):
    """run_start on an instance with one FMU is refused (there is only one run)."""
    path = _scenario(tmp_path, paper_scenario_text, fmu_dir, {"PPC_STSMC": {"phi_max": 1e6}}, "PPC_STSMC")
    with pytest.raises(ScenarioError, match=r"run_start: is given for a single FMU; expected run_start only"):
        load_scenario(path)


def test_a_run_start_value_the_fmu_lacks_names_its_key(tmp_path, paper_scenario_text, fmu_dir):
    """A variable the run's FMU does not have is refused with the run_start key in the message."""
    path = _scenario(tmp_path, paper_scenario_text, fmu_dir, {"SMC": {"phi_max": 1e6}})
    with pytest.raises(ScenarioError, match=r"instances\.controller\.run_start\.SMC\.phi_max"):
        plan_runs(load_scenario(path))


def test_the_paper_scenarios_run_the_papers_law():
    """paper.toml, paper_rk4.toml and robustness.toml set phi_max = 1e6 for PPC_STSMC (eq. 6 as printed)."""
    folder = Path(__file__).resolve().parents[2] / "scenarios"
    for name in ("paper.toml", "paper_rk4.toml", "robustness.toml"):
        scenario = load_scenario(folder / name)
        controller = scenario.instance("controller")
        assert dict(controller.run_start) == {"PPC_STSMC": (("phi_max", 1.0e6),)}, name

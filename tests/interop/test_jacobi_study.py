"""The Jacobi study (scripts/jacobi_study.py, docs/other-tools.md): its runs and table, on a short task."""

from __future__ import annotations

import math

import pytest

from ppc_cosim.cosim.jacobi_study import format_table, kept_steps, run_study, study_cases
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.errors import ScenarioError


def test_ppc_stsmc_leaves_its_envelope_at_1_ms_and_keeps_it_at_half(paper_scenario):
    """Under Jacobi PPC_STSMC fails at t = 12.032 s at 1 ms and keeps the envelope to 12.1 s at 0.5 ms."""
    scenario = load_scenario(paper_scenario(["PPC_STSMC", "SMC"], stop=12.1))
    cases = [
        c for c in study_cases(scenario, (1e-3, 5e-4), gauss_seidel=False) if c.controller == "PPC_STSMC"
    ]
    assert [(c.algorithm, c.step) for c in cases] == [("jacobi", 1e-3), ("jacobi", 5e-4)]
    rows = run_study(scenario, cases)
    coarse, fine = rows
    assert coarse.status == "failed" and not coarse.kept
    assert math.isclose(coarse.end_time, 12.032) and "joint 3" in coarse.message
    assert coarse.rows == 12033  # rows 0..k: doStep(t_k) failed
    failure = coarse.failure
    assert (failure.instance, failure.call, failure.status) == ("controller", "fmi2DoStep", "DISCARD")
    # the joint and e/psi from the recorded rows are those the controller FMU computed and logged itself
    assert failure.envelope.joint == 3 and failure.envelope.normalised_error < -1.0
    assert (
        f"joint 3 (1-based) at t = 12.032 s: normalised error e/psi = {failure.envelope.normalised_error:.6g}"
        in (coarse.message)
    )
    assert fine.status == "ok" and fine.kept and fine.worst_margin > 0.05 and fine.rows == 24201
    assert kept_steps(rows) == {"PPC_STSMC": 5e-4}
    table = format_table(rows)
    assert (
        f"failed at t = 12.032 s (joint 3, e/psi = {failure.envelope.normalised_error:.6g})" in table
        and "| PPC_STSMC | jacobi | 0.5 ms | paper defaults | kept" in table
    )


def test_a_scenario_without_the_controller_instance_is_a_one_line_error(tmp_path):
    """study_cases on a scenario with no instance 'controller' names the role and the instances it has."""
    path = tmp_path / "one.toml"
    path.write_text(
        '[experiment]\nstop = 1.0\nstep = 0.1\n[instances.plant]\nfmu = "Plant.fmu"\n', encoding="utf-8"
    )
    with pytest.raises(
        ScenarioError, match=r"varies the controller instance 'controller'; .* instances plant as"
    ):
        study_cases(load_scenario(path))


def test_a_study_case_keeps_the_runs_start_values_from_the_scenario():
    """PPC_STSMC's case of paper.toml runs the paper's law (run_start phi_max = 1e6); an extra replaces it."""
    from pathlib import Path

    from ppc_cosim.cosim.jacobi_study import _case_scenario, study_cases
    from ppc_cosim.cosim.scenario import load_scenario

    scenario = load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "paper.toml")
    cases = study_cases(scenario, [1e-3], [("PPC_STSMC", (("phi_max", 20.0),))], gauss_seidel=False)
    starts = {
        (case.controller, case.start): _case_scenario(scenario, case).instance("controller").start
        for case in cases
    }
    assert starts[("PPC_STSMC", ())] == (("phi_max", 1.0e6),)
    assert starts[("PPC_STSMC", (("phi_max", 20.0),))] == (("phi_max", 20.0),)
    assert starts[("SMC", ())] == ()

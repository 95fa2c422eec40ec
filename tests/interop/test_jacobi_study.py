"""The Jacobi study (scripts/jacobi_study.py, docs/other-tools.md): its runs and table, on a short task."""

from __future__ import annotations

import math

from ppc_cosim.cosim.jacobi_study import format_table, kept_steps, run_study, study_cases
from ppc_cosim.cosim.scenario import load_scenario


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
    assert fine.status == "ok" and fine.kept and fine.worst_margin > 0.05 and fine.rows == 24201
    assert kept_steps(rows) == {"PPC_STSMC": 5e-4}
    table = format_table(rows)
    assert (
        "failed at t = 12.032 s (joint 3" in table
        and "| PPC_STSMC | jacobi | 0.5 ms | paper defaults | kept" in table
    )

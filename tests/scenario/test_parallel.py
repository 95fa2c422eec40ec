"""Parallel runs (ppc-cosim paper --jobs): the same results as sequential runs."""

from __future__ import annotations

import pytest

from ppc_cosim.cosim.runner import run_jobs_parallel, run_plans
from ppc_cosim.cosim.scenario import load_scenario, plan_runs


@pytest.mark.filterwarnings("ignore::ppc_cosim.models.laws.GainConditionWarning")
def test_parallel_runs_equal_sequential_runs(write_scenario, paper_like_text, tmp_path):
    """Two controllers run in 2 spawned processes write byte-identical CSVs to a sequential run."""
    plans = []
    for controller in ("PPC_STSMC", "SMC"):
        path = write_scenario(paper_like_text(controller=controller, stop=0.3), name=f"{controller}.toml")
        plans += plan_runs(load_scenario(path))
    sequential = [
        run_plans([plan], tmp_path / f"seq{i}", show_progress=False)[0] for i, plan in enumerate(plans)
    ]
    jobs = [(plan, tmp_path / f"par{i}") for i, plan in enumerate(plans)]
    parallel = run_jobs_parallel(jobs, workers=2, show_progress=False)
    assert len(parallel) == len(sequential) == 2
    for seq, par in zip(sequential, parallel, strict=True):
        assert seq.ok and par.ok
        assert seq.csv.read_bytes() == par.csv.read_bytes()
        same = {k: repr(v) for k, v in seq.summary.items() if k != "wall_time_s"}  # repr: nan == nan
        assert same == {k: repr(v) for k, v in par.summary.items() if k != "wall_time_s"}


def test_parallel_runs_refuse_colliding_outputs(write_scenario, paper_like_text, tmp_path):
    """Two parallel runs that would write the same CSV are refused before anything runs."""
    from ppc_cosim.errors import PpcCosimError

    plan = plan_runs(load_scenario(write_scenario(paper_like_text(stop=0.01))))[0]
    with pytest.raises(PpcCosimError, match="same CSV"):
        run_jobs_parallel([(plan, tmp_path), (plan, tmp_path)], workers=2, show_progress=False)

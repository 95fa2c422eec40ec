"""Short studies on Dask: seeded studies repeat exactly (whatever the workers), an interrupted and
resumed study finishes the same trials as an uninterrupted one, the constraints decide feasibility,
and best.toml runs the best feasible gains."""

from __future__ import annotations

import itertools
import math

import pytest

from ppc_cosim.cosim.scenario import load_scenario, plan_runs
from ppc_cosim.cosim.sweep import dask_client
from ppc_cosim.cosim.tune import read_tune, run_tune
from ppc_cosim.errors import PpcCosimError


def _tune(path, out, client, **options):
    scenario = load_scenario(path)
    spec = read_tune(scenario)
    return run_tune(scenario, spec, out, client=client, show_progress=False, figures=False, **options)


@pytest.fixture
def reference(short_fair, tmp_path, tune_client, read_trials):
    """An uninterrupted 4-trial study of PPC_STSMC and SMC (batch 2), its trials.csv cells."""
    path = short_fair()
    result = _tune(path, tmp_path / "reference", tune_client)
    return path, result, read_trials(result.csv)


def test_a_seeded_study_repeats_exactly_on_another_cluster(reference, tmp_path, read_trials):
    """The same seed on a 1-worker cluster gives the same trials, values and metrics, cell for cell."""
    path, _, rows = reference
    with dask_client(workers=1) as single:
        again = _tune(path, tmp_path / "again", single)
    assert read_trials(again.csv) == rows
    assert [(r["controller"], r["trial"]) for r in rows] == [
        (c, str(t)) for c in ("PPC_STSMC", "SMC") for t in range(4)
    ]


def test_another_seed_gives_other_trials_but_the_same_trial_0(reference, tmp_path, tune_client, read_trials):
    """Seed 1 samples other gains from trial 1 on; trial 0 is the default gains in both."""
    path, _, rows = reference
    scenario = load_scenario(path)
    spec = read_tune(scenario)
    other = run_tune(
        scenario,
        spec.__class__(**{**spec.__dict__, "seed": 1}),
        tmp_path / "seed1",
        client=tune_client,
        show_progress=False,
        figures=False,
    )
    mine = read_trials(other.csv)
    assert mine[0] == rows[0] and mine[4] == rows[4]
    assert mine[1]["c01"] == "" and mine[1]["rho1"] != rows[1]["rho1"]


def test_an_interrupted_study_resumes_to_the_same_trials(reference, tmp_path, tune_client, read_trials):
    """Ctrl-C after 3 told trials keeps them; --resume runs only the rest and ends with the same table."""
    path, _, rows = reference
    out = tmp_path / "interrupted"
    count = itertools.count(1)

    def interrupt(record):
        if next(count) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _tune(path, out, tune_client, on_trial=interrupt)
    kept = read_trials(out / "trials.csv")
    done = [r for r in kept if r["status"] != "pending"]
    assert len(done) == 3
    unranked = [{k: v for k, v in r.items() if k != "best"} for r in rows]  # best: of the trials so far
    for r in done:
        twin = next(u for u in unranked if (u["controller"], u["trial"]) == (r["controller"], r["trial"]))
        assert {k: v for k, v in r.items() if k != "best"} == twin
    resumed = _tune(path, out, tune_client, resume=True)
    assert resumed.evaluated == 8 - 3
    assert read_trials(resumed.csv) == rows


def test_a_study_is_not_overwritten_and_resume_needs_the_same_table(
    reference, tmp_path, tune_client, short_fair
):
    """Without --resume an existing study is refused; --resume with another seed is refused too."""
    path, result, _ = reference
    out = result.csv.parent
    with pytest.raises(PpcCosimError, match="holds a study already"):
        _tune(path, out, tune_client)
    other = short_fair(edit=lambda d: d["tune"].update(seed=5), name="other.toml")
    with pytest.raises(PpcCosimError, match="another \\[tune\\] table"):
        _tune(other, out, tune_client, resume=True)


def _feasible(row, budget, bound):
    """Feasibility from the written numbers: completed, peak within budget, chattering within bound."""
    return row["status"] == "ok" and float(row["max_abs_tau"]) <= budget and float(row["chattering"]) <= bound


def test_the_constraints_decide_feasibility_and_the_best_trial(reference):
    """feasible = completed, peak <= trial 0 of PPC_STSMC's peak, chattering <= bound; best = least rms_ee."""
    _, result, rows = reference
    budget = float(
        next(r for r in rows if r["controller"] == "PPC_STSMC" and r["trial"] == "0")["max_abs_tau"]
    )
    assert result.limits.max_abs_tau == budget
    for row in rows:
        assert (row["feasible"] == "true") == _feasible(row, budget, 2.5e5)
        assert float(row["tau_budget"]) == budget
    for run in ("PPC_STSMC", "SMC"):
        feasible = [r for r in rows if r["controller"] == run and r["feasible"] == "true"]
        best = [r for r in rows if r["controller"] == run and r["best"] == "true"]
        if feasible:
            assert best == [min(feasible, key=lambda r: float(r["rms_ee"]))]
        else:
            assert best == []


def test_a_budget_nobody_meets_leaves_every_run_without_a_best(
    short_fair, tmp_path, tune_client, read_trials
):
    """With a 1 N m peak budget no trial is feasible, and best.toml keeps every default gain."""
    path = short_fair(trials=2, edit=lambda d: d["tune"]["constraints"].update(max_abs_tau=1.0))
    result = _tune(path, tmp_path / "tight", tune_client)
    rows = read_trials(result.csv)
    assert {r["feasible"] for r in rows} == {"false"} and all(float(r["max_abs_tau"]) > 1.0 for r in rows)
    assert result.best == {"PPC_STSMC": None, "SMC": None}
    assert "no feasible trial" in load_scenario(result.best_toml).description


def test_best_toml_runs_the_best_gains(short_fair, tmp_path, tune_client, read_trials):
    """With limits of 1e9 (N m, N m/s) every trial is feasible; best.toml's start values are the best trial's:
    SMC's c01 as sampled, K = factor x (4, 2.5, 8.5), the paper's phi_max kept for PPC_STSMC."""
    loose = {"max_abs_tau": 1.0e9, "chattering": 1.0e9}
    path = short_fair(trials=2, edit=lambda d: d["tune"]["constraints"].update(loose))
    result = _tune(path, tmp_path / "loose", tune_client)
    rows = read_trials(result.csv)
    assert {r["feasible"] for r in rows} == {"true"}
    smc = [r for r in rows if r["controller"] == "SMC"]
    best = min(smc, key=lambda r: float(r["rms_ee"]))
    assert [r["best"] for r in smc] == [str(r is best).lower() for r in smc]
    plans = {p.name: p for p in plan_runs(load_scenario(result.best_toml))}
    starts = {v.name: value for v, value in plans["SMC"].instances[2].start_values}
    assert starts["c01"] == float(best["c01"])
    factor = float(best["switching_gain.scale"])
    for i, k in enumerate((4.0, 2.5, 8.5), start=1):
        assert math.isclose(starts[f"switching_gain[{i}]"], k * factor, rel_tol=1e-12)
    ppc = {v.name: value for v, value in plans["PPC_STSMC"].instances[2].start_values}
    assert ppc["phi_max"] == 1.0e6 and plans["SMC"].experiment.stop == 0.3

"""Bad [tune] input is refused with one line naming the key, before anything runs."""

from __future__ import annotations

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.tune import check_tune, read_tune
from ppc_cosim.errors import ScenarioError


def _check(path):
    scenario = load_scenario(path)
    return check_tune(scenario, read_tune(scenario))


def _set(run: str, name: str, value):
    def edit(data):
        data["tune"]["parameters"][run][name] = value

    return edit


def test_the_shipped_scenario_checks_and_trial_0_is_the_default_gains(short_fair):
    """fair.toml's tables resolve; trial 0 is Table 3's rho1 = 50, a40 = 100 and the SMC's c01 = 5, K x 1."""
    runs = {r.tuned.run: r.defaults for r in _check(short_fair())}
    assert runs["PPC_STSMC"]["rho1"] == 50.0 and runs["PPC_STSMC"]["a40"] == 100.0
    assert runs["SMC"] == {"c01": 5.0, "switching_gain.scale": 1.0, "linear_gain": 0.0}


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (_set("SMC", "c1", {"low": 1.0, "high": 2.0}), ["tune.parameters.SMC.c1", "no variable 'c1'", "c01"]),
        (_set("SMC", "c01", {"low": 3.0, "high": 3.0}), ["tune.parameters.SMC.c01", "[3, 3] is empty"]),
        (
            _set("SMC", "c01", {"low": 0.0, "high": 9.0}),
            ["tune.parameters.SMC.c01.low", "SMC refuses c01 = 0"],
        ),
        (_set("SMC", "c01", {"low": 6.0, "high": 9.0}), ["the default 5 is outside [6, 9]"]),
        (_set("SMC", "switching_gain", {"low": 1.0, "high": 9.0}), ["different defaults", "apply = 'scale'"]),
        (_set("SMC", "c01", {"low": -1.0, "high": 9.0, "log": True}), ["on a log scale"]),
        (
            lambda d: d["tune"].update(objectives=["rms"]),
            ["tune.objectives[0]", "'rms' is not a summary metric"],
        ),
        (lambda d: d["tune"].update(trials=0), ["tune.trials", "an integer >= 1"]),
        (lambda d: d["tune"]["constraints"].update(max_abs_tau="PPC"), ["names no tuned run"]),
        (lambda d: d["metrics"].update(window=[0.1, 0.5]), ["not the metrics window [0.1, 0.5] s"]),
    ],
)
def test_bad_input_is_one_line_naming_the_key(short_fair, edit, words):
    """Each malformed table raises a one-line ScenarioError with the key and what was expected."""
    with pytest.raises(ScenarioError) as caught:
        _check(short_fair(edit=edit))
    message = str(caught.value)
    assert "\n" not in message and "expected" in message
    for word in words:
        assert word in message


def test_an_exponent_bound_outside_the_open_interval_is_refused_as_the_fmu_would(short_fair):
    """TSMC's kappa11 must lie in (0, 1): high = 1 is refused, naming the FMU's own range."""

    def edit(data):
        _set("TSMC", "kappa11", {"low": 0.5, "high": 1.0})(data)
        data["tune"]["constraints"]["max_abs_tau"] = "SMC"

    path = short_fair(runs=("SMC", "TSMC"), edit=edit)
    with pytest.raises(ScenarioError, match=r"high: TSMC refuses kappa11 = 1: .*open interval \(0, 1\)"):
        _check(path)


def test_the_command_refuses_zero_trials_before_starting_anything(short_fair, tmp_path, capsys):
    """ppc-cosim tune --trials 0 exits 1 with one line on stderr and writes nothing."""
    out = tmp_path / "out"
    assert main(["tune", str(short_fair()), "--out", str(out), "--trials", "0"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ppc-cosim tune: error: --trials 0: expected at least 1 trial per controller"]
    assert not out.exists()


def test_a_scenario_without_a_tune_table_is_refused(short_fair):
    """read_tune names the missing [tune] table."""
    path = short_fair(edit=lambda d: d.pop("tune"))
    with pytest.raises(ScenarioError, match=r"tune: missing; expected a \[tune\] table"):
        read_tune(load_scenario(path))

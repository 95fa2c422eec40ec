"""Every foreign CSV style of data/ (README.md there names the tool and the source) against ppc-cosim's.

Each sample holds the same 41 samples as data/ppc_cosim.csv, written with its tool's names and
number format, so the expected pairs are written out here by hand and the largest difference is
bounded by the format's rounding: FMPy's %.16g keeps 16 digits (5e-16 relative, and its times,
rounded too, move the interpolation by about 1e-18 s: 5e-15 allowed), the cross-check sample's
%.17g all of them, OMSimulator's %.12g 12, libcosim's std::ostream 6 significant digits, Ecos'
std::to_string 6 decimals.
"""

from __future__ import annotations

import csv

import pytest

from .conftest import DATA

Q = ["q[1]", "q[2]", "q[3]"]
DQ = ["dq[1]", "dq[2]", "dq[3]"]
TAU = ["tau[1]", "tau[2]", "tau[3]"]


def _plant(names, prefix=""):
    return {f"{prefix}{n}": f"plant.{n}" for n in names}


def _controller(names, prefix=""):
    return {f"{prefix}{n}": f"controller.{n}" for n in names}


# sample -> (expected {compared name: reference name}, extra options, the format's bound on |b - a|)
SAMPLES = {
    "fmpy_Manipulator.csv": (_plant(Q + DQ), [], ("rel", 5e-15)),
    "omsimulator.csv": (
        {**_plant(Q + DQ, "model.root.plant."), **_controller(TAU, "model.root.controller.")},
        [],
        ("rel", 5e-12),
    ),
    "plant_20240101_120000_000001.csv": (_plant(Q + DQ), [], ("rel", 5e-6)),
    "controller_20240101_120000_000001.csv": (_controller(TAU), [], ("rel", 5e-6)),
    # std::to_string writes six decimals: half a unit of the sixth is 5e-7, hence --atol 1e-6
    "ecos.csv": (
        {**_plant(Q + DQ, "plant::"), **_controller(TAU, "controller::")},
        ["--atol", "1e-6"],
        ("abs", 5e-7),
    ),
    "simulink_sdi.csv": ({**_plant(Q), **_controller(TAU)}, [], None),
    "Manipulator_out.csv": (_plant(Q), [], ("abs", 0.0)),
}


def _table(path):
    with path.open(newline="") as stream:
        return list(csv.DictReader(stream))


@pytest.mark.parametrize("sample", sorted(SAMPLES))
def test_a_foreign_sample_is_matched_and_agrees(sample, cli, tmp_path):
    """The sample's signals pair with ppc-cosim's names as expected and agree within the format's rounding."""
    expected, options, bound = SAMPLES[sample]
    table = tmp_path / "table.csv"
    outcome = cli("compare", DATA / "ppc_cosim.csv", DATA / sample, "--csv", table, *options)
    assert outcome.code == 0, outcome.out + outcome.err
    rows = _table(table)
    assert {r["compared_signal"]: r["signal"] for r in rows} == expected
    assert all(r["verdict"] == "ok" and r["samples"] == "41" for r in rows)
    if bound:
        kind, limit = bound
        column = "max_rel_diff" if kind == "rel" else "max_abs_diff"
        worst = max(float(r[column] or 0.0) for r in rows)
        assert worst <= limit * (1 + 1e-9) + 1e-300


def test_libcosim_sample_sets_aside_its_step_counter_and_string_parameter(cli):
    """StepCount and the string parameter are listed as not compared; the plant's tau inputs are unmatched."""
    outcome = cli("compare", DATA / "ppc_cosim.csv", DATA / "plant_20240101_120000_000001.csv")
    assert "StepCount (step counter)" in outcome.out
    assert "integrator [20 string parameter] (text)" in outcome.out
    assert "only in the reference: controller.tau[1], controller.tau[2], controller.tau[3]" in outcome.out
    assert "plant_20240101_120000_000001.csv: tau[1], tau[2], tau[3]" in outcome.out


def test_the_instance_from_a_libcosim_file_name_keeps_a_controller_input_off_the_plant_output(cli):
    """q[1] of controller_*.csv is the controller's input, not plant.q[1]: it stays unmatched."""
    outcome = cli("compare", DATA / "ppc_cosim.csv", DATA / "controller_20240101_120000_000001.csv")
    assert "controller_20240101_120000_000001.csv: q[1], q[2], q[3]" in outcome.out
    assert "tau[1] [0 real output] -> controller.tau[1]  (instance from the file name)" in outcome.out


def test_ecos_sample_fails_at_the_default_atol_because_of_its_six_decimals(cli):
    """At atol 1e-9, dq[2] = -0.0205... written with six decimals is off by 2.2e-7 > 1e-9 + 1e-5 |dq[2]|."""
    outcome = cli("compare", DATA / "ppc_cosim.csv", DATA / "ecos.csv", "--signals", "plant.dq[2]")
    assert outcome.code == 1
    assert "1 outside: plant.dq[2] (from t = 0.000 s)" in outcome.out


def test_simulink_sample_second_time_column_is_a_coarser_grid_compared_with_a_tube(cli, tmp_path):
    """tau (timed by the second time column, 2 ms) is interpolated with a 2 ms tube; q is point by point."""
    table = tmp_path / "table.csv"
    outcome = cli("compare", DATA / "ppc_cosim.csv", DATA / "simulink_sdi.csv", "--csv", table)
    assert "different time grids (median steps 0.001 s and 0.002 s)" in outcome.out
    assert "identical time grids, compared point by point" in outcome.out
    tubes = {r["signal"]: float(r["tube_s"]) for r in _table(table)}
    assert tubes == {
        **dict.fromkeys(_plant(Q).values(), 0.0),
        **dict.fromkeys(_controller(TAU).values(), 0.002),
    }


def test_cross_check_sample_repeated_time_is_reported_as_an_event(cli):
    """The repeated t = 0.02 s row is counted as one repeated time point, and the grids as different."""
    outcome = cli("compare", DATA / "ppc_cosim.csv", DATA / "Manipulator_out.csv")
    assert "repeated time points (events): 0 and 1" in outcome.out

"""The scenario format: every mistake is a one-line ScenarioError naming the file, the key and
what was expected, raised before any FMU runs."""

from __future__ import annotations

import contextlib
import io

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.scenario import load_scenario, plan_runs
from ppc_cosim.errors import ScenarioError


@pytest.fixture
def base(tiny_dir, tiny_scenario_text) -> str:
    """The valid base of the error cases: TinyGain and TinyIntegrator (x0 = 1) in a loop, 0.1 s, no name."""
    return tiny_scenario_text(tiny_dir, name=None, gain={}, integrator={"x0": 1.0})


def _variant(base: str, old: str, new: str) -> str:
    assert old in base, old
    return base.replace(old, new, 1)


# (id, replaced text, replacement, [substrings the message must contain])
CASES = [
    ("toml syntax", "stop = 0.1", "stop = = 0.1", ["not valid TOML"]),
    (
        "unknown top-level key",
        "[experiment]",
        "colour = 1\n[experiment]",
        ["colour", "unknown key", "expected one of"],
    ),
    (
        "unknown experiment key",
        "step = 0.01",
        "stepsize = 0.01",
        ["experiment.stepsize", "did you mean 'step'"],
    ),
    ("missing stop", "stop = 0.1\n", "", ["experiment.stop", "missing", "expected a number of seconds"]),
    (
        "stop not a number",
        "stop = 0.1",
        'stop = "0.1"',
        ["experiment.stop", "the string '0.1'", "a finite number"],
    ),
    (
        "step not dividing",
        "stop = 0.1",
        "stop = 0.105",
        ["not a whole number of steps", "expected a multiple"],
    ),
    ("negative step", "step = 0.01", "step = -0.01", ["step = -0.01", "expected a communication step > 0"]),
    (
        "unknown instance key",
        'fmu = "{tiny}/TinyGain.fmu"',
        'fmu = "{tiny}/TinyGain.fmu"\nparameters = {{}}',
        ["instances.gain.parameters", "expected one of fmu, start"],
    ),
    ("instance without fmu", 'fmu = "{tiny}/TinyGain.fmu"', "", ["instances.gain.fmu", "missing"]),
    (
        "missing fmu file",
        "TinyGain.fmu",
        "NoSuch.fmu",
        ["instances.gain.fmu", "NoSuch.fmu", "no such FMU file"],
    ),
    (
        "unknown instance in connection",
        'from = "integrator.x"',
        'from = "plant.x"',
        ["connections[0].from", "unknown instance 'plant'", "expected one of gain, integrator"],
    ),
    (
        "connection without variable",
        'from = "integrator.x"',
        'from = "integrator"',
        ["connections[0].from", "has no variable", "'instance.variable'"],
    ),
    (
        "unknown connection key",
        'to = "gain.x"',
        'to = "gain.x"\nvia = "bus"',
        ["connections[0].via", "unknown key", "expected one of from, to"],
    ),
    (
        "unknown variable",
        'from = "integrator.x"',
        'from = "integrator.xx"',
        ["connections[0].from", "no variable 'xx' in TinyIntegrator.fmu", "close: x"],
    ),
    (
        "input to input",
        'from = "integrator.x"',
        'from = "integrator.u"',
        ["connections[0].from", "integrator.u is an input", "expected an output"],
    ),
    (
        "parameter as target",
        'to = "gain.x"',
        'to = "gain.k"',
        ["connections[0].to", "gain.k is a parameter", "expected an input"],
    ),
    (
        "output as target",
        'to = "integrator.u"',
        'to = "integrator.t_seen"',
        ["connections[1].to", "integrator.t_seen is an output", "expected an input"],
    ),
    (
        "type mismatch",
        'to = "integrator.u"',
        'to = "integrator.u"\n[[connections]]\nfrom = "gain.y"\nto = "integrator.mode_in"',
        ["connections[2]", "gain.y is Real, integrator.mode_in is Integer", "the same type on both sides"],
    ),
    (
        "input fed twice",
        'to = "integrator.u"',
        'to = "integrator.u"\n[[connections]]\nfrom = "integrator.x"\nto = "integrator.u"',
        ["connections[2]", "integrator.u is already fed by connections[1]", "one source per input"],
    ),
    (
        "start value of an unknown variable",
        "x0 = 1.0",
        "x00 = 1.0",
        ["instances.integrator.start.x00", "no variable 'x00'", "close: x0"],
    ),
    (
        "start value of the wrong type (string for Real)",
        "x0 = 1.0",
        'x0 = "one"',
        ["instances.integrator.start.x0", "x0 is Real, the value is the string 'one'", "expected a number"],
    ),
    (
        "start value of the wrong type (float for Integer)",
        "x0 = 1.0",
        "fail_mode = 1.5",
        ["instances.integrator.start.fail_mode", "is Integer", "expected an integer"],
    ),
    (
        "start value of the wrong type (number for Boolean)",
        "x0 = 1.0",
        "flag = 1",
        ["instances.integrator.start.flag", "is Boolean", "expected a boolean"],
    ),
    (
        "start value of the wrong type (bool for String)",
        "x0 = 1.0",
        "label = true",
        ["instances.integrator.start.label", "is String", "expected a string"],
    ),
    (
        "start value on an output",
        "x0 = 1.0",
        "x = 1.0",
        ["instances.integrator.start.x", "integrator.x is an output", "expected a parameter or an input"],
    ),
    (
        "start value on a connected input",
        "x0 = 1.0",
        "u = 1.0",
        ["instances.integrator.start.u", "also fed by connections[1]", "only for an unconnected input"],
    ),
    (
        "start value nested table",
        "x0 = 1.0",
        "x0 = {{ a = 1 }}",
        ["instances.integrator.start.x0", "holds a table", "expected a number, boolean, string"],
    ),
    (
        "unknown master algorithm",
        "[experiment]",
        'master = "newton"\n[experiment]',
        ["master", "the string 'newton'", "'gauss-seidel', 'jacobi'"],
    ),
    (
        "unknown instance in order",
        "[experiment]",
        '[master]\norder = ["gain", "plant"]\n[experiment]',
        ["master.order[1]", "unknown instance 'plant'"],
    ),
    (
        "order lacks an instance",
        "[experiment]",
        '[master]\norder = ["gain"]\n[experiment]',
        ["master.order", "lacks integrator", "every instance exactly once"],
    ),
    (
        "record of an unknown instance",
        "[experiment]",
        '[record]\nplant = ["q"]\n[experiment]',
        ["record.plant", "unknown instance"],
    ),
    (
        "record of a parameter",
        "[experiment]",
        '[record]\nintegrator = ["x0"]\n[experiment]',
        ["record.integrator[0]", "integrator.x0 is a parameter", "a Real output or input"],
    ),
    (
        "metrics role of an unknown instance",
        "[experiment]",
        '[metrics]\nplant = "robot"\n[experiment]',
        ["metrics.plant", "unknown instance 'robot'"],
    ),
    (
        "two instances with lists of FMUs",
        'fmu = "{tiny}/TinyIntegrator.fmu"',
        'fmu = ["{tiny}/TinyIntegrator.fmu", "{tiny}/TinyGain.fmu"]',
        ["instances.integrator.fmu", "a second list of FMUs"],
    ),
]


def _instance_lists(text: str, tiny) -> str:
    """Give the gain a list of FMUs too (for the 'two lists' case)."""
    return text.replace(
        f'fmu = "{tiny}/TinyGain.fmu"', f'fmu = ["{tiny}/TinyGain.fmu", "{tiny}/TinyGain2.fmu"]'
    )


@pytest.mark.parametrize(("case", "old", "new", "expected"), CASES, ids=[c[0] for c in CASES])
def test_scenario_error_names_file_key_and_expectation(
    base, tiny_dir, write_scenario, case, old, new, expected
):
    """A malformed scenario raises one ScenarioError naming the file, the key and the expectation."""
    text = _variant(base, old.format(tiny=tiny_dir), new.format(tiny=tiny_dir))
    if case == "two instances with lists of FMUs":
        text = _instance_lists(text, tiny_dir)
    path = write_scenario(text)
    with pytest.raises(ScenarioError) as info:
        plan_runs(load_scenario(path))
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    for part in expected:
        assert part in message, f"{part!r} not in {message!r}"


def test_valid_base_scenario_plans(base, write_scenario):
    """The unmodified base scenario of the error cases is valid (so each case fails for its own reason)."""
    plans = plan_runs(load_scenario(write_scenario(base)))
    assert [p.name for p in plans] == ["scenario"]
    assert plans[0].column_names == ["time", "gain.y", "integrator.x", "integrator.t_seen"]


def test_missing_scenario_file(tmp_path):
    """A scenario path that does not exist is a one-line error naming it."""
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.toml")


def test_cli_error_is_one_line_and_nothing_runs(base, tiny_dir, write_scenario, tmp_path, capsys):
    """A scenario whose second run names a missing FMU fails in the CLI before the first run starts."""
    text = base.replace(
        f'fmu = "{tiny_dir}/TinyGain.fmu"', f'fmu = ["{tiny_dir}/TinyGain.fmu", "{tiny_dir}/Missing.fmu"]'
    )
    out = tmp_path / "out"
    code = main(["run", str(write_scenario(text)), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert "instances.gain.fmu" in lines[0] and "Missing.fmu" in lines[0]
    assert not out.exists()


def test_cli_override_of_an_unknown_master_is_rejected(base, write_scenario):
    """--master accepts only the two algorithms (argparse rejects anything else with exit 2)."""
    with contextlib.redirect_stderr(io.StringIO()), pytest.raises(SystemExit) as info:
        main(["run", str(write_scenario(base)), "--master", "newton"])
    assert info.value.code == 2


def test_vector_names_expand_and_broadcast(fmu_dir, write_scenario, paper_scenario_text):
    """A base name means name[1..n]; a scalar start value is broadcast, a list must have n values."""

    def text(viscous: list[float]) -> str:
        start = {"integrator": "euler", "substeps": 1, "coulomb": 0.0, "viscous": viscous}
        return paper_scenario_text(fmu_dir, "PPC_STSMC", plant_start=start)

    (plan,) = plan_runs(load_scenario(write_scenario(text([1.0, 2.0, 3.0]))))
    plant = plan.instances[0]
    starts = {var.name: value for var, value in plant.start_values}
    assert starts["coulomb[1]"] == starts["coulomb[3]"] == 0.0
    assert [starts[f"viscous[{i}]"] for i in (1, 2, 3)] == [1.0, 2.0, 3.0]
    assert [v.name for v in plan.instances[2].inputs][:3] == ["q[1]", "q[2]", "q[3]"]
    with pytest.raises(ScenarioError, match=r"instances\.plant\.start\.viscous: 2 value\(s\) for 3 element"):
        plan_runs(load_scenario(write_scenario(text([1.0, 2.0]), "bad.toml")))

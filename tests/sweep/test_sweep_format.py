"""The [sweep] table: every mistake is a one-line ScenarioError naming the file, the key and what
was expected, raised before anything runs; and what a valid table resolves to."""

from __future__ import annotations

import contextlib
import io

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.scenario import load_scenario, plan_sweep
from ppc_cosim.errors import ScenarioError

GRID = '[sweep]\n[sweep.parameters]\n"integrator.x0" = { values = [0.5, 1.0] }\n'
MC = '[sweep]\nmode = "monte-carlo"\nsamples = 2\n[sweep.parameters]\n'


def tiny(fmus, sweep: str = GRID, integrator_start: str = "") -> str:
    """The TinyGain/TinyIntegrator loop with the given [sweep] table (flush-left TOML)."""
    start = f"start = {{ {integrator_start} }}\n" if integrator_start else ""
    return (
        'name = "sweep"\n[experiment]\nstop = 0.1\nstep = 0.01\n'
        f'[instances.gain]\nfmu = "{fmus / "TinyGain.fmu"}"\n'
        f'[instances.integrator]\nfmu = "{fmus / "TinyIntegrator.fmu"}"\n{start}'
        '[[connections]]\nfrom = "integrator.x"\nto = "gain.x"\n'
        '[[connections]]\nfrom = "gain.y"\nto = "integrator.u"\n' + sweep
    )


def _parameter(line: str, head: str = "[sweep]\n[sweep.parameters]\n") -> str:
    return head + line + "\n"


X0 = '"integrator.x0" = '

# (id, [sweep] table, [substrings the message must contain]); stage 1 (load_scenario)
FILE_CASES = [
    ("unknown sweep key", '[sweep]\nmodes = "grid"\n', ["sweep.modes", "did you mean 'mode'"]),
    (
        "unknown mode",
        '[sweep]\nmode = "random"\n',
        ["sweep.mode", "the string 'random'", "one of 'grid', 'monte-carlo'"],
    ),
    (
        "parameters not a table",
        "[sweep]\nparameters = 1\n",
        ["sweep.parameters", "is the number 1", "expected a table"],
    ),
    ("no parameters", "[sweep]\n", ["sweep.parameters", "missing", "[sweep.parameters] table"]),
    (
        "empty parameters",
        "[sweep]\n[sweep.parameters]\n",
        ["sweep.parameters", "is empty", "at least one swept start value"],
    ),
    (
        "unknown instance",
        _parameter('"plant.x0" = { values = [1.0] }'),
        ["sweep.parameters.plant.x0", "unknown instance 'plant'", "one of gain, integrator"],
    ),
    (
        "no variable",
        _parameter('"integrator" = { values = [1.0] }'),
        ["sweep.parameters.integrator", "has no variable", "'instance.variable'"],
    ),
    (
        "parameter not a table",
        _parameter(X0 + "[0.5, 1.0]"),
        ["sweep.parameters.integrator.x0", "is a list of 2 item(s)", "expected a table"],
    ),
    (
        "unknown parameter key",
        _parameter(X0 + "{ value = [0.5, 1.0] }"),
        ["sweep.parameters.integrator.x0.value", "did you mean 'values'"],
    ),
    (
        "values and linspace",
        _parameter(X0 + "{ values = [0.5], linspace = [0, 1, 3] }"),
        ["sweep.parameters.integrator.x0", "has values and linspace", "exactly one of values, linspace"],
    ),
    (
        "no values",
        _parameter(X0 + '{ apply = "value" }'),
        ["sweep.parameters.integrator.x0", "has none of values", "exactly one of values, linspace"],
    ),
    (
        "distribution in a grid",
        _parameter(X0 + "{ uniform = [0.5, 1.0] }"),
        ["sweep.parameters.integrator.x0", "has uniform (mode = 'grid')", "exactly one of values, linspace"],
    ),
    (
        "linspace in Monte Carlo",
        _parameter(X0 + "{ linspace = [0, 1, 3] }", MC),
        [
            "sweep.parameters.integrator.x0",
            "(mode = 'monte-carlo')",
            "exactly one of uniform, normal, values",
        ],
    ),
    (
        "empty values",
        _parameter(X0 + "{ values = [] }"),
        ["sweep.parameters.integrator.x0.values", "is a list of 0 item(s)", "a non-empty list of values"],
    ),
    (
        "table as a value",
        _parameter(X0 + "{ values = [0.5, { a = 1 }] }"),
        ["sweep.parameters.integrator.x0.values[1]", "is a table", "a number, boolean, string or a list"],
    ),
    (
        "string in a vector value",
        _parameter(X0 + '{ values = [[0.5, "a"]] }'),
        ["sweep.parameters.integrator.x0.values[0][1]", "the string 'a'", "expected a number"],
    ),
    (
        "linspace count",
        _parameter(X0 + "{ linspace = [0.0, 1.0, 1.5] }"),
        ["sweep.parameters.integrator.x0.linspace[2]", "the number 1.5", "an integer >= 2"],
    ),
    (
        "linspace shape",
        _parameter(X0 + "{ linspace = [0.0, 1.0] }"),
        ["sweep.parameters.integrator.x0.linspace", "[start, stop, count]"],
    ),
    (
        "unknown apply",
        _parameter(X0 + '{ apply = "add", values = [1.0] }'),
        ["sweep.parameters.integrator.x0.apply", "the string 'add'", "one of 'value', 'scale'"],
    ),
    (
        "samples in a grid",
        GRID.replace("[sweep]\n", "[sweep]\nsamples = 10\n"),
        ["sweep.samples", "only for a Monte Carlo sweep", "mode = 'monte-carlo'"],
    ),
    (
        "monte carlo without samples",
        _parameter(X0 + "{ uniform = [0.0, 1.0] }", '[sweep]\nmode = "monte-carlo"\n[sweep.parameters]\n'),
        ["sweep.samples", "missing", "the number of Monte Carlo samples"],
    ),
    (
        "zero samples",
        _parameter(X0 + "{ uniform = [0.0, 1.0] }", MC.replace("samples = 2", "samples = 0")),
        ["sweep.samples", "the number 0", "an integer >= 1"],
    ),
    (
        "negative seed",
        _parameter(X0 + "{ uniform = [0.0, 1.0] }", MC.replace("samples = 2", "samples = 2\nseed = -1")),
        ["sweep.seed", "the number -1", "an integer >= 0"],
    ),
    (
        "empty uniform",
        _parameter(X0 + "{ uniform = [2.0, 1.0] }", MC),
        ["sweep.parameters.integrator.x0.uniform", "[2, 1] is empty", "low < high"],
    ),
    (
        "normal without spread",
        _parameter(X0 + "{ normal = [1.0, 0.0] }", MC),
        ["sweep.parameters.integrator.x0.normal[1]", "is 0", "a standard deviation > 0"],
    ),
    (
        "unknown run",
        GRID.replace("[sweep]\n", '[sweep]\nruns = ["SMC"]\n'),
        ["sweep.runs[0]", "unknown run 'SMC'", "one of the scenario's runs: sweep"],
    ),
    (
        "label clash",
        _parameter(X0 + '{ values = [0.5], label = "status" }'),
        ["sweep.parameters.integrator.x0.label", "'status' is a column of sweep.csv", "a distinct column"],
    ),
]


@pytest.mark.parametrize("case", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_sweep_table_mistakes_are_one_line_errors(case, test_fmus, write_scenario):
    """Each structural mistake in [sweep] is one error line naming the file, the key and the expectation."""
    path = write_scenario(tiny(test_fmus, case[1]))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    for piece in case[2]:
        assert piece in message, (piece, message)


# stage 2 (plan_sweep, against the FMUs): (id, parameter line, [substrings])
FMU_CASES = [
    (
        "unknown variable",
        '"integrator.x00" = { values = [1.0] }',
        ["sweep.parameters.integrator.x00", "no variable 'x00' in TinyIntegrator.fmu", "close: x0"],
    ),
    (
        "an output",
        '"integrator.x" = { values = [1.0] }',
        ["sweep.parameters.integrator.x", "integrator.x is an output", "a parameter or an input"],
    ),
    (
        "a connected input",
        '"integrator.u" = { values = [1.0] }',
        ["sweep.parameters.integrator.u", "is fed by a connection", "an unconnected input"],
    ),
    (
        "float for an Integer",
        '"integrator.fail_mode" = { values = [0, 1.5] }',
        [
            "sweep.parameters.integrator.fail_mode.values[1]",
            "is Integer, the value is the number 1.5",
            "an integer",
        ],
    ),
    (
        "string for a Real",
        '"integrator.x0" = { values = ["one"] }',
        ["sweep.parameters.integrator.x0.values[0]", "is Real, the value is the string 'one'", "a number"],
    ),
    (
        "number for a Boolean",
        '"integrator.flag" = { values = [1] }',
        ["sweep.parameters.integrator.flag.values[0]", "is Boolean", "a boolean"],
    ),
    (
        "scale of an Integer",
        '"integrator.count" = { apply = "scale", values = [2.0] }',
        [
            "sweep.parameters.integrator.count",
            "integrator.count is Integer",
            "a Real variable (for apply = 'scale')",
        ],
    ),
    (
        "linspace of a String",
        '"integrator.label" = { linspace = [0.0, 1.0, 2] }',
        ["sweep.parameters.integrator.label", "integrator.label is String", "a Real variable (for linspace)"],
    ),
]


@pytest.mark.parametrize("case", FMU_CASES, ids=[c[0] for c in FMU_CASES])
def test_sweep_variables_are_checked_against_the_fmus(case, test_fmus, write_scenario):
    """A swept variable that does not exist, takes no start value or has a wrong value is a one-line error."""
    scenario = load_scenario(write_scenario(tiny(test_fmus, _parameter(case[1]))))
    with pytest.raises(ScenarioError) as caught:
        plan_sweep(scenario)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{scenario.path}: ")
    for piece in case[2]:
        assert piece in message, (piece, message)


# against the paper's FMUs (vector variables, a variable only one controller has)
PAPER_CASES = [
    (
        "vector of the wrong size",
        '"plant.q0" = { values = [[0.1, 0.2]] }',
        ["sweep.parameters.plant.q0.values[0]", "2 value(s) for 3 element(s) of plant.q0", "3 values"],
    ),
    (
        "element swept twice",
        '"plant.q0" = { values = [0.1] }\n"plant.q0[2]" = { values = [0.1] }',
        ["sweep.parameters.plant.q0[2]", "plant.q0[2] is also swept by sweep.parameters.plant.q0", "once"],
    ),
    (
        "variable of one controller only",
        '"controller.switching_gain" = { apply = "scale", values = [2.0] }',
        [
            "sweep.parameters.controller.switching_gain",
            "no variable 'switching_gain' in PPC_STSMC.fmu (run PPC_STSMC)",
            "sweep.runs lists the runs to sweep",
        ],
    ),
    (
        "normal on an Integer",
        '"plant.substeps" = { normal = [2.0, 1.0] }',
        ["sweep.parameters.plant.substeps", "plant.substeps is Integer", "a Real variable (for normal)"],
        "monte-carlo",
    ),
]


@pytest.mark.parametrize("case", PAPER_CASES, ids=[c[0] for c in PAPER_CASES])
def test_sweep_of_vector_and_per_run_variables_is_checked(case, paper_loop_text, write_scenario):
    """Vector sizes, overlapping elements and a variable missing from one run's FMU are one-line errors."""
    mode = 'mode = "monte-carlo"\nsamples = 2\n' if len(case) > 3 else ""
    text = paper_loop_text() + f"\n[sweep]\n{mode}[sweep.parameters]\n{case[1]}\n"
    scenario = load_scenario(write_scenario(text))
    with pytest.raises(ScenarioError) as caught:
        plan_sweep(scenario)
    message = str(caught.value)
    assert "\n" not in message
    for piece in case[2]:
        assert piece in message, (piece, message)


def test_a_sweep_resolves_to_start_values_of_every_run(paper_loop_text, write_scenario):
    """Grid order, scaled defaults, a vector value, sweep.runs and the run names of every point."""
    text = (
        paper_loop_text(controllers=("PPC_STSMC", "SMC", "TSMC"))
        + """
        [sweep]
        runs = ["SMC", "TSMC"]
        [sweep.parameters]
        "plant.disturbance_amplitude" = { apply = "scale", values = [0.5, 2.0] }
        "plant.dq0" = { values = [0.0, [0.1, 0.2, 0.3]] }
        "controller.switching_gain" = { apply = "scale", values = [3.0] }
    """
    )
    scenario = load_scenario(write_scenario(text))
    runs = plan_sweep(scenario)
    assert [(r.point, r.run, r.plan.name) for r in runs[:4]] == [
        (0, "SMC", "SMC_p00"),
        (0, "TSMC", "TSMC_p00"),
        (1, "SMC", "SMC_p01"),
        (1, "TSMC", "TSMC_p01"),
    ]
    assert [r.values for r in runs[::2]] == [
        (0.5, 0.0, 3.0),
        (0.5, (0.1, 0.2, 0.3), 3.0),
        (2.0, 0.0, 3.0),
        (2.0, (0.1, 0.2, 0.3), 3.0),
    ]
    plant = {v.name: x for v, x in runs[2].plan.instances[0].start_values}
    assert plant["integrator"] == "euler" and plant["substeps"] == 1
    assert [plant[f"disturbance_amplitude[{i}]"] for i in (1, 2, 3)] == [2.0, 2.5, 3.0]
    assert [plant[f"dq0[{i}]"] for i in (1, 2, 3)] == [0.1, 0.2, 0.3]
    controller = {v.name: x for v, x in runs[2].plan.instances[2].start_values}
    # 3 x the baselines' default K = (4.0, 2.5, 8.5) rad/s^2 (docs/controllers.md)
    assert [controller[f"switching_gain[{i}]"] for i in (1, 2, 3)] == [12.0, 7.5, 25.5]


def test_scale_multiplies_the_scenarios_own_start_value(test_fmus, write_scenario):
    """apply = "scale" scales the scenario's start value when it sets one (x0 = 1.5 here), else the FMU's."""
    sweep = _parameter(X0 + '{ apply = "scale", values = [2.0] }')
    (run,) = plan_sweep(load_scenario(write_scenario(tiny(test_fmus, sweep, "x0 = 1.5"))))
    assert {v.name: x for v, x in run.plan.instances[1].start_values} == {"x0": 3.0}
    (run,) = plan_sweep(load_scenario(write_scenario(tiny(test_fmus, sweep))))
    assert {v.name: x for v, x in run.plan.instances[1].start_values} == {"x0": 2.0}, "the FMU's x0 is 1"


def test_monte_carlo_points_are_seeded_and_grow_by_appending(test_fmus, write_scenario):
    """The same seed gives the same draws, another seed others, and more samples keep the first ones."""

    def points(samples: int, seed: int):
        head = f'[sweep]\nmode = "monte-carlo"\nsamples = {samples}\nseed = {seed}\n[sweep.parameters]\n'
        sweep = _parameter(
            '"gain.k" = { values = [1.0, 2.0, 3.0] }\n' + X0 + "{ uniform = [0.0, 1.0] }", head
        )
        return load_scenario(write_scenario(tiny(test_fmus, sweep))).sweep.points()

    first = points(4, 7)
    assert first == points(4, 7)
    assert first != points(4, 8)
    assert points(6, 7)[:4] == first
    assert all(k in (1.0, 2.0, 3.0) and 0.0 <= x0 < 1.0 for k, x0 in first)


def test_sweep_command_reports_a_bad_table_in_one_line_before_running(test_fmus, write_scenario, tmp_path):
    """ppc-cosim sweep with a bad [sweep] exits 1 with one stderr line and writes nothing."""
    path = write_scenario(tiny(test_fmus, _parameter(FMU_CASES[0][1])))
    out = tmp_path / "out"
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        code = main(["sweep", str(path), "--out", str(out), "--workers", "1"])
    assert code == 1
    lines = stderr.getvalue().strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ppc-cosim sweep: error: ")
    assert "no variable 'x00'" in lines[0]
    assert not out.exists()


def test_a_scenario_without_sweep_table_is_refused_by_the_sweep_command(test_fmus, write_scenario, tmp_path):
    """ppc-cosim sweep on a scenario without [sweep] says so in one line and exits 1."""
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        code = main(["sweep", str(write_scenario(tiny(test_fmus, ""))), "--out", str(tmp_path / "out")])
    assert code == 1
    assert "sweep: missing; expected a [sweep] table" in stderr.getvalue()

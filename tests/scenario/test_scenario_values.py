"""Every value of a scenario is checked against its type, range and size before the first FMU is
instantiated (issue 12, item 7), and an FMU refusing a start value is reported with the scenario file
and the key that set it (item 8)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.runner import execute, run_scenario
from ppc_cosim.cosim.scenario import load_scenario, plan_runs, plan_sweep
from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.errors import ScenarioError


def tiny(fmus: Path, start: str = "x0 = 1.0", extra: str = "") -> str:
    """TinyGain feeding TinyIntegrator (its start table ``start``), 10 steps of 0.01 s, then ``extra``."""
    return (
        'name = "tiny"\n[experiment]\nstop = 0.1\nstep = 0.01\n'
        f'[instances.gain]\nfmu = "{fmus / "TinyGain.fmu"}"\n'
        f'[instances.integrator]\nfmu = "{fmus / "TinyIntegrator.fmu"}"\nstart = {{ {start} }}\n'
        '[[connections]]\nfrom = "integrator.x"\nto = "gain.x"\n'
        '[[connections]]\nfrom = "gain.y"\nto = "integrator.u"\n' + extra
    )


def _error(path: Path, *parts: str, sweep: bool = False) -> str:
    """The one-line ScenarioError of planning ``path`` (its runs, or its sweep), holding every part."""
    with pytest.raises(ScenarioError) as info:
        scenario = load_scenario(path)
        plan_sweep(scenario) if sweep else plan_runs(scenario)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path)), message
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"
    return message


# --- start values: type and range -------------------------------------------------------------
@pytest.mark.parametrize("value", [2**31, -(2**31) - 1, 2**63 - 1])
def test_integer_start_value_must_fit_32_bits(test_fmus, write_scenario, value):
    """An Integer start value outside -2^31 .. 2^31 - 1 (fmi2Integer) is refused by its key."""
    path = write_scenario(tiny(test_fmus, f"x0 = 1.0, count = {value}"))
    _error(path, "instances.integrator.start.count", "fmi2Integer has 32 bits")


@pytest.mark.parametrize("value", [2**31 - 1, -(2**31)])
def test_integer_start_value_at_the_32_bit_limits_is_accepted(test_fmus, write_scenario, value):
    """The extreme fmi2Integer values themselves are start values like any other."""
    (plan,) = plan_runs(load_scenario(write_scenario(tiny(test_fmus, f"x0 = 1.0, count = {value}"))))
    assert dict((v.name, x) for v, x in plan.instances[1].start_values)["count"] == value


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1" + "0" * 400])
def test_real_start_value_must_be_finite(test_fmus, write_scenario, value):
    """NaN, an infinity or an integer beyond the float range is no start value of a Real."""
    _error(
        write_scenario(tiny(test_fmus, f"x0 = {value}")), "instances.integrator.start.x0", "a finite number"
    )


def test_string_start_value_without_nul(test_fmus, write_scenario):
    """A String start value holding NUL (TOML's \\u0000) is refused: FMI passes C strings."""
    path = write_scenario(tiny(test_fmus, 'x0 = 1.0, label = "a\\u0000b"'))
    _error(path, "instances.integrator.start.label", "without NUL")


# --- metrics: size and range ------------------------------------------------------------------
@pytest.fixture
def paper_metrics(fmu_dir, paper_scenario_text, write_scenario):
    """paper_metrics(key, value): the one-controller paper scenario with metrics.KEY = value."""

    def path(key: str, value: object) -> Path:
        data = tomllib.loads(paper_scenario_text(fmu_dir, "PPC_STSMC", stop=0.01))
        data["metrics"][key] = value
        return write_scenario(dumps(data))

    return path


@pytest.mark.parametrize(
    ("key", "value", "part"),
    [
        ("psi0", [0.34, 0.15], "2 value(s) for the 3 joints"),
        ("convergence_threshold", [0.001, 0.001], "or one for all"),
        ("psi_inf", [0.001, 0.001], "2 value(s) for the 3 joints"),
    ],
)
def test_metric_vectors_have_one_value_per_joint(paper_metrics, key, value, part):
    """A [metrics] vector of the wrong length was found out after the run (a traceback); now refused first."""
    _error(paper_metrics(key, value), f"metrics.{key}", part)


def test_one_psi_inf_for_every_joint_is_accepted(paper_metrics):
    """psi_inf = [0.001] (one value) is broadcast to every joint, as a scalar is."""
    (plan,) = plan_runs(load_scenario(paper_metrics("psi_inf", [0.001])))
    assert plan.metrics.psi_inf == (0.001,)


@pytest.mark.parametrize(
    ("key", "value", "part"),
    [
        ("psi0", [0.34, 0.0, 0.3], "numbers > 0"),
        ("psi_inf", -0.001, "numbers > 0"),
        ("convergence_threshold", 0.0, "numbers > 0"),
        ("mu", -1.5, "numbers >= 0"),
        ("dl", 0.0, "numbers > 0"),
    ],
)
def test_metric_settings_are_in_range(paper_metrics, key, value, part):
    """Paper eq. 12's envelope needs psi0, psi_inf > 0 and mu >= 0; dl, du and the threshold are > 0."""
    _error(paper_metrics(key, value), f"metrics.{key}", part)


def test_wrong_metric_size_writes_nothing(paper_metrics, tmp_path, capsys):
    """Through the CLI: exit 1, one line naming the file and key, and no output folder."""
    path = paper_metrics("convergence_threshold", [0.001, 0.001])
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "metrics.convergence_threshold" in err
    assert not out.exists()


# --- sweep: labels and values -----------------------------------------------------------------
def _sweep(*lines: str) -> str:
    return "[sweep]\n[sweep.parameters]\n" + "".join(f"{line}\n" for line in lines)


@pytest.mark.parametrize(
    ("lines", "part"),
    [
        (['"integrator.x0" = { values = [1.0], label = "rms_ee" }'], "'rms_ee' is a column of sweep.csv"),
        (['"integrator.x0" = { values = [1.0], label = "wall_time_s" }'], "a column of sweep.csv"),
        (
            [
                '"integrator.x0" = { values = [1.0], label = "a[1]" }',
                '"gain.k" = { values = [1.0], label = "a_1_" }',
            ],
            "gives the figure rms_vs_a_1_.png",
        ),
        (['"integrator.x0" = { values = [1.0], label = "x,y" }'], "is not a column name"),
        (['"integrator.x0" = { values = [1.0], label = "x\\ny" }'], "is not a column name"),
        (['"integrator.x0" = { values = [1.0], label = " x" }'], "is not a column name"),
    ],
    ids=["metric column", "last column", "same figure file", "comma", "newline", "leading space"],
)
def test_sweep_labels_are_distinct_column_names(test_fmus, write_scenario, lines, part):
    """A label colliding with a sweep.csv column or another label's figure, or breaking a CSV, is refused."""
    message = _error(write_scenario(tiny(test_fmus, extra=_sweep(*lines))), ".label", part)
    assert "\n" not in message


def test_sweep_scale_must_stay_finite(fmu_dir, paper_scenario_text, write_scenario):
    """A scale factor of 1e308 times the default disturbance amplitude (4-6 N m) overflows: refused."""
    text = paper_scenario_text(fmu_dir, "PPC_STSMC", stop=0.01)
    text += _sweep('"plant.disturbance_amplitude" = { apply = "scale", values = [1.0, 1e308] }')
    _error(write_scenario(text), "sweep.parameters.plant.disturbance_amplitude", "is inf", sweep=True)


def test_sweep_integer_values_fit_32_bits(test_fmus, write_scenario):
    """A swept Integer value beyond fmi2Integer's range is refused before anything runs."""
    path = write_scenario(tiny(test_fmus, extra=_sweep('"integrator.count" = { values = [1, 4294967296] }')))
    _error(path, "sweep.parameters.integrator.count.values[1]", "32 bits", sweep=True)


def test_uniform_distribution_must_have_a_finite_width(test_fmus, write_scenario):
    """uniform = [-1e308, 1e308] has high - low = inf (numpy would draw infinities): refused at load."""
    sweep = '[sweep]\nmode = "monte-carlo"\nsamples = 3\n[sweep.parameters]\n'
    sweep += '"integrator.x0" = { uniform = [-1e308, 1e308] }\n'
    with pytest.raises(
        ScenarioError, match=r"sweep\.parameters\.integrator\.x0\.uniform: .* wider than a float"
    ):
        load_scenario(write_scenario(tiny(test_fmus, extra=sweep)))


# --- item 8: an FMU's refusal names the file and the key ---------------------------------------
def test_refusal_at_initialisation_names_the_start_key(test_fmus, write_scenario, tmp_path):
    """TinyIntegrator refusing x0 = -1 in exitInitializationMode: the message names the file and key."""
    path = write_scenario(tiny(test_fmus, "x0 = -1.0"))
    (result,) = run_scenario(load_scenario(path), tmp_path / "out", show_progress=False)
    assert result.status == "failed"
    assert "x0 = -1.0 is invalid" in result.message
    assert result.message.endswith(f"(set in {path}: instances.integrator.start.x0)")


def test_refusal_of_a_swept_value_names_the_sweep_key(test_fmus, write_scenario):
    """A swept x0 = -1 refused by the FMU names sweep.parameters.integrator.x0, not the start table."""
    path = write_scenario(tiny(test_fmus, extra=_sweep('"integrator.x0" = { values = [-1.0] }')))
    (run,) = plan_sweep(load_scenario(path))
    result = execute(run.plan)
    assert result.status == "failed"
    assert result.message.endswith(f"(set in {path}: sweep.parameters.integrator.x0)")


@pytest.mark.parametrize(
    ("plant_start", "key"),
    [
        ({"integrator": "euler", "mismatch": 1.5}, "instances.plant.start.mismatch"),
        ({"integrator": "bogus"}, "instances.plant.start.integrator"),
    ],
    ids=["mismatch", "integrator"],
)
def test_plant_refusal_names_the_start_key(
    fmu_dir, paper_scenario_text, write_scenario, tmp_path, plant_start, key
):
    """The Manipulator refusing mismatch = 1.5 or integrator = 'bogus' is reported with file and key."""
    text = paper_scenario_text(fmu_dir, "PPC_STSMC", stop=0.01, plant_start=plant_start)
    path = write_scenario(text)
    (result,) = run_scenario(load_scenario(path), tmp_path / "out", show_progress=False)
    assert "instance plant (Manipulator.fmu)" in result.message
    assert result.message.endswith(f"(set in {path}: {key})")


def test_refusal_of_a_run_start_value_names_its_run_key(
    fmu_dir, paper_scenario_text, write_scenario, tmp_path, capsys
):
    """phi_max = -1 of run PPC_STSMC is named by its run_start key; the last line names the file."""
    text = paper_scenario_text(fmu_dir, ["PPC_STSMC", "SMC"], stop=0.01)
    text = text.replace("phi_max = 1000000.0", "phi_max = -1.0")
    path = write_scenario(text)
    assert "phi_max = -1.0" in text
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    refusal = next(line for line in lines if "run PPC_STSMC" in line)
    assert refusal.endswith(f"(set in {path}: instances.controller.run_start.PPC_STSMC.phi_max)")
    assert lines[-1].startswith(f"ppc-cosim run: {path}: 1 of 2 run(s) did not complete")

"""``--set [RUN.]INSTANCE.VAR=VALUE`` and ``--step``: the plans and errors of the same values in the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.results import read_run_csv
from ppc_cosim.cosim.scenario import load_scenario, plan_runs
from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.errors import ScenarioError


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _starts(plans) -> list[dict[str, dict[str, object]]]:
    """{instance: {variable: start value}} of every run: what the master sets."""
    return [
        {inst.name: {var.name: value for var, value in inst.start_values} for inst in plan.instances}
        for plan in plans
    ]


def _problem(exc: pytest.ExceptionInfo, key: str) -> str:
    """The message after ``FILE: KEY: ``."""
    text = str(exc.value)
    assert f": {key}: " in text, text
    return text.split(f": {key}: ", 1)[1]


def _edited(text: str, edit) -> str:
    data = tomllib.loads(text)
    edit(data)
    return dumps(data)


def test_set_gives_the_plan_of_the_same_value_written_in_the_file(tmp_path, test_fmus, tiny_scenario_text):
    """--set integrator.x0=2.5 and gain.k=4 plan exactly what start tables with those values plan."""
    base = _write(tmp_path, "base.toml", tiny_scenario_text(test_fmus, gain={}, integrator={}))
    edited = _write(
        tmp_path, "file.toml", tiny_scenario_text(test_fmus, gain={"k": 4}, integrator={"x0": 2.5})
    )
    overridden = load_scenario(base).with_options(overrides=("integrator.x0=2.5", "gain.k=4"))
    assert _starts(plan_runs(overridden)) == _starts(plan_runs(load_scenario(edited)))
    assert _starts(plan_runs(overridden))[0]["integrator"]["x0"] == 2.5


def test_set_replaces_the_files_start_value(tmp_path, test_fmus, tiny_scenario_text):
    """A --set value wins over the file's start value of the same variable (the command line comes last)."""
    path = _write(tmp_path, "s.toml", tiny_scenario_text(test_fmus, gain={"k": 2}, integrator={"x0": 1.0}))
    plans = plan_runs(load_scenario(path).with_options(overrides=("gain.k=7",)))
    assert _starts(plans)[0]["gain"] == {"k": 7.0}


@pytest.mark.parametrize(
    ("flag", "file_value"),
    [
        ("integrator.x0=abc", "abc"),  # a word where a Real is expected
        ("integrator.count=1.5", 1.5),  # a float where an Integer is expected
        ("integrator.flag=1", 1),  # a number where a Boolean is expected
        ("integrator.x0=inf", float("inf")),  # not finite
        ("integrator.count=3000000000", 3000000000),  # beyond fmi2Integer
    ],
)
def test_a_bad_set_value_is_refused_with_the_files_message(
    tmp_path, test_fmus, tiny_scenario_text, flag, file_value
):
    """A --set value of the wrong type or range gets the message the same value in the start table gets,
    with the flag as the key."""
    variable = flag.split("=")[0].split(".")[1]
    text = tiny_scenario_text(test_fmus, gain={}, integrator={"x0": 1.0})
    in_file = _write(
        tmp_path,
        "f.toml",
        _edited(text, lambda d: d["instances"]["integrator"]["start"].update({variable: file_value})),
    )
    base = _write(tmp_path, "b.toml", text)
    with pytest.raises(ScenarioError) as from_file:
        plan_runs(load_scenario(in_file))
    with pytest.raises(ScenarioError) as from_flag:
        plan_runs(load_scenario(base).with_options(overrides=(flag,)))
    assert _problem(from_flag, f"--set integrator.{variable}") == _problem(
        from_file, f"instances.integrator.start.{variable}"
    )


def test_an_unknown_variable_is_refused_like_in_the_file(tmp_path, test_fmus, tiny_scenario_text):
    """--set integrator.x00=1 names no variable: the file's message (close names too), keyed by the flag."""
    text = tiny_scenario_text(test_fmus, gain={}, integrator={})
    in_file = _write(
        tmp_path, "f.toml", _edited(text, lambda d: d["instances"]["integrator"].update(start={"x00": 1.0}))
    )
    with pytest.raises(ScenarioError) as from_file:
        plan_runs(load_scenario(in_file))
    with pytest.raises(ScenarioError) as from_flag:
        plan_runs(
            load_scenario(_write(tmp_path, "b.toml", text)).with_options(overrides=("integrator.x00=1",))
        )
    assert _problem(from_flag, "--set integrator.x00") == _problem(
        from_file, "instances.integrator.start.x00"
    )
    assert "close: x0" in str(from_flag.value)


@pytest.mark.parametrize(
    ("flag", "expected"),
    [
        ("integrator.x0", "has no '='"),
        ("=1", "has no '='"),
        ("nobody.x0=1", "unknown instance 'nobody'; expected INSTANCE.VARIABLE=VALUE"),
        ("integrator=1", "names no variable"),
        ("integrator.x0=", "has no value"),
        ("integrator.x0=1979-05-27", "holds a date"),
        ("integrator.x0=[1, 2", "not a non-empty TOML list"),
        ("integrator.x0=1,,2", "has an empty element"),
    ],
)
def test_a_malformed_set_is_one_line_naming_the_flag(tmp_path, test_fmus, tiny_scenario_text, flag, expected):
    """A --set text that is no INSTANCE.VAR=VALUE is refused at once in one line naming --set."""
    path = _write(tmp_path, "s.toml", tiny_scenario_text(test_fmus, gain={}, integrator={}))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path).with_options(overrides=(flag,))
    message = str(exc.value)
    assert "\n" not in message and ": --set " in message and expected in message, message


def test_the_same_variable_twice_is_refused(tmp_path, test_fmus, tiny_scenario_text):
    """Two --set of one variable are refused (as a TOML table refuses a key given twice)."""
    path = _write(tmp_path, "s.toml", tiny_scenario_text(test_fmus, gain={}, integrator={}))
    with pytest.raises(ScenarioError, match="given twice"):
        load_scenario(path).with_options(overrides=("gain.k=1", "gain.k=2"))


def test_run_specific_set_equals_the_files_run_start(tmp_path, fmu_dir, paper_scenario_text):
    """--set PPC_STSMC.controller.phi_max=20 plans what run_start.PPC_STSMC.phi_max = 20 in the file plans,
    and leaves the other runs alone; --set plant.q0=a,b,c equals q0 = [a, b, c] in every run."""
    text = paper_scenario_text(fmu_dir, ["PPC_STSMC", "SMC"], stop=0.1)

    def edit(data: dict) -> None:
        data["instances"]["controller"]["run_start"]["PPC_STSMC"]["phi_max"] = 20.0
        data["instances"]["plant"]["start"]["q0"] = [0.1, 0.2, 0.3]

    in_file = _write(tmp_path, "f.toml", _edited(text, edit))
    flags = ("PPC_STSMC.controller.phi_max=20", "plant.q0=0.1,0.2,0.3")
    overridden = load_scenario(_write(tmp_path, "b.toml", text)).with_options(overrides=flags)
    starts = _starts(plan_runs(overridden))
    assert starts == _starts(plan_runs(load_scenario(in_file)))
    assert starts[0]["controller"]["phi_max"] == 20.0 and "phi_max" not in starts[1]["controller"]
    assert [starts[1]["plant"][f"q0[{i}]"] for i in (1, 2, 3)] == [0.1, 0.2, 0.3]


def test_run_specific_set_wins_over_the_set_for_every_run(tmp_path, fmu_dir, paper_scenario_text):
    """Like run_start over start in the file: RUN.INSTANCE.VAR beats INSTANCE.VAR in that run only."""
    path = _write(tmp_path, "s.toml", paper_scenario_text(fmu_dir, ["PPC_STSMC", "SMC"], stop=0.1))
    flags = ("plant.mismatch=0.1", "SMC.plant.mismatch=0.3")
    starts = _starts(plan_runs(load_scenario(path).with_options(overrides=flags)))
    assert [s["plant"]["mismatch"] for s in starts] == [0.1, 0.3]


def test_a_variable_one_fmu_of_the_list_lacks_says_how_to_set_it_for_one_run(
    tmp_path, fmu_dir, paper_scenario_text
):
    """--set controller.a40=120 with SMC in the list (it has no a40) is refused naming SMC.fmu and the
    RUN.INSTANCE.VAR form."""
    path = _write(tmp_path, "s.toml", paper_scenario_text(fmu_dir, ["PPC_STSMC", "SMC"], stop=0.1))
    with pytest.raises(ScenarioError) as exc:
        plan_runs(load_scenario(path).with_options(overrides=("controller.a40=120",)))
    assert "no variable 'a40' in SMC.fmu" in str(exc.value)
    assert "--set RUN.controller.a40=VALUE" in str(exc.value)


def test_step_gives_the_grid_of_the_same_step_in_the_file(tmp_path, test_fmus, tiny_scenario_text):
    """--step 0.002 gives the experiment of step = 0.002 in the file; a step that does not divide the span
    gets the file's message, keyed by --step."""
    with_step = load_scenario(_write(tmp_path, "a.toml", tiny_scenario_text(test_fmus, stop=0.1, step=0.002)))
    base = load_scenario(_write(tmp_path, "b.toml", tiny_scenario_text(test_fmus, stop=0.1, step=0.01)))
    assert base.with_options(step=0.002).experiment == with_step.experiment
    with pytest.raises(ScenarioError) as from_file:
        load_scenario(_write(tmp_path, "c.toml", tiny_scenario_text(test_fmus, stop=0.1, step=0.03)))
    with pytest.raises(ScenarioError) as from_flag:
        base.with_options(step=0.03)
    assert _problem(from_flag, "--step") == _problem(from_file, "experiment")


def test_run_command_applies_set_and_step(tmp_path, test_fmus, tiny_scenario_text):
    """ppc-cosim run --set integrator.x0=2 --step 0.02: the CSV starts at x = 2 and has one row per 0.02 s."""
    path = _write(
        tmp_path, "s.toml", tiny_scenario_text(test_fmus, gain={}, integrator={}, stop=0.1, step=0.01)
    )
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--set", "integrator.x0=2", "--step", "0.02"])
    assert code == 0
    frame = read_run_csv(out / "tiny.csv")
    assert frame["integrator.x"].iloc[0] == 2.0
    assert list(frame["time"]) == pytest.approx([0.0, 0.02, 0.04, 0.06, 0.08, 0.1], abs=1e-15)


def test_run_command_refuses_a_bad_set_in_one_line(tmp_path, test_fmus, tiny_scenario_text, capsys):
    """A bad --set makes ppc-cosim run exit 1 with one line on stderr naming the flag, and write nothing."""
    path = _write(tmp_path, "s.toml", tiny_scenario_text(test_fmus, gain={}, integrator={}))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--set", "integrator.x0=abc"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--set integrator.x0" in err[0] and "expected a number" in err[0]
    assert not out.exists()


def test_paper_command_applies_set_and_step_to_both_scenarios(tmp_path, fmu_dir, capsys):
    """ppc-cosim paper --set plant.mismatch=0.1 --step 0.002 gives, in both folders, the CSVs of `run` on the
    scenario files with mismatch = 0.1 and step = 0.002 written in them."""
    from ppc_cosim.cli.paper import SCENARIO_FILES, scenarios_dir

    out = tmp_path / "paper"
    flags = ["--stop", "0.02", "--step", "0.002", "--set", "plant.mismatch=0.1"]
    assert main(["paper", "--out", str(out), "--fmus", str(fmu_dir), "--workers", "1", *flags]) == 0
    for name, folder in zip(SCENARIO_FILES, (out, out / "rk4"), strict=True):
        source = scenarios_dir() / name

        def edit(data: dict) -> None:
            data["instances"]["plant"]["start"]["mismatch"] = 0.1
            data["experiment"].update(stop=0.02, step=0.002)
            for spec in data["instances"].values():  # the file's FMU paths are relative to scenarios/
                files = [spec["fmu"]] if isinstance(spec["fmu"], str) else spec["fmu"]
                paths = [str(fmu_dir / Path(f).name) for f in files]
                spec["fmu"] = paths[0] if isinstance(spec["fmu"], str) else paths

        edited = _write(tmp_path, name, _edited(source.read_text(encoding="utf-8"), edit))
        assert main(["run", str(edited), "--out", str(tmp_path / f"run_{name}")]) == 0
        for csv in sorted((tmp_path / f"run_{name}").glob("*.csv")):
            if csv.name != "summary.csv":
                assert (folder / csv.name).read_bytes() == csv.read_bytes(), (name, csv.name)
                assert len(read_run_csv(csv)) == 11

"""scenarios/arm6dof.toml (the four controllers on the 6-DoF arm with JointTrajectory) and the
scenario's ``robot`` key, with a short --stop so the suite stays fast."""

from __future__ import annotations

import contextlib
import io
import math
import tomllib

import numpy as np
import pytest
from fmpy import read_model_description

from ppc_cosim.cli import main
from ppc_cosim.cli.paper import scenarios_dir
from ppc_cosim.cosim.results import read_run_csv, read_summary
from ppc_cosim.cosim.runner import build_missing_fmus
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.errors import ScenarioError
from ppc_cosim.models.joint_trajectory import JointPath, JointTrajectory
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.robots import ARM_6DOF_URDF

CONTROLLERS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]
ARM6DOF = scenarios_dir() / "arm6dof.toml"


def test_the_scenario_names_its_robot_and_four_runs():
    """arm6dof.toml names the shipped 6-DoF URDF and one run per controller, all in fmus/arm6dof/."""
    scenario = load_scenario(ARM6DOF)
    assert scenario.robot == ARM_6DOF_URDF
    assert [name for name, _ in scenario.runs()] == CONTROLLERS
    assert {f.parent.name for i in scenario.instances for f in i.fmus} == {"arm6dof"}


def _start_values(instance: str) -> dict:
    """The scenario file's start values of ``instance``, lists as tuples."""
    table = tomllib.loads(ARM6DOF.read_text())["instances"][instance]["start"]
    return {key: tuple(value) if isinstance(value, list) else value for key, value in table.items()}


def test_the_documented_gain_and_uncertainty_rules_hold(robot6):
    """The file's numbers follow docs/robots.md: friction and disturbance are the stated accelerations
    times M^_ii(q_ref(0)) (2 significant digits), and the baselines' K_j is 1.5 max|delta_j| rounded up
    to 0.5 rad/s^2, delta the true plant's acceleration error under computed torque along the reference."""
    reference = JointTrajectory(JointPath(**_start_values("reference")), 6)
    plant_start = _start_values("plant")
    inertia = np.diag(robot6.mass_matrix(reference.sample(0.0)[0]))
    for key, rate in (("viscous", 0.5), ("coulomb", 0.03), ("disturbance_amplitude", 1.0)):
        np.testing.assert_allclose(plant_start[key], rate * inertia, rtol=0.051, err_msg=key)
    fields = ("viscous", "coulomb", "disturbance_amplitude", "integrator")
    plant = ManipulatorPlant(robot6, PlantParameters(**{k: plant_start[k] for k in fields}))
    worst = np.zeros(6)
    for t in np.arange(0.0, 20.0, 0.01):
        q, dq, ddq = reference.sample(t)
        tau = robot6.inverse_dynamics(q, dq, ddq)
        worst = np.maximum(worst, np.abs(plant.acceleration(t, q, dq, tau) - ddq))
    run_start = tomllib.loads(ARM6DOF.read_text())["instances"]["controller"]["run_start"]
    for name in CONTROLLERS[1:]:
        gain = run_start[name]["switching_gain"]
        assert gain == [math.ceil(2.0 * 1.5 * w) / 2.0 for w in worst], name


def test_a_short_run_tracks_with_all_four_controllers(arm6dof_fmus, tmp_path):
    """0.5 s of the scenario: every run completes, the proposed controller stays inside its envelope,
    every joint error stays below psi0 = 0.2 rad and ends below the 0.1 rad it starts with."""
    out = tmp_path / "out"
    folder = str(arm6dof_fmus["Manipulator"].parent)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        status = main(["run", str(ARM6DOF), "--stop", "0.5", "--fmus", folder, "--out", str(out)])
    assert status == 0
    rows = {row["run"]: row for row in read_summary(out / "summary.csv")}
    assert list(rows) == CONTROLLERS and {row["status"] for row in rows.values()} == {"ok"}
    assert rows["PPC_STSMC"]["envelope_violations"] == 0
    for name in CONTROLLERS:
        frame = read_run_csv(out / f"{name}.csv")
        error = (
            frame[[f"plant.q[{j}]" for j in range(1, 7)]].to_numpy()
            - frame[[f"reference.q_ref[{j}]" for j in range(1, 7)]].to_numpy()
        )
        np.testing.assert_allclose(error[0], 0.1, atol=1e-12)
        assert np.max(np.abs(error)) < 0.2 and np.max(np.abs(error[-1])) < 0.1, name
        assert np.isfinite(rows[name]["max_abs_tau"])


def test_missing_fmus_are_built_for_the_scenarios_robot(tmp_path):
    """build_missing_fmus builds the scenario's FMUs for its robot: a six-joint Manipulator, no Reference."""
    scenario = load_scenario(ARM6DOF).with_options(fmu_dir=tmp_path)
    built = build_missing_fmus([scenario], stream=io.StringIO())
    assert sorted(p.stem for p in built) == sorted(["JointTrajectory", "Manipulator", *CONTROLLERS])
    torques = [v.name for v in read_model_description(str(tmp_path / "Manipulator.fmu")).modelVariables]
    assert [name for name in torques if name.startswith("tau[")] == [f"tau[{i}]" for i in range(1, 7)]


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (
            '"arm_7dof"',
            "robot: no shipped robot 'arm_7dof'; expected one of arm_6dof, paper_3dof or a URDF file",
        ),
        ('"mine.urdf"', "mine.urdf: no such file; expected a URDF file (relative to the scenario's folder)"),
        ("3", "robot: is the number 3; expected a non-empty string"),
    ],
)
def test_a_bad_robot_key_is_one_line(tmp_path, value, expected):
    """A robot key naming no shipped robot or no file, or not a string, is one line naming the key."""
    text = ARM6DOF.read_text().replace('robot = "arm_6dof"', f"robot = {value}")
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert expected in str(caught.value) and "\n" not in str(caught.value)


def test_a_robot_path_is_relative_to_the_scenario(tmp_path):
    """robot = "robots/mine.urdf" is the file next to the scenario file."""
    (tmp_path / "robots").mkdir()
    urdf = tmp_path / "robots" / "mine.urdf"
    urdf.write_text(ARM_6DOF_URDF.read_text())
    path = tmp_path / "s.toml"
    path.write_text(ARM6DOF.read_text().replace('robot = "arm_6dof"', 'robot = "robots/mine.urdf"'))
    assert load_scenario(path).robot == urdf

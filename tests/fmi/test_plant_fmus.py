"""The Manipulator and Reference FMUs, opened by the package's loader, against the plain-Python models."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.reference import ReferenceTrajectory
from ppc_cosim.models.robots import ARM_6DOF_URDF


def torque_profile(t: float, q: np.ndarray, gravity, amplitude: float = 30.0) -> np.ndarray:
    """A gravity-compensating torque with an oscillation that reverses joint speeds."""
    return gravity(q) + amplitude * np.sin(3.0 * np.pi * t) * np.resize([1.0, 1.0, 0.5], len(q))


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_manipulator_fmu_equals_the_python_plant(open_fmu_instance, built_fmus, robot, integrator):
    """The FMU's q(t) and ee(t) equal the plain-Python plant's to 1e-12 for the same torques."""
    plant_fmu = open_fmu_instance(
        built_fmus["Manipulator"], "plant", {"integrator": integrator, "substeps": 2}
    )
    q0, dq0 = paper_initial_state(robot)
    plant = ManipulatorPlant(robot, PlantParameters(integrator=integrator, substeps=2), q0=q0, dq0=dq0)
    np.testing.assert_array_equal(plant_fmu.get("q"), q0)
    worst = 0.0
    for k in range(500):
        t = k * 1e-3
        tau = torque_profile(t, plant.q, robot.gravity)
        plant_fmu.set("tau", tau)
        plant_fmu.slave.doStep(t, 1e-3)
        plant.step(t, 1e-3, tau)
        worst = max(worst, np.max(np.abs(plant_fmu.get("q") - plant.q)))
    np.testing.assert_allclose(plant_fmu.get("ee"), plant.ee_position(), atol=1e-12, rtol=0)
    np.testing.assert_allclose(plant_fmu.get("dq"), plant.dq, atol=1e-12, rtol=0)
    assert worst <= 1e-12
    assert np.max(np.abs(plant.q - q0)) > 1e-3, "the plant must move"


def test_reference_fmu_equals_the_python_reference(open_fmu_instance, built_fmus, robot):
    """The Reference FMU outputs the eq. 33 reference at its current time, t0 then t + h."""
    reference = open_fmu_instance(built_fmus["Reference"], "reference")
    trajectory = ReferenceTrajectory(robot)
    for k in range(50):
        sample = trajectory.sample(k * 1e-2)
        for name, value in (("q_ref", sample.q), ("dq_ref", sample.dq), ("ddq_ref", sample.ddq)):
            np.testing.assert_allclose(reference.get(name), value, atol=1e-12, rtol=0)
        np.testing.assert_allclose(reference.get("ee_ref"), sample.ee, atol=1e-15)
        reference.slave.doStep(k * 1e-2, 1e-2)


def test_reference_fmu_on_the_masters_grid_is_the_per_step_reference(open_fmu_instance, built_fmus, robot):
    """Stepped on t_k = k h (1 ms, 1500 steps: two of its precomputed blocks), the Reference FMU outputs
    sample(t_k + h) bit for bit."""
    reference = open_fmu_instance(built_fmus["Reference"], "reference")
    trajectory = ReferenceTrajectory(robot)
    h = 1e-3
    for k in range(1500):
        reference.slave.doStep(k * h, h)
        if k % 50 == 0:
            sample = trajectory.sample(k * h + h)
            for name, value in (
                ("q_ref", sample.q),
                ("dq_ref", sample.dq),
                ("ddq_ref", sample.ddq),
                ("ee_ref", sample.ee),
            ):
                np.testing.assert_array_equal(reference.get(name), value, err_msg=name)


def test_reference_fmu_path_parameters(open_fmu_instance, built_fmus, robot):
    """Changing the eq. 33 coefficients as start values changes the reference accordingly."""
    reference = open_fmu_instance(built_fmus["Reference"], "reference", {"x0": 0.8, "ay": 0.1})
    np.testing.assert_allclose(reference.get("ee_ref"), [0.8, 0.2, 0.9], atol=1e-15)


def test_manipulator_fmu_takes_its_size_from_the_urdf(open_fmu_instance, tmp_path, robot6):
    """Built with a 6-DoF URDF, the Manipulator FMU has tau[1..6] and matches the Python plant."""
    (path,) = build_fmus(tmp_path, robot_urdf=ARM_6DOF_URDF, names=["Manipulator"])
    md = read_model_description(path)
    names = {v.name for v in md.modelVariables}
    assert {f"tau[{i}]" for i in range(1, 7)} <= names and "tau[7]" not in names
    # The paper's 2 N m s/rad viscous friction on a 1e-4 kg m^2 wrist is stiff (time constant
    # 5e-5 s) and explicit RK4 at 1 ms is unstable on it: use light friction for this arm.
    friction = {f"viscous[{i}]": 0.01 for i in range(1, 7)} | {f"coulomb[{i}]": 0.001 for i in range(1, 7)}
    plant_fmu = open_fmu_instance(path, "plant6", friction)
    plant = ManipulatorPlant(robot6, PlantParameters(disturbance_amplitude=0.0, viscous=0.01, coulomb=0.001))
    for k in range(200):
        tau = torque_profile(k * 1e-3, plant.q, robot6.gravity, amplitude=0.5)
        plant_fmu.set("tau", tau)
        plant_fmu.slave.doStep(k * 1e-3, 1e-3)
        plant.step(k * 1e-3, 1e-3, tau)
    np.testing.assert_allclose(plant_fmu.get("q"), plant.q, atol=1e-12, rtol=0)


def test_fmus_carry_the_models_and_fmi_plumbing_only(built_fmus):
    """Every FMU ships the robot URDF, the models and the FMI plumbing (both editions), no orchestration."""
    import zipfile

    for path in built_fmus.values():
        names = zipfile.ZipFile(path).namelist()
        assert "resources/robot.urdf" in names
        package = sorted({n.split("/")[2] for n in names if n.startswith("resources/ppc_cosim/")})
        assert package == ["__init__.py", "errors.py", "fmi", "fmi3", "models"], path.name


def test_a_diverging_plant_fmu_fails_cleanly(open_fmu_instance, built_fmus):
    """A diverging state gives fmi2Discard with a one-line error; terminate and free still work."""
    plant_fmu = open_fmu_instance(built_fmus["Manipulator"], "plant")
    q_before = plant_fmu.get("q")
    plant_fmu.set("tau", [0.0, 1e9, 0.0])
    with pytest.raises(FMICallException) as info:
        plant_fmu.slave.doStep(0.0, 1e-3)
    assert info.value.status == 2  # fmi2Discard: pythonfmu would make an exception fmi2Fatal
    np.testing.assert_array_equal(plant_fmu.get("q"), q_before)
    with pytest.raises(FMICallException):
        plant_fmu.slave.doStep(1e-3, 1e-3)
    out = plant_fmu.text
    assert "plant: plant state diverged" in out and "t = 0.001 s" in out
    assert "cannot step after a failure" in out


def test_a_bad_start_value_is_reported_at_initialisation(open_fmu_instance, built_fmus):
    """An out-of-range start value is logged at initialisation naming it and its range; doStep is refused."""
    plant_fmu = open_fmu_instance(built_fmus["Manipulator"], "plant", {"mismatch": 1.5})
    out = plant_fmu.text
    assert "mismatch = 1.5 is invalid: expected a number < 1" in out
    with pytest.raises(FMICallException):
        plant_fmu.slave.doStep(0.0, 1e-3)


def test_a_nan_torque_is_refused_naming_the_variable_and_time(open_fmu_instance, built_fmus):
    """tau[2] = NaN fails the step with a message naming tau[2] and t; the outputs stay finite."""
    plant_fmu = open_fmu_instance(built_fmus["Manipulator"], "plant")
    plant_fmu.set("tau", [0.0, 250.0, 40.0])
    plant_fmu.slave.doStep(0.0, 1e-3)
    plant_fmu.set("tau", [0.0, float("nan"), 40.0])
    with pytest.raises(FMICallException):
        plant_fmu.slave.doStep(1e-3, 1e-3)
    assert np.all(np.isfinite(plant_fmu.get("q"))) and np.all(np.isfinite(plant_fmu.get("dq")))
    out = plant_fmu.text
    assert "input tau[2] is not finite at t = 0.001 s" in out

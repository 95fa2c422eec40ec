"""The JointTrajectory FMU, opened by the package's loader, against the plain-Python model."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from ppc_cosim.models.joint_trajectory import JointPath, JointTrajectory

FMI_ERROR = 3
SINES = {"offset[2]": -1.2, "amplitude[1]": 0.5, "frequency[3]": 0.3, "phase_angle[4]": 1.0}


def sines_path(n: int) -> JointPath:
    """The JointPath of the SINES start values on top of the defaults (an independent construction)."""
    offset, amplitude, frequency, phase = np.zeros(n), np.full(n, 0.2), np.full(n, 0.1), np.zeros(n)
    offset[1], amplitude[0], frequency[2], phase[3] = -1.2, 0.5, 0.3, 1.0
    return JointPath(
        offset=tuple(offset), amplitude=tuple(amplitude), frequency=tuple(frequency), phase_angle=tuple(phase)
    )


def test_outputs_are_the_model_at_the_fmus_time(open_fmu_instance, arm6dof_fmus, robot6):
    """On the 6-DoF arm the FMU outputs the model's q_ref, dq_ref, ddq_ref at t0, then t + h, and
    ee_ref = FK(q_ref)."""
    fmu = open_fmu_instance(arm6dof_fmus["JointTrajectory"], "reference", SINES)
    model = JointTrajectory(sines_path(6), 6)
    for k in range(40):
        t = k * 0.05
        for name, value in zip(("q_ref", "dq_ref", "ddq_ref"), model.sample(t), strict=True):
            np.testing.assert_allclose(fmu.get(name), value, atol=1e-14, rtol=0)
        np.testing.assert_allclose(fmu.get("ee_ref"), robot6.ee_position(model.sample(t)[0]), atol=1e-14)
        fmu.slave.doStep(t, 0.05)


@pytest.mark.parametrize("interpolation", ["spline", "quintic"])
def test_a_table_start_value_drives_the_outputs(open_fmu_instance, arm6dof_fmus, tmp_path, interpolation):
    """table = an absolute CSV path: the outputs are that table's interpolant (the model on the same file)."""
    times = np.linspace(0.0, 2.0, 21)
    q = np.column_stack([np.sin(times + j) for j in range(6)])
    table = tmp_path / "q.csv"
    np.savetxt(table, np.column_stack([times, q]), delimiter=",", header="t,q1,q2,q3,q4,q5,q6", comments="")
    fmu = open_fmu_instance(
        arm6dof_fmus["JointTrajectory"], "reference", {"table": str(table), "interpolation": interpolation}
    )
    model = JointTrajectory(JointPath(table=str(table), interpolation=interpolation), 6)
    fmu.slave.doStep(0.0, 0.73)
    for name, value in zip(("q_ref", "dq_ref", "ddq_ref"), model.sample(0.73), strict=True):
        np.testing.assert_allclose(fmu.get(name), value, atol=1e-14, rtol=0)


def test_a_table_shorter_than_the_experiment_is_refused_at_initialisation(
    open_fmu_instance, arm6dof_fmus, tmp_path
):
    """A 0-1 s table in a 0-5 s experiment: one fmi2Error line naming table and both spans; no step."""
    table = tmp_path / "short.csv"
    np.savetxt(table, np.column_stack([[0.0, 1.0], np.zeros((2, 6))]), delimiter=",")
    fmu = open_fmu_instance(arm6dof_fmus["JointTrajectory"], "reference", initialise=False)
    fmu.slave.setupExperiment(startTime=0.0, stopTime=5.0)
    fmu.slave.enterInitializationMode()
    fmu.set_value("table", str(table))
    fmu.slave.exitInitializationMode()
    (message,) = fmu.messages(FMI_ERROR)
    assert message.startswith("reference: table = ") and "[0, 5] s" in message and "[0, 1] s" in message
    with pytest.raises(FMICallException):
        fmu.slave.doStep(0.0, 1e-3)


def test_a_bad_frequency_is_refused_naming_the_field(open_fmu_instance, arm6dof_fmus):
    """frequency[2] = -1 logs one fmi2Error line naming frequency and the allowed range."""
    fmu = open_fmu_instance(arm6dof_fmus["JointTrajectory"], "reference", {"frequency[2]": -1.0})
    (message,) = fmu.messages(FMI_ERROR)
    assert "frequency = " in message and "every element >= 0" in message


def test_the_paper_arm_has_a_three_joint_joint_trajectory(built_fmus, open_fmu_instance, robot):
    """Built for the paper's arm (the default build), JointTrajectory has three joints and FK of its q_ref."""
    fmu = open_fmu_instance(built_fmus["JointTrajectory"], "reference")
    assert fmu.sizes["q_ref"] == 3 and fmu.sizes["ee_ref"] == 3
    np.testing.assert_allclose(fmu.get("ee_ref"), robot.ee_position(fmu.get("q_ref")), atol=1e-15)


def test_a_restored_state_gives_the_same_outputs(open_fmu_instance, arm6dof_fmus):
    """Saved at t = 0.3 s and restored after two more steps, the FMU outputs its t = 0.3 s values again."""
    fmu = open_fmu_instance(arm6dof_fmus["JointTrajectory"], "reference", SINES)
    for k in range(3):
        fmu.slave.doStep(k * 0.1, 0.1)
    saved, before = fmu.slave.getFMUstate(), fmu.get("q_ref", "dq_ref", "ddq_ref", "ee_ref")
    fmu.slave.doStep(0.3, 0.1)
    fmu.slave.doStep(0.4, 0.1)
    assert not np.array_equal(fmu.get("q_ref"), before[:6])
    fmu.slave.setFMUstate(saved)
    np.testing.assert_array_equal(fmu.get("q_ref", "dq_ref", "ddq_ref", "ee_ref"), before)

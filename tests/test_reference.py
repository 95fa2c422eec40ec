"""Tests of ppc_cosim.models.reference: paper eq. 33, elbow-up IK and analytic joint derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from ppc_cosim.errors import PpcCosimError, RobotDescriptionError
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.reference import CartesianPath, ReferenceTrajectory, inverse_3x3


@pytest.fixture(scope="module")
def trajectory(robot) -> ReferenceTrajectory:
    """The paper's reference for the paper's robot."""
    return ReferenceTrajectory(robot)


def test_path_is_equation_33():
    """The default path is x = 0.85 - 0.01 t, y = 0.2 + 0.2 sin(0.5 t), z = 0.7 + 0.2 cos(0.5 t)."""
    path = CartesianPath()
    t = 3.7
    np.testing.assert_allclose(
        path.position(t), [0.85 - 0.01 * t, 0.2 + 0.2 * np.sin(0.5 * t), 0.7 + 0.2 * np.cos(0.5 * t)]
    )


def test_ik_round_trip_and_elbow_up(trajectory, robot):
    """FK(IK(p)) = p to 1e-14 m along the whole task, and q3 < 0 (elbow up)."""
    for t in np.linspace(0.0, 20.0, 401):
        p = trajectory.path.position(t)
        q = trajectory.inverse_kinematics(p)
        assert q[2] < 0.0
        np.testing.assert_allclose(robot.ee_position(q), p, atol=1e-14, rtol=0)


def test_ik_inverts_fk_on_the_elbow_up_branch(trajectory, robot):
    """IK(FK(q)) = q for random elbow-up configurations reaching in front of the base axis."""
    rng = np.random.default_rng(6)
    checked = 0
    while checked < 100:
        q = np.array([rng.uniform(-3, 3), rng.uniform(-1.2, 1.2), rng.uniform(-2.8, -0.2)])
        if 0.7 * np.cos(q[1]) + 0.6 * np.cos(q[1] + q[2]) <= 0.05:
            continue  # behind the base axis: the same point has a front-facing solution with q1 + pi
        checked += 1
        np.testing.assert_allclose(trajectory.inverse_kinematics(robot.ee_position(q)), q, atol=1e-12)


def five_point_derivative(f, t: float, h: float) -> np.ndarray:
    """Fourth-order central difference of f at t."""
    return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)


def test_joint_velocity_and_acceleration_match_finite_differences(trajectory):
    """dq_ref and ddq_ref (from J and dJ) equal 4th-order differences of q_ref and dq_ref."""
    for t in (0.0, 2.3, 7.1, 13.9, 19.5):
        dq_fd = five_point_derivative(lambda s: trajectory.sample(s).q, t, 1e-3)
        ddq_fd = five_point_derivative(lambda s: trajectory.sample(s).dq, t, 1e-3)
        sample = trajectory.sample(t)
        np.testing.assert_allclose(sample.dq, dq_fd, atol=1e-11)
        np.testing.assert_allclose(sample.ddq, ddq_fd, atol=1e-10)


def equation_33(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's path p(t) (eq. 33) and its first two time derivatives, written out, m."""
    p = [0.85 - 0.01 * t, 0.2 + 0.2 * np.sin(0.5 * t), 0.7 + 0.2 * np.cos(0.5 * t)]
    dp = [-0.01, 0.1 * np.cos(0.5 * t), -0.1 * np.sin(0.5 * t)]
    ddp = [0.0, -0.05 * np.sin(0.5 * t), -0.05 * np.cos(0.5 * t)]
    return np.array(p), np.array(dp), np.array(ddp)


def test_ee_reference_is_the_path(trajectory):
    """ee_ref of a sample is eq. 33's position, and the path's derivatives are eq. 33's."""
    for t in (0.0, 4.0, 13.3):
        p, dp, ddp = equation_33(t)
        np.testing.assert_allclose(trajectory.sample(t).ee, p, rtol=0, atol=1e-15)
        for value, formula in zip(trajectory.path.derivatives(t), (p, dp, ddp), strict=True):
            np.testing.assert_allclose(value, formula, rtol=0, atol=1e-15)


def test_paper_initial_state(robot, trajectory):
    """The paper's start is q_ref(0) + 0.8 psi0 = q_ref(0) + [0.272, 0.12, 0.24] with dq = dq_ref(0)."""
    q0, dq0 = paper_initial_state(robot)
    sample = trajectory.sample(0.0)
    np.testing.assert_allclose(q0 - sample.q, [0.272, 0.12, 0.24], atol=1e-15)
    np.testing.assert_array_equal(dq0, sample.dq)


def test_unreachable_point_is_a_clear_error(trajectory):
    """A position beyond the arm's reach raises a one-line error naming the reach."""
    with pytest.raises(PpcCosimError, match="out of the arm's reach"):
        trajectory.inverse_kinematics(np.array([2.0, 0.0, 0.25]))


def test_other_arms_are_refused_by_the_cartesian_reference(robot6):
    """The closed-form IK refuses an arm that is not a 3-joint yaw-pitch-pitch arm, saying why."""
    with pytest.raises(RobotDescriptionError, match="6 joints"):
        ReferenceTrajectory(robot6)


def test_adjugate_inverse_matches_lapack():
    """inverse_3x3 equals numpy's LAPACK inverse to 1e-12 on random well-conditioned matrices."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        matrix = rng.normal(size=(3, 3)) + 3.0 * np.eye(3)
        np.testing.assert_allclose(inverse_3x3(matrix), np.linalg.inv(matrix), rtol=1e-12, atol=1e-14)


def test_adjugate_inverse_refuses_singular_and_non_finite_matrices():
    """A rank-2 matrix and one with a NaN give None, not a huge or NaN inverse."""
    singular = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]])
    assert inverse_3x3(singular) is None
    assert inverse_3x3(np.array([[np.nan, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])) is None


def test_joint_rates_solve_the_jacobian_systems(trajectory, robot):
    """dq_ref and ddq_ref solve J dq = dp and J ddq = ddp - dJ dq (LAPACK solve) to 1e-12 along the task."""
    for t in np.linspace(0.0, 20.0, 41):
        sample = trajectory.sample(t)
        jac = robot.ee_jacobian(sample.q)
        _, dp, ddp = equation_33(t)
        dq = np.linalg.solve(jac, dp)
        np.testing.assert_allclose(sample.dq, dq, rtol=1e-12, atol=1e-14)
        ddq = np.linalg.solve(jac, ddp - robot.ee_jacobian_dot(sample.q, dq) @ dq)
        np.testing.assert_allclose(sample.ddq, ddq, rtol=1e-12, atol=1e-13)


def test_singular_configuration_is_a_clear_error(robot):
    """A path through the base axis (shoulder singularity, x = y = 0) fails naming the time."""
    reach = ReferenceTrajectory(robot)
    on_axis = CartesianPath(x0=0.0, vx=0.0, y0=0.0, ay=0.0, z0=reach.l1 + 0.5 * reach.l2, az=0.0)
    with pytest.raises(PpcCosimError, match="singular configuration of the arm at t = 0 s"):
        ReferenceTrajectory(robot, on_axis).sample(0.0)


def test_vectorised_samples_equal_the_per_step_samples_bit_for_bit(trajectory):
    """samples() over the paper's 1 ms grid and at scattered times gives sample()'s floats exactly."""
    rng = np.random.default_rng(17)
    for times in ((0.0 + np.arange(20000) * 1e-3) + 1e-3, np.sort(rng.uniform(0.0, 20.0, 300))):
        block = trajectory.samples(times)
        assert block.count == len(times)
        for k in range(0, len(times), 7):
            sample = trajectory.sample(float(times[k]))
            for name in ("q", "dq", "ddq", "ee"):
                np.testing.assert_array_equal(getattr(block, name)[k], getattr(sample, name), err_msg=name)


def test_vectorised_samples_stop_where_the_reference_cannot_be_computed(robot):
    """A path leaving the arm's reach at t = 1 s: samples() stops before it, and sample() raises there."""
    reach = ReferenceTrajectory(robot)
    leaving = CartesianPath(vx=(reach.l2 + reach.l3 - 0.85 + 0.2) / 1.0)  # x passes the reach near t = 1 s
    trajectory = ReferenceTrajectory(robot, leaving)
    times = np.arange(0.0, 2.0, 1e-3)
    block = trajectory.samples(times)
    assert 0 < block.count < len(times)
    trajectory.sample(float(times[block.count - 1]))
    with pytest.raises(PpcCosimError, match="out of the arm's reach"):
        trajectory.sample(float(times[block.count]))

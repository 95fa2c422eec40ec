"""Tests of ppc_cosim.models.robot: the URDF matches docs/paper-model.md section 1."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ppc_cosim.errors import RobotDescriptionError
from ppc_cosim.models.robot import RobotModel

L1, L2, L3 = 0.25, 0.7, 0.6


def fk_formula(q: np.ndarray) -> np.ndarray:
    """Forward kinematics exactly as printed in docs/paper-model.md section 1."""
    r = L2 * np.cos(q[1]) + L3 * np.cos(q[1] + q[2])
    return np.array([np.cos(q[0]) * r, np.sin(q[0]) * r, L1 + L2 * np.sin(q[1]) + L3 * np.sin(q[1] + q[2])])


def test_forward_kinematics_equals_the_formula(robot):
    """The URDF's end-effector position equals the paper's FK formula to rounding at random q."""
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, size=(200, 3)):
        np.testing.assert_allclose(robot.ee_position(q), fk_formula(q), atol=1e-14, rtol=0)


def test_joint_conventions(robot):
    """q = 0 points the arm along +x, horizontal; positive q2 and q3 raise the links."""
    np.testing.assert_allclose(robot.ee_position(np.zeros(3)), [L2 + L3, 0.0, L1], atol=1e-15)
    assert robot.ee_position(np.array([0.0, 0.1, 0.0]))[2] > L1
    assert robot.ee_position(np.array([0.0, 0.0, 0.1]))[2] > L1
    np.testing.assert_allclose(robot.ee_position(np.array([np.pi / 2, 0, 0]))[:2], [0, L2 + L3], atol=1e-15)


def test_table1_masses_and_centres(robot):
    """Masses, centres of mass and diagonal inertias are those of paper Table 1."""
    masses = [robot.model.inertias[i].mass for i in (1, 2, 3)]
    np.testing.assert_allclose(masses, [33.429, 34.129, 15.612])
    np.testing.assert_allclose(robot.model.inertias[1].lever, [0, 0, -0.7461])
    np.testing.assert_allclose(robot.model.inertias[2].lever, [0.3477, 0, 0])
    np.testing.assert_allclose(robot.model.inertias[3].lever, [0.3142, 0, 0])
    np.testing.assert_allclose(np.diag(robot.model.inertias[2].inertia), [0.3080, 2.4655, 2.3938])


def test_gravity_pulls_along_minus_z(robot):
    """With q2 = q3 = 0 gravity loads joints 2 and 3 by m g times the horizontal lever arms."""
    g = robot.gravity(np.zeros(3))
    m2, m3 = 34.129, 15.612
    np.testing.assert_allclose(g[1], 9.81 * (m2 * 0.3477 + m3 * (L2 + 0.3142)), rtol=1e-12)
    np.testing.assert_allclose(g[2], 9.81 * m3 * 0.3142, rtol=1e-12)
    assert g[0] == pytest.approx(0.0, abs=1e-12)


def test_jacobian_and_its_derivative_are_analytic(robot):
    """J dq and dJ dq equal central differences of FK and of J along the motion."""
    rng = np.random.default_rng(2)
    q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    h = 1e-6
    np.testing.assert_allclose(
        robot.ee_jacobian(q) @ dq,
        (robot.ee_position(q + h * dq) - robot.ee_position(q - h * dq)) / (2 * h),
        atol=1e-9,
    )
    np.testing.assert_allclose(
        robot.ee_jacobian_dot(q, dq),
        (robot.ee_jacobian(q + h * dq) - robot.ee_jacobian(q - h * dq)) / (2 * h),
        atol=1e-8,
    )


def test_dynamics_terms_are_consistent(robot):
    """forward_dynamics inverts M ddq + C dq + G, and C from the Coriolis matrix matches rnea."""
    rng = np.random.default_rng(3)
    q, dq, tau = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-50, 50, 3)
    ddq = robot.forward_dynamics(q, dq, tau)
    mass = robot.mass_matrix(q)
    np.testing.assert_allclose(mass, mass.T, atol=0)
    np.testing.assert_allclose(mass @ ddq + robot.nonlinear_effects(q, dq), tau, atol=1e-10)
    np.testing.assert_allclose(
        robot.coriolis_matrix(q, dq) @ dq + robot.gravity(q), robot.nonlinear_effects(q, dq), atol=1e-10
    )


def test_forward_dynamics_of_float_lists_returns_the_same_floats(robot):
    """forward_dynamics_of on lists gives, as a list, exactly pinocchio's aba on the arrays."""
    rng = np.random.default_rng(5)
    q, dq, tau = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-50, 50, 3)
    expected = pin.aba(robot.model, robot.model.createData(), q, dq, tau).tolist()
    assert robot.forward_dynamics_of(q.tolist(), dq.tolist(), tau.tolist()) == expected


def test_inverse_dynamics_returns_a_new_array_each_call(robot):
    """inverse_dynamics hands out pinocchio's fresh result: a second call leaves the first unchanged."""
    q, dq = np.array([0.3, 1.0, -0.5]), np.array([0.2, -0.1, 0.4])
    first = robot.inverse_dynamics(q, dq, np.ones(3))
    kept = first.copy()
    second = robot.inverse_dynamics(q + 0.1, dq, -np.ones(3))
    assert not np.shares_memory(first, second)
    np.testing.assert_array_equal(first, kept)


def test_scaled_model_scales_m_c_g_exactly(robot):
    """Scaling inertias by f multiplies M, C dq and G by f (the basis of the mismatch)."""
    rng = np.random.default_rng(4)
    q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    heavy = robot.scaled(1.25)
    np.testing.assert_allclose(heavy.mass_matrix(q), 1.25 * robot.mass_matrix(q), rtol=1e-13)
    np.testing.assert_allclose(heavy.gravity(q), 1.25 * robot.gravity(q), rtol=1e-13, atol=1e-20)
    np.testing.assert_allclose(
        heavy.coriolis_matrix(q, dq), 1.25 * robot.coriolis_matrix(q, dq), rtol=1e-12, atol=1e-14
    )
    assert robot.model.inertias[2].mass == pytest.approx(34.129)


def test_six_dof_arm_loads(robot6):
    """The generic 6-DoF URDF loads with n = 6 and consistent dynamics."""
    assert robot6.n == 6
    q, dq = np.linspace(-0.5, 0.5, 6), np.linspace(0.2, -0.3, 6)
    tau = robot6.inverse_dynamics(q, dq, np.ones(6))
    np.testing.assert_allclose(robot6.forward_dynamics(q, dq, tau), np.ones(6), atol=1e-9)


def test_missing_or_bad_urdf_is_a_clear_error(tmp_path):
    """A missing or malformed URDF raises RobotDescriptionError naming the file."""
    with pytest.raises(RobotDescriptionError, match="does not exist"):
        RobotModel.from_urdf(tmp_path / "nope.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint/></robot>")
    with pytest.raises(RobotDescriptionError, match=r"bad\.urdf"):
        RobotModel.from_urdf(bad)


def test_pinocchio_gravity_is_standard(robot):
    """The model uses g = 9.81 m/s^2 along -z, as docs/paper-model.md fixes."""
    np.testing.assert_array_equal(robot.model.gravity.linear, [0.0, 0.0, -9.81])


def test_jacobians_of_many_configurations_are_the_single_ones(robot):
    """ee_jacobians and ee_jacobian_dots of 50 random rows are ee_jacobian and ee_jacobian_dot bit for bit,
    as C-contiguous (N, 3, n) arrays (the layout numpy's matmul then sees)."""
    rng = np.random.default_rng(5)
    qs, dqs = rng.uniform(-2, 2, (50, 3)), rng.uniform(-2, 2, (50, 3))
    jacobians, jacobian_dots = robot.ee_jacobians(qs), robot.ee_jacobian_dots(qs, dqs)
    np.testing.assert_array_equal(jacobians, [robot.ee_jacobian(q) for q in qs])
    np.testing.assert_array_equal(
        jacobian_dots, [robot.ee_jacobian_dot(q, dq) for q, dq in zip(qs, dqs, strict=True)]
    )
    assert jacobians.flags.c_contiguous and jacobian_dots.flags.c_contiguous
    assert jacobians.shape == jacobian_dots.shape == (50, 3, 3)

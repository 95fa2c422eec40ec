"""Tests of ppc_cosim.models.joint_trajectory and ppc_cosim.models.spline (plain numpy, no FMU)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ppc_cosim.errors import ParameterError, PpcCosimError
from ppc_cosim.models.joint_trajectory import JointPath, JointTrajectory
from ppc_cosim.models.spline import NaturalCubicSpline

SINES = JointPath(
    offset=(0.1, -0.5, 1.0), amplitude=(0.3, -0.2, 0.5), frequency=(0.1, 0.25, 0.0), phase_angle=0.7
)


def central_differences(function, t: float, step: float = 1e-5) -> np.ndarray:
    """(f(t + step) - f(t - step)) / (2 step): the derivative by finite differences."""
    return (function(t + step) - function(t - step)) / (2.0 * step)


def write_table(path: Path, times: np.ndarray, q: np.ndarray, header: str | None = "t,q1,q2") -> Path:
    """A CSV table of rows t, q_1..q_n (with an optional header line)."""
    lines = [header] if header else []
    lines += [",".join(repr(float(v)) for v in (t, *row)) for t, row in zip(times, q, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


def known_function(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q = (sin t + 0.2 t, -0.5 sin t) and its derivatives: zero curvature at t = 0 and t = pi."""
    t = np.asarray(t, dtype=float)[:, None]
    q = np.hstack([np.sin(t) + 0.2 * t, -0.5 * np.sin(t)])
    dq = np.hstack([np.cos(t) + 0.2, -0.5 * np.cos(t)])
    ddq = np.hstack([-np.sin(t), 0.5 * np.sin(t)])
    return q, dq, ddq


def test_sines_follow_the_formula():
    """q_ref = offset + amplitude sin(2 pi f t + phase_angle), dq_ref and ddq_ref its analytic derivatives."""
    trajectory = JointTrajectory(SINES, 3)
    t = 3.7
    omega = 2 * math.pi * np.array([0.1, 0.25, 0.0])
    angle = omega * t + 0.7
    q, dq, ddq = trajectory.sample(t)
    np.testing.assert_allclose(q, [0.1, -0.5, 1.0] + np.array([0.3, -0.2, 0.5]) * np.sin(angle), atol=1e-15)
    np.testing.assert_allclose(dq, np.array([0.3, -0.2, 0.5]) * omega * np.cos(angle), atol=1e-15)
    np.testing.assert_allclose(ddq, -np.array([0.3, -0.2, 0.5]) * omega**2 * np.sin(angle), atol=1e-15)


@pytest.mark.parametrize("t", [0.0, 1.3, 7.9])
def test_sine_derivatives_are_finite_differences_of_q_ref(t):
    """dq_ref and ddq_ref of the sines equal central differences of q_ref and dq_ref."""
    trajectory = JointTrajectory(SINES, 3)
    np.testing.assert_allclose(
        trajectory.sample(t)[1], central_differences(lambda s: trajectory.sample(s)[0], t), atol=1e-9
    )
    np.testing.assert_allclose(
        trajectory.sample(t)[2], central_differences(lambda s: trajectory.sample(s)[1], t), atol=1e-9
    )


def test_one_sample_of_the_sines_is_the_vectorised_row_bit_for_bit():
    """sample(t) of the sines equals the row of samples(times) at t exactly, for any joint values."""
    params = JointPath(
        offset=(0.1, -0.2, 0.3),
        amplitude=(0.5, 0.25, 1.5),
        frequency=(0.3, 1.7, 0.05),
        phase_angle=(0, 1, -2),
    )
    trajectory = JointTrajectory(params, 3)
    times = np.concatenate([np.arange(0.0, 5.0, 0.013), np.random.default_rng(3).uniform(-500, 500, 200)])
    rows = trajectory.samples(times)
    for k, t in enumerate(times.tolist()):
        for one, many in zip(trajectory.sample(t), rows, strict=True):
            assert one.tobytes() == many[k].tobytes()


def test_a_scalar_is_broadcast_to_every_joint():
    """A scalar field gives every joint the same value (six joints here)."""
    q, _, _ = JointTrajectory(JointPath(offset=0.4, amplitude=0.0), 6).sample(2.0)
    np.testing.assert_array_equal(q, np.full(6, 0.4))


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("frequency", -0.1, "every element >= 0"),
        ("amplitude", math.nan, "a finite real number"),
        ("offset", "high", "a real number"),
        ("table", 3, "a file name"),
    ],
)
def test_bad_parameters_name_field_value_and_range(field, value, expected):
    """A bad value is refused by a ParameterError naming the field, the value and what was expected."""
    with pytest.raises(ParameterError) as caught:
        JointPath(**{field: value})
    assert caught.value.field == field and expected in str(caught.value)


def test_a_vector_of_the_wrong_length_is_refused():
    """Three offsets for a six-joint arm is a ParameterError naming offset."""
    with pytest.raises(ParameterError, match=r"offset = .*one per joint"):
        JointTrajectory(JointPath(offset=(0.1, 0.2, 0.3)), 6)


def test_spline_interpolates_its_knots_and_is_c2():
    """The spline passes through every knot, and y, y', y'' agree from both sides of an inner knot."""
    rng = np.random.default_rng(4)
    knots = np.cumsum(rng.uniform(0.1, 1.0, 12))
    values = rng.normal(size=(12, 2))
    spline = NaturalCubicSpline(knots, values)
    np.testing.assert_allclose(spline.evaluate(knots)[0], values, atol=1e-13)
    for knot in knots[1:-1]:
        left, right = spline.evaluate(np.array([knot - 1e-9])), spline.evaluate(np.array([knot + 1e-9]))
        for a, b in zip(left, right, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-6)
    np.testing.assert_allclose(spline.evaluate(knots[[0, -1]])[2], 0.0, atol=1e-12)  # natural ends


def test_table_reproduces_a_known_function(tmp_path):
    """A table of q(t) = (sin t + 0.2 t, -0.5 sin t) at 201 rows over [0, pi]: q_ref, dq_ref, ddq_ref
    match the function and its analytic derivatives (spline errors O(h^4), O(h^3), O(h^2))."""
    knots = np.linspace(0.0, math.pi, 201)
    table = write_table(tmp_path / "q.csv", knots, known_function(knots)[0])
    trajectory = JointTrajectory(JointPath(table=str(table)), 2)
    times = np.linspace(0.0, math.pi, 997)
    got = trajectory.samples(times)
    for actual, expected, tolerance in zip(got, known_function(times), (1e-9, 1e-6, 1e-3), strict=True):
        np.testing.assert_allclose(actual, expected, atol=tolerance, rtol=0)


@pytest.mark.parametrize("t", [0.05, 1.234, 3.0])
def test_table_derivatives_are_finite_differences_of_q_ref(tmp_path, t):
    """dq_ref and ddq_ref of a table are the derivatives of its interpolant q_ref (central differences)."""
    knots = np.array([0.0, 0.4, 1.0, 1.1, 2.0, 3.2])
    q = np.column_stack([np.cos(3 * knots), knots**2])
    trajectory = JointTrajectory(JointPath(table=str(write_table(tmp_path / "q.csv", knots, q))), 2)
    np.testing.assert_allclose(
        trajectory.sample(t)[1], central_differences(lambda s: trajectory.sample(s)[0], t, 1e-6), atol=1e-7
    )
    np.testing.assert_allclose(
        trajectory.sample(t)[2], central_differences(lambda s: trajectory.sample(s)[1], t, 1e-6), atol=1e-6
    )


def test_a_relative_table_is_read_from_the_base_folder(tmp_path):
    """A relative table path is taken from ``base`` (an FMU's resources folder), a header is optional."""
    write_table(tmp_path / "q.csv", np.array([0.0, 1.0]), np.array([[0.0, 1.0], [2.0, 3.0]]), header=None)
    q, dq, _ = JointTrajectory(JointPath(table="q.csv"), 2, base=tmp_path).sample(0.5)
    np.testing.assert_allclose(q, [1.0, 2.0])
    np.testing.assert_allclose(dq, [2.0, 2.0])


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("t,q1,q2\n0,0,0\n1,1\n", "3 numbers per row .* data row 2"),
        ("0,0,0\n1,1,1\n1,2,2\n", r"strictly increasing times t \(data row 3 does not\)"),
        ("0,0,0\n", "at least 2 rows"),
        ("0,0,0\n1,nan,0\n", "finite numbers"),
    ],
)
def test_a_bad_table_is_refused_in_one_line(tmp_path, text, expected):
    """A malformed table is a one-line ParameterError naming table, the file and the problem."""
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ParameterError, match=expected) as caught:
        JointTrajectory(JointPath(table=str(path)), 2)
    assert caught.value.field == "table" and str(path) in str(caught.value) and "\n" not in str(caught.value)


def test_a_missing_table_is_refused(tmp_path):
    """A table file that does not exist is a ParameterError naming the file."""
    with pytest.raises(ParameterError, match="readable CSV file"):
        JointTrajectory(JointPath(table=str(tmp_path / "none.csv")), 2)


def test_a_table_must_cover_the_experiment(tmp_path):
    """A table over [0, 2] s accepts a 0-2 s experiment, refuses a 0-5 s one, and is not extrapolated."""
    table = write_table(tmp_path / "q.csv", np.array([0.0, 1.0, 2.0]), np.zeros((3, 2)))
    trajectory = JointTrajectory(JointPath(table=str(table)), 2)
    trajectory.check_covers(0.0, 2.0)
    with pytest.raises(ParameterError, match=r"covering the experiment \[0, 5\] s .*\[0, 2\] s"):
        trajectory.check_covers(0.0, 5.0)
    with pytest.raises(PpcCosimError, match="outside the trajectory table"):
        trajectory.sample(2.5)


def test_quintic_via_points_pass_every_row_at_rest(tmp_path):
    """interpolation = "quintic": q_ref passes every row with dq_ref = ddq_ref = 0 there, and at the
    middle of a segment is the mean of its rows moving at 15/8 d / h (the quintic's formula)."""
    knots = np.array([0.0, 1.0, 3.0])
    q = np.array([[0.0, 1.0], [2.0, -1.0], [1.0, 0.5]])
    table = write_table(tmp_path / "q.csv", knots, q)
    trajectory = JointTrajectory(JointPath(table=str(table), interpolation="quintic"), 2)
    at_rows = trajectory.samples(knots)
    np.testing.assert_allclose(at_rows[0], q, atol=1e-15)
    np.testing.assert_allclose(at_rows[1], 0.0, atol=1e-15)
    np.testing.assert_allclose(at_rows[2], 0.0, atol=1e-12)
    middle, velocity, _ = trajectory.sample(2.0)
    np.testing.assert_allclose(middle, (q[1] + q[2]) / 2, atol=1e-15)
    np.testing.assert_allclose(velocity, 15 / 8 * (q[2] - q[1]) / 2.0, atol=1e-15)


@pytest.mark.parametrize("t", [0.3, 1.7, 2.9])
def test_quintic_derivatives_are_finite_differences_of_q_ref(tmp_path, t):
    """dq_ref and ddq_ref of the quintic via points are central differences of q_ref and dq_ref."""
    table = write_table(tmp_path / "q.csv", np.array([0.0, 1.0, 3.0]), np.array([[0, 1], [2, -1], [1, 0.5]]))
    trajectory = JointTrajectory(JointPath(table=str(table), interpolation="quintic"), 2)
    np.testing.assert_allclose(
        trajectory.sample(t)[1], central_differences(lambda s: trajectory.sample(s)[0], t, 1e-6), atol=1e-7
    )
    np.testing.assert_allclose(
        trajectory.sample(t)[2], central_differences(lambda s: trajectory.sample(s)[1], t, 1e-6), atol=1e-6
    )


def test_an_unknown_interpolation_is_refused():
    """interpolation = "linear" is a ParameterError naming the field and the two choices."""
    with pytest.raises(
        ParameterError, match="interpolation = 'linear' is invalid: expected 'spline' or 'quintic'"
    ):
        JointPath(interpolation="linear")

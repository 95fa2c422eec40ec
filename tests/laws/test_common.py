"""Tests shared by the four control laws: sig, computed torque, inputs, sampled-data state."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ppc_cosim.errors import NonFiniteError, ParameterError
from ppc_cosim.models.laws import LAWS, PpcStsmcParameters, sig
from ppc_cosim.models.laws.common import guarded_power, sgn, terminal_exponents, terminal_powers

ALL_LAWS = list(LAWS)


def test_sig_is_the_signed_power_of_eq_2():
    """sig(x)^a = |x|^a sgn(x), with sig(x)^0 = sgn(x) and sgn(0) = 0 (eq. 1)."""
    x = np.array([-8.0, -0.25, 0.0, 0.25, 8.0])
    np.testing.assert_allclose(sig(x, 1.0 / 3.0), [-2.0, -(0.25 ** (1 / 3)), 0.0, 0.25 ** (1 / 3), 2.0])
    np.testing.assert_array_equal(sig(x, 0.0), [-1.0, -1.0, 0.0, 1.0, 1.0])
    np.testing.assert_array_equal(sig(x, 1.0), x)
    np.testing.assert_allclose(sig(-x, 1.5), -sig(x, 1.5))


def test_guarded_power_is_bounded_at_the_guard():
    """|e|^(k-1) equals the exact power above the guard and guard^(k-1) below it (finite at e = 0)."""
    e = np.array([0.0, 1e-9, 1e-6, 1e-3, -0.5])
    values = guarded_power(e, 0.7, 1e-6)
    np.testing.assert_allclose(values[:3], (1e-6) ** -0.3)
    np.testing.assert_allclose(values[3:], np.abs(e[3:]) ** -0.3)


@pytest.mark.parametrize("name", ALL_LAWS)
def test_zero_error_gives_the_nominal_computed_torque(name, make_law, robot, reference):
    """With q = q_ref and dq = dq_ref at the first sample, tau = M^ ddq_ref + C^ dq + G^ (no disturbance)."""
    law = make_law(name)
    sample = reference.sample(3.0)
    output = law.compute(3.0, sample.q, sample.dq, sample.q, sample.dq, sample.ddq)
    expected = robot.mass_matrix(sample.q) @ sample.ddq + robot.nonlinear_effects(sample.q, sample.dq)
    np.testing.assert_allclose(output.tau, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(output.e, np.zeros(3))
    np.testing.assert_array_equal(output.S, np.zeros(3))


@pytest.mark.parametrize("name", ALL_LAWS)
@pytest.mark.parametrize("input_index", range(5))
def test_non_finite_input_is_named(name, input_index, make_law, reference):
    """A NaN or infinite input raises NonFiniteError naming the FMI variable, e.g. 'input dq[2]'."""
    law = make_law(name)
    sample = reference.sample(0.0)
    inputs = [sample.q, sample.dq, sample.q.copy(), sample.dq.copy(), sample.ddq]
    inputs = [np.array(v, dtype=float) for v in inputs]
    inputs[input_index][1] = np.nan if input_index % 2 else np.inf
    with pytest.raises(NonFiniteError, match=r"input (q|dq|q_ref|dq_ref|ddq_ref)\[2\]") as info:
        law.compute(0.0, *inputs)
    assert info.value.what.startswith(f"input {['q', 'dq', 'q_ref', 'dq_ref', 'ddq_ref'][input_index]}[2]")


@pytest.mark.parametrize("name", ALL_LAWS)
def test_compute_is_pure_and_advance_commits(name, make_law, reference, paper_start):
    """compute() twice gives the same output; state changes only in advance(), which needs a compute()."""
    law = make_law(name)
    q0, dq0 = paper_start
    sample = reference.sample(0.0)
    with pytest.raises(RuntimeError):
        law.advance(1e-3)
    first = law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    before = law.get_state()
    again = law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    np.testing.assert_array_equal(first.tau, again.tau)
    assert law.get_state() == before
    law.advance(1e-3)
    with pytest.raises(RuntimeError):
        law.advance(1e-3)


@pytest.mark.parametrize("name", ALL_LAWS)
def test_state_round_trips_through_json(name, make_law, reference, paper_start):
    """get_state() is JSON-serialisable and set_state() of it reproduces the following torques exactly."""
    law = make_law(name)
    q, dq = (np.array(v) for v in paper_start)
    h = 1e-3
    for k in range(50):
        sample = reference.sample(k * h)
        law.compute(k * h, q, dq, sample.q, sample.dq, sample.ddq)
        law.advance(h)
        q = q - 0.001 * (q - sample.q)
    saved = json.loads(json.dumps(law.get_state()))
    sample = reference.sample(50 * h)
    expected = law.compute(50 * h, q, dq, sample.q, sample.dq, sample.ddq).tau
    law.advance(h)
    law.reset()
    law.set_state(saved)
    replay = law.compute(50 * h, q, dq, sample.q, sample.dq, sample.ddq).tau
    np.testing.assert_array_equal(replay, expected)


@pytest.mark.parametrize("name", ALL_LAWS)
def test_laws_follow_the_robot_joint_count(name, robot6):
    """On a 6-joint arm every law returns 6 torques (the joint count comes from the robot description)."""
    law_class = LAWS[name]
    params = law_class.parameters_class(
        **({"psi0": 0.5} if name == "PPC_STSMC" else {"switching_gain": 5.0}),
        **({"a40": 200.0} if name == "PPC_STSMC" else {}),
    )
    law = law_class(robot6, params)
    q = np.linspace(-0.5, 0.5, 6)
    output = law.compute(0.0, q + 0.1, np.zeros(6), q, np.zeros(6), np.zeros(6))
    assert output.tau.shape == (6,)
    assert np.all(np.isfinite(output.tau))


def test_per_joint_parameter_of_the_wrong_length_is_refused(robot6):
    """The paper's three psi0 values on a 6-joint arm raise a ParameterError naming psi0."""
    with pytest.raises(ParameterError, match="psi0"):
        LAWS["PPC_STSMC"](robot6, PpcStsmcParameters(a40=200.0))


def test_sgn_is_numpys_sign_for_each_float():
    """sgn(x) of one float equals np.sign(x) bit for bit, zeros (either sign) and NaN included."""
    values = [-2.5, -1e-300, -0.0, 0.0, 1e-300, 3.0, -np.inf, np.inf, np.nan]
    got = np.array([sgn(x) for x in values])
    assert got.tobytes() == np.sign(np.array(values)).tobytes()


@pytest.mark.parametrize("n", [3, 6])
def test_terminal_powers_are_the_floats_of_sig_and_guarded_power(n):
    """terminal_powers gives sgn(e) |e|^k = sig(e)^k and guarded_power(e, k, guard) bit for bit (numpy's
    power, which differs from Python's ** in the last bit for some e), zeros and tiny errors included."""
    rng = np.random.default_rng(5)
    k, guard = 0.7, 1e-6
    for _ in range(500):
        e = (
            rng.normal(0.0, 1.0, n)
            * 10.0 ** rng.uniform(-9.0, 1.0, n)
            * rng.choice([1.0, 0.0], n, p=[0.9, 0.1])
        )
        powers, guarded = terminal_powers(e.tolist(), terminal_exponents(k, n), guard)
        signed = [sgn(x) * power for x, power in zip(e.tolist(), powers, strict=True)]
        assert signed == sig(e, k).tolist()
        assert guarded == guarded_power(e, k, guard).tolist()


def test_computed_torque_returns_a_new_array_each_time(make_law, reference):
    """Two computed torques never share memory: the first is unchanged by the second (no copy needed)."""
    law = make_law("SMC")
    sample = reference.sample(1.0)
    first = law.computed_torque(sample.q, sample.dq, sample.ddq)
    kept = first.copy()
    second = law.computed_torque(sample.q + 0.1, sample.dq, -sample.ddq)
    assert not np.shares_memory(first, second)
    np.testing.assert_array_equal(first, kept)

"""Tests of the proposed controller (paper eqs. 11-28) as plain Python."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from ppc_cosim.errors import NonFiniteError, ParameterError, PrescribedPerformanceError
from ppc_cosim.models.laws import GainConditionWarning, PpcStsmc, PpcStsmcParameters, sig
from ppc_cosim.models.plant import PlantParameters

NOMINAL_PLANT = PlantParameters(
    mismatch=0.0, coulomb=0.0, viscous=0.0, disturbance_amplitude=0.0, integrator="euler", substeps=1
)
PAPER_PLANT = PlantParameters(integrator="euler", substeps=1)
PSI0 = np.array([0.34, 0.15, 0.30])
"""psi(0) of Table 3, rad."""


def error_trajectory(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth joint error e(t) inside the envelope near t = 0.5 s, with de/dt and d2e/dt2."""
    e = np.array([0.05 * math.sin(2.0 * t) + 0.03, -0.04 * math.cos(3.0 * t), 0.02 * t**2 - 0.01])
    de = np.array([0.1 * math.cos(2.0 * t), 0.12 * math.sin(3.0 * t), 0.04 * t])
    dde = np.array([-0.2 * math.sin(2.0 * t), 0.36 * math.cos(3.0 * t), 0.04])
    return e, de, dde


@pytest.fixture
def law(make_law) -> PpcStsmc:
    """The proposed law with the paper's gains."""
    return make_law("PPC_STSMC")


def central_difference(function, t: float, step: float = 1e-6) -> np.ndarray:
    """(f(t + step) - f(t - step)) / (2 step)."""
    return (function(t + step) - function(t - step)) / (2.0 * step)


def test_defaults_are_the_papers_table_3_and_model_spec():
    """The defaults are those of Table 3 and docs/paper-model.md section 4."""
    p = PpcStsmcParameters()
    assert p.psi0 == (0.34, 0.15, 0.30) and p.psi_inf == 0.001
    assert (p.dl, p.du, p.mu) == (1.0, 1.0, 1.5)
    assert (p.rho1, p.rho0) == (50.0, 10.0)
    assert (p.eps_phi, p.a10, p.a20, p.a30, p.a40) == (3.0, 2.0, 6.0, 10.0, 100.0)
    assert (p.phi0, p.delta_w) == (1.0, 0.001)


def test_transformed_error_derivatives_match_finite_differences(law):
    """dpsi, ddpsi, s2 = ds1/dt, dxi/dt, theta2 = dtheta1/dt - dde and ds2/dt (eq. 19) match differences."""
    t = 0.5

    def perf(time):
        e, de, _ = error_trajectory(time)
        return law.performance(time, e, de)

    _, _, dde = error_trajectory(t)
    now = perf(t)
    assert np.all(np.abs(now.eps) < 1.0)

    def derivative(name):
        return central_difference(lambda time: getattr(perf(time), name), t)

    np.testing.assert_allclose(derivative("psi"), now.dpsi, rtol=1e-7)
    np.testing.assert_allclose(derivative("dpsi"), now.ddpsi, rtol=1e-7)
    np.testing.assert_allclose(derivative("s1"), now.s2, rtol=1e-7)
    np.testing.assert_allclose(derivative("xi"), now.dxi, rtol=1e-7)
    np.testing.assert_allclose(derivative("theta1") - dde, now.theta2, rtol=1e-6, atol=1e-9)
    eq19 = now.dxi * now.theta1 + now.xi * (dde + now.theta2)
    np.testing.assert_allclose(derivative("s2"), eq19, rtol=1e-7)


def test_per_joint_floats_match_a_vectorised_numpy_transcription(law):
    """The per-joint floats equal eqs. 12-19 and the eq. 22 integrand written in numpy, to 1e-13 relative."""
    p = law.params
    psi0, psi_inf = np.asarray(p.psi0), p.psi_inf
    for t in (0.0, 0.37, 2.0, 9.5):
        e, de, _ = error_trajectory(t)
        e = e * np.exp(-p.mu * t)
        psi = (psi0 - psi_inf) * np.exp(-p.mu * t) + psi_inf
        dpsi = -p.mu * (psi - psi_inf)
        ddpsi = p.mu**2 * (psi - psi_inf)
        eps = e / psi
        s1 = 0.5 * np.log((eps + p.dl) / (p.du - eps))
        xi = (1.0 / (2.0 * psi)) * (1.0 / (eps + p.dl) - 1.0 / (eps - p.du))
        theta1 = de - e * dpsi / psi
        theta2 = -de * dpsi / psi - e * ddpsi / psi + e * dpsi**2 / psi**2
        deps = theta1 / psi
        dxi = -dpsi / (2.0 * psi**2) * (1.0 / (eps + p.dl) - 1.0 / (eps - p.du)) + (1.0 / (2.0 * psi)) * (
            -deps / (eps + p.dl) ** 2 + deps / (eps - p.du) ** 2
        )
        sample = law.performance(t, e, de)
        expected = dict(psi=psi, dpsi=dpsi, ddpsi=ddpsi, eps=eps, s1=s1, xi=xi, dxi=dxi)
        expected.update(theta1=theta1, theta2=theta2, s2=xi * theta1)
        # dxi is a difference of terms much larger than itself: compare it to the size of its terms
        dxi_terms = np.abs(dpsi / (2.0 * psi**2) * (1.0 / (eps + p.dl) - 1.0 / (eps - p.du))) + np.abs(
            deps / (2.0 * psi) * (1.0 / (eps + p.dl) ** 2 + 1.0 / (eps - p.du) ** 2)
        )
        scale = dict(dxi=dxi_terms)
        for name, value in expected.items():
            size = scale.get(name, np.abs(value))
            assert np.all(np.abs(getattr(sample, name) - value) <= 1e-13 * size + 1e-15), (name, t)
        rate = sig(p.rho1 * (sig(sample.s2, 1.5) + p.rho0 * sample.s1), 1.0 / 3.0)
        np.testing.assert_allclose(law.surface_rate(sample.s1, sample.s2), rate, rtol=1e-13)


@pytest.mark.parametrize("error", [[0.34, 0.0, 0.0], [0.0, -0.15, 0.0], [0.0, 0.0, 0.5]])
def test_performance_outside_the_envelope_is_refused(law, error):
    """An error on the bound (e = +-psi0) or beyond is a ParameterError on e saying why; just inside, none."""
    with pytest.raises(ParameterError) as info:
        law.performance(0.0, np.array(error), np.zeros(3))
    assert info.value.field == "e" and info.value.value == error
    expected = "errors strictly inside -dl psi < e < du psi"
    assert str(info.value) == f"e = {error!r} is invalid: expected {expected}"
    inside = np.array(error) * (1.0 - 1e-9) * np.array([1.0, 1.0, 0.6])
    assert np.all(np.abs(law.performance(0.0, inside, np.zeros(3)).eps) < 1.0)


def test_performance_function_and_transformation_of_eqs_12_and_17(law):
    """psi(0) = psi0, psi -> psi_inf, and s1 inverts sigma(s1) of eq. 16: eps = tanh(s1) for dl = du = 1."""
    zero = np.zeros(3)
    start = law.performance(0.0, zero, zero)
    np.testing.assert_allclose(start.psi, PSI0)
    late = law.performance(50.0, zero, zero)
    np.testing.assert_allclose(late.psi, 0.001, rtol=1e-12)
    e = np.array([0.2, -0.1, 0.05])
    sample = law.performance(0.0, e, zero)
    np.testing.assert_allclose(np.tanh(sample.s1), e / PSI0, rtol=1e-12)


def test_torque_is_eq_26_term_by_term(law, robot, reference, closed_loop):
    """After 300 ms on the uncertain plant, tau equals -M^ xi^-1 (u_eq + u_r) built from C^ and G^."""
    closed_loop(law, 0.3, PAPER_PLANT)
    t = 0.3
    sample = reference.sample(t)
    q = sample.q + np.array([0.01, -0.004, 0.006])
    dq = sample.dq + np.array([-0.02, 0.01, 0.03])
    tau = law.compute(t, q, dq, sample.q, sample.dq, sample.ddq).tau

    p = law.params
    e, de = q - sample.q, dq - sample.dq
    perf = law.performance(t - law.t0, e, de)
    S = perf.s2 - law.s2_0 + law.surface_integral
    phi = law.phi
    u_r = p.a10 * np.sqrt(phi) * sig(S, 0.5) + p.a20 * phi * S + law.reaching_integral
    mass = robot.mass_matrix(q)
    A = -np.linalg.solve(mass, robot.coriolis_matrix(q, dq) @ dq + robot.gravity(q))
    surface_term = sig(p.rho1 * (sig(perf.s2, 1.5) + p.rho0 * perf.s1), 1.0 / 3.0)
    u_eq = perf.dxi * perf.theta1 + surface_term + perf.xi * (A - sample.ddq + perf.theta2)
    expected = -mass @ ((u_eq + u_r) / perf.xi)
    assert np.all(np.abs(S) > 0.0)
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9)


def test_s2_at_the_first_sample_makes_S_start_at_zero(law, reference, paper_start):
    """S(0) = 0 although s2(0) != 0, and the surface integral grows by h times the eq. 22 integrand."""
    q0, dq0 = paper_start
    sample = reference.sample(0.0)
    first = law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    perf = law.performance(0.0, q0 - sample.q, dq0 - sample.dq)
    assert np.all(np.abs(perf.s2) > 1.0)
    np.testing.assert_array_equal(first.S, np.zeros(3))
    law.advance(1e-3)
    np.testing.assert_array_equal(law.s2_0, perf.s2)
    np.testing.assert_allclose(law.surface_integral, 1e-3 * law.surface_rate(perf.s1, perf.s2))
    np.testing.assert_array_equal(law.reaching_integral, np.zeros(3))


def test_phi_adapts_only_outside_the_dead_zone(law, reference, paper_start):
    """dphi/dt = eps_phi where |S| >= delta_w and 0 elsewhere (eq. 6), joint by joint."""
    q0, dq0 = paper_start
    sample = reference.sample(0.0)
    law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    law.advance(1e-3)
    state = law.get_state()
    state["surface_integral"] = [0.0, 0.5, -0.5]  # S = s2 - s2(0) + integral: large on joints 2, 3
    state["phi"] = [1.0, 1.0, 1.0]
    law.set_state(state)
    output = law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    assert abs(output.S[0]) < law.params.delta_w <= min(abs(output.S[1]), abs(output.S[2]))
    law.advance(0.01)
    np.testing.assert_allclose(law.phi, [1.0, 1.0 + 0.01 * 3.0, 1.0 + 0.01 * 3.0])


def test_nominal_robot_stays_in_the_envelope_and_converges(law, closed_loop):
    """On the nominal robot (Euler 1 ms) errors stay inside -psi < e < psi and are below 1e-5 rad by 4 s."""
    record = closed_loop(law, 6.0, NOMINAL_PLANT)
    error = record.q - record.q_ref
    psi = (np.array([0.34, 0.15, 0.30]) - 0.001) * np.exp(-1.5 * record.t[:, None]) + 0.001  # eq. 12
    assert np.all(np.abs(error) < psi)
    late = record.t >= 4.0
    assert np.all(np.abs(error[late]) < 1e-5)
    assert np.all(np.abs(error[late] / psi[late]) < 0.01)


def test_initial_error_outside_the_envelope_is_a_clear_error(law, reference):
    """e(0) = 1.2 psi0 on joint 2 raises a ParameterError naming psi0[2] at the first sample."""
    sample = reference.sample(0.0)
    q0 = sample.q + np.array([0.0, 1.2 * PSI0[1], 0.0])
    with pytest.raises(ParameterError, match="cannot hold from the start") as info:
        law.compute(0.0, q0, sample.dq, sample.q, sample.dq, sample.ddq)
    assert info.value.field == "psi0[2]"
    assert not law.started


def test_envelope_violation_during_a_run_names_joint_time_and_bound(law, reference, paper_start):
    """Once started, e/psi >= 1 raises PrescribedPerformanceError (joint, t, bound); inside, tau is finite."""
    q0, dq0 = paper_start
    sample = reference.sample(0.0)
    law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    law.advance(1e-3)
    later = reference.sample(0.2)
    psi = law.performance(0.2, np.zeros(3), np.zeros(3)).psi
    q = later.q + np.array([0.5, 0.5, 1.0]) * psi
    with pytest.raises(PrescribedPerformanceError, match="joint 3") as info:
        law.compute(0.2, q, later.dq, later.q, later.dq, later.ddq)
    assert info.value.joint == 3 and info.value.time == 0.2 and info.value.bound == 1.0
    q = later.q + np.array([0.5, 0.5, 1.0 - 1e-12]) * psi
    output = law.compute(0.2, q, later.dq, later.q, later.dq, later.ddq)
    assert np.all(np.isfinite(output.tau))


@pytest.mark.parametrize(
    ("changes", "field", "expected"),
    [
        ({"psi0": (0.001, 0.15, 0.3)}, "psi0", "> psi_inf"),
        ({"psi_inf": 0.0}, "psi_inf", "> 0"),
        ({"psi_inf": -0.001}, "psi_inf", "> 0"),
        ({"mu": 0.0}, "mu", "> 0"),
        ({"dl": 0.0}, "dl", "> 0"),
        ({"du": -1.0}, "du", "> 0"),
        ({"rho1": 0.0}, "rho1", "> 0"),
        ({"rho0": float("nan")}, "rho0", "finite"),
        ({"a10": 0.0}, "a10", "> 0"),
        ({"a20": -6.0}, "a20", "> 0"),
        ({"a30": 0.0}, "a30", "> 0"),
        ({"a40": 0.0}, "a40", "> 0"),
        ({"phi0": 0.0}, "phi0", "> 0"),
        ({"delta_w": 0.0}, "delta_w", "> 0"),
        ({"eps_phi": -3.0}, "eps_phi", ">= 0"),
        ({"phi_max": 0.5}, "phi_max", ">= phi0"),
    ],
)
def test_parameter_validation_names_field_value_and_range(changes, field, expected):
    """A gain out of its range raises ParameterError naming the field, the value and the allowed range."""
    with pytest.raises(ParameterError) as info:
        PpcStsmcParameters(**changes)
    assert info.value.field == field
    assert expected in str(info.value)
    assert repr(changes[field])[:6] in str(info.value)


def test_paper_gains_violate_lemma_2_and_warn(robot):
    """The paper's gains give 4 a30 a40 = 4000 < (8 a30 + 9 a10^2) a20^2 = 4176: a warning naming both."""
    assert PpcStsmcParameters().lemma2() == (4000.0, 4176.0)
    with pytest.warns(GainConditionWarning, match=r"4000 < .* = 4176"):
        PpcStsmc(robot)


def test_gains_satisfying_lemma_2_do_not_warn(robot):
    """a40 = 110 gives 4400 >= 4176: no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        PpcStsmc(robot, PpcStsmcParameters(a40=110.0))


def test_phi_max_bounds_the_adaptive_gain(make_law, reference, paper_start):
    """With phi_max = 1.02 the gain stops at 1.02 however long |S| >= delta_w."""
    law = make_law("PPC_STSMC", PpcStsmcParameters(phi_max=1.02))
    q0, dq0 = paper_start
    sample = reference.sample(0.0)
    law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    law.advance(1e-3)
    law.surface_integral = np.array([1.0, 1.0, 1.0])
    for _ in range(3):
        law.compute(1e-3, q0, dq0, sample.q, sample.dq, sample.ddq)
        law.advance(0.005)
    np.testing.assert_allclose(law.phi, [1.02, 1.02, 1.02])


def test_overflowing_float_arithmetic_is_a_non_finite_torque(law, reference):
    """A finite but huge joint speed (1e250 rad/s) overflows sig(s2)^(3/2): NonFiniteError("output tau")."""
    sample = reference.sample(0.0)
    dq = sample.dq + np.array([1e250, 0.0, 0.0])
    with pytest.raises(NonFiniteError, match="output tau") as info:
        law.compute(0.0, sample.q, dq, sample.q, sample.dq, sample.ddq)
    assert info.value.what == "output tau" and info.value.time == 0.0


def test_per_joint_states_read_and_write_as_arrays(law, reference, paper_start):
    """phi, s2_0 and the two integrals read as fresh float arrays and take arrays (or lists) when set."""
    q0, dq0 = paper_start
    sample = reference.sample(0.0)
    law.compute(0.0, q0, dq0, sample.q, sample.dq, sample.ddq)
    law.advance(1e-3)
    for name in ("phi", "s2_0", "surface_integral", "reaching_integral"):
        value = getattr(law, name)
        assert isinstance(value, np.ndarray) and value.dtype == float and value.shape == (3,)
        value[0] = 123.0  # a copy: the law's state is unchanged
        assert getattr(law, name)[0] != 123.0
        setattr(law, name, [1.0, 2.0, 3.0])
        np.testing.assert_array_equal(getattr(law, name), [1.0, 2.0, 3.0])
        assert law.get_state()[name] == [1.0, 2.0, 3.0]

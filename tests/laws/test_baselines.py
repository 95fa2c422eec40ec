"""Tests of the SMC, TSMC and FTSMC baselines (paper eqs. 30-32) as plain Python."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ppc_cosim.errors import ParameterError
from ppc_cosim.models.laws import LAWS, FtsmcParameters, SmcParameters, TsmcParameters
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters

BASELINES = ["SMC", "TSMC", "FTSMC"]


def error_trajectory(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth joint error e(t) away from zero near t = 0.5 s, with de/dt and d2e/dt2."""
    e = np.array([0.05 * math.sin(2.0 * t) + 0.03, -0.04 * math.cos(3.0 * t) - 0.01, 0.02 * t**2 + 0.01])
    de = np.array([0.1 * math.cos(2.0 * t), 0.12 * math.sin(3.0 * t), 0.04 * t])
    dde = np.array([-0.2 * math.sin(2.0 * t), 0.36 * math.cos(3.0 * t), 0.04])
    return e, de, dde


@pytest.mark.parametrize("name", BASELINES)
def test_surface_derivative_matches_finite_differences(name, make_law):
    """dS/dt = dde + surface_rate(e, de) matches a central difference of S(e(t), de(t))."""
    law = make_law(name)
    t, step = 0.5, 1e-6
    _, _, dde = error_trajectory(t)

    def surface(time):
        e, de, _ = error_trajectory(time)
        return law.surface(e, de)[0]

    numeric = (surface(t + step) - surface(t - step)) / (2.0 * step)
    e, de, _ = error_trajectory(t)
    np.testing.assert_allclose(numeric, dde + law.surface(e, de)[1], rtol=1e-7)


@pytest.mark.parametrize("name", BASELINES)
def test_equivalent_control_is_exact_on_the_nominal_model(name, make_law, robot, reference):
    """On the nominal robot the torque gives dS/dt = -K sgn(S) - K2 S exactly (nominal equivalent control)."""
    K, K2 = np.array([4.0, 2.5, 8.5]), np.array([1.0, 2.0, 3.0])
    law = make_law(name, LAWS[name].parameters_class(switching_gain=tuple(K), linear_gain=tuple(K2)))
    sample = reference.sample(1.0)
    e, de, _ = error_trajectory(0.5)
    q, dq = sample.q + e, sample.dq + de
    output = law.compute(1.0, q, dq, sample.q, sample.dq, sample.ddq)
    ddq = robot.forward_dynamics(q, dq, output.tau)
    dS = ddq - sample.ddq + law.surface(e, de)[1]  # surface rate: the finite-difference test above
    assert np.all(output.S != 0.0)
    expected = -K * np.sign(output.S) - K2 * output.S
    np.testing.assert_allclose(dS, expected, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["TSMC", "FTSMC"])
def test_singularity_guard_keeps_the_torque_finite_at_zero_error(name, make_law, robot, reference):
    """With e = 0 and de != 0 the |e|^(k-1) de term is evaluated at the guard: finite, as documented."""
    law = make_law(name)
    p = law.params
    sample = reference.sample(0.0)
    de = np.array([0.1, -0.2, 0.3])
    output = law.compute(0.0, sample.q, sample.dq + de, sample.q, sample.dq, sample.ddq)
    assert np.all(np.isfinite(output.tau))
    if name == "TSMC":
        gain = p.c11 * p.kappa11 * p.error_guard ** (p.kappa11 - 1.0)
    else:
        gain = p.c21 + p.c22 * p.kappa22 * p.error_guard ** (p.kappa22 - 1.0)
    np.testing.assert_allclose(law.surface(np.zeros(3), de)[1], gain * de)


def test_default_switching_gain_dominates_the_lumped_uncertainty_along_the_task(robot, reference):
    """K_j > max |delta_j| (lumped uncertainty of the paper's plant along the task): the sliding condition."""
    plant = ManipulatorPlant(robot, PlantParameters())
    worst = np.zeros(3)
    for t in np.arange(0.0, 20.0, 0.01):
        sample = reference.sample(t)
        tau = robot.inverse_dynamics(sample.q, sample.dq, sample.ddq)
        worst = np.maximum(worst, np.abs(plant.acceleration(t, sample.q, sample.dq, tau) - sample.ddq))
    gain = np.asarray(SmcParameters().switching_gain)
    assert np.all(gain > worst)
    assert np.all(np.asarray(TsmcParameters().switching_gain) == gain)
    assert np.all(np.asarray(FtsmcParameters().switching_gain) == gain)


@pytest.mark.parametrize(
    ("params_class", "changes", "field", "expected"),
    [
        (SmcParameters, {"c01": 0.0}, "c01", "> 0"),
        (SmcParameters, {"switching_gain": (4.0, 0.0, 8.5)}, "switching_gain", "> 0"),
        (SmcParameters, {"linear_gain": -1.0}, "linear_gain", ">= 0"),
        (TsmcParameters, {"kappa11": 1.0}, "kappa11", "(0, 1)"),
        (TsmcParameters, {"kappa11": 0.0}, "kappa11", "(0, 1)"),
        (TsmcParameters, {"c11": -3.0}, "c11", "> 0"),
        (TsmcParameters, {"error_guard": 0.0}, "error_guard", "> 0"),
        (FtsmcParameters, {"kappa22": 1.5}, "kappa22", "(0, 1)"),
        (FtsmcParameters, {"c21": 0.0}, "c21", "> 0"),
        (FtsmcParameters, {"c22": float("inf")}, "c22", "finite"),
    ],
)
def test_parameter_validation_names_field_value_and_range(params_class, changes, field, expected):
    """A baseline gain out of its range raises ParameterError naming the field, the value and the range."""
    with pytest.raises(ParameterError) as info:
        params_class(**changes)
    assert info.value.field == field
    assert expected in str(info.value)


@pytest.mark.parametrize("name", BASELINES)
def test_baselines_are_stateless(name, make_law, reference):
    """A baseline's torque depends only on the sample's inputs: after 200 steps it equals a fresh law's."""
    used, fresh = make_law(name), make_law(name)
    for k in range(200):
        sample = reference.sample(k * 1e-3)
        e, de, _ = error_trajectory(k * 1e-3)
        used.compute(k * 1e-3, sample.q + e, sample.dq + de, sample.q, sample.dq, sample.ddq)
        used.advance(1e-3)
    sample = reference.sample(0.2)
    e, de, _ = error_trajectory(0.5)
    inputs = (0.2, sample.q + e, sample.dq + de, sample.q, sample.dq, sample.ddq)
    np.testing.assert_array_equal(used.compute(*inputs).tau, fresh.compute(*inputs).tau)
    assert used.get_state() == {}

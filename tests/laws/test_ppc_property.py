"""Property-based test of the proposed law on the nominal model (issue 7)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ppc_cosim.errors import PrescribedPerformanceError
from ppc_cosim.models.laws import LAWS, GainConditionWarning
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters

PSI0 = np.array([0.34, 0.15, 0.30])
"""psi(0) of Table 3, rad."""

# The claim is tested for |e(0)| <= 0.8 psi0, the paper's own start. Closer to the bound the
# 1 ms sampled-data loop can step across it: hypothesis found e2(0) = 0.875 psi0 with a 2 N m
# disturbance on joint 3, and e3(0) = 0.945 psi0 fails with none (the test below; docs/controllers.md).
normalised_error = st.floats(min_value=-0.8, max_value=0.8, allow_nan=False)
amplitude = st.floats(min_value=0.0, max_value=10.0, allow_nan=False)


@settings(
    max_examples=10,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    eps0=st.tuples(normalised_error, normalised_error, normalised_error),
    amplitudes=st.tuples(amplitude, amplitude, amplitude),
    frequency=st.floats(min_value=0.2, max_value=5.0, allow_nan=False),
)
def test_random_start_and_disturbance_keep_the_envelope(robot, reference, eps0, amplitudes, frequency):
    """Any |e(0)| <= 0.8 psi0 and |tau_d| <= 10 N m keep -psi < e < psi over the 2 s transient."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainConditionWarning)
        law = LAWS["PPC_STSMC"](robot)
    psi0, psi_inf, mu = PSI0, 0.001, 1.5
    start = reference.sample(0.0)
    nominal = PlantParameters(
        mismatch=0.0,
        coulomb=0.0,
        viscous=0.0,
        disturbance_amplitude=amplitudes,
        disturbance_frequency=frequency,
    )
    plant = ManipulatorPlant(robot, nominal, q0=start.q + np.asarray(eps0) * psi0, dq0=start.dq)
    h = 1e-3
    worst = np.inf
    for k in range(2000):
        t = k * h
        sample = reference.sample(t)
        e = plant.q - sample.q
        psi = (psi0 - psi_inf) * np.exp(-mu * t) + psi_inf
        worst = min(worst, float(np.min(psi - np.abs(e))))
        output = law.compute(t, plant.q, plant.dq, sample.q, sample.dq, sample.ddq)
        law.advance(h)
        assert np.all(np.isfinite(output.tau))
        plant.step(t, h, output.tau)
    assert worst > 0.0


def test_start_very_close_to_the_bound_can_fail_at_1_ms(robot, reference):
    """Documents a limit of the 1 ms sampled-data law: e3(0) = 0.945 psi0 leaves the envelope at 0.625 s.

    In continuous time the transformed error s1 cannot reach infinity; sampled
    at 1 ms the loop steps across the bound (measured: it holds at 0.1 ms).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainConditionWarning)
        law = LAWS["PPC_STSMC"](robot)
    start = reference.sample(0.0)
    nominal = PlantParameters(mismatch=0.0, coulomb=0.0, viscous=0.0, disturbance_amplitude=0.0)
    q0 = start.q + np.array([0.0, 0.0, 0.945]) * PSI0
    plant = ManipulatorPlant(robot, nominal, q0=q0, dq0=start.dq)
    with pytest.raises(PrescribedPerformanceError, match="joint 3") as info:
        for k in range(1000):
            sample = reference.sample(k * 1e-3)
            output = law.compute(k * 1e-3, plant.q, plant.dq, sample.q, sample.dq, sample.ddq)
            law.advance(1e-3)
            plant.step(k * 1e-3, 1e-3, output.tau)
    assert info.value.time == pytest.approx(0.625)

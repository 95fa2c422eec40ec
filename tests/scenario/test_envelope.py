"""The prescribed envelope psi(t) of paper eq. 12, computed once (metrics.prescribed_envelope), and the
joint outside it that a failed run's Outcome names (outcome.envelope_exit)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ppc_cosim.cosim.metrics import prescribed_envelope
from ppc_cosim.cosim.outcome import envelope_exit
from ppc_cosim.cosim.scenario import MetricsSpec

PSI0 = (0.34, 0.15, 0.30)
COLUMNS = ["time", *(f"plant.q[{j}]" for j in (1, 2, 3)), *(f"reference.q_ref[{j}]" for j in (1, 2, 3))]


def _eq12(t: float, psi0: float, psi_inf: float, kappa: float) -> float:
    """Paper eq. 12 written out: psi(t) = (psi0 - psi_inf) exp(-kappa t) + psi_inf."""
    return (psi0 - psi_inf) * math.exp(-kappa * t) + psi_inf


@pytest.mark.parametrize("psi_inf", [1e-3, (1e-3, 2e-3, 5e-3)], ids=["one psi_inf", "one per joint"])
def test_psi_is_paper_eq_12_per_joint(psi_inf):
    """prescribed_envelope(t) equals (psi0_j - psi_inf_j) exp(-kappa t) + psi_inf_j at every t and joint."""
    spec = MetricsSpec(psi0=PSI0, psi_inf=psi_inf, mu=1.5)
    t = np.linspace(0.0, 20.0, 201)
    psi = prescribed_envelope(t, spec, 3)
    inf = psi_inf if isinstance(psi_inf, tuple) else (psi_inf,) * 3
    expected = [[_eq12(tk, PSI0[j], inf[j], 1.5) for j in range(3)] for tk in t]
    np.testing.assert_allclose(psi, expected, rtol=1e-15, atol=0)
    assert psi[0].tolist() == list(PSI0)


def test_no_envelope_without_psi0_for_those_joints():
    """No psi0, or a psi0 for another number of joints, gives no envelope (None), not a wrong one."""
    t = np.linspace(0.0, 1.0, 3)
    assert prescribed_envelope(t, MetricsSpec(psi0=None), 3) is None
    assert prescribed_envelope(t, MetricsSpec(psi0=PSI0), 2) is None


def _rows(t: float, errors: list[float]) -> np.ndarray:
    """Two rows (t - 1 ms and t): q_ref = 0.5 rad, q = q_ref + e at the last row, inside at the first."""
    q_ref = [0.5, 0.5, 0.5]
    return np.array([[t - 1e-3, *q_ref, *q_ref], [t, *(0.5 + e for e in errors), *q_ref]])


def test_envelope_exit_names_the_first_joint_outside_at_the_last_row():
    """Joint 2 at e = -1.2 psi_2(t) and joint 3 at 1.5 psi_3(t): the exit is joint 2, e/psi = -1.2."""
    spec = MetricsSpec(plant="plant", reference="reference", psi0=PSI0, psi_inf=1e-3, mu=1.5)
    t = 2.0
    psi = [_eq12(t, PSI0[j], 1e-3, 1.5) for j in range(3)]
    found = envelope_exit(_rows(t, [0.5 * psi[0], -1.2 * psi[1], 1.5 * psi[2]]), COLUMNS, spec)
    assert found is not None and found.joint == 2
    assert math.isclose(found.normalised_error, -1.2, rel_tol=1e-9)
    assert envelope_exit(_rows(t, [0.9 * p for p in psi]), COLUMNS, spec) is None
    assert envelope_exit(_rows(t, [0.0, math.nan, 0.0]), COLUMNS, spec).joint == 2  # NaN is not inside
    narrow = MetricsSpec(plant="plant", reference="reference", psi0=PSI0, psi_inf=1e-3, mu=1.5, du=0.5)
    found = envelope_exit(_rows(t, [0.6 * psi[0], 0.0, 0.0]), COLUMNS, narrow)  # du = 0.5: 0.6 is out
    assert found.joint == 1 and math.isclose(found.normalised_error, 0.6, rel_tol=1e-9)


def test_envelope_exit_needs_the_joint_columns():
    """Without reference.q_ref, or without rows, there is no exit to name."""
    spec = MetricsSpec(plant="plant", reference="reference", psi0=PSI0)
    data = _rows(1.0, [1.0, 1.0, 1.0])
    assert envelope_exit(data[:, :4], COLUMNS[:4], spec) is None
    assert envelope_exit(data[:0], COLUMNS, spec) is None

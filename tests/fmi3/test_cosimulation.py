"""The FMI 3.0 FMUs in the paper's closed loop give what the FMI 2.0 FMUs give, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from .conftest import Fmi3Instance

CONTROLLERS = ("PPC_STSMC", "SMC", "TSMC", "FTSMC")


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_loop_matches_fmi2(controller, built_fmus, fmi3_fmus, closed_loop) -> None:
    """Reference -> controller -> Manipulator, 0.2 s at 1 ms (Gauss-Seidel in the paper's order):
    every row (tau, q, dq, q_ref) of the FMI 3.0 FMUs equals the FMI 2.0 FMUs' exactly."""
    roles = {"plant": "Manipulator", "reference": "Reference", "controller": controller}
    fmi2 = closed_loop({role: built_fmus[name] for role, name in roles.items()})
    fmi3 = closed_loop({role: fmi3_fmus[name] for role, name in roles.items()}, opener=Fmi3Instance)
    rows2, rows3 = fmi2.run(200), fmi3.run(200)
    assert rows3.shape == rows2.shape == (201, 1 + 3 * 4)
    assert np.all(np.isfinite(rows2)) and np.abs(rows2[-1, 1:4]).max() > 0.0  # the loop did act
    np.testing.assert_array_equal(rows3, rows2)

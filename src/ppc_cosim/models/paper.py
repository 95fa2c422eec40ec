"""The paper's task, in one place: the initial state and the Table 4 figures.

Vo, Truong, Kang, Sensors 2022, 22, 2615; conventions of
docs/paper-model.md.
"""

from __future__ import annotations

import numpy as np

from .reference import ReferenceTrajectory
from .robot import RobotModel

__all__ = ["PSI0", "INITIAL_ERROR_FRACTION", "TABLE4", "paper_initial_state"]

PSI0 = (0.34, 0.15, 0.30)
"""psi(0) of the proposed controller, rad (Table 3)."""

INITIAL_ERROR_FRACTION = 0.8
"""e(0) = 0.8 psi0 (docs/paper-model.md section 2)."""

TABLE4 = {
    "SMC": (1.8896e-4, 3.3387e-4, 3.5264e-4),
    "TSMC": (2.4920e-5, 4.5702e-5, 5.3520e-5),
    "FTSMC": (2.3561e-5, 3.9127e-5, 5.1999e-5),
    "PPC_STSMC": (5.1930e-7, 2.4647e-7, 7.9830e-7),
}
"""Paper Table 4: RMS end-effector error over 6-20 s (eq. 34), m, (E_x, E_y, E_z)."""


def paper_initial_state(robot: RobotModel, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(q0, dq0) of the paper's runs: q_ref(t0) + 0.8 psi0 and dq_ref(t0), at rest error-wise."""
    sample = ReferenceTrajectory(robot).sample(t0)
    return sample.q + INITIAL_ERROR_FRACTION * np.asarray(PSI0), sample.dq.copy()

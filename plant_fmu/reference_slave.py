"""FMU adapter of the desired trajectory: ``Reference`` (FMI 2.0 co-simulation).

Outputs q_ref[i], dq_ref[i], ddq_ref[i], ee_ref[1..3] at the FMU's current
time (t0 after initialisation, t + h after doStep(t, h)); parameters the
fields of :class:`ppc_cosim.models.reference.CartesianPath` and
``robot_description`` (:mod:`ppc_cosim.fmi.model_slave`).
The model is :class:`ppc_cosim.models.reference.ReferenceTrajectory` (paper eq. 33); doStep
looks its outputs up in blocks computed ahead on the host's grid t0 + k h
(:class:`ppc_cosim.models.reference_grid.ReferenceGrid`, the same floats as one sample per step).
"""

from __future__ import annotations

import numpy as np

from ppc_cosim.fmi.trajectory_slave import TrajectorySlave
from ppc_cosim.models.reference import CartesianPath, ReferenceTrajectory
from ppc_cosim.models.reference_grid import ReferenceGrid
from ppc_cosim.models.robot import RobotModel


class Reference(TrajectorySlave):
    """Paper eq. 33 mapped to joints by elbow-up inverse kinematics."""

    description = "Cartesian reference of paper eq. 33 and its joint-space q, dq, ddq (analytic Jacobians)"
    parameters_class = CartesianPath
    grid: ReferenceGrid
    """The outputs after each doStep, made by :meth:`build` when initialisation ends."""

    def declare_variables(self, robot: RobotModel) -> None:
        self.trajectory = ReferenceTrajectory(robot, CartesianPath())
        self._publish(0.0)
        self.declare_reference_outputs("Reference end-effector position (x, y, z)")

    def build(self, robot: RobotModel, params: CartesianPath) -> None:
        self.trajectory = ReferenceTrajectory(robot, params)
        self.grid = ReferenceGrid(self.trajectory, self.start_time, self.stop_time)
        self._publish(self.start_time)

    def _publish(self, t: float) -> None:
        self.time = t
        sample = self.trajectory.sample(t)
        self.q_ref, self.dq_ref, self.ddq_ref = sample.q, sample.dq, sample.ddq
        self.ee_ref = np.asarray(sample.ee)

    def advance(self, t: float, h: float) -> bool:
        self.time = t + h
        self.q_ref, self.dq_ref, self.ddq_ref, self.ee_ref = self.grid.after_step(t, h)
        return True

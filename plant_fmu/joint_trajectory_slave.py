"""FMU adapter of the joint-space reference: ``JointTrajectory`` (FMI 2.0 co-simulation).

Outputs q_ref[i], dq_ref[i], ddq_ref[i] (what the controllers read, as the Reference FMU's) and
ee_ref[1..3], the end-effector position of q_ref, at the FMU's current time (t0 after
initialisation, t + h after doStep(t, h)); parameters the fields of
:class:`ppc_cosim.models.joint_trajectory.JointPath` and ``robot_description``
(:mod:`ppc_cosim.fmi.model_slave`). Any n-joint robot; docs/robots.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ppc_cosim.fmi.trajectory_slave import TrajectorySlave
from ppc_cosim.models import joint_trajectory
from ppc_cosim.models.joint_trajectory import JointPath
from ppc_cosim.models.robot import RobotModel


class JointTrajectory(TrajectorySlave):
    """q_ref(t) per joint, a sine or a CSV table (cubic spline or quintic via points), and its derivatives."""

    description = (
        "Joint-space reference for any serial arm: offset + amplitude sin(2 pi f t + phase) per joint,"
        " or a CSV table of q_ref(t) (cubic spline or quintic via points); exact dq_ref, ddq_ref"
    )
    parameters_class = JointPath

    def declare_variables(self, robot: RobotModel) -> None:
        self.robot = robot
        self.trajectory = joint_trajectory.JointTrajectory(JointPath(), robot.n)
        self._publish(0.0)
        self.declare_reference_outputs("End-effector position (x, y, z) of q_ref")

    def build(self, robot: RobotModel, params: JointPath) -> None:
        base = Path(self.resources) if self.resources is not None else None
        self.robot = robot
        self.trajectory = joint_trajectory.JointTrajectory(params, robot.n, base)
        self.trajectory.check_covers(self.start_time, self.stop_time)
        self._publish(self.start_time)

    def _publish(self, t: float) -> None:
        self.time = t
        self.q_ref, self.dq_ref, self.ddq_ref = self.trajectory.sample(t)
        self.ee_ref = np.asarray(self.robot.ee_position(self.q_ref))

    def advance(self, t: float, h: float) -> bool:
        self._publish(t + h)
        return True

"""FMU adapter of the desired trajectory: ``Reference`` (FMI 2.0 co-simulation).

Outputs q_ref[i], dq_ref[i], ddq_ref[i], ee_ref[1..3] at the FMU's current
time (t0 after initialisation, t + h after doStep(t, h)).
The model is :class:`ppc_cosim.models.reference.ReferenceTrajectory` (paper eq. 33).
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from ppc_cosim.fmi.slave import VectorSlave
from ppc_cosim.models.reference import CartesianPath, ReferenceTrajectory

_UNITS = {"x0": "m", "y0": "m", "z0": "m", "ay": "m", "az": "m", "vx": "m/s", "wy": "rad/s", "wz": "rad/s"}
_DESCRIPTIONS = {
    "x0": "x(t) = x0 + vx t: offset",
    "vx": "x(t) = x0 + vx t: speed",
    "y0": "y(t) = y0 + ay sin(wy t): offset",
    "ay": "y(t) = y0 + ay sin(wy t): amplitude",
    "wy": "y(t) = y0 + ay sin(wy t): angular frequency",
    "z0": "z(t) = z0 + az cos(wz t): offset",
    "az": "z(t) = z0 + az cos(wz t): amplitude",
    "wz": "z(t) = z0 + az cos(wz t): angular frequency",
}


class Reference(VectorSlave):
    """Paper eq. 33 mapped to joints by elbow-up inverse kinematics."""

    description = "Cartesian reference of paper eq. 33 and its joint-space q, dq, ddq (analytic Jacobians)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        robot = self.load_robot()
        self.n = robot.n
        defaults = CartesianPath()
        for f in fields(CartesianPath):
            setattr(self, f.name, getattr(defaults, f.name))
        self.start_time = 0.0
        self.trajectory = ReferenceTrajectory(robot, defaults)
        self._publish(0.0)

        self.vector("q_ref", "output", "rad", "Reference joint angle")
        self.vector("dq_ref", "output", "rad/s", "Reference joint velocity")
        self.vector("ddq_ref", "output", "rad/s2", "Reference joint acceleration")
        self.vector("ee_ref", "output", "m", "Reference end-effector position (x, y, z)")
        for f in fields(CartesianPath):
            self.scalar(f.name, "parameter", _UNITS[f.name], _DESCRIPTIONS[f.name] + " (paper eq. 33)")
        self.scalar(
            "robot_description", "parameter", None, "URDF file, relative to the resources folder", "string"
        )

    def setup_experiment(self, start_time, stop_time=None, tolerance=None) -> None:
        self.start_time = float(start_time)

    def setup(self) -> None:
        path = CartesianPath(**{f.name: getattr(self, f.name) for f in fields(CartesianPath)})
        self.trajectory = ReferenceTrajectory(self.load_robot(), path)
        self._publish(self.start_time)

    def model_state(self) -> dict:
        return {"t": self.time}

    def restore_model_state(self, state: dict) -> None:
        self._publish(float(state["t"]))

    def _publish(self, t: float) -> None:
        self.time = t
        sample = self.trajectory.sample(t)
        self.q_ref, self.dq_ref, self.ddq_ref = sample.q, sample.dq, sample.ddq
        self.ee_ref = np.asarray(sample.ee)

    def advance(self, t: float, h: float) -> bool:
        self._publish(t + h)
        return True

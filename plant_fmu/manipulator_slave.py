"""FMU adapter of the uncertain manipulator: ``Manipulator`` (FMI 2.0 co-simulation).

Inputs tau[i] (N m); outputs q[i] (rad), dq[i] (rad/s) as measured (with the
optional sensor noise), ee[1..3] (m), the true end-effector position;
parameters q0[i], dq0[i], the fields of :class:`ppc_cosim.models.plant.PlantParameters`
and ``robot_description`` (:mod:`ppc_cosim.fmi.model_slave`).
The model is :class:`ppc_cosim.models.plant.ManipulatorPlant`; see docs/fmu-interface.md.
"""

from __future__ import annotations

import numpy as np

from ppc_cosim.fmi.model_slave import ModelSlave
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.robot import RobotModel


class Manipulator(ModelSlave):
    """The true robot of paper eq. 9 with Table 2's mismatch, friction and disturbance."""

    description = (
        "3-DoF manipulator of Vo, Truong, Kang (Sensors 2022) with 20% parameter mismatch,"
        " Coulomb+viscous friction and sinusoidal disturbance; Pinocchio dynamics"
    )
    parameters_class = PlantParameters

    def declare_variables(self, robot: RobotModel) -> None:
        n = robot.n
        if n == 3:
            q0, dq0 = paper_initial_state(robot)
        else:
            q0, dq0 = np.zeros(n), np.zeros(n)
        self.q0, self.dq0 = q0, dq0
        self.tau = np.zeros(n)
        self.q, self.dq = q0.copy(), dq0.copy()
        self.ee = robot.ee_position(q0)
        self.plant: ManipulatorPlant | None = None

        self.vector("tau", "input", "N.m", "Joint torque, held over the step")
        self.vector("q", "output", "rad", "Joint angle")
        self.vector("dq", "output", "rad/s", "Joint velocity")
        self.vector("ee", "output", "m", "End-effector position (x, y, z) in the base frame")
        self.vector("q0", "parameter", "rad", "Initial joint angle")
        self.vector("dq0", "parameter", "rad/s", "Initial joint velocity")

    def build(self, robot: RobotModel, params: PlantParameters) -> None:
        self.plant = ManipulatorPlant(robot, params, q0=self.q0, dq0=self.dq0)
        self._publish()

    def _publish(self) -> None:
        plant = self.plant
        self.q, self.dq = plant.measure()
        self.ee = plant.ee_position()

    def model_state(self) -> dict:
        return {"plant": self.plant.get_state(), "q": self.q.tolist(), "dq": self.dq.tolist()}

    def restore_model_state(self, state: dict) -> None:
        self.plant.set_state(state["plant"])
        self.q, self.dq = np.array(state["q"]), np.array(state["dq"])
        self.ee = self.plant.ee_position()

    def advance(self, t: float, h: float) -> bool:
        self.plant.step(t, h, self.tau)
        self._publish()
        return True

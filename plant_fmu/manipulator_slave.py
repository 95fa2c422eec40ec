"""FMU adapter of the uncertain manipulator: ``Manipulator`` (FMI 2.0 co-simulation).

Inputs tau[i] (N m); outputs q[i] (rad), dq[i] (rad/s) as measured (with the
optional sensor noise), ee[1..3] (m), the true end-effector position.
The model is :class:`ppc_cosim.models.plant.ManipulatorPlant`; see docs/fmu-interface.md.
"""

from __future__ import annotations

import numpy as np

from ppc_cosim.errors import ParameterError
from ppc_cosim.fmi.slave import VectorSlave
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import (
    DEFAULT_RK4_SUBSTEPS,
    PAPER_DISTURBANCE_AMPLITUDE,
    ManipulatorPlant,
    PlantParameters,
)


class Manipulator(VectorSlave):
    """The true robot of paper eq. 9 with Table 2's mismatch, friction and disturbance."""

    description = (
        "3-DoF manipulator of Vo, Truong, Kang (Sensors 2022) with 20% parameter mismatch,"
        " Coulomb+viscous friction and sinusoidal disturbance; Pinocchio dynamics"
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        robot = self.load_robot()
        n = self.n = robot.n
        if n == 3:
            q0, dq0 = paper_initial_state(robot)
        else:
            q0, dq0 = np.zeros(n), np.zeros(n)
        self.q0, self.dq0 = q0, dq0
        self.tau = np.zeros(n)
        self.q, self.dq = q0.copy(), dq0.copy()
        self.ee = robot.ee_position(q0)
        self.mismatch = 0.2
        self.coulomb = np.full(n, 0.1)
        self.viscous = np.full(n, 2.0)
        self.disturbance_amplitude = np.array(PAPER_DISTURBANCE_AMPLITUDE if n == 3 else np.zeros(n))
        self.disturbance_frequency = 1.0
        self.integrator = "rk4"
        self.substeps = DEFAULT_RK4_SUBSTEPS
        self.max_joint_speed = 1.0e3
        self.noise_q_std = np.zeros(n)
        self.noise_dq_std = np.zeros(n)
        self.noise_seed = 0
        self.plant: ManipulatorPlant | None = None

        self.vector("tau", "input", "N.m", "Joint torque, held over the step")
        self.vector("q", "output", "rad", "Joint angle")
        self.vector("dq", "output", "rad/s", "Joint velocity")
        self.vector("ee", "output", "m", "End-effector position (x, y, z) in the base frame")
        self.vector("q0", "parameter", "rad", "Initial joint angle")
        self.vector("dq0", "parameter", "rad/s", "Initial joint velocity")
        self.scalar("mismatch", "parameter", "1", "Parameter mismatch: true M = M^/(1 - mismatch), < 1")
        self.vector("coulomb", "parameter", "N.m", "Coulomb friction coefficient, >= 0")
        self.vector("viscous", "parameter", "N.m.s/rad", "Viscous friction coefficient, >= 0")
        self.vector("disturbance_amplitude", "parameter", "N.m", "Disturbance amplitude A in A sin(w t)")
        self.scalar("disturbance_frequency", "parameter", "rad/s", "Disturbance angular frequency w")
        self.scalar("integrator", "parameter", None, "Integrator: 'rk4' or 'euler' (the paper's)", "string")
        self.scalar(
            "substeps", "parameter", None, "Integrator substeps per communication step, >= 1", "integer"
        )
        self.scalar("max_joint_speed", "parameter", "rad/s", "Divergence guard: |dq| above it is an error")
        self.vector("noise_q_std", "parameter", "rad", "Sensor noise: std of the measured q, >= 0")
        self.vector("noise_dq_std", "parameter", "rad/s", "Sensor noise: std of the measured dq, >= 0")
        self.scalar("noise_seed", "parameter", None, "Sensor noise: seed of its generator, >= 0", "integer")
        self.scalar(
            "robot_description", "parameter", None, "URDF file, relative to the resources folder", "string"
        )

    def setup(self) -> None:
        robot = self.load_robot()
        if robot.n != self.n:
            raise ParameterError(
                "robot_description", self.robot_description, f"a URDF with {self.n} joints (this FMU's size)"
            )
        params = PlantParameters(
            mismatch=self.mismatch,
            coulomb=tuple(self.coulomb),
            viscous=tuple(self.viscous),
            disturbance_amplitude=tuple(self.disturbance_amplitude),
            disturbance_frequency=self.disturbance_frequency,
            integrator=self.integrator,
            substeps=self.substeps,
            max_joint_speed=self.max_joint_speed,
            noise_q_std=tuple(self.noise_q_std),
            noise_dq_std=tuple(self.noise_dq_std),
            noise_seed=int(self.noise_seed),
        )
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

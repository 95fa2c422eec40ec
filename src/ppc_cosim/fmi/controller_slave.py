"""The one FMU adapter of the four control laws (:mod:`ppc_cosim.models.laws`).

Variables (docs/fmu-interface.md): inputs q, dq, q_ref, dq_ref, ddq_ref; outputs
tau, e, S and the law's extras (PPC_STSMC: psi, phi); one parameter per
field of the law's parameters dataclass, with its default, unit and text,
plus ``robot_description`` (:mod:`ppc_cosim.fmi.model_slave`).

Sampled-data semantics: doStep(t, h) reads the inputs (their values at t),
computes tau(t) and the diagnostics, advances the law's integrals (and phi)
by h with forward Euler and outputs tau, held over [t, t + h]. No output
depends directly on an input: outputs change only in doStep, and after
doStep(t, h) the diagnostics e, S, psi, phi are those of the sample instant
t that produced the held tau. Before the first doStep tau = e = S = 0,
psi = psi0 and phi = phi0.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..models.laws.common import INPUT_NAMES, ControlLaw, ControlOutput
from ..models.robot import RobotModel
from .model_slave import ModelCore, ModelSlave, default_joint_vector

__all__ = ["ControllerCore", "ControllerSlave", "default_joint_vector"]

_INPUT_TEXT = {
    "q": ("rad", "Measured joint angle"),
    "dq": ("rad/s", "Measured joint velocity"),
    "q_ref": ("rad", "Reference joint angle"),
    "dq_ref": ("rad/s", "Reference joint velocity"),
    "ddq_ref": ("rad/s2", "Reference joint acceleration"),
}


class ControllerCore(ModelCore):
    """Thin FMI adapter of one :class:`~ppc_cosim.models.laws.common.ControlLaw` (set ``law_class``)."""

    law_class: ClassVar[type[ControlLaw]]
    law: ControlLaw
    """The law, made by :meth:`build` when initialisation ends (the slave steps only after that)."""
    q: np.ndarray
    dq: np.ndarray
    q_ref: np.ndarray
    dq_ref: np.ndarray
    ddq_ref: np.ndarray
    """The inputs (:data:`~ppc_cosim.models.laws.common.INPUT_NAMES`), views of one buffer..."""
    inputs: np.ndarray
    """... ``inputs``, their n values each one after the other (made by share_buffer)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        law_class = cls.__dict__.get("law_class")
        if law_class is not None:  # the FMU's parameters are the law's
            cls.parameters_class = law_class.parameters_class

    def declare_variables(self, robot: RobotModel) -> None:
        n = robot.n
        law_class = self.law_class
        for name in INPUT_NAMES:
            setattr(self, name, np.zeros(n))
        self.output_names = ("tau", "e", "S", *(spec.name for spec in law_class.extra_outputs))
        for name in self.output_names:
            setattr(self, name, np.zeros(n))

        for name in INPUT_NAMES:
            unit, text = _INPUT_TEXT[name]
            self.vector(name, "input", unit, text + " at the sample instant")
        self.share_buffer("inputs", INPUT_NAMES)  # the master sets them in one fmi2SetReal
        self.vector("tau", "output", "N.m", "Joint torque, held over [t, t + h] of the last doStep(t, h)")
        self.vector("e", "output", "rad", "Joint error q - q_ref at the last sample instant")
        self.vector("S", "output", law_class.sliding_unit, law_class.sliding_description)
        for spec in law_class.extra_outputs:
            self.vector(spec.name, "output", spec.unit, spec.description)

    def build(self, robot: RobotModel, params: Any) -> None:
        self.law = self.law_class(robot, params)
        for name in self.output_names:
            setattr(self, name, np.zeros(self.n))
        for name, value in self.law.initial_extras().items():
            setattr(self, name, np.array(value, dtype=float))

    def advance(self, t: float, h: float) -> bool:
        inputs = self.inputs.reshape(len(INPUT_NAMES), self.n)  # a view of the buffer: the rows q, dq, ...
        self._publish(self.law.step(t, h, inputs))
        return True

    def _publish(self, output: ControlOutput) -> None:
        self.tau, self.e, self.S = output.tau, output.e, output.S
        for name, value in output.extras.items():  # fresh float arrays from the law: no copy needed
            setattr(self, name, value)

    def model_state(self) -> dict:
        return {
            "law": self.law.get_state(),
            "outputs": {
                name: np.asarray(getattr(self, name), dtype=float).tolist() for name in self.output_names
            },
        }

    def restore_model_state(self, state: dict) -> None:
        self.law.set_state(state["law"])
        for name, value in state["outputs"].items():
            setattr(self, name, np.array(value, dtype=float))


class ControllerSlave(ControllerCore, ModelSlave):
    """:class:`ControllerCore` as an FMI 2.0 slave (pythonfmu 0.7)."""

"""The one FMU adapter of the four control laws (:mod:`ppc_cosim.models.laws`).

Variables (docs/fmu-interface.md): inputs q, dq, q_ref, dq_ref, ddq_ref; outputs
tau, e, S and the law's extras (PPC_STSMC: psi, phi); one parameter per
field of the law's parameters dataclass, with its default, unit and text,
plus ``robot_description``.

Sampled-data semantics: doStep(t, h) reads the inputs (their values at t),
computes tau(t) and the diagnostics, advances the law's integrals (and phi)
by h with forward Euler and outputs tau, held over [t, t + h]. No output
depends directly on an input: outputs change only in doStep, and after
doStep(t, h) the diagnostics e, S, psi, phi are those of the sample instant
t that produced the held tau. Before the first doStep tau = e = S = 0,
psi = psi0 and phi = phi0.
"""

from __future__ import annotations

import warnings
from dataclasses import fields
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..models.laws.common import INPUT_NAMES, ControlLaw, ControlOutput, field_default
from .slave import VectorSlave

__all__ = ["ControllerSlave", "default_joint_vector"]

_INPUT_TEXT = {
    "q": ("rad", "Measured joint angle"),
    "dq": ("rad/s", "Measured joint velocity"),
    "q_ref": ("rad", "Reference joint angle"),
    "dq_ref": ("rad/s", "Reference joint velocity"),
    "ddq_ref": ("rad/s2", "Reference joint acceleration"),
}


def default_joint_vector(value, n: int) -> np.ndarray:
    """A per-joint default for n joints: a scalar is broadcast; a vector given for another
    joint count (the paper's three) is replaced by its largest element on every joint."""
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if array.size == n:
        return array.copy()
    return np.full(n, float(np.max(array)))


class ControllerSlave(VectorSlave):
    """Thin FMI adapter of one :class:`~ppc_cosim.models.laws.common.ControlLaw` (set ``law_class``)."""

    law_class: ClassVar[type[ControlLaw]]

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        robot = self.load_robot()
        n = self.n = robot.n
        law_class = self.law_class
        self.law: ControlLaw | None = None
        for name in INPUT_NAMES:
            setattr(self, name, np.zeros(n))
        self.output_names = ("tau", "e", "S", *(spec.name for spec in law_class.extra_outputs))
        for name in self.output_names:
            setattr(self, name, np.zeros(n))

        for name in INPUT_NAMES:
            unit, text = _INPUT_TEXT[name]
            self.vector(name, "input", unit, text + " at the sample instant")
        self.vector("tau", "output", "N.m", "Joint torque, held over [t, t + h] of the last doStep(t, h)")
        self.vector("e", "output", "rad", "Joint error q - q_ref at the last sample instant")
        self.vector("S", "output", law_class.sliding_unit, law_class.sliding_description)
        for spec in law_class.extra_outputs:
            self.vector(spec.name, "output", spec.unit, spec.description)

        self.per_joint: dict[str, bool] = {}
        for item in fields(law_class.parameters_class):
            default = field_default(item)
            per_joint = bool(item.metadata.get("per_joint", False))
            self.per_joint[item.name] = per_joint
            unit, doc = item.metadata["unit"], item.metadata["doc"]
            if per_joint:
                setattr(self, item.name, default_joint_vector(default, n))
                self.vector(item.name, "parameter", unit, doc)
            else:
                setattr(self, item.name, float(default))
                self.scalar(item.name, "parameter", unit, doc)
        self.scalar(
            "robot_description", "parameter", None, "URDF file, relative to the resources folder", "string"
        )

    def parameters(self):
        """The law's parameters dataclass from the current start values (validates them)."""
        values = {}
        for name, per_joint in self.per_joint.items():
            value = getattr(self, name)
            values[name] = tuple(float(v) for v in value) if per_joint else float(value)
        return self.law_class.parameters_class(**values)

    def setup(self) -> None:
        robot = self.load_robot()
        if robot.n != self.n:
            raise ParameterError(
                "robot_description", self.robot_description, f"a URDF with {self.n} joints (this FMU's size)"
            )
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.law = self.law_class(robot, self.parameters())
        for warning in caught:  # through the FMI logger only: the host shows it (no second copy)
            self.warning(f"{self.instance_name}: {warning.message}")
        for name in self.output_names:
            setattr(self, name, np.zeros(self.n))
        for name, value in self.law.initial_extras().items():
            setattr(self, name, np.array(value, dtype=float))

    def advance(self, t: float, h: float) -> bool:
        output = self.law.compute(t, self.q, self.dq, self.q_ref, self.dq_ref, self.ddq_ref)  # copied there
        self.law.advance(h)
        self._publish(output)
        return True

    def _publish(self, output: ControlOutput) -> None:
        self.tau, self.e, self.S = output.tau, output.e, output.S
        for name, value in output.extras.items():  # the law returns fresh arrays: no copy needed
            setattr(self, name, np.asarray(value, dtype=float))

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

"""Base class of the slaves over one model of :mod:`ppc_cosim.models`: its robot and its parameters.

A :class:`ModelSlave` registers, after the variables of its subclass
(:meth:`~ModelSlave.declare_variables`), one FMI parameter per field of its
``parameters_class``, a dataclass of :func:`ppc_cosim.models.params.parameter`
fields: the field's name, unit and text, one scalar ``name[i]`` per joint for
a per-joint field, and the field's default as start value. Last comes the
string parameter ``robot_description``. When initialisation ends it loads
that robot again, checks its joint count against the FMU's, builds the
dataclass from the start values (which validates them) and passes both to
:meth:`~ModelSlave.build`. Warnings raised meanwhile reach the host as
Warning, errors as Error (:class:`~ppc_cosim.fmi.slave_core.SlaveCore`).

:class:`ModelCore` is that logic for either FMI edition; :class:`ModelSlave`
binds it to FMI 2.0 (:class:`~ppc_cosim.fmi.slave.VectorSlave`), and
:mod:`ppc_cosim.fmi3.bases` to FMI 3.0.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import Field, fields
from typing import Any, ClassVar

import numpy as np

from ..errors import ParameterError, PpcCosimError
from ..models.params import field_default
from ..models.robot import RobotModel
from .slave import ROBOT_RESOURCE, VectorSlave
from .slave_core import SlaveCore

__all__ = ["ModelCore", "ModelSlave", "default_joint_vector", "parameter_kind", "parameter_start"]

_FROM_START: dict[str, Callable[[Any], Any]] = {
    "vector": lambda value: tuple(float(v) for v in value),
    "real": float,
    "integer": int,
    "string": str,
}
"""The dataclass value of an FMI start value, by :func:`parameter_kind`."""


def default_joint_vector(value: Any, n: int) -> np.ndarray:
    """A per-joint default for n joints: a scalar is broadcast; a vector given for another
    joint count (the paper's three) is replaced by its largest element on every joint."""
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if array.size == n:
        return array.copy()
    return np.full(n, float(np.max(array)))


def parameter_kind(item: Field) -> str:
    """How a parameters field is published: "vector" (per joint), else by the type of its default,
    "string", "integer" or "real"."""
    if item.metadata.get("per_joint", False):
        return "vector"
    default = field_default(item)
    if isinstance(default, str):
        return "string"
    if isinstance(default, int) and not isinstance(default, bool):
        return "integer"
    return "real"


def parameter_start(item: Field, n: int) -> Any:
    """The start value of a parameters field on an n-joint FMU (an array for a per-joint field)."""
    kind = parameter_kind(item)
    if kind != "vector":
        return _FROM_START[kind](field_default(item))
    joint_default = item.metadata.get("joint_default")
    if joint_default is not None:
        return np.array(joint_default(n), dtype=float)
    return default_joint_vector(field_default(item), n)


class ModelCore(SlaveCore):
    """A slave over one model: ``robot_description`` and one FMI parameter per ``parameters_class`` field.

    Subclasses set ``parameters_class``, register their inputs, outputs and
    further parameters in :meth:`declare_variables` and build their model in
    :meth:`build`.
    """

    parameters_class: ClassVar[type]

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.robot_description = ROBOT_RESOURCE
        robot = self.load_robot()
        self.n = robot.n
        self.declare_variables(robot)
        self._parameter_kinds = self._declare_parameters()
        self.scalar(
            "robot_description", "parameter", None, "URDF file, relative to the resources folder", "string"
        )

    def declare_variables(self, robot: RobotModel) -> None:  # pragma: no cover - overridden
        """Set and register the slave's own variables (those not in ``parameters_class``)."""
        raise NotImplementedError

    def build(self, robot: RobotModel, params: Any) -> None:  # pragma: no cover - overridden
        """Build the model from the checked robot and parameters; publish its initial outputs."""
        raise NotImplementedError

    def _declare_parameters(self) -> dict[str, str]:
        """Register every field of ``parameters_class`` at its default; {name: parameter_kind}."""
        kinds: dict[str, str] = {}
        for item in fields(self.parameters_class):
            if hasattr(self, item.name):  # a method, a variable or pythonfmu's own: setattr would replace it
                raise PpcCosimError(
                    f"{self.parameters_class.__name__}.{item.name}: the name is already used by the slave"
                    f" {type(self).__name__} ({type(getattr(self, item.name)).__name__}); expected a"
                    " parameter name of its own"
                )
            kind = kinds[item.name] = parameter_kind(item)
            setattr(self, item.name, parameter_start(item, self.n))
            unit, doc = item.metadata["unit"], item.metadata["doc"]
            if kind == "vector":
                self.vector(item.name, "parameter", unit, doc)
            else:
                self.scalar(item.name, "parameter", unit, doc, kind)
        return kinds

    def parameters(self) -> Any:
        """The ``parameters_class`` instance of the current start values (it validates them)."""
        values = {
            name: _FROM_START[kind](getattr(self, name)) for name, kind in self._parameter_kinds.items()
        }
        return self.parameters_class(**values)

    def load_robot(self) -> RobotModel:
        """The robot of the ``robot_description`` parameter (resources-relative)."""
        return RobotModel.from_urdf(self.resource_path(self.robot_description))

    def checked_robot(self) -> RobotModel:
        """The robot of ``robot_description``; ParameterError unless it has this FMU's joint count."""
        robot = self.load_robot()
        if robot.n != self.n:
            raise ParameterError(
                "robot_description", self.robot_description, f"a URDF with {self.n} joints (this FMU's size)"
            )
        return robot

    def setup(self) -> None:
        """Check the robot and the start values, then build the model; warnings go to the FMI log."""
        robot = self.checked_robot()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.build(robot, self.parameters())
        for warning in caught:  # through the FMI logger only: the host shows it (no second copy)
            self.warning(f"{self.instance_name}: {warning.message}")


class ModelSlave(ModelCore, VectorSlave):
    """:class:`ModelCore` as an FMI 2.0 slave (pythonfmu 0.7)."""

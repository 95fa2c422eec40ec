"""The FMI 3.0 bases of the model and controller slaves, and the binding of a script's class to them.

The FMU scripts (plant_fmu/, controller_fmu/) define one class each on the
FMI 2.0 bases :class:`~ppc_cosim.fmi.model_slave.ModelSlave` or
:class:`~ppc_cosim.fmi.controller_slave.ControllerSlave`. Their logic is in
the edition-neutral :class:`~ppc_cosim.fmi.model_slave.ModelCore` and
:class:`~ppc_cosim.fmi.controller_slave.ControllerCore`; here the same cores
sit on the FMI 3.0 :class:`~ppc_cosim.fmi3.slave.Fmi3VectorSlave`, and
:func:`fmi3_edition` makes, from a script's class, the same class (its own
attributes and methods) on the FMI 3.0 base: one script serves both editions.
"""

from __future__ import annotations

from typing import Any

from ..errors import PpcCosimError
from ..fmi.controller_slave import ControllerCore, ControllerSlave
from ..fmi.model_slave import ModelCore, ModelSlave
from .slave import Fmi3VectorSlave

__all__ = ["Fmi3ControllerSlave", "Fmi3ModelSlave", "fmi3_edition"]


class Fmi3ModelSlave(ModelCore, Fmi3VectorSlave):
    """:class:`ModelCore` as an FMI 3.0 slave (pythonfmu3 0.3.4)."""


class Fmi3ControllerSlave(ControllerCore, Fmi3ModelSlave):
    """:class:`ControllerCore` as an FMI 3.0 slave (pythonfmu3 0.3.4)."""


_EDITIONS: tuple[tuple[type, type], ...] = (
    (ControllerSlave, Fmi3ControllerSlave),
    (ModelSlave, Fmi3ModelSlave),
)
"""(FMI 2.0 base, FMI 3.0 base) of the scripts' classes."""


def fmi3_edition(script_class: type) -> type:
    """``script_class`` (a subclass of ModelSlave or ControllerSlave through single inheritance, e.g.
    over :class:`~ppc_cosim.fmi.trajectory_slave.TrajectorySlave`) on its FMI 3.0 base.

    The new class has the same name and the namespaces of ``script_class`` and of the classes between
    it and its FMI 2.0 base, merged (the nearer class wins); a method that calls ``super()`` without
    arguments is refused, since it is bound to the FMI 2.0 class.
    """
    chain, fmi3_base = _chain_to_base(script_class)
    namespace: dict[str, Any] = {}
    for cls in reversed(chain):
        namespace.update((k, v) for k, v in vars(cls).items() if k not in ("__dict__", "__weakref__"))
    for key, value in namespace.items():
        code = getattr(value, "__code__", None)
        if code is not None and "__class__" in code.co_freevars:
            raise PpcCosimError(
                f"{script_class.__name__}.{key} uses super() without arguments: it cannot be rebound"
                " to the FMI 3.0 base (move that logic into ModelCore or ControllerCore)"
            )
    return type(fmi3_base)(script_class.__name__, (fmi3_base,), namespace)


def _chain_to_base(script_class: type) -> tuple[list[type], type]:
    """([script_class, ..., the class just above the FMI 2.0 base], the matching FMI 3.0 base)."""
    chain: list[type] = []
    cls = script_class
    while True:
        bases = cls.__bases__
        chain.append(cls)
        fmi3_base = next((fmi3 for fmi2, fmi3 in _EDITIONS if bases == (fmi2,)), None)
        if fmi3_base is not None:
            return chain, fmi3_base
        if len(bases) != 1 or bases[0] is object:
            expected = " or ".join(fmi2.__name__ for fmi2, _ in _EDITIONS)
            raise PpcCosimError(
                f"{script_class.__name__} derives from {script_class.__bases__}; expected single"
                f" inheritance from {expected}"
            )
        cls = bases[0]

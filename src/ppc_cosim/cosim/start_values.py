"""Start values: one table of the FMI 2.0 setter of each variable type, used by every engine.

An engine hands :func:`set_start_values` its setters, one per FMI 2.0 set
function (Real, Integer, Boolean, String); an Enumeration is set with
fmi2SetInteger, as FMI 2.0 prescribes (an enumeration is an integer at the
interface).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from ..errors import PpcCosimError
from .fmu_loader import FmuVariable

__all__ = ["SETTER_OF_TYPE", "Setter", "StartValueError", "fmpy_setters", "set_start_values"]

SETTER_OF_TYPE: dict[str, str] = {
    "Real": "Real",
    "Integer": "Integer",
    "Enumeration": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}
"""The FMI 2.0 set function (fmi2SetX) of each variable type of a model description."""

Setter = Callable[[int, Any], object]
"""setter(value reference, value): False, or an exception, if the FMU or the engine rejected it."""


class StartValueError(PpcCosimError):
    """A start value was rejected; ``status`` is the fmi2Status of the call (3 = fmi2Error if not known)."""

    def __init__(self, variable: FmuVariable, value: Any, status: int = 3) -> None:
        self.variable, self.value, self.status = variable, value, status
        super().__init__(f"the start value {variable.name} = {value!r} was rejected")


def set_start_values(start_values: Iterable[tuple[FmuVariable, Any]], setters: Mapping[str, Setter]) -> None:
    """Set each (variable, value) with ``setters[SETTER_OF_TYPE[variable.type]]``, in order.

    Raises StartValueError for the first value a setter rejects (returns
    False or raises; the exception's ``status``, if it has one, is kept).
    """
    for variable, value in start_values:
        setter = setters[SETTER_OF_TYPE[variable.type]]
        try:
            accepted = setter(variable.vr, value)
        except Exception as exc:  # FMPy raises for a status above warning, ctypes for a bad value
            raise StartValueError(variable, value, getattr(exc, "status", 3)) from None
        if accepted is False:
            raise StartValueError(variable, value)


def fmpy_setters(fmu: Any) -> dict[str, Setter]:
    """The setters of an FMPy ``FMU2Slave`` (fmi2SetReal, fmi2SetInteger, ... of one value)."""
    return {
        "Real": lambda vr, value: fmu.setReal([vr], [value]),
        "Integer": lambda vr, value: fmu.setInteger([vr], [value]),
        "Boolean": lambda vr, value: fmu.setBoolean([vr], [value]),
        "String": lambda vr, value: fmu.setString([vr], [value]),
    }

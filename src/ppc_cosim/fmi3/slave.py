"""The FMI 3.0 edition of the package's slaves: per-joint vectors as Float64 arrays (pythonfmu3 0.3.4).

Each vector ``name`` of n elements is one Float64 variable with
``<Dimension start="n"/>`` (n fixed when the FMU is built, from its robot
description); units, descriptions, causalities, variabilities and start
values are those of the FMI 2.0 edition (:class:`ppc_cosim.fmi.slave.VectorSlave`).
The life cycle, failures and FMU state are :class:`ppc_cosim.fmi.slave_core.SlaveCore`.

What this class does about pythonfmu3's traps (docs/fmi3.md):

- every array variable, outputs included, gets its own getter and setter:
  pythonfmu3's default array setter calls ``np.reshape(..., newshape=)``,
  a TypeError with numpy 2.4, and fmi3SetFMUState calls every setter;
- the independent variable ``time`` is registered (fmpy requires one);
- every call from the wrapper that could raise (set/get of values, FMU
  state) is guarded: an exception reaching pythonfmu3's wrapper makes it
  release the instance's objects twice (a crash when it is freed);
- the model description is completed (:mod:`ppc_cosim.fmi3.model_description`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, TypeVar
from xml.etree.ElementTree import Element

import numpy as np
from pythonfmu3 import (
    Float64,
    Fmi3Causality,
    Fmi3Slave,
    Fmi3Status,
    Fmi3StepResult,
    Fmi3Variability,
    Int32,
    String,
)
from pythonfmu3.enums import Fmi3Initial
from pythonfmu3.variables import Dimension, ModelVariable

from ..fmi.slave_core import SlaveCore
from .model_description import complete_fmi3_description

__all__ = ["Fmi3VectorSlave"]

_T = TypeVar("_T")

_KINDS: dict[str, tuple[Fmi3Causality, Fmi3Variability, Fmi3Initial | None]] = {
    "parameter": (Fmi3Causality.parameter, Fmi3Variability.fixed, Fmi3Initial.exact),
    "input": (Fmi3Causality.input, Fmi3Variability.continuous, None),
    "output": (Fmi3Causality.output, Fmi3Variability.continuous, None),
}
"""(causality, variability, initial) of a vector or real variable by kind, as in FMI 2.0."""

_MODEL_ATTRIBUTES = ("description", "author", "license", "version", "copyright", "default_experiment")
"""Class attributes pythonfmu3's constructor overwrites with None (so its XML would lose them)."""


class Fmi3VectorSlave(SlaveCore, Fmi3Slave):
    """pythonfmu3 slave with per-joint vectors as Float64 arrays; see :class:`SlaveCore`."""

    error_status = Fmi3Status.error
    warning_status = Fmi3Status.warning

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        cls = type(self)
        for name in _MODEL_ATTRIBUTES:
            setattr(self, name, getattr(cls, name, None))
        self.clock = 0.0
        """The FMU's time: t + h after a successful doStep(t, h) (the start time is not passed on)."""
        self.register_variable(
            Float64(
                "time",
                causality=Fmi3Causality.independent,
                variability=Fmi3Variability.continuous,
                description="Simulation time",
                unit="s",
                getter=lambda: self.clock,
                setter=self._set_clock,
            )
        )

    def _set_clock(self, value: float) -> None:
        self.clock = float(value)

    # --- variable registration -------------------------------------------------
    def vector(self, name: str, kind: str, unit: str, description: str, size: int | None = None) -> None:
        """Register ``self.<name>`` (a float array) as one Float64 array of ``size`` elements."""
        causality, variability, initial = _KINDS[kind]
        size = len(getattr(self, name)) if size is None else size
        self._sizes[name] = size
        setter = self._rebinding_setter(name) if kind == "output" else self._in_place_setter(name)
        var = Float64(
            name,
            causality=causality,
            variability=variability,
            initial=initial,
            description=description,
            unit=unit,
            dimensions=[Dimension(start=str(size))],
            getter=lambda: np.asarray(getattr(self, name), dtype=float).tolist(),
            setter=setter,
        )
        self.register_variable(var)

    def _in_place_setter(self, name: str) -> Callable[[Any], None]:
        """Write into the array (a parameter's or input's; inputs may be views of a shared buffer)."""

        def setter(values: Any) -> None:
            getattr(self, name)[:] = values

        return setter

    def _rebinding_setter(self, name: str) -> Callable[[Any], None]:
        """Replace the array (an output's, which may be a view into the model's own arrays)."""

        def setter(values: Any) -> None:
            setattr(self, name, np.array(values, dtype=float).reshape(-1))

        return setter

    def scalar(self, name: str, kind: str, unit: str | None, description: str, type_: str = "real") -> None:
        """Register the attribute ``self.<name>`` as one Float64, Int32 or String variable."""
        causality, variability, initial = _KINDS[kind]
        if type_ != "real":
            variability = Fmi3Variability.fixed if kind == "parameter" else Fmi3Variability.discrete
        common = {"causality": causality, "variability": variability, "description": description}
        if kind != "output":
            common["initial"] = initial
        var: ModelVariable
        if type_ == "real":
            var = Float64(name, unit=unit or None, **common)
        elif type_ == "integer":
            var = Int32(name, **common)
        else:
            var = String(name, start=getattr(self, name), **common)
        self.register_variable(var)

    # --- the wrapper's calls, guarded (module notes) ----------------------------------
    def _guarded(self, what: str, call: Callable[[], _T], fallback: Callable[[], _T]) -> _T:
        """``call()``, or after an exception: one Error line, the instance failed, ``fallback()``."""
        try:
            return call()
        except Exception as exc:  # must not reach pythonfmu3 (module notes)
            self._fail(RuntimeError(f"{what} failed: {type(exc).__name__}: {exc}"))
            return fallback()

    def _nan_values(self, vrs: Sequence[int]) -> list[float]:
        """NaN for each element the value references stand for (1 for an unknown one)."""
        sizes = [self.vars[vr].size(self.vars) if vr in self.vars else 1 for vr in vrs]
        return [math.nan] * int(sum(sizes))

    def get_float64(self, vrs: Sequence[int]) -> list[float]:
        return self._guarded(
            "fmi3GetFloat64", lambda: Fmi3Slave.get_float64(self, vrs), lambda: self._nan_values(vrs)
        )

    def set_float64(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        self._guarded("fmi3SetFloat64", lambda: Fmi3Slave.set_float64(self, vrs, values), lambda: None)

    def get_int32(self, vrs: Sequence[int]) -> list[int]:
        return self._guarded("fmi3GetInt32", lambda: Fmi3Slave.get_int32(self, vrs), lambda: [0] * len(vrs))

    def set_int32(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        self._guarded("fmi3SetInt32", lambda: Fmi3Slave.set_int32(self, vrs, values), lambda: None)

    def get_string(self, vrs: Sequence[int]) -> list[str]:
        return self._guarded(
            "fmi3GetString", lambda: Fmi3Slave.get_string(self, vrs), lambda: [""] * len(vrs)
        )

    def set_string(self, vrs: Sequence[int], values: Sequence[str]) -> None:
        self._guarded("fmi3SetString", lambda: Fmi3Slave.set_string(self, vrs, values), lambda: None)

    def _set_fmu_state(self, state: dict) -> None:
        self._guarded("fmi3SetFMUState", lambda: SlaveCore._set_fmu_state(self, state), lambda: None)

    def do_step(self, current_time: float, step_size: float) -> Any:
        """:meth:`SlaveCore.do_step` as a step result: with a plain bool the wrapper would leave the
        host's terminateSimulation unwritten (it never writes eventHandlingNeeded or earlyReturn)."""
        accepted = super().do_step(current_time, step_size)
        if accepted:
            self.clock = current_time + step_size
        return Fmi3StepResult(status=Fmi3Status.ok if accepted else Fmi3Status.discard)

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        """pythonfmu3's model description, completed (:func:`complete_fmi3_description`)."""
        root = super().to_xml(model_options or {})
        return complete_fmi3_description(root, self.vars.values())

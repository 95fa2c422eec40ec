"""One FMI 3.0 instance in the master's step loop: the FMI 2.0 slot's attributes, FMI 3.0 calls.

The master's loop calls the slot's bound ``set_fn(*set_args)``, ``step_fn(*step_args)`` and
``get_fn(*get_args)`` (:meth:`ppc_cosim.cosim.master._Slot.bind`, ctypes arguments converted once)
and checks ``status > 1``; here they are fmi3SetFloat64 and fmi3GetFloat64 themselves (raw, as the
master's :func:`~ppc_cosim.cosim.master._loop_library` gives them) with their own arguments, or
closures around them that scatter or gather, and a closure over fmi3DoStep. FMI 3.0 sets and
gets whole arrays: the connected inputs are scattered into an image of every input array they touch
(the elements not connected keep their start values), and the arrays read are gathered into the
master's value vector; when the scalars are exactly whole arrays in order, the buffers are the
arrays themselves. fmi3DoStep's terminateSimulation or earlyReturn (never allowed here) ends the run
like an error status, with a message saying which. See docs/fmi3.md.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from .fmu_loader import FmuVariable, LoadedFMU
from .master import _FailureError, _loop_library, _raw, _Slot
from .scenario import RunPlan
from .start_values import StartValueError

__all__ = ["Fmi3Slot"]

_C_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_FLAGGED = 0x100
"""Added to fmi3DoStep's status when it set terminateSimulation or earlyReturn (internal)."""
_SETTERS = {
    "Float64": "setFloat64",
    "Int32": "setInt32",
    "Int64": "setInt64",
    "Boolean": "setBoolean",
    "String": "setString",
    "Enumeration": "setInt64",
}
"""The FMU3Slave method (fmi3SetX) of each FMI 3.0 type a start value can have."""


def _parsed(native_type: str, text: object) -> Any:
    """A start attribute's text as a value of ``native_type`` (0 / False / "" if absent)."""
    if native_type == "String":
        return "" if text is None else str(text)
    if native_type == "Boolean":
        return str(text).lower() in ("true", "1")
    if native_type == "Float64":
        return 0.0 if text is None else float(str(text))
    return 0 if text is None else int(str(text))


def array_images(variables: Iterable[FmuVariable]) -> dict[int, list[Any]]:
    """{value reference: the array's (or scalar's) values from the model description's start}."""
    images: dict[int, list[Any]] = {}
    for v in variables:
        image = images.setdefault(v.vr, [None] * v.size)
        image[max(v.element, 1) - 1] = _parsed(v.native_type, v.start)
    return images


class _Transfer:
    """The arrays behind a list of scalars: their value references, one buffer of all their elements,
    and each scalar's position in that buffer."""

    def __init__(self, scalars: Sequence[FmuVariable], images: dict[int, list[Any]]) -> None:
        self.arrays: list[int] = []
        for v in scalars:
            if v.vr not in self.arrays:
                self.arrays.append(v.vr)
        self.offsets: dict[int, int] = {}
        total = 0
        for vr in self.arrays:
            self.offsets[vr], total = total, total + len(images[vr])
        self.vr = (ctypes.c_uint * max(len(self.arrays), 1))(*self.arrays)
        self.n_vr = len(self.arrays)
        self.buffer = np.zeros(max(total, 1))
        self.n_values = total
        self.ptr = self.buffer.ctypes.data_as(_C_DOUBLE_P)
        where = [self.offsets[v.vr] + max(v.element, 1) - 1 for v in scalars]
        self.positions = np.asarray(where, dtype=np.intp)
        self.whole = len(scalars) == total and bool(np.all(self.positions == np.arange(total)))
        self.load(images)

    def call_args(self, component: ctypes.c_void_p, ptr: Any = None) -> tuple[Any, ...]:
        """The ctypes arguments of fmi3SetFloat64 / fmi3GetFloat64 of these arrays, converted once:
        (instance, value references, their count, the values (``ptr``, default the buffer), their count)."""
        values = self.ptr if ptr is None else ptr
        return (component, self.vr, ctypes.c_size_t(self.n_vr), values, ctypes.c_size_t(self.n_values))

    def load(self, images: dict[int, list[Any]]) -> None:
        """Copy the arrays' current values (``images``) into the buffer."""
        for vr in self.arrays:
            self.buffer[self.offsets[vr] : self.offsets[vr] + len(images[vr])] = images[vr]


class Fmi3Slot(_Slot):
    """One FMI 3.0 instance at run time, with the attributes and methods of the master's FMI 2.0 slot
    (whose ``__init__`` it does not call: the shared attributes come from its ``take_instance``, the
    value references, buffers and calls are the FMI 3.0 ones)."""

    SET_CALL, STEP_CALL, GET_CALL = "fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64"

    def __init__(
        self, loaded: LoadedFMU, plan_index: int, plan: RunPlan, values: np.ndarray, offset: int
    ) -> None:
        spec = self.take_instance(loaded, plan_index, plan, values, offset)
        self.images = array_images(loaded.info.variables)
        self._inputs = _Transfer(spec.inputs, self.images)
        self.in_vr = self._inputs.vr
        self.in_view = self._inputs.buffer[: self.n_in] if self._inputs.whole else np.zeros(self.n_in)
        self.in_ptr = self.in_view.ctypes.data_as(_C_DOUBLE_P)
        self._reads = _Transfer(spec.reads, self.images)
        self.read_vr = self._reads.vr
        lib = _loop_library(loaded)  # raw calls, with the GIL kept for a pythonfmu3 binary (see there)
        component = ctypes.c_void_p(self.c)
        set_raw, set_args = _raw(lib, "fmi3SetFloat64"), self._inputs.call_args(component)
        get_raw = _raw(lib, "fmi3GetFloat64")
        get_args = self._reads.call_args(component, self.read_ptr if self._reads.whole else None)
        self.flag_detail = ""
        self.gather = True  # the master's loop stages the inputs in in_view (the arrays' buffer if whole)
        set_call = set_raw if self._inputs.whole else self._scattering(set_raw, set_args)
        get_call = get_raw if self._reads.whole else self._gathering(get_raw, get_args)
        self.bind(set_call, self._stepper(_raw(lib, "fmi3DoStep")), get_call, plan.experiment.step)
        self.set_args, self.get_args = set_args, get_args  # the FMI 3.0 calls' own, converted once

    def _scattering(self, set_raw: Callable[..., int], args: tuple[Any, ...]) -> Callable[..., int]:
        """The set call when the inputs are not whole arrays in order: the staged inputs scattered into
        their arrays' buffer, then fmi3SetFloat64(*args) of those arrays."""
        t = self._inputs
        staged, positions, full = self.in_view, t.positions, t.buffer

        def set_arrays(*_: Any) -> int:
            full[positions] = staged
            return set_raw(*args)

        return set_arrays

    def _gathering(self, get_raw: Callable[..., int], args: tuple[Any, ...]) -> Callable[..., int]:
        """The get call when the reads are not whole arrays in order: fmi3GetFloat64(*args) into the
        arrays' buffer, then the read elements gathered into the master's values."""
        t = self._reads
        view, positions = self.read_view, t.positions

        def get_arrays(*_: Any) -> int:
            status = get_raw(*args)
            t.buffer.take(positions, out=view)
            return status

        return get_arrays

    def _stepper(self, do_step_raw: Callable[..., int]) -> Callable[..., int]:
        """do_step(c, t, h, no_set_state_before) with the loop's ctypes arguments: fmi3DoStep; the
        status, plus _FLAGGED if the FMU set terminateSimulation or earlyReturn (pythonfmu3 0.3.4 never
        writes earlyReturn or eventHandlingNeeded, so they are False from here on until an FMU sets them)."""
        event, terminate, early = ctypes.c_bool(False), ctypes.c_bool(False), ctypes.c_bool(False)
        last = ctypes.c_double(0.0)
        refs = ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last)
        flags = ctypes.c_bool(False), ctypes.c_bool(True)  # fmi3Boolean, one byte

        def do_step(c: Any, t: Any, h: Any, no_set_state_before: Any) -> int:
            status: int = do_step_raw(c, t, h, flags[bool(no_set_state_before)], *refs)
            if status > 1 or not (terminate.value or early.value):
                return status
            if terminate.value:
                self.flag_detail = "terminateSimulation = true (the FMU asked to end the simulation)"
            else:
                self.flag_detail = f"earlyReturn = true at t = {last.value:.6g} s (not allowed by the master)"
            return status + _FLAGGED

        return do_step

    def check(self, call: str, status: int, t: float | None = None, detail: str = "") -> None:
        """Raise the master's failure for error, fatal or discard, or a step the FMU flagged."""
        if status > 1:
            if status >= _FLAGGED:
                status, detail = status - _FLAGGED, self.flag_detail
            self.loaded.note_status(status)
            raise _FailureError(self, call, status, detail, t)

    def enter_initialization_mode(self, start: float, stop: float) -> None:
        """fmi3EnterInitializationMode(no tolerance, start, stop defined), like FMI 2.0's
        fmi2SetupExperiment(no tolerance, start, stop) and fmi2EnterInitializationMode."""
        fn = self.loaded.fmu.dll.fmi3EnterInitializationMode
        self.check("fmi3EnterInitializationMode", fn(self.c, False, 0.0, start, True, stop))

    def exit_initialization_mode(self) -> None:
        self.check("fmi3ExitInitializationMode", self.loaded.fmu.dll.fmi3ExitInitializationMode(self.c))

    def set_start_values(self, start_values: Iterable[tuple[FmuVariable, Any]]) -> None:
        """Each (variable, value) with fmpy's fmi3SetX, in order; an array element sets its whole
        array (the other elements as they stand: start values set so far, else the model
        description's). The input arrays' unconnected elements keep these values."""
        fmu = self.loaded.fmu
        for var, value in start_values:
            image = self.images[var.vr]
            image[max(var.element, 1) - 1] = value
            try:
                getattr(fmu, _SETTERS[var.native_type])([var.vr], list(image))
            except Exception as exc:  # FMPy raises for a status above warning, ctypes for a bad value
                raise StartValueError(var, value, getattr(exc, "status", 3)) from None
        self._inputs.load(self.images)

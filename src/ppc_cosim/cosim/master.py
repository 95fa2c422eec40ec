"""The FMPy co-simulation master: fixed communication step, Gauss-Seidel or Jacobi.

Time comes from an integer step counter, t_k = t0 + k h (no accumulated
rounding). Value references are resolved and ctypes buffers allocated once;
each step is a handful of raw FMI calls per instance.

* Gauss-Seidel: for each instance in the scenario's order, set its inputs
  from the connected outputs as they stand now, doStep it, read its outputs
  (so the next instance sees them).
* Jacobi: at each communication point set every instance's inputs from the
  outputs of that point, then step every instance, then read every output.

Row k of the result holds t_k and the recorded values as they stand when the
master reaches t_k, before stepping. An fmi2Error, fmi2Fatal or fmi2Discard
ends the run: the rows up to that point are kept, every FMU is ended as FMI
2.0 allows (terminated and freed; after an error only freed; after a fatal
status left alone), and the outcome says which FMU failed, in which call, and
what it logged, in its message and as fields (:class:`~ppc_cosim.cosim.outcome.Failure`).
The rows go to the recorder every CHUNK steps from a buffer of CHUNK + 1 rows, so the master's memory
does not grow with the run. A Ctrl-C or SIGTERM ends the run as ``interrupted`` (at the next chunk; a
second Ctrl-C at once, :mod:`.interrupts`). An FMI 3.0 FMU runs in the same loop through an
:class:`~ppc_cosim.cosim.fmi3_slot.Fmi3Slot` (fmi3SetFloat64 / fmi3DoStep / fmi3GetFloat64 of whole
arrays), so a scenario may mix editions. See docs/scenarios.md and docs/fmi3.md.
"""

from __future__ import annotations

import ctypes
import time as _time
from collections.abc import Callable
from typing import Any

import numpy as np

from .fmu_loader import LoadedFMU, open_fmu, status_label
from .interrupts import run_signals
from .outcome import Failure, Outcome, ProgressFn, Recorder, run_outcome, start_value_origin
from .recording import RowKeeper
from .scenario import InstancePlan, RunPlan
from .start_values import StartValueError, fmpy_setters, set_start_values

__all__ = ["CHUNK", "Outcome", "Recorder", "ProgressFn", "simulate"]

CHUNK = 250
"""Steps between flushes to the recorder, progress reports and interrupt checks."""

_C_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


class _FailureError(Exception):
    """An FMI call returned error, fatal or discard (internal)."""

    def __init__(
        self,
        slot: _Slot,
        call: str,
        status: int,
        detail: str = "",
        t: float | None = None,
        logged: bool = False,
    ) -> None:
        self.slot, self.call, self.status, self.detail, self.t = slot, call, status, detail, t
        self.logged = logged
        super().__init__(call)


def _raw(dll: ctypes.CDLL, name: str) -> Callable[..., int]:
    """A second function object for ``name`` without argtypes (fmpy's keeps its own): called with
    ctypes arguments only, it skips the per-call argument conversion; restype int (the status)."""
    return dll._FuncPtr((name, dll))


def _loop_library(loaded: LoadedFMU) -> ctypes.CDLL:
    """The FMU's library as the step loop calls it: for a pythonfmu binary the same library as a
    ctypes.PyDLL, whose calls keep the GIL.

    fmpy's CDLL releases the GIL around every call, and pythonfmu's C++ takes it straight back
    (PyGILState_Ensure) to run the slave's Python code in this interpreter: keeping it saves that
    round trip (0.15 us per call). It is safe for these calls: pythonfmu only takes the GIL
    (re-entrant for the thread that holds it), the logger callback takes it the same way, and
    PyDLL raises a Python error left set by the call instead of leaving it pending. Other binaries
    keep fmpy's CDLL: a native FMU's calls still let other Python threads run meanwhile.
    """
    dll = loaded.fmu.dll
    return ctypes.PyDLL(dll._name, handle=dll._handle) if loaded.runs_python else dll


class _Slot:
    """One instance at run time: its FMU, value references, buffers and raw FMI 2.0 calls.

    :func:`_steps` calls ``set_fn(*set_args)`` (after gathering the inputs with ``src`` into
    ``in_view`` when ``gather``), ``step_fn(*step_args)`` with ``step_time.value = t``, and
    ``get_fn(*get_args)`` (into the slot's part of the master's values); names of these calls for
    failure messages: SET_CALL, STEP_CALL, GET_CALL.
    """

    SET_CALL, STEP_CALL, GET_CALL = "fmi2SetReal", "fmi2DoStep", "fmi2GetReal"

    def __init__(
        self, loaded: LoadedFMU, plan_index: int, plan: RunPlan, values: np.ndarray, offset: int
    ) -> None:
        spec = self.take_instance(loaded, plan_index, plan, values, offset)
        dll = _loop_library(loaded)
        self.in_vr = (ctypes.c_uint * max(self.n_in, 1))(*(v.vr for v in spec.inputs))
        first = int(self.src[0]) if self.n_in else 0
        self.gather = not np.array_equal(self.src, np.arange(first, first + self.n_in))
        # consecutive sources are read in place from the master's values; others gathered into in_buf
        self.in_buf = np.zeros(max(self.n_in, 1))
        self.in_view = self.in_buf[: self.n_in]
        in_data = self.in_buf if self.gather else values[first:]
        self.in_ptr = in_data.ctypes.data_as(_C_DOUBLE_P)
        self.read_vr = (ctypes.c_uint * max(self.n_read, 1))(*(v.vr for v in spec.reads))
        self.bind(
            _raw(dll, "fmi2SetReal"), _raw(dll, "fmi2DoStep"), _raw(dll, "fmi2GetReal"), plan.experiment.step
        )

    def take_instance(
        self, loaded: LoadedFMU, plan_index: int, plan: RunPlan, values: np.ndarray, offset: int
    ) -> InstancePlan:
        """The attributes every slot has (FMU, names, sources, counts, its part of the master's values
        ``read_view`` at ``offset``); the instance's plan."""
        spec = plan.instances[plan_index]
        self.loaded = loaded
        self.name = spec.name
        self.fmu_name = spec.fmu.name
        self.c = loaded.component
        self.src = np.asarray(plan.sources[plan_index], dtype=np.intp)
        self.n_in = len(spec.inputs)
        self.n_read = len(spec.reads)
        self.read_view = values[offset : offset + self.n_read]
        self.read_ptr = self.read_view.ctypes.data_as(_C_DOUBLE_P)
        self.mark = 0
        return spec

    def bind(
        self, set_fn: Callable[..., int], step_fn: Callable[..., int], get_fn: Callable[..., int], h: float
    ) -> None:
        """The calls :func:`_steps` makes, with their arguments converted once: set_fn(c, in_vr, n_in,
        in_ptr), step_fn(c, step_time, h, 1), get_fn(c, read_vr, n_read, read_ptr) (c a c_void_p, the
        counts c_size_t, the times c_double, the flag c_int; step_time's value is set to t each step)."""
        component = ctypes.c_void_p(self.c)
        self.set_fn, self.step_fn, self.get_fn = set_fn, step_fn, get_fn
        self.step_time = ctypes.c_double(0.0)
        self.set_args = (component, self.in_vr, ctypes.c_size_t(self.n_in), self.in_ptr)
        self.step_args = (component, self.step_time, ctypes.c_double(h), ctypes.c_int(1))
        self.get_args = (component, self.read_vr, ctypes.c_size_t(self.n_read), self.read_ptr)

    def check(self, call: str, status: int, t: float | None = None, detail: str = "") -> None:
        """Raise _FailureError for error, fatal or discard (warnings pass: the logger shows them)."""
        if status > 1:
            self.loaded.note_status(status)
            raise _FailureError(self, call, status, detail, t)

    def set_inputs(self, values: np.ndarray, t: float | None = None) -> None:
        """Set the inputs from the master's ``values`` (one SET_CALL)."""
        if self.n_in:
            if self.gather:
                values.take(self.src, out=self.in_view)
            self.check(self.SET_CALL, self.set_fn(*self.set_args), t)

    def read(self, t: float | None = None) -> None:
        """Read the outputs into the master's values (one GET_CALL)."""
        if self.n_read:
            self.check(self.GET_CALL, self.get_fn(*self.get_args), t)


def _new_slot(loaded: LoadedFMU, index: int, plan: RunPlan, values: np.ndarray, offset: int) -> _Slot:
    """The run-time slot of an instance: a _Slot, or for an FMI 3.0 FMU an Fmi3Slot (:mod:`.fmi3_slot`)."""
    if loaded.info.fmi_version == "2.0":
        return _Slot(loaded, index, plan, values, offset)
    from .fmi3_slot import Fmi3Slot

    return Fmi3Slot(loaded, index, plan, values, offset)


def _set_start_values(slot: _Slot, plan: RunPlan, index: int) -> None:
    from .fmi3_slot import Fmi3Slot

    try:
        if isinstance(slot, Fmi3Slot):
            slot.set_start_values(plan.instances[index].start_values)
        else:
            set_start_values(plan.instances[index].start_values, fmpy_setters(slot.loaded.fmu))
    except StartValueError as exc:
        slot.loaded.note_status(exc.status)
        var, value = exc.variable, exc.value
        call = f"fmi3Set{var.native_type}" if var.native_type else f"fmi2Set{var.type}"
        raise _FailureError(slot, f"{call} of {var.name} = {value!r}", exc.status) from None


def _initialise(slots: list[_Slot], plan: RunPlan, values: np.ndarray) -> None:
    """Instantiated -> setupExperiment, enterInitializationMode, start values, one transfer, exit
    (FMI 3.0: enterInitializationMode with the start and stop times, start values, transfer, exit)."""
    from .fmi3_slot import Fmi3Slot

    e = plan.experiment
    for slot in slots:
        slot.mark = len(slot.loaded.log)
        if not isinstance(slot, Fmi3Slot):
            fn = slot.loaded.fmu.dll.fmi2SetupExperiment
            slot.check("fmi2SetupExperiment", fn(slot.c, 0, 0.0, e.start, 1, e.stop))
    for slot in slots:
        if isinstance(slot, Fmi3Slot):
            slot.enter_initialization_mode(e.start, e.stop)
        else:
            slot.check("fmi2EnterInitializationMode", slot.loaded.fmu.dll.fmi2EnterInitializationMode(slot.c))
    for index, slot in enumerate(slots):
        _set_start_values(slot, plan, index)
    for slot in slots:  # one transfer, so the inputs are consistent when initialisation ends
        slot.read()
    for slot in slots:
        slot.set_inputs(values)
    for slot in slots:
        if isinstance(slot, Fmi3Slot):
            slot.exit_initialization_mode()
            _check_logged_errors(slot, "fmi3ExitInitializationMode")
        else:
            slot.check("fmi2ExitInitializationMode", slot.loaded.fmu.dll.fmi2ExitInitializationMode(slot.c))
            _check_logged_errors(slot, "fmi2ExitInitializationMode")
    for slot in slots:
        slot.read(e.start)
    for slot in slots:
        _check_logged_errors(slot, "initialisation")


def _check_logged_errors(slot: _Slot, call: str) -> None:
    """An FMU that logged an error during initialisation failed, whatever status it returned."""
    if any(record.status >= 3 for record in slot.loaded.log[slot.mark :]):
        slot.loaded.note_status(3)
        raise _FailureError(slot, call, 3, logged=True)


def _failure_message(plan: RunPlan, failure: _FailureError) -> str:
    slot = failure.slot
    when = f" at t = {failure.t:.6g} s" if failure.t is not None else " during initialisation"
    logged = failure.detail or slot.loaded.error_message(slot.mark)
    prefix = f"{slot.name}: "
    if logged.startswith(prefix):
        logged = logged[len(prefix) :]
    verb = "logged" if failure.logged else "returned"
    origin = start_value_origin(plan, slot.name, f"{failure.call} {logged}") if failure.t is None else ""
    return (
        f"run {plan.name}: instance {slot.name} ({slot.fmu_name}): {failure.call}{when} "
        f"{verb} {status_label(failure.status)}: {logged}{origin}"
    )


def simulate(plan: RunPlan, recorder: Recorder | None = None, progress: ProgressFn | None = None) -> Outcome:
    """Run one co-simulation with FMPy; return how it ended (never raises for an FMU failure).

    The rows go to ``recorder`` every CHUNK steps from a buffer of CHUNK + 1 rows (the Outcome then
    holds none of them); without a recorder the Outcome holds them all. A Ctrl-C or SIGTERM is an
    ``interrupted`` outcome. Raises FMUFileError if an FMU cannot be loaded (the FMUs opened so far
    are freed), the recorder's error if it cannot write.
    """
    e = plan.experiment
    n_steps = e.steps
    n_values = sum(len(i.reads) for i in plan.instances)
    values = np.zeros(max(n_values, 1))
    rec_idx = np.asarray([index for _, index in plan.columns], dtype=np.intp)
    buffer = np.full((CHUNK + 1, 1 + len(rec_idx)), np.nan)  # row j of a chunk from k0: t_(k0 + j)
    record = buffer[:, 1:]
    keeper = None
    if recorder is None:  # no recorder: keep every row in memory
        recorder = keeper = RowKeeper(plan.column_names)
    sink: Recorder = recorder
    slots: list[_Slot] = []
    started = _time.perf_counter()
    last = buffer[:0]
    status, message = "ok", ""
    failure: Failure | None = None

    def flush(first: int, upto: int) -> None:
        """Rows first..upto - 1 of the buffer to the recorder; they are the last recorded."""
        nonlocal last
        if upto > first:
            sink.write(buffer[first:upto])
            last = buffer[upto - 1 : upto].copy()

    with run_signals() as signals:
        try:
            offset = 0
            for index, spec in enumerate(plan.instances):
                loaded = open_fmu(spec.fmu, spec.name)
                slots.append(_new_slot(loaded, index, plan, values, offset))
                offset += len(spec.reads)
            ordered = [slots[i] for i in plan.order]
            _initialise(slots, plan, values)
            buffer[0, 0] = e.start
            np.take(values, rec_idx, out=record[0])
            flush(0, 1)
            groups = [ordered] if plan.algorithm == "jacobi" else [[slot] for slot in ordered]
            k = 0
            while k < n_steps:
                if signals.stop:
                    status, message = "interrupted", interrupted_message(plan, e.time(k))
                    break
                stop = min(k + CHUNK, n_steps)
                buffer[1 : stop - k + 1, 0] = e.start + np.arange(k + 1, stop + 1) * e.step
                try:
                    _steps(groups, values, record, rec_idx, e.start, e.step, k, stop)
                except _StepError as done:
                    flush(1, done.k - k + 1)
                    raise done.failure from None
                flush(1, stop - k + 1)
                k = stop
                if progress is not None:
                    progress(k, n_steps)
        except _FailureError as error:
            if signals.abort:  # the second Ctrl-C reached the FMU's code: its fmi2Fatal is ours
                status, message = "interrupted", interrupted_message(plan, error.t)
            else:
                status, message = "failed", _failure_message(plan, error)
                failure = Failure(error.t, error.slot.name, error.call, status_label(error.status))
        except KeyboardInterrupt:  # the second Ctrl-C, in the master's own code
            at = float(last[0, 0]) if len(last) else None
            status, message = "interrupted", interrupted_message(plan, at)
        finally:
            for slot in slots:
                slot.loaded.close()
    logs = {slot.name: slot.loaded.log for slot in slots}
    data = keeper.rows() if keeper is not None else buffer[:0]
    return run_outcome(plan, status, message, data, started, logs, failure, last)


def interrupted_message(plan: RunPlan, t: float | None) -> str:
    """The one-line message of an interrupted run (at the time of its last row, if it has one)."""
    when = f"at t = {t:.6g} s" if t is not None else "before its first step"
    return f"run {plan.name}: interrupted {when}"


class _StepError(Exception):
    """A failure inside the step loop at step k (rows 0..k are recorded)."""

    def __init__(self, k: int, failure: _FailureError) -> None:
        self.k, self.failure = k, failure
        super().__init__(k)


_Call = tuple[Callable[..., int], tuple[Any, ...], tuple[np.ndarray, np.ndarray] | None, _Slot, str, bool]
"""One FMI call of a communication step: (function, arguments, (sources, buffer) to gather the inputs
into first or None, its slot, its name, whether a failure is at t + h (a get) rather than t)."""


def schedule(groups: list[list[_Slot]]) -> list[_Call]:
    """The FMI calls of one communication step, in order: group by group, every instance of the group
    takes its inputs as they stand (fmi2SetReal), then all of them step, then all publish (fmi2GetReal).
    Gauss-Seidel: one group per instance, in the scenario's order; Jacobi: one group of every instance
    (all see the outputs of t_k). Instances without inputs (outputs) make no set (get) call."""
    calls: list[_Call] = []
    for group in groups:
        for s in group:
            if s.n_in:
                gather = (s.src, s.in_view) if s.gather else None
                calls.append((s.set_fn, s.set_args, gather, s, s.SET_CALL, False))
        calls.extend((s.step_fn, s.step_args, None, s, s.STEP_CALL, False) for s in group)
        calls.extend((s.get_fn, s.get_args, None, s, s.GET_CALL, True) for s in group if s.n_read)
    return calls


def _steps(
    groups: list[list[_Slot]],
    values: np.ndarray,
    record: np.ndarray,
    rec_idx: np.ndarray,
    t0: float,
    h: float,
    k0: int,
    k1: int,
) -> None:
    """Steps k0..k1-1, each the calls of :func:`schedule` at t = t0 + k h; the values of t_(k + 1) go
    to ``record[k - k0 + 1]``."""
    take = values.take  # the ndarray method: np.take adds a Python wrapper per call
    every = len(rec_idx) == len(values) and bool((rec_idx == np.arange(len(values))).all())
    calls = schedule(groups)
    clocks = [s.step_time for group in groups for s in group]
    k = k0
    try:
        for row, k in enumerate(range(k0, k1), start=1):
            t = t0 + k * h
            for clock in clocks:
                clock.value = t
            for fn, args, gather, slot, name, after in calls:
                if gather is not None:
                    take(gather[0], out=gather[1])
                status = fn(*args)
                if status > 1:
                    slot.check(name, status, t + h if after else t)
            if every:  # every value, in order: a plain copy is half the time of take
                record[row] = values
            else:
                take(rec_idx, out=record[row])
    except _FailureError as failure:
        raise _StepError(k, failure) from None

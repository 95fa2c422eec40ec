"""The libcosim engine: run a scenario with the Open Simulation Platform's master (PyPI ``libcosimpy``).

``ppc-cosim run SCENARIO --master jacobi --engine libcosim``. libcosim is a
second, independent master: it loads the same FMU files with its own FMI
importer (FMI Library), sets the start values, connects the Real variables
and steps with its fixed-step algorithm, which is Jacobi: every FMU does
``doStep(t_k, h)`` on the inputs of t_k, then the outputs are transferred
to the connected inputs. So it can only run a scenario whose master is
Jacobi; :func:`check_scenario` refuses a Gauss-Seidel one.

Time in libcosim is an integer count of nanoseconds: the step and the
start and stop times must be whole nanoseconds, and libcosimpy 0.0.6
creates executions at t = 0 only. The FMUs see ``t_k = k h`` converted
from nanoseconds, which can differ from the FMPy master's ``t0 + k h`` in
the last bit.

Recording: a time-series observer on every recorded variable; libcosim
samples after initialisation (step 0) and after every step, which is row k
of the FMPy master's CSV (the values as they stand when the master reaches
t_k, before stepping; a recorded input is the value the FMU held during the
step ending at t_k). The runner writes the same CSV and summary as for the
``fmpy`` engine.

Logging: libcosim instantiates the FMUs with logging on; their messages go
through libcosim's own logger (level WARNING and above: libcosim's output
level is set to WARNING, its debug output is noise), which writes to the
process's standard output; during a run the engine points file descriptor 1
at stderr, so they appear on stderr like the fmpy engine's. They cannot be
collected into ``Outcome.logs``, which stays empty. A failing step ends the run with libcosim's last error
message; rows up to the failing step are kept; the outcome's ``failure`` has the time and the call,
not the instance or its fmi2Status, which libcosim's API does not report.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
import time as _time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from ..build import ENTRY_MARKER
from ..fmu_loader import FmuVariable, fmi_version, hold_stolen_reference
from ..interrupts import run_signals
from ..master import CHUNK, interrupted_message
from ..outcome import Failure, Outcome, ProgressFn, Recorder, run_outcome
from ..recording import RowKeeper
from ..scenario import RunPlan, Scenario
from ..start_values import Setter, StartValueError, set_start_values
from ..workdir import temporary_folder_for_children
from . import EngineError

if TYPE_CHECKING:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

__all__ = ["check_plan", "check_scenario", "simulate", "NANOSECONDS"]

NANOSECONDS = 1_000_000_000
"""libcosim time unit: ns per s."""

_BUFFER = 4 * CHUNK
"""Samples kept per observed variable (read after every chunk of steps)."""


def _ns(seconds: float, what: str, where: str) -> int:
    """``seconds`` as whole nanoseconds (EngineError if it is not one)."""
    count = round(seconds * NANOSECONDS)
    if not math.isclose(count / NANOSECONDS, seconds, rel_tol=1e-12, abs_tol=1e-15):
        raise EngineError(
            f"{where}: {what} = {seconds!r} s is not a whole number of nanoseconds; "
            "expected a time libcosim can represent (it counts in ns)"
        )
    return count


def _check(algorithm: str, start: float, step: float, where: str) -> None:
    if algorithm != "jacobi":
        raise EngineError(
            f"{where}: the libcosim engine's master is Jacobi (every FMU steps, then the outputs are "
            f"transferred) but this scenario's master is {algorithm}; pass --master jacobi to run it there"
        )
    if start != 0.0:
        raise EngineError(
            f"{where}: experiment.start = {start!r} s; the libcosim engine starts at t = 0 only "
            "(libcosimpy 0.0.6 creates its executions at time 0)"
        )
    if _ns(step, "experiment.step", where) < 1:
        raise EngineError(f"{where}: experiment.step = {step!r} s; expected at least 1 ns")


def _refuse_fmi3(fmus: list[tuple[str, Path]]) -> None:
    """EngineError naming the first FMI 3.0 FMU of (instance, FMU file): libcosimpy 0.0.6 loads FMI 1.0
    and 2.0 only (its FMI Library build knows no FMI 3.0; adding an FMI 3.0 FMU crashes the process)."""
    for instance, fmu in fmus:
        if fmi_version(fmu) == "3.0":
            raise EngineError(
                f"{fmu}: instance {instance} is an FMI 3.0 FMU, which the libcosim engine cannot load"
                " (libcosimpy 0.0.6 loads FMI 1.0 and 2.0 only); use --engine fmpy"
            )


def check_scenario(scenario: Scenario) -> None:
    """Raise EngineError (one line) if libcosim cannot run ``scenario`` or libcosimpy is missing."""
    e = scenario.experiment
    _check(scenario.algorithm, e.start, e.step, str(scenario.path))
    _refuse_fmi3([(i.name, fmu) for i in scenario.instances for fmu in i.fmus])
    _import_libcosimpy()


def check_plan(plan: RunPlan) -> None:
    """Raise EngineError (one line) if libcosim cannot run ``plan``."""
    e = plan.experiment
    _check(plan.algorithm, e.start, e.step, f"{plan.scenario}: run {plan.name}")
    _refuse_fmi3([(spec.name, spec.fmu) for spec in plan.instances])


def _import_libcosimpy() -> ModuleType:
    try:
        from libcosimpy import CosimLogging
    except ImportError as exc:
        raise EngineError(
            f"the libcosim engine needs the PyPI package libcosimpy (pip install libcosimpy==0.0.6): {exc}"
        ) from None
    # First, before anything else of libcosim runs: its default output level prints debug noise.
    CosimLogging.log_output_level(CosimLogging.CosimLogLevel.WARNING)
    return CosimLogging


def _balance_pythonfmu(fmu: Path) -> None:
    """Balance pythonfmu 0.7.0's extra Py_DECREF of the slave module's globals per fmi2Instantiate.

    The package's own FMUs do it in their entry module (see build.py); for
    other pythonfmu FMUs loaded into this process, add the reference here (as
    :mod:`ppc_cosim.cosim.fmu_loader` does for FMPy).
    """
    try:
        with zipfile.ZipFile(fmu) as archive:
            name = archive.read("resources/slavemodule.txt").decode("utf-8").strip()
    except (KeyError, OSError, zipfile.BadZipFile):
        return
    module = sys.modules.get(name)
    if module is not None and ENTRY_MARKER not in module.__dict__:
        hold_stolen_reference(module.__dict__)


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Point file descriptor 1 at stderr (libcosim's logger writes FMU messages to stdout)."""
    try:
        libc = ctypes.CDLL(None)
        saved = os.dup(1)
    except OSError:  # no C library handle or no fd 1: leave the streams alone
        yield
        return
    sys.stdout.flush()
    libc.fflush(None)
    os.dup2(2, 1)
    try:
        yield
    finally:
        libc.fflush(None)  # libcosim's messages are in C stdio's buffer until now
        os.dup2(saved, 1)
        os.close(saved)


class _Samples:
    """Raw access to libcosim's time-series observer (one ctypes function object of our own)."""

    def __init__(self, observer: CosimObserver) -> None:
        from libcosimpy._internal import libcosimc

        # CDLL[name] gives a fresh function object: setting its argtypes does not touch libcosimpy's.
        fn = libcosimc()["cosim_observer_slave_get_real_samples"]
        fn.restype = ctypes.c_int64
        fn.argtypes = [
            ctypes.c_void_p,
            ctypes.c_int,
            ctypes.c_uint32,
            ctypes.c_int64,
            ctypes.c_size_t,
            ctypes.POINTER(ctypes.c_double),
            ctypes.POINTER(ctypes.c_int64),
            ctypes.POINTER(ctypes.c_int64),
        ]
        self.fn = fn
        self.observer = ctypes.cast(observer.ptr(), ctypes.c_void_p)
        self.values = np.zeros(_BUFFER)
        self.steps = np.zeros(_BUFFER, dtype=np.int64)
        self.times = np.zeros(_BUFFER, dtype=np.int64)

    def read(self, slave: int, vr: int, first: int, count: int) -> np.ndarray:
        """The samples of steps first .. first + count - 1 (fewer if libcosim has fewer)."""
        if not 0 <= count <= _BUFFER:
            raise ValueError(f"at most {_BUFFER} samples per read, not {count}")
        n = self.fn(
            self.observer,
            slave,
            vr,
            first,
            count,
            self.values.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
            self.steps.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
            self.times.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
        )
        if n < 0:
            from libcosimpy._internal import get_last_error_message

            raise EngineError(f"libcosim: cannot read the recorded samples: {get_last_error_message()}")
        if n and not np.array_equal(self.steps[:n], np.arange(first, first + n)):
            raise EngineError(f"libcosim: recorded samples of steps {self.steps[:n]} for {first}..")
        return self.values[:n]


def simulate(plan: RunPlan, recorder: Recorder | None = None, progress: ProgressFn | None = None) -> Outcome:
    """Run one co-simulation with libcosim; return how it ended (never raises for an FMU failure).

    The rows go to ``recorder`` chunk by chunk from a buffer of CHUNK + 1 rows (without a recorder
    the Outcome holds them all); a Ctrl-C or SIGTERM ends the run as ``interrupted``
    (:mod:`..interrupts`). Raises EngineError if libcosim cannot run the plan (Gauss-Seidel, a start
    time other than 0, a step that is not whole ns) or libcosimpy is missing,
    FMUFileError if libcosim cannot load an FMU, the recorder's error if it cannot write.
    """
    check_plan(plan)
    _import_libcosimpy()
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    e = plan.experiment
    step_ns = _ns(e.step, "experiment.step", plan.name)
    n_steps = e.steps
    started = _time.perf_counter()

    # which instance and variable each entry of the master's value vector is
    owners: list[tuple[int, FmuVariable]] = []
    for index, spec in enumerate(plan.instances):
        owners += [(index, var) for var in spec.reads]

    execution = CosimExecution.from_step_size(step_size=step_ns)
    slaves: list[object] = []  # keep the CosimLocalSlave objects alive as long as the execution
    with temporary_folder_for_children():  # libcosim extracts the FMUs under TMPDIR (see ..workdir)
        index_of = _add_slaves(plan, execution, slaves)

    for plan_index, spec in enumerate(plan.instances):
        try:
            set_start_values(spec.start_values, _setters(execution, index_of[plan_index]))
        except StartValueError as exc:
            raise EngineError(
                f"run {plan.name}: instance {spec.name}: libcosim rejected the start value "
                f"{exc.variable.name} = {exc.value!r}: {get_last_error_message()}"
            ) from None
    for plan_index, spec in enumerate(plan.instances):
        for var, source in zip(spec.inputs, plan.sources[plan_index], strict=True):
            src_index, src_var = owners[source]
            status = execution.connect_real_variables(
                index_of[src_index], src_var.vr, index_of[plan_index], var.vr
            )
            if status != 0:
                raise EngineError(
                    f"run {plan.name}: libcosim cannot connect {plan.instances[src_index].name}."
                    f"{src_var.name} to {spec.name}.{var.name}: {get_last_error_message()}"
                )

    observer = CosimObserver.create_time_series(buffer_size=_BUFFER)
    execution.add_observer(observer)
    observed = []
    for _, value_index in plan.columns:
        plan_index, var = owners[value_index]
        observer.start_time_series(index_of[plan_index], var.vr, CosimVariableType.REAL)
        observed.append((index_of[plan_index], var.vr))
    samples = _Samples(observer)

    keeper = None
    if recorder is None:  # no recorder: keep every row in memory
        recorder = keeper = RowKeeper(plan.column_names)
    sink: Recorder = recorder
    buffer = np.full((CHUNK + 1, 1 + len(observed)), np.nan)  # rows rows .. rows + CHUNK
    rows = 0
    last = buffer[:0]
    status, message = "ok", ""
    failure: Failure | None = None

    def fetch(upto: int) -> int:
        """Send the samples of rows ``rows`` .. upto - 1 to the recorder; the new row count."""
        nonlocal last
        available = upto
        buffer[: upto - rows, 0] = e.start + np.arange(rows, upto) * e.step
        for column, (slave_index, vr) in enumerate(observed, start=1):
            got = samples.read(slave_index, vr, rows, upto - rows)
            buffer[: got.size, column] = got
            available = min(available, rows + got.size)
        if available > rows:
            sink.write(buffer[: available - rows])
            last = buffer[available - rows - 1 : available - rows].copy()
        return available

    with run_signals() as signals, _stdout_to_stderr():
        k = 0
        try:
            while k < n_steps:
                if signals.stop:
                    status, message = "interrupted", interrupted_message(plan, e.time(k))
                    break
                stop = min(k + CHUNK, n_steps)
                ok = execution.step(stop - k)
                if not ok:
                    done = execution.status().current_time // step_ns
                    rows = fetch(min(done, n_steps) + 1)  # rows 0..done: doStep(t_done) failed
                    if signals.abort:  # the second Ctrl-C reached an FMU's code: the failure is ours
                        status, message = "interrupted", interrupted_message(plan, e.time(done))
                        break
                    when = f"at t = {e.time(done):.6g} s" if rows else "during initialisation"
                    status = "failed"
                    reason = " ".join(get_last_error_message().split())  # one line (libcosim ends it with \n)
                    message = f"run {plan.name}: libcosim step failed {when}: {reason}"
                    # libcosim's API says only that the step failed, not which FMU or with which status
                    failure = Failure(e.time(done) if rows else None, None, "cosim_execution_step", None)
                    break
                rows = fetch(stop + 1)
                k = stop
                if progress is not None:
                    progress(k, n_steps)
        except KeyboardInterrupt:  # the second Ctrl-C, in this engine's own code
            status, message = "interrupted", interrupted_message(plan, e.time(max(rows - 1, 0)))
    del execution, observer, slaves  # terminate and free the FMUs now, not at some later collection
    data = keeper.rows() if keeper is not None else buffer[:0]
    return run_outcome(plan, status, message, data, started, failure=failure, last=last)


def _add_slaves(plan: RunPlan, execution: CosimExecution, slaves: list[object]) -> dict[int, int]:
    """Load every instance's FMU into ``execution`` (in the plan's order); {plan index: slave index}."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimSlave import CosimLocalSlave

    from ...errors import FMUFileError

    index_of: dict[int, int] = {}
    for plan_index in plan.order:
        spec = plan.instances[plan_index]
        slave = CosimLocalSlave(fmu_path=str(spec.fmu), instance_name=spec.name)
        if not slave.ptr():
            raise FMUFileError(f"{spec.fmu}: libcosim cannot load the FMU: {get_last_error_message()}")
        slaves.append(slave)
        _balance_pythonfmu(spec.fmu)
        slave_index = execution.add_local_slave(slave)
        if slave_index < 0:
            message = get_last_error_message()
            raise FMUFileError(f"{spec.fmu}: libcosim cannot add instance {spec.name}: {message}")
        index_of[plan_index] = slave_index
    return index_of


def _setters(execution: CosimExecution, slave_index: int) -> dict[str, Setter]:
    """libcosim's initial-value setters of one slave (each returns False if libcosim rejects the value)."""
    return {
        "Real": lambda vr, value: execution.real_initial_value(slave_index, vr, value),
        "Integer": lambda vr, value: execution.integer_initial_value(slave_index, vr, value),
        "Boolean": lambda vr, value: execution.boolean_initial_value(slave_index, vr, value),
        "String": lambda vr, value: execution.string_initial_value(slave_index, vr, value),
    }

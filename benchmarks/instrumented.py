"""The instrumented co-simulation loop: the master's Gauss-Seidel step with a timer around every FMI call.

It uses the master's own per-instance buffers (``ppc_cosim.cosim.master._Slot``: resolved value
references, ctypes arrays, views of the shared value vector) and makes the FMI calls of the
master's ``_steps`` (Gauss-Seidel: one group per instance) in the same order, with a clock read between them.
"""

from __future__ import annotations

import time

import numpy as np

from ppc_cosim.cosim.fmu_loader import open_fmu
from ppc_cosim.cosim.master import _Slot
from ppc_cosim.cosim.scenario import RunPlan
from ppc_cosim.cosim.start_values import fmpy_setters, set_start_values

PARTS = ("set", "doStep", "get")
"""The timed parts of one instance's step: fmi2SetReal of its inputs, fmi2DoStep, fmi2GetReal."""


def _open_slots(plan: RunPlan, values: np.ndarray) -> list[_Slot]:
    """Every instance of the plan loaded (its log echo off), reading into its part of ``values``."""
    slots, offset = [], 0
    try:
        for index, spec in enumerate(plan.instances):
            slots.append(_Slot(open_fmu(spec.fmu, spec.name, echo_level=9), index, plan, values, offset))
            offset += len(spec.reads)
    except BaseException:
        for slot in slots:
            slot.loaded.close()
        raise
    return slots


def _initialise(slots: list[_Slot], plan: RunPlan, values: np.ndarray) -> None:
    """Set up, enter initialisation, set the start values, one transfer, exit, read the outputs."""
    e = plan.experiment
    for slot, spec in zip(slots, plan.instances, strict=True):
        fmu = slot.loaded.fmu
        fmu.setupExperiment(startTime=e.start, stopTime=e.stop)
        fmu.enterInitializationMode()
        set_start_values(spec.start_values, fmpy_setters(fmu))
    for slot in slots:
        slot.read()
    for slot in slots:
        slot.set_inputs(values)
    for slot in slots:
        slot.loaded.fmu.exitInitializationMode()
    for slot in slots:
        slot.read()


def _timed_steps(ordered: list[_Slot], plan: RunPlan, values: np.ndarray) -> dict[str, np.ndarray]:
    """Every step of the run, timed per instance and part ('<name> <part>') and whole ('loop'), ns."""
    e = plan.experiment
    steps = e.steps
    rec_idx = np.asarray([index for _, index in plan.columns], dtype=np.intp)
    record = np.full((steps + 1, len(rec_idx)), np.nan)
    timings = {f"{s.name} {part}": np.zeros(steps) for s in ordered for part in PARTS}
    timings["loop"] = loop = np.zeros(steps)
    columns = [tuple(timings[f"{s.name} {part}"] for part in PARTS) for s in ordered]
    clock = time.perf_counter_ns
    take = values.take
    for k in range(steps):
        t = e.start + k * e.step
        begin = clock()
        for s, (t_set, t_step, t_get) in zip(ordered, columns, strict=True):
            a = clock()
            if s.n_in:
                if s.gather:
                    take(s.src, out=s.in_view)
                s.set_fn(*s.set_args)
            b = clock()
            s.step_time.value = t
            if s.step_fn(*s.step_args) > 1:
                raise RuntimeError(f"{s.name}: fmi2DoStep failed at t = {t}")
            c = clock()
            if s.n_read:
                s.get_fn(*s.get_args)
            d = clock()
            t_set[k], t_step[k], t_get[k] = b - a, c - b, d - c
        take(rec_idx, out=record[k + 1])
        loop[k] = clock() - begin
    return timings


def instrumented_run(plan: RunPlan) -> dict[str, np.ndarray]:
    """The master's Gauss-Seidel loop with a timer around every FMI call: ns per step and part."""
    values = np.zeros(sum(len(i.reads) for i in plan.instances))
    slots = _open_slots(plan, values)
    try:
        _initialise(slots, plan, values)
        return _timed_steps([slots[i] for i in plan.order], plan, values)
    finally:
        for slot in slots:
            slot.loaded.close()


def timer_cost() -> float:
    """ns of one perf_counter_ns() call (the instrumented loop makes 4 per FMU and step, +2)."""
    clock = time.perf_counter_ns
    n = 100_000
    start = clock()
    for _ in range(n):
        clock()
    return (clock() - start) / n

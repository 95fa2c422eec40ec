"""FMU life cycle: wrong call orders, many instances, reset, independence (issue 7)."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from ppc_cosim.cosim.fmu_loader import open_fmu

VECTOR = lambda name, n=3: [f"{name}[{i}]" for i in range(1, n + 1)]  # noqa: E731


def vrs(loaded, names):
    """Value references of the given scalar names."""
    table = loaded.info.by_name()
    return [table[name].vr for name in names]


def initialise(loaded, start: dict | None = None) -> None:
    """setupExperiment, start values, enter/exit initialisation."""
    loaded.fmu.setupExperiment(startTime=0.0)
    loaded.fmu.enterInitializationMode()
    for name, value in (start or {}).items():
        if isinstance(value, str):
            loaded.fmu.setString(vrs(loaded, [name]), [value])
        else:
            loaded.fmu.setReal(vrs(loaded, [name]), [float(value)])
    loaded.fmu.exitInitializationMode()


def messages(loaded) -> str:
    """Every message the instance logged, one per line."""
    return "\n".join(record.message for record in loaded.log)


def test_do_step_before_initialisation_is_refused(built_fmus):
    """doStep before initialisation returns fmi2Discard with a message, and the instance can be freed."""
    plant = open_fmu(built_fmus["Manipulator"], "plant", echo_level=9)
    with pytest.raises(FMICallException) as info:
        plant.fmu.doStep(0.0, 1e-3)
    assert info.value.status == 2
    assert "doStep called before initialisation completed" in messages(plant)
    plant.close()


def test_exit_without_enter_and_step_after_terminate_are_refused(built_fmus):
    """exitInitializationMode without enter, and doStep after terminate, are logged errors, not crashes."""
    plant = open_fmu(built_fmus["Manipulator"], "plant", echo_level=9)
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.exitInitializationMode()
    assert "exitInitializationMode called in the instantiated state" in messages(plant)
    with pytest.raises(FMICallException):
        plant.fmu.doStep(0.0, 1e-3)
    plant.close()

    plant = open_fmu(built_fmus["Manipulator"], "plant2", echo_level=9)
    initialise(plant)
    plant.fmu.doStep(0.0, 1e-3)
    final = plant.fmu.getReal(vrs(plant, VECTOR("q")))
    plant.fmu.terminate()
    with pytest.raises(FMICallException):
        plant.fmu.doStep(1e-3, 1e-3)
    assert "doStep called after terminate" in messages(plant)
    # FMI 2.0 allows fmi2GetReal in the terminated state: it returns the final values.
    assert plant.fmu.getReal(vrs(plant, VECTOR("q"))) == final
    plant.fmu.freeInstance()
    plant._instantiated = False
    plant.close()


def run_closed_loop(plant, controller, reference, steps: int) -> np.ndarray:
    """The paper's loop for ``steps`` steps of 1 ms; rows of q and tau."""
    q_vr, dq_vr = vrs(plant, VECTOR("q")), vrs(plant, VECTOR("dq"))
    ref_vr = vrs(reference, VECTOR("q_ref") + VECTOR("dq_ref") + VECTOR("ddq_ref"))
    c_in = vrs(
        controller, VECTOR("q") + VECTOR("dq") + VECTOR("q_ref") + VECTOR("dq_ref") + VECTOR("ddq_ref")
    )
    tau_c, tau_p = vrs(controller, VECTOR("tau")), vrs(plant, VECTOR("tau"))
    rows = []
    for k in range(steps):
        t = k * 1e-3
        y = plant.fmu.getReal(q_vr) + plant.fmu.getReal(dq_vr) + reference.fmu.getReal(ref_vr)
        controller.fmu.setReal(c_in, y)
        controller.fmu.doStep(t, 1e-3)
        tau = controller.fmu.getReal(tau_c)
        plant.fmu.setReal(tau_p, tau)
        plant.fmu.doStep(t, 1e-3)
        reference.fmu.doStep(t, 1e-3)
        rows.append(y[:3] + tau)
    return np.array(rows)


def test_reset_and_rerun_gives_bit_identical_results(built_fmus):
    """fmi2Reset then the same start values and steps reproduce the first run bit for bit."""
    start = {"integrator": "euler"}
    fmus = [
        open_fmu(built_fmus[n], n.lower(), echo_level=9) for n in ("Manipulator", "PPC_STSMC", "Reference")
    ]
    plant, controller, reference = fmus
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        initialise(plant, start)
        initialise(controller)
        initialise(reference)
        first = run_closed_loop(plant, controller, reference, 300)
        for loaded in fmus:
            loaded.fmu.reset()
        initialise(plant, start)
        initialise(controller)
        initialise(reference)
        second = run_closed_loop(plant, controller, reference, 300)
    for loaded in fmus:
        loaded.close()
    assert np.max(np.abs(first[-1, 3:])) > 1.0, "the loop must produce torques"
    np.testing.assert_array_equal(first, second)


def test_two_instances_of_one_fmu_are_independent(built_fmus):
    """Two Manipulator instances stepped interleaved with different torques each match a solo run."""

    def solo(tau, start=None):
        plant = open_fmu(built_fmus["Manipulator"], "solo", echo_level=9)
        initialise(plant, start)
        for k in range(100):
            plant.fmu.setReal(vrs(plant, VECTOR("tau")), tau)
            plant.fmu.doStep(k * 1e-3, 1e-3)
        q = plant.fmu.getReal(vrs(plant, VECTOR("q")))
        plant.close()
        return q

    a = open_fmu(built_fmus["Manipulator"], "a", echo_level=9)
    b = open_fmu(built_fmus["Manipulator"], "b", echo_level=9)
    initialise(a, {"mismatch": 0.1})
    initialise(b)
    tau_a, tau_b = [0.0, 300.0, 40.0], [5.0, 200.0, 30.0]
    for k in range(100):
        a.fmu.setReal(vrs(a, VECTOR("tau")), tau_a)
        b.fmu.setReal(vrs(b, VECTOR("tau")), tau_b)
        a.fmu.doStep(k * 1e-3, 1e-3)
        b.fmu.doStep(k * 1e-3, 1e-3)
    q_b = b.fmu.getReal(vrs(b, VECTOR("q")))
    q_a = a.fmu.getReal(vrs(a, VECTOR("q")))
    a.close()
    b.close()
    assert q_b == solo(tau_b)
    assert q_a == solo(tau_a, {"mismatch": 0.1})


def resident_mib() -> float:
    """Current resident set size of this process, MiB."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def test_200_instantiate_run_free_cycles_keep_memory_bounded(built_fmus):
    """200 cycles of instantiate, 10 steps, free (plant and controller) grow RSS by < 8 MiB after warm-up.

    8 MiB over 180 cycles is 45 KiB a cycle: leaking one extracted FMU (~700 KiB)
    or one Python instance with its robot model per cycle would exceed it.
    """
    samples = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cycle in range(200):
            fmus = [
                open_fmu(built_fmus[n], f"{n}{cycle}", echo_level=9) for n in ("Manipulator", "PPC_STSMC")
            ]
            for loaded in fmus:
                initialise(loaded)
            for k in range(10):
                for loaded in fmus:
                    loaded.fmu.doStep(k * 1e-3, 1e-3)
            for loaded in fmus:
                loaded.close()
            if cycle in (19, 199):
                samples[cycle] = resident_mib()
    assert samples[199] - samples[19] < 8.0, samples


def test_entry_module_globals_keep_the_garbage_collectors_invariant(built_fmus):
    """After repeated instantiations, tracked objects hold no more references to an entry module's globals
    than its reference count: pythonfmu's stolen reference is balanced by an unowned one, not by a list."""
    import gc
    import sys

    for _ in range(5):
        open_fmu(built_fmus["Manipulator"], "refcount").close()
    entries = {name: module for name, module in sys.modules.items() if name.endswith("_slave_entry")}
    assert "manipulator_slave_entry" in entries
    for name, module in entries.items():
        assert module.__dict__["_EXECUTIONS"] >= 1
        globals_ = module.__dict__
        held_by_tracked = 0
        for holder in gc.get_referrers(globals_):
            for target in gc.get_referents(holder):
                held_by_tracked += target is globals_
        # the collector requires count - references from tracked objects >= 0 (getrefcount adds its argument)
        assert held_by_tracked <= sys.getrefcount(globals_) - 1, name

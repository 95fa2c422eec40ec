"""FMU life cycle: wrong call orders, many instances, reset, independence (issue 7)."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from ppc_cosim.cosim.fmu_loader import open_fmu

H = 1e-3


def test_do_step_before_initialisation_is_refused(open_fmu_instance, built_fmus):
    """doStep before initialisation returns fmi2Discard with a message, and the instance can be freed."""
    plant = open_fmu_instance(built_fmus["Manipulator"], "plant", initialise=False)
    with pytest.raises(FMICallException) as info:
        plant.slave.doStep(0.0, H)
    assert info.value.status == 2
    assert "doStep called before initialisation completed" in plant.text


def test_exit_without_enter_is_refused(open_fmu_instance, built_fmus):
    """exitInitializationMode without enterInitializationMode is a logged error, then doStep is refused."""
    plant = open_fmu_instance(built_fmus["Manipulator"], "plant", initialise=False)
    plant.slave.setupExperiment(startTime=0.0)
    plant.slave.exitInitializationMode()
    assert "exitInitializationMode called in the instantiated state" in plant.text
    with pytest.raises(FMICallException):
        plant.slave.doStep(0.0, H)


def test_step_after_terminate_is_refused_and_outputs_stay_readable(open_fmu_instance, built_fmus):
    """doStep after terminate is a logged error; fmi2GetReal still returns the final values (FMI 2.0)."""
    plant = open_fmu_instance(built_fmus["Manipulator"], "plant")
    plant.slave.doStep(0.0, H)
    final = list(plant.get("q"))
    plant.slave.terminate()
    with pytest.raises(FMICallException):
        plant.slave.doStep(H, H)
    assert "doStep called after terminate" in plant.text
    assert list(plant.get("q")) == final
    plant.slave.freeInstance()
    plant.loaded._instantiated = False  # freed here: the loader must not free it again


def test_reset_and_rerun_gives_bit_identical_results(closed_loop, paper_loop_fmus):
    """fmi2Reset then the same start values and steps reproduce the first run bit for bit."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loop = closed_loop(paper_loop_fmus("PPC_STSMC"), sets={"plant": {"integrator": "euler"}})
        first = loop.run(300)
        loop.reset()
        second = loop.run(300)
    assert np.max(np.abs(first[-1, 1:4])) > 1.0, "the loop must produce torques"
    np.testing.assert_array_equal(first, second)


def test_two_instances_of_one_fmu_are_independent(open_fmu_instance, built_fmus):
    """Two Manipulator instances stepped interleaved with different torques each match a solo run."""
    path = built_fmus["Manipulator"]

    def solo(tau, start=None):
        plant = open_fmu_instance(path, "solo", start)
        for k in range(100):
            plant.set("tau", tau)
            plant.slave.doStep(k * H, H)
        return list(plant.get("q"))

    a = open_fmu_instance(path, "a", {"mismatch": 0.1})
    b = open_fmu_instance(path, "b")
    tau_a, tau_b = [0.0, 300.0, 40.0], [5.0, 200.0, 30.0]
    for k in range(100):
        a.set("tau", tau_a)
        b.set("tau", tau_b)
        a.slave.doStep(k * H, H)
        b.slave.doStep(k * H, H)
    assert list(b.get("q")) == solo(tau_b)
    assert list(a.get("q")) == solo(tau_a, {"mismatch": 0.1})


def resident_mib() -> float:
    """Current resident set size of this process, MiB."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def test_200_instantiate_run_free_cycles_keep_memory_bounded(fmu_instance_class, built_fmus):
    """200 cycles of instantiate, 10 steps, free (plant and controller) grow RSS by < 8 MiB after warm-up.

    8 MiB over 180 cycles is 45 KiB a cycle: leaking one extracted FMU (~700 KiB)
    or one Python instance with its robot model per cycle would exceed it.
    """
    samples = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cycle in range(200):
            fmus = [fmu_instance_class(built_fmus[n], f"{n}{cycle}") for n in ("Manipulator", "PPC_STSMC")]
            for k in range(10):
                for instance in fmus:
                    instance.slave.doStep(k * H, H)
            for instance in fmus:
                instance.close()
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

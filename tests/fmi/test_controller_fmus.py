"""The four controller FMUs in closed loop with the Manipulator and Reference FMUs, through fmpy.

A tiny sampled-data master per step t_k = k h: read the plant and reference
outputs (values at t_k), set the controller's inputs, doStep the controller
(tau held over [t_k, t_k + h]), pass tau to the plant, doStep plant and
reference. Plant: the paper's explicit Euler, 1 ms, one substep, 20 s.
"""

from __future__ import annotations

import contextlib
import math
import time
import warnings
from ctypes import byref
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    printLogMessage,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from ppc_cosim.cosim import metrics
from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.fmi.controller_slave import default_joint_vector
from ppc_cosim.models.laws import LAWS, GainConditionWarning, PpcStsmcParameters
from ppc_cosim.models.laws.common import field_default
from ppc_cosim.models.paper import PSI0
from ppc_cosim.models.reference import ReferenceTrajectory
from ppc_cosim.models.robots import ARM_6DOF_URDF

CONTROLLERS = ("PPC_STSMC", "SMC", "TSMC", "FTSMC")
STEP = 1e-3
DURATION = 20.0
N = 3
PAPER = PpcStsmcParameters()
FMI_WARNING, FMI_ERROR = 1, 3


def _route_message(_env, instance_name, status, _category, message) -> None:
    """The one Python logger of this module: append the message to its instance's list."""
    sink = _SINKS.get((instance_name or b"").decode())
    if sink is not None:
        sink.append((int(status), (message or b"").decode()))


# fmpy's addLoggerProxy keeps ONE Python logger for the whole process (a C static): every
# FMU instance created with proxied callbacks logs into the logger registered last. So this
# module registers a single router, module-global (it must outlive every instance), which
# dispatches on the instance name, and gives fmpy's printing logger back when it is done.
_SINKS: dict[str, list[tuple[int, str]]] = {}
_ROUTER = fmi2CallbackLoggerTYPE(_route_message)
_PRINTER = fmi2CallbackLoggerTYPE(printLogMessage)
_KEEP_ALIVE: list[fmi2CallbackFunctions] = []  # callbacks structs, never freed
_ROUTED_CALLBACKS: dict[str, fmi2CallbackFunctions] = {}  # "router": set by routed_fmi_logging


def _proxied_callbacks(logger) -> fmi2CallbackFunctions:
    """Callbacks whose logger is fmpy's formatting proxy, which then calls ``logger``."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = logger
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    _KEEP_ALIVE.append(callbacks)
    return callbacks


@pytest.fixture(scope="module", autouse=True)
def routed_fmi_logging():
    """Route FMU log messages to this module's instances; restore fmpy's printing logger after."""
    _ROUTED_CALLBACKS["router"] = _proxied_callbacks(_ROUTER)
    yield
    _proxied_callbacks(_PRINTER)


@dataclass
class Instance:
    """One FMU instance whose log messages are collected as (status, text)."""

    slave: FMU2Slave
    vr: dict[str, int]
    messages: list[tuple[int, str]] = field(default_factory=list)

    @classmethod
    def open(cls, unzipped: Path, name: str, start: dict | None = None) -> Instance:
        md = read_model_description(str(unzipped / "modelDescription.xml"))
        slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=str(unzipped),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        instance = cls(slave, {v.name: v.valueReference for v in md.modelVariables})
        _SINKS[name] = instance.messages
        # re-register the router: the suite points the proxy at the loader's logger after each test
        callbacks = _ROUTED_CALLBACKS["router"] = _proxied_callbacks(_ROUTER)
        slave.instantiate(callbacks=callbacks, loggingOn=True)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        for key, value in (start or {}).items():
            if isinstance(value, str):
                slave.setString([instance.vr[key]], [value])
            elif isinstance(value, int):
                slave.setInteger([instance.vr[key]], [value])
            else:
                slave.setReal([instance.vr[key]], [float(value)])
        return instance

    def refs(self, *names: str) -> list[int]:
        """Value references of name[1..N] for each name, concatenated."""
        return [self.vr[f"{name}[{i}]"] for name in names for i in range(1, N + 1)]

    def get(self, *names: str) -> np.ndarray:
        return np.array(self.slave.getReal(self.refs(*names)))

    def set(self, names: tuple[str, ...], values) -> None:
        self.slave.setReal(self.refs(*names), [float(v) for v in values])

    def close(self) -> None:
        # an instance in the error state cannot terminate; freeing it is what matters
        with contextlib.suppress(FMICallException):
            self.slave.terminate()
        self.slave.freeInstance()

    def texts(self, status: int) -> list[str]:
        return [text for level, text in self.messages if level == status]


CONTROLLER_INPUTS = ("q", "dq", "q_ref", "dq_ref", "ddq_ref")


@dataclass
class Loop:
    """One closed loop: row k at t_k (plant and reference outputs; controller outputs of doStep(t_k))."""

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    ee: np.ndarray
    ee_ref: np.ndarray
    tau: np.ndarray
    e: np.ndarray
    S: np.ndarray
    extras: dict[str, np.ndarray]
    before_first_step: dict[str, np.ndarray]
    warnings: list[str]
    errors: list[str]
    seconds: float
    python_warnings: list[str] = field(default_factory=list)


@pytest.fixture(scope="module")
def unzipped(built_fmus, tmp_path_factory) -> dict[str, Path]:
    """Every FMU extracted once for this module."""
    root = tmp_path_factory.mktemp("unzipped")
    return {name: Path(extract(str(path), unzipdir=str(root / name))) for name, path in built_fmus.items()}


def run_closed_loop(unzipped: dict[str, Path], controller: str) -> Loop:
    """Plant + reference + controller over the paper's task (Euler 1 ms, 20 s)."""
    started = time.perf_counter()
    plant = Instance.open(unzipped["Manipulator"], "plant", {"integrator": "euler", "substeps": 1})
    reference = Instance.open(unzipped["Reference"], "reference")
    control = Instance.open(unzipped[controller], "controller")
    extra_names = ("psi", "phi") if controller == "PPC_STSMC" else ()
    instances = (plant, reference, control)
    try:
        for instance in instances:
            instance.slave.exitInitializationMode()
        before = {name: control.get(name) for name in ("tau", "e", "S", *extra_names)}
        plant_out, reference_out = plant.refs("q", "dq", "ee"), reference.refs("q_ref", "dq_ref", "ddq_ref")
        ee_ref_out, control_in = reference.refs("ee_ref"), control.refs(*CONTROLLER_INPUTS)
        control_out, tau_in = control.refs("tau", "e", "S", *extra_names), plant.refs("tau")
        steps = round(DURATION / STEP)
        rows = np.zeros((steps + 1, 7 * N + N * (3 + len(extra_names))))
        for k in range(steps + 1):
            t = k * STEP
            measured = plant.slave.getReal(plant_out)
            desired = reference.slave.getReal(reference_out)
            rows[k, : 3 * N] = measured
            rows[k, 3 * N : 6 * N] = desired
            rows[k, 6 * N : 7 * N] = reference.slave.getReal(ee_ref_out)
            if k == steps:
                break
            control.slave.setReal(control_in, measured[: 2 * N] + desired)
            control.slave.doStep(t, STEP)
            outputs = control.slave.getReal(control_out)
            rows[k, 7 * N :] = outputs
            plant.slave.setReal(tau_in, outputs[:N])
            plant.slave.doStep(t, STEP)
            reference.slave.doStep(t, STEP)
    finally:
        for instance in instances:
            instance.close()
    t = np.arange(steps + 1) * STEP
    column = 7 * N

    def take(width: int = N) -> np.ndarray:
        nonlocal column
        block = rows[:, column : column + width]
        column += width
        return block

    tau, e, S = take(), take(), take()
    extras = {name: take() for name in extra_names}
    return Loop(
        t=t,
        q=rows[:, :N],
        q_ref=rows[:, 3 * N : 4 * N],
        ee=rows[:, 2 * N : 3 * N],
        ee_ref=rows[:, 6 * N : 7 * N],
        tau=tau,
        e=e,
        S=S,
        extras=extras,
        before_first_step=before,
        warnings=control.texts(FMI_WARNING),
        errors=control.texts(FMI_ERROR),
        seconds=time.perf_counter() - started,
    )


@pytest.fixture(scope="module")
def loops(unzipped) -> dict[str, Loop]:
    """The four closed loops, run once for the module; prints the measured figures."""
    results = {}
    for name in CONTROLLERS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", GainConditionWarning)
            results[name] = run_closed_loop(unzipped, name)
        results[name].python_warnings = [str(w.message) for w in caught if w.category is GainConditionWarning]
    print("\ncontroller  tau(0) N m                 RMS 6-20 s (x, y, z) m             TV N m/s   run s")
    for name, loop in results.items():
        rms = metrics.rms_error(loop.t, loop.ee, loop.ee_ref)
        chattering = metrics.total_variation_rate(loop.t[:-1], loop.tau[:-1])
        print(
            f"{name:10s}  {np.array2string(loop.tau[0], precision=1):25s}  "
            f"{np.array2string(rms, precision=3):35s}  {chattering:9.4g}  {loop.seconds:5.1f}"
        )
    return results


def rms(loop: Loop) -> np.ndarray:
    """Paper eq. 34 over 6-20 s, per axis, m."""
    return metrics.rms_error(loop.t, loop.ee, loop.ee_ref)


def chattering(loop: Loop) -> float:
    """Total variation per second of the held torque over 6-20 s (tau of the last row is never held)."""
    return metrics.total_variation_rate(loop.t[:-1], loop.tau[:-1])


def paper_envelope(t: np.ndarray) -> np.ndarray:
    """psi(t) of eq. 12 with the paper's parameters, rad."""
    return metrics.performance_bound(t, PSI0, (PAPER.psi_inf,) * N, PAPER.mu)


def test_all_four_loops_run_the_whole_task(loops):
    """Every controller completes the 20 s task without an FMI error."""
    for name, loop in loops.items():
        assert loop.errors == [], (name, loop.errors)
        assert np.all(np.isfinite(loop.tau[:-1])), name


def test_ppc_keeps_every_joint_error_inside_the_envelope(loops):
    """-dl psi(t) < q(t) - q_ref(t) < du psi(t) at every communication point of the proposed run."""
    loop = loops["PPC_STSMC"]
    count, worst = metrics.envelope_violations(
        loop.q - loop.q_ref, paper_envelope(loop.t), PAPER.dl, PAPER.du
    )
    assert count == 0
    assert worst > 0.0


def test_ppc_diagnostics_are_those_of_the_sample_instant(loops):
    """After doStep(t_k, h) the outputs e and psi are e(t_k) = q - q_ref and psi(t_k) of eq. 12."""
    loop = loops["PPC_STSMC"]
    np.testing.assert_allclose(loop.e[:-1], (loop.q - loop.q_ref)[:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(loop.extras["psi"][:-1], paper_envelope(loop.t)[:-1], rtol=1e-12)
    assert np.all(np.diff(loop.extras["phi"][:-1], axis=0) >= 0.0)


def test_ppc_end_effector_rms_is_below_one_micrometre(loops):
    """The proposed controller's end-effector RMS error over 6-20 s (eq. 34) is below 1e-6 m on every axis."""
    assert np.all(rms(loops["PPC_STSMC"]) < 1e-6)


def test_tracking_errors_are_ordered_as_in_the_paper(loops):
    """Per axis: the proposed controller is over 10x below TSMC and FTSMC, and those are below SMC."""
    proposed, smc = rms(loops["PPC_STSMC"]), rms(loops["SMC"])
    for name in ("TSMC", "FTSMC"):
        terminal = rms(loops[name])
        assert np.all(10.0 * proposed < terminal), name
        assert np.all(terminal < smc), name


def test_proposed_torque_chatters_two_orders_of_magnitude_less_than_smc(loops):
    """The proposed torque's total variation rate over 6-20 s is at most 1/100 of SMC's."""
    proposed = chattering(loops["PPC_STSMC"])
    assert 100.0 * proposed <= chattering(loops["SMC"])
    assert all(proposed < chattering(loops[name]) for name in ("TSMC", "FTSMC"))


def test_baselines_start_from_comparable_torques(loops):
    """Every baseline's first torque is within 60 N m of the proposed one's on each joint (gain choice)."""
    proposed = loops["PPC_STSMC"].tau[0]
    for name in ("SMC", "TSMC", "FTSMC"):
        assert np.all(np.abs(loops[name].tau[0] - proposed) < 60.0), (name, loops[name].tau[0], proposed)


def test_lemma_2_violation_is_logged_as_an_fmi_warning(loops):
    """The proposed controller logs one fmi2Warning naming 4000 and 4176 (eq. 8), and no Python copy."""
    texts = loops["PPC_STSMC"].warnings
    assert len(texts) == 1 and "4000" in texts[0] and "4176" in texts[0]
    assert loops["PPC_STSMC"].python_warnings == []
    for name in ("SMC", "TSMC", "FTSMC"):
        assert loops[name].warnings == [] and loops[name].python_warnings == []


def test_outputs_before_the_first_do_step(loops):
    """After initialisation and before any doStep: tau = e = S = 0, psi = psi0 and phi = phi0."""
    for name, loop in loops.items():
        for output in ("tau", "e", "S"):
            np.testing.assert_array_equal(loop.before_first_step[output], np.zeros(N), err_msg=name)
    before = loops["PPC_STSMC"].before_first_step
    np.testing.assert_array_equal(before["psi"], PSI0)
    np.testing.assert_array_equal(before["phi"], np.full(N, PAPER.phi0))


# --- the controller alone, with its inputs set directly ----------------------------------
def paper_inputs(robot, t: float, error: np.ndarray) -> list[float]:
    """Controller inputs q, dq, q_ref, dq_ref, ddq_ref at t with q = q_ref + error and dq = dq_ref."""
    sample = ReferenceTrajectory(robot).sample(t)
    return [*(sample.q + error), *sample.dq, *sample.q, *sample.dq, *sample.ddq]


@pytest.fixture
def open_controller(unzipped):
    """open_controller(name, start) -> an initialised controller instance (closed after the test)."""
    opened: list[Instance] = []

    def make(name: str, start: dict | None = None) -> Instance:
        instance = Instance.open(unzipped[name], "controller", start)
        opened.append(instance)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GainConditionWarning)  # tested on the closed loop
            instance.slave.exitInitializationMode()
        return instance

    yield make
    for instance in opened:
        instance.close()


def test_initial_error_outside_the_envelope_fails_the_first_step(open_controller, robot):
    """psi0[2] = 0.1 < e(0) = 0.12 rad: the first doStep fails, with an fmi2Error log line naming psi0[2]."""
    control = open_controller("PPC_STSMC", {"psi0[2]": 0.1})
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, 0.0, 0.8 * np.asarray(PSI0)))
    with pytest.raises(FMICallException):
        control.slave.doStep(0.0, STEP)
    (message,) = control.texts(FMI_ERROR)
    assert "psi0[2]" in message and "cannot hold from the start" in message


def test_non_finite_input_fails_with_the_variable_name(open_controller, robot):
    """q[2] = NaN makes doStep fail, logging 'input q[2] is not finite' with fmi2Error status."""
    control = open_controller("SMC")
    values = paper_inputs(robot, 0.0, np.zeros(N))
    values[1] = math.nan
    control.set(CONTROLLER_INPUTS, values)
    with pytest.raises(FMICallException):
        control.slave.doStep(0.0, STEP)
    (message,) = control.texts(FMI_ERROR)
    assert "input q[2] is not finite at t = 0 s" in message


def test_envelope_violation_during_a_run_is_an_fmi_error(open_controller, robot):
    """An error of 1.5 psi on joint 3 at t = 1 ms fails doStep, logging joint 3, the time and the bound."""
    control = open_controller("PPC_STSMC")
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, 0.0, 0.8 * np.asarray(PSI0)))
    control.slave.doStep(0.0, STEP)
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, STEP, np.array([0.0, 0.0, 1.5 * PSI0[2]])))
    with pytest.raises(FMICallException):
        control.slave.doStep(STEP, STEP)
    (message,) = control.texts(FMI_ERROR)
    assert "joint 3" in message and "t = 0.001 s" in message and "upper bound 1" in message
    assert np.all(np.isfinite(control.get("tau")))


def test_bad_parameter_is_logged_at_initialisation_and_refuses_to_step(open_controller, robot):
    """mu = -1 logs 'mu = -1.0 is invalid' (fmi2Error) at exitInitializationMode; doStep is then refused."""
    control = open_controller("PPC_STSMC", {"mu": -1.0})
    assert control.texts(FMI_ERROR) == ["controller: mu = -1.0 is invalid: expected a number > 0"]
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, 0.0, 0.8 * np.asarray(PSI0)))
    with pytest.raises(FMICallException):
        control.slave.doStep(0.0, STEP)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_controller_fmus_pass_fmpy_validation(built_fmus, name):
    """fmpy's validate_fmu finds no problem in the controller FMUs."""
    assert validate_fmu(str(built_fmus[name])) == []


@pytest.mark.parametrize("name", CONTROLLERS)
def test_fmu_state_restores_the_internal_state(open_controller, robot, name):
    """getFMUstate/setFMUstate restores integrals, phi and outputs: a repeated step gives the same tau."""
    control = open_controller(name)
    error = 0.8 * np.asarray(PSI0)
    for k in range(20):
        control.set(CONTROLLER_INPUTS, paper_inputs(robot, k * STEP, error * (1.0 - 0.01 * k)))
        control.slave.doStep(k * STEP, STEP)
    saved = control.slave.getFMUstate()
    tau_saved = control.get("tau")
    later = paper_inputs(robot, 20 * STEP, error * 0.7)
    control.set(CONTROLLER_INPUTS, later)
    control.slave.doStep(20 * STEP, STEP)
    expected = control.get("tau")
    control.slave.setFMUstate(saved)
    np.testing.assert_array_equal(control.get("tau"), tau_saved)
    control.set(CONTROLLER_INPUTS, later)
    control.slave.doStep(20 * STEP, STEP)
    np.testing.assert_array_equal(control.get("tau"), expected)
    control.slave.freeFMUstate(saved)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_gain_is_a_parameter_with_its_default(built_fmus, name):
    """Each field of the law's parameters is an FMI parameter whose start value is the documented default."""
    md = read_model_description(str(built_fmus[name]))
    starts = {v.name: (v.causality, v.start) for v in md.modelVariables}
    for item in fields(LAWS[name].parameters_class):
        default = field_default(item)
        if item.metadata["per_joint"]:
            expected = {f"{item.name}[{i}]": v for i, v in enumerate(default_joint_vector(default, N), 1)}
        else:
            expected = {item.name: float(default)}
        for variable, value in expected.items():
            causality, start = starts[variable]
            assert causality == "parameter" and float(start) == value, variable
    for variable in ("tau", "e", "S", *CONTROLLER_INPUTS):
        assert f"{variable}[{N}]" in starts


def test_controller_fmu_follows_the_robot_description(tmp_path):
    """Built for a 6-joint arm, PPC_STSMC has 6 of each vector; the 3-joint psi0 default becomes max(psi0)."""
    (path,) = build_fmus(tmp_path, robot_urdf=ARM_6DOF_URDF, names=["PPC_STSMC"])
    starts = {v.name: v.start for v in read_model_description(str(path)).modelVariables}
    assert all(f"{name}[6]" in starts for name in (*CONTROLLER_INPUTS, "tau", "e", "S", "psi", "phi"))
    assert "tau[7]" not in starts
    assert [float(starts[f"psi0[{i}]"]) for i in range(1, 7)] == [max(PSI0)] * 6

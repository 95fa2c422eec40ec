"""The four controller FMUs in closed loop with the Manipulator and Reference FMUs (the suite's FmuLoop),
and alone with their inputs set directly.

Rows of a loop are read at each communication point t_k = k h: the plant's and the reference's
outputs at t_k and the controller's outputs of doStep(t_(k-1), h) (row 0: before any doStep).
Plant: the paper's explicit Euler, 1 ms, one substep, 20 s.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.models.laws import GainConditionWarning
from ppc_cosim.models.reference import ReferenceTrajectory
from ppc_cosim.models.robots import ARM_6DOF_URDF

CONTROLLERS = ("PPC_STSMC", "SMC", "TSMC", "FTSMC")
STEP = 1e-3
DURATION = 20.0
N = 3
FMI_WARNING, FMI_ERROR = 1, 3
PSI0, PSI_INF, MU, PHI0 = np.array([0.34, 0.15, 0.30]), 0.001, 1.5, 1.0
"""The envelope of paper eq. 12 and phi(0) with the defaults of Table 3 (docs/paper-model.md section 4)."""
CONTROLLER_INPUTS = ("q", "dq", "q_ref", "dq_ref", "ddq_ref")
SIGNALS = ("plant.q", "plant.ee", "reference.q_ref", "reference.ee_ref", "controller.tau", "controller.e")
SIGNALS += ("controller.S",)


@dataclass
class Loop:
    """One closed loop's rows by variable name ("t", "q", "q_ref", "tau", ...) and the controller's log."""

    rows: dict[str, np.ndarray]
    warnings: list[str]
    errors: list[str]
    seconds: float
    python_warnings: list[str] = field(default_factory=list)

    def __getattr__(self, name: str) -> np.ndarray:
        """loop.t, loop.q, loop.tau, loop.psi, ...: the rows of that variable."""
        try:
            return self.__dict__["rows"][name]
        except KeyError:
            raise AttributeError(name) from None


def run_closed_loop(loop_class, fmus: dict, controller: str) -> Loop:
    """Plant + reference + controller over the paper's task (Euler 1 ms, 20 s)."""
    started = time.perf_counter()
    signals = SIGNALS + (("controller.psi", "controller.phi") if controller == "PPC_STSMC" else ())
    loop = loop_class(fmus, h=STEP, sets={"plant": {"integrator": "euler", "substeps": 1}})
    try:
        record = loop.record(round(DURATION / STEP), signals)
    finally:
        loop.close()
    rows = {key.split(".")[-1]: value for key, value in record.items()}
    rows["t"] = rows.pop("time")
    log = loop.controller
    return Loop(rows, log.messages(FMI_WARNING), log.messages(FMI_ERROR), time.perf_counter() - started)


@pytest.fixture(scope="module")
def loops(fmu_loop_class, paper_loop_fmus) -> dict[str, Loop]:
    """The four closed loops, run once for the module; prints the measured figures."""
    results = {}
    for name in CONTROLLERS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", GainConditionWarning)
            results[name] = run_closed_loop(fmu_loop_class, paper_loop_fmus(name), name)
        results[name].python_warnings = [str(w.message) for w in caught if w.category is GainConditionWarning]
    print("\ncontroller  tau(0) N m                 RMS 6-20 s (x, y, z) m             TV N m/s   run s")
    for name, loop in results.items():
        print(
            f"{name:10s}  {np.array2string(loop.tau[1], precision=1):25s}  "
            f"{np.array2string(rms(loop), precision=3):35s}  {chattering(loop):9.4g}  {loop.seconds:5.1f}"
        )
    return results


def window(t: np.ndarray, start: float = 6.0, stop: float = 20.0) -> np.ndarray:
    """The samples with start <= t <= stop (t = k h to rounding)."""
    return (t >= start - 1e-9) & (t <= stop + 1e-9)


def rms(loop: Loop) -> np.ndarray:
    """Paper eq. 34 over 6-20 s, per axis, m: sqrt(mean((ee_ref - ee)^2))."""
    inside = window(loop.t)
    return np.sqrt(np.mean((loop.ee_ref[inside] - loop.ee[inside]) ** 2, axis=0))


def chattering(loop: Loop) -> float:
    """Total variation per second of the torque held over [t_k, t_k + h] (row k + 1), t_k in 6-20 s."""
    held, t = loop.tau[1:], loop.t[:-1]
    inside = window(t)
    return float(np.sum(np.abs(np.diff(held[inside], axis=0))) / (t[inside][-1] - t[inside][0]))


def paper_envelope(t: np.ndarray) -> np.ndarray:
    """psi(t) of eq. 12 with the paper's parameters, rad, shape (len(t), 3)."""
    return (PSI0 - PSI_INF) * np.exp(-MU * t[:, None]) + PSI_INF


def test_all_four_loops_run_the_whole_task(loops):
    """Every controller completes the 20 s task without an FMI error."""
    for name, loop in loops.items():
        assert loop.errors == [], (name, loop.errors)
        assert loop.t[-1] == pytest.approx(DURATION) and np.all(np.isfinite(loop.tau)), name


def test_ppc_keeps_every_joint_error_inside_the_envelope(loops):
    """-psi(t) < q(t) - q_ref(t) < psi(t) at every communication point of the proposed run (dl = du = 1)."""
    loop = loops["PPC_STSMC"]
    assert np.all(np.abs(loop.q - loop.q_ref) < paper_envelope(loop.t))


def test_ppc_diagnostics_are_those_of_the_sample_instant(loops):
    """After doStep(t_k, h) the outputs e and psi are e(t_k) = q - q_ref and psi(t_k) of eq. 12."""
    loop = loops["PPC_STSMC"]
    np.testing.assert_allclose(loop.e[1:], (loop.q - loop.q_ref)[:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(loop.psi[1:], paper_envelope(loop.t)[:-1], rtol=1e-12)
    assert np.all(np.diff(loop.phi, axis=0) >= 0.0) and np.all(loop.phi[-1] > PHI0)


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
    proposed = loops["PPC_STSMC"].tau[1]
    for name in ("SMC", "TSMC", "FTSMC"):
        assert np.all(np.abs(loops[name].tau[1] - proposed) < 60.0), (name, loops[name].tau[1], proposed)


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
            np.testing.assert_array_equal(getattr(loop, output)[0], np.zeros(N), err_msg=name)
    first = loops["PPC_STSMC"]
    np.testing.assert_array_equal(first.psi[0], PSI0)
    np.testing.assert_array_equal(first.phi[0], np.full(N, PHI0))


# --- the controller alone, with its inputs set directly ----------------------------------
def paper_inputs(robot, t: float, error: np.ndarray) -> list[float]:
    """Controller inputs q, dq, q_ref, dq_ref, ddq_ref at t with q = q_ref + error and dq = dq_ref."""
    sample = ReferenceTrajectory(robot).sample(t)
    return [*(sample.q + error), *sample.dq, *sample.q, *sample.dq, *sample.ddq]


@pytest.fixture
def open_controller(open_fmu_instance, built_fmus):
    """open_controller(name, start) -> an initialised controller instance (closed after the test)."""

    def make(name: str, start: dict | None = None):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GainConditionWarning)  # tested on the closed loop
            return open_fmu_instance(built_fmus[name], "controller", start)

    return make


def test_initial_error_outside_the_envelope_fails_the_first_step(open_controller, robot):
    """psi0[2] = 0.1 < e(0) = 0.12 rad: the first doStep fails, with an fmi2Error log line naming psi0[2]."""
    control = open_controller("PPC_STSMC", {"psi0[2]": 0.1})
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, 0.0, 0.8 * PSI0))
    with pytest.raises(FMICallException):
        control.slave.doStep(0.0, STEP)
    (message,) = control.messages(FMI_ERROR)
    assert "psi0[2]" in message and "cannot hold from the start" in message


def test_non_finite_input_fails_with_the_variable_name(open_controller, robot):
    """q[2] = NaN makes doStep fail, logging 'input q[2] is not finite' with fmi2Error status."""
    control = open_controller("SMC")
    values = paper_inputs(robot, 0.0, np.zeros(N))
    values[1] = math.nan
    control.set(CONTROLLER_INPUTS, values)
    with pytest.raises(FMICallException):
        control.slave.doStep(0.0, STEP)
    (message,) = control.messages(FMI_ERROR)
    assert "input q[2] is not finite at t = 0 s" in message


def test_envelope_violation_during_a_run_is_an_fmi_error(open_controller, robot):
    """An error of 1.5 psi on joint 3 at t = 1 ms fails doStep, logging joint 3, the time and the bound."""
    control = open_controller("PPC_STSMC")
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, 0.0, 0.8 * PSI0))
    control.slave.doStep(0.0, STEP)
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, STEP, np.array([0.0, 0.0, 1.5 * PSI0[2]])))
    with pytest.raises(FMICallException):
        control.slave.doStep(STEP, STEP)
    (message,) = control.messages(FMI_ERROR)
    assert "joint 3" in message and "t = 0.001 s" in message and "upper bound 1" in message
    assert np.all(np.isfinite(control.get("tau")))


def test_bad_parameter_is_logged_at_initialisation_and_refuses_to_step(open_controller, robot):
    """mu = -1 logs 'mu = -1.0 is invalid' (fmi2Error) at exitInitializationMode; doStep is then refused."""
    control = open_controller("PPC_STSMC", {"mu": -1.0})
    assert control.messages(FMI_ERROR) == ["controller: mu = -1.0 is invalid: expected a number > 0"]
    control.set(CONTROLLER_INPUTS, paper_inputs(robot, 0.0, 0.8 * PSI0))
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
    error = 0.8 * PSI0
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


BASELINE_GAINS = {"switching_gain": (4.0, 2.5, 8.5), "linear_gain": (0.0, 0.0, 0.0)}
DEFAULTS = {
    "PPC_STSMC": {"psi0": (0.34, 0.15, 0.30), "psi_inf": (0.001, 0.001, 0.001), "mu": 1.5, "dl": 1.0}
    | {"du": 1.0, "rho1": 50.0, "rho0": 10.0, "eps_phi": 3.0, "a10": 2.0, "a20": 6.0, "a30": 10.0}
    | {"a40": 100.0, "phi0": 1.0, "delta_w": 0.001, "phi_max": 20.0},
    "SMC": {"c01": 5.0} | BASELINE_GAINS,
    "TSMC": {"c11": 3.0, "kappa11": 0.7, "error_guard": 1e-6} | BASELINE_GAINS,
    "FTSMC": {"c21": 5.0, "c22": 3.0, "kappa22": 0.7, "error_guard": 1e-6} | BASELINE_GAINS,
}
"""Every gain's default: Table 3 and docs/paper-model.md section 4 (PPC_STSMC), docs/controllers.md (the
baselines); a tuple is one value per joint."""


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_gain_is_a_parameter_with_its_documented_default(built_fmus, name):
    """The controller's parameters are exactly the documented gains, each with its documented start value."""
    md = read_model_description(str(built_fmus[name]))
    parameters = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert parameters.pop("robot_description") == "robot.urdf"
    parameters = {name: float(start) for name, start in parameters.items()}
    expected = {}
    for gain, value in DEFAULTS[name].items():
        if isinstance(value, tuple):
            expected |= {f"{gain}[{i}]": v for i, v in enumerate(value, 1)}
        else:
            expected[gain] = value
    assert parameters == expected
    names = {v.name for v in md.modelVariables}
    for variable in ("tau", "e", "S", *CONTROLLER_INPUTS):
        assert f"{variable}[{N}]" in names and f"{variable}[{N + 1}]" not in names


def test_controller_fmu_follows_the_robot_description(tmp_path):
    """Built for a 6-joint arm, PPC_STSMC has 6 of each vector; the 3-joint psi0 default becomes max(psi0)."""
    (path,) = build_fmus(tmp_path, robot_urdf=ARM_6DOF_URDF, names=["PPC_STSMC"])
    starts = {v.name: v.start for v in read_model_description(str(path)).modelVariables}
    assert all(f"{name}[6]" in starts for name in (*CONTROLLER_INPUTS, "tau", "e", "S", "psi", "phi"))
    assert "tau[7]" not in starts
    assert [float(starts[f"psi0[{i}]"]) for i in range(1, 7)] == [0.34] * 6

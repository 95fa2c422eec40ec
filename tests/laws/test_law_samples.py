"""The four laws reproduce, bit for bit, the steps recorded in law_samples.json (law_samples.py), both
through compute() + advance() and through step() on one (5, n) input array, as the FMUs call it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ppc_cosim.errors import NonFiniteError, ParameterError, PrescribedPerformanceError
from ppc_cosim.models.laws import LAWS

from .law_samples import SAMPLES_FILE, new_law

SAMPLES = json.loads(SAMPLES_FILE.read_text())


def _prepared(name, robot, case):
    """A fresh law in the case's recorded state."""
    law = new_law(name, robot)
    if case["state"]:
        law.set_state(case["state"])
    return law


def _assert_recorded(output, law, case):
    """The output and the state after the step equal the recorded ones exactly."""
    recorded = case["outputs"]
    got = {"tau": output.tau, "e": output.e, "S": output.S, **output.extras}
    assert sorted(got) == sorted(recorded)
    for key, value in recorded.items():
        assert isinstance(got[key], np.ndarray) and got[key].dtype == float
        assert got[key].tolist() == value, key
    assert law.get_state() == case["state_after"]


@pytest.mark.parametrize("name", list(LAWS))
def test_compute_and_advance_reproduce_the_recorded_steps(name, robot):
    """compute(t, inputs) then advance(h) gives the recorded tau, e, S, extras and state exactly."""
    for case in SAMPLES[name]:
        law = _prepared(name, robot, case)
        output = law.compute(case["t"], *(np.array(v) for v in case["inputs"]))
        law.advance(case["h"])
        _assert_recorded(output, law, case)


@pytest.mark.parametrize("name", list(LAWS))
def test_step_reproduces_the_recorded_steps(name, robot):
    """step(t, h, inputs as one (5, n) array) gives the recorded outputs and state exactly."""
    for case in SAMPLES[name]:
        law = _prepared(name, robot, case)
        output = law.step(case["t"], case["h"], np.array(case["inputs"]))
        _assert_recorded(output, law, case)


@pytest.mark.parametrize("name", list(LAWS))
def test_step_names_a_non_finite_input_and_keeps_the_state(name, robot):
    """A NaN in the input array raises NonFiniteError naming it ('input dq_ref[3]'); the state stays."""
    case = SAMPLES[name][1]
    law = _prepared(name, robot, case)
    inputs = np.array(case["inputs"])
    inputs[3, 2] = np.nan
    with pytest.raises(NonFiniteError) as info:
        law.step(case["t"], case["h"], inputs)
    assert info.value.what == "input dq_ref[3]"
    assert law.get_state() == case["state"]


@pytest.mark.parametrize("name", list(LAWS))
def test_step_refuses_inputs_of_the_wrong_shape_and_a_negative_step(name, robot):
    """step() needs the (5, n) inputs and h >= 0, as compute() and advance() do."""
    case = SAMPLES[name][1]
    law = _prepared(name, robot, case)
    with pytest.raises(ParameterError, match="inputs"):
        law.step(case["t"], case["h"], np.array(case["inputs"]).ravel())
    with pytest.raises(ParameterError, match="h"):
        law.step(case["t"], -1e-3, np.array(case["inputs"]))


def test_step_raises_an_envelope_violation_as_compute_does(robot):
    """Once started, an error at the bound raises PrescribedPerformanceError for the first such joint."""
    case = next(case for case in SAMPLES["PPC_STSMC"] if case["state"]["started"])
    law = _prepared("PPC_STSMC", robot, case)
    psi = np.array(case["outputs"]["psi"])
    inputs = np.array(case["inputs"])
    inputs[0] = inputs[2] + np.array([0.5, -1.0, 2.0]) * psi
    with pytest.raises(PrescribedPerformanceError, match="joint 2") as info:
        law.step(case["t"], case["h"], inputs)
    assert info.value.bound == -1.0
    assert law.get_state() == case["state"]

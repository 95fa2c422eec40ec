"""FMU state of the FMI 3.0 FMUs: get/set and serialize/deserialize give the run back exactly."""

from __future__ import annotations

import numpy as np
import pytest

from .conftest import Fmi3Instance

ROLES = {"plant": "Manipulator", "reference": "Reference", "controller": "PPC_STSMC"}


def loop_states(loop) -> dict:
    """fmi3GetFMUState of every FMU of the loop, with the loop's own counter and held tau."""
    return {"fmus": {r: i.slave.getFMUState() for r, i in loop.fmus.items()}, "k": loop.k, "tau": loop.tau}


def restore(loop, states: dict) -> None:
    """fmi3SetFMUState of every FMU of the loop and its counter."""
    for role, state in states["fmus"].items():
        loop.fmus[role].slave.setFMUState(state)
    loop.k, loop.tau = states["k"], list(states["tau"])


@pytest.fixture
def loop3(fmi3_fmus, closed_loop):
    """Reference -> PPC_STSMC -> Manipulator as FMI 3.0 FMUs, 50 steps run."""
    loop = closed_loop({role: fmi3_fmus[name] for role, name in ROLES.items()}, opener=Fmi3Instance)
    loop.run(50)
    return loop


def test_get_set_state_repeats_the_run(loop3) -> None:
    """After 50 steps, fmi3GetFMUState; 100 more steps; fmi3SetFMUState and the same 100 steps repeat the
    rows exactly (the model state beyond the variables, e.g. the PPC law's integrals, is restored too)."""
    states = loop_states(loop3)
    first = loop3.run(100, first_row=False)
    restore(loop3, states)
    second = loop3.run(100, first_row=False)
    np.testing.assert_array_equal(second, first)
    assert not np.array_equal(first[0], first[-1])  # the rows did change over the 100 steps
    for instance in loop3.fmus.values():
        assert not [m for status, m in instance.log if status >= 3], instance.log


def test_serialized_state_restores_a_fresh_loop(loop3, fmi3_fmus, closed_loop) -> None:
    """States serialized to bytes after 50 steps and deserialized into a second, freshly initialised
    loop make it continue exactly as the first one does."""
    states = loop_states(loop3)
    blobs = {role: loop3.fmus[role].slave.serializeFMUState(state) for role, state in states["fmus"].items()}
    assert all(isinstance(blob, bytes) and blob for blob in blobs.values())
    expected = loop3.run(100, first_row=False)
    other = closed_loop({role: fmi3_fmus[name] for role, name in ROLES.items()}, opener=Fmi3Instance)
    copied = {role: other.fmus[role].slave.deserializeFMUState(blob) for role, blob in blobs.items()}
    restore(other, {"fmus": copied, "k": states["k"], "tau": states["tau"]})
    np.testing.assert_array_equal(other.run(100, first_row=False), expected)


def test_state_of_a_failed_instance_is_refused_cleanly(fmi3_fmus, open_fmu_instance) -> None:
    """A deserialized state that is not the FMU's (a JSON list) makes fmi3SetFMUState log one error and the
    instance refuse to step; it is then terminated and freed without a crash."""
    instance = open_fmu_instance(fmi3_fmus["SMC"], "smc", opener=Fmi3Instance)
    state = instance.slave.deserializeFMUState(b"[1, 2, 3]")
    instance.slave.setFMUState(state)
    assert any("fmi3SetFMUState failed" in message for message in instance.messages())
    with pytest.raises(Exception, match="status 2"):  # fmi3Discard
        instance.slave.doStep(0.0, 1e-3)

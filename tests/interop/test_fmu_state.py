"""FMU state (fmi2GetFMUstate/SetFMUstate/SerializeFMUstate) of every FMU, in a closed loop."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description

CONTROLLERS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]
H = 1e-3
SAVE_STEPS = 5000  # t = 5 s
RERUN_STEPS = 1000  # to t = 6 s


def outputs(loop) -> dict[str, list[float]]:
    """Every Real output of every FMU of the loop (tau, e, S, psi, phi, q, dq, ee, q_ref, ...)."""
    result = {}
    for role, instance in loop.fmus.items():
        refs = [v.vr for v in instance.variables.values() if v.causality == "output"]
        result[role] = instance.slave.getReal(refs)
    return result


def test_every_fmu_declares_state_support(built_fmus):
    """Every FMU's model description says canGetAndSetFMUstate and canSerializeFMUstate."""
    assert sorted(built_fmus) == sorted(["Manipulator", "Reference", "JointTrajectory", *CONTROLLERS])
    for name, path in built_fmus.items():
        cs = read_model_description(str(path)).coSimulation
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate, name


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_restore_at_5s_reruns_identically(paper_loop_fmus, closed_loop, controller):
    """Saved at t = 5 s, run to 6 s, restored (in memory, and deserialised into fresh instances),
    the closed loop reruns to bit-identical rows and outputs."""
    fmus = paper_loop_fmus(controller)
    loop = closed_loop(fmus, h=H)
    loop.run(SAVE_STEPS, first_row=False)
    saved = loop.get_states()
    serialized = {role: loop.fmus[role].slave.serializeFMUstate(s) for role, s in saved["fmus"].items()}
    first = loop.run(RERUN_STEPS)
    first_outputs = outputs(loop)
    assert first[0, 0] == pytest.approx(5.0) and first[-1, 0] == pytest.approx(6.0)

    loop.set_states(saved)
    again = loop.run(RERUN_STEPS)
    np.testing.assert_array_equal(again, first)
    assert outputs(loop) == first_outputs

    fresh = closed_loop(fmus, h=H)
    for role, data in serialized.items():
        slave = fresh.fmus[role].slave
        slave.setFMUstate(slave.deSerializeFMUstate(data))
    fresh.k, fresh.tau = saved["k"], list(saved["tau"])
    np.testing.assert_array_equal(fresh.run(RERUN_STEPS), first)
    assert outputs(fresh) == first_outputs


def test_controller_state_matters(paper_loop_fmus, closed_loop):
    """Restoring plant and reference but not PPC_STSMC's state (integrals, phi) changes the rerun,
    so the identity above depends on the controller's state being restored."""
    loop = closed_loop(paper_loop_fmus("PPC_STSMC"), h=H)
    loop.run(2000, first_row=False)
    saved = loop.get_states()
    first = loop.run(200)
    del saved["fmus"]["controller"]
    loop.set_states(saved)
    partial = loop.run(200)
    np.testing.assert_array_equal(partial[0], first[0])  # same plant state at the restore instant
    assert np.max(np.abs(partial[1:, 1:4] - first[1:, 1:4])) > 1e-9  # but different torques after it

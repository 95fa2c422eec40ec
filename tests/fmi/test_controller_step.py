"""The controller slaves' doStep (ControllerCore over law.step on the input buffer) against the law steps
recorded in tests/laws/law_samples.json: inputs set through fmi2SetReal, outputs read through fmi2GetReal."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from controller_fmu.ftsmc_slave import FTSMC
from controller_fmu.ppc_stsmc_slave import PPC_STSMC
from controller_fmu.smc_slave import SMC
from controller_fmu.tsmc_slave import TSMC
from ppc_cosim.fmi.slave import ROBOT_RESOURCE
from ppc_cosim.models.laws.common import INPUT_NAMES
from ppc_cosim.models.robots import PAPER_URDF

SAMPLES = json.loads((Path(__file__).parents[1] / "laws" / "law_samples.json").read_text())
SLAVES = {"PPC_STSMC": PPC_STSMC, "SMC": SMC, "TSMC": TSMC, "FTSMC": FTSMC}


@pytest.fixture(params=list(SLAVES))
def slave(request, tmp_path):
    """An initialised controller slave in Python (the paper's robot, default parameters)."""
    shutil.copy(PAPER_URDF, tmp_path / ROBOT_RESOURCE)
    instance = SLAVES[request.param](instance_name="step", resources=str(tmp_path))
    instance.log = lambda *args, **kwargs: None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        instance.enter_initialization_mode()
        instance.exit_initialization_mode()
    assert instance.ready
    return request.param, instance


def vrs_of(instance, names) -> list[int]:
    """The value references of the vector variables ``names``, element by element, in that order."""
    by_name = {var.name: vr for vr, var in instance.vars.items()}
    return [by_name[f"{name}[{i}]"] for name in names for i in range(1, instance.n + 1)]


def test_do_step_publishes_the_recorded_law_steps(slave):
    """For every recorded case, doStep(t, h) after fmi2SetReal of the inputs outputs exactly the recorded
    tau, e, S (and psi, phi) and leaves the law in the recorded state."""
    name, instance = slave
    inputs, outputs = vrs_of(instance, INPUT_NAMES), vrs_of(instance, instance.output_names)
    for case in SAMPLES[name]:
        if case["state"]:
            instance.law.set_state(case["state"])
        instance.set_real(inputs, [value for row in case["inputs"] for value in row])
        assert instance.do_step(case["t"], case["h"])
        expected = [value for key in instance.output_names for value in case["outputs"][key]]
        assert instance.get_real(outputs) == expected
        assert instance.law.get_state() == case["state_after"]


def test_do_step_names_a_non_finite_input(slave):
    """A NaN set on dq_ref[3] makes doStep discard with the failure naming 'input dq_ref[3]'."""
    name, instance = slave
    case = SAMPLES[name][1]
    values = np.array(case["inputs"])
    values[3, 2] = np.nan
    instance.set_real(vrs_of(instance, INPUT_NAMES), values.ravel().tolist())
    assert not instance.do_step(case["t"], case["h"])
    assert "input dq_ref[3] is not finite" in instance.failure

"""The slaves' vector fast path of fmi2GetReal/fmi2SetReal against pythonfmu's per-variable path."""

from __future__ import annotations

import random
import shutil

import numpy as np
import pytest
from pythonfmu import Fmi2Slave

from controller_fmu.ppc_stsmc_slave import PPC_STSMC
from plant_fmu.manipulator_slave import Manipulator
from ppc_cosim.fmi.slave import ROBOT_RESOURCE
from ppc_cosim.models.robots import PAPER_URDF


@pytest.fixture(params=[PPC_STSMC, Manipulator], ids=["PPC_STSMC", "Manipulator"])
def slave(request, tmp_path):
    """A slave instantiated in Python, with the paper's robot as its resource."""
    shutil.copy(PAPER_URDF, tmp_path / ROBOT_RESOURCE)
    return request.param(instance_name="transfer", resources=str(tmp_path))


def real_vrs(slave) -> list[int]:
    """Value references of every Real variable of the slave."""
    return [vr for vr, var in slave.vars.items() if type(var).__name__ == "Real"]


def test_get_real_returns_what_the_per_variable_getters_return(slave):
    """Any order and subset of the Real variables, repeated (cached plans), reads as pythonfmu's path."""
    rng = random.Random(1)
    vrs = real_vrs(slave)
    for name in ("tau", "q", "dq"):
        if hasattr(slave, name):
            getattr(slave, name)[:] = np.arange(1.0, 4.0) * 0.1
    for _ in range(50):
        subset = rng.sample(vrs, rng.randint(1, len(vrs)))
        expected = Fmi2Slave.get_real(slave, subset)
        assert slave.get_real(subset) == expected
        assert slave.get_real(subset) == expected


def test_set_real_writes_what_the_per_variable_setters_write(slave):
    """Setting inputs and parameters in any order leaves the same attribute values as pythonfmu's path."""
    rng = random.Random(2)
    settable = [vr for vr in real_vrs(slave) if slave.vars[vr].setter is not None]
    for _ in range(30):
        subset = rng.sample(settable, rng.randint(1, len(settable)))
        values = [rng.uniform(-1.0, 1.0) for _ in subset]
        slave.set_real(subset, values)
        assert Fmi2Slave.get_real(slave, subset) == values


def test_setting_an_output_keeps_pythonfmus_refusal(slave):
    """An output (no setter) is left to pythonfmu's per-variable path, which refuses it."""
    output = next(vr for vr in real_vrs(slave) if slave.vars[vr].setter is None)
    before = Fmi2Slave.get_real(slave, [output])
    with pytest.raises(TypeError):
        slave.set_real([output], [123.0])
    assert Fmi2Slave.get_real(slave, [output]) == before


def test_the_controller_inputs_in_order_are_one_slice_of_one_buffer(tmp_path):
    """The 15 inputs set in their declared order make one run on the shared buffer, and every way of
    setting them (this run, pythonfmu's per-variable setters) lands in the named input vectors."""
    shutil.copy(PAPER_URDF, tmp_path / ROBOT_RESOURCE)
    slave = PPC_STSMC(instance_name="buffer", resources=str(tmp_path))
    by_name = {var.name: vr for vr, var in slave.vars.items()}
    names = ("q", "dq", "q_ref", "dq_ref", "ddq_ref")
    vrs = [by_name[f"{name}[{i}]"] for name in names for i in (1, 2, 3)]
    values = [0.5 + k for k in range(15)]
    slave.set_real(vrs, values)
    assert slave._set_plans[tuple(vrs)] == (("inputs", 0, 15, True),)
    for k, name in enumerate(names):
        np.testing.assert_array_equal(getattr(slave, name), values[3 * k : 3 * k + 3])
    Fmi2Slave.set_real(slave, [by_name["dq_ref[2]"]], [-7.0])
    assert slave.dq_ref[1] == -7.0 and slave.inputs[10] == -7.0


def test_every_output_in_declared_order_reads_as_the_per_variable_getters(slave):
    """All outputs in their declared order (the master's read: whole vectors back to back) read as
    pythonfmu's path, also after the slave rebinds an output vector."""
    outputs = [vr for vr in real_vrs(slave) if slave.vars[vr].setter is None]
    assert slave.get_real(outputs) == Fmi2Slave.get_real(slave, outputs)
    name = "tau" if isinstance(slave, PPC_STSMC) else "q"
    setattr(slave, name, np.array([0.25, -0.5, 0.75]))
    assert slave.get_real(outputs) == Fmi2Slave.get_real(slave, outputs)


def test_a_list_changed_in_place_after_a_call_reads_its_new_value_references(slave):
    """The fast path remembers the last call's value references, not its list: the same list object
    with other references (or another order) reads what pythonfmu's per-variable getters read."""
    vrs = real_vrs(slave)
    for name in ("tau", "q", "dq"):
        if hasattr(slave, name):
            getattr(slave, name)[:] = np.array([0.5, -1.5, 2.5])
    query = vrs[:6]
    assert slave.get_real(query) == Fmi2Slave.get_real(slave, vrs[:6])
    query.reverse()
    assert slave.get_real(query) == Fmi2Slave.get_real(slave, vrs[5::-1])
    query[:] = vrs[-4:]
    assert slave.get_real(query) == Fmi2Slave.get_real(slave, vrs[-4:])

"""``ppc-cosim export-ssp``: an SSP 1.0 archive that FMPy's SSP reader loads and simulates.

FMPy 0.3.32's ``simulate_ssp`` is a fixed-step Jacobi loop with three differences from the
project's Jacobi master (docs/other-tools.md, "SSP"): every connector starts at 0.0 and is only
transferred after a step (no transfer before the first step, so the controller's first sample sees
q = q_ref = 0), time accumulates by addition (t += h, which also takes one extra step when the sum
falls short of the stop time) and row k, stamped with the step's start time, holds the outputs at
its end. It also ignores the SSD's parameter bindings (they are passed as ``parameter_set``,
names prefixed by the component: ``ppc_cosim.cosim.export.fmpy_parameter_set``) and cannot set String
parameters. So its result is compared, bit for bit, with a Jacobi loop written
here from the scenario's resolved run (not from the SSP) with exactly those semantics.
"""

from __future__ import annotations

import zipfile

import numpy as np
import pandas as pd
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

from ppc_cosim.cli import main
from ppc_cosim.cosim.export import fmpy_parameter_set, start_values_path
from ppc_cosim.cosim.scenario import load_scenario, plan_runs


def _export(path, out):
    assert main(["export-ssp", str(path), "--file", str(out)]) == 0
    return out


def test_ssp_holds_the_scenario(paper_scenario, tmp_path):
    """The SSD validates and lists the run's components, FMUs, connections, start values and master."""
    path = paper_scenario(["PPC_STSMC", "SMC"], master="jacobi")
    ssp = _export(path, tmp_path / "paper.ssp")
    ssd = read_ssd(str(ssp))  # validates against the SSP 1.0 schema
    plan = plan_runs(load_scenario(path))[0]
    assert plan.name == "PPC_STSMC"
    components = {c.name: c for c in ssd.system.elements}
    assert list(components) == ["plant", "reference", "controller"]
    assert components["controller"].source == "resources/PPC_STSMC.fmu"
    with zipfile.ZipFile(ssp) as archive:
        names = set(archive.namelist())
        ssd_text = archive.read("SystemStructure.ssd").decode("utf-8")
    assert {"resources/Manipulator.fmu", "resources/Reference.fmu", "resources/PPC_STSMC.fmu"} <= names
    expected = {
        (src, f"{var}[{i}]", dst, f"{dst_var}[{i}]")
        for src, var, dst, dst_var in [
            ("plant", "q", "controller", "q"),
            ("plant", "dq", "controller", "dq"),
            ("reference", "q_ref", "controller", "q_ref"),
            ("reference", "dq_ref", "controller", "dq_ref"),
            ("reference", "ddq_ref", "controller", "ddq_ref"),
            ("controller", "tau", "plant", "tau"),
        ]
        for i in (1, 2, 3)
    }
    got = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert got == expected
    # connector kinds are the FMU's causalities
    md = read_model_description(str(plan.instances[2].fmu))
    kinds = {c.name: c.kind for c in components["controller"].connectors}
    assert kinds == {v.name: v.causality for v in md.modelVariables if v.causality in kinds.values()}
    assert kinds["tau[1]"] == "output" and kinds["q[2]"] == "input" and kinds["a40"] == "parameter"
    # the start values, bound to the system, named instance.variable
    assert not ssd.system.parameterBindings and not components["reference"].parameterBindings
    (binding,) = components["plant"].parameterBindings
    assert binding.source == start_values_path("plant") and binding.source in names
    values = {p.name: (p.type, p.value) for p in binding.parameterValues[0].parameters}
    assert values == {"integrator": ("String", "euler"), "substeps": ("Integer", "1")}
    (binding,) = components["controller"].parameterBindings  # the run's run_start: the paper's law
    values = {p.name: (p.type, float(p.value)) for p in binding.parameterValues[0].parameters}
    assert values == {"phi_max": ("Real", 1.0e6)}
    assert 'algorithm="jacobi"' in ssd_text and 'stepSize="0.001"' in ssd_text
    assert {u.name for u in ssd.units} >= {"rad", "rad/s", "N.m", "m"}


class _FmpySspLoop:
    """The scenario's run stepped as FMPy's simulate_ssp steps an SSP (see the module docstring)."""

    def __init__(self, plan, folder):
        self.plan = plan
        self.slaves = []
        for spec in plan.instances:
            md = read_model_description(str(spec.fmu))
            unzipped = extract(str(spec.fmu), unzipdir=str(folder / spec.name))
            slave = FMU2Slave(
                guid=md.guid,
                unzipDirectory=unzipped,
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName=spec.name,
            )
            slave.instantiate()
            slave.setupExperiment(startTime=plan.experiment.start)
            for var, value in spec.start_values:
                {"Real": slave.setReal, "Integer": slave.setInteger}[var.type]([var.vr], [value])
            slave.enterInitializationMode()
            slave.exitInitializationMode()
            self.slaves.append(slave)

    def run(self, stop: float, h: float) -> tuple[list[float], np.ndarray]:
        plan = self.plan
        values = np.zeros(sum(len(spec.reads) for spec in plan.instances))  # every connector starts at 0.0
        offsets = np.cumsum([0] + [len(spec.reads) for spec in plan.instances])
        held = [np.zeros(len(spec.inputs)) for spec in plan.instances]
        times, rows = [], []
        t = plan.experiment.start
        while t < stop:
            for i, (spec, slave) in enumerate(zip(plan.instances, self.slaves, strict=True)):
                if spec.inputs:
                    slave.setReal([v.vr for v in spec.inputs], list(held[i]))
                slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                values[offsets[i] : offsets[i + 1]] = slave.getReal([v.vr for v in spec.reads])
            for i in range(len(plan.instances)):  # transfer after the step
                held[i] = values[list(plan.sources[i])]
            times.append(t)
            rows.append(values.copy())
            t += h
        for slave in self.slaves:
            slave.terminate()
            slave.freeInstance()
        return times, np.array(rows)


@pytest.mark.parametrize("controller", ["PPC_STSMC", "SMC"])
def test_fmpy_simulate_ssp_runs_the_exported_system(controller, paper_scenario, tmp_path):
    """simulate_ssp of the exported SSP equals, bit for bit, the scenario stepped with its semantics."""
    # FMPy's SSP runner cannot set the String integrator = "euler": this run keeps the plant's RK4.
    path = paper_scenario([controller], stop=0.5, master="jacobi", plant_start={"substeps": 1})
    ssp = _export(path, tmp_path / "system.ssp")
    parameters = fmpy_parameter_set(ssp)
    paper_law = [("controller.phi_max", "1000000.0")] if controller == "PPC_STSMC" else []  # run_start
    assert [(p.name, p.value) for p in parameters.parameters] == [("plant.substeps", "1"), *paper_law]
    result = simulate_ssp(str(ssp), stop_time=0.5, step_size=1e-3, parameter_set=parameters)
    (plan,) = plan_runs(load_scenario(path))
    times, rows = _FmpySspLoop(plan, tmp_path).run(0.5, 1e-3)
    assert len(result) == len(times) >= 500 and times[-1] < 0.5  # rows stamped with each step's start
    np.testing.assert_array_equal(result["time"], times)
    names = [f"{spec.name}.{var.name}" for spec in plan.instances for var in spec.reads]
    outputs = [n for n in names if n in result.dtype.names]
    assert len(outputs) == len(names) > 20
    for column, name in enumerate(names):
        np.testing.assert_array_equal(result[name], rows[:, column], err_msg=name)


def test_libcosim_imports_the_ssp_and_matches_the_jacobi_run(paper_scenario, tmp_path):
    """libcosim (a second SSP tool) runs the exported paper SSP, Euler plant included, as the Jacobi master.

    Measured over 2 s on 2026-12-15: identical at h = 2^-9 s (both clocks exact), 1.9e-12 N m in
    tau at 1 ms; the test keeps the 1e-9 bound (docs/other-tools.md, SSP).
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    from ppc_cosim.cosim.engines.libcosim import _import_libcosimpy, _Samples
    from ppc_cosim.cosim.runner import run_scenario

    _import_libcosimpy()  # sets libcosim's log level
    path = paper_scenario(["SMC"], step=2.0**-9, stop=1.0)
    ssp = _export(path, tmp_path / "paper.ssp")
    (run,) = run_scenario(load_scenario(path), tmp_path / "jacobi", show_progress=False)
    frame = pd.read_csv(run.csv)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=1953125)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    observer = CosimObserver.create_time_series(buffer_size=len(frame) + 10)
    execution.add_observer(observer)
    observed = []
    for instance, prefixes in (("plant", ("q[",)), ("controller", ("tau[",))):
        for var in execution.slave_variables(index[instance]):
            if var.name.decode().startswith(prefixes):
                observer.start_time_series(index[instance], var.reference, CosimVariableType.REAL)
                observed.append((f"{instance}.{var.name.decode()}", index[instance], var.reference))
    assert len(observed) == 6
    assert execution.step(len(frame) - 1)
    samples = _Samples(observer)
    for name, slave, vr in observed:
        got = np.concatenate(
            [samples.read(slave, vr, k, min(500, len(frame) - k)).copy() for k in range(0, len(frame), 500)]
        )
        assert got.shape == (len(frame),)
        worst = np.max(np.abs(got - frame[name].to_numpy()))
        assert worst <= 1e-9, f"{name}: {worst:.3g}"

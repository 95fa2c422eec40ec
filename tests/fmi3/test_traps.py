"""The nine traps of pythonfmu3 0.3.4 (docs/fmi3.md): each shown on pythonfmu3 itself, then the FMUs immune.

The pythonfmu3 side uses bare ``Fmi3Slave`` classes (in-process) or the small FMUs of
tests/fmi3/fmus, run in a fresh process by trap_probe.py when the trap is a crash.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import PAPER_URDF

from .conftest import Fmi3Instance, raw_do_step

HERE = Path(__file__).resolve().parent
PROBE = HERE / "trap_probe.py"
TINY = HERE / "fmus"


def probe(*args: str) -> subprocess.CompletedProcess:
    """trap_probe.py in a fresh Python host (this session's sys.path)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    command = [sys.executable, str(PROBE), *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=300, env=env, check=False)


def build_tiny(script: Path, out: Path, extra_path: Path | None = None) -> Path:
    """A pythonfmu3 FMU of one of tests/fmi3/fmus' scripts (``extra_path`` on sys.path while building)."""
    from pythonfmu3.builder import FmuBuilder

    if extra_path is not None:
        sys.path.insert(0, str(extra_path))
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return Path(FmuBuilder.build_FMU(script, dest=out))
    finally:
        if extra_path is not None:
            sys.path.remove(str(extra_path))
        for name in (script.stem, "ppc_cosim_absent_package"):
            sys.modules.pop(name, None)


def twin_variant(folder: Path, old: str, new: str) -> Path:
    """tests/fmi3/fmus/twin.py with ``old`` replaced by ``new``, written as folder/twin.py."""
    text = (TINY / "twin.py").read_text()
    assert old in text
    folder.mkdir(parents=True)
    script = folder / "twin.py"
    script.write_text(text.replace(old, new))
    return script


def description(fmu: Path) -> ElementTree.Element:
    """The parsed modelDescription.xml of an FMU file."""
    with zipfile.ZipFile(fmu) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def bare_slave(register) -> object:
    """An instance of a bare pythonfmu3 Fmi3Slave whose ``__init__`` ends with ``register(self)``."""
    from pythonfmu3 import Fmi3Slave

    class Bare(Fmi3Slave):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            register(self)

        def do_step(self, current_time, step_size):
            return True

    return Bare(instance_name="bare")


# --- 1. the default array setter ----------------------------------------------------------------
def test_trap1_default_array_setter_raises_with_this_numpy() -> None:
    """pythonfmu3's own setter of an array variable fails (np.reshape(newshape=) with numpy 2.4)."""
    from pythonfmu3 import Dimension, Float64, Fmi3Causality

    def register(slave) -> None:
        slave.x = np.zeros(3)
        slave.register_variable(
            Float64("x", causality=Fmi3Causality.input, dimensions=[Dimension(start="3")])
        )

    with pytest.raises(TypeError, match="newshape"):
        bare_slave(register).set_float64([0], [1.0, 2.0, 3.0])


def test_trap1_arrays_set_and_state_restores_without_error(fmi3_fmus, open_fmu_instance) -> None:
    """The FMUs' arrays (inputs and, through fmi3SetFMUState, outputs) are set without error."""
    plant = open_fmu_instance(fmi3_fmus["Manipulator"], "plant", opener=Fmi3Instance)
    plant.set("tau", [1.0, -2.0, 0.5])
    assert plant.get("tau").tolist() == [1.0, -2.0, 0.5]
    state = plant.slave.getFMUState()
    plant.slave.doStep(0.0, 1e-3)
    q_after = plant.get("q")
    plant.slave.setFMUState(state)
    plant.slave.doStep(0.0, 1e-3)
    assert plant.get("q").tolist() == q_after.tolist()
    assert plant.messages() == []


# --- 2. the independent variable -----------------------------------------------------------------
def test_trap2_no_independent_variable_is_rejected_by_fmpy(tmp_path) -> None:
    """A bare pythonfmu3 model description has no independent variable; fmpy rejects it."""
    from fmpy import read_model_description
    from pythonfmu3 import Float64, Fmi3Causality

    def register(slave) -> None:
        slave.y = 0.0
        slave.register_variable(Float64("y", causality=Fmi3Causality.output))

    xml = tmp_path / "modelDescription.xml"
    xml.write_bytes(ElementTree.tostring(bare_slave(register).to_xml()))
    with pytest.raises(Exception, match="Exactly one independent variable"):
        read_model_description(str(xml), validate=True)


def test_trap2_time_is_the_one_independent_variable(fmi3_fmus, open_fmu_instance) -> None:
    """Each FMU has exactly one independent variable, ``time`` (s), and it reads t + h after doStep(t, h)."""
    for path in fmi3_fmus.values():
        independent = [
            v for v in description(path).find("ModelVariables") if v.get("causality") == "independent"
        ]
        assert [(v.get("name"), v.get("unit")) for v in independent] == [("time", "s")]
    plant = open_fmu_instance(fmi3_fmus["Manipulator"], "plant", opener=Fmi3Instance)
    for k in range(3):
        plant.slave.doStep(k * 1e-3, 1e-3)
    assert plant.get("time").tolist() == [2e-3 + 1e-3]


# --- 3. structural parameters --------------------------------------------------------------------
def test_trap3_structural_parameter_without_start_breaks_fmpy(tmp_path) -> None:
    """pythonfmu3 writes a structural parameter without a start value unless given one; fmpy's reader
    then fails on the array it sizes."""
    from fmpy import read_model_description
    from pythonfmu3 import Dimension, Float64, Fmi3Causality, Fmi3Variability, UInt64

    def register(slave) -> None:
        slave.n = 3
        slave.y = np.zeros(3)
        slave.register_variable(Float64("time", causality=Fmi3Causality.independent, getter=lambda: 0.0))
        slave.register_variable(
            UInt64("n", causality=Fmi3Causality.structuralParameter, variability=Fmi3Variability.fixed)
        )
        slave.register_variable(
            Float64("y", causality=Fmi3Causality.output, dimensions=[Dimension(valueReference="1")]),
        )

    root = bare_slave(register).to_xml()
    assert root.find("ModelVariables/UInt64").get("start") is None
    xml = tmp_path / "modelDescription.xml"
    xml.write_bytes(ElementTree.tostring(root))
    with pytest.raises(Exception):  # noqa: B017 - fmpy fails with whatever its reader hits
        read_model_description(str(xml), validate=True)


def test_trap3_dimensions_are_fixed_at_build_time(fmi3_fmus) -> None:
    """No FMU has a structural parameter: every Dimension has a start, the robot's joint count (or the
    three coordinates of a position)."""
    n = RobotModel.from_urdf(PAPER_URDF).n
    for path in fmi3_fmus.values():
        root = description(path)
        assert not [v for v in root.find("ModelVariables") if v.get("causality") == "structuralParameter"]
        for variable in root.find("ModelVariables"):
            for dimension in variable.iterfind("Dimension"):
                assert dimension.get("valueReference") is None
                expected = 3 if variable.get("name") in ("ee", "ee_ref") else n
                assert dimension.get("start") == str(expected), variable.get("name")


# --- 4. canHandleVariableCommunicationStepSize ---------------------------------------------------
def test_trap4_step_size_capability_is_written_false() -> None:
    """pythonfmu3's to_xml writes canHandleVariableCommunicationStepSize="false" even when told true."""
    from pythonfmu3 import Float64, Fmi3Causality

    def register(slave) -> None:
        slave.register_variable(Float64("time", causality=Fmi3Causality.independent, getter=lambda: 0.0))

    root = bare_slave(register).to_xml({"canHandleVariableCommunicationStepSize": "true"})
    assert root.find("CoSimulation").get("canHandleVariableCommunicationStepSize") == "false"


def test_trap4_fmus_declare_their_capabilities(fmi3_fmus) -> None:
    """The FMUs declare a variable step size and the FMU state API (get/set and serialize)."""
    for path in fmi3_fmus.values():
        cosimulation = description(path).find("CoSimulation")
        for name in (
            "canHandleVariableCommunicationStepSize",
            "canGetAndSetFMUState",
            "canSerializeFMUState",
        ):
            assert cosimulation.get(name) == "true", (path.name, name)


# --- 5. module names -------------------------------------------------------------------------------
def test_trap5_same_module_name_runs_the_first_fmus_class(tmp_path) -> None:
    """Two pythonfmu3 FMUs whose scripts are both twin.py: in one process the second runs the first's
    class (its output is the first's)."""
    first = build_tiny(TINY / "twin.py", tmp_path / "a")
    second = build_tiny(twin_variant(tmp_path / "b", "self.y = 1.0", "self.y = 2.0"), tmp_path / "b")
    separate = [json.loads(probe("values", str(path)).stdout) for path in (first, second)]
    assert separate == [[1.0], [2.0]]
    together = probe("values", str(first), str(second))
    assert json.loads(together.stdout) == [1.0, 1.0]


def test_trap5_module_names_are_unique_across_both_editions(built_fmus, fmi3_fmus) -> None:
    """The modules the twelve FMUs name in slavemodule.txt (FMI 2.0 and 3.0) are all different."""
    modules = []
    for path in [*built_fmus.values(), *fmi3_fmus.values()]:
        with zipfile.ZipFile(path) as archive:
            modules.append(archive.read("resources/slavemodule.txt").decode().strip())
    assert len(set(modules)) == len(modules) == len(built_fmus) + len(fmi3_fmus)


# --- 6. Python exceptions --------------------------------------------------------------------------
def test_trap6_missing_package_segfaults_the_host(tmp_path) -> None:
    """A pythonfmu3 FMU whose module imports a missing package crashes the host at instantiation."""
    stub = tmp_path / "stub"
    stub.mkdir()
    (stub / "ppc_cosim_absent_package.py").write_text("")
    fmu = build_tiny(TINY / "needs_missing.py", tmp_path / "out", extra_path=stub)
    assert probe("instantiate", str(fmu)).returncode == -signal.SIGSEGV


def test_trap6_fmu_reports_a_missing_package_in_one_line(fmi3_fmus) -> None:
    """With pinocchio missing, instantiating an FMU fails cleanly: NULL, one line on stderr naming the
    package and the fix, and the host exits 0."""
    result = probe("instantiate", str(fmi3_fmus["Manipulator"]), "pinocchio")
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.splitlines()[-1] == "refused"  # fmpy prints the logged messages before
    lines = [line for line in result.stderr.splitlines() if line.startswith("Manipulator FMU:")]
    assert len(lines) == 1 and "no module named 'pinocchio'" in lines[0] and "fix:" in lines[0]


def test_trap6_exceptions_crash_the_host_after_a_few_instances(tmp_path) -> None:
    """A pythonfmu3 FMU whose doStep raises: after three such instances the process crashes (pythonfmu3
    releases the instance's objects when it reports the exception and again when it is freed)."""
    script = twin_variant(
        tmp_path / "raises", "        return True", '        raise RuntimeError("doStep fails")'
    )
    fmu = build_tiny(script, tmp_path / "out")
    assert probe("failures", str(fmu), "3").returncode == -signal.SIGSEGV


@pytest.mark.parametrize("name", ["Manipulator", "PPC_STSMC"])
def test_trap6_failures_never_reach_the_wrapper(name, fmi3_fmus) -> None:
    """Ten instances of an FMU each failing in doStep (NaN inputs) leave the host alive, exit 0."""
    result = probe("failures", str(fmi3_fmus[name]), "10")
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.splitlines()[-1] == "done"
    assert result.stdout.count("[ERROR] probe:") == 10  # each failure logged once (fmpy prints them)


def test_trap6_unknown_value_reference_is_an_error_not_an_exception(fmi3_fmus, open_fmu_instance) -> None:
    """fmi3SetFloat64 of an unknown value reference logs one error and fails the instance (no exception
    reaches pythonfmu3); the instance is still terminated and freed."""
    instance = open_fmu_instance(fmi3_fmus["SMC"], "smc", opener=Fmi3Instance)
    instance.slave.setFloat64([999], [1.0])
    assert any("fmi3SetFloat64 failed" in m for m in instance.messages())
    with pytest.raises(Exception, match="status 2"):
        instance.slave.doStep(0.0, 1e-3)


# --- 7. libpython ------------------------------------------------------------------------------------
def test_trap7_shipped_binary_does_not_link_libpython_but_the_fmus_do(fmi3_fmus) -> None:
    """pythonfmu3's binary has no libpython DT_NEEDED; the FMUs' x86_64-linux binary records it (and its
    folder as RUNPATH), when the build interpreter has a shared libpython."""
    import pythonfmu3

    from ppc_cosim.cosim.build import libpython
    from ppc_cosim.cosim.elf import dynamic_dependencies

    shipped = Path(pythonfmu3.__file__).parent / "resources/binaries/x86_64-linux/libpythonfmu-export.so"
    assert not [n for n in dynamic_dependencies(shipped)[0] if n.startswith("libpython")]
    lib, reason = libpython()
    if lib is None:
        pytest.skip(reason)
    with zipfile.ZipFile(fmi3_fmus["Manipulator"]) as archive:
        binary = Path(
            archive.extract("binaries/x86_64-linux/Manipulator.so", fmi3_fmus["Manipulator"].parent)
        )
    needed, runpath = dynamic_dependencies(binary)
    assert lib.name in needed and str(lib.parent) in runpath


# --- 8. doStep's flags ----------------------------------------------------------------------------
def test_trap8_do_step_leaves_event_and_early_return_flags_alone(fmi3_fmus, open_fmu_instance) -> None:
    """fmi3DoStep never writes eventHandlingNeeded or earlyReturn: preset true, they stay true (a host must
    preset them false, as fmpy does; docs/fmi3.md); terminateSimulation is written (false), because the
    slave's doStep returns a step result (a plain bool leaves it unwritten too)."""
    plant = open_fmu_instance(fmi3_fmus["Manipulator"], "plant", opener=Fmi3Instance)
    assert raw_do_step(plant, 0.0, 1e-3, preset=True) == (True, False, True)
    assert raw_do_step(plant, 1e-3, 1e-3, preset=False) == (False, False, False)


# --- 9. what pythonfmu3 cannot do ------------------------------------------------------------------
def test_trap9_start_time_is_not_passed_on(built_fmus, fmi3_fmus, open_fmu_instance) -> None:
    """The FMI 3.0 Reference initialised at t0 = 1 s still outputs q_ref(0) (the wrapper drops the start
    time), where FMI 2.0 gives q_ref(1); after the first doStep(1, h) both give q_ref(1 + h)."""
    fmi2 = open_fmu_instance(built_fmus["Reference"], "ref2", initialise=False)
    fmi3 = open_fmu_instance(fmi3_fmus["Reference"], "ref3", opener=Fmi3Instance, initialise=False)
    at_zero = open_fmu_instance(fmi3_fmus["Reference"], "ref0", opener=Fmi3Instance)
    fmi2.initialise(None, time=1.0)
    fmi3.initialise(None, time=1.0)
    assert fmi3.get("q_ref").tolist() == at_zero.get("q_ref").tolist()
    assert not np.allclose(fmi2.get("q_ref"), fmi3.get("q_ref"))
    fmi2.slave.doStep(1.0, 1e-3)
    fmi3.slave.doStep(1.0, 1e-3)
    np.testing.assert_allclose(fmi3.get("q_ref"), fmi2.get("q_ref"), rtol=1e-12)


def test_trap9_only_supported_types_and_declared_dependencies(fmi3_fmus) -> None:
    """The FMUs use only Float64, Int32 and String variables (no clocks, Float32, Binary, ...), and every
    Output declares its (empty) dependencies: no output depends directly on an input."""
    for path in fmi3_fmus.values():
        root = description(path)
        assert {v.tag for v in root.find("ModelVariables")} <= {"Float64", "Int32", "String"}
        outputs = root.findall("ModelStructure/Output")
        assert outputs and all(o.get("dependencies") == "" for o in outputs)

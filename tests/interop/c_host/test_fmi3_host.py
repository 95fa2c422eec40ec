"""The FMI 3.0 FMUs in a plain C host (interop/c_host/fmi3_host.c, dlopen with RTLD_LOCAL): pythonfmu3's
libpython trap (7), its exit-time use of freed memory, and what the build does about them."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from .conftest import extract_all

STEPS = 200


@pytest.fixture(scope="module")
def plant3(fmi3_fmus, tmp_path_factory) -> Path:
    """The FMI 3.0 Manipulator, extracted."""
    return extract_all({"Manipulator": fmi3_fmus["Manipulator"]}, tmp_path_factory.mktemp("fmi3_x"))[
        "Manipulator"
    ]


def host_args(folder: Path) -> list[str]:
    """DIR MODEL TOKEN VR COUNT STEPS of the host for the plant's q."""
    root = ElementTree.parse(folder / "modelDescription.xml").getroot()
    q = next(v for v in root.find("ModelVariables") if v.get("name") == "q")
    token = root.get("instantiationToken", "")
    return [str(folder), "Manipulator", token, q.get("valueReference", ""), "3", str(STEPS)]


def run(exe: Path, args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    """The host's completed process (text)."""
    return subprocess.run(
        [str(exe), *args], env=env, capture_output=True, text=True, timeout=300, check=False
    )


def fmpy_q(folder: Path) -> list[float]:
    """The plant's q after the same steps run through fmpy's FMU3Slave in this process."""
    from fmpy import read_model_description
    from fmpy.fmi3 import FMU3Slave

    description = read_model_description(str(folder / "modelDescription.xml"))
    q = next(v for v in description.modelVariables if v.name == "q")
    slave = FMU3Slave(
        guid=description.guid, unzipDirectory=str(folder), modelIdentifier="Manipulator", instanceName="py"
    )
    slave.instantiate()
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    for k in range(STEPS):
        slave.doStep(k * 1e-3, 1e-3)
    values = slave.getFloat64([q.valueReference], nValues=3)
    slave.terminate()
    slave.freeInstance()
    return list(values)


def test_rtld_local_host_matches_fmpy(fmi3_host, plant3, environment) -> None:
    """With PYTHONHOME and PYTHONPATH set, the RTLD_LOCAL C host runs the plant 200 steps (no torque) and
    reads the q fmpy reads after the same steps, bit for bit; it exits 0 (returning from main)."""
    result = run(fmi3_host, host_args(plant3), environment("pythonpath"))
    assert result.returncode == 0, result.stderr
    c_q = [float(v) for v in result.stdout.strip().split(",")]
    assert c_q == fmpy_q(plant3)
    assert np.all(np.isfinite(c_q))


def test_program_name_is_fixed_so_path_does_not_steer_the_interpreter(fmi3_host, plant3, environment) -> None:
    """With only the venv's bin first on PATH (enough for the FMI 2.0 FMUs), the embedded interpreter does
    not find the venv's packages (pythonfmu3 names the program ./PythonFMU): instantiation fails cleanly,
    one line naming the missing package and PYTHONHOME/PYTHONPATH, NULL, exit status 2 (no crash)."""
    result = run(fmi3_host, host_args(plant3), environment("path"))
    assert result.returncode == 2, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("Manipulator FMU:")]
    assert len(lines) == 1 and "no module named" in lines[0] and "PYTHONHOME and PYTHONPATH" in lines[0]
    assert "fmi3InstantiateCoSimulation returned NULL" in result.stderr


def test_pythonfmu3_binary_alone_cannot_be_loaded(fmi3_host, plant3, environment, tmp_path) -> None:
    """pythonfmu3's own binary (no libpython dependency) in place of the FMU's: dlopen fails."""
    import pythonfmu3

    shipped = Path(pythonfmu3.__file__).parent / "resources/binaries/x86_64-linux/libpythonfmu-export.so"
    folder = tmp_path / "Manipulator"
    shutil.copytree(plant3, folder)
    shutil.copyfile(shipped, folder / "binaries/x86_64-linux/Manipulator.so")
    result = run(fmi3_host, host_args(folder), environment("pythonpath"))
    assert result.returncode == 2 and "undefined symbol" in result.stderr


def test_without_the_global_libpython_the_import_fails(fmi3_host, plant3, environment, tmp_path) -> None:
    """The FMU's module without its first step (making libpython global): under RTLD_LOCAL, Python's
    extension modules miss libpython's symbols and instantiation fails; with RTLD_GLOBAL it works."""
    folder = tmp_path / "Manipulator"
    shutil.copytree(plant3, folder)
    module = folder / "resources" / (folder / "resources/slavemodule.txt").read_text().strip()
    script = module.with_suffix(".py")
    text = script.read_text()
    assert "\n_make_libpython_global()\n" in text
    script.write_text(text.replace("\n_make_libpython_global()\n", "\n"))
    env = environment("pythonpath")
    local = run(fmi3_host, host_args(folder), env)
    assert local.returncode == 2 and "undefined symbol" in local.stderr
    assert run(fmi3_host, [*host_args(folder), "--global"], env).returncode == 0

"""The FMI 3.0 FMUs in a plain C host (interop/c_host/fmi3_host.c, dlopen with RTLD_LOCAL): pythonfmu3's
libpython trap (7), its exit-time use of freed memory, and what the build does about them."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from .conftest import FMI_HEADERS, HOST_DIR, extract_all

STEPS = 200


@pytest.fixture(scope="module")
def fmi3_host(tmp_path_factory) -> Path:
    """interop/c_host/fmi3_host.c compiled with gcc (strict warnings) against FMPy's FMI 3.0 headers."""
    exe = tmp_path_factory.mktemp("fmi3_host") / "fmi3_host"
    command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{FMI_HEADERS}"]
    subprocess.run([*command, str(HOST_DIR / "fmi3_host.c"), "-o", str(exe), "-ldl"], check=True)
    return exe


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


def test_exit_fix_removes_pythonfmu3s_use_after_free(fmi3_host, fmi3_fmus, tmp_path) -> None:
    """valgrind on the C host (which returns from main) over a tiny pythonfmu3 FMU: with pythonfmu3's own
    finalizePythonInterpreter it reads freed memory at exit; with the build's patch (the one the six FMUs
    carry) there is no invalid access in it."""
    import contextlib
    import io

    from pythonfmu3.builder import FmuBuilder

    from ppc_cosim.cosim.build import _c_host_support, _record_libpython, patch_linux_binary
    from ppc_cosim.cosim.exit_hook import exit_hook_disabled

    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed (apt-get install valgrind)")
    support = _c_host_support()
    assert support is not None
    for path in fmi3_fmus.values():
        with zipfile.ZipFile(path) as archive:
            assert exit_hook_disabled(archive.read(f"binaries/x86_64-linux/{path.stem}.so")), path.name
    script = Path(__file__).resolve().parents[2] / "fmi3" / "fmus" / "twin.py"
    with contextlib.redirect_stdout(io.StringIO()):
        fmu = Path(FmuBuilder.build_FMU(script, dest=tmp_path / "out"))
    folder = extract_all({"Twin": fmu}, tmp_path)["Twin"]
    binary = folder / "binaries/x86_64-linux/Twin.so"
    original = binary.read_bytes()
    contents = {"Twin.so": original}
    patch_linux_binary(contents, fmu, "", support)
    token = ElementTree.parse(folder / "modelDescription.xml").getroot().get("instantiationToken", "")
    env = {"PATH": "/usr/bin:/bin", "PYTHONHOME": sys.base_prefix}
    reads = {}
    for label, data in (
        ("original", _record_libpython(original, "Twin.so", support)),
        ("patched", contents["Twin.so"]),
    ):
        binary.write_bytes(data)
        command = [
            "valgrind",
            "--error-limit=no",
            str(fmi3_host),
            str(folder),
            "Twin",
            token,
            "1",
            "1",
            "3",
            "--global",
        ]
        result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600, check=False)
        assert result.returncode == 0, result.stderr[-2000:]
        reads[label] = result.stderr.count("finalizePythonInterpreter (in ")
    assert reads["original"] > 0 and reads["patched"] == 0, reads

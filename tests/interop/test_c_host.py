"""The FMUs in a plain C host (interop/c_host/host.c): compiled with gcc and FMPy's FMI 2.0
headers, run with no LD_PRELOAD in the environment docs/other-tools.md gives, compared with the
same loop run through fmpy in this process."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from ppc_cosim.cosim.build import libpython

ROOT = Path(__file__).resolve().parents[2]
HOST_SOURCE = ROOT / "interop" / "c_host" / "host.c"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
H = 1e-3

pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="the C host test is written for Linux (dlopen, .so)"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed"),
    pytest.mark.skipif(libpython()[0] is None, reason=f"no C-host support in this build: {libpython()[1]}"),
]


def site_dirs() -> list[str]:
    """The folders that hold numpy and pinocchio (pin's module sits under cmeel.prefix)."""
    import numpy
    import pinocchio

    return [str(Path(numpy.__file__).parents[1]), str(Path(pinocchio.__file__).parents[1])]


def host_environment(recipe: str) -> dict[str, str]:
    """The environment docs/other-tools.md gives a C host; never LD_PRELOAD.

    "path": the build interpreter's bin folder (here the venv's) first on PATH, as
    `source .venv/bin/activate` does, and no PYTHONHOME/PYTHONPATH. "pythonpath": PATH with
    no Python of ours on it (/usr/bin:/bin), PYTHONHOME the build interpreter's base prefix
    and PYTHONPATH the folders of numpy and pinocchio.
    """
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    if recipe == "path":
        bin_dir = str(Path(sys.executable).parent)
        others = [p for p in env.get("PATH", "").split(os.pathsep) if p and p != bin_dir]
        env["PATH"] = os.pathsep.join([bin_dir, *others])
    else:
        env["PATH"] = "/usr/bin:/bin"
        env["PYTHONHOME"] = sys.base_prefix
        env["PYTHONPATH"] = os.pathsep.join(site_dirs())
    return env


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    """The C host, compiled with gcc against FMPy's shipped FMI 2.0 headers."""
    exe = tmp_path_factory.mktemp("c_host") / "host"
    command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{FMI_HEADERS}"]
    subprocess.run([*command, str(HOST_SOURCE), "-o", str(exe), "-ldl"], check=True)
    return exe


@pytest.fixture(scope="module")
def extracted(built_fmus, tmp_path_factory) -> dict[str, Path]:
    """Every built FMU unzipped (the host unzips nothing itself)."""
    folder = tmp_path_factory.mktemp("extracted")
    result = {}
    for name, path in built_fmus.items():
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder / name)
        result[name] = folder / name
    return result


def run_host(host: Path, args: list[str], recipe: str = "path") -> np.ndarray:
    """Run the host; its CSV (header dropped) as an array."""
    result = subprocess.run(
        [str(host), *args, "--quiet"],
        env=host_environment(recipe),
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return np.loadtxt(io.StringIO(result.stdout), delimiter=",", skiprows=1)


def test_binary_records_libpython(built_fmus, tmp_path):
    """The linux64 binary needs libpython3.X.so.1.0 and has a RUNPATH to the build interpreter's LIBDIR."""
    from ppc_cosim.cosim.build import patchelf_executable

    lib = libpython()[0]
    for name, path in built_fmus.items():
        with zipfile.ZipFile(path) as archive:
            binary = tmp_path / f"{name}.so"
            binary.write_bytes(archive.read(f"binaries/linux64/{name}.so"))
            entry = archive.read("resources/slavemodule.txt").decode()
        tool = str(patchelf_executable())
        needed = subprocess.run([tool, "--print-needed", str(binary)], capture_output=True, text=True).stdout
        rpath = subprocess.run([tool, "--print-rpath", str(binary)], capture_output=True, text=True).stdout
        assert lib.name in needed.split(), name
        assert rpath.strip() == str(lib.parent), name
        assert entry.endswith("_entry"), name


@pytest.mark.parametrize("recipe", ["path", "pythonpath"])
def test_open_loop_constant_torque_matches_fmpy(host, extracted, built_fmus, closed_loop, recipe):
    """Manipulator + Reference under a constant torque: the C host's q(t), dq(t) equal fmpy's exactly."""
    torque = {"tau[1]": 2.0, "tau[2]": -1.0, "tau[3]": 0.5}
    sets = [arg for k, v in torque.items() for arg in ("--set", f"plant.{k}={v!r}")]
    args = ["--plant", str(extracted["Manipulator"]), "--reference", str(extracted["Reference"])]
    c_rows = run_host(host, [*args, "--step", repr(H), "--stop", "0.5", *sets], recipe)
    fmus = {"plant": built_fmus["Manipulator"], "reference": built_fmus["Reference"]}
    loop = closed_loop(fmus, h=H, sets={"plant": torque})
    py_rows = loop.run(500)
    assert c_rows.shape == py_rows.shape == (501, 13)
    assert np.all(c_rows[:, 1:4] == [2.0, -1.0, 0.5])
    assert not np.allclose(c_rows[-1, 4:7], c_rows[0, 4:7])  # the robot moved
    np.testing.assert_array_equal(c_rows, py_rows)


@pytest.mark.parametrize("controller", ["PPC_STSMC", "SMC"])
def test_closed_loop_matches_fmpy(host, extracted, built_fmus, closed_loop, controller):
    """Manipulator + Reference + a controller for 2 s: the C host's rows equal the fmpy loop's bit for bit."""
    if controller not in built_fmus:
        pytest.skip(f"{controller} is not built")
    args = ["--plant", str(extracted["Manipulator"]), "--reference", str(extracted["Reference"])]
    args += ["--controller", str(extracted[controller]), "--step", repr(H), "--stop", "2.0"]
    c_rows = run_host(host, args)
    fmus = {"plant": "Manipulator", "reference": "Reference", "controller": controller}
    py_rows = closed_loop({role: built_fmus[name] for role, name in fmus.items()}, h=H).run(2000)
    assert c_rows.shape == py_rows.shape == (2001, 13)
    assert np.any(c_rows[1:, 1:4] != 0.0)  # the controller acted
    np.testing.assert_array_equal(c_rows, py_rows)


def test_host_reports_a_missing_environment(host, extracted):
    """Without numpy and pinocchio on its path the host fails cleanly with the FMU's import error."""
    env = host_environment("pythonpath")
    env["PYTHONPATH"] = ""  # the bare base interpreter: its own site-packages only
    env["PYTHONNOUSERSITE"] = "1"
    result = subprocess.run(
        [str(host), "--plant", str(extracted["Manipulator"]), "--stop", "0.01"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    if result.returncode == 0:
        pytest.skip("the base interpreter itself has numpy and pinocchio: nothing to show")
    assert result.returncode == 2
    assert "fmi2Instantiate failed" in result.stderr
    assert "ModuleNotFoundError" in result.stderr or "ImportError" in result.stderr

"""The FMUs in the plain C host (interop/c_host/host.c): compiled with gcc and FMPy's FMI 2.0
headers (conftest.py), run with no LD_PRELOAD in the environments docs/other-tools.md gives,
compared with the same loop run through fmpy in this process."""

from __future__ import annotations

import subprocess
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ppc_cosim.cosim.build import libpython

H = 1e-3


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
def test_open_loop_constant_torque_matches_fmpy(
    c_hosts, extracted, built_fmus, closed_loop, run_host, recipe
):
    """Manipulator + Reference under a constant torque: the C host's q(t), dq(t) equal fmpy's exactly."""
    torque = {"tau[1]": 2.0, "tau[2]": -1.0, "tau[3]": 0.5}
    sets = [arg for k, v in torque.items() for arg in ("--set", f"plant.{k}={v!r}")]
    args = ["--plant", str(extracted["Manipulator"]), "--reference", str(extracted["Reference"])]
    c_rows = run_host(c_hosts["host"], [*args, "--step", repr(H), "--stop", "0.5", *sets], recipe)
    fmus = {"plant": built_fmus["Manipulator"], "reference": built_fmus["Reference"]}
    loop = closed_loop(fmus, h=H, sets={"plant": torque})
    py_rows = loop.run(500)
    assert c_rows.shape == py_rows.shape == (501, 13)
    assert np.all(c_rows[:, 1:4] == [2.0, -1.0, 0.5])
    assert not np.allclose(c_rows[-1, 4:7], c_rows[0, 4:7])  # the robot moved
    np.testing.assert_array_equal(c_rows, py_rows)


@pytest.mark.parametrize("controller", ["PPC_STSMC", "SMC"])
def test_closed_loop_matches_fmpy(c_hosts, extracted, built_fmus, closed_loop, run_host, controller):
    """Manipulator + Reference + a controller for 2 s: the C host's rows equal the fmpy loop's bit for bit."""
    if controller not in built_fmus:
        pytest.skip(f"{controller} is not built")
    args = ["--plant", str(extracted["Manipulator"]), "--reference", str(extracted["Reference"])]
    args += ["--controller", str(extracted[controller]), "--step", repr(H), "--stop", "2.0"]
    c_rows = run_host(c_hosts["host"], args)
    fmus = {"plant": "Manipulator", "reference": "Reference", "controller": controller}
    py_rows = closed_loop({role: built_fmus[name] for role, name in fmus.items()}, h=H).run(2000)
    assert c_rows.shape == py_rows.shape == (2001, 13)
    assert np.any(c_rows[1:, 1:4] != 0.0)  # the controller acted
    np.testing.assert_array_equal(c_rows, py_rows)


def pinned_pin() -> str:
    """The pin requirement pyproject.toml pins (e.g. pin==4.1.0)."""
    project = tomllib.loads((Path(__file__).resolve().parents[3] / "pyproject.toml").read_text())
    return next(r for r in project["project"]["dependencies"] if r.startswith("pin=="))


@pytest.mark.parametrize("logging", ["on", "off"])
def test_missing_packages_give_one_line_and_a_clean_exit(
    c_hosts, extracted, bare_python_home, environment, launcher, logging
):
    """In a CPython with nothing but its standard library the plant cannot import numpy: whatever
    loggingOn says, its FMU writes one stderr line naming numpy and both fixes, and the host exits 2."""
    args = ["--plant", str(extracted["Manipulator"]), "--stop", "0.01"]
    args += ["--logging-off"] if logging == "off" else []
    result = launcher(c_hosts["host"], args, environment("bare", bare_python_home), timeout=60)
    assert result.returncode == 2, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("Manipulator FMU:")]
    assert len(lines) == 1, result.stderr
    assert "no module named 'numpy'" in lines[0]
    assert f"pip install numpy {pinned_pin()}" in lines[0]
    assert "ppc-cosim build --portable" in lines[0]
    logged = [line for line in result.stderr.splitlines() if line.startswith("[plant]")]
    assert len(logged) == (1 if logging == "on" else 0), result.stderr
    assert result.stderr.count(lines[0]) == (2 if logging == "on" else 1)  # the logger has it too
    assert "host: fmi2Instantiate failed for: plant" in result.stderr

"""Portable FMUs (ppc-cosim build --portable): numpy, pin and its libraries vendored, so that a host
needs only CPython 3.11; in the C host with nothing but PATH and PYTHONHOME, in a bare Python host
(ctypes, no site-packages), in a Python host with its own numpy, and in the wrong Python."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

CTYPES_HOST = r"""
import ctypes, json, sys
folder, model, guid = sys.argv[1:4]
lib = ctypes.CDLL(f"{folder}/binaries/linux64/{model}.so")
TEXT = ctypes.c_char_p
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, TEXT, ctypes.c_int, TEXT, TEXT)
class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                ("step_finished", ctypes.c_void_p), ("environment", ctypes.c_void_p)]
libc = ctypes.CDLL(None)
callbacks = Callbacks(LOGGER(lambda *args: None), ctypes.cast(libc.calloc, ctypes.c_void_p),
                      ctypes.cast(libc.free, ctypes.c_void_p), None, None)
lib.fmi2Instantiate.restype = ctypes.c_void_p
component = lib.fmi2Instantiate(model.encode(), 1, guid.encode(), f"file://{folder}/resources".encode(),
                                ctypes.byref(callbacks), 0, 0)
if not component:
    sys.exit(2)
c = ctypes.c_void_p(component)
assert lib.fmi2SetupExperiment(c, 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == 0
assert lib.fmi2EnterInitializationMode(c) <= 1 and lib.fmi2ExitInitializationMode(c) <= 1
assert lib.fmi2DoStep(c, ctypes.c_double(0.0), ctypes.c_double(1e-3), 1) <= 1
maps = sorted({line.split(None, 5)[-1].strip() for line in open("/proc/self/maps") if "/" in line})
print(json.dumps({"maps": maps, "numpy": sys.modules["numpy"].__file__}))
lib.fmi2Terminate(c)
lib.fmi2FreeInstance(c)
"""
"""``python -c CTYPES_HOST FOLDER MODEL GUID``: instantiate, initialise, one step; print the mapped files."""

VENDORED = "resources/site-packages/"


def archive_text(path: Path, name: str) -> str:
    """One text member of a zip archive."""
    with zipfile.ZipFile(path) as archive:
        return archive.read(name).decode()


def ctypes_run(python: str, folder: Path, *flags: str) -> subprocess.CompletedProcess:
    """The FMU extracted in ``folder`` in a Python host made of ``python`` and ctypes (loggingOn false)."""
    model = folder.name
    guid = read_model_description(str(folder / "modelDescription.xml")).guid
    command = [python, *flags, "-c", CTYPES_HOST, str(folder), model, guid]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize("home", ["bare", "base"])
def test_portable_loop_needs_only_cpython_and_matches_the_regular_fmus(
    c_hosts, extracted, portable_extracted, closed_loop_args, run_host, bare_python_home, home
):
    """Plant + reference + PPC_STSMC, portable, for 2 s in the C host with an environment of PATH and
    PYTHONHOME only (a CPython without site-packages, or the build's base interpreter): the rows equal
    the regular FMUs' bit for bit."""
    args = ["--stop", "2.0", "--logging-off"]
    portable = run_host(
        c_hosts["host"],
        [*closed_loop_args(portable_extracted), *args],
        "bare",
        bare_python_home if home == "bare" else None,
    )
    regular = run_host(c_hosts["host"], [*closed_loop_args(extracted), *args], "path")
    assert portable.shape == (2001, 13)
    assert np.any(portable[1:, 1:4] != 0.0)  # the controller acted
    np.testing.assert_array_equal(portable, regular)


def test_portable_fmus_carry_their_packages_and_no_headers(portable_fmus):
    """Each portable FMU holds numpy and pinocchio under resources/site-packages with their licences and
    a manifest (what was taken, what the system must provide: libgomp for pinocchio), two sys.path
    entries, no header, test or cache file, and stays under 50 MB."""
    for name, path in portable_fmus.items():
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            entry = archive.read("resources/slavemodule.txt").decode()
            text = archive.read(f"resources/{entry}.py").decode()
        vendored = [n.removeprefix(VENDORED) for n in names if n.startswith(VENDORED)]
        assert "numpy/__init__.py" in vendored, name
        assert "cmeel.prefix/lib/python3.11/site-packages/pinocchio/__init__.py" in vendored, name
        assert any(re.fullmatch(r"numpy-[\d.]+\.dist-info/licenses/LICENSE\.txt", n) for n in vendored), name
        assert not [n for n in vendored if n.endswith((".h", ".hpp", ".pyc", ".a"))], name
        assert not [n for n in vendored if "/tests/" in n or "__pycache__" in n], name
        assert "VENDORED = ('', 'cmeel.prefix/lib/python3.11/site-packages')" in text, name
        manifest = archive_text(path, f"{VENDORED}VENDORED.txt")
        assert (
            f"  numpy {np.__version__}\n" in manifest and f"  pin {metadata.version('pin')}\n" in manifest
        ), name
        assert "  libgomp.so.1\n" in manifest.split("Needed from the host's system")[1], name
        assert path.stat().st_size < 50e6, (name, path.stat().st_size)


def test_portable_fmu_in_a_bare_python_host_loads_exactly_its_libraries(portable_extracted):
    """In a Python host without site-packages (-I -S, ctypes) each portable FMU imports its own numpy, and
    the shared libraries it carries beside its packages (numpy.libs, cmeel.prefix/lib) are exactly the
    ones the process maps: none is carried for nothing, none comes from elsewhere."""
    for name, folder in portable_extracted.items():
        result = ctypes_run(sys.executable, folder, "-I", "-S")
        assert result.returncode == 0, result.stderr
        report = json.loads(result.stdout)
        root = folder / "resources" / "site-packages"
        assert Path(report["numpy"]).is_relative_to(root), name
        carried = {p for p in (root / "numpy.libs").iterdir()} | set(
            (root / "cmeel.prefix" / "lib").glob("*.so*")
        )
        mapped = {Path(p) for p in report["maps"] if Path(p).is_relative_to(root)}
        assert carried == {
            p for p in mapped if p.parent in (root / "numpy.libs", root / "cmeel.prefix" / "lib")
        }


def numpy_requirement() -> str:
    """The oldest numpy the vendored distributions declare (cmeel-boost's Requires-Dist: numpy>=2.0)."""
    requirements = [r for d in ("cmeel-boost", "pin", "eigenpy") for r in (metadata.requires(d) or [])]
    bounds = [re.search(r"numpy\s*>=\s*([\d.]+)", r) for r in requirements if r.startswith("numpy")]
    return max((b[1] for b in bounds if b), key=lambda v: tuple(map(int, v.split("."))))


PYTHON_HOST = r"""
import sys
import numpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
numpy.__version__ = sys.argv[2] or numpy.__version__  # a stand-in for an older numpy
md = read_model_description(sys.argv[1])
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1]),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="controller")
slave.instantiate(loggingOn=False)
print(sys.modules["numpy"].__file__ == numpy.__file__)
slave.terminate()
slave.freeInstance()
"""


@pytest.mark.parametrize("version", ["", "1.26.4"])
def test_python_host_with_an_older_numpy_is_told_in_one_line(portable_fmus, version):
    """In a Python host the host's numpy is the one used; one older than the vendored packages require
    gets one line on stderr saying so (and the fix), the host's own version none."""
    command = [sys.executable, "-W", "ignore", "-c", PYTHON_HOST, str(portable_fmus["PPC_STSMC"]), version]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "True"
    lines = [line for line in result.stderr.splitlines() if line.startswith("PPC_STSMC FMU:")]
    if not version:
        assert lines == []
        return
    assert len(lines) == 1, result.stderr
    assert f"the host's numpy {version}" in lines[0]
    assert f"older than numpy {numpy_requirement()}" in lines[0]
    assert f"pip install 'numpy>={numpy_requirement()}'" in lines[0]


def other_cpython() -> str | None:
    """A CPython 3.1x that is not 3.11 and runs: on PATH, or beside the build's base interpreter (pyenv)."""
    candidates = [shutil.which(f"python3.{minor}") for minor in (12, 13, 10)]
    candidates += sorted(str(p) for p in Path(sys.base_prefix).parent.glob("3.1[023]*/bin/python3.1[023]"))
    for candidate in filter(None, candidates):
        probe = [candidate, "-I", "-c", "import sys; print(sys.version_info[:2] != (3, 11))"]
        result = subprocess.run(probe, capture_output=True, text=True, timeout=60, check=False)
        if result.returncode == 0 and result.stdout.strip() == "True":
            return candidate
    return None


def test_wrong_python_is_named_in_one_line(portable_extracted):
    """A portable FMU in a host of another CPython (ctypes) fails with one line naming both Pythons."""
    python = other_cpython()
    if python is None:
        pytest.skip("no CPython other than 3.11 on this machine to stand for the wrong Python")
    result = ctypes_run(python, portable_extracted["PPC_STSMC"], "-I")
    assert result.returncode == 2, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("PPC_STSMC FMU:")]
    assert len(lines) == 1, result.stderr
    assert re.search(r"in CPython 3\.1[023]\.\d+ ", lines[0]), lines[0]
    assert "fix: run it with CPython 3.11, the Python it was built with" in lines[0]

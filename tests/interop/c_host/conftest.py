"""Fixtures of the C host tests: the two hosts compiled, FMUs extracted, the environments they run in.

The hosts (interop/c_host: host.c, threaded_host.c, fmu_host.c) are compiled with gcc
against FMPy's FMI 2.0 headers; they unzip nothing, so the FMUs are extracted here. The
environments follow docs/other-tools.md and never set LD_PRELOAD.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path

import fmpy
import numpy as np
import pytest

from ppc_cosim.cosim.build import libpython

ROOT = Path(__file__).resolve().parents[3]
HOST_DIR = ROOT / "interop" / "c_host"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
PORTABLE = ("Manipulator", "Reference", "PPC_STSMC")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Skip this folder's tests where the C hosts cannot run (not Linux, no gcc, no shared libpython)."""
    reasons = [
        (sys.platform != "linux", "the C hosts are written for Linux (dlopen, .so)"),
        (shutil.which("gcc") is None, "gcc is not installed"),
        (libpython()[0] is None, f"no C-host support in this build: {libpython()[1]}"),
    ]
    marks = [pytest.mark.skip(reason=reason) for failing, reason in reasons if failing]
    for item in items:
        if marks and Path(str(item.path)).is_relative_to(Path(__file__).parent):
            for mark in marks:
                item.add_marker(mark)


def compile_host(source: str, exe: Path) -> Path:
    """Compile interop/c_host/<source> with fmu_host.c (strict warnings) into ``exe``."""
    command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pthread", f"-I{FMI_HEADERS}"]
    sources = [str(HOST_DIR / source), str(HOST_DIR / "fmu_host.c")]
    subprocess.run([*command, *sources, "-o", str(exe), "-ldl"], check=True)
    return exe


@pytest.fixture(scope="session")
def c_hosts(tmp_path_factory) -> dict[str, Path]:
    """{"host": the sequential host, "threaded": the host with one worker thread per FMU}."""
    folder = tmp_path_factory.mktemp("c_hosts")
    return {
        "host": compile_host("host.c", folder / "host"),
        "threaded": compile_host("threaded_host.c", folder / "threaded_host"),
    }


def extract_all(fmus: dict[str, Path], folder: Path) -> dict[str, Path]:
    """Every FMU unzipped into folder/<name> (the hosts unzip nothing themselves)."""
    for name, path in fmus.items():
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder / name)
    return {name: folder / name for name in fmus}


@pytest.fixture(scope="session")
def extracted(built_fmus, tmp_path_factory) -> dict[str, Path]:
    """Every regular FMU of the session, extracted."""
    return extract_all(built_fmus, tmp_path_factory.mktemp("extracted"))


@pytest.fixture(scope="session")
def portable_fmus(tmp_path_factory) -> dict[str, Path]:
    """Plant, reference and PPC_STSMC built with ``portable=True`` (numpy and pin vendored)."""
    from ppc_cosim.cosim.build import build_fmus

    paths = build_fmus(tmp_path_factory.mktemp("portable"), names=list(PORTABLE), portable=True)
    return {path.stem: path for path in paths}


@pytest.fixture(scope="session")
def portable_extracted(portable_fmus, tmp_path_factory) -> dict[str, Path]:
    """The portable FMUs, extracted."""
    return extract_all(portable_fmus, tmp_path_factory.mktemp("portable_extracted"))


@pytest.fixture(scope="session")
def bare_python_home(tmp_path_factory) -> Path:
    """A PYTHONHOME with the build interpreter's standard library and an empty site-packages.

    It stands for a machine with nothing but CPython 3.11: every entry of the base
    interpreter's lib/python3.X is linked except site-packages (numpy, pin, whatever was
    installed there), which is an empty folder.
    """
    stdlib = Path(os.__file__).parent
    home = tmp_path_factory.mktemp("bare_home")
    target = home / "lib" / stdlib.name
    target.mkdir(parents=True)
    for entry in stdlib.iterdir():
        if entry.name != "site-packages":
            (target / entry.name).symlink_to(entry)
    (target / "site-packages").mkdir()
    return home


def site_dirs() -> list[str]:
    """The folders that hold numpy and pinocchio (pin's module sits under cmeel.prefix)."""
    import numpy
    import pinocchio

    return [str(Path(numpy.__file__).parents[1]), str(Path(pinocchio.__file__).parents[1])]


def host_environment(recipe: str, home: Path | None = None) -> dict[str, str]:
    """The environment docs/other-tools.md gives a C host; never LD_PRELOAD.

    "path": the build interpreter's bin folder (here the venv's) first on PATH, as
    `source .venv/bin/activate` does, and no PYTHONHOME/PYTHONPATH. "pythonpath": PATH with
    no Python of ours on it (/usr/bin:/bin), PYTHONHOME the build interpreter's base prefix
    and PYTHONPATH the folders of numpy and pinocchio. "bare": nothing but
    PATH=/usr/bin:/bin and PYTHONHOME ``home`` (a bare CPython, or the base prefix).
    """
    if recipe == "bare":
        return {"PATH": "/usr/bin:/bin", "PYTHONHOME": str(home or sys.base_prefix)}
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


def launch(
    exe: Path, args: list[str], env: dict[str, str], timeout: float = 180
) -> subprocess.CompletedProcess:
    """Run a host with ``--quiet``; its completed process (stdout, stderr as text)."""
    return subprocess.run(
        [str(exe), *args, "--quiet"], env=env, capture_output=True, text=True, timeout=timeout, check=False
    )


@pytest.fixture
def run_host() -> Callable[..., np.ndarray]:
    """run_host(exe, args, recipe="path", home=None) -> the host's CSV rows (no header); asserts exit 0."""

    def run(exe: Path, args: list[str], recipe: str = "path", home: Path | None = None) -> np.ndarray:
        result = launch(exe, args, host_environment(recipe, home))
        assert result.returncode == 0, result.stderr
        return np.loadtxt(io.StringIO(result.stdout), delimiter=",", skiprows=1)

    return run


@pytest.fixture
def environment() -> Callable[..., dict[str, str]]:
    """environment(recipe, home=None): :func:`host_environment`, for tests that run hosts themselves."""
    return host_environment


@pytest.fixture
def launcher() -> Callable[..., subprocess.CompletedProcess]:
    """launcher(exe, args, env, timeout=180): :func:`launch`."""
    return launch


def loop_args(fmus: dict[str, Path], controller: str | None = "PPC_STSMC") -> list[str]:
    """--plant, --reference (and --controller) of a run over extracted FMUs."""
    args = ["--plant", str(fmus["Manipulator"]), "--reference", str(fmus["Reference"])]
    return [*args, "--controller", str(fmus[controller])] if controller else args


@pytest.fixture
def closed_loop_args() -> Callable[..., list[str]]:
    """closed_loop_args(fmus, controller="PPC_STSMC"): :func:`loop_args`."""
    return loop_args


@pytest.fixture(scope="session")
def fmi3_host(tmp_path_factory) -> Path:
    """interop/c_host/fmi3_host.c compiled with gcc (strict warnings) against FMPy's FMI 3.0 headers."""
    exe = tmp_path_factory.mktemp("fmi3_host") / "fmi3_host"
    command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{FMI_HEADERS}"]
    subprocess.run([*command, str(HOST_DIR / "fmi3_host.c"), "-o", str(exe), "-ldl"], check=True)
    return exe

"""The wheel, installed in a fresh virtual environment outside the repository, works from an empty folder.

Run by ``make check-wheel`` (and by CI's .ci/run), not by the default pytest run: pytest collects
this file only when it is named on the command line (its name does not match test_*.py). It takes
a minute or two: it builds the wheel (``pip wheel --no-deps``, with pip's build isolation, so
setuptools comes from the package index or pip's cache), installs it with ``pip install --no-deps``
into a new virtual environment made from the base interpreter, builds the six FMUs and runs
``ppc-cosim paper --stop 2`` there. It never skips: whatever it cannot do fails.

The dependencies (numpy, pinocchio, fmpy, pythonfmu, ...) are not installed again: a .pth file in
the new environment lists the dependency folders of the interpreter running this test (its own
virtual environment's site-packages and pinocchio's cmeel prefix). A .pth line only appends a
folder to sys.path, so the .pth files in those folders are not executed: in particular an editable
install of this repository there (a meta-path finder started by a .pth) stays inactive, and
ppc_cosim can only come from the wheel; the first test proves it.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"
REFERENCE_RESULTS = REPO / "tests" / "reference_results"
CONTROLLERS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]
FMUS = ["Manipulator", "Reference", *CONTROLLERS]
STOP, STEP = 2.0, 0.001  # s: `paper --stop 2`, and the paper scenarios' communication step
RTOL = 1e-9  # tests/fmi/test_reference_results.py: the same FMUs, the same loop, the same criterion


def clean_env(venv: Path | None = None) -> dict[str, str]:
    """The environment without anything that points Python at the repository (PYTHONPATH, a venv)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    if venv is not None:
        env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return env


def call(
    args: Sequence[str | Path], cwd: Path, env: dict[str, str], status: int = 0
) -> subprocess.CompletedProcess[str]:
    """Run a command, its output captured; fail the test, with the output, unless it exits status."""
    done = subprocess.run(
        [str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=900
    )
    if done.returncode != status:
        command = " ".join(map(str, args))
        pytest.fail(f"{command} exited {done.returncode}, expected {status}:\n{done.stdout}\n{done.stderr}")
    return done


def source_files() -> list[str]:
    """The repository's files as git lists them (tracked and new, not ignored), relative to REPO."""
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.fail(f"{REPO} is not a git checkout: the wheel is built from git's list of files")
    listed = call(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], REPO, clean_env())
    return [name for name in listed.stdout.split("\0") if name and (REPO / name).is_file()]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel built from a copy of the repository's files (a stale build/ folder cannot leak in)."""
    tree = tmp_path_factory.mktemp("source") / "ppc-cosim"
    for name in source_files():
        (tree / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, tree / name)
    out = tmp_path_factory.mktemp("wheel")
    call([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", out, tree], out, clean_env())
    (built,) = out.glob("ppc_cosim-*.whl")
    return built


def dependency_folders() -> list[str]:
    """The sys.path folders of this test's interpreter inside its environment (not the base stdlib)."""
    code = "import sys; print('\\n'.join(p for p in sys.path if p.startswith(sys.prefix)))"
    if sys.prefix == sys.base_prefix:
        pytest.fail(f"{sys.executable} is not a virtual environment: run make check-wheel")
    listed = call([sys.executable, "-c", code], Path(sys.prefix), clean_env())
    return [p for p in listed.stdout.splitlines() if p]


@pytest.fixture(scope="module")
def venv(tmp_path_factory: pytest.TempPathFactory, wheel: Path) -> Path:
    """A new virtual environment with the wheel installed, then the dependencies made visible."""
    root = tmp_path_factory.mktemp("venv") / "env"
    env = clean_env()
    call([sys.executable, "-m", "venv", "--without-pip", root], root.parent, env)
    python = root / "bin" / "python"
    # Installed before the .pth exists, so pip sees a clean environment (no other ppc-cosim).
    call(
        [sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--quiet", wheel], root, env
    )
    site = call([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], root, env)
    Path(site.stdout.strip(), "_dependencies.pth").write_text("\n".join(dependency_folders()) + "\n")
    patchelf = Path(sys.prefix) / "bin" / "patchelf"  # the program of the patchelf wheel, a dependency
    if patchelf.is_file():
        (root / "bin" / "patchelf").symlink_to(patchelf)
    return root


def ppc_cosim(venv: Path, cwd: Path, *args: str, status: int = 0) -> subprocess.CompletedProcess[str]:
    """Run the new environment's ppc-cosim script in ``cwd``; it must exit ``status``."""
    return call([venv / "bin" / "ppc-cosim", *args], cwd, clean_env(venv), status)


def empty_folder(tmp_path: Path) -> Path:
    """A new empty folder under the test's temporary folder (outside the repository)."""
    folder = tmp_path / "empty"
    folder.mkdir()
    return folder


def test_ppc_cosim_is_imported_from_the_new_environment(venv, tmp_path):
    """ppc_cosim, plant_fmu, controller_fmu and the ppc-cosim distribution all come from the new venv."""
    code = (
        "import importlib.metadata as m, ppc_cosim, plant_fmu, controller_fmu;"
        "print(ppc_cosim.__file__); print(plant_fmu.__file__); print(controller_fmu.__file__);"
        "print(m.distribution('ppc-cosim').locate_file('ppc_cosim'))"
    )
    done = call([venv / "bin" / "python", "-c", code], empty_folder(tmp_path), clean_env(venv))
    for line in done.stdout.splitlines():
        assert Path(line).resolve().is_relative_to(venv.resolve()), line
        assert not Path(line).resolve().is_relative_to(REPO), line


def test_wheel_holds_every_module_scenario_robot_and_the_licence(wheel):
    """Every .py of the three packages, scenarios/*.toml, the URDFs and LICENSE are in the wheel."""
    files = source_files()
    expected = {
        f[len("src/") :] for f in files if f.startswith("src/ppc_cosim/") and f.endswith((".py", ".urdf"))
    }
    expected |= {f for f in files if f.startswith(("plant_fmu/", "controller_fmu/")) and f.endswith(".py")}
    expected |= {f"ppc_cosim/scenarios/{Path(f).name}" for f in files if f.startswith("scenarios/")}
    names = set(zipfile.ZipFile(wheel).namelist())
    assert expected - names == set()
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert not [f for f in files if f.startswith("src/ppc_cosim/scenarios/")], "no copy committed in git"


def test_version_is_the_wheels_and_the_citations(venv, wheel, tmp_path):
    """--version prints the version in the wheel's file name (setuptools wrote it), also CITATION.cff's."""
    version = wheel.name.split("-")[1]
    assert ppc_cosim(venv, empty_folder(tmp_path), "--version").stdout == f"ppc-cosim {version}\n"
    cited = re.findall(r"^version: (\S+)$", (REPO / "CITATION.cff").read_text(encoding="utf-8"), re.M)
    assert cited == [version]


def test_init_copies_the_repository_scenarios_and_overwrites_nothing(venv, tmp_path):
    """init DIR writes the repository's scenarios/*.toml byte for byte; a second init exits 1, one line."""
    cwd = empty_folder(tmp_path)
    ppc_cosim(venv, cwd, "init", "scenarios")
    expected = sorted(p.name for p in SCENARIOS.glob("*.toml"))
    assert sorted(p.name for p in (cwd / "scenarios").iterdir()) == expected
    for name in expected:
        assert (cwd / "scenarios" / name).read_bytes() == (SCENARIOS / name).read_bytes(), name
    again = ppc_cosim(venv, cwd, "init", "scenarios", status=1)
    assert again.stderr.count("\n") == 1 and "overwrites nothing" in again.stderr


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """The header and the rows of a CSV of floats."""
    lines = path.read_text(encoding="utf-8").splitlines()
    return lines[0].split(","), np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


def test_paper_runs_from_an_empty_folder(venv, tmp_path):
    """paper --stop 2 in an empty folder builds the six FMUs into ./fmus and writes both scenarios' runs.

    The RK4 runs' torques over 0-0.2 s are the committed reference results' (tests/reference_results,
    the same loop with the plant's default RK4), so the installed FMUs compute what the repository's do.
    """
    cwd = empty_folder(tmp_path)
    done = ppc_cosim(venv, cwd, "paper", "--stop", str(STOP))
    assert f"building missing FMUs {', '.join(FMUS)} into {cwd / 'fmus'}" in done.stderr
    assert sorted(p.name for p in (cwd / "fmus").iterdir()) == sorted(f"{n}.fmu" for n in FMUS)
    steps = round(STOP / STEP)
    for folder in (cwd / "results" / "paper", cwd / "results" / "paper" / "rk4"):
        for name in CONTROLLERS:
            _, rows = read_csv(folder / f"{name}.csv")
            np.testing.assert_allclose(rows[:, 0], np.arange(steps + 1) * STEP, rtol=0, atol=1e-12)
    for name in CONTROLLERS:
        header, rows = read_csv(cwd / "results" / "paper" / "rk4" / f"{name}.csv")
        ref_header, reference = read_csv(REFERENCE_RESULTS / f"{name}.csv")
        columns = [f"tau[{i}]" for i in (1, 2, 3)]
        expected = reference[:, [ref_header.index(c) for c in columns]]
        actual = rows[: len(reference), [header.index(f"controller.{c}") for c in columns]]
        worst = np.max(np.abs(actual - expected) / np.max(np.abs(expected), axis=0))
        assert worst <= RTOL, (name, worst)

"""Property (issue 12): any mutation of a shipped scenario file (scenarios/*.toml) ends ``ppc-cosim run``
with exit 0 or 1, never a signal or a traceback; a failure's last line names the file; nothing is
written outside --out.

A mutation is one to three edits of the parsed file, each dropping a key (or a list item) or replacing
a value by another type, NaN, an infinity, a huge or negative number, an odd string or a path (into a
canary folder, through ``..`` or absolute), written back with the package's TOML writer. Every edited
file is run with ``--stop 0.01`` (10 steps) in-process through :func:`ppc_cosim.cli.main`; a file with
a ``[sweep]`` is also planned with :func:`plan_sweep`. To keep each run short the controller list is cut
to its first two FMUs before the edits (still one run per FMU, run_start included). The mutations that
broke the property before issue 12's fixes (KNOWN) run first, as explicit examples.

Budget: ``max_examples`` = 40 generated in-process examples, plus the 4 KNOWN (one refused at load
takes milliseconds, one that runs opens 2 x 3 FMUs: up to about 0.8 s), and 3 in a subprocess (1 to 4 s
each, for the signal check): about 6 s and 3 s on a 2-core machine. PPC_COSIM_PROPERTY_EXAMPLES sets
more. Derandomised (the same examples on every run), no deadline, no example database (nothing is
written into the working tree).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from ppc_cosim.cli import main
from ppc_cosim.cosim.scenario import load_scenario, plan_sweep
from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.errors import PpcCosimError

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))
EXAMPLES = int(os.environ.get("PPC_COSIM_PROPERTY_EXAMPLES", "40"))
SUBPROCESS_EXAMPLES = 3
Location = tuple[Any, ...]
Mutation = tuple[str, tuple[tuple[str, Location, Any], ...]]
"""(shipped scenario file name, edits): each edit is ("drop" | "replace", location, value)."""

NUMBERS = [
    float("nan"),
    float("inf"),
    float("-inf"),
    1e308,
    -1e308,
    5e-324,
    -1.0,
    0.0,
    0,
    -1,
    2**31,
    -(2**31) - 1,
    2**63 - 1,
    -(2**63),
    10**30,
]
"""Huge, tiny, negative and non-finite numbers (no valid-but-slow values: no substeps = 10**6)."""
OTHER_TYPES = [True, False, "", "x", [], [1.0], [[1.0]], ["a", "b"], {}, {"a": 1}]
ODD_STRINGS = [
    "plant\n",
    "a b",
    "é",
    "\x00",
    "\x7f",
    "x" * 1000,
    "rms_ee",
    "point",
    "gauss-seidel",
    "plant.q",
    "plant.",
    ".q",
    "*",
]
PATHS = [
    "{root}/canary/victim",
    "{root}/canary/victim.fmu",
    "../canary/victim",
    "../../canary/victim",
    "/dev/null",
    "/",
    ".",
    "..",
    "{root}/loop",
    "{root}/fmus",
    "../fmus/SMC.fmu",
]
"""Paths into the example's canary folder, through .., absolute, a symbolic link loop, an FMU ({root}:
the example's sandbox folder)."""


def locations(data: Any, prefix: Location = ()) -> Iterator[Location]:
    """Every key of every table and every item of every list of ``data``, depth first."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        yield (*prefix, key)
        yield from locations(value, (*prefix, key))


def value_at(data: dict, location: Location) -> Any:
    """The value at ``location``."""
    for key in location:
        data = data[key]
    return data


def apply_edit(data: dict, location: Location, edit: str, value: Any) -> None:
    """Drop the key or item at ``location`` (edit "drop"), or replace its value by ``value``."""
    parent = data
    for key in location[:-1]:
        parent = parent[key]
    if edit == "drop":
        del parent[location[-1]]
    else:
        parent[location[-1]] = value


def replacement(current: Any) -> st.SearchStrategy[Any]:
    """A value replacing ``current``: half the time of its own kind (a number for a number, an odd string
    or a path for a string), else anything: a number, another type, an odd string or a path."""
    anything = st.sampled_from(NUMBERS + OTHER_TYPES + ODD_STRINGS + PATHS)
    if isinstance(current, str):
        return st.one_of(st.sampled_from(ODD_STRINGS + PATHS), anything)
    if isinstance(current, int | float) and not isinstance(current, bool):
        return st.one_of(st.sampled_from(NUMBERS), anything)
    return anything


@contextlib.contextmanager
def sandbox(fmu_dir: Path) -> Iterator[Path]:
    """A folder with scenarios/, fmus/ (links to the built FMUs), canary/victim*, a link loop, work/."""
    with tempfile.TemporaryDirectory(prefix="ppc_property_") as name:
        root = Path(name).resolve()
        for folder in ("scenarios", "fmus", "canary", "work"):
            (root / folder).mkdir()
        for fmu in fmu_dir.glob("*.fmu"):
            (root / "fmus" / fmu.name).symlink_to(fmu)
        for victim in ("victim", "victim.csv", "victim.fmu"):
            (root / "canary" / victim).write_text("precious\n", encoding="utf-8")
        (root / "loop").symlink_to(root / "loop2")
        (root / "loop2").symlink_to(root / "loop")
        yield root


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    """{relative path: (size, mtime in ns)} of every file and link under ``root`` (links not followed)."""
    files = {}
    for folder, dirs, names in os.walk(root):
        for name in names + [d for d in dirs if Path(folder, d).is_symlink()]:
            path = Path(folder, name)
            info = path.lstat()
            files[str(path.relative_to(root))] = (info.st_size, info.st_mtime_ns)
    return files


def shipped(name: str) -> dict:
    """The shipped scenario ``name`` parsed, its controller list cut to its first two FMUs."""
    data = tomllib.loads((ROOT / "scenarios" / name).read_text(encoding="utf-8"))
    data["instances"]["controller"]["fmu"] = data["instances"]["controller"]["fmu"][:2]
    return data


@st.composite
def mutations(draw: st.DrawFn) -> Mutation:
    """(shipped file name, one to three edits (edit, location, value)); a path value holds {root}."""
    name = draw(st.sampled_from([path.name for path in SHIPPED]))
    data = shipped(name)
    edits = []
    for _ in range(draw(st.integers(1, 3))):
        if not data:
            break
        top = draw(st.sampled_from(sorted(data)))  # a table first: the connections do not swamp the rest
        location = draw(st.sampled_from([(top,), *locations(data[top], (top,))]))
        edit = draw(st.sampled_from(["drop", "replace"]))
        value = draw(replacement(value_at(data, location))) if edit == "replace" else None
        apply_edit(data, location, edit, value)
        edits.append((edit, location, value))
    return name, tuple(edits)


def write_mutated(root: Path, mutation: Mutation) -> Path:
    """The mutated file in ROOT/scenarios (its {root} replaced by ``root``)."""
    name, edits = mutation
    data = shipped(name)
    for edit, location, value in edits:
        text = isinstance(value, str)
        apply_edit(data, location, edit, value.replace("{root}", str(root)) if text else value)
    path = root / "scenarios" / name
    path.write_text(dumps(data), encoding="utf-8")
    return path


def check_outcome(root: Path, path: Path, code: int, err: str, before: dict, edits: str) -> None:
    """Exit 0 or 1, no traceback, a failure's last line names the file, nothing new outside work/out."""
    assert code in (0, 1), f"{edits}: exit {code}\n{err}"
    assert "Traceback" not in err, f"{edits}:\n{err}"
    lines = [line for line in err.splitlines() if line.strip()]
    if code == 1:
        assert lines and str(path) in lines[-1], f"{edits}: last line {lines[-1:]!r}"
    after = snapshot(root)
    changed = {p for p, stamp in after.items() if before.get(p) != stamp}
    outside = sorted(p for p in changed if not p.startswith(os.path.join("work", "out")))
    assert outside == [], f"{edits}: wrote {outside}"


def check_sweep_plan(path: Path, edits: str) -> None:
    """A scenario with a [sweep] is planned or refused with one line naming the file."""
    try:
        scenario = load_scenario(path)
        if scenario.sweep is not None:
            plan_sweep(scenario)
    except PpcCosimError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc), f"{edits}: {exc}"


@pytest.fixture(scope="module")
def fmu_stamps(fmu_dir):
    """The built FMUs' (size, mtime) before the module's examples; checked unchanged after them."""
    before = snapshot(fmu_dir)
    yield
    assert snapshot(fmu_dir) == before, "an example wrote into the built FMUs' folder"


def budget(examples: int) -> settings:
    """The examples' settings: ``examples`` of them, derandomised, no deadline, no database."""
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


def in_process(root: Path, path: Path) -> tuple[int, str]:
    """(exit code, stderr) of ``ppc-cosim run PATH --stop 0.01 --out ROOT/work/out`` through main()."""
    err = io.StringIO()
    quiet = contextlib.redirect_stdout(io.StringIO())
    with contextlib.chdir(root / "work"), contextlib.redirect_stderr(err), quiet:
        code = main(["run", str(path), "--stop", "0.01", "--out", str(root / "work" / "out")])
    return code, err.getvalue()


def in_subprocess(root: Path, path: Path) -> tuple[int, str]:
    """(exit status, stderr) of the same command in a new Python process (a signal is negative)."""
    command = [sys.executable, "-m", "ppc_cosim.cli", "run", str(path), "--stop", "0.01"]
    command += ["--out", str(root / "work" / "out")]
    done = subprocess.run(command, cwd=root / "work", capture_output=True, text=True, timeout=300)
    return done.returncode, done.stderr


def check_example(
    fmu_dir: Path, mutation: Mutation, run: Callable[[Path, Path], tuple[int, str]], sweep: bool
) -> None:
    """One mutated scenario in a fresh sandbox, run by ``run``, checked (and its [sweep] planned)."""
    with sandbox(fmu_dir) as root:
        path = write_mutated(root, mutation)
        before = snapshot(root)
        code, err = run(root, path)
        edits = repr(mutation)[:300]
        check_outcome(root, path, code, err, before, edits)
        if sweep:
            check_sweep_plan(path, edits)


KNOWN = [
    (
        "paper.toml",
        (
            ("replace", ("instances", "controller", "fmu"), "../fmus/SMC.fmu"),
            ("drop", ("instances", "controller", "run_start"), None),
            ("replace", ("name",), "../../canary/victim"),
        ),
    ),
    ("paper.toml", (("drop", ("connections", 0), None),)),
    ("paper.toml", (("replace", ("instances", "plant", "fmu"), "{root}/loop"),)),
    ("robustness.toml", (("replace", ("experiment", "step"), 5e-324),)),
]
"""Edits that broke the property before issue 12 was fixed: the name of a one-run scenario climbing
out of --out onto canary/victim.csv, a run failure whose last line did not name the file, a symbolic
link loop as an FMU, a step below the time resolution (a traceback)."""


def known(test: Callable) -> Callable:
    """``test`` with the KNOWN mutations as explicit examples (run first, on every run)."""
    for mutation in reversed(KNOWN):
        test = example(mutation=mutation)(test)
    return test


@budget(EXAMPLES)
@known
@given(mutation=mutations())
def test_mutated_shipped_scenarios_never_crash(fmu_dir, fmu_stamps, mutation):
    """Every mutation of a shipped scenario: exit 0 or 1, no traceback, file named, nothing outside --out."""
    check_example(fmu_dir, mutation, in_process, sweep=True)


@budget(SUBPROCESS_EXAMPLES)
@given(mutation=mutations())
def test_mutated_scenarios_end_without_a_signal_in_a_subprocess(fmu_dir, fmu_stamps, mutation):
    """The same property in a separate process: its exit status is 0 or 1, never a signal (negative)."""
    check_example(fmu_dir, mutation, in_subprocess, sweep=False)

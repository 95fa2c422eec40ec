"""Fixtures of the compare tests: the samples folder, a command-line runner, and the engine runs."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"
SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@dataclass(frozen=True)
class Outcome:
    """Exit code and both output streams of one ``ppc-cosim`` command."""

    code: int
    out: str
    err: str


def run_cli(*args: object) -> Outcome:
    """Run ``ppc-cosim ARGS`` in this process and capture what it prints."""
    from ppc_cosim.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return Outcome(code, out.getvalue(), err.getvalue())


@pytest.fixture
def cli() -> Callable[..., Outcome]:
    """cli(*args) -> Outcome of ``ppc-cosim *args``."""
    return run_cli


@pytest.fixture(scope="session")
def engine_runs(built_fmus, tmp_path_factory) -> tuple[Path, Path]:
    """scenarios/paper.toml under Jacobi: (FMPy engine to 6 s, libcosim engine to 2 s) result folders."""
    fmus = next(iter(built_fmus.values())).parent
    root = tmp_path_factory.mktemp("engines")
    folders = []
    for engine, stop in (("fmpy", 6), ("libcosim", 2)):
        out = root / engine
        args = ["run", SCENARIOS / "paper.toml", "--master", "jacobi", "--engine", engine, "--stop", stop]
        outcome = run_cli(*args, "--fmus", fmus, "--out", out)
        assert outcome.code == 0, outcome.err
        folders.append(out)
    return folders[0], folders[1]


def write_csv(path: Path, columns: dict[str, object], header: list[str] | None = None) -> Path:
    """Write ``columns`` ({name: sequence}) as a plain CSV (repr numbers), optionally under another header."""
    names = list(columns)
    values = [list(map(float, columns[n])) for n in names]
    lines = [",".join(header or names)]
    lines += [",".join(repr(column[k]) for column in values) for k in range(len(values[0]))]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path

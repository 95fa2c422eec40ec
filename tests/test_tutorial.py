"""docs/tutorial.md works as written: its ``sh`` blocks, run in order in one empty folder, and the result
files it names.

A block may be preceded by an HTML comment (invisible in the rendered page) that tells this test
how to run it: ``<!-- tutorial-test: stop=2 -->`` appends ``--stop 2`` to its ``ppc-cosim paper``
and ``ppc-cosim run`` commands (a 2 s run instead of 20 s), ``<!-- tutorial-test: exit=1 -->``
expects that exit status, ``<!-- tutorial-test: skip (why) -->`` does not run it (the install
block: tests/packaging/check_wheel.py installs the wheel). ``ppc-cosim`` is this checkout's code
(python -m ppc_cosim.cli), and the folder's fmus/ starts with the FMUs the session built (the
tutorial's first ``ppc-cosim paper`` would build the same; check_wheel.py covers that build).
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import ppc_cosim

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
DIRECTIVE = re.compile(r"<!-- tutorial-test: (skip \(.+\)|stop=\d+(?:\.\d+)?|exit=\d+) -->")
RUN_COMMAND = re.compile(r"^\s*ppc-cosim (paper|run)\b")
NAMED_PATH = re.compile(r"`((?:results|scenarios|fmus)/[^`\s]*)`")


@dataclass(frozen=True)
class Block:
    """One fenced ``sh`` block: the line of its opening fence, its text and its directive ("" if none)."""

    line: int
    text: str
    directive: str

    def command(self) -> str:
        """The shell text to run: with ``--stop N`` appended to the runs if the directive says so."""
        if not self.directive.startswith("stop="):
            return self.text
        stop = self.directive.removeprefix("stop=")
        lines = [f"{ln} --stop {stop}" if RUN_COMMAND.match(ln) else ln for ln in self.text.splitlines()]
        assert lines != self.text.splitlines(), f"line {self.line}: stop= but no ppc-cosim paper/run"
        return "\n".join(lines)

    def expected_status(self) -> int:
        return int(self.directive.removeprefix("exit=")) if self.directive.startswith("exit=") else 0


def shell_blocks(markdown: str) -> list[Block]:
    """The ``sh`` blocks of a Markdown text, each with the directive on the line before its fence."""
    lines = markdown.splitlines()
    blocks = []
    for i, line in enumerate(lines):
        if line.strip() != "```sh":
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].strip() == "```")
        before = lines[i - 1].strip() if i > 0 else ""
        match = DIRECTIVE.fullmatch(before)
        assert match or "tutorial-test" not in before, f"line {i}: unknown directive {before!r}"
        blocks.append(Block(i + 1, "\n".join(lines[i + 1 : end]), match.group(1) if match else ""))
    return blocks


def ppc_cosim_shim(folder: Path) -> Path:
    """A ``ppc-cosim`` script running this checkout's package with this interpreter."""
    folder.mkdir()
    shim = folder / "ppc-cosim"
    shim.write_text(f'#!/bin/sh\nexec {shlex.quote(sys.executable)} -m ppc_cosim.cli "$@"\n')
    shim.chmod(0o755)
    return folder


def code_path() -> str:
    """PYTHONPATH that finds the imported ppc_cosim, plant_fmu and controller_fmu first."""
    folders = [str(Path(ppc_cosim.__file__).resolve().parents[1])]
    for package in ("plant_fmu", "controller_fmu"):
        spec = importlib.util.find_spec(package)
        assert spec is not None and spec.origin is not None, package
        folders.append(str(Path(spec.origin).resolve().parents[1]))
    return os.pathsep.join(dict.fromkeys([*folders, os.environ.get("PYTHONPATH", "")]))


@dataclass(frozen=True)
class Ran:
    block: Block
    status: int
    output: str


@pytest.fixture(scope="module")
def tutorial_run(tmp_path_factory: pytest.TempPathFactory, fmu_dir: Path) -> tuple[Path, list[Ran]]:
    """The folder the tutorial ran in and each block's outcome (skipped blocks left out)."""
    root = tmp_path_factory.mktemp("tutorial")
    env = dict(os.environ, PYTHONPATH=code_path(), MPLBACKEND="Agg")
    env["PATH"] = f"{ppc_cosim_shim(root / 'bin')}{os.pathsep}{env.get('PATH', '')}"
    folder = root / "work"
    shutil.copytree(fmu_dir, folder / "fmus")
    ran = []
    for block in shell_blocks(TUTORIAL.read_text(encoding="utf-8")):
        if block.directive.startswith("skip"):
            continue
        done = subprocess.run(
            ["bash", "-e", "-o", "pipefail", "-c", block.command()],
            cwd=folder, env=env, capture_output=True, text=True, timeout=900,
        )  # fmt: skip
        ran.append(Ran(block, done.returncode, done.stdout + done.stderr))
    return folder, ran


def test_every_block_has_a_known_directive_and_the_tutorial_runs_something():
    """The tutorial has sh blocks to run, a skip only before the install block, and no unknown directive."""
    blocks = shell_blocks(TUTORIAL.read_text(encoding="utf-8"))
    skipped = [b for b in blocks if b.directive.startswith("skip")]
    assert [b.text.split()[0] for b in skipped] == ["python3.11"], "only the install block is skipped"
    assert len(blocks) - len(skipped) >= 5


def test_every_tutorial_command_exits_as_the_tutorial_says(tutorial_run):
    """Each sh block, run in order in one folder, exits 0 (or the status its directive names)."""
    _, ran = tutorial_run
    wrong = [
        f"line {r.block.line}: exit {r.status}, expected {r.block.expected_status()}\n{r.output}"
        for r in ran
        if r.status != r.block.expected_status()
    ]
    assert not wrong, "\n\n".join(wrong)


def test_every_file_the_tutorial_names_is_there_after_its_commands(tutorial_run):
    """Each results/, scenarios/ or fmus/ path the tutorial names in backticks exists after its commands."""
    folder, _ = tutorial_run
    named = sorted(set(NAMED_PATH.findall(TUTORIAL.read_text(encoding="utf-8"))))
    assert len(named) >= 10
    missing = [p for p in named if "NAME" not in p and not (folder / p).exists()]
    assert not missing, missing

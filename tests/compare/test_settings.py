"""compare DIR_A DIR_B: where two result folders' settings differ (their provenance.toml files), and a
closed standard output (compare ... | head) ends quietly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ppc_cosim.cosim.compare import format_settings, settings_differences
from ppc_cosim.cosim.compare.settings import flatten
from ppc_cosim.cosim.provenance import PROVENANCE_NAME

from .conftest import write_csv

SRC = Path(__file__).resolve().parents[2] / "src"


def test_differences_are_listed_key_by_key_with_absent_keys_and_without_the_time():
    """A changed nested value, a key of one side only and a changed array are listed; created is not."""
    a = {"created": "t1", "engine": "fmpy", "runs": {"x": {"start": {"a40": 100.0}, "order": ["p", "c"]}}}
    b = {
        "created": "t2",
        "engine": "fmpy",
        "runs": {"x": {"start": {"a40": 120.0, "a30": 9.0}, "order": ["c"]}},
    }
    diffs = [(key, repr(va), repr(vb)) for key, va, vb in settings_differences(a, b)]
    assert [d[0] for d in diffs] == ["runs.x.start.a40", "runs.x.order", "runs.x.start.a30"]
    assert diffs[0][1:] == ("100.0", "120.0")
    assert flatten(b)["runs.x.start.a30"] == 9.0
    assert settings_differences(a, a | {"created": "t3"}) == []


def test_a_folder_without_provenance_is_named_in_one_line(tmp_path):
    """Two folders, one without provenance.toml: one line saying the settings are not compared and why."""
    first, second = tmp_path / "a", tmp_path / "b"
    first.mkdir()
    second.mkdir()
    (first / PROVENANCE_NAME).write_text('engine = "fmpy"\n', encoding="utf-8")
    text = format_settings([first, second])
    assert (
        text
        == f"settings: not compared: no {PROVENANCE_NAME} in {second} (ppc-cosim run and paper write one)"
    )


def test_compare_of_two_run_folders_shows_their_different_settings(engine_runs, cli):
    """The fmpy run to 6 s against the libcosim run to 2 s: the engine, the stop time and the steps
    differ, and the command line; the FMU hashes and the controllers' start values do not."""
    fmpy_dir, libcosim_dir = engine_runs
    outcome = cli("compare", fmpy_dir, libcosim_dir, "--signals", "plant.q*")
    settings = outcome.out.split("settings (provenance.toml)", 1)[1].split("\n\n", 1)[0]
    keys = {line.split()[0]: line for line in settings.splitlines()[1:]}
    assert "'fmpy'  |  'libcosim'" in keys["engine"]
    assert "6.0  |  2.0" in keys["runs.PPC_STSMC.stop"]
    assert "6000  |  2000" in keys["runs.SMC.steps"]
    assert "command.argv" in keys
    assert not [k for k in keys if k.startswith(("fmus.", "created")) or ".start." in k]


def test_a_closed_standard_output_ends_the_command_quietly(tmp_path):
    """compare into a pipe whose reader has gone: exit status 141 (128 + SIGPIPE), nothing on stderr."""
    a = write_csv(tmp_path / "a.csv", {"time": [0.0, 1.0], "x": [1.0, 2.0]})
    b = write_csv(tmp_path / "b.csv", {"time": [0.0, 1.0], "x": [1.0, 2.0]})
    read_end, write_end = os.pipe()
    os.close(read_end)
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    try:
        done = subprocess.run(
            [sys.executable, "-m", "ppc_cosim.cli", "compare", str(a), str(b)],
            stdout=write_end,
            stderr=subprocess.PIPE,
            env=env,
            timeout=120,
        )
    finally:
        os.close(write_end)
    assert done.returncode == 141 and done.stderr == b""

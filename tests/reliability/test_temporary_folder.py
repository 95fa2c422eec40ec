"""The folder FMUs are extracted into (issue 12, items 3a and 6): a temporary folder whose path holds
``#``, ``%``, ``?`` or a non-ASCII character used to make pythonfmu FMUs crash the process (exit 139);
folders of killed processes are removed at the next start."""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys

import pandas as pd
import pytest

from ppc_cosim.cosim.workdir import remove_stale, uri_safe

ODD = ["é", "#", "%41", "?"]


@pytest.mark.parametrize("odd", ODD)
def test_a_temporary_folder_with_odd_characters_runs_pythonfmu_fmus(tiny_file, ppc_cosim, tmp_path, odd):
    """TMPDIR=/.../tmpODD: the run completes (exit 0, every row) instead of a segfault, and nothing is
    extracted into that folder."""
    tmp = tmp_path / f"tmp{odd}x"
    tmp.mkdir()
    out = tmp_path / "out"
    done = ppc_cosim("run", tiny_file(stop=0.1, step=0.01), "--out", out, env={"TMPDIR": str(tmp)})
    assert done.returncode == 0, (done.returncode, done.stderr)
    assert len(pd.read_csv(out / "tiny.csv")) == 11
    assert list(tmp.iterdir()) == []


@pytest.mark.skipif(importlib.util.find_spec("libcosimpy") is None, reason="libcosimpy is not installed")
def test_the_libcosim_engine_extracts_outside_an_odd_temporary_folder(tiny_file, ppc_cosim, tmp_path):
    """libcosim extracts the FMUs under TMPDIR itself: with TMPDIR=/.../tmpé the libcosim run completes
    too, and nothing is left in that folder."""
    tmp = tmp_path / "tmpé"
    tmp.mkdir()
    out = tmp_path / "out"
    scenario = tiny_file(stop=0.1, step=0.01)
    args = ("run", scenario, "--master", "jacobi", "--engine", "libcosim", "--out", out)
    done = ppc_cosim(*args, env={"TMPDIR": str(tmp)})
    assert done.returncode == 0, (done.returncode, done.stderr)
    assert len(pd.read_csv(out / "tiny.csv")) == 11
    assert list(tmp.iterdir()) == []


def test_an_odd_work_folder_chosen_by_the_user_is_one_line(tiny_file, ppc_cosim, tmp_path):
    """PPC_COSIM_WORK_DIR naming a path pythonfmu cannot read is refused in one line naming the
    character (no crash), exit 1."""
    odd = tmp_path / "wörk"
    odd.mkdir()
    done = ppc_cosim("run", tiny_file(), "--out", tmp_path / "out", env={"PPC_COSIM_WORK_DIR": str(odd)})
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
    (line,) = [x for x in done.stderr.splitlines() if "PPC_COSIM_WORK_DIR" in x]
    assert f"PPC_COSIM_WORK_DIR = {odd}: its path has characters a pythonfmu FMU cannot read" in line
    assert "('ö')" in line


def test_uri_safe_keeps_only_what_a_file_uri_leaves_unencoded():
    """Letters, digits and / . _ - ~ pass; a space, #, %, ? and non-ASCII letters do not (the characters
    pathlib's as_uri percent-encodes)."""
    assert uri_safe("/tmp/ab-c_d.e~f/0123")
    for odd in (" ", "#", "%", "?", "é", "ö", "&", "+"):
        assert not uri_safe(f"/tmp/a{odd}b"), odd


def test_a_killed_run_leaves_part_and_extraction_folders_that_the_next_start_removes(
    slow_scenario, start_ppc_cosim, ppc_cosim, tiny_file, wait_until, steps_taken, tmp_path
):
    """SIGKILL leaves OUT/NAME.csv.PID-XXXXXX.part and TMPDIR/ppc-cosim-PID-XXXXXXXX; the next command
    into OUT removes both, but not the folder of a process still running."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {"TMPDIR": str(tmp)}
    out = tmp_path / "out"
    marker = tmp_path / "marker.txt"
    scenario = slow_scenario(delay=0.01)
    killed = start_ppc_cosim("run", scenario, "--out", out, env=env)
    wait_until(lambda: steps_taken(marker) > 0, "the first run steps")
    killed.send_signal(signal.SIGKILL)
    killed.communicate(timeout=60)
    (part,) = out.glob("slow.csv.*.part")
    assert part.name.startswith(f"slow.csv.{killed.pid}-")
    (stale,) = tmp.glob(f"ppc-cosim-{killed.pid}-*")
    alive = start_ppc_cosim("run", scenario, "--out", tmp_path / "out2", env=env)
    wait_until(lambda: any(tmp.glob(f"ppc-cosim-{alive.pid}-*")), "the live run extracts its FMU")
    done = ppc_cosim("run", tiny_file(stop=0.1, step=0.01), "--out", out, env=env)
    assert done.returncode == 0, done.stderr
    assert not part.exists() and not stale.exists()
    assert any(tmp.glob(f"ppc-cosim-{alive.pid}-*"))
    alive.send_signal(signal.SIGTERM)
    alive.communicate(timeout=120)
    assert not any(tmp.glob(f"ppc-cosim-{alive.pid}-*"))  # a process removes its own folder at exit


def test_remove_stale_spares_a_folder_whose_owner_lives(tmp_path):
    """A ppc-cosim-PID-* folder of a live process (its pid exists) stays; of an ended one without its
    lock file it goes; folders not named so stay whatever their pid."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    gone = tmp_path / f"ppc-cosim-{child.pid}-abcdefgh"
    live = tmp_path / f"ppc-cosim-{os.getpid()}-abcdefgh"
    foreign = tmp_path / f"ppc_cosim_plant_{child.pid}"
    for folder in (gone, live, foreign):
        folder.mkdir()
    assert remove_stale(tmp_path) == [gone]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, foreign.name])

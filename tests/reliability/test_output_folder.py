"""Output folders under stress (issue 12, items 2 and 4): two commands into one --out, and write errors
(disk full, a read-only folder, --out naming a file), each with real processes."""

from __future__ import annotations

import ctypes
import os
import re
import resource
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cosim.output_dir import LOCK_NAME, locked_output, remove_stale_parts
from ppc_cosim.cosim.results import read_summary

TRACEBACK = "Traceback (most recent call last)"


def _one_error_line(stderr: str) -> str:
    """The last stderr line, after checking there is no traceback."""
    assert TRACEBACK not in stderr, stderr
    return stderr.strip().splitlines()[-1]


def test_a_second_command_into_a_busy_folder_is_refused_and_the_first_stays_consistent(
    tiny_file, start_ppc_cosim, ppc_cosim, wait_until, tmp_path
):
    """While one run writes into OUT, a second command into OUT exits 1 with one line naming the first's
    process; the first then ends with a CSV of exactly its own rows and a summary row describing it."""
    steps = 100_000
    scenario = tiny_file(stop=100.0, step=0.001)
    out = tmp_path / "out"
    first = start_ppc_cosim("run", scenario, "--out", out)
    wait_until(lambda: any(out.glob("tiny.csv.*.part")), "the first run writes its CSV")
    second = ppc_cosim("run", tiny_file(stop=0.5, step=0.01), "--out", out)
    _, first_err = first.communicate(timeout=600)
    assert first.returncode == 0, first_err
    assert second.returncode == 1
    line = _one_error_line(second.stderr)
    assert f"{out}: in use by another ppc-cosim process (pid {first.pid}: ppc-cosim run " in line
    frame = pd.read_csv(out / "tiny.csv")
    assert len(frame) == steps + 1 and frame.columns[0] == "time"
    np.testing.assert_allclose(frame["time"], np.arange(steps + 1) * 0.001, rtol=0, atol=1e-9)
    (row,) = read_summary(out / "summary.csv")
    assert (row["run"], row["status"], row["rows"]) == ("tiny", "ok", steps + 1)
    left = sorted(p.name for p in out.iterdir())
    assert left == ["provenance.toml", "summary.csv", "tiny.csv"]  # no lock, no .part left
    again = ppc_cosim("run", tiny_file(stop=0.5, step=0.01), "--out", out)  # the folder is free again
    assert again.returncode == 0, again.stderr


def test_the_lock_names_this_process_and_a_nested_hold_is_allowed(tmp_path):
    """A folder held by this process can be taken again by it (paper runs inside its own lock), and
    the lock file names the process; it is gone once the last hold ends."""
    with locked_output(tmp_path / "a") as (folder,):
        lock = folder / LOCK_NAME
        assert lock.read_text(encoding="utf-8").split()[0] == str(os.getpid())
        with locked_output(folder):
            assert lock.exists()
        assert lock.exists()
    assert not lock.exists()


def _dead_pid() -> int:
    """The pid of a process that has ended."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_only_the_part_files_of_ended_processes_are_removed(tmp_path):
    """Taking a folder removes NAME.csv.PID-XXXXXX.part of a process that is gone, and keeps those of a
    live process and every other file."""
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        stale = tmp_path / f"a.csv.{_dead_pid()}-0a1b2c.part"
        alive = tmp_path / f"b.csv.{live.pid}-0a1b2c.part"
        other = tmp_path / "c.csv.part"
        for path in (stale, alive, other):
            path.write_text("time\n", encoding="utf-8")
        assert remove_stale_parts(tmp_path) == [stale]
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted([alive.name, other.name])
    finally:
        live.kill()
        live.wait()


def _file_size_limit(limit: int):
    """A preexec_fn: this child may write no file beyond ``limit`` bytes (RLIMIT_FSIZE, "disk full")."""
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def test_a_full_disk_keeps_the_complete_rows_a_summary_row_and_exits_1(tiny_file, ppc_cosim, tmp_path):
    """With a 1 MB file-size limit the run's CSV cannot grow past 1 MB: one line names the CSV and the
    cause, NAME.failed.csv keeps every complete row written before it, summary.csv says failed with
    that row count, exit 1, and no .part file is left."""
    out = tmp_path / "out"
    done = ppc_cosim(
        "run", tiny_file(stop=100.0, step=0.001), "--out", out, preexec_fn=_file_size_limit(1_000_000)
    )
    assert done.returncode == 1, done.stderr
    assert TRACEBACK not in done.stderr, done.stderr
    *_, line, closing = done.stderr.strip().splitlines()  # the run's failure, then the command's line
    assert line.startswith(f"ppc-cosim run: run tiny: cannot write {out / 'tiny.csv'}: File too large;")
    assert closing.endswith(f"1 of 1 run(s) did not complete (summary.csv in {out})")
    assert sorted(p.name for p in out.iterdir()) == ["provenance.toml", "summary.csv", "tiny.failed.csv"]
    text = (out / "tiny.failed.csv").read_text(encoding="utf-8")
    assert text.endswith("\n") and 0 < len(text) <= 1_000_000
    lines = text.splitlines()
    assert {line.count(",") for line in lines} == {4}  # header and every row whole
    (row,) = read_summary(out / "summary.csv")
    assert (row["status"], row["rows"]) == ("failed", len(lines) - 1)
    assert f"the {len(lines) - 1} rows written until then are in {out / 'tiny.failed.csv'}" in line
    frame = pd.read_csv(out / "tiny.failed.csv")
    np.testing.assert_allclose(frame["time"], np.arange(len(frame)) * 0.001, rtol=0, atol=1e-9)


def _without_root_override() -> None:
    """A preexec_fn for root: drop CAP_DAC_OVERRIDE and CAP_FOWNER, so file modes bind this child too."""
    libc = ctypes.CDLL(None, use_errno=True)
    pr_capbset_drop, cap_dac_override, cap_fowner = 24, 1, 3
    for capability in (cap_dac_override, cap_fowner):
        if libc.prctl(pr_capbset_drop, capability, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def test_a_read_only_output_folder_is_one_line_and_exit_1(tiny_file, ppc_cosim, tmp_path):
    """--out naming a folder the process may not write into: one line naming the folder and the cause,
    exit 1, nothing written."""
    out = tmp_path / "readonly"
    out.mkdir()
    out.chmod(0o555)
    try:
        preexec = _without_root_override if os.geteuid() == 0 else None
        done = ppc_cosim("run", tiny_file(), "--out", out, preexec_fn=preexec)
    except subprocess.SubprocessError as exc:  # root without CAP_SETPCAP: modes cannot bind it
        pytest.skip(f"cannot make a folder read-only for this root process: {exc}")
    finally:
        out.chmod(0o755)
    assert done.returncode == 1
    assert _one_error_line(done.stderr) == (
        f"ppc-cosim run: error: {out}: cannot write into the output folder: Permission denied"
    )
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("below", [False, True])
def test_out_naming_an_existing_file_is_one_line_and_exit_1(tiny_file, ppc_cosim, tmp_path, below):
    """--out FILE (or a folder inside a file): one line naming the path, exit 1, the file untouched."""
    existing = tmp_path / "results"
    existing.write_text("not a folder\n", encoding="utf-8")
    out = existing / "sub" if below else existing
    done = ppc_cosim("run", tiny_file(), "--out", out)
    assert done.returncode == 1
    line = _one_error_line(done.stderr)
    expected = "cannot create the output folder: Not a directory" if below else "is a file, not a folder"
    assert re.fullmatch(rf"ppc-cosim run: error: {re.escape(str(out))}: {expected}.*", line)
    assert existing.read_text(encoding="utf-8") == "not a folder\n"

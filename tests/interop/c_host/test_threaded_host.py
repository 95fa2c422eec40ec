"""The threaded C host (interop/c_host/threaded_host.c): each FMU's instantiation, steps and freeing
in its own worker thread, the plant and the reference stepping at once, main returning normally."""

from __future__ import annotations

import numpy as np


def test_threaded_rows_equal_the_sequential_hosts(c_hosts, extracted, closed_loop_args, run_host):
    """Plant + reference + PPC_STSMC for 2 s: the threaded host's rows equal host.c's bit for bit."""
    args = [*closed_loop_args(extracted), "--stop", "2.0"]
    threaded = run_host(c_hosts["threaded"], args)
    sequential = run_host(c_hosts["host"], args)
    assert threaded.shape == (2001, 13)
    assert np.any(threaded[1:, 1:4] != 0.0)  # the controller acted
    np.testing.assert_array_equal(threaded, sequential)


def test_threaded_host_exits_cleanly_every_time(c_hosts, extracted, closed_loop_args, environment, launcher):
    """Three runs of the threaded loop, with loggingOn false, all exit with status 0 and the same rows
    (before the exit fix, a C++ engine stepping in worker threads aborted at exit in up to 9 of 10 runs;
    `make check-exit` runs this 50 times over 10 s)."""
    args = [*closed_loop_args(extracted), "--stop", "0.5", "--logging-off"]
    results = [launcher(c_hosts["threaded"], args, environment("path")) for _ in range(3)]
    assert [r.returncode for r in results] == [0, 0, 0], results[-1].stderr
    assert len({r.stdout for r in results}) == 1
    assert results[0].stdout.count("\n") == 502

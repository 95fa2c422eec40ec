"""Aligning time grids (src/ppc_cosim/cosim/compare/grids.py)."""

from __future__ import annotations

import numpy as np
import pytest

from ppc_cosim.cosim.compare.grids import align

from .conftest import write_csv


def test_the_same_times_are_compared_point_by_point():
    """Bit-identical times: kind identical, the compared values taken as they are."""
    t = np.arange(11) * 0.1
    grid = align(t, t.copy())
    assert grid.kind == "identical" and grid.samples == 11 and grid.default_tube() == 0.0
    y = np.arange(11.0) ** 2
    left, right = grid.limits(t, t, y)
    np.testing.assert_array_equal(left, y)
    np.testing.assert_array_equal(right, y)


def test_a_t_plus_equals_h_clock_is_aligned_and_interpolated():
    """t += h (drifting by round-off) against k h: aligned, no tube, a line interpolated to 1e-12."""
    h, n = 0.001, 20001
    exact = np.arange(n) * h
    drifting = np.empty(n)
    clock = 0.0
    for k in range(n):
        drifting[k] = clock
        clock += h
    assert 0 < np.max(np.abs(drifting - exact)) < 1e-9
    grid = align(exact, drifting)
    assert grid.kind == "aligned" and grid.default_tube() == 0.0
    left, right = grid.limits(exact, drifting, 3.0 * drifting + 1.0)
    np.testing.assert_allclose(left, 3.0 * exact + 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(right, left, rtol=0, atol=0)


def test_another_step_is_interpolated_linearly():
    """A 2 ms grid against a 1 ms one: a straight line comes back exactly at the 1 ms points."""
    fine, coarse = np.arange(101) * 0.001, np.arange(51) * 0.002
    grid = align(fine, coarse)
    assert grid.kind == "different" and grid.default_tube() == pytest.approx(0.002, rel=1e-12)
    left, _ = grid.limits(fine, coarse, 5.0 * coarse - 2.0)
    np.testing.assert_allclose(left, 5.0 * fine - 2.0, rtol=0, atol=1e-12)


def test_at_an_event_the_compared_signal_gives_both_limits():
    """A jump 0 -> 1 written as a repeated t = 0.5: the left limit is 0, the right limit 1."""
    t_b = np.array([0.0, 0.25, 0.5, 0.5, 0.75, 1.0])
    y_b = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    t_a = np.array([0.0, 0.5, 1.0])
    grid = align(t_a, t_b)
    assert grid.events_b == 1
    left, right = grid.limits(t_a, t_b, y_b)
    np.testing.assert_array_equal(left, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(right, [0.0, 1.0, 1.0])


def test_only_the_common_time_range_is_compared(cli, tmp_path):
    """A 1 s file against a 2 s reference: 1001 samples compared, said in the output, and a pass."""
    long, short = np.arange(2001) * 0.001, np.arange(1001) * 0.001
    ref = write_csv(tmp_path / "a.csv", {"time": long, "x": np.cos(long)})
    other = write_csv(tmp_path / "b.csv", {"time": short, "x": np.cos(short)})
    outcome = cli("compare", ref, other)
    assert outcome.code == 0
    assert "common range 0 to 1 s, 1001 reference samples" in outcome.out

"""Tests of ppc_cosim.models.reference_grid: the looked-up reference is the per-step one."""

from __future__ import annotations

import numpy as np
import pytest

from ppc_cosim.errors import PpcCosimError
from ppc_cosim.models.reference import CartesianPath, ReferenceTrajectory
from ppc_cosim.models.reference_grid import ReferenceGrid


@pytest.fixture(scope="module")
def trajectory(robot) -> ReferenceTrajectory:
    """The paper's reference for the paper's robot."""
    return ReferenceTrajectory(robot)


def assert_is_sample(row, trajectory: ReferenceTrajectory, t: float) -> None:
    """row equals trajectory.sample(t) bit for bit."""
    sample = trajectory.sample(t)
    for value, expected in zip(row, (sample.q, sample.dq, sample.ddq, sample.ee), strict=True):
        np.testing.assert_array_equal(value, expected)


def test_steps_on_the_masters_grid_are_looked_up_and_equal_the_samples(trajectory):
    """doStep(t0 + k h, h) for 2500 steps (three blocks) gives sample(t + h) exactly, staying on the grid."""
    t0, h = 0.25, 1e-3
    grid = ReferenceGrid(trajectory, t0, stop=t0 + 2500 * h, block=1000)
    for k in range(2500):
        t = t0 + k * h
        row = grid.after_step(t, h)
        if k % 97 == 0:
            assert_is_sample(row, trajectory, t + h)
    assert grid.on_grid


def test_another_clock_falls_back_to_the_per_step_sample(trajectory):
    """A host accumulating t += h (not t0 + k h) gets sample(t + h) at every step, the same floats."""
    grid = ReferenceGrid(trajectory, 0.0, stop=1.0)
    t, h = 0.0, 0.1
    for _ in range(10):
        assert_is_sample(grid.after_step(t, h), trajectory, t + h)
        t += h


def test_a_changed_step_or_a_step_back_is_served_exactly(trajectory):
    """Changing h, stepping back in time (a restored state) and a time off the grid all give sample(t + h)."""
    grid = ReferenceGrid(trajectory, 0.0, stop=20.0, block=50)
    for t, h in ((0.0, 1e-3), (1e-3, 1e-3), (0.5, 2e-3), (0.502, 2e-3), (0.0, 1e-3), (0.0123, 1e-3)):
        assert_is_sample(grid.after_step(t, h), trajectory, t + h)


def test_stepping_on_after_a_step_back_serves_the_new_steps(trajectory):
    """After a step back within a block (a restored state), the following grid steps give sample(t + h)."""
    grid = ReferenceGrid(trajectory, 0.0, stop=1.0, block=100)
    h = 1e-3
    for k in (*range(10), *range(3, 12), 150, 151, 40, 41):
        assert_is_sample(grid.after_step(k * h, h), trajectory, k * h + h)
    assert grid.on_grid


def test_the_reference_error_is_raised_at_the_step_that_needs_it(robot):
    """A path leaving the reach mid-block raises the reference's own error at that step, not earlier."""
    reach = ReferenceTrajectory(robot)
    trajectory = ReferenceTrajectory(robot, CartesianPath(vx=(reach.l2 + reach.l3 - 0.85 + 0.2) / 1.0))
    grid = ReferenceGrid(trajectory, 0.0, stop=2.0)
    h = 1e-3
    last = trajectory.samples(np.arange(1, 2001) * h).count  # steps k < last are computable
    for k in range(last):
        grid.after_step(k * h, h)
    with pytest.raises(PpcCosimError, match="out of the arm's reach"):
        grid.after_step(last * h, h)

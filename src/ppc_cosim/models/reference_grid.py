"""The reference served to a stepping host: looked up on its communication grid, computed a block at a time.

A host steps t_k = t0 + k h (the master's integer step counter) and asks, in doStep(t_k, h), for
the reference at t_k + h. :class:`ReferenceGrid` computes it for a block of steps at once with
:meth:`~ppc_cosim.models.reference.ReferenceTrajectory.samples` (vectorised, the same floats as
one :meth:`~ppc_cosim.models.reference.ReferenceTrajectory.sample` per step) and looks each step up.
A step off the grid (another host's clock, a restored state, a changed h) gets sample(t + h), which
also raises the reference's own error where the path leaves the arm's reach or is singular.
"""

from __future__ import annotations

import math

import numpy as np

from .reference import ReferenceTrajectory

__all__ = ["ReferenceGrid", "BLOCK_STEPS", "ReferenceRow"]

BLOCK_STEPS = 1000
"""Steps per computed block: long enough to amortise numpy's per-call cost, short enough for any run."""

ReferenceRow = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(q_ref, dq_ref, ddq_ref, ee_ref) at one instant (rad, rad/s, rad/s^2, m)."""


class ReferenceGrid:
    """The reference at t + h for each step (t, h) of the grid t0 + k h, by blocks of ``block`` steps."""

    def __init__(
        self, trajectory: ReferenceTrajectory, t0: float, stop: float | None = None, block: int = BLOCK_STEPS
    ) -> None:
        self.trajectory = trajectory
        self.t0 = float(t0)
        self.stop = stop
        self.block = block
        self.on_grid = True  # False once the host's times are seen not to be t0 + k h
        self._h = math.nan
        self._first = 0
        self._starts: list[float] = []  # t_k of the block's steps
        self._rows: tuple[np.ndarray, ...] = ()
        self._count = 0  # rows computed in the block (fewer than its steps where the path ends)
        self._next = 0  # the row after the one served last: the usual next step's

    def after_step(self, t: float, h: float) -> ReferenceRow:
        """The reference at t + h (its arrays are not to be modified)."""
        index = self._index(t, h)
        if index is None:
            sample = self.trajectory.sample(t + h)
            return sample.q, sample.dq, sample.ddq, sample.ee
        q, dq, ddq, ee = self._rows
        return q[index], dq[index], ddq[index], ee[index]

    def _index(self, t: float, h: float) -> int | None:
        """The row of step (t, h) in the current block, computing the block if needed; None: off the grid."""
        index = self._next
        if index < self._count and h == self._h and self._starts[index] == t and self.on_grid:
            self._next = index + 1  # the step after the last one: its row, without the search below
            return index
        found = self._search(t, h)
        if found is not None:
            self._next = found + 1
        return found

    def _search(self, t: float, h: float) -> int | None:
        """:meth:`_index` of any step: its row from t = t0 + k h, computing the block if needed."""
        if not (self.on_grid and h > 0.0 and t >= self.t0 and math.isfinite(t + h)):
            return None
        k = round((t - self.t0) / h)
        index = k - self._first
        if h != self._h or not 0 <= index < len(self._starts):
            self._compute_block(k, h)
            index = 0
            if self._starts[0] != t:  # not this host's clock: sample every step from now on
                self.on_grid = False
                return None
        if index >= self._count or self._starts[index] != t:
            return None  # past the computable reference, or a time off the grid
        return index

    def _compute_block(self, k: int, h: float) -> None:
        """The steps k, k + 1, ... of a block (up to the stop time, if known)."""
        count = self.block
        if self.stop is not None and math.isfinite(self.stop):
            count = min(count, max(1, math.floor((self.stop - self.t0) / h + 0.5) - k))
        starts = self.t0 + np.arange(k, k + count) * h  # the host's t_k = t0 + k h, rounded as it does
        samples = self.trajectory.samples(starts + h)
        self._h, self._first = h, k
        self._starts = starts.tolist()
        self._rows = (samples.q, samples.dq, samples.ddq, samples.ee)
        self._count = samples.count

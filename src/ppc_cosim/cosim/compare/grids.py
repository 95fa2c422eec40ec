"""Putting a compared signal on the reference's time grid, over the common time range only.

Three cases, named in the report:

* ``identical``: over the common range both files have the same sample times, bit for bit:
  compared point by point;
* ``aligned``: the same number of samples at times that differ by at most ``slack`` (a clock
  that drifts by round-off, as ``t += h`` masters do): interpolated onto the reference's times;
* ``different`` (another step, variable steps, events): interpolated onto the reference's times.

Interpolation is linear. At a repeated time (an event: the value before and after it)
the compared signal has two values there, its left and right limits; both are kept
and the comparison accepts either (:mod:`.tolerance`). The slack is 1e-6 of the finer
median step: far above round-off in time, far below any step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = ["Alignment", "align", "median_step"]

_SLACK = 1e-6
"""Times closer than this fraction of the finer median step are taken as the same instant."""


def median_step(time: np.ndarray) -> float:
    """The median of the positive steps of ``time`` (s); NaN with fewer than two distinct times."""
    steps = np.diff(time)
    steps = steps[steps > 0]
    return float(np.median(steps)) if steps.size else float("nan")


def _repeated(time: np.ndarray) -> int:
    return int(np.count_nonzero(np.diff(time) == 0))


@dataclass(frozen=True)
class Alignment:
    """How the compared time vector ``t_b`` relates to the reference's ``t_a`` over their common range."""

    kind: str
    start: float
    stop: float
    index_a: np.ndarray = field(repr=False)
    index_b: np.ndarray | None = field(repr=False)
    max_offset: float
    step_a: float
    step_b: float
    events_a: int
    events_b: int

    @property
    def samples(self) -> int:
        """Reference samples compared."""
        return int(self.index_a.size)

    def default_tube(self) -> float:
        """The time tube used unless one is given (s): none on the same grid, else the coarser step."""
        if self.kind != "different":
            return 0.0
        steps = [s for s in (self.step_a, self.step_b) if np.isfinite(s)]
        return max(steps) if steps else 0.0

    def describe(self) -> str:
        """One line for the report."""
        span = f"common range {self.start:g} to {self.stop:g} s, {self.samples} reference samples"
        if self.kind == "identical":
            return f"identical time grids, compared point by point; {span}"
        if self.kind == "aligned":
            return (
                f"the same sample times to within {self.max_offset:.1e} s, not bit for bit: "
                f"interpolated linearly onto the reference's times; {span}"
            )
        events = ""
        if self.events_a or self.events_b:
            events = f", repeated time points (events): {self.events_a} and {self.events_b}"
        return (
            f"different time grids (median steps {self.step_a:g} s and {self.step_b:g} s{events}): "
            f"interpolated linearly onto the reference's times; {span}"
        )

    def limits(self, t_a: np.ndarray, t_b: np.ndarray, y_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The compared signal at the reference's compared times: (left limit, right limit)."""
        if self.index_b is not None:
            values = y_b[self.index_b]
            return values, values
        t = t_a[self.index_a]
        return _interpolate(t_b, y_b, t, "left"), _interpolate(t_b, y_b, t, "right")


def _interpolate(
    t_b: np.ndarray, y_b: np.ndarray, t: np.ndarray, side: Literal["left", "right"]
) -> np.ndarray:
    """Linear interpolation of (t_b, y_b) at ``t``; of repeated times, the first (left) or last (right)."""
    n = t_b.size
    if n == 1:
        return np.full(t.shape, y_b[0], dtype=float)
    upper = np.clip(np.searchsorted(t_b, t, side=side), 1, n - 1)
    lower = upper - 1
    span = t_b[upper] - t_b[lower]
    offset = t - t_b[lower]
    weight = np.divide(offset, span, out=np.ones_like(offset), where=span > 0)
    weight = np.clip(weight, 0.0, 1.0)
    return y_b[lower] + weight * (y_b[upper] - y_b[lower])


def align(t_a: np.ndarray, t_b: np.ndarray) -> Alignment:
    """The alignment of ``t_b`` to ``t_a`` over the range both cover (empty index if they do not overlap)."""
    step_a, step_b = median_step(t_a), median_step(t_b)
    finite = [s for s in (step_a, step_b) if np.isfinite(s)]
    slack = _SLACK * min(finite) if finite else 1e-9 * max(1.0, abs(float(t_a[-1])))
    start, stop = max(t_a[0], t_b[0]), min(t_a[-1], t_b[-1])
    index_a = np.flatnonzero((t_a >= start - slack) & (t_a <= stop + slack))
    index_b = np.flatnonzero((t_b >= start - slack) & (t_b <= stop + slack))
    events = _repeated(t_a), _repeated(t_b)
    common = (float(start), float(stop), index_a)
    if index_a.size == index_b.size and index_a.size:
        offset = float(np.max(np.abs(t_a[index_a] - t_b[index_b])))
        if offset == 0.0:
            return Alignment("identical", *common, index_b, 0.0, step_a, step_b, *events)
        if offset <= slack:
            return Alignment("aligned", *common, None, offset, step_a, step_b, *events)
    return Alignment("different", *common, None, float("nan"), step_a, step_b, *events)

"""The tolerance: a band around the reference, widened in time by a tube.

A compared value b at a reference time t passes when it lies in the band

    lower(t) = m - atol - rtol |m|,   m = min of the reference a(s) over |s - t| <= dt
    upper(t) = M + atol + rtol |M|,   M = max of the reference a(s) over |s - t| <= dt

where a(s) is the reference's polyline (linear between samples) and dt the tube's
half-width in time. With dt = 0 this is |b - a(t)| <= atol + rtol |a(t)|. With dt > 0
it is csv-compare's rectangle tube (modelica-tools/csv-compare, CurveCompare/Algorithms/
Rectangle.cs: a rectangle of half-width dt and half-height tol around every reference
point): a value that a slightly earlier or later reference value would match passes, so a
jump shifted in time by less than dt is not a failure. Because x - rtol |x| and
x + rtol |x| grow with x (rtol < 1), taking the window's min and max first is exact.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import PpcCosimError
from .names import Pattern

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "ToleranceRules", "parse_rules", "band", "window_extremes"]

DEFAULT_ATOL = 1e-9
"""Default absolute tolerance (in the signal's unit); docs/comparing.md says why."""
DEFAULT_RTOL = 1e-5
"""Default relative tolerance; above the 6 significant digits libcosim's file observer writes."""


@dataclass(frozen=True)
class ToleranceRules:
    """A default value and ``PATTERN=VALUE`` overrides; the last pattern that matches a name wins."""

    default: float
    overrides: tuple[tuple[Pattern, float], ...] = ()

    def value_for(self, name: str) -> float:
        """The tolerance for signal ``name``."""
        value = self.default
        for pattern, override in self.overrides:
            if pattern.match(name) is not None:
                value = override
        return value


def parse_rules(
    option: str, texts: Sequence[str] | None, default: float, upper: float | None
) -> ToleranceRules:
    """``--atol``/``--rtol`` values (``VALUE`` or ``PATTERN=VALUE``) as rules; PpcCosimError if malformed."""
    overrides: list[tuple[Pattern, float]] = []
    for text in texts or ():
        pattern, _, number = text.rpartition("=")
        try:
            value = float(number)
        except ValueError:
            raise PpcCosimError(
                f"{option} {text!r}: {number!r} is not a number; expected VALUE or PATTERN=VALUE"
            ) from None
        if not (value >= 0 and (upper is None or value < upper)):
            bound = f"0 <= {option[2:]} < {upper:g}" if upper is not None else f"{option[2:]} >= 0"
            raise PpcCosimError(f"{option} {text!r}: expected {bound}")
        if pattern:
            overrides.append((Pattern(pattern), value))
        else:
            default = value
    return ToleranceRules(default, tuple(overrides))


def _range_extreme(y: np.ndarray, lo: np.ndarray, hi: np.ndarray, op: np.ufunc) -> np.ndarray:
    """op over y[lo:hi] for every (lo, hi) with lo < hi (a sparse table, O(n log w)); NaN where empty."""
    length = hi - lo
    result = np.full(lo.shape, np.nan)
    filled = length > 0
    if not filled.any():
        return result
    level_of = np.zeros(lo.shape, dtype=int)
    level_of[filled] = np.floor(np.log2(length[filled])).astype(int)
    table = y
    for level in range(int(level_of[filled].max()) + 1):
        if level:
            half = 1 << (level - 1)
            table = op(table[:-half], table[half:])
        chosen = filled & (level_of == level)
        if chosen.any():
            width = 1 << level
            result[chosen] = op(table[lo[chosen]], table[hi[chosen] - width])
    return result


def window_extremes(
    t_ref: np.ndarray, y_ref: np.ndarray, t: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of the reference polyline over [t - dt, t + dt] for every t."""
    lo = np.searchsorted(t_ref, t - dt, side="left")
    hi = np.searchsorted(t_ref, t + dt, side="right")
    ends = np.interp(t - dt, t_ref, y_ref), np.interp(t + dt, t_ref, y_ref)
    low = np.minimum(*ends)
    high = np.maximum(*ends)
    inside_min = _range_extreme(y_ref, lo, hi, np.minimum)
    inside_max = _range_extreme(y_ref, lo, hi, np.maximum)
    has_inside = hi > lo
    low = np.where(has_inside, np.minimum(low, inside_min), low)
    high = np.where(has_inside, np.maximum(high, inside_max), high)
    return low, high


def band(
    t_ref: np.ndarray, y_ref: np.ndarray, index: np.ndarray, atol: float, rtol: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the tolerance band at the reference samples ``index`` (module docstring)."""
    if dt > 0:
        low, high = window_extremes(t_ref, y_ref, t_ref[index], dt)
    else:
        low = high = y_ref[index]
    return low - atol - rtol * np.abs(low), high + atol + rtol * np.abs(high)

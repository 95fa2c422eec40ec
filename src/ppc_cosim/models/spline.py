"""Interpolants of a table (t_k, y_k) with their exact first and second derivatives (plain numpy).

:class:`NaturalCubicSpline` passes through the rows with y'' = 0 at the ends;
:class:`QuinticViaPoints` goes from row to row at rest (y' = y'' = 0 at every row).

Natural cubic spline:

On [t_k, t_k+1], with h = t_k+1 - t_k, A = (t_k+1 - t) / h, B = (t - t_k) / h and
M_k = y''(t_k):

    y(t)   = A y_k + B y_k+1 + ((A^3 - A) M_k + (B^3 - B) M_k+1) h^2 / 6
    y'(t)  = (y_k+1 - y_k) / h - (3 A^2 - 1) h M_k / 6 + (3 B^2 - 1) h M_k+1 / 6
    y''(t) = A M_k + B M_k+1

The M_k solve the tridiagonal system of C2 continuity with M_0 = M_N-1 = 0 (the
natural end conditions), so y is twice continuously differentiable and y', y''
are the derivatives of the interpolant itself, not separate estimates.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NaturalCubicSpline", "QuinticViaPoints", "TableInterpolant"]


def _checked_table(knots: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(knots, values) as float arrays; ValueError unless >= 2 strictly increasing knots, a row each."""
    knots, values = np.asarray(knots, dtype=float), np.asarray(values, dtype=float)
    if knots.ndim != 1 or knots.size < 2 or not np.all(np.diff(knots) > 0):
        raise ValueError("the knots must be at least 2 strictly increasing times")
    if values.shape[0] != knots.size:
        raise ValueError("one row of values per knot")
    return knots, values


class TableInterpolant:
    """Rows (t_k, y_k) and the segment [t_k, t_k+1] of any time."""

    def __init__(self, knots: np.ndarray, values: np.ndarray) -> None:
        self.knots, self.values = _checked_table(knots, values)

    @property
    def span(self) -> tuple[float, float]:
        """(first knot, last knot): where the interpolant is defined."""
        return float(self.knots[0]), float(self.knots[-1])

    def segments(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(times (N,), segment index k (N,), segment length h (N, 1)) of every element of ``times``."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        k = np.clip(np.searchsorted(self.knots, times, side="right") - 1, 0, self.knots.size - 2)
        return times, k, (self.knots[k + 1] - self.knots[k])[:, None]

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        """(y, y', y'') at every element of ``times`` (within :attr:`span`): three (len(times), m) arrays."""
        raise NotImplementedError


class NaturalCubicSpline(TableInterpolant):
    """The C2 piecewise cubic through ``values`` (N, m) at the increasing ``knots`` (N,), N >= 2."""

    def __init__(self, knots: np.ndarray, values: np.ndarray) -> None:
        super().__init__(knots, values)
        self.second = _natural_second_derivatives(self.knots, self.values)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y, y', y'') at every element of ``times`` (within :attr:`span`): three (len(times), m) arrays."""
        times, k, h = self.segments(times)
        a = (self.knots[k + 1][:, None] - times[:, None]) / h
        b = 1.0 - a
        y0, y1 = self.values[k], self.values[k + 1]
        m0, m1 = self.second[k], self.second[k + 1]
        y = a * y0 + b * y1 + ((a**3 - a) * m0 + (b**3 - b) * m1) * h**2 / 6.0
        dy = (y1 - y0) / h - (3.0 * a**2 - 1.0) * h * m0 / 6.0 + (3.0 * b**2 - 1.0) * h * m1 / 6.0
        ddy = a * m0 + b * m1
        return y, dy, ddy


class QuinticViaPoints(TableInterpolant):
    """Rest-to-rest quintics between consecutive rows: with s = (t - t_k) / h and d = y_k+1 - y_k,

        y = y_k + d (10 s^3 - 15 s^4 + 6 s^5),  y' = d (30 s^2 - 60 s^3 + 30 s^4) / h,
        y'' = d (60 s - 180 s^2 + 120 s^3) / h^2,

    so y' = y'' = 0 at every row: C2, passing every row at rest.
    """

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y, y', y'') at every element of ``times`` (within :attr:`span`): three (len(times), m) arrays."""
        times, k, h = self.segments(times)
        s = (times[:, None] - self.knots[k][:, None]) / h
        d = self.values[k + 1] - self.values[k]
        y = self.values[k] + d * s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        dy = d * s**2 * (30.0 - 60.0 * s + 30.0 * s**2) / h
        ddy = d * s * (60.0 - 180.0 * s + 120.0 * s**2) / h**2
        return y, dy, ddy


def _natural_second_derivatives(knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """M_k = y''(t_k), (N, m), of the natural spline (M_0 = M_N-1 = 0), by the Thomas algorithm.

    Row k (1 <= k <= N-2): h_k-1 M_k-1 / 6 + (h_k-1 + h_k) M_k / 3 + h_k M_k+1 / 6
    = (y_k+1 - y_k) / h_k - (y_k - y_k-1) / h_k-1.
    """
    second = np.zeros_like(values)
    inner = knots.size - 2
    if inner < 1:
        return second
    h = np.diff(knots)
    slopes = np.diff(values, axis=0) / h[:, None]
    rhs = slopes[1:] - slopes[:-1]  # (inner, m)
    diagonal = (h[:-1] + h[1:]) / 3.0
    lower, upper = h[:-1] / 6.0, h[1:] / 6.0  # lower[k] multiplies M_k-1, upper[k] M_k+1 (row k)
    scaled_upper = np.empty(inner)
    scaled_rhs = np.empty_like(rhs)
    scaled_upper[0], scaled_rhs[0] = upper[0] / diagonal[0], rhs[0] / diagonal[0]
    for k in range(1, inner):
        pivot = diagonal[k] - lower[k] * scaled_upper[k - 1]
        scaled_upper[k] = upper[k] / pivot
        scaled_rhs[k] = (rhs[k] - lower[k] * scaled_rhs[k - 1]) / pivot
    for k in range(inner - 2, -1, -1):
        scaled_rhs[k] -= scaled_upper[k] * scaled_rhs[k + 1]
    second[1:-1] = scaled_rhs
    return second

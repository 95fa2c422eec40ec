"""Comparing the matched signals of two result files, each within its tolerance.

Per signal, over the reference samples of the common time range: d = |b - a| (at a
repeated time of the compared file, the smaller of its two limits), the maximum of d
and its time, the maximum of d / |a| over the samples where a != 0, the first time b
leaves the tolerance band (:mod:`.tolerance`) and a verdict. NaN on both sides at a
sample is agreement; NaN on one side is a difference of inf.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TypedDict

import numpy as np

from .grids import Alignment, align
from .matching import Matching, Pair, match_signals
from .names import Pattern
from .reader import ResultFile, Signal
from .tolerance import DEFAULT_ATOL, DEFAULT_RTOL, ToleranceRules, band

__all__ = ["Settings", "Trace", "SignalComparison", "FileComparison", "compare_results"]


@dataclass(frozen=True)
class Settings:
    """What to compare and how: tolerances, the tube (None: the alignment's default), names."""

    atol: ToleranceRules = field(default_factory=lambda: ToleranceRules(DEFAULT_ATOL))
    rtol: ToleranceRules = field(default_factory=lambda: ToleranceRules(DEFAULT_RTOL))
    tube: float | None = None
    maps: Sequence[tuple[Pattern, str]] = ()
    selection: Sequence[Pattern] = ()
    keep_traces: bool = False


@dataclass(frozen=True)
class Trace:
    """The arrays behind one signal's verdict, kept for the figures."""

    time: np.ndarray
    reference: np.ndarray
    other: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    other_time: np.ndarray
    other_values: np.ndarray


@dataclass(frozen=True)
class SignalComparison:
    """One signal's differences and verdict."""

    name: str
    other: str
    how: str
    samples: int
    max_abs: float
    time_of_max: float
    max_rel: float
    first_out: float | None
    samples_out: int
    atol: float
    rtol: float
    tube: float
    ok: bool
    grid: str
    trace: Trace | None = field(default=None, repr=False)


class _Identity(TypedDict):
    """The fields of a SignalComparison known before comparing: the names and the tolerance."""

    name: str
    other: str
    how: str
    atol: float
    rtol: float
    tube: float


@dataclass
class FileComparison:
    """A compared file against the reference: the matching, the time grids and every signal's result."""

    reference: ResultFile
    other: ResultFile
    matching: Matching
    grids: list[Alignment]
    signals: list[SignalComparison]

    @property
    def failed(self) -> list[SignalComparison]:
        """The signals outside their tolerance."""
        return [s for s in self.signals if not s.ok]

    @property
    def ok(self) -> bool:
        """True when every compared signal is within its tolerance."""
        return not self.failed


def _differences(a: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    d = np.minimum(np.abs(left - a), np.abs(right - a))
    missing_a = np.isnan(a)
    d = np.where(np.isnan(d), np.inf, d)
    both_missing = missing_a & (np.isnan(left) | np.isnan(right))
    return np.where(both_missing, 0.0, d)


def _inside(value: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    return (value >= lower) & (value <= upper)


def _compare_signal(
    pair: Pair,
    ref_sig: Signal,
    other_sig: Signal,
    files: tuple[ResultFile, ResultFile],
    grid: Alignment,
    settings: Settings,
) -> SignalComparison:
    t_a, t_b = files[0].time(ref_sig), files[1].time(other_sig)
    atol, rtol = settings.atol.value_for(pair.reference), settings.rtol.value_for(pair.reference)
    tube = grid.default_tube() if settings.tube is None else settings.tube
    common = _Identity(name=pair.reference, other=pair.other, how=pair.how, atol=atol, rtol=rtol, tube=tube)
    if grid.samples == 0:
        return SignalComparison(
            **common, samples=0, max_abs=np.nan, time_of_max=np.nan, max_rel=np.nan,
            first_out=None, samples_out=0, ok=False, grid="no common time range",
        )  # fmt: skip
    time = t_a[grid.index_a]
    a = ref_sig.values[grid.index_a]
    left, right = grid.limits(t_a, t_b, other_sig.values)
    d = _differences(a, left, right)
    lower, upper = band(t_a, ref_sig.values, grid.index_a, atol, rtol, tube)
    ok = _inside(left, lower, upper) | _inside(right, lower, upper) | (d == 0)
    worst = int(np.argmax(d))
    nonzero = (a != 0) & np.isfinite(a)
    max_rel = float(np.max(d[nonzero] / np.abs(a[nonzero]))) if nonzero.any() else float("nan")
    out = np.flatnonzero(~ok)
    trace = None
    if settings.keep_traces:
        trace = Trace(time, a, right, lower, upper, t_b, other_sig.values)
    return SignalComparison(
        **common,
        samples=int(a.size),
        max_abs=float(d[worst]),
        time_of_max=float(time[worst]),
        max_rel=max_rel,
        first_out=float(time[out[0]]) if out.size else None,
        samples_out=int(out.size),
        ok=not out.size,
        grid=grid.kind,
        trace=trace,
    )


def compare_results(
    reference: ResultFile, other: ResultFile, settings: Settings | None = None
) -> FileComparison:
    """Match the signals of ``other`` to ``reference`` and compare each pair (module docstring)."""
    settings = settings or Settings()
    matching = match_signals(
        {n: s.header for n, s in reference.signals.items()},
        {n: s.header for n, s in other.signals.items()},
        hints=(reference.hint, other.hint),
        maps=settings.maps,
        selection=settings.selection,
    )
    grids: dict[tuple[int, int], Alignment] = {}
    results = []
    for pair in matching.pairs:
        ref_sig, other_sig = reference.signals[pair.reference], other.signals[pair.other]
        key = (ref_sig.block, other_sig.block)
        if key not in grids:
            grids[key] = align(reference.times[key[0]], other.times[key[1]])
        results.append(_compare_signal(pair, ref_sig, other_sig, (reference, other), grids[key], settings))
    return FileComparison(reference, other, matching, list(grids.values()), results)

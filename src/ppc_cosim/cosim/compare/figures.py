"""``--figure DIR``: per signal, the two curves over the tolerance band, and their difference (in the
formats of ``--figure-format`` and ``--dpi``, PNG unless told otherwise).

Top panel: the reference a(t), the compared signal as its file has it, and the band
[lower, upper] shaded. Bottom panel: b - a on the reference's times with the band
minus a (the allowed difference) shaded, and a line at the first time b leaves it.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from .comparison import FileComparison, SignalComparison

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..plotting import FigureOptions

__all__ = ["figure_name", "figure_stem", "draw_figures"]


def figure_stem(signal: str) -> str:
    """A file name for ``signal`` without its extension: ``plant.q[1]`` -> ``plant.q_1``."""
    return re.sub(r"[^\w.-]+", "_", signal).strip("_")


def figure_name(signal: str) -> str:
    """The PNG file name for ``signal``: ``plant.q[1]`` -> ``plant.q_1.png``."""
    return figure_stem(signal) + ".png"


def _draw(plt: ModuleType, comparison: FileComparison, signal: SignalComparison) -> Figure:
    trace = signal.trace
    assert trace is not None
    ref, other = comparison.reference.path.name, comparison.other.path.name
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6), constrained_layout=True)
    shown = (trace.other_time >= trace.time[0]) & (trace.other_time <= trace.time[-1])
    top.fill_between(
        trace.time, trace.lower, trace.upper, color="C2", alpha=0.25, lw=0, label="tolerance band"
    )
    top.plot(trace.time, trace.reference, color="C0", lw=1.0, label=f"a: {ref}")
    top.plot(
        trace.other_time[shown], trace.other_values[shown], color="C3", lw=0.8, ls="--", label=f"b: {other}"
    )
    top.set_ylabel(signal.name)
    top.legend(loc="best", fontsize=8)
    difference = trace.other - trace.reference
    bottom.fill_between(
        trace.time, trace.lower - trace.reference, trace.upper - trace.reference,
        color="C2", alpha=0.25, lw=0, label="allowed",
    )  # fmt: skip
    bottom.plot(trace.time, difference, color="C3", lw=0.8, label="b - a")
    if signal.first_out is not None:
        bottom.axvline(signal.first_out, color="k", lw=0.8, ls=":", label=f"first out {signal.first_out:g} s")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("b - a")
    bottom.legend(loc="best", fontsize=8)
    tube = f", tube +-{signal.tube:g} s" if signal.tube else ""
    verdict = "within tolerance" if signal.ok else f"outside the tolerance from t = {signal.first_out:g} s"
    fig.suptitle(f"{signal.name}: {verdict} (atol {signal.atol:g}, rtol {signal.rtol:g}{tube})", fontsize=10)
    return fig


def draw_figures(
    out_dir: str | Path,
    comparisons: Sequence[FileComparison],
    every_signal: bool = False,
    options: FigureOptions | None = None,
) -> list[Path]:
    """Draw the failing signals (every signal with ``every_signal``) into ``out_dir`` in the formats of
    ``options``; return the files.

    With several compared files, each file's figures go to ``out_dir/<compared file's stem>/``.
    """
    from ..plotting import pyplot, save_figure

    plt = pyplot()
    out_dir = Path(out_dir)
    written: list[Path] = []
    for comparison in comparisons:
        folder = out_dir / comparison.other.path.stem if len(comparisons) > 1 else out_dir
        chosen = [s for s in comparison.signals if (every_signal or not s.ok) and s.trace is not None]
        if chosen:
            folder.mkdir(parents=True, exist_ok=True)
        for signal in chosen:
            written += save_figure(_draw(plt, comparison, signal), folder, figure_stem(signal.name), options)
    return written

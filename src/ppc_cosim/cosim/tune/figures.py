"""Figures of a tuning (matplotlib, Agg backend), from the rows of trials.csv; each figure in the
formats of :class:`~ppc_cosim.cosim.plotting.FigureOptions` (PNG unless told otherwise).

* ``pareto.png``: per controller, every completed trial's tracking error (the
  first objective, log scale) against the chattering and against the control
  energy; feasible trials filled, infeasible ones faint crosses, the
  non-dominated feasible trials joined (the Pareto front of the trials), the
  default gains (trial 0) a black star, the best feasible trial a ring;
* ``history.png``: each trial's first objective by trial number (feasible
  filled, infeasible faint) and the best feasible value so far, per controller.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..plotting import FigureOptions, pyplot, save_figure
from .spec import TuneSpec

__all__ = ["make_tune_figures", "pareto_front"]

Row = dict[str, object]
AXES = (
    ("chattering", "chattering: total variation of tau (N m/s)"),
    ("control_energy", "control energy (N² m² s)"),
)


def _value(row: Row, name: str) -> float:
    value = row.get(name)
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else math.nan


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) and v > 0.0 for v in values)


def _runs(rows: Sequence[Row]) -> list[str]:
    names: list[str] = []
    for row in rows:
        if str(row["controller"]) not in names:
            names.append(str(row["controller"]))
    return names


def pareto_front(points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """The points no other point is at least as good as in both coordinates (both minimised), by x."""
    front: list[tuple[float, float]] = []
    for x, y in sorted(set(points)):
        if not front or y < front[-1][1]:
            front.append((x, y))
    return front


def make_tune_figures(
    rows: Sequence[Row], spec: TuneSpec, out_dir: Path, options: FigureOptions | None = None
) -> list[Path]:
    """Draw pareto and history into ``out_dir`` in the formats of ``options``; return the files."""
    plt = pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    done = [r for r in rows if r["status"] != "pending"]
    if not done:
        return []
    written: list[Path] = []
    for stem, draw in (("pareto", _pareto_figure), ("history", _history_figure)):
        written += save_figure(draw(plt, done, spec.objectives[0]), out_dir, stem, options)
    return written


def _pareto_figure(plt: Any, rows: Sequence[Row], objective: str) -> Any:
    runs = _runs(rows)
    fig, axes = plt.subplots(1, len(AXES), figsize=(6.2 * len(AXES), 4.8), squeeze=False)
    for ax, (x_name, x_label) in zip(axes[0], AXES, strict=True):
        for i, run in enumerate(runs):
            _pareto_panel(
                ax, [r for r in rows if r["controller"] == run], run, f"C{i % 10}", x_name, objective
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(x_label)
        ax.set_ylabel(f"{objective} (m)" if objective.startswith("rms") else objective)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8, loc="best")
    fig.suptitle(
        "Trials of every controller: tracking error against chattering and energy "
        "(filled: feasible, x: infeasible, line: Pareto front, star: default gains, ring: best)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def _pareto_panel(ax: Any, rows: Sequence[Row], run: str, color: str, x_name: str, objective: str) -> None:
    points = [(r, _value(r, x_name), _value(r, objective)) for r in rows if r["status"] == "ok"]
    points = [(r, x, y) for r, x, y in points if _finite(x, y)]
    good = [(x, y) for r, x, y in points if r["feasible"] is True]
    bad = [(x, y) for r, x, y in points if r["feasible"] is not True]
    if good:
        ax.plot(
            *zip(*good, strict=True), "o", color=color, ms=4, alpha=0.7, label=f"{run} ({len(good)} feasible)"
        )
        ax.plot(*zip(*pareto_front(good), strict=True), "-", color=color, lw=1.5, drawstyle="steps-post")
    if bad:
        ax.plot(
            *zip(*bad, strict=True),
            "x",
            color=color,
            ms=4,
            alpha=0.3,
            label=None if good else f"{run} (none feasible)",
        )
    for r, x, y in points:
        if r["trial"] == 0:
            ax.plot([x], [y], "*", color="black", ms=11, mfc=color)
        if r["best"] is True:
            ax.plot([x], [y], "o", ms=12, mfc="none", mec=color, mew=2)


def _history_figure(plt: Any, rows: Sequence[Row], objective: str) -> Any:
    runs = _runs(rows)
    fig, ax = plt.subplots(figsize=(8.5, 4.8))
    for i, run in enumerate(runs):
        color = f"C{i % 10}"
        mine = sorted((r for r in rows if r["controller"] == run), key=lambda r: int(r["trial"]))  # type: ignore[call-overload]
        xs, best, so_far = [], [], math.inf
        for r in mine:
            y = _value(r, objective)
            feasible = r["feasible"] is True and _finite(y)
            if _finite(y):
                ax.plot(
                    [r["trial"]],
                    [y],
                    "o" if feasible else "x",
                    color=color,
                    ms=3,
                    alpha=0.6 if feasible else 0.25,
                )
            if feasible:
                so_far = min(so_far, y)
            if math.isfinite(so_far):
                xs.append(r["trial"])
                best.append(so_far)
        ax.plot(
            xs, best, "-", color=color, lw=2, drawstyle="steps-post", label=f"{run}: best feasible so far"
        )
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"{objective} (m)" if objective.startswith("rms") else objective)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Optimisation history (dots: feasible trials, x: infeasible)", fontsize=10)
    fig.tight_layout()
    return fig

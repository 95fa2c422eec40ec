"""Figures and tables of a sweep (matplotlib, Agg backend), from the rows of sweep.csv; each figure
in the formats of :class:`~ppc_cosim.cosim.plotting.FigureOptions` (PNG unless told otherwise).

* ``rms_vs_LABEL.png``: the end-effector RMS error (rms_ee, paper eq. 34 over
  the window, log scale) against each swept parameter, one panel per run
  (controller), one line per combination of the other swept values; a run
  that did not complete is a red cross at the bottom of its panel;
* ``envelope_map.png``: where each controller first leaves the prescribed
  envelope: per run, a map over the first two swept parameters (a heat map
  for a grid, a scatter for Monte Carlo) coloured by the time of the first
  sample outside -dl psi(t) < e(t) < du psi(t); "in" where every sample of a
  completed run stays inside. With more than two swept parameters a cell
  shows the earliest exit over the others.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from ..plotting import FigureOptions, figure_folder, pyplot, save_figure
from ..scenario import SweepSpec

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.cm import ScalarMappable
    from matplotlib.figure import Figure

__all__ = ["make_sweep_figures", "format_sweep_tables", "safe_name"]


def safe_name(label: str) -> str:
    """A file-name form of a column label."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)


def _key(value: object) -> object:
    """A hashable, comparable form of a swept value as it comes from sweep.csv or a row."""
    return tuple(value) if isinstance(value, list) else value


def _text(value: object) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)


def _numbers(values: Sequence[object]) -> list[float]:
    """The values that are numbers (int or float, not bool), in order."""
    return [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)]


def _numeric(values: Sequence[object]) -> bool:
    return len(_numbers(values)) == len(values)


def _positions(values: Sequence[object]) -> dict[object, float]:
    """Where each axis value is drawn: at the value itself if every value is a number, else at its index."""
    numbers = _numbers(values)
    if len(numbers) == len(values):
        return {v: v for v in numbers}
    return {v: i for i, v in enumerate(values)}


def _runs(rows: Sequence[dict]) -> list[str]:
    names: list[str] = []
    for row in rows:
        if row["run"] not in names:
            names.append(str(row["run"]))
    return names


def _axis_values(rows: Sequence[dict], label: str) -> list[object]:
    values: list[object] = []
    for row in rows:
        v = _key(row[label])
        if v not in values:
            values.append(v)
    if _numeric(values):
        values.sort()
    return values


def _axis_label(spec: SweepSpec, label: str) -> str:
    p = next(p for p in spec.parameters if p.label == label)
    return f"{p.target} (x default)" if p.apply == "scale" and label == f"{p.target}.scale" else label


def _finite(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def make_sweep_figures(
    rows: Sequence[dict],
    spec: SweepSpec,
    out_dir: str | Path,
    stop: float | None = None,
    options: FigureOptions | None = None,
) -> list[Path]:
    """Draw rms_vs_LABEL for every swept parameter and envelope_map, in the formats of ``options``;
    return the files."""
    plt = pyplot()
    out_dir = figure_folder(out_dir)
    written: list[Path] = []
    if not rows:
        return written
    for label in spec.labels:
        written += save_figure(
            _rms_figure(plt, rows, spec, label), out_dir, f"rms_vs_{safe_name(label)}", options
        )
    written += save_figure(_envelope_figure(plt, rows, spec, stop), out_dir, "envelope_map", options)
    return written


def _panels(
    plt: ModuleType, count: int, width: float = 3.6, height: float = 3.2, sharey: bool = True
) -> tuple[Figure, list[Axes]]:
    columns = min(count, 4)
    lines = math.ceil(count / columns)
    fig, axes = plt.subplots(
        lines, columns, figsize=(width * columns, height * lines + 0.6), squeeze=False, sharey=sharey
    )
    flat = list(axes.ravel())
    for ax in flat[count:]:
        ax.set_visible(False)
    return fig, flat[:count]


def _rms_figure(plt: ModuleType, rows: Sequence[dict], spec: SweepSpec, label: str) -> Figure:
    runs = _runs(rows)
    others = [other for other in spec.labels if other != label]
    xs = _axis_values(rows, label)
    numeric = _numeric(xs)
    position = _positions(xs)
    groups: list[tuple] = []
    for row in rows:
        g = tuple(_key(row[o]) for o in others)
        if g not in groups:
            groups.append(g)
    as_lines = spec.mode == "grid" and len(groups) <= 8
    fig, axes = _panels(plt, len(runs))
    finite = [float(r["rms_ee"]) for r in rows if _finite(r["rms_ee"]) and r["rms_ee"] > 0]
    for ax, run in zip(axes, runs, strict=True):
        mine = [r for r in rows if r["run"] == run]
        failed = [r for r in mine if r["status"] != "ok"]
        if as_lines:
            for i, g in enumerate(groups):
                points = sorted(
                    (position[_key(r[label])], float(r["rms_ee"]))
                    for r in mine
                    if tuple(_key(r[o]) for o in others) == g and r["status"] == "ok" and _finite(r["rms_ee"])
                )
                name = ", ".join(f"{o} = {_text(v)}" for o, v in zip(others, g, strict=True)) or run
                if points:
                    x, y = zip(*points, strict=True)
                    ax.plot(x, y, "o-", color=f"C{i % 10}", ms=4, label=name)
        else:
            ok = [r for r in mine if r["status"] == "ok" and _finite(r["rms_ee"])]
            ax.plot(
                [position[_key(r[label])] for r in ok], [float(r["rms_ee"]) for r in ok], "o", ms=3, alpha=0.7
            )
        if failed:
            ax.plot(
                [position[_key(r[label])] for r in failed],
                [0.03] * len(failed),
                "x",
                color="red",
                ms=7,
                mew=2,
                transform=ax.get_xaxis_transform(),
                label="run failed",
            )
        ax.set_title(f"{run} ({len(failed)} of {len(mine)} failed)" if failed else run, fontsize=10)
        ax.set_xlabel(_axis_label(spec, label), fontsize=9)
        if not numeric:
            ax.set_xticks(range(len(xs)), [_text(v) for v in xs], rotation=30, fontsize=8)
        if finite:
            ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("RMS end-effector error |E| (m)")
    handles, names = [], []
    for ax in axes:
        for h, n in zip(*ax.get_legend_handles_labels(), strict=True):
            if n not in names:
                handles.append(h)
                names.append(n)
    if handles and (len(handles) > 1 or others):
        fig.legend(handles, names, loc="lower center", ncol=min(len(names), 4), fontsize=8, frameon=False)
    fig.suptitle(f"RMS end-effector error against {label}", fontsize=11)
    fig.tight_layout(rect=(0, 0.08 if handles else 0, 1, 0.95))
    return fig


def _cell(rows: Sequence[dict], x_label: str, x: object, y_label: str | None, y: object) -> list[dict]:
    """The rows at x (and y) of the first two swept parameters."""
    return [r for r in rows if _key(r[x_label]) == x and (y_label is None or _key(r[y_label]) == y)]


def _first_exit(rows: Sequence[dict]) -> tuple[float, bool, bool]:
    """(earliest first_violation_s or NaN, some run failed, some run never left and completed)."""
    times = [float(r["first_violation_s"]) for r in rows if _finite(r["first_violation_s"])]
    failed = any(r["status"] != "ok" for r in rows)
    inside = any(r["status"] == "ok" and not _finite(r["first_violation_s"]) for r in rows)
    return (min(times) if times else math.nan), failed, inside


def _envelope_figure(plt: ModuleType, rows: Sequence[dict], spec: SweepSpec, stop: float | None) -> Figure:
    from matplotlib.colors import LogNorm

    runs = _runs(rows)
    labels = spec.labels
    x_label = labels[0]
    y_label = labels[1] if len(labels) > 1 else None
    xs = _axis_values(rows, x_label)
    ys = _axis_values(rows, y_label) if y_label else [None]
    times = [float(r["first_violation_s"]) for r in rows if _finite(r["first_violation_s"])]
    top = stop if stop else (max(times) if times else 1.0)
    positive = [t for t in times if t > 0.0]
    bottom = min(10.0 ** math.floor(math.log10(min(positive))), 0.1 * top) if positive else 0.01 * top
    norm = LogNorm(bottom, top, clip=True)  # exits cluster early: a log scale keeps them apart
    cmap = plt.get_cmap("magma")
    fig, axes = _panels(plt, len(runs), width=3.8, height=3.4, sharey=False)
    image: ScalarMappable | None = None
    for ax, run in zip(axes, runs, strict=True):
        mine = [r for r in rows if r["run"] == run]
        if spec.mode == "grid":
            grid = np.full((len(ys), len(xs)), np.nan)
            for j, y in enumerate(ys):
                for i, x in enumerate(xs):
                    cell = _cell(mine, x_label, x, y_label, y)
                    if not cell:
                        continue
                    first, failed, inside = _first_exit(cell)
                    grid[j, i] = first
                    if math.isnan(first):
                        text = "in" if inside and not failed else "fail"
                    else:
                        text = f"{first:.2g} s" + ("\nfail" if failed else "")
                    shade = norm(first) if not math.isnan(first) else 1.0
                    ax.text(
                        i,
                        j,
                        text,
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="white" if not math.isnan(first) and shade < 0.6 else "black",
                    )
            masked = np.ma.masked_invalid(grid)
            image = ax.imshow(
                masked, origin="lower", cmap=cmap, norm=norm, aspect="auto", interpolation="nearest"
            )
            ax.set_facecolor("#e8f4e8")
            ax.set_xticks(range(len(xs)), [_text(v) for v in xs], fontsize=8)
            ax.set_yticks(range(len(ys)), [_text(v) if v is not None else "" for v in ys], fontsize=8)
        else:
            x_pos = _positions(xs)
            y_pos = _positions(ys) if y_label else None
            left = [r for r in mine if _finite(r["first_violation_s"])]
            stayed = [r for r in mine if not _finite(r["first_violation_s"])]

            def coords(
                items: Sequence[dict],
                x_pos: dict[object, float] = x_pos,
                y_pos: dict[object, float] | None = y_pos,
            ) -> tuple[list[float], list[float]]:
                x = [x_pos[_key(r[x_label])] for r in items]
                y = (
                    [y_pos[_key(r[y_label])] for r in items]
                    if y_pos is not None
                    else [r["point"] for r in items]
                )
                return x, y

            if left:
                x, y = coords(left)
                image = ax.scatter(
                    x, y, c=[float(r["first_violation_s"]) for r in left], cmap=cmap, norm=norm, s=18
                )
            if stayed:
                x, y = coords(stayed)
                colours = ["red" if r["status"] != "ok" else "green" for r in stayed]
                ax.scatter(x, y, facecolors="none", edgecolors=colours, s=18)
        ax.set_title(run, fontsize=10)
        ax.set_xlabel(_axis_label(spec, x_label), fontsize=9)
        ax.set_ylabel(_axis_label(spec, y_label) if y_label else "", fontsize=9)
    if image is not None:
        bar = fig.colorbar(image, ax=axes, shrink=0.9, pad=0.02)
        bar.set_label("time of the first exit from the envelope (s)")
    note = (
        '"in": every sample inside the envelope; "fail": the run did not complete'
        if spec.mode == "grid"
        else "open green: never left; open red: failed without leaving"
    )
    fig.suptitle(f"Where each controller first leaves the prescribed envelope ({note})", fontsize=10)
    return fig


def format_sweep_tables(rows: Sequence[dict], spec: SweepSpec, metric: str = "rms_ee") -> str:
    """Markdown tables of a grid sweep: per run, ``metric`` over the first two swept parameters.

    A cell holds the metric (m, 3 digits), then ``left at T s`` if the run
    left the envelope and ``failed at T s`` if it did not complete. Other
    sweeps: one table of every row.
    """
    labels = spec.labels
    lines: list[str] = []

    def cell(items: Sequence[dict]) -> str:
        parts = []
        for r in items:
            bits = []
            if r["status"] == "ok" and _finite(r[metric]):
                bits.append(f"{float(r[metric]):.3g}")
            if _finite(r["first_violation_s"]):
                bits.append(f"left at {float(r['first_violation_s']):.3g} s")
            if r["status"] != "ok":
                end = float(r["end_s"]) if _finite(r["end_s"]) else math.nan
                bits.append(f"{r['status']} at {end:.3g} s" if not math.isnan(end) else str(r["status"]))
            parts.append(", ".join(bits) or "-")
        return "; ".join(parts)

    if spec.mode != "grid" or len(labels) > 2:
        head = ["run", *labels, metric, "first exit (s)", "status"]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for r in rows:
            values = [_text(_key(r[label])) for label in labels]
            m = f"{float(r[metric]):.3g}" if _finite(r[metric]) else "-"
            exit_ = f"{float(r['first_violation_s']):.3g}" if _finite(r["first_violation_s"]) else "-"
            lines.append("| " + " | ".join([str(r["run"]), *values, m, exit_, str(r["status"])]) + " |")
        return "\n".join(lines)
    x_label = labels[0]
    y_label = labels[1] if len(labels) > 1 else None
    xs = _axis_values(rows, x_label)
    ys = _axis_values(rows, y_label) if y_label else [None]
    for run in _runs(rows):
        mine = [r for r in rows if r["run"] == run]
        lines.append(f"**{run}**: {metric} (m)")
        lines.append("")
        corner = f"{x_label} \\ {y_label}" if y_label else x_label
        head = [corner, *(_text(y) if y is not None else metric for y in ys)]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for x in xs:
            cells = []
            for y in ys:
                cells.append(cell(_cell(mine, x_label, x, y_label, y)))
            lines.append("| " + " | ".join([_text(x), *cells]) + " |")
        lines.append("")
    return "\n".join(lines).rstrip()

"""What ``ppc-cosim run`` and ``paper`` print after the runs: a table that says only what the runs allow.

A run that covers the metrics window (paper eq. 34: 6-20 s by default) gets its RMS end-effector
errors; beside the paper's Table 4 only for one of the paper's scenarios (``paper_table4 = true``
in the file). A run that ends before the window does gets one line saying so, and the metrics the
covered part allows: the envelope, the convergence time, the torque, the control energy and,
if the run reaches into the window, the RMS error over the part of it that the run covers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .metrics import rms_error
from .results import format_table4, read_run_csv, vector_columns

if TYPE_CHECKING:
    from .runner import RunResult
    from .scenario import Scenario

__all__ = ["covers_window", "format_run_report", "partial_rms"]

_EPS = 1e-9
"""Tolerance of the window's ends against the grid's times, s (as in results.run_metrics)."""

WINDOWLESS = (
    ("envelope_violations", "violations"),
    ("envelope_worst_margin", "worst margin"),
    ("convergence_time_s", "converged (s)"),
    ("max_abs_tau", "max |tau| (N m)"),
    ("control_energy", "energy (N2m2s)"),
)
"""(summary.csv column, heading) of the metrics that need no window."""


def covers_window(scenario: Scenario) -> bool:
    """Whether the experiment spans the whole metrics window."""
    e, window = scenario.experiment, scenario.metrics.window
    return e.start <= window[0] + _EPS and e.stop >= window[1] - _EPS


def format_run_report(scenario: Scenario, results: Sequence[RunResult], title: str = "") -> str:
    """The table printed after the runs of ``scenario`` (``title``: a first line, if any)."""
    w0, w1 = scenario.metrics.window
    rows = [r.summary for r in results]
    head = [title] if title else []
    if covers_window(scenario):
        heading = f"RMS end-effector error over {w0:g}-{w1:g} s (paper eq. 34), m"
        if scenario.paper_table4:
            return format_table4(rows, "\n".join([*head, heading]))
        return "\n".join([*head, heading, _table(rows, [("rms_x", "x"), ("rms_y", "y"), ("rms_z", "z")])])
    stop = scenario.experiment.stop
    part = (max(w0, scenario.experiment.start), stop) if stop > w0 + _EPS else None
    note = (
        f"note: the runs end at {stop:g} s, before the metrics window {w0:g}-{w1:g} s ends: no RMS error over"
        f" the window (paper eq. 34), no chattering{', no Table 4' if scenario.paper_table4 else ''}; "
        + (f"the RMS error over {part[0]:g}-{part[1]:g} s instead" if part else "what the runs cover allows:")
    )
    columns = list(WINDOWLESS)
    if part:
        rows = [
            {**row, **partial_rms(result, scenario, part)} for row, result in zip(rows, results, strict=True)
        ]
        columns = [(f"part_rms_{a}", f"rms {a} (m)") for a in "xyz"] + columns
    return "\n".join([*head, note, _table(rows, columns)])


def partial_rms(result: RunResult, scenario: Scenario, part: tuple[float, float]) -> dict[str, float]:
    """{part_rms_x, _y, _z}: paper eq. 34 over ``part`` (s) of a completed run, from its CSV (NaN if
    the run did not complete or records no end-effector positions)."""
    blank = {f"part_rms_{a}": math.nan for a in "xyz"}
    if not result.ok or result.csv is None:
        return blank
    frame = read_run_csv(result.csv)
    spec = scenario.metrics
    ee = vector_columns(frame.columns, spec.plant, "ee")
    ee_ref = vector_columns(frame.columns, spec.reference, "ee_ref")
    if len(ee) < 3 or len(ee) != len(ee_ref):
        return blank
    time = frame["time"].to_numpy(dtype=float)
    values = rms_error(time, frame[ee].to_numpy(dtype=float), frame[ee_ref].to_numpy(dtype=float), part)
    return {f"part_rms_{a}": float(v) for a, v in zip("xyz", values[:3], strict=True)}


def _cell(value: object) -> str:
    """A number in 4 significant digits, "-" for a blank (NaN)."""
    if isinstance(value, float) and math.isnan(value):
        return "-"
    if isinstance(value, float | int | np.floating):
        number = float(value)
        return f"{int(number)}" if number.is_integer() and abs(number) < 1e6 else f"{number:.4g}"
    return str(value)


def _table(rows: Sequence[Mapping[str, object]], columns: Sequence[tuple[str, str]]) -> str:
    """One line per run: its name, the ``columns`` (key, heading), and its status if not ok."""
    cells = [[str(row["run"]), *(_cell(row.get(key, math.nan)) for key, _ in columns)] for row in rows]
    headings = ["run", *(heading for _, heading in columns)]
    widths = [max(len(c) for c in column) for column in zip(headings, *cells, strict=True)]
    lines = [
        "  ".join(
            h.rjust(w) if i else h.ljust(w) for i, (h, w) in enumerate(zip(headings, widths, strict=True))
        )
    ]
    for row, line in zip(rows, cells, strict=True):
        text = "  ".join(
            c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(line, widths, strict=True))
        )
        status = row.get("status")
        lines.append(text + (f"  ({status}: {row.get('message', '')})" if status not in (None, "ok") else ""))
    return "\n".join(lines)

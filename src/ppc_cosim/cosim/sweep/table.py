"""sweep.csv: its columns, its cells, writing and reading it (docs/robustness.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from ..results import read_rows_csv, write_rows_csv

__all__ = ["SWEEP_METRIC_COLUMNS", "sweep_columns", "format_value", "write_sweep_csv", "read_sweep_csv"]

SWEEP_METRIC_COLUMNS = (
    "status",
    "rms_ee",
    "rms_x",
    "rms_y",
    "rms_z",
    "max_abs_e_after_transient",
    "envelope_violations",
    "envelope_worst_margin",
    "first_violation_s",
    "convergence_time_s",
    "max_abs_tau",
    "control_energy",
    "chattering",
    "transient_s",
    "end_s",
    "message",
    "algorithm",
    "rows",
    "wall_time_s",
)
"""sweep.csv columns after point, run and the swept values. rms_ee = |(rms_x, rms_y, rms_z)| (m);
first_violation_s: the first recorded t with a joint outside the envelope, also for a failed run (s);
end_s: the t of the last recorded row (s); the rest as in summary.csv (docs/scenarios.md)."""


def sweep_columns(labels: Sequence[str]) -> list[str]:
    """The sweep.csv header for swept-value columns ``labels``."""
    return ["point", "run", *labels, *SWEEP_METRIC_COLUMNS]


def format_value(value: object) -> str:
    """A cell of sweep.csv: shortest round-trip floats, lists as [a, b, c], NaN as empty."""
    if isinstance(value, tuple | list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def write_sweep_csv(path: str | Path, rows: Sequence[dict[str, object]], labels: Sequence[str]) -> Path:
    """Write sweep.csv: point, run, the swept values, then SWEEP_METRIC_COLUMNS."""
    return write_rows_csv(path, sweep_columns(labels), rows, format_value)


def read_sweep_csv(path: str | Path) -> list[dict[str, object]]:
    """sweep.csv as rows: numbers as float (blank as NaN), the text columns as str."""
    return read_rows_csv(path, "the sweep")

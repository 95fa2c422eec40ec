"""Result files: the run CSVs, summary.csv, the Table 4 comparison and the side-by-side table.

A run CSV is written by :class:`~ppc_cosim.cosim.recording.CsvRecorder` (a unique ``.part`` file
renamed to ``NAME.csv``, or ``NAME.failed.csv`` for a run that ended early). Columns: ``time``, then
``instance.variable`` (docs/fmu-interface.md). Numbers are written in Python's shortest round-trip
form, so reading a CSV gives back exactly the values the master recorded.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import PpcCosimError
from ..models.paper import TABLE4
from .metrics import (
    control_energy,
    convergence_time,
    envelope_margin,
    envelope_violations,
    max_abs_after,
    prescribed_envelope,
    rms_error,
    total_variation_rate,
)
from .output_dir import part_path, prepare_folder
from .recording import CsvRecorder, ResultWriteError, write_error
from .scenario import MetricsSpec

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "SUMMARY_COLUMNS",
    "CsvRecorder",
    "ResultWriteError",
    "read_run_csv",
    "read_rows_csv",
    "vector_columns",
    "joint_errors",
    "metric_columns",
    "envelope_margins",
    "run_metrics",
    "summary_row",
    "write_summary",
    "read_summary",
    "format_table4",
    "format_comparison",
]

SUMMARY_COLUMNS = (
    "run",
    "rms_x",
    "rms_y",
    "rms_z",
    "max_abs_e_after_transient",
    "transient_s",
    "envelope_violations",
    "envelope_worst_margin",
    "convergence_time_s",
    "max_abs_tau",
    "control_energy",
    "chattering",
    "status",
    "message",
    "algorithm",
    "rows",
    "wall_time_s",
)
"""summary.csv columns; units: m, m, m, rad, s, samples, 1, s, N m, N^2 m^2 s, N m/s (docs/scenarios.md)."""


def read_run_csv(path: str | Path) -> pd.DataFrame:
    """A run CSV as a pandas DataFrame (PpcCosimError if it is not one)."""
    import pandas as pd

    path = Path(path)
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise PpcCosimError(f"{path}: cannot read the run CSV: {exc}") from None
    if "time" not in frame.columns:
        raise PpcCosimError(f"{path}: no 'time' column; expected a ppc-cosim run CSV")
    return frame


def vector_columns(columns: Iterable[str], instance: str | None, variable: str) -> list[str]:
    """The columns ``instance.variable[1..n]`` in index order (empty if absent)."""
    if instance is None:
        return []
    prefix = f"{instance}.{variable}["
    found = []
    for name in columns:
        if name.startswith(prefix) and name.endswith("]") and name[len(prefix) : -1].isdigit():
            found.append((int(name[len(prefix) : -1]), name))
    return [name for _, name in sorted(found)]


def joint_errors(table: Mapping[str, np.ndarray], spec: MetricsSpec) -> np.ndarray | None:
    """e = plant.q - reference.q_ref, shape (N, joints), rad; None without both vectors (of one length)."""
    names = list(table.keys())
    q = vector_columns(names, spec.plant, "q")
    q_ref = vector_columns(names, spec.reference, "q_ref")
    if not q or len(q) != len(q_ref):
        return None
    return np.column_stack(
        [
            np.asarray(table[a], dtype=float) - np.asarray(table[b], dtype=float)
            for a, b in zip(q, q_ref, strict=True)
        ]
    )


def metric_columns(columns: Sequence[str], spec: MetricsSpec) -> list[str]:
    """The columns :func:`run_metrics` reads: time, plant q and ee, reference q_ref and ee_ref,
    controller tau (those of them present)."""
    wanted = [
        (spec.plant, "q"),
        (spec.plant, "ee"),
        (spec.reference, "q_ref"),
        (spec.reference, "ee_ref"),
        (spec.controller, "tau"),
    ]
    found = {name for instance, variable in wanted for name in vector_columns(columns, instance, variable)}
    return [name for name in columns if name == "time" or name in found]


def envelope_margins(table: Mapping[str, np.ndarray], spec: MetricsSpec) -> np.ndarray | None:
    """min(du - e/psi, e/psi + dl) of every row and joint (paper eq. 13; <= 0 outside), with psi(t) of
    eq. 12; None without plant.q and reference.q_ref or without the scenario's psi0 for those joints."""
    error = joint_errors(table, spec)
    if error is None:
        return None
    psi = prescribed_envelope(np.asarray(table["time"], dtype=float), spec, error.shape[1])
    return envelope_margin(error, psi, spec.dl, spec.du) if psi is not None else None


def _blank_metrics() -> dict[str, float]:
    return {key: math.nan for key in SUMMARY_COLUMNS[1:12]}


def run_metrics(table: Mapping[str, np.ndarray], spec: MetricsSpec) -> dict[str, float]:
    """The summary metrics of one run from its columns (a DataFrame or {column: array}).

    e = plant.q - reference.q_ref, Cartesian error = reference.ee_ref - plant.ee,
    tau = controller.tau. A metric whose columns are missing, or whose window
    the run does not cover, is NaN.
    """
    names = list(table.keys())
    time = np.asarray(table["time"], dtype=float)
    result = _blank_metrics()
    result["transient_s"] = spec.transient

    def matrix(cols: list[str]) -> np.ndarray:
        return np.column_stack([np.asarray(table[c], dtype=float) for c in cols])

    ee = vector_columns(names, spec.plant, "ee")
    ee_ref = vector_columns(names, spec.reference, "ee_ref")
    tau = vector_columns(names, spec.controller, "tau")
    covered = time.size > 1 and time[0] <= spec.window[0] + 1e-9 and time[-1] >= spec.window[1] - 1e-9
    if ee and len(ee) == len(ee_ref) and covered:
        result["rms_x"], result["rms_y"], result["rms_z"] = (
            float(v) for v in rms_error(time, matrix(ee), matrix(ee_ref), spec.window)[:3]
        )
    error = joint_errors(table, spec)
    if error is not None:
        if time[-1] >= spec.transient:
            result["max_abs_e_after_transient"] = float(np.max(max_abs_after(time, error, spec.transient)))
        psi = prescribed_envelope(time, spec, error.shape[1])
        if psi is not None:
            count, worst = envelope_violations(error, psi, spec.dl, spec.du)
            result["envelope_violations"], result["envelope_worst_margin"] = count, worst
        threshold = np.broadcast_to(np.asarray(spec.convergence_threshold, dtype=float), (error.shape[1],))
        result["convergence_time_s"] = convergence_time(time, error, threshold)
    if tau:
        torque = matrix(tau)
        result["max_abs_tau"] = float(np.max(np.abs(torque)))
        # Row k holds the torque output in the step ending at t_k, i.e. held over
        # [t_(k-1), t_k]; control_energy wants row k held over [t_k, t_(k+1)].
        held = np.vstack([torque[1:], torque[-1:]])
        result["control_energy"] = control_energy(time, held)
        if covered:
            result["chattering"] = total_variation_rate(time, torque, spec.window)
    return result


def summary_row(
    name: str,
    status: str,
    message: str,
    table: Mapping[str, np.ndarray] | None,
    spec: MetricsSpec,
    algorithm: str = "",
    wall_time: float = math.nan,
) -> dict[str, object]:
    """One summary.csv row; metrics only for a completed run (a failed run's are blank)."""
    row: dict[str, object] = {"run": name}
    metrics = run_metrics(table, spec) if (status == "ok" and table is not None) else _blank_metrics()
    row.update(metrics)
    rows = len(table["time"]) if table is not None else 0
    row.update(status=status, message=message, algorithm=algorithm, rows=rows, wall_time_s=wall_time)
    return row


def _cell(value: object) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def write_rows_csv(
    path: str | Path,
    columns: Sequence[str],
    rows: Sequence[Mapping[str, object]],
    cell: Callable[[object], str] = _cell,
) -> Path:
    """Write ``rows`` under ``columns`` to a CSV file, atomically (a unique .part file renamed at the
    end); ResultWriteError (one line) if it cannot be written, leaving no .part file."""
    path = Path(path)
    prepare_folder(path.parent)
    part = part_path(path)
    try:
        with part.open("x", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream, lineterminator="\n")
            writer.writerow(columns)
            for row in rows:
                writer.writerow([cell(row.get(key, "")) for key in columns])
        os.replace(part, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            part.unlink(missing_ok=True)
        raise write_error(path, exc) from None
    return path


def write_summary(path: str | Path, rows: Sequence[Mapping[str, object]]) -> Path:
    """Write summary.csv (SUMMARY_COLUMNS; NaN as an empty cell)."""
    return write_rows_csv(path, SUMMARY_COLUMNS, rows)


def read_summary(path: str | Path) -> list[dict[str, object]]:
    """summary.csv as a list of rows (numbers as float, blanks as NaN)."""
    rows = read_rows_csv(path, "the summary")
    if rows and "run" not in rows[0]:
        raise PpcCosimError(f"{path}: no 'run' column; expected a ppc-cosim summary.csv")
    return rows


TEXT_COLUMNS = ("run", "status", "message", "algorithm")
"""The columns of summary.csv and sweep.csv that hold text; the others hold numbers."""


def read_rows_csv(path: str | Path, what: str) -> list[dict[str, object]]:
    """A CSV of rows: the TEXT_COLUMNS as str, the others as float (blank as NaN) where they parse."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
    except OSError as exc:
        raise PpcCosimError(f"{path}: cannot read {what}: {exc.strerror}") from None
    return [{key: _parse_cell(key, value) for key, value in row.items()} for row in rows]


def _parse_cell(key: str, value: str) -> object:
    if key in TEXT_COLUMNS:
        return value
    try:
        return float(value) if value != "" else math.nan
    except ValueError:
        return value


def _num(value: object, width: int = 11) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "-".rjust(width)
    if isinstance(value, int) or (isinstance(value, float) and value.is_integer() and abs(value) < 1e6):
        return f"{int(value):{width}d}"
    if isinstance(value, float):
        return f"{value:{width}.4e}"
    return str(value).rjust(width)


def format_table4(
    rows: Sequence[Mapping[str, object]], title: str, paper: Mapping[str, Sequence[float]] = TABLE4
) -> str:
    """Table 4 (RMS end-effector error over the window, m): the paper's beside the measured, and the ratio."""
    lines = [
        title,
        f"{'controller':<11} {'axis':<4} {'paper':>11} {'measured':>11} {'measured/paper':>15}",
    ]
    for row in rows:
        name = str(row["run"])
        reference = paper.get(name)
        for axis, key in enumerate(("rms_x", "rms_y", "rms_z")):
            measured = row.get(key, math.nan)
            measured = float(measured) if isinstance(measured, int | float) else math.nan
            ref = reference[axis] if reference else math.nan
            ratio = measured / ref if reference and not math.isnan(measured) else math.nan
            label = name if axis == 0 else ""
            ratio_text = "-".rjust(15) if math.isnan(ratio) else f"{ratio:15.3g}"
            lines.append(f"{label:<11} {'xyz'[axis]:<4} {_num(ref)} {_num(measured)} {ratio_text}")
        if row.get("status") not in (None, "ok"):
            lines.append(f"{'':<11} run {row.get('status')}: {row.get('message', '')}")
    return "\n".join(lines)


def format_comparison(summaries: Mapping[str, Sequence[Mapping[str, object]]], metrics: Sequence[str]) -> str:
    """Side-by-side table: one line per (run, metric), one column per result folder."""
    labels = list(summaries)
    runs: list[str] = []
    for rows in summaries.values():
        for row in rows:
            if row["run"] not in runs:
                runs.append(str(row["run"]))
    width = max([11, *(len(label) for label in labels)])
    header = f"{'run':<11} {'metric':<26} " + " ".join(label.rjust(width) for label in labels)
    lines = [header, "-" * len(header)]
    for run in runs:
        for i, metric in enumerate(metrics):
            cells = []
            for label in labels:
                found = next((r for r in summaries[label] if r["run"] == run), None)
                cells.append(_num(found.get(metric, math.nan) if found else math.nan, width))
            lines.append(f"{run if i == 0 else '':<11} {metric:<26} " + " ".join(cells))
    return "\n".join(lines)

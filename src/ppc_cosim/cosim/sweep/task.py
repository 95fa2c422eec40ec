"""One run of a sweep as one Dask task: :func:`run_sweep_task` runs it in its worker and returns the
summary row plus the sweep columns (and, with keep_rows, the recorded rows)."""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ...errors import PpcCosimError
from ..results import envelope_margins, summary_row
from ..runner import execute
from ..scenario import MetricsSpec, SweepRun

__all__ = ["TaskResult", "failed_result", "run_sweep_task", "sweep_row"]


@dataclass
class TaskResult:
    """What one task sends back: the summary row and sweep columns, the run's stderr, and
    (with keep_csv) its recorded rows."""

    name: str
    row: dict[str, object]
    log: str = ""
    data: np.ndarray | None = None
    columns: list[str] = field(default_factory=list)


def _extra_metrics(table: Mapping[str, np.ndarray] | None, spec: MetricsSpec, row: dict) -> dict:
    """rms_ee, first_violation_s and end_s (the last two also for a run that ended early)."""
    rms = [row.get(k, math.nan) for k in ("rms_x", "rms_y", "rms_z")]
    extra: dict[str, object] = {
        "rms_ee": math.sqrt(sum(float(v) ** 2 for v in rms)),
        "first_violation_s": math.nan,
        "end_s": math.nan,
    }
    if table is None or len(table["time"]) == 0:
        return extra
    time_ = np.asarray(table["time"], dtype=float)
    extra["end_s"] = float(time_[-1])
    with np.errstate(invalid="ignore"):
        margin = envelope_margins(table, spec)
        if margin is not None:
            outside = np.flatnonzero(np.any(~(margin > 0.0), axis=1))  # a NaN margin is outside
            if outside.size:
                extra["first_violation_s"] = float(time_[outside[0]])
    return extra


def sweep_row(run: SweepRun, labels: Sequence[str], summary: dict, extra: dict) -> dict[str, object]:
    """One sweep.csv row from a run's summary row and sweep columns."""
    row: dict[str, object] = {"point": run.point, "run": run.run}
    row.update(zip(labels, run.values, strict=True))
    row.update({k: v for k, v in summary.items() if k != "run"})
    row.update(extra)
    return row


def run_sweep_task(
    run: SweepRun, labels: Sequence[str], engine: str = "fmpy", keep_rows: bool = False
) -> TaskResult:
    """Run one co-simulation (in a Dask worker) with :func:`~ppc_cosim.cosim.runner.execute`;
    return its :class:`TaskResult`.

    Never raises for a failing FMU or an unknown engine: those are rows with
    status ``failed``. The FMUs' messages on stderr are captured into the
    result's ``log``.
    """
    plan = run.plan
    buffer = io.StringIO()
    with contextlib.redirect_stderr(buffer):
        try:
            result = execute(plan, engine, keep_outcome=True)
        except PpcCosimError as exc:  # an engine this worker does not know
            return failed_result(run, labels, "failed", str(exc))
    outcome = result.outcome
    table = outcome.table if outcome is not None else None
    row = sweep_row(run, labels, result.summary, _extra_metrics(table, plan.metrics, result.summary))
    data = outcome.data if keep_rows and outcome is not None else None
    return TaskResult(plan.name, row, buffer.getvalue(), data, plan.column_names)


def failed_result(run: SweepRun, labels: Sequence[str], status: str, message: str) -> TaskResult:
    """The TaskResult of a run that did not run (or whose task failed): ``status`` and ``message``."""
    plan = run.plan
    summary = summary_row(run.run, status, message, None, plan.metrics, plan.algorithm)
    return TaskResult(plan.name, sweep_row(run, labels, summary, _extra_metrics(None, plan.metrics, summary)))

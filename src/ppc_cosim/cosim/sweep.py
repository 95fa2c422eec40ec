"""Robustness sweeps: many co-simulations of one scenario on Dask, one summary row each.

A scenario's ``[sweep]`` table (docs/robustness.md) is resolved by
:func:`ppc_cosim.cosim.scenario.plan_sweep` into one :class:`~ppc_cosim.cosim.scenario.SweepRun`
per (point, run), every start value validated before anything runs. Each
becomes one Dask task, :func:`run_sweep_task`, that runs the co-simulation in
its worker process and returns the run's summary row (the same
:func:`ppc_cosim.cosim.results.summary_row` as ``ppc-cosim run``) plus a few sweep
columns, and with ``keep_csv`` the recorded rows, which the client writes.

The cluster is a :class:`dask.distributed.LocalCluster` on this machine's
cores (worker processes with one thread each: a pythonfmu FMU runs Python
inside the worker, so threads would serialise on the GIL and share
``sys.modules``), or an existing one given by its scheduler address. A
remote worker needs the package installed and the FMU files at the same
paths as the client (checked before anything is submitted).

Failures: a run whose FMU fails is a row with status ``failed`` and the
message (the task itself succeeds); a task whose worker dies is rescheduled
by Dask (``allowed-failures``), a task that raises is retried (``retries``);
a task that still fails is a ``failed`` row naming the Dask error. The sweep
always completes with one row per run.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import sys
import time
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ..errors import PpcCosimError
from .metrics import envelope_margin, performance_bound
from .results import CsvRecorder, summary_row, vector_columns
from .scenario import MetricsSpec, Scenario, SweepRun, SweepSpec, plan_sweep

__all__ = [
    "SWEEP_METRIC_COLUMNS",
    "TaskResult",
    "SweepResult",
    "SweepProgress",
    "sweep_columns",
    "sweep_row",
    "run_sweep_task",
    "dask_client",
    "run_sweep",
    "write_sweep_csv",
    "read_sweep_csv",
    "format_value",
]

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

DEFAULT_RETRIES = 2
"""Dask retries of a task that raised, and reschedules of a task whose worker died."""


def sweep_columns(labels: Sequence[str]) -> list[str]:
    """The sweep.csv header for swept-value columns ``labels``."""
    return ["point", "run", *labels, *SWEEP_METRIC_COLUMNS]


@dataclass
class TaskResult:
    """What one task sends back: the summary row and sweep columns, the run's stderr, and
    (with keep_csv) its recorded rows."""

    name: str
    row: dict[str, object]
    log: str = ""
    data: np.ndarray | None = None
    columns: list[str] = field(default_factory=list)


def _extra_metrics(table: dict[str, np.ndarray] | None, spec: MetricsSpec, row: dict) -> dict:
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
    names = list(table)
    q = vector_columns(names, spec.plant, "q")
    q_ref = vector_columns(names, spec.reference, "q_ref")
    if q and len(q) == len(q_ref) and spec.psi0 is not None and len(spec.psi0) == len(q):
        error = np.column_stack([table[a] - table[b] for a, b in zip(q, q_ref, strict=True)])
        psi_inf = np.broadcast_to(np.asarray(spec.psi_inf, dtype=float), (len(q),))
        psi = performance_bound(time_, spec.psi0, psi_inf, spec.mu)
        with np.errstate(invalid="ignore"):
            outside = np.flatnonzero(np.any(~(envelope_margin(error, psi, spec.dl, spec.du) > 0.0), axis=1))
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


def run_sweep_task(run: SweepRun, labels: Sequence[str], engine: str = "fmpy", keep_rows: bool = False):
    """Run one co-simulation (in a Dask worker); return its :class:`TaskResult`.

    Never raises for a failing FMU or an unknown engine: those are rows with
    status ``failed``. The FMUs' messages on stderr are captured into the
    result's ``log``.
    """
    from .runner import ENGINES

    plan = run.plan
    buffer = io.StringIO()
    table = None
    data = None
    with contextlib.redirect_stderr(buffer):
        try:
            if engine not in ENGINES:
                raise PpcCosimError(
                    f"unknown engine {engine!r} on this worker: expected one of {', '.join(sorted(ENGINES))}"
                )
            outcome = ENGINES[engine](plan, None, None)
        except PpcCosimError as exc:
            summary = summary_row(run.run, "failed", str(exc), None, plan.metrics, plan.algorithm)
        else:
            table = {name: outcome.data[:, i] for i, name in enumerate(outcome.columns)}
            summary = summary_row(
                run.run,
                outcome.status,
                outcome.message,
                table,
                plan.metrics,
                plan.algorithm,
                outcome.wall_time,
            )
            data = outcome.data if keep_rows else None
    row = sweep_row(run, labels, summary, _extra_metrics(table, plan.metrics, summary))
    return TaskResult(plan.name, row, buffer.getvalue(), data, plan.column_names)


def _failed_result(run: SweepRun, labels: Sequence[str], status: str, message: str) -> TaskResult:
    plan = run.plan
    summary = summary_row(run.run, status, message, None, plan.metrics, plan.algorithm)
    return TaskResult(plan.name, sweep_row(run, labels, summary, _extra_metrics(None, plan.metrics, summary)))


# --- the cluster ----------------------------------------------------------------------
def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def dask_client(
    scheduler: str | None = None, workers: int | None = None, retries: int = DEFAULT_RETRIES
) -> Iterator[Any]:
    """A dask.distributed Client: of the cluster at ``scheduler``, else of a new LocalCluster.

    The LocalCluster has ``workers`` worker processes (default: the cores),
    one thread each, listens on 127.0.0.1 only (its HTTP server on a free port), and
    reschedules a task whose worker died up to ``retries`` times.
    """
    import logging

    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise PpcCosimError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    if workers is not None and workers < 1:
        raise PpcCosimError(f"--workers {workers}: expected at least 1 worker")
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        cluster = LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",  # the HTTP server (health, metrics) on a free port
            silence_logs=logging.ERROR,
        )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def _missing_files(paths: Sequence[str]) -> list[str]:
    """On a worker: the files among ``paths`` it cannot see."""
    return [p for p in paths if not os.path.isfile(p)]


def check_workers(client: Any, runs: Sequence[SweepRun]) -> int:
    """Check that the cluster has workers that import ppc_cosim and see every FMU; return their count."""
    fmus = sorted({str(inst.fmu) for run in runs for inst in run.plan.instances})
    try:
        answers = client.run(_missing_files, fmus)
    except Exception as exc:
        raise PpcCosimError(
            f"the Dask workers cannot run ppc_cosim ({type(exc).__name__}: {exc}); "
            "expected the package installed on every worker"
        ) from None
    if not answers:
        raise PpcCosimError("the Dask cluster has no workers")
    for worker, missing in sorted(answers.items()):
        if missing:
            raise PpcCosimError(
                f"Dask worker {worker} cannot see {missing[0]}"
                + (f" and {len(missing) - 1} more FMU file(s)" if len(missing) > 1 else "")
                + "; expected every FMU at the same path on every worker (a shared filesystem)"
            )
    return len(answers)


# --- progress -------------------------------------------------------------------------
class SweepProgress:
    """``sweep [#####-------] 23/64 runs  1 failed  72 s, ~130 s left`` on a terminal (redrawn);
    elsewhere one line per finished run."""

    def __init__(self, total: int, label: str = "sweep", stream: TextIO | None = None, width: int = 24):
        self.total = total
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.done = 0
        self.failed = 0
        self.started = time.perf_counter()
        if self.tty:
            self._draw()

    def _draw(self) -> None:
        elapsed = time.perf_counter() - self.started
        fraction = self.done / self.total if self.total else 1.0
        filled = round(self.width * fraction)
        bar = "#" * filled + "-" * (self.width - filled)
        left = f", ~{elapsed / self.done * (self.total - self.done):.0f} s left" if self.done else ""
        failed = f"  {self.failed} failed" if self.failed else ""
        line = f"{self.label} [{bar}] {self.done}/{self.total} runs{failed}  {elapsed:.0f} s{left}"
        self.stream.write("\r" + line + "\033[K")
        self.stream.flush()

    def finished(self, name: str, status: str, wall_time: float, message: str = "") -> None:
        """Run ``name`` ended with ``status`` after ``wall_time`` s of simulation."""
        self.done += 1
        self.failed += status != "ok"
        wall = "" if math.isnan(wall_time) else f" in {wall_time:.1f} s"
        line = f"[{self.done}/{self.total}] {name} {status}{wall}"
        if self.tty:
            if status != "ok":
                self.stream.write("\r" + f"{line}: {message}" + "\033[K\n")
            self._draw()
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + (f": {message}" if status != "ok" and message else "") + "\n")
        self.stream.flush()


# --- the sweep ------------------------------------------------------------------------
@dataclass
class SweepResult:
    """A finished sweep: its rows (in point, run order), sweep.csv and the figures."""

    rows: list[dict[str, object]]
    csv: Path
    figures: list[Path]
    spec: SweepSpec
    workers: int

    @property
    def failed(self) -> list[dict[str, object]]:
        """The rows of the runs that did not complete."""
        return [r for r in self.rows if r["status"] != "ok"]


def run_sweep(
    scenario: Scenario,
    out_dir: str | Path,
    *,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    keep_csv: bool = False,
    engine: str = "fmpy",
    retries: int = DEFAULT_RETRIES,
    figures: bool = True,
    show_progress: bool = True,
    stream: TextIO | None = None,
) -> SweepResult:
    """Validate the scenario's sweep, run every (point, run) on Dask, write sweep.csv and figures.

    ``client``: an existing dask.distributed Client (else one is made with
    :func:`dask_client` from ``scheduler`` and ``workers``). With
    ``keep_csv`` every run's CSV goes to ``out_dir/runs/``. The FMUs'
    messages go to ``out_dir/sweep.log``. On Ctrl-C the pending tasks are
    cancelled, sweep.csv is written with them as ``interrupted`` and
    KeyboardInterrupt propagates.
    """
    runs = plan_sweep(scenario)  # everything is validated before anything is submitted
    spec = scenario.sweep
    assert spec is not None
    labels = spec.labels
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with contextlib.ExitStack() as stack:
        if client is None:
            client = stack.enter_context(dask_client(scheduler, workers, retries))
        count = check_workers(client, runs)
        results = _execute(client, runs, labels, engine, keep_csv, retries, out_dir, show_progress, stream)
    rows = [r.row for r in results]
    path = write_sweep_csv(out_dir / "sweep.csv", rows, labels)
    drawn: list[Path] = []
    if figures:
        from .sweep_figures import make_sweep_figures

        drawn = make_sweep_figures(rows, spec, out_dir / "figures", scenario.experiment.stop)
    return SweepResult(rows, path, drawn, spec, count)


def _execute(client, runs, labels, engine, keep_csv, retries, out_dir, show_progress, stream):
    from dask.distributed import as_completed

    token = uuid.uuid4().hex[:8]
    bar = SweepProgress(len(runs), stream=stream) if show_progress else None
    results: list[TaskResult | None] = [None] * len(runs)
    futures = {}
    for index, run in enumerate(runs):
        future = client.submit(
            run_sweep_task,
            run,
            labels,
            engine,
            keep_csv,
            key=f"ppc-cosim-sweep-{token}-{index}-{run.plan.name}",
            retries=retries,
            pure=False,
        )
        futures[future] = index
    log_path = out_dir / "sweep.log"
    try:
        with log_path.open("w", encoding="utf-8") as log:
            for future in as_completed(futures):
                index = futures[future]
                run = runs[index]
                try:
                    result = future.result()
                except Exception as exc:  # the task raised after its retries, or its workers died
                    message = f"run {run.plan.name}: the Dask task failed: {type(exc).__name__}: {exc}"
                    result = _failed_result(run, labels, "failed", message)
                future.release()
                results[index] = result
                if result.log:
                    log.write(f"== {result.name} ==\n{result.log.rstrip()}\n")
                    log.flush()
                if keep_csv and result.data is not None:
                    recorder = CsvRecorder(out_dir / "runs", result.name, result.columns)
                    recorder.write(result.data)
                    recorder.finish(ok=result.row["status"] == "ok")
                    result.data = None
                if bar:
                    row = result.row
                    bar.finished(
                        result.name, str(row["status"]), float(row["wall_time_s"]), str(row["message"])
                    )
    except KeyboardInterrupt:
        client.cancel(list(futures))
        for index, run in enumerate(runs):
            if results[index] is None:
                results[index] = _failed_result(run, labels, "interrupted", "sweep interrupted")
        write_sweep_csv(out_dir / "sweep.csv", [r.row for r in results], labels)
        raise
    return results


# --- sweep.csv ------------------------------------------------------------------------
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
    from .results import write_rows_csv

    return write_rows_csv(path, sweep_columns(labels), rows, format_value)


_TEXT_COLUMNS = ("run", "status", "message", "algorithm")


def read_sweep_csv(path: str | Path) -> list[dict[str, object]]:
    """sweep.csv as rows: numbers as float (blank as NaN), the text columns as str."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
    except OSError as exc:
        raise PpcCosimError(f"{path}: cannot read the sweep: {exc.strerror}") from None
    parsed = []
    for row in rows:
        item: dict[str, object] = {}
        for key, value in row.items():
            if key in _TEXT_COLUMNS:
                item[key] = value
                continue
            try:
                item[key] = float(value) if value != "" else math.nan
            except ValueError:
                item[key] = value
        parsed.append(item)
    return parsed

"""Run a sweep: validate it, submit every (point, run) to Dask, collect the rows, write sweep.csv and
the figures."""

from __future__ import annotations

import contextlib
import math
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ...errors import PpcCosimError
from ..engines import engine_named
from ..interrupts import command_signals
from ..limits import MAX_SWEEP_RUNS
from ..output_dir import locked_output, remove_stale_parts
from ..plotting import FigureOptions
from ..progress import SweepProgress
from ..results import CsvRecorder
from ..runner import check_limits
from ..scenario import Scenario, SweepRun, SweepSpec, plan_sweep
from .cluster import DEFAULT_RETRIES, check_workers, dask_client
from .table import write_sweep_csv
from .task import TaskResult, failed_result, run_sweep_task

__all__ = ["SweepResult", "check_sweep_size", "run_sweep"]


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
    figure_options: FigureOptions | None = None,
    show_progress: bool = True,
    stream: TextIO | None = None,
) -> SweepResult:
    """Validate the scenario's sweep, run every (point, run) on Dask, write sweep.csv and figures.

    ``client``: an existing dask.distributed Client (else one is made with
    :func:`dask_client` from ``scheduler`` and ``workers``). With
    ``keep_csv`` every run's CSV goes to ``out_dir/runs/``. The FMUs'
    messages go to ``out_dir/sweep.log``. A sweep of more runs than PPC_COSIM_MAX_SWEEP_RUNS, or a
    run of more steps than PPC_COSIM_MAX_STEPS, is refused (LimitError) before anything is planned
    or submitted; the folder is locked while the sweep runs. On Ctrl-C or SIGTERM the pending tasks
    are cancelled, sweep.csv is written with them as ``interrupted`` and KeyboardInterrupt propagates.
    """
    check_sweep_size(scenario)  # before planning: a huge sweep is refused at once
    runs = plan_sweep(scenario)  # everything is validated before anything is submitted
    engine_named(engine)
    for run in runs:
        check_limits(run.plan)
    spec = scenario.sweep
    assert spec is not None
    labels = spec.labels
    out_dir = Path(out_dir)
    with command_signals(), locked_output(out_dir), contextlib.ExitStack() as stack:
        remove_stale_parts(out_dir / "runs")
        if client is None:
            client = stack.enter_context(dask_client(scheduler, workers, retries))
        count = check_workers(client, runs)
        bar = SweepProgress(len(runs), stream=stream) if show_progress else None
        futures = _submit(client, runs, labels, engine, keep_csv, retries)
        results = _collect(client, futures, runs, labels, out_dir, keep_csv, bar)
        rows = [r.row for r in results]
        path = write_sweep_csv(out_dir / "sweep.csv", rows, labels)
        drawn: list[Path] = []
        if figures:
            from .figures import make_sweep_figures

            drawn = make_sweep_figures(
                rows, spec, out_dir / "figures", scenario.experiment.stop, figure_options
            )
    return SweepResult(rows, path, drawn, spec, count)


def _points(spec: SweepSpec | None) -> int:
    """The number of points of a [sweep] (grid: the product of the value counts; Monte Carlo: samples)."""
    if spec is None:
        return 0
    if spec.mode == "grid":
        return math.prod(len(p.values or ()) for p in spec.parameters)
    return spec.samples or 0


def check_sweep_size(scenario: Scenario) -> None:
    """LimitError (one line) if the sweep has more runs (points times swept runs) than
    PPC_COSIM_MAX_SWEEP_RUNS allows; counted from the [sweep] table, before any run is planned."""
    spec = scenario.sweep
    if spec is None:
        return
    swept = len(spec.runs) if spec.runs else len(scenario.runs())
    points = _points(spec)
    MAX_SWEEP_RUNS.check(points * swept, f"{scenario.path}: sweep ({points:,} points x {swept} run(s))")


def _submit(
    client: Any, runs: Sequence[SweepRun], labels: Sequence[str], engine: str, keep_csv: bool, retries: int
) -> dict[Any, int]:
    """One :func:`run_sweep_task` future per run: {future: index of its run}."""
    token = uuid.uuid4().hex[:8]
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
    return futures


def _collect(
    client: Any,
    futures: dict[Any, int],
    runs: Sequence[SweepRun],
    labels: Sequence[str],
    out_dir: Path,
    keep_csv: bool,
    bar: SweepProgress | None,
) -> list[TaskResult]:
    """The tasks' results in the runs' order, as they complete: their logs into sweep.log, their rows
    into runs/ (keep_csv) and a progress line each. On Ctrl-C: cancel, write sweep.csv, re-raise."""
    from dask.distributed import as_completed

    results: list[TaskResult | None] = [None] * len(runs)
    try:
        with (out_dir / "sweep.log").open("w", encoding="utf-8") as log:
            for future in as_completed(futures):
                index = futures[future]
                results[index] = result = _result_of(future, runs[index], labels)
                if result.log:
                    log.write(f"== {result.name} ==\n{result.log.rstrip()}\n")
                    log.flush()
                if keep_csv and result.data is not None:
                    _write_rows(out_dir / "runs", result)
                if bar:
                    row = result.row
                    wall = row["wall_time_s"]
                    bar.finished(
                        result.name,
                        str(row["status"]),
                        float(wall) if isinstance(wall, int | float) else math.nan,
                        str(row["message"]),
                    )
    except KeyboardInterrupt:
        client.cancel(list(futures))
        interrupted = [
            r if r is not None else failed_result(run, labels, "interrupted", "sweep interrupted")
            for r, run in zip(results, runs, strict=True)
        ]
        write_sweep_csv(out_dir / "sweep.csv", [r.row for r in interrupted], labels)
        raise
    collected = [r for r in results if r is not None]
    if len(collected) != len(runs):  # as_completed yields every future once: a bug if one is missing
        raise PpcCosimError(f"the sweep collected {len(collected)} results for its {len(runs)} runs")
    return collected


def _result_of(future: Any, run: SweepRun, labels: Sequence[str]) -> TaskResult:
    """A done future's TaskResult (a failed row if the task raised after its retries or its workers died)."""
    try:
        result = future.result()
    except Exception as exc:
        message = f"run {run.plan.name}: the Dask task failed: {type(exc).__name__}: {exc}"
        result = failed_result(run, labels, "failed", message)
    future.release()
    return result


def _write_rows(folder: Path, result: TaskResult) -> None:
    """The run's CSV (NAME.csv, or NAME.failed.csv) from the rows its task sent back; then drop them."""
    if result.data is None:
        raise PpcCosimError(f"run {result.name}: its task sent back no rows to write")
    recorder = CsvRecorder(folder, result.name, result.columns)
    recorder.write(result.data)
    recorder.finish(ok=result.row["status"] == "ok")
    result.data = None

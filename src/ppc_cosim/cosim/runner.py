"""Run scenarios: one run = one :func:`execute` call (engine, outcome, summary row), and its CSV.

An *engine* is a function ``engine(plan, recorder, progress) -> Outcome``
(see :func:`ppc_cosim.cosim.master.simulate`, the FMPy engine), found by name
with :func:`~ppc_cosim.cosim.engines.engine_named`. :func:`execute` is the
one way to run a plan: ``ppc-cosim run`` and ``paper`` (through
:func:`run_one`), the sweep's Dask task and the Jacobi study all call it.
:func:`run_one` takes only picklable arguments, so a process pool can call it.
"""

from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TextIO

from ..errors import PpcCosimError
from .engines import ENGINES, Engine, engine_named
from .interrupts import command_signals, init_worker, stop_requested
from .limits import MAX_STEPS
from .outcome import Failure, Outcome, ProgressFn
from .output_dir import locked_output
from .progress import RunProgress
from .provenance import Invocation, write_provenance
from .recording import CsvRecorder, ResultWriteError, RowKeeper
from .results import metric_columns, summary_row, write_summary
from .scenario import RunPlan, Scenario, plan_runs

__all__ = [
    "ENGINES",
    "Engine",
    "RunResult",
    "check_limits",
    "engine_named",
    "execute",
    "not_started",
    "run_jobs_parallel",
    "run_one",
    "run_plans",
    "run_scenario",
]


@dataclass(frozen=True)
class RunResult:
    """One finished run: its status, its CSV, its summary.csv row and, if it failed, the failure.

    ``outcome`` is the engine's Outcome with the recorded rows, kept only when
    asked for (``execute(..., keep_outcome=True)``); None also when the engine
    could not run the plan at all (a PpcCosimError, in ``message``).
    """

    name: str
    status: str
    message: str
    csv: Path | None
    summary: dict
    wall_time: float
    failure: Failure | None = None
    outcome: Outcome | None = None

    @property
    def ok(self) -> bool:
        """True if the run reached the stop time."""
        return self.status == "ok"


def check_limits(plan: RunPlan) -> None:
    """LimitError (one line) if ``plan`` has more steps than PPC_COSIM_MAX_STEPS allows (:mod:`.limits`)."""
    e = plan.experiment
    where = f"{plan.scenario}: run {plan.name} ({e.start:g} to {e.stop:g} s in steps of {e.step:g} s)"
    MAX_STEPS.check(e.steps, where)


def execute(
    plan: RunPlan,
    engine: str = "fmpy",
    recorder: CsvRecorder | None = None,
    progress: ProgressFn | None = None,
    keep_outcome: bool = False,
) -> RunResult:
    """Run ``plan`` with the engine called ``engine``: its RunResult; never raises for a failing FMU.

    The rows go to ``recorder`` (then finished: NAME.csv, or NAME.failed.csv
    for a run that did not complete), steps to ``progress``; only the columns the summary needs are
    kept in memory (every column with ``keep_outcome``). An engine's
    PpcCosimError (an FMU it cannot load, a plan it cannot run, a CSV it cannot write) is a
    ``failed`` result; an unknown engine raises EngineError, a plan beyond the limits LimitError,
    before anything runs; a KeyboardInterrupt that escapes the engine finishes the recorder and
    propagates.
    """
    simulate = engine_named(engine)
    check_limits(plan)
    keep = None if keep_outcome else metric_columns(plan.column_names, plan.metrics)
    keeper = RowKeeper(plan.column_names, keep, recorder)
    try:
        outcome = simulate(plan, keeper, progress)
    except PpcCosimError as exc:
        return _ended_early(plan, "failed", str(exc), recorder, keeper)
    except KeyboardInterrupt:
        if recorder is not None:
            with contextlib.suppress(PpcCosimError):
                recorder.finish(ok=False)
        raise
    if not len(outcome.data):  # the engine streamed its rows: the keeper has them
        outcome = replace(outcome, data=keeper.rows(), columns=keeper.columns)
    try:
        csv = recorder.finish(ok=outcome.ok) if recorder is not None else None
    except PpcCosimError as exc:
        return _ended_early(plan, "failed", f"run {plan.name}: {exc}", None, keeper)
    row = summary_row(
        plan.name,
        outcome.status,
        outcome.message,
        outcome.table,
        plan.metrics,
        plan.algorithm,
        outcome.wall_time,
    )
    kept = outcome if keep_outcome else None
    return RunResult(
        plan.name, outcome.status, outcome.message, csv, row, outcome.wall_time, outcome.failure, kept
    )


def _ended_early(
    plan: RunPlan, status: str, message: str, recorder: CsvRecorder | None, keeper: RowKeeper | None
) -> RunResult:
    """The RunResult of a run the engine did not finish (its rows so far in NAME.failed.csv)."""
    csv = None
    if recorder is not None:
        try:
            csv = recorder.finish(ok=False)
        except PpcCosimError as exc:
            message = f"{message}; {exc}"
        else:
            if isinstance(recorder.error, ResultWriteError):
                kept = f"the {recorder.rows} rows written until then are in {csv}"
                message = f"run {plan.name}: {message}; {kept}"
    table = keeper.table() if keeper is not None else None
    row = summary_row(plan.name, status, message, table, plan.metrics, plan.algorithm)
    return RunResult(plan.name, status, message, csv, row, math.nan)


def _interrupted_outside_the_engine(plan: RunPlan, recorder: CsvRecorder) -> RunResult:
    """The RunResult of a run whose KeyboardInterrupt escaped the engine (execute finished its CSV)."""
    result = _ended_early(plan, "interrupted", f"run {plan.name}: interrupted", None, None)
    result.summary["rows"] = recorder.rows
    csv = recorder.failed if recorder.failed.exists() else None
    return replace(result, csv=csv)


def not_started(plan: RunPlan, message: str = "") -> RunResult:
    """The RunResult of a run that never started because the command was interrupted."""
    message = message or f"run {plan.name}: not started (interrupted)"
    return _ended_early(plan, "interrupted", message, None, None)


def run_one(
    plan: RunPlan, out_dir: str | Path, engine: str = "fmpy", progress: ProgressFn | None = None
) -> RunResult:
    """Run one plan into ``out_dir/NAME.csv`` (or NAME.failed.csv); never raises for a failing FMU.

    An unknown engine (EngineError) or a plan beyond the limits (LimitError) raise before any file
    is made. A CSV that cannot be made or written is a ``failed`` result. A KeyboardInterrupt (a
    second Ctrl-C) keeps the rows in NAME.failed.csv and is an ``interrupted`` result; in a command
    or a pool worker that was asked to stop, the run does not start (an ``interrupted`` result).
    """
    engine_named(engine)
    check_limits(plan)
    if stop_requested():
        return not_started(plan)
    try:
        recorder = CsvRecorder(out_dir, plan.name, plan.column_names)
    except PpcCosimError as exc:
        return _ended_early(plan, "failed", f"run {plan.name}: {exc}", None, None)
    try:
        return execute(plan, engine, recorder, progress)
    except KeyboardInterrupt:
        return _interrupted_outside_the_engine(plan, recorder)


def run_plans(
    plans: list[RunPlan],
    out_dir: str | Path,
    engine: str = "fmpy",
    label: str = "",
    show_progress: bool = True,
    invocation: Invocation | None = None,
) -> list[RunResult]:
    """Run the plans one after the other into ``out_dir``, write summary.csv, show progress on stderr.

    Every plan is checked against the limits and the folder locked (OutputError if another process
    holds it) before the first run; with an ``invocation`` (the command) ``provenance.toml`` is then
    written (:mod:`.provenance`). On Ctrl-C or SIGTERM the current run ends as ``interrupted``, no
    further run starts (each an ``interrupted`` row), and KeyboardInterrupt is raised after writing
    the summary.
    """
    engine_named(engine)
    for plan in plans:
        check_limits(plan)
    out_dir = Path(out_dir)
    bar = RunProgress(len(plans), label) if show_progress else None
    results: list[RunResult] = []
    with command_signals(), locked_output(out_dir):
        if invocation is not None:
            write_provenance(out_dir, plans, invocation, engine)
        try:
            for plan in plans:
                if bar:
                    bar.start(plan.name)
                result = run_one(plan, out_dir, engine, bar.update if bar else None)
                results.append(result)
                if bar:
                    bar.finish(result.status, result.wall_time)
                if result.status == "interrupted":
                    raise KeyboardInterrupt
        except KeyboardInterrupt:
            results += [not_started(plan) for plan in plans[len(results) :]]
            raise
        finally:
            if results:
                write_summary(out_dir / "summary.csv", [r.summary for r in results])
    return results


def run_jobs_parallel(
    jobs: list[tuple[RunPlan, Path]],
    workers: int,
    engine: str = "fmpy",
    label: str = "",
    show_progress: bool = True,
    on_result: Callable[[int, RunResult], None] | None = None,
) -> list[RunResult]:
    """Run (plan, out_dir) jobs in ``workers`` processes; results in the jobs' order.

    Each run is the same :func:`run_one` call as in a sequential run, in a fresh
    spawned process (one interpreter per FMU set: pythonfmu FMUs run Python
    in-process), so the results are identical to sequential ones. A progress
    line is printed as each run ends, and ``on_result(job index, result)`` is
    called in this process (while the other runs go on). The caller writes the
    summaries and holds the folders. On Ctrl-C or SIGTERM no further run starts, the workers are
    sent SIGTERM (their runs end as ``interrupted`` at the next chunk; a second Ctrl-C stops
    waiting for them), ``on_result`` is called for every job, and KeyboardInterrupt is raised.
    """
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor

    targets = [(Path(out), plan.name) for plan, out in jobs]
    if len(set(targets)) != len(targets):
        raise PpcCosimError("two parallel runs would write the same CSV (same run name in one folder)")
    engine_named(engine)
    for plan, _ in jobs:
        check_limits(plan)
    results: dict[int, RunResult] = {}
    started = time.perf_counter()

    def collect(index: int, result: RunResult) -> None:
        results[index] = result
        if show_progress:
            prefix = f"{label} " if label else ""
            elapsed = time.perf_counter() - started
            took = f" in {result.wall_time:.1f} s" if not math.isnan(result.wall_time) else ""
            print(
                f"{prefix}[{len(results)}/{len(jobs)}] {result.name:<10} {result.status}{took}"
                f" ({jobs[index][1]}; {elapsed:.1f} s elapsed)",
                file=sys.stderr,
                flush=True,
            )
        if on_result is not None:
            on_result(index, result)

    context = multiprocessing.get_context("spawn")
    count = max(1, min(workers, len(jobs)))
    with command_signals():
        pool = ProcessPoolExecutor(max_workers=count, mp_context=context, initializer=init_worker)
        try:
            with _children_import_this_copy():  # the workers start in submit
                futures = {pool.submit(run_one, plan, out, engine): i for i, (plan, out) in enumerate(jobs)}
            interrupted = _gather(pool, futures, jobs, collect)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    if interrupted:
        raise KeyboardInterrupt
    return [results[i] for i in range(len(jobs))]


@contextlib.contextmanager
def _children_import_this_copy() -> Iterator[None]:
    """While worker processes are spawned (they start with this sys.path): leave off every folder
    holding a ppc_cosim other than this one. pythonfmu puts each FMU's resources folder, with a partial
    ppc_cosim (models, fmi), ahead of the package, through which a worker would import
    ``ppc_cosim.cosim`` from whatever copy an installation points at."""
    import os

    root = Path(__file__).resolve().parents[2]
    saved = list(sys.path)
    sys.path[:] = [
        p
        for p in saved
        if not (Path(p or os.curdir) / "ppc_cosim").is_dir() or Path(p or os.curdir).resolve() == root
    ]
    try:
        yield
    finally:
        sys.path[:] = saved


def _gather(
    pool: Any,
    futures: dict[Any, int],
    jobs: list[tuple[RunPlan, Path]],
    collect: Callable[[int, RunResult], None],
) -> bool:
    """Collect every future's result as it ends; True if the command was interrupted.

    The first interrupt cancels the runs not started and sends SIGTERM to the workers; the second
    stops waiting (the runs not collected then are ``interrupted`` rows).
    """
    from concurrent.futures import as_completed

    pending = set(futures)
    interrupted = False
    while pending:
        try:
            for future in as_completed(pending):
                pending.discard(future)
                index = futures[future]
                collect(index, _future_result(future, jobs[index][0]))
        except KeyboardInterrupt:
            if interrupted:
                break
            interrupted = True
            for future in pending:
                future.cancel()
            _stop_workers(pool)
    for future in sorted(pending, key=futures.__getitem__):
        plan = jobs[futures[future]][0]
        collect(futures[future], not_started(plan, f"run {plan.name}: interrupted (not waited for)"))
    return interrupted


def _future_result(future: Any, plan: RunPlan) -> RunResult:
    """A done future's RunResult: ``interrupted`` if it was cancelled, ``failed`` if its worker failed."""
    from concurrent.futures import CancelledError

    try:
        return future.result()
    except CancelledError:
        return not_started(plan)
    except BaseException as exc:  # the worker died or raised: a row, not a lost command
        message = f"run {plan.name}: its worker process failed: {type(exc).__name__}: {exc}"
        return _ended_early(plan, "failed", message, None, None)


def _stop_workers(pool: Any) -> None:
    """Send SIGTERM to the pool's worker processes (each ends its run at the next chunk)."""
    import os
    import signal

    for process in list(getattr(pool, "_processes", {}).values()):  # the executor's own workers
        with contextlib.suppress(OSError, AttributeError, TypeError):
            os.kill(process.pid, signal.SIGTERM)


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path,
    engine: str = "fmpy",
    label: str = "",
    show_progress: bool = True,
    invocation: Invocation | None = None,
) -> list[RunResult]:
    """Validate every run of ``scenario`` against its FMUs, then run them all into ``out_dir`` (with
    its provenance.toml if ``invocation`` is given)."""
    return run_plans(plan_runs(scenario), out_dir, engine, label, show_progress, invocation)


def missing_fmus(scenarios: list[Scenario]) -> dict[Path, list[str]]:
    """{folder: [model names]} of the FMU files the scenarios name that do not exist."""
    missing: dict[Path, list[str]] = {}
    for scenario in scenarios:
        for instance in scenario.instances:
            for fmu in instance.fmus:
                if not fmu.is_file():
                    names = missing.setdefault(fmu.parent, [])
                    if fmu.stem not in names:
                        names.append(fmu.stem)
    return missing


def build_missing_fmus(
    scenarios: list[Scenario], stream: TextIO | None = None, fmi_version: str = "2.0"
) -> list[Path]:
    """Build the package's FMUs the scenarios name but that are missing (say so on ``stream``), for
    each scenario's ``robot`` (default: the paper's arm), as FMI 2.0 FMUs or, with ``fmi_version``
    "3.0", FMI 3.0 ones (:mod:`.build_fmi3`)."""
    import sys

    if not missing_fmus(scenarios):  # the usual case: a run need not import the build
        return []
    from ..models.robots import PAPER_URDF
    from .build import RECIPES, build_fmus

    build: Callable[..., list[Path]] = build_fmus
    if fmi_version == "3.0":
        from . import build_fmi3

        build = build_fmi3.build_fmi3_fmus
    known = {r.name for r in RECIPES}
    built: list[Path] = []
    edition = "" if fmi_version == "2.0" else f"FMI {fmi_version} "
    for scenario in scenarios:
        robot = scenario.robot or PAPER_URDF
        for folder, names in missing_fmus([scenario]).items():
            buildable = [n for n in names if n in known and not (folder / f"{n}.fmu").is_file()]
            if not buildable:
                continue
            print(
                f"building missing {edition}FMUs {', '.join(buildable)} into {folder} for {robot.name}",
                file=stream or sys.stderr,
            )
            built += build(folder, robot, names=buildable)
    return built

"""Run scenarios: one run = one :func:`execute` call (engine, outcome, summary row), and its CSV.

An *engine* is a function ``engine(plan, recorder, progress) -> Outcome``
(see :func:`ppc_cosim.cosim.master.simulate`, the FMPy engine), found by name
with :func:`~ppc_cosim.cosim.engines.engine_named`. :func:`execute` is the
one way to run a plan: ``ppc-cosim run`` and ``paper`` (through
:func:`run_one`), the sweep's Dask task and the Jacobi study all call it.
:func:`run_one` takes only picklable arguments, so a process pool can call it.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..errors import PpcCosimError
from .engines import ENGINES, Engine, engine_named
from .outcome import Failure, Outcome, ProgressFn
from .progress import RunProgress
from .results import CsvRecorder, summary_row, write_summary
from .scenario import RunPlan, Scenario, plan_runs

__all__ = [
    "ENGINES",
    "Engine",
    "RunResult",
    "engine_named",
    "execute",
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


def execute(
    plan: RunPlan,
    engine: str = "fmpy",
    recorder: CsvRecorder | None = None,
    progress: ProgressFn | None = None,
    keep_outcome: bool = False,
) -> RunResult:
    """Run ``plan`` with the engine called ``engine``: its RunResult; never raises for a failing FMU.

    The rows go to ``recorder`` (then finished: NAME.csv, or NAME.failed.csv
    for a run that did not complete), steps to ``progress``. An engine's
    PpcCosimError (an FMU it cannot load, a plan it cannot run) is a
    ``failed`` result; an unknown engine raises EngineError; a
    KeyboardInterrupt (a second Ctrl-C) finishes the recorder and propagates.
    """
    simulate = engine_named(engine)
    try:
        outcome = simulate(plan, recorder, progress)
    except PpcCosimError as exc:
        csv = recorder.finish(ok=False) if recorder is not None else None
        row = summary_row(plan.name, "failed", str(exc), None, plan.metrics, plan.algorithm)
        return RunResult(plan.name, "failed", str(exc), csv, row, math.nan)
    except KeyboardInterrupt:
        if recorder is not None:
            recorder.finish(ok=False)
        raise
    csv = recorder.finish(ok=outcome.ok) if recorder is not None else None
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


def run_one(
    plan: RunPlan, out_dir: str | Path, engine: str = "fmpy", progress: ProgressFn | None = None
) -> RunResult:
    """Run one plan into ``out_dir/NAME.csv`` (or NAME.failed.csv); never raises for a failing FMU.

    An unknown engine raises EngineError before any file is made. A
    KeyboardInterrupt (a second Ctrl-C) keeps the rows in NAME.failed.csv and propagates.
    """
    engine_named(engine)
    return execute(plan, engine, CsvRecorder(out_dir, plan.name, plan.column_names), progress)


def run_plans(
    plans: list[RunPlan],
    out_dir: str | Path,
    engine: str = "fmpy",
    label: str = "",
    show_progress: bool = True,
) -> list[RunResult]:
    """Run the plans one after the other into ``out_dir``, write summary.csv, show progress on stderr.

    Raises KeyboardInterrupt after writing the summary if a run was interrupted.
    """
    out_dir = Path(out_dir)
    bar = RunProgress(len(plans), label) if show_progress else None
    results: list[RunResult] = []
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
    summaries.
    """
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor, as_completed

    targets = [(Path(out), plan.name) for plan, out in jobs]
    if len(set(targets)) != len(targets):
        raise PpcCosimError("two parallel runs would write the same CSV (same run name in one folder)")
    stream = sys.stderr
    results: dict[int, RunResult] = {}
    started = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=max(1, min(workers, len(jobs))), mp_context=context) as pool:
        futures = {pool.submit(run_one, plan, out, engine): i for i, (plan, out) in enumerate(jobs)}
        try:
            for done, future in enumerate(as_completed(futures), start=1):
                index = futures[future]
                result = future.result()
                results[index] = result
                if show_progress:
                    prefix = f"{label} " if label else ""
                    elapsed = time.perf_counter() - started
                    print(
                        f"{prefix}[{done}/{len(jobs)}] {result.name:<10} {result.status} in"
                        f" {result.wall_time:.1f} s ({jobs[index][1]}; {elapsed:.1f} s elapsed)",
                        file=stream,
                        flush=True,
                    )
                if on_result is not None:
                    on_result(index, result)
        except KeyboardInterrupt:
            for future in futures:
                future.cancel()
            raise
    return [results[i] for i in range(len(jobs))]


def run_scenario(
    scenario: Scenario, out_dir: str | Path, engine: str = "fmpy", label: str = "", show_progress: bool = True
) -> list[RunResult]:
    """Validate every run of ``scenario`` against its FMUs, then run them all into ``out_dir``."""
    return run_plans(plan_runs(scenario), out_dir, engine, label, show_progress)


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


def build_missing_fmus(scenarios: list[Scenario], stream: TextIO | None = None) -> list[Path]:
    """Build the package's FMUs the scenarios name but that are missing (say so on ``stream``)."""
    import sys

    from .build import RECIPES, build_fmus

    known = {r.name for r in RECIPES}
    built: list[Path] = []
    for folder, names in missing_fmus(scenarios).items():
        buildable = [n for n in names if n in known]
        if not buildable:
            continue
        print(f"building missing FMUs {', '.join(buildable)} into {folder}", file=stream or sys.stderr)
        built += build_fmus(folder, names=buildable)
    return built

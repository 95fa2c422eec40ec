"""Run scenarios: one run = one engine call, its CSV and its summary row.

An *engine* is a function ``engine(plan, recorder, progress) -> Outcome``
(see :func:`ppc_cosim.cosim.master.simulate`, the FMPy engine). Engines are looked
up by name in :data:`ENGINES`, so another one (libcosim) plugs in with
:func:`register_engine`. :func:`run_one` takes only picklable arguments, so a
process pool can call it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import PpcCosimError
from .engines import LazyEngine
from .master import Outcome, ProgressFn, Recorder, simulate
from .progress import RunProgress
from .results import CsvRecorder, summary_row, write_summary
from .scenario import RunPlan, Scenario, plan_runs

__all__ = [
    "ENGINES",
    "Engine",
    "RunResult",
    "register_engine",
    "run_jobs_parallel",
    "run_one",
    "run_plans",
    "run_scenario",
]

Engine = Callable[[RunPlan, Recorder | None, ProgressFn | None], Outcome]

ENGINES: dict[str, Engine] = {"fmpy": simulate, "libcosim": LazyEngine("ppc_cosim.cosim.engines.libcosim")}
"""Engines by name; "fmpy" is the default; "libcosim" imports libcosimpy only when it runs."""


def register_engine(name: str, engine: Engine) -> None:
    """Make ``engine`` available as ``run_scenario(..., engine=name)`` and ``--engine name``."""
    ENGINES[name] = engine


@dataclass(frozen=True)
class RunResult:
    """One finished run: its status, its CSV and its summary.csv row."""

    name: str
    status: str
    message: str
    csv: Path | None
    summary: dict
    wall_time: float

    @property
    def ok(self) -> bool:
        """True if the run reached the stop time."""
        return self.status == "ok"


def run_one(
    plan: RunPlan, out_dir: str | Path, engine: str = "fmpy", progress: ProgressFn | None = None
) -> RunResult:
    """Run one plan into ``out_dir/NAME.csv`` (or NAME.failed.csv); never raises for a failing FMU.

    A KeyboardInterrupt (a second Ctrl-C) keeps the rows in NAME.failed.csv and propagates.
    """
    if engine not in ENGINES:
        raise PpcCosimError(f"unknown engine {engine!r}: expected one of {', '.join(sorted(ENGINES))}")
    recorder = CsvRecorder(out_dir, plan.name, plan.column_names)
    try:
        outcome = ENGINES[engine](plan, recorder, progress)
    except PpcCosimError as exc:
        path = recorder.finish(ok=False)
        row = summary_row(plan.name, "failed", str(exc), None, plan.metrics, plan.algorithm)
        return RunResult(plan.name, "failed", str(exc), path, row, float("nan"))
    except KeyboardInterrupt:
        recorder.finish(ok=False)
        raise
    path = recorder.finish(ok=outcome.ok)
    table = {name: outcome.data[:, i] for i, name in enumerate(outcome.columns)}
    row = summary_row(
        plan.name, outcome.status, outcome.message, table, plan.metrics, plan.algorithm, outcome.wall_time
    )
    return RunResult(plan.name, outcome.status, outcome.message, path, row, outcome.wall_time)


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


def build_missing_fmus(scenarios: list[Scenario], stream=None) -> list[Path]:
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

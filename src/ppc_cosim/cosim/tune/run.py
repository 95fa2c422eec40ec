"""Run a tuning: check it, then round after round ask the studies, run the trials on Dask, tell them.

The cluster is the sweep's (:mod:`ppc_cosim.cosim.sweep.cluster`): a
LocalCluster of worker processes, or an existing one by address; a task whose
worker dies is rescheduled on another (``retries``), so a lost worker loses no
trial. Each trial is told as soon as it finishes, so on Ctrl-C everything
finished is in the journal: the pending tasks are cancelled, trials.csv is
written and KeyboardInterrupt propagates; ``resume`` goes on from there.
"""

from __future__ import annotations

import contextlib
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ...errors import PpcCosimError
from ..engines import engine_named
from ..plotting import FigureOptions
from ..progress import SweepProgress
from ..scenario import Scenario
from ..sweep import DEFAULT_RETRIES, check_workers, dask_client, run_sweep_task
from ..sweep.task import TaskResult, failed_result
from .check import ResolvedRun, check_tune
from .outputs import best_rows, trial_rows, write_best_toml, write_trials_csv
from .spec import TuneSpec
from .study import TuneStudies, ask_round, pending_trials, tell
from .trial import Limits, TrialRecord, constraint_values, objective_values, trial_run

__all__ = ["TuneResult", "run_tune"]

Asked = tuple[ResolvedRun, int, dict[str, float]]


@dataclass
class TuneResult:
    """A finished tuning: trials.csv's rows, each run's best feasible row, the files written, the
    limits, the workers, and the trials evaluated in this call with their wall time (s)."""

    rows: list[dict[str, object]]
    best: dict[str, dict[str, object] | None]
    csv: Path
    best_toml: Path
    figures: list[Path]
    limits: Limits
    workers: int
    evaluated: int
    wall_time_s: float


def run_tune(
    scenario: Scenario,
    spec: TuneSpec,
    out_dir: str | Path,
    *,
    trials: int | None = None,
    resume: bool = False,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    engine: str = "fmpy",
    retries: int = DEFAULT_RETRIES,
    figures: bool = True,
    figure_options: FigureOptions | None = None,
    show_progress: bool = True,
    stream: TextIO | None = None,
    on_trial: Callable[[TrialRecord], None] | None = None,
) -> TuneResult:
    """Tune every run of ``spec`` to ``trials`` trials each (default spec.trials) into ``out_dir``.

    Everything is checked before anything runs. ``on_trial(record)`` is called
    after each trial is told (tests interrupt or kill workers there).
    """
    total = spec.trials if trials is None else trials
    if total < 1:
        raise PpcCosimError(f"--trials {total}: expected at least 1 trial per run")
    runs = check_tune(scenario, spec)
    engine_named(engine)
    first = [trial_run(scenario, r, 0, r.defaults) for r in runs]  # every trial's plan is built alike
    out_dir = Path(out_dir)
    studies = TuneStudies(
        spec, runs, out_dir, spec.fingerprint(scenario.experiment.stop, scenario.algorithm), resume
    )
    started = time.perf_counter()
    evaluated = 0
    with contextlib.ExitStack() as stack:
        if client is None:
            client = stack.enter_context(dask_client(scheduler, workers, retries))
        count = check_workers(client, first)
        todo = sum(max(0, total - studies.asked(r.tuned.run)) for r in runs) + len(pending_trials(studies))
        bar = SweepProgress(todo, label="tune", stream=stream) if show_progress else None
        evaluator = _Round(client, scenario, studies, engine, retries, out_dir, bar, on_trial)
        try:
            while batch := pending_trials(studies) or ask_round(studies, total):
                evaluator.run(batch)
                evaluated += len(batch)
        except KeyboardInterrupt:
            _write_csv(studies, spec, runs, out_dir, evaluator.budget)
            raise
    budget = evaluator.budget
    rows = _write_csv(studies, spec, runs, out_dir, budget)
    best = best_rows(rows)
    toml = write_best_toml(out_dir / "best.toml", scenario, runs, best)
    limits = Limits.of(spec.constraints, budget if budget is not None else float("nan"))
    drawn: list[Path] = []
    if figures:
        from .figures import make_tune_figures

        drawn = make_tune_figures(rows, spec, out_dir / "figures", figure_options)
    return TuneResult(
        rows,
        best,
        out_dir / "trials.csv",
        toml,
        drawn,
        limits,
        count,
        evaluated,
        time.perf_counter() - started,
    )


def _known_budget(studies: TuneStudies, spec: TuneSpec) -> float | None:
    """The peak |tau| budget, if known: the given number, or the budget run's told trial 0's peak."""
    if spec.constraints.max_abs_tau is not None:
        return spec.constraints.max_abs_tau
    assert spec.constraints.budget_run is not None
    trials = studies.trials(spec.constraints.budget_run)
    if trials and trials[0].state.name == "COMPLETE":
        return float(trials[0].user_attrs["metrics"]["max_abs_tau"])
    return None


def _write_csv(
    studies: TuneStudies, spec: TuneSpec, runs: Sequence[ResolvedRun], out_dir: Path, budget: float | None
) -> list[dict[str, object]]:
    limits = Limits.of(spec.constraints, budget) if budget is not None else None
    rows = trial_rows({r.tuned.run: studies.trials(r.tuned.run) for r in runs}, limits, spec)
    write_trials_csv(out_dir / "trials.csv", rows, runs)
    return rows


class _Round:
    """Evaluates one round of trials on the cluster and tells each as it finishes."""

    def __init__(
        self,
        client: Any,
        scenario: Scenario,
        studies: TuneStudies,
        engine: str,
        retries: int,
        out_dir: Path,
        bar: SweepProgress | None,
        on_trial: Callable[[TrialRecord], None] | None,
    ) -> None:
        self.client, self.scenario, self.studies = client, scenario, studies
        self.engine, self.retries, self.bar, self.on_trial = engine, retries, bar, on_trial
        self.log_path = out_dir / "tune.log"
        self.token = uuid.uuid4().hex[:8]
        self.budget = _known_budget(studies, studies.spec)
        # the peak |tau| budget, N m: None until the budget run's trial 0 is in

    def run(self, batch: Sequence[Asked]) -> None:
        """Run ``batch``, telling each trial as it finishes (once the budget is known)."""
        from dask.distributed import as_completed

        futures = self._submit(batch)
        waiting: list[TrialRecord] = []
        try:
            with self.log_path.open("a", encoding="utf-8") as log:
                for future in as_completed(list(futures)):
                    asked = futures[future]
                    record = self._record(future, asked, log)
                    self._learn_budget(record)
                    waiting.append(record)
                    if self.budget is not None:
                        for done in waiting:
                            self._tell(done, self.budget)
                        waiting = []
        except KeyboardInterrupt:
            self.client.cancel(list(futures))
            raise

    def _submit(self, batch: Sequence[Asked]) -> dict[Any, Asked]:
        budget_run = self.studies.spec.constraints.budget_run
        futures = {}
        for asked in batch:
            resolved, number, params = asked
            run = trial_run(self.scenario, resolved, number, params)
            first = resolved.tuned.run == budget_run and number == 0  # the budget: run it first
            future = self.client.submit(
                run_sweep_task,
                run,
                resolved.tuned.labels,
                self.engine,
                False,
                key=f"ppc-cosim-tune-{self.token}-{run.plan.name}",
                retries=self.retries,
                pure=False,
                priority=1 if first else 0,
            )
            futures[future] = asked
        return futures

    def _record(self, future: Any, asked: Asked, log: TextIO) -> TrialRecord:
        resolved, number, params = asked
        try:
            result: TaskResult = future.result()
        except Exception as exc:  # the task raised after its retries, or its workers kept dying
            run = trial_run(self.scenario, resolved, number, params)
            message = (
                f"trial {number} of {resolved.tuned.run}: the Dask task failed: {type(exc).__name__}: {exc}"
            )
            result = failed_result(run, resolved.tuned.labels, "failed", message)
        future.release()
        if result.log:
            log.write(f"== {result.name} ==\n{result.log.rstrip()}\n")
            log.flush()
        return TrialRecord.from_row(resolved.tuned.run, number, params, result.row)

    def _learn_budget(self, record: TrialRecord) -> None:
        """Take the budget from the budget run's trial 0."""
        if self.budget is not None or not (
            record.run == self.studies.spec.constraints.budget_run and record.number == 0
        ):
            return
        peak = record.metrics["max_abs_tau"]
        if not record.ok or peak != peak:
            raise PpcCosimError(
                f"the peak-torque budget is {record.run}'s peak with its default gains, but that run failed: "
                f"{record.message}; expected a budget run that completes "
                "(or tune.constraints.max_abs_tau in N m)"
            )
        self.budget = peak

    def _tell(self, record: TrialRecord, budget: float) -> None:
        spec = self.studies.spec
        limits = Limits.of(spec.constraints, budget)
        tell(
            self.studies, record, objective_values(record, spec.objectives), constraint_values(record, limits)
        )
        if self.bar:
            self.bar.finished(
                f"{record.run} trial {record.number}", record.status, record.wall_time_s, record.message
            )
        if self.on_trial:
            self.on_trial(record)

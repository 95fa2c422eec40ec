"""The Optuna side of a tuning: one study per tuned run in one journal file, asked and told in rounds.

Reproducible whatever the workers do: each round asks ``batch`` trials of every
run (fewer at the end) with a sampler made afresh and seeded from (seed, run,
trials so far), evaluates them all, and tells them all before the next round
asks. So the trials depend on the seed and the batch only, not on the worker
count, the completion order or an interruption: a trial asked but not told
when the process stopped is still RUNNING in the journal, and a resumed study
evaluates it with its stored values first (the rest of its round), then goes on.

Trial 0 of every run is its default gains (enqueued when the study is made).
The constraints reach the samplers as the trial's constraint values
(``Trial.set_constraint``), set just before it is told; the metrics as its user attributes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import PpcCosimError
from .check import ResolvedRun
from .spec import TuneSpec
from .trial import TrialRecord

__all__ = ["NSGA2_POPULATION_PER_BATCH", "STUDY_FILE", "TuneStudies", "ask_round", "pending_trials", "tell"]

STUDY_FILE = "study.journal"
"""The study's storage in the output folder (Optuna's append-only journal)."""
NSGA2_POPULATION_PER_BATCH = 5
"""NSGA-II's population is 5 rounds of one run's batch (20 trials for batch = 4)."""


def _optuna() -> Any:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


class TuneStudies:
    """The studies of the tuned runs in ``out_dir/study.journal``: made new, or loaded with ``resume``."""

    def __init__(
        self, spec: TuneSpec, runs: Sequence[ResolvedRun], out_dir: Path, fingerprint: str, resume: bool
    ):
        optuna = _optuna()
        self.spec = spec
        self.runs = list(runs)
        self.path = out_dir / STUDY_FILE
        if self.path.exists() and not resume:
            raise PpcCosimError(f"{self.path} holds a study already; expected --resume, or another --out")
        if resume and not self.path.exists():
            raise PpcCosimError(
                f"--resume: no study in {out_dir} (no {STUDY_FILE}); expected the --out of a study"
            )
        out_dir.mkdir(parents=True, exist_ok=True)
        backend = optuna.storages.journal.JournalFileBackend(str(self.path))
        self.storage = optuna.storages.JournalStorage(backend)
        self.studies = {r.tuned.run: self._open(r, fingerprint) for r in self.runs}

    def _open(self, resolved: ResolvedRun, fingerprint: str) -> Any:
        optuna = _optuna()
        name = f"tune-{resolved.tuned.run}"
        existing = {s.study_name for s in optuna.get_all_study_summaries(self.storage)}
        if name in existing:
            study = optuna.load_study(study_name=name, storage=self.storage)
            if study.user_attrs.get("fingerprint") != fingerprint:
                raise PpcCosimError(
                    f"--resume: the study in {self.path} was made with another [tune] table, seed or stop "
                    "time; expected the same scenario and options as the study's first run"
                )
            return study
        study = optuna.create_study(study_name=name, storage=self.storage, directions=self.spec.directions)
        study.set_user_attr("fingerprint", fingerprint)
        study.enqueue_trial(resolved.defaults)
        return study

    def distributions(self, resolved: ResolvedRun) -> dict[str, Any]:
        """The search space of a run: {label: FloatDistribution(low, high, log)}."""
        optuna = _optuna()
        return {
            p.spec.label: optuna.distributions.FloatDistribution(p.spec.low, p.spec.high, log=p.spec.log)
            for p in resolved.parameters
        }

    def sampler(self, run_index: int, asked: int) -> Any:
        """A sampler seeded from (seed, run index, trials asked so far)."""
        optuna = _optuna()
        seed = int(np.random.SeedSequence([self.spec.seed, run_index, asked]).generate_state(1)[0])
        if self.spec.sampler == "random":
            return optuna.samplers.RandomSampler(seed=seed)
        if self.spec.sampler == "nsga2":
            return optuna.samplers.NSGAIISampler(
                seed=seed,
                population_size=NSGA2_POPULATION_PER_BATCH * self.spec.batch,
            )
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True)

    def trials(self, run: str) -> list[Any]:
        """The FrozenTrials of a run, by number."""
        return list(self.studies[run].get_trials(deepcopy=False))

    def asked(self, run: str) -> int:
        """How many trials of a run were asked (the enqueued default not yet)."""
        return sum(t.state.name != "WAITING" for t in self.trials(run))


def pending_trials(studies: TuneStudies) -> list[tuple[ResolvedRun, int, dict[str, float]]]:
    """(run, number, values) of every trial asked but not told (an interrupted round)."""
    optuna = _optuna()
    pending = []
    for resolved in studies.runs:
        for trial in studies.trials(resolved.tuned.run):
            if trial.state == optuna.trial.TrialState.RUNNING:
                pending.append((resolved, trial.number, dict(trial.params)))
    return pending


def ask_round(studies: TuneStudies, trials: int) -> list[tuple[ResolvedRun, int, dict[str, float]]]:
    """Ask the next round: up to ``batch`` trials of each run with fewer than ``trials`` trials."""
    asked = []
    for index, resolved in enumerate(studies.runs):
        study = studies.studies[resolved.tuned.run]
        count = studies.asked(resolved.tuned.run)
        if count >= trials:
            continue
        study.sampler = studies.sampler(index, count)
        space = studies.distributions(resolved)
        for _ in range(min(studies.spec.batch, trials - count)):
            trial = study.ask(space)
            asked.append((resolved, trial.number, dict(trial.params)))
    return asked


def tell(
    studies: TuneStudies, record: TrialRecord, values: list[float], constraints: dict[str, float]
) -> None:
    """Store the record in the trial's user attributes and its constraints, then tell its objective values."""
    optuna = _optuna()
    study = studies.studies[record.run]
    frozen = study.get_trials(deepcopy=False)[record.number]
    trial = optuna.trial.Trial(study, frozen._trial_id)  # a trial asked by an earlier process too
    trial.set_user_attr("metrics", {k: (None if math.isnan(v) else v) for k, v in record.metrics.items()})
    trial.set_user_attr("status", record.status)
    trial.set_user_attr("message", record.message)
    trial.set_user_attr("wall_time_s", None if math.isnan(record.wall_time_s) else record.wall_time_s)
    for name, value in constraints.items():
        trial.set_constraint(name, value)
    trial.set_user_attr("feasible", all(c <= 0.0 for c in constraints.values()))
    study.tell(record.number, values)

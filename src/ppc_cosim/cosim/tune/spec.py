"""The data model of a ``[tune]`` table (docs/tuning.md): what to tune, towards what, under which limits.

Plain frozen dataclasses, made by :func:`~ppc_cosim.cosim.tune.table.read_tune`
from the scenario file and checked against the FMUs by
:func:`~ppc_cosim.cosim.tune.check.check_tune`.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

from ..results import SUMMARY_COLUMNS

__all__ = [
    "DEFAULT_OBJECTIVE",
    "MAXIMISED",
    "OBJECTIVE_METRICS",
    "SAMPLERS",
    "Constraints",
    "TuneSpec",
    "TunedParameter",
    "TunedRun",
]

OBJECTIVE_METRICS = (
    "rms_ee",
    *(c for c in SUMMARY_COLUMNS[1 : SUMMARY_COLUMNS.index("status")] if c != "transient_s"),
)
"""The summary metrics an objective may name (summary.csv, docs/scenarios.md), plus
rms_ee = |(rms_x, rms_y, rms_z)|, the RMS end-effector error of paper eq. 34 over the axes (m)."""

DEFAULT_OBJECTIVE = "rms_ee"
MAXIMISED = ("envelope_worst_margin",)
"""Objectives that are maximised; every other is minimised."""

SAMPLERS = ("tpe", "nsga2", "random")
"""Optuna samplers: TPE (one objective, the default), NSGA-II (the default for two or more), random."""


@dataclass(frozen=True)
class TunedParameter:
    """One tuned start value of a run's varied instance (the controller).

    ``variable``: an FMU variable (a scalar, an element ``name[i]`` or a vector
    base name for every element); ``apply``: ``"value"`` (the sampled number is
    the start value) or ``"scale"`` (it multiplies the base value: the
    scenario's start value, else the FMU's default); [low, high] the search
    interval (of the value or the factor), sampled on a log scale if ``log``;
    ``label`` names the trials.csv column; ``key`` locates it in the file.
    """

    variable: str
    apply: str
    low: float
    high: float
    log: bool
    label: str
    key: str


@dataclass(frozen=True)
class TunedRun:
    """The tuned parameters of one run (one controller) of the scenario."""

    run: str
    parameters: tuple[TunedParameter, ...]

    @property
    def labels(self) -> list[str]:
        """The trials.csv column of each parameter, in file order."""
        return [p.label for p in self.parameters]


@dataclass(frozen=True)
class Constraints:
    """The limits every run must meet alike; a failed run is always infeasible.

    ``max_abs_tau``: the peak |tau| budget, N m (a number), or ``budget_run``:
    the run whose peak with its default gains (its trial 0) is the budget;
    ``chattering``: the bound on the total variation rate of tau, N m/s
    (None: no bound).
    """

    max_abs_tau: float | None
    budget_run: str | None
    chattering: float | None


@dataclass(frozen=True)
class TuneSpec:
    """A scenario's ``[tune]`` table: every run in ``runs`` gets ``trials`` trials, asked ``batch`` at a
    time per run and round, with the sampler seeded from ``seed``; ``objectives`` are metric names."""

    runs: tuple[TunedRun, ...]
    objectives: tuple[str, ...]
    constraints: Constraints
    trials: int
    batch: int
    seed: int
    sampler: str

    def run(self, name: str) -> TunedRun:
        """The tuned run called ``name``."""
        return next(r for r in self.runs if r.run == name)

    @property
    def directions(self) -> list[str]:
        """Optuna's direction of each objective."""
        return ["maximize" if o in MAXIMISED else "minimize" for o in self.objectives]

    def fingerprint(self, stop: float, algorithm: str) -> str:
        """What makes two studies the same (not the trial count): a resumed study must match it."""
        data = asdict(self)
        data.pop("trials")
        data["stop"] = stop
        data["algorithm"] = algorithm
        return json.dumps(data, sort_keys=True)

"""Tuning every controller's gains with the same budget, on Dask (docs/tuning.md).

A scenario's ``[tune]`` table names, per run (controller), the start values to
tune with their bounds, the objective(s) from the summary metrics (default
rms_ee, the RMS end-effector error of paper eq. 34 over the axes) and the
constraints every run must meet alike (peak |tau| budget, chattering bound, no
failed run). :func:`read_tune` reads it (:mod:`.table`), :func:`check_tune`
checks it against the FMUs (:mod:`.check`); :func:`run_tune` (:mod:`.run`)
runs one seeded Optuna study per run (:mod:`.study`), each trial a
co-simulation on the sweep's Dask cluster (:mod:`.trial`), and writes
trials.csv and best.toml (:mod:`.outputs`) and the figures (:mod:`.figures`).
"""

from __future__ import annotations

from .check import ResolvedParameter, ResolvedRun, check_tune
from .outputs import trials_columns
from .report import format_tune_summary
from .run import TuneResult, run_tune
from .spec import OBJECTIVE_METRICS, Constraints, TunedParameter, TunedRun, TuneSpec
from .study import STUDY_FILE
from .table import read_tune
from .trial import Limits, TrialRecord

__all__ = [
    "OBJECTIVE_METRICS",
    "STUDY_FILE",
    "Constraints",
    "Limits",
    "ResolvedParameter",
    "ResolvedRun",
    "TrialRecord",
    "TuneResult",
    "TuneSpec",
    "TunedParameter",
    "TunedRun",
    "check_tune",
    "format_tune_summary",
    "read_tune",
    "run_tune",
    "trials_columns",
]

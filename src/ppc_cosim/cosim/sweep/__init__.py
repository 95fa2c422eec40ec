"""Robustness sweeps: many co-simulations of one scenario on Dask, one summary row each.

A scenario's ``[sweep]`` table (docs/robustness.md) is resolved by
:func:`ppc_cosim.cosim.scenario.plan_sweep` into one :class:`~ppc_cosim.cosim.scenario.SweepRun`
per (point, run), every start value validated before anything runs. Each
becomes one Dask task, :func:`run_sweep_task` (:mod:`.task`), that runs the
co-simulation in its worker process with :func:`ppc_cosim.cosim.runner.execute`
and returns the run's summary row (the same as ``ppc-cosim run``) plus a few
sweep columns, and with ``keep_csv`` the recorded rows, which the client writes.

The cluster (:mod:`.cluster`) is a :class:`dask.distributed.LocalCluster` on
this machine's cores or an existing one given by its scheduler address.
:func:`run_sweep` (:mod:`.run`) submits and collects; :mod:`.table` writes and
reads sweep.csv; :mod:`.figures` draws the maps and prints the tables.

Failures: a run whose FMU fails is a row with status ``failed`` and the
message (the task itself succeeds); a task whose worker dies is rescheduled
by Dask (``allowed-failures``), a task that raises is retried (``retries``);
a task that still fails is a ``failed`` row naming the Dask error. The sweep
always completes with one row per run.
"""

from __future__ import annotations

from ..progress import SweepProgress
from .cluster import DEFAULT_RETRIES, check_workers, dask_client, default_workers
from .figures import format_sweep_tables, make_sweep_figures, safe_name
from .run import SweepResult, run_sweep
from .table import SWEEP_METRIC_COLUMNS, format_value, read_sweep_csv, sweep_columns, write_sweep_csv
from .task import TaskResult, run_sweep_task, sweep_row

__all__ = [
    "DEFAULT_RETRIES",
    "SWEEP_METRIC_COLUMNS",
    "SweepProgress",
    "SweepResult",
    "TaskResult",
    "check_workers",
    "dask_client",
    "default_workers",
    "format_sweep_tables",
    "format_value",
    "make_sweep_figures",
    "read_sweep_csv",
    "run_sweep",
    "run_sweep_task",
    "safe_name",
    "sweep_columns",
    "sweep_row",
    "write_sweep_csv",
]

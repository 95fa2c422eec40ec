"""How a run ended, as every engine returns it: the rows, the status and, for a failed run, the failure
as fields (where, which instance, which FMI call and status, and a joint outside the envelope)."""

from __future__ import annotations

import re
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .fmu_loader import LogRecord
from .metrics import prescribed_envelope
from .recording import Recorder
from .results import joint_errors
from .scenario import MetricsSpec, RunPlan

__all__ = [
    "EnvelopeExit",
    "Failure",
    "Outcome",
    "ProgressFn",
    "Recorder",
    "envelope_exit",
    "run_outcome",
    "start_value_origin",
]


ProgressFn = Callable[[int, int], None]
"""progress(steps done, steps in total)."""


@dataclass(frozen=True)
class EnvelopeExit:
    """A joint outside the prescribed envelope -dl < e_j / psi_j < du (paper eqs. 12-13) when a run failed.

    ``joint`` is 1-based; ``normalised_error`` is e_j / psi_j (1, signed: its magnitude is |e_j| / psi_j).
    """

    joint: int
    normalised_error: float


@dataclass(frozen=True)
class Failure:
    """Where a failed run stopped.

    ``time``: the t of the failing call, s (None: during initialisation);
    ``instance``: the failing instance (None: the engine cannot tell);
    ``call``: the FMI call (or the engine's) that failed; ``status``: the
    fmi2Status it gave (DISCARD, ERROR, FATAL; None: the engine cannot tell);
    ``envelope``: the first joint outside the envelope at the last recorded
    row, if one was.
    """

    time: float | None
    instance: str | None
    call: str
    status: str | None
    envelope: EnvelopeExit | None = None


@dataclass
class Outcome:
    """How a run ended: status "ok", "failed" or "interrupted", the rows, the logs and the failure.

    ``data`` holds the rows the engine kept: every row when it ran without a recorder, none when it
    streamed them to one (:func:`~ppc_cosim.cosim.runner.execute` then gives the Outcome the rows its
    recorder kept); ``columns`` names its columns.
    """

    name: str
    status: str
    message: str
    data: np.ndarray
    columns: list[str]
    wall_time: float
    logs: dict[str, list[LogRecord]] = field(default_factory=dict)
    failure: Failure | None = None

    @property
    def ok(self) -> bool:
        """True if the run reached the stop time."""
        return self.status == "ok"

    @property
    def table(self) -> dict[str, np.ndarray]:
        """The recorded columns by name (views of ``data``): time, then instance.variable."""
        return {name: self.data[:, i] for i, name in enumerate(self.columns)}


def envelope_exit(data: np.ndarray, columns: list[str], spec: MetricsSpec) -> EnvelopeExit | None:
    """The first joint whose e_j / psi_j is not inside (-dl, du) at the last row of ``data``, if any.

    e = plant.q - reference.q_ref and psi(t) of paper eq. 12 (the scenario's
    metrics); None without those columns. A controller that sees the row's
    values (Jacobi, or first in the Gauss-Seidel order) sees this same e.
    """
    if not len(data):
        return None
    last = {name: data[-1:, i] for i, name in enumerate(columns)}
    error = joint_errors(last, spec)
    psi = prescribed_envelope(last["time"], spec, error.shape[1]) if error is not None else None
    if error is None or psi is None:
        return None
    eps = (error / psi)[0]
    outside = np.flatnonzero(~((-spec.dl < eps) & (eps < spec.du)))  # a NaN is outside too
    if not outside.size:
        return None
    return EnvelopeExit(joint=int(outside[0]) + 1, normalised_error=float(eps[outside[0]]))


def start_value_origin(plan: RunPlan, instance: str | None, text: str) -> str:
    """`` (set in FILE: KEY, ...)``: the scenario keys of the start values of ``instance`` (None: of
    every instance) that ``text`` (an FMU's refusal) names as ``NAME = ...``, NAME a variable or its
    vector's base name; "" if it names none."""
    keys: list[str] = []
    for spec in plan.instances:
        if instance is not None and spec.name != instance:
            continue
        for variable, key in spec.start_keys:
            base = re.escape(re.sub(r"\[\d+\]\Z", "", variable))
            if key not in keys and re.search(rf"(?<![\w.\[]){base}(?:\[\d+\])? = ", text):
                keys.append(key)
    return f" (set in {plan.scenario}: {', '.join(keys)})" if keys else ""


def run_outcome(
    plan: RunPlan,
    status: str,
    message: str,
    data: np.ndarray,
    started: float,
    logs: dict[str, list[LogRecord]] | None = None,
    failure: Failure | None = None,
    last: np.ndarray | None = None,
) -> Outcome:
    """The Outcome of ``plan``, its wall time since ``started`` (perf_counter, s); a failure gets its
    envelope exit (:func:`envelope_exit`) at the last recorded row (``last``, default the last of
    ``data``)."""
    wall_time = _time.perf_counter() - started
    if failure is not None:
        rows = data if last is None else last
        failure = replace(failure, envelope=envelope_exit(rows, plan.column_names, plan.metrics))
    return Outcome(plan.name, status, message, data, plan.column_names, wall_time, logs or {}, failure)

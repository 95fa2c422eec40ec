"""A joint-space reference for any n-joint arm: a sine per joint, or a CSV table of q_ref(t).

Sines (the default), per joint i, f in Hz:

    q_ref,i(t)   = offset_i + amplitude_i sin(2 pi f_i t + phase_angle_i)
    dq_ref,i(t)  = 2 pi f_i amplitude_i cos(2 pi f_i t + phase_angle_i)
    ddq_ref,i(t) = -(2 pi f_i)^2 amplitude_i sin(2 pi f_i t + phase_angle_i)

Table (``table`` names a CSV file): rows ``t, q_1, ..., q_n`` (s, rad; one optional header
line), interpolated (:mod:`ppc_cosim.models.spline`) by the natural cubic spline through the rows
(``interpolation = "spline"``: ddq_ref = 0 at the first and last row) or by rest-to-rest quintics
between them (``"quintic"``: via points, dq_ref = ddq_ref = 0 at every row). Either way q_ref is
C2 and dq_ref, ddq_ref are the exact derivatives of the interpolant. The table must cover the
experiment: there is no extrapolation. Plain numpy; the
``JointTrajectory`` FMU (plant_fmu/joint_trajectory_slave.py) publishes it, docs/robots.md.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParameterError, PpcCosimError
from .laws.common import check_elements
from .params import finite, parameter, vector
from .spline import NaturalCubicSpline, QuinticViaPoints, TableInterpolant

__all__ = ["INTERPOLATIONS", "JointPath", "JointTrajectory", "read_joint_table"]

INTERPOLATIONS: dict[str, type[TableInterpolant]] = {
    "spline": NaturalCubicSpline,
    "quintic": QuinticViaPoints,
}
"""How a table is interpolated, by the ``interpolation`` parameter."""

_SPAN_TOLERANCE = 1e-9
"""Relative slack (times max(1, |t|)) at the ends of a table, for t = t0 + k h rounding."""


@dataclass(frozen=True)
class JointPath:
    """Parameters of the joint-space reference (rad, Hz); per-joint fields take a value per joint or one."""

    offset: float | tuple[float, ...] = parameter(
        0.0,
        "rad",
        "Sine centre: q_ref = offset + amplitude sin(2 pi frequency t + phase_angle)",
        per_joint=True,
    )
    amplitude: float | tuple[float, ...] = parameter(
        0.2, "rad", "Sine amplitude (any sign; 0 holds the joint at offset)", per_joint=True
    )
    frequency: float | tuple[float, ...] = parameter(
        0.1, "1/s", "Sine frequency f in Hz (cycles per second), >= 0", per_joint=True
    )
    phase_angle: float | tuple[float, ...] = parameter(0.0, "rad", "Sine phase at t = 0", per_joint=True)
    table: str = parameter(
        "",
        None,
        "CSV file of rows t, q_1..q_n (s, rad), absolute or relative to the resources folder;"
        " empty: the sines",
    )
    interpolation: str = parameter(
        "spline",
        None,
        "How the table is interpolated: 'spline' (natural cubic spline through the rows) or"
        " 'quintic' (rest-to-rest quintics between rows: dq_ref = ddq_ref = 0 at each row)",
    )

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "phase_angle"):
            check_elements(name, getattr(self, name), minimum=-math.inf)
        check_elements("frequency", self.frequency, minimum=0.0, strict=False)
        if not isinstance(self.table, str):
            raise ParameterError("table", self.table, "a file name (a string; empty for the sines)")
        if self.interpolation not in INTERPOLATIONS:
            raise ParameterError("interpolation", self.interpolation, "'spline' or 'quintic'")


def _joint_values(params: JointPath, n: int) -> tuple[np.ndarray, ...]:
    """(offset, amplitude, 2 pi f, phase_angle) as n-vectors (ParameterError on a wrong count)."""
    names = ("offset", "amplitude", "frequency", "phase_angle")
    offset, amplitude, frequency, phase = (vector(name, getattr(params, name), n) for name in names)
    return offset, amplitude, 2.0 * math.pi * frequency, phase


def read_joint_table(path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(t (N,), q (N, n)) of a CSV table ``t, q_1..q_n`` (one optional header line); N >= 2, t increasing."""
    try:
        with path.open(newline="", encoding="utf-8") as stream:
            rows = [row for row in csv.reader(stream) if row and any(cell.strip() for cell in row)]
    except OSError as exc:
        raise ParameterError("table", str(path), f"a readable CSV file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ParameterError("table", str(path), "a CSV text file in UTF-8") from None
    if rows and not _is_numeric(rows[0]):
        rows = rows[1:]  # the header line
    numbers = []
    for line, row in enumerate(rows, start=1):
        if len(row) != n + 1 or not _is_numeric(row):
            raise ParameterError(
                "table", str(path), f"{n + 1} numbers per row (t, q_1..q_{n}); data row {line} is {row}"
            )
        numbers.append([float(cell) for cell in row])
    table = np.array(numbers, dtype=float).reshape(-1, n + 1)
    if len(table) < 2:
        raise ParameterError("table", str(path), "at least 2 rows of t, q_1..q_n")
    if not np.all(np.isfinite(table)):
        raise ParameterError("table", str(path), "finite numbers in every row")
    steps = np.diff(table[:, 0])
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0)) + 2
        raise ParameterError("table", str(path), f"strictly increasing times t (data row {bad} does not)")
    return table[:, 0], table[:, 1:]


def _is_numeric(row: list[str]) -> bool:
    try:
        [float(cell) for cell in row]
    except ValueError:
        return False
    return True


class JointTrajectory:
    """q_ref, dq_ref, ddq_ref (rad, rad/s, rad/s^2) of an n-joint arm from :class:`JointPath`.

    ``base``: the folder a relative ``table`` path is taken from (an FMU's resources folder).
    """

    def __init__(self, params: JointPath, n: int, base: Path | None = None) -> None:
        self.params = params
        self.n = n
        self.spline: TableInterpolant | None = None
        self.table_path: Path | None = None
        if params.table:
            path = Path(params.table)
            self.table_path = path if path.is_absolute() or base is None else base / path
            self.spline = INTERPOLATIONS[params.interpolation](*read_joint_table(self.table_path, n))
        else:
            self.offset, self.amplitude, self.omega, self.phase = _joint_values(params, n)

    def check_covers(self, start: float, stop: float | None) -> None:
        """ParameterError if a table does not cover [start, stop] (s); the sines cover every time."""
        if self.spline is None:
            return
        first, last = self.spline.span
        end = start if stop is None else stop
        if not (self._inside(start) and self._inside(end)):
            raise ParameterError(
                "table",
                str(self.table_path),
                f"times covering the experiment [{finite('start', start):g}, {end:g}] s"
                f" (the table covers [{first:g}, {last:g}] s)",
            )

    def _inside(self, t: float) -> bool:
        first, last = self.spline.span if self.spline is not None else (-math.inf, math.inf)
        slack = _SPAN_TOLERANCE * max(1.0, abs(t))
        return first - slack <= t <= last + slack

    def samples(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_ref, dq_ref, ddq_ref) at every element of ``times`` (s): three (len(times), n) arrays."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if self.spline is not None:
            outside = [t for t in times.tolist() if not self._inside(t)]
            if outside:
                first, last = self.spline.span
                raise PpcCosimError(
                    f"t = {outside[0]:g} s is outside the trajectory table {self.table_path}"
                    f" ([{first:g}, {last:g}] s): a table is not extrapolated"
                )
            return self.spline.evaluate(times)
        return self._sines(self.omega[None, :] * times[:, None] + self.phase[None, :])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_ref, dq_ref, ddq_ref) at time t (s), each of shape (n,)."""
        if self.spline is None:  # the sines on (n,) arrays: the same floats as a row of samples()
            return self._sines(self.omega * t + self.phase)
        q, dq, ddq = self.samples(np.array([t]))
        return q[0], dq[0], ddq[0]

    def _sines(self, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_ref, dq_ref, ddq_ref) of the sines at ``angle`` = 2 pi f t + phase_angle (last axis: joints)."""
        sine, cosine = np.sin(angle), np.cos(angle)
        q = self.offset + self.amplitude * sine
        dq = self.amplitude * self.omega * cosine
        ddq = -self.amplitude * self.omega**2 * sine
        return q, dq, ddq

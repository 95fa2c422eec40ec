"""The desired trajectory: paper eq. 33 in Cartesian space, mapped to joints.

    x(t) = x0 + vx t,  y(t) = y0 + ay sin(wy t),  z(t) = z0 + az cos(wz t)   (eq. 33)

q_ref by the closed-form elbow-up inverse kinematics of the anthropomorphic
RRR arm (q3 < 0), dq_ref = J^-1 dp and ddq_ref = J^-1 (ddp - dJ dq_ref), with
J and dJ analytic (Pinocchio), never finite differences, and J^-1 by its
adjugate (closed form, like the inverse kinematics).

:meth:`ReferenceTrajectory.sample` computes one instant; :meth:`ReferenceTrajectory.samples`
many at once, vectorised, giving the same floats bit for bit (the same operations in the same
order: numpy's sin and cos, math's acos, atan2 and hypot, one Pinocchio call per instant for J
and dJ, numpy's matmul per instant). :class:`ReferenceGrid` serves a stepping host from blocks of
such samples on its communication grid.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import PpcCosimError, RobotDescriptionError
from .params import finite, parameter
from .robot import RobotModel

__all__ = [
    "CartesianPath",
    "ReferenceTrajectory",
    "ReferenceSample",
    "ReferenceSamples",
    "anthropomorphic_lengths",
    "inverse_3x3",
]


@dataclass(frozen=True)
class CartesianPath:
    """Coefficients of paper eq. 33 (m, m/s, rad/s)."""

    x0: float = parameter(0.85, "m", "x(t) = x0 + vx t: offset (paper eq. 33)")
    vx: float = parameter(-0.01, "m/s", "x(t) = x0 + vx t: speed (paper eq. 33)")
    y0: float = parameter(0.2, "m", "y(t) = y0 + ay sin(wy t): offset (paper eq. 33)")
    ay: float = parameter(0.2, "m", "y(t) = y0 + ay sin(wy t): amplitude (paper eq. 33)")
    wy: float = parameter(0.5, "rad/s", "y(t) = y0 + ay sin(wy t): angular frequency (paper eq. 33)")
    z0: float = parameter(0.7, "m", "z(t) = z0 + az cos(wz t): offset (paper eq. 33)")
    az: float = parameter(0.2, "m", "z(t) = z0 + az cos(wz t): amplitude (paper eq. 33)")
    wz: float = parameter(0.5, "rad/s", "z(t) = z0 + az cos(wz t): angular frequency (paper eq. 33)")

    def __post_init__(self) -> None:
        for name in ("x0", "vx", "y0", "ay", "wy", "z0", "az", "wz"):
            finite(name, getattr(self, name))

    def derivatives(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, dp/dt, d2p/dt2) at t: m, m/s, m/s^2 (each sine and cosine evaluated once)."""
        sin_y, cos_y = math.sin(self.wy * t), math.cos(self.wy * t)
        sin_z, cos_z = math.sin(self.wz * t), math.cos(self.wz * t)
        position = np.array([self.x0 + self.vx * t, self.y0 + self.ay * sin_y, self.z0 + self.az * cos_z])
        velocity = np.array([self.vx, self.ay * self.wy * cos_y, -self.az * self.wz * sin_z])
        acceleration = np.array([0.0, -self.ay * self.wy**2 * sin_y, -self.az * self.wz**2 * cos_z])
        return position, velocity, acceleration

    def derivatives_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`derivatives` at every element of ``times``: three (N, 3) arrays, the same floats."""
        times = np.asarray(times, dtype=float)
        sin_y, cos_y = np.sin(self.wy * times), np.cos(self.wy * times)
        sin_z, cos_z = np.sin(self.wz * times), np.cos(self.wz * times)
        position = np.stack(
            (self.x0 + self.vx * times, self.y0 + self.ay * sin_y, self.z0 + self.az * cos_z), 1
        )
        velocity = np.stack(
            (np.full(times.size, self.vx), self.ay * self.wy * cos_y, -self.az * self.wz * sin_z), 1
        )
        acceleration = np.stack(
            (np.zeros(times.size), -self.ay * self.wy**2 * sin_y, -self.az * self.wz**2 * cos_z), 1
        )
        return position, velocity, acceleration

    def position(self, t: float) -> np.ndarray:
        """p(t), m."""
        return self.derivatives(t)[0]

    def velocity(self, t: float) -> np.ndarray:
        """dp/dt, m/s."""
        return self.derivatives(t)[1]

    def acceleration(self, t: float) -> np.ndarray:
        """d2p/dt2, m/s^2."""
        return self.derivatives(t)[2]


@dataclass(frozen=True)
class ReferenceSample:
    """The reference at one instant."""

    t: float
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    ee: np.ndarray


@dataclass(frozen=True)
class ReferenceSamples:
    """The reference at the first ``count`` of the instants asked for: (count, 3) arrays, row k at t[k].

    ``count`` falls short of the instants asked for where the path leaves the arm's reach or
    passes a singular configuration: :meth:`ReferenceTrajectory.sample` raises there.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    ee: np.ndarray

    @property
    def count(self) -> int:
        """Number of instants computed."""
        return len(self.t)


def _each(function: Callable[..., float], *arrays: np.ndarray) -> np.ndarray:
    """``function`` (a math function) applied element by element: its floats exactly, for any numpy build."""
    return np.fromiter(map(function, *(a.tolist() for a in arrays)), float, arrays[0].size)


def _regular_prefix(jacobians: np.ndarray) -> tuple[int, np.ndarray]:
    """(m, the inverses of the first m of the (N, 3, 3) ``jacobians``): m stops at the first matrix
    :func:`inverse_3x3` refuses; the same adjugate arithmetic, element for element."""
    a, b, c, d, e, f, g, h, i = (jacobians[:, k // 3, k % 3] for k in range(9))
    adjugate = (
        (e * i - f * h, c * h - b * i, b * f - c * e),
        (f * g - d * i, a * i - c * g, c * d - a * f),
        (d * h - e * g, b * g - a * h, a * e - b * d),
    )
    det = a * adjugate[0][0] + b * adjugate[1][0] + c * adjugate[2][0]
    largest = np.max(np.abs(jacobians.reshape(-1, 9)), axis=1)
    cubed = _each(lambda x: x**3, largest)  # Python's float power, as inverse_3x3 rounds it
    singular = ~np.isfinite(det) | (np.abs(det) <= 1e-12 * cubed)
    m = int(np.argmax(singular)) if singular.any() else len(det)
    inverse = np.stack([np.stack(row, 1) for row in adjugate], 1)[:m] / det[:m, None, None]
    return m, inverse


def _times_vectors(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """matrices[k] @ vectors[k] for every k, by numpy's matmul of each pair (the rounding of ``@``)."""
    return np.matmul(matrices, vectors[:, :, None])[:, :, 0]


def inverse_3x3(matrix: np.ndarray) -> np.ndarray | None:
    """The inverse of a 3x3 matrix by its adjugate, adj(A) / det(A).

    Several times cheaper than ``np.linalg.solve`` for one 3x3 system, and
    one inverse serves both dq_ref and ddq_ref. None if the matrix is
    singular to working precision (|det| <= 1e-12 max|a_ij|^3) or not finite.
    """
    (a, b, c), (d, e, f), (g, h, i) = matrix.tolist()
    adjugate = (
        (e * i - f * h, c * h - b * i, b * f - c * e),
        (f * g - d * i, a * i - c * g, c * d - a * f),
        (d * h - e * g, b * g - a * h, a * e - b * d),
    )
    det = a * adjugate[0][0] + b * adjugate[1][0] + c * adjugate[2][0]
    if not math.isfinite(det) or abs(det) <= 1e-12 * max(map(abs, (a, b, c, d, e, f, g, h, i))) ** 3:
        return None
    return np.array(adjugate) / det


def anthropomorphic_lengths(robot: RobotModel) -> tuple[float, float, float]:
    """(l1, l2, l3) of a yaw-pitch-pitch arm, read from the robot description.

    l1: height of joint 2 above the base, l2: joint 2 to joint 3, l3: joint 3
    to the end-effector frame. Raises if the arm is not of that kind.
    """
    if robot.n != 3:
        raise RobotDescriptionError(
            f"the Cartesian reference's inverse kinematics needs a 3-joint yaw-pitch-pitch arm;"
            f" {robot.source or robot.model.name} has {robot.n} joints"
        )
    model = robot.model
    l1 = float(model.jointPlacements[2].translation[2])
    l2 = float(np.linalg.norm(model.jointPlacements[3].translation))
    frame = model.frames[robot.ee_frame_id]
    if frame.parentJoint != 3:
        raise RobotDescriptionError("the end-effector frame must be attached to joint 3")
    l3 = float(np.linalg.norm(frame.placement.translation))
    return l1, l2, l3


class ReferenceTrajectory:
    """q_ref, dq_ref, ddq_ref and ee_ref of a Cartesian path for the RRR arm."""

    def __init__(self, robot: RobotModel, path: CartesianPath | None = None) -> None:
        self.robot = robot
        self.path = path or CartesianPath()
        self.l1, self.l2, self.l3 = anthropomorphic_lengths(robot)
        probe = self.path.position(0.0)
        if not np.allclose(robot.ee_position(self.inverse_kinematics(probe)), probe, atol=1e-9):
            raise RobotDescriptionError(
                f"{robot.source}: forward kinematics does not match the yaw-pitch-pitch"
                " conventions of docs/paper-model.md section 1"
            )

    def inverse_kinematics(self, p: np.ndarray) -> np.ndarray:
        """Elbow-up (q3 < 0) joint angles reaching position p, rad."""
        x, y, z = np.asarray(p, dtype=float).tolist()
        r = math.hypot(x, y)
        height = z - self.l1
        cos_q3 = (r * r + height * height - self.l2**2 - self.l3**2) / (2.0 * self.l2 * self.l3)
        if not -1.0 <= cos_q3 <= 1.0:
            raise PpcCosimError(
                f"reference position {p.tolist()} m is out of the arm's reach"
                f" (|p - joint 2| must lie in [{abs(self.l2 - self.l3):g}, {self.l2 + self.l3:g}] m)"
            )
        q3 = -math.acos(cos_q3)
        q2 = math.atan2(height, r) - math.atan2(self.l3 * math.sin(q3), self.l2 + self.l3 * math.cos(q3))
        q1 = math.atan2(y, x)
        return np.array([q1, q2, q3])

    def inverse_kinematics_at(self, positions: np.ndarray) -> np.ndarray:
        """:meth:`inverse_kinematics` of the first m of the (N, 3) ``positions``, (m, 3): m stops at the
        first position out of reach."""
        x, y, z = positions.T
        r = _each(math.hypot, x, y)
        height = z - self.l1
        cos_q3 = (r * r + height * height - self.l2**2 - self.l3**2) / (2.0 * self.l2 * self.l3)
        outside = ~((cos_q3 >= -1.0) & (cos_q3 <= 1.0))  # a NaN too
        m = int(np.argmax(outside)) if outside.any() else len(cos_q3)
        x, y, r, height = x[:m], y[:m], r[:m], height[:m]
        q3 = -_each(math.acos, cos_q3[:m])
        q2 = _each(math.atan2, height, r) - _each(
            math.atan2, self.l3 * np.sin(q3), self.l2 + self.l3 * np.cos(q3)
        )
        return np.stack((_each(math.atan2, y, x), q2, q3), 1)

    def samples(self, times: np.ndarray) -> ReferenceSamples:
        """:meth:`sample` at every element of ``times`` (s), vectorised, the same floats bit for bit.

        Stops before the first instant :meth:`sample` would refuse (:attr:`ReferenceSamples.count`).
        """
        times = np.asarray(times, dtype=float)
        p, dp, ddp = self.path.derivatives_at(times)
        q = self.inverse_kinematics_at(p)
        jacobians = self.robot.ee_jacobians(q)
        m, inverse = _regular_prefix(jacobians)
        q, p, dp, ddp = q[:m], p[:m], dp[:m], ddp[:m]
        dq = _times_vectors(inverse, dp)
        djac = self.robot.ee_jacobian_dots(q, dq)
        ddq = _times_vectors(inverse, ddp - _times_vectors(djac, dq))
        return ReferenceSamples(t=times[:m], q=q, dq=dq, ddq=ddq, ee=p)

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t (s)."""
        p, dp, ddp = self.path.derivatives(t)
        q = self.inverse_kinematics(p)
        inverse = inverse_3x3(self.robot.ee_jacobian(q))
        if inverse is None:
            raise PpcCosimError(
                f"the reference passes a singular configuration of the arm at t = {t:g} s"
                f" (q = {q.tolist()} rad: the end-effector Jacobian is singular)"
            )
        dq = inverse @ dp
        djac = self.robot.ee_jacobian_dot(q, dq)
        ddq = inverse @ (ddp - djac @ dq)
        return ReferenceSample(t=t, q=q, dq=dq, ddq=ddq, ee=p)

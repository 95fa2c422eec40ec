"""The uncertain manipulator (paper eq. 9 and Table 2), as plain Python.

    M(q) ddq + C(q, dq) dq + G(q) + Fr(dq) = tau - tau_d(t)

with the true M, C, G equal to the nominal (Table 1) ones divided by
(1 - mismatch) (Table 2: dM = 0.2 M), Fr_i = coulomb_i sgn(dq_i) + viscous_i dq_i
and tau_d,i = A_i sin(w t). The state is integrated over each step with the
torque held (zero-order hold), by fixed-step RK4 or the paper's explicit Euler.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import NonFiniteError, ParameterError
from .params import all_finite, finite, parameter, positive, positive_int, vector
from .robot import RobotModel

__all__ = [
    "PlantParameters",
    "ManipulatorPlant",
    "PAPER_DISTURBANCE_AMPLITUDE",
    "INTEGRATORS",
    "default_disturbance_amplitude",
]

PAPER_DISTURBANCE_AMPLITUDE = (4.0, 5.0, 6.0)
"""Table 2: tau_d = [4, 5, 6] sin(t) N m."""

INTEGRATORS = ("rk4", "euler")

_MAX_REVERSALS_PER_SUBSTEP = 4
_BISECTIONS = 30

DEFAULT_RK4_SUBSTEPS = 1
"""RK4 substeps per communication step; reversal-locating RK4 is exact to ~1e-12 at 1 ms (docs/choices.md)."""


def default_disturbance_amplitude(n: int) -> tuple[float, ...]:
    """The default A of tau_d = A sin(w t), N m: the paper's [4, 5, 6] for 3 joints, else zero."""
    return PAPER_DISTURBANCE_AMPLITUDE if n == 3 else (0.0,) * n


@dataclass(frozen=True)
class PlantParameters:
    """Uncertainty and integration settings of the plant (paper Table 2).

    Vector fields take one value per joint, or a scalar for all joints.
    ``disturbance_amplitude=None`` means the paper's [4, 5, 6] N m for a
    3-joint arm and zero for any other arm.
    """

    mismatch: float = parameter(0.2, "1", "Parameter mismatch: true M = M^/(1 - mismatch), < 1")
    coulomb: float | tuple[float, ...] = parameter(
        0.1, "N.m", "Coulomb friction coefficient, >= 0", per_joint=True
    )
    viscous: float | tuple[float, ...] = parameter(
        2.0, "N.m.s/rad", "Viscous friction coefficient, >= 0", per_joint=True
    )
    disturbance_amplitude: float | tuple[float, ...] | None = parameter(
        None,
        "N.m",
        "Disturbance amplitude A in A sin(w t)",
        per_joint=True,
        joint_default=default_disturbance_amplitude,
    )
    disturbance_frequency: float = parameter(1.0, "rad/s", "Disturbance angular frequency w")
    integrator: Literal["rk4", "euler"] = parameter("rk4", None, "Integrator: 'rk4' or 'euler' (the paper's)")
    substeps: int = parameter(DEFAULT_RK4_SUBSTEPS, None, "Integrator substeps per communication step, >= 1")
    max_joint_speed: float = parameter(1.0e3, "rad/s", "Divergence guard: |dq| above it is an error")
    noise_q_std: float | tuple[float, ...] = parameter(
        0.0, "rad", "Sensor noise: std of the measured q, >= 0", per_joint=True
    )
    noise_dq_std: float | tuple[float, ...] = parameter(
        0.0, "rad/s", "Sensor noise: std of the measured dq, >= 0", per_joint=True
    )
    noise_seed: int = parameter(0, None, "Sensor noise: seed of its generator, >= 0")

    def __post_init__(self) -> None:
        mismatch = finite("mismatch", self.mismatch)
        if mismatch >= 1.0:
            raise ParameterError("mismatch", self.mismatch, "a number < 1 (dM = mismatch M)")
        finite("disturbance_frequency", self.disturbance_frequency)
        if self.integrator not in INTEGRATORS:
            raise ParameterError("integrator", self.integrator, f"one of {', '.join(INTEGRATORS)}")
        positive_int("substeps", self.substeps)
        positive("max_joint_speed", self.max_joint_speed)
        if isinstance(self.noise_seed, bool) or not isinstance(self.noise_seed, int | np.integer):
            raise ParameterError("noise_seed", self.noise_seed, "an integer >= 0")
        if self.noise_seed < 0:
            raise ParameterError("noise_seed", self.noise_seed, "an integer >= 0")

    @property
    def inertia_scale(self) -> float:
        """Factor from the nominal to the true M, C, G: 1 / (1 - mismatch)."""
        return 1.0 / (1.0 - float(self.mismatch))


@dataclass
class _Resolved:
    coulomb: np.ndarray
    viscous: np.ndarray
    amplitude: np.ndarray
    frequency: float
    substeps: int
    max_speed: float
    euler: bool
    noise_q: np.ndarray
    noise_dq: np.ndarray
    noisy: bool


class ManipulatorPlant:
    """The true, uncertain robot; integrates its state over held-torque steps.

    ``nominal`` is the Table 1 model the controllers use; the plant makes its
    own true model from it, scaled by ``params.inertia_scale``.
    """

    def __init__(
        self,
        nominal: RobotModel,
        params: PlantParameters | None = None,
        q0: np.ndarray | None = None,
        dq0: np.ndarray | None = None,
        t0: float = 0.0,
    ) -> None:
        self.params = params = params or PlantParameters()
        n = nominal.n
        self.nominal = nominal
        self.true_model = nominal.scaled(params.inertia_scale)
        amplitude = params.disturbance_amplitude
        if amplitude is None:
            amplitude = default_disturbance_amplitude(n)
        self._p = _Resolved(
            coulomb=vector("coulomb", params.coulomb, n, minimum=0.0),
            viscous=vector("viscous", params.viscous, n, minimum=0.0),
            amplitude=vector("disturbance_amplitude", amplitude, n),
            frequency=float(params.disturbance_frequency),
            substeps=int(params.substeps),
            max_speed=float(params.max_joint_speed),
            euler=params.integrator == "euler",
            noise_q=vector("noise_q_std", params.noise_q_std, n, minimum=0.0),
            noise_dq=vector("noise_dq_std", params.noise_dq_std, n, minimum=0.0),
            noisy=bool(np.any(params.noise_q_std) or np.any(params.noise_dq_std)),
        )
        self.t0 = float(t0)
        self.q0 = np.array(vector("q0", np.zeros(n) if q0 is None else q0, n))
        self.dq0 = np.array(vector("dq0", np.zeros(n) if dq0 is None else dq0, n))
        self.reset()

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.nominal.n

    def reset(self) -> None:
        """Back to the initial state (q0, dq0) at t0, and the noise generator to its seed."""
        self.t = self.t0
        self.q = self.q0.copy()
        self.dq = self.dq0.copy()
        self._rng = np.random.Generator(np.random.PCG64(int(self.params.noise_seed)))

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """The sensors' (q, dq): the state plus N(0, noise_q_std^2), N(0, noise_dq_std^2) noise.

        Each call draws new noise (call it once per sample); with zero noise the
        state is returned exactly and no random number is drawn.
        """
        if not self._p.noisy:
            return self.q.copy(), self.dq.copy()
        n = self.n
        return (
            self.q + self._p.noise_q * self._rng.standard_normal(n),
            self.dq + self._p.noise_dq * self._rng.standard_normal(n),
        )

    def disturbance(self, t: float) -> np.ndarray:
        """tau_d(t) = A sin(w t), N m (Table 2)."""
        return self._p.amplitude * math.sin(self._p.frequency * t)

    def friction(self, dq: np.ndarray, sign: np.ndarray | None = None) -> np.ndarray:
        """Fr(dq) = coulomb sgn(dq) + viscous dq, N m (Table 2; sgn(0) = 0, eq. 1).

        ``sign`` replaces sgn(dq) where the integrator holds the friction branch fixed.
        """
        return self._p.coulomb * (np.sign(dq) if sign is None else sign) + self._p.viscous * dq

    def acceleration(
        self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, sign: np.ndarray | None = None
    ) -> np.ndarray:
        """ddq = M^-1 (tau - tau_d(t) - Fr(dq) - C dq - G) of the true robot, rad/s^2."""
        return self.true_model.forward_dynamics(q, dq, tau - self.disturbance(t) - self.friction(dq, sign))

    def ee_position(self) -> np.ndarray:
        """End-effector position of the current state, m."""
        return self.true_model.ee_position(self.q)

    def step(self, t: float, h: float, tau: np.ndarray) -> None:
        """Advance the state from t to t + h with tau held (RK4 or explicit Euler substeps).

        Raises :class:`NonFiniteError` if tau or the new state is not finite or
        a joint speed exceeds ``max_joint_speed``; the state is then unchanged.
        """
        tau = np.asarray(tau, dtype=float)
        if not all_finite(tau):
            bad = ", ".join(f"tau[{i + 1}]" for i in np.flatnonzero(~np.isfinite(tau)))
            raise NonFiniteError(f"input {bad}", t, tau.tolist())
        q, dq = self.q, self.dq
        k = self._p.substeps
        dt = h / k
        for i in range(k):
            ts = t + i * dt
            if self._p.euler:
                ddq = self.acceleration(ts, q, dq, tau)
                q, dq = q + dt * dq, dq + dt * ddq
            else:
                q, dq = self._rk4_piecewise(ts, dt, q, dq, tau)
        # |dq_i| <= max_speed is False for a NaN too: one pass tests divergence and non-finite speeds
        limit = self._p.max_speed
        if not (all(abs(v) <= limit for v in dq.tolist()) and all_finite(q)):
            raise NonFiniteError(
                "plant state diverged (non-finite, or |dq| above max_joint_speed ="
                f" {self._p.max_speed:g} rad/s) in this step; (q, dq)",
                t + h,
                np.concatenate([q, dq]).tolist(),
            )
        self.q, self.dq, self.t = q, dq, t + h

    def _rk4_piecewise(
        self, t: float, dt: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 substep that resolves a joint-velocity reversal of the Coulomb term.

        The friction branch sgn(dq) is held over the substep, so each RK4 step
        integrates a smooth field; if a joint speed changes sign, the reversal
        is located by bisection, the step is split there and the rest
        continues on the new branch (at most a few times per substep).
        """
        remaining = dt
        for _ in range(_MAX_REVERSALS_PER_SUBSTEP):
            sign = np.sign(dq)
            q_new, dq_new = self._rk4(t, remaining, q, dq, tau, sign)
            moving = sign != 0.0
            if not ((np.sign(dq_new) != sign) & moving).any():
                return q_new, dq_new
            lo, hi = 0.0, remaining
            for _ in range(_BISECTIONS):
                mid = 0.5 * (lo + hi)
                _, dq_mid = self._rk4(t, mid, q, dq, tau, sign)
                if ((np.sign(dq_mid) != sign) & moving).any():
                    hi = mid
                else:
                    lo = mid
            q, dq = self._rk4(t, hi, q, dq, tau, sign)
            t, remaining = t + hi, remaining - hi
            if remaining <= 0.0:
                return q, dq
        return self._rk4(t, remaining, q, dq, tau, np.sign(dq))

    def _rk4(
        self, t: float, dt: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, sign: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of dt from (q, dq) at t with tau held and the friction branch ``sign`` fixed."""
        # acceleration() term by term (the same rounding), with the substep's constants computed once:
        # ddq = FD(q, dq, (tau - tau_d(t)) - (coulomb sgn + viscous dq))
        forward_dynamics = self.true_model.forward_dynamics
        viscous = self._p.viscous
        coulomb = self._p.coulomb * sign
        half = 0.5 * dt
        drive_mid = tau - self.disturbance(t + half)
        a1 = forward_dynamics(q, dq, tau - self.disturbance(t) - (coulomb + viscous * dq))
        q2, dq2 = q + half * dq, dq + half * a1
        a2 = forward_dynamics(q2, dq2, drive_mid - (coulomb + viscous * dq2))
        q3, dq3 = q + half * dq2, dq + half * a2
        a3 = forward_dynamics(q3, dq3, drive_mid - (coulomb + viscous * dq3))
        q4, dq4 = q + dt * dq3, dq + dt * a3
        a4 = forward_dynamics(q4, dq4, tau - self.disturbance(t + dt) - (coulomb + viscous * dq4))
        q_new = q + dt / 6.0 * (dq + 2.0 * dq2 + 2.0 * dq3 + dq4)
        dq_new = dq + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        return q_new, dq_new

    def get_state(self) -> dict:
        """The full internal state, JSON-serialisable (for FMU get/set state)."""
        return {
            "t": self.t,
            "q": self.q.tolist(),
            "dq": self.dq.tolist(),
            "rng": self._rng.bit_generator.state,
        }

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`."""
        self.t = float(state["t"])
        self.q = np.array(state["q"], dtype=float)
        self.dq = np.array(state["dq"], dtype=float)
        self._rng.bit_generator.state = state["rng"]

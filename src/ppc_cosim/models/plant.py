"""The uncertain manipulator (paper eq. 9 and Table 2), as plain Python.

    M(q) ddq + C(q, dq) dq + G(q) + Fr(dq) = tau - tau_d(t)

with the true M, C, G equal to the nominal (Table 1) ones divided by
(1 - mismatch) (Table 2: dM = 0.2 M), Fr_i = coulomb_i sgn(dq_i) + viscous_i dq_i
and tau_d,i = A_i sin(w t). The state is integrated over each step with the
torque held (zero-order hold), by fixed-step RK4 or the paper's explicit Euler.

:meth:`ManipulatorPlant.step` integrates on lists of floats, not arrays: on a few joints each
numpy operation costs more than a Python loop over them, a plain ``for`` loop less than
``any()``/``all()`` over a generator, and on Python 3.11 ``zip(..., strict=...)`` a third more than
``zip`` (the lists all have one element per joint by construction). Every element goes through
the same operations in the same order as in the array methods (:meth:`ManipulatorPlant.acceleration`),
so the floats are the same.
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
        self._amplitude = self._p.amplitude.tolist()  # the step's float copies of the arrays above
        self._coulomb = self._p.coulomb.tolist()
        self._viscous = self._p.viscous.tolist()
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
        The substeps work on plain floats, the same operations in the same order
        as :meth:`acceleration` on arrays (the same floats, without numpy's
        per-operation cost on a few joints).
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self.q.shape:
            raise ParameterError("tau", tau.tolist(), f"{self.n} numbers (one per joint)")
        torque = tau.tolist()
        if not all_finite(torque):
            bad = ", ".join(f"tau[{i + 1}]" for i in np.flatnonzero(~np.isfinite(tau)))
            raise NonFiniteError(f"input {bad}", t, torque)
        q, dq = self.q.tolist(), self.dq.tolist()
        k = self._p.substeps
        dt = h / k
        for i in range(k):
            ts = t + i * dt
            if self._p.euler:
                ddq = self._acceleration(ts, q, dq, torque, _signs(dq))
                q, dq = _plus_scaled(q, dt, dq), _plus_scaled(dq, dt, ddq)
            else:
                q, dq = self._rk4_piecewise(ts, dt, q, dq, torque)
        if not (_within(dq, self._p.max_speed) and all_finite(q)):
            raise NonFiniteError(
                "plant state diverged (non-finite, or |dq| above max_joint_speed ="
                f" {self._p.max_speed:g} rad/s) in this step; (q, dq)",
                t + h,
                q + dq,
            )
        self.q, self.dq, self.t = np.array(q), np.array(dq), t + h

    def _acceleration(
        self, t: float, q: list[float], dq: list[float], tau: list[float], sign: list[float]
    ) -> list[float]:
        """:meth:`acceleration` on floats: ddq = FD(q, dq, tau - tau_d(t) - Fr(dq)), sgn(dq) = ``sign``.

        tau_d = A sin(w t), Fr = coulomb sgn + viscous dq, rounded as :meth:`acceleration` does.
        """
        s = math.sin(self._p.frequency * t)
        terms = zip(tau, self._amplitude, self._coulomb, sign, self._viscous, dq)  # noqa: B905 (module note)
        net = [u - a * s - (c * g + v * w) for u, a, c, g, v, w in terms]
        return self.true_model.forward_dynamics_of(q, dq, net)

    def _rk4_piecewise(
        self, t: float, dt: float, q: list[float], dq: list[float], tau: list[float]
    ) -> tuple[list[float], list[float]]:
        """One RK4 substep that resolves a joint-velocity reversal of the Coulomb term.

        The friction branch sgn(dq) is held over the substep, so each RK4 step
        integrates a smooth field; if a joint speed changes sign, the reversal
        is located by bisection, the step is split there and the rest
        continues on the new branch (at most a few times per substep).
        """
        remaining = dt
        for _ in range(_MAX_REVERSALS_PER_SUBSTEP):
            sign = _signs(dq)
            q_new, dq_new = self._rk4(t, remaining, q, dq, tau, sign)
            if not _reverses(sign, dq_new):
                return q_new, dq_new
            lo, hi = 0.0, remaining
            for _ in range(_BISECTIONS):
                mid = 0.5 * (lo + hi)
                _, dq_mid = self._rk4(t, mid, q, dq, tau, sign)
                if _reverses(sign, dq_mid):
                    hi = mid
                else:
                    lo = mid
            q, dq = self._rk4(t, hi, q, dq, tau, sign)
            t, remaining = t + hi, remaining - hi
            if remaining <= 0.0:
                return q, dq
        return self._rk4(t, remaining, q, dq, tau, _signs(dq))

    def _rk4(
        self, t: float, dt: float, q: list[float], dq: list[float], tau: list[float], sign: list[float]
    ) -> tuple[list[float], list[float]]:
        """One RK4 step of dt from (q, dq) at t with tau held and the friction branch ``sign`` fixed.

        Stage j: ddq_j = :meth:`acceleration` (t_j, q_j, dq_j) on that branch; then
        q+ = q + dt/6 (dq + 2 dq2 + 2 dq3 + dq4), dq+ likewise with ddq_j.
        """
        acceleration = self._acceleration
        half = 0.5 * dt
        a1 = acceleration(t, q, dq, tau, sign)
        q2, dq2 = _plus_scaled(q, half, dq), _plus_scaled(dq, half, a1)
        a2 = acceleration(t + half, q2, dq2, tau, sign)
        q3, dq3 = _plus_scaled(q, half, dq2), _plus_scaled(dq, half, a2)
        a3 = acceleration(t + half, q3, dq3, tau, sign)
        q4, dq4 = _plus_scaled(q, dt, dq3), _plus_scaled(dq, dt, a3)
        a4 = acceleration(t + dt, q4, dq4, tau, sign)
        sixth = dt / 6.0
        return _rk4_sum(q, sixth, dq, dq2, dq3, dq4), _rk4_sum(dq, sixth, a1, a2, a3, a4)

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


def _signs(values: list[float]) -> list[float]:
    """np.sign of each value: 1.0, -1.0 or 0.0 (for -0.0 too), and NaN for NaN; the Coulomb term's branch."""
    return [1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0 if v == 0.0 else v for v in values]


def _reverses(sign: list[float], dq: list[float]) -> bool:
    """True if a joint moving on branch ``sign`` (sgn != 0) has a speed of another sign, 0 or NaN."""
    for s, v in zip(sign, dq):  # noqa: B905, SIM110 (module note)
        if s != 0.0 and not s * v > 0.0:
            return True
    return False


def _within(dq: list[float], limit: float) -> bool:
    """True if every |dq_i| <= limit (False for a NaN too: one pass finds divergence and NaN speeds)."""
    for v in dq:  # noqa: SIM110 (module note)
        if not abs(v) <= limit:
            return False
    return True


def _plus_scaled(x: list[float], scale: float, y: list[float]) -> list[float]:
    """x + scale y, element by element."""
    return [a + scale * b for a, b in zip(x, y)]  # noqa: B905 (module note)


def _rk4_sum(
    x: list[float], sixth: float, k1: list[float], k2: list[float], k3: list[float], k4: list[float]
) -> list[float]:
    """x + dt/6 (k1 + 2 k2 + 2 k3 + k4), element by element, with ``sixth`` = dt/6."""
    slopes = zip(x, k1, k2, k3, k4)  # noqa: B905 (module note)
    return [a + sixth * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in slopes]

"""The proposed controller: prescribed performance + adaptive super-twisting (paper eqs. 11-28).

Per joint (one loop of float arithmetic over the joints), with t counted from the first sample:

    e = q - q_ref, de = dq - dq_ref                                     (eq. 11, rad, rad/s)
    psi = (psi0 - psi_inf) exp(-mu t) + psi_inf                         (eq. 12, rad)
    eps = e / psi,  s1 = 0.5 ln((eps + dl) / (du - eps))                (eq. 17, 1)
    xi = (1 / (2 psi)) (1/(eps + dl) - 1/(eps - du))                    (under eq. 19, 1/rad)
    theta1 = de - e dpsi/psi,  theta2 = -de dpsi/psi - e ddpsi/psi + e dpsi^2/psi^2
    s2 = ds1/dt = xi theta1                                             (eq. 18, 1/s)
    S = s2 - s2(0) + int sig(rho1 (sig(s2)^(3/2) + rho0 s1))^(1/3) dt   (eq. 22, 1/s)
    u = -M^ xi^-1 (u_eq + u_r)                                          (eq. 26, N m)
    u_eq = dxi theta1 + sig(rho1 (sig(s2)^(3/2) + rho0 s1))^(1/3) + xi (A - ddq_ref + theta2)
    u_r = a1 sig(S)^(1/2) + a2 S + int (a3 sgn(S) + a4 S) dt
    a1 = a10 sqrt(phi), a2 = a20 phi, a3 = a30 phi, a4 = a40 phi^2      (eq. 7)
    dphi/dt = eps_phi if |S| >= delta_w else 0                          (eq. 6, one phi per joint)
    phi <= phi_max (not in the paper: a projection, default 20; phi_max = 1e6 is the paper's law)

with A = -M^^-1 (C^ dq + G^). The torque is evaluated as the nominal inverse
dynamics of the commanded acceleration
a = ddq_ref - theta2 - (dxi theta1 + sig(...)^(1/3) + u_r) / xi, which is
eq. 26 term by term.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import NonFiniteError, ParameterError, PpcCosimError, PrescribedPerformanceError
from ..params import finite, positive
from ..robot import RobotModel
from .common import (
    Computed,
    ControlLaw,
    ControlOutput,
    GainConditionWarning,
    OutputSpec,
    check_elements,
    parameter,
)

__all__ = ["PpcStsmcParameters", "PpcStsmc", "PerformanceSample", "lemma2_sides"]


def lemma2_sides(a10: float, a20: float, a30: float, a40: float) -> tuple[float, float]:
    """Both sides of Lemma 2's gain condition, eq. 8: 4 a30 a40 >= (8 a30 + 9 a10^2) a20^2."""
    return 4.0 * a30 * a40, (8.0 * a30 + 9.0 * a10**2) * a20**2


_THIRD = 1.0 / 3.0


def _surface_term(s1: float, s2: float, rho0: float, rho1: float) -> float:
    """One joint's integrand of eq. 22, sig(rho1 (sig(s2)^(3/2) + rho0 s1))^(1/3), 1/s^2, with
    sig(x)^a = |x|^a sgn(x) of eq. 2 as copysign(|x|^a, x) (sig(0) = 0; NaN stays NaN)."""
    x = rho1 * (math.copysign(abs(s2) ** 1.5, s2) + rho0 * s1)
    return math.copysign(abs(x) ** _THIRD, x)


def _joint_terms(
    e: float, de: float, psi: float, dpsi: float, ddpsi: float, eps: float, dl: float, du: float
) -> tuple[float, float, float, float, float, float]:
    """One joint's s1, xi, dxi/dt, theta1, theta2 and s2 = xi theta1 (eqs. 17-19) from e, de, psi and
    its derivatives (eq. 12) and eps = e / psi inside the envelope (-dl, du)."""
    lower = eps + dl  # > 0 inside the envelope
    upper = du - eps  # > 0 inside the envelope
    s1 = 0.5 * math.log(lower / upper)
    g = 1.0 / lower + 1.0 / upper  # = 1/(eps + dl) - 1/(eps - du)
    two_psi = 2.0 * psi
    psi_sq = psi * psi
    xi = g / two_psi
    theta1 = de - e * dpsi / psi
    theta2 = -de * dpsi / psi - e * ddpsi / psi + e * (dpsi * dpsi) / psi_sq
    deps = theta1 / psi  # (de psi - e dpsi) / psi^2
    curvature = 1.0 / (lower * lower) - 1.0 / (upper * upper)
    dxi = -dpsi / (2.0 * psi_sq) * g - deps / two_psi * curvature
    return s1, xi, dxi, theta1, theta2, xi * theta1


def _pairs(a: np.ndarray, b: np.ndarray) -> Iterator[tuple[float, float]]:
    """The elements of two per-joint vectors as pairs of floats."""
    return zip(np.asarray(a, dtype=float).tolist(), np.asarray(b, dtype=float).tolist(), strict=True)


class _JointFloats:
    """A per-joint state of the law read and written as an array, kept as floats (``_name``):
    each step reads and updates it element by element, cheaper in floats than numpy for a few joints."""

    def __init__(self, doc: str) -> None:
        self.__doc__ = doc

    def __set_name__(self, owner: type, name: str) -> None:
        self.key = f"_{name}"

    def __get__(self, law: Any, owner: type | None = None) -> np.ndarray:
        return np.array(getattr(law, self.key))

    def __set__(self, law: Any, value: Any) -> None:
        setattr(law, self.key, np.asarray(value, dtype=float).tolist())


@dataclass(frozen=True)
class PpcStsmcParameters:
    """Gains of the proposed controller (paper Table 3; docs/paper-model.md section 4 for the illegible ones).

    Per-joint fields take one value per joint or a scalar for every joint.
    """

    psi0: float | tuple[float, ...] = parameter(
        (0.34, 0.15, 0.30), "rad", "Performance bound psi(0) (eq. 12), > psi_inf", per_joint=True
    )
    psi_inf: float | tuple[float, ...] = parameter(
        0.001, "rad", "Performance bound psi(infinity) (eq. 12), > 0", per_joint=True
    )
    mu: float = parameter(1.5, "1/s", "Decay rate of the performance bound (eq. 12), > 0")
    dl: float = parameter(1.0, "1", "Lower envelope factor: e > -dl psi (eq. 13), > 0")
    du: float = parameter(1.0, "1", "Upper envelope factor: e < du psi (eq. 13), > 0")
    rho1: float = parameter(50.0, "1/s4.5", "Sliding surface outer gain rho1 (eq. 22), > 0")
    rho0: float = parameter(10.0, "1/s1.5", "Sliding surface inner gain rho0 (eq. 22), > 0")
    eps_phi: float = parameter(3.0, "1/s", "Adaptation rate of phi (eq. 6), >= 0")
    a10: float = parameter(2.0, "1/s1.5", "Super-twisting gain alpha10: a1 = a10 sqrt(phi) (eq. 7), > 0")
    a20: float = parameter(6.0, "1/s", "Super-twisting gain alpha20: a2 = a20 phi (eq. 7), > 0")
    a30: float = parameter(10.0, "1/s3", "Super-twisting gain alpha30: a3 = a30 phi (eq. 7), > 0")
    a40: float = parameter(100.0, "1/s2", "Super-twisting gain alpha40: a4 = a40 phi^2 (eq. 7), > 0")
    phi0: float = parameter(1.0, "1", "Initial adaptive gain phi(0) (eq. 6), > 0")
    delta_w: float = parameter(0.001, "1/s", "Adaptation dead zone: phi grows while |S| >= delta_w, > 0")
    phi_max: float = parameter(
        20.0,
        "1",
        "Upper bound of phi, >= phi0 (not in the paper: without it phi grows for ever at 1 ms"
        " sampling and the loop loses the envelope; 1e6 never binds and is the paper's law;"
        " docs/controllers.md)",
    )

    def __post_init__(self) -> None:
        psi0 = check_elements("psi0", self.psi0)
        psi_inf = check_elements("psi_inf", self.psi_inf)
        if psi0.size != psi_inf.size and 1 not in (psi0.size, psi_inf.size):
            raise ParameterError("psi_inf", self.psi_inf, f"one value or {psi0.size} (as many as psi0)")
        if np.any(psi0 <= psi_inf):
            raise ParameterError("psi0", self.psi0, f"every element > psi_inf = {self.psi_inf!r}")
        for name in ("mu", "dl", "du", "rho1", "rho0", "a10", "a20", "a30", "a40", "phi0", "delta_w"):
            positive(name, getattr(self, name))
        if finite("eps_phi", self.eps_phi) < 0.0:
            raise ParameterError("eps_phi", self.eps_phi, "a number >= 0")
        if positive("phi_max", self.phi_max) < self.phi0:
            raise ParameterError("phi_max", self.phi_max, f"a number >= phi0 = {self.phi0:g}")

    def lemma2(self) -> tuple[float, float]:
        """(4 a30 a40, (8 a30 + 9 a10^2) a20^2): eq. 8 holds when the first is >= the second."""
        return lemma2_sides(self.a10, self.a20, self.a30, self.a40)

    def lemma2_message(self) -> str | None:
        """The warning text if eq. 8 is violated, else None (the paper's gains: 4000 < 4176)."""
        lhs, rhs = self.lemma2()
        if lhs >= rhs:
            return None
        return (
            f"Lemma 2 gain condition (paper eq. 8) violated: 4 a30 a40 = {lhs:g} < "
            f"(8 a30 + 9 a10^2) a20^2 = {rhs:g} (a10 = {self.a10:g}, a20 = {self.a20:g}, "
            f"a30 = {self.a30:g}, a40 = {self.a40:g}); finite-time convergence of the "
            "super-twisting reaching law is not guaranteed by Lemma 2"
        )


@dataclass(frozen=True)
class PerformanceSample:
    """The prescribed-performance quantities at one instant (per joint; eqs. 12-19)."""

    psi: np.ndarray
    dpsi: np.ndarray
    ddpsi: np.ndarray
    eps: np.ndarray
    s1: np.ndarray
    xi: np.ndarray
    dxi: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    s2: np.ndarray


class PpcStsmc(ControlLaw):
    """The proposed prescribed-performance adaptive super-twisting controller (eq. 26).

    State: ``started``, ``t0`` (time of the first sample, where psi(t) starts),
    ``s2_0`` (s2 at the first sample), the integral of the surface term of
    eq. 22, the integral term of u_r and phi (per joint).

    The first :meth:`compute` checks that the initial normalised error lies in
    (-dl, du) (a ParameterError naming psi0[j] otherwise); later ones raise
    :class:`PrescribedPerformanceError` once |eps| reaches the bound.
    Constructing the law with gains that violate eq. 8 warns with
    :class:`GainConditionWarning`.
    """

    parameters_class = PpcStsmcParameters
    sliding_unit = "1/s"
    sliding_description = "Sliding variable S of eq. 22"
    extra_outputs = (
        OutputSpec("psi", "rad", "Performance bound psi(t) (eq. 12) at the sample instant"),
        OutputSpec("phi", "1", "Adaptive super-twisting gain phi (eq. 6) at the sample instant"),
    )
    # the state (set by reset, advanced by _integrate)
    started: bool
    t0: float
    s2_0 = _JointFloats("s2 at the first sample (zero before it), 1/s")
    surface_integral = _JointFloats("the integral of the surface term of eq. 22, 1/s")
    reaching_integral = _JointFloats("the integral term of u_r, int (a3 sgn(S) + a4 S) dt, 1/s^2")
    phi = _JointFloats("the adaptive gain phi of eq. 6")
    _s2_0: list[float]
    _surface_integral: list[float]
    _reaching_integral: list[float]
    _phi: list[float]

    def __init__(self, robot: RobotModel, params: PpcStsmcParameters | None = None) -> None:
        super().__init__(robot, params)
        self.psi0 = self.joint_vector("psi0")
        self.psi_inf = self.joint_vector("psi_inf")
        if np.any(self.psi0 <= self.psi_inf):
            raise ParameterError("psi0", self.params.psi0, "every element > psi_inf")
        # the time-independent factors of psi, dpsi/dt and d2psi/dt2 (eq. 12)
        mu = self.params.mu
        gap = self.psi0 - self.psi_inf
        self._bound_factors = tuple(
            zip(
                gap.tolist(), self.psi_inf.tolist(), (-mu * gap).tolist(), (mu**2 * gap).tolist(), strict=True
            )
        )
        """Per joint (psi0 - psi_inf, psi_inf, -mu (psi0 - psi_inf), mu^2 (psi0 - psi_inf))."""
        p = self.params
        self._gains = (p.a10, p.a20, p.a30, p.a40, p.eps_phi, p.delta_w, p.rho0, p.rho1)
        message = self.params.lemma2_message()
        if message is not None:
            warnings.warn(message, GainConditionWarning, stacklevel=2)

    # --- eqs. 12-19
    def performance(self, elapsed: float, e: np.ndarray, de: np.ndarray) -> PerformanceSample:
        """psi and its derivatives, eps, s1, xi, dxi/dt, theta1, theta2 and s2 at ``elapsed`` s.

        ``e`` must lie strictly inside the envelope (-dl psi, du psi) (else ParameterError).
        """
        decay = math.exp(-self.params.mu * elapsed)
        dl, du = self.params.dl, self.params.du
        joints = []
        errors = zip(
            np.asarray(e, float).tolist(), np.asarray(de, float).tolist(), self._bound_factors, strict=True
        )
        for ej, dej, (gap, psi_inf, dpsi_gap, ddpsi_gap) in errors:
            psi, dpsi, ddpsi = gap * decay + psi_inf, dpsi_gap * decay, ddpsi_gap * decay  # eq. 12
            eps = ej / psi
            if not -dl < eps < du:
                raise ParameterError(
                    "e", np.asarray(e).tolist(), "errors strictly inside -dl psi < e < du psi"
                )
            joints.append((psi, dpsi, ddpsi, eps, *_joint_terms(ej, dej, psi, dpsi, ddpsi, eps, dl, du)))
        return PerformanceSample(*(np.array(column) for column in zip(*joints, strict=True)))

    def surface_rate(self, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
        """The integrand of eq. 22, sig(rho1 (sig(s2)^(3/2) + rho0 s1))^(1/3), 1/s^2."""
        rho0, rho1 = self.params.rho0, self.params.rho1
        return np.array([_surface_term(a, b, rho0, rho1) for a, b in _pairs(s1, s2)])

    def _outside_envelope(self, t: float, j: int, e: float, eps: float) -> PpcCosimError:
        """The error for joint j (from 0) whose normalised error eps = e / psi is not inside (-dl, du)."""
        p = self.params
        if not self.started:
            return ParameterError(
                f"psi0[{j + 1}]",
                float(self.psi0[j]),
                f"a bound with the initial error inside the envelope, -dl psi0 < e(0) < du psi0: "
                f"e(0) = {e:.6g} rad gives e/psi0 = {eps:.6g}, outside (-{p.dl:g}, {p.du:g}); "
                "the prescribed performance cannot hold from the start",
            )
        return PrescribedPerformanceError(j + 1, t, float(eps), p.dl, p.du)

    def _compute(self, t: float, inputs: np.ndarray) -> Computed:
        """The step from the (5, n) inputs, joint by joint in floats (eqs. 11-28; the torque from q, dq).

        Per joint: the commanded acceleration (eq. 26), S (eq. 22) and the pending rates
        (s2, the eq. 22 integrand, the rate of the u_r integral, dphi/dt of eq. 6).
        """
        q, dq, q_ref, dq_ref, ddq_ref = inputs.tolist()
        started = self.started
        t0 = self.t0 if started else t
        decay = math.exp(-self.params.mu * (t - t0))
        a10, a20, a30, a40, eps_phi, delta_w, rho0, rho1 = self._gains
        dl, du = self.params.dl, self.params.du
        columns: tuple[list[float], ...] = ([], [], [], [])
        errors, bounds, sliding, acceleration = columns
        pending: list[tuple[float, float, float, float]] = []
        overflow = False
        states = zip(self._s2_0, self._surface_integral, self._reaching_integral, self._phi, strict=True)
        joints = zip(q, dq, q_ref, dq_ref, ddq_ref, self._bound_factors, states, strict=True)
        for j, (qj, dqj, q_refj, dq_refj, ddq, (gap, psi_inf, dpsi_gap, ddpsi_gap), state) in enumerate(
            joints
        ):
            e, de = qj - q_refj, dqj - dq_refj  # eq. 11
            psi, dpsi, ddpsi = gap * decay + psi_inf, dpsi_gap * decay, ddpsi_gap * decay  # eq. 12
            eps = e / psi
            if not -dl < eps < du:  # a NaN too
                raise self._outside_envelope(t, j, e, eps)
            s1, xi, dxi, theta1, theta2, s2 = _joint_terms(e, de, psi, dpsi, ddpsi, eps, dl, du)
            s2_0, surface, reaching, phi = state
            try:
                rate = _surface_term(s1, s2, rho0, rho1)  # the eq. 22 integrand
            except OverflowError:  # |s2|^(3/2) beyond the floats: a non-finite torque, raised after the
                overflow = True  # loop so that a later joint's envelope violation is raised first
                continue
            S = s2 - (s2_0 if started else s2) + surface  # eq. 22
            # u_r with a1 = a10 sqrt(phi), a2 = a20 phi (eq. 7)
            u_r = a10 * math.sqrt(phi) * math.copysign(math.sqrt(abs(S)), S) + a20 * phi * S + reaching
            sgn = 1.0 if S > 0.0 else -1.0 if S < 0.0 else S  # sgn(S) of eq. 1 (0 and NaN stay)
            errors.append(e)
            bounds.append(psi)
            sliding.append(S)
            acceleration.append(ddq - theta2 - (dxi * theta1 + rate + u_r) / xi)  # eq. 26
            phi_rate = eps_phi if abs(S) >= delta_w else 0.0  # eps_phi while |S| >= delta_w
            pending.append((s2, rate, a30 * phi * sgn + a40 * (phi * phi) * S, phi_rate))  # u_r's integrand
        if overflow:
            raise NonFiniteError("output tau", t, [math.inf] * self.n)
        tau = self.computed_torque(inputs[0], inputs[1], np.array(acceleration))
        extras = {"psi": np.array(bounds), "phi": np.array(self._phi)}
        return ControlOutput(tau, np.array(errors), np.array(sliding), extras), (t0, pending)

    def _integrate(self, h: float, pending: tuple[float, list[tuple[float, float, float, float]]]) -> None:
        """Forward Euler of the eq. 22 integral, the u_r integral and phi (eq. 6, bounded by phi_max)."""
        t0, joints = pending
        if not self.started:  # t0 and s2(0) are those of the first sample
            self.t0 = float(t0)
            self._s2_0 = [s2 for s2, *_ in joints]
            self.started = True
        phi_max = self.params.phi_max
        surfaces, reachings, phis = [], [], []
        states = zip(self._surface_integral, self._reaching_integral, self._phi, joints, strict=True)
        for surface, reaching, phi, (_, rate, reaching_rate, phi_rate) in states:
            surfaces.append(surface + h * rate)
            reachings.append(reaching + h * reaching_rate)
            grown = phi + h * phi_rate
            phis.append(phi_max if grown > phi_max else grown)  # np.minimum's floats
        self._surface_integral, self._reaching_integral, self._phi = surfaces, reachings, phis

    def initial_extras(self) -> dict[str, np.ndarray]:
        """psi = psi0 and phi = phi(0) before the first sample."""
        return {"psi": self.psi0.copy(), "phi": np.full(self.n, float(self.params.phi0))}

    # --- state
    def reset(self) -> None:
        super().reset()
        n = self.n
        self.started = False
        self.t0 = 0.0
        self.s2_0 = np.zeros(n)
        self.surface_integral = np.zeros(n)
        self.reaching_integral = np.zeros(n)
        self.phi = np.full(n, float(self.params.phi0))

    def get_state(self) -> dict:
        return {
            "started": self.started,
            "t0": self.t0,
            "s2_0": list(self._s2_0),
            "surface_integral": list(self._surface_integral),
            "reaching_integral": list(self._reaching_integral),
            "phi": list(self._phi),
        }

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.started = bool(state["started"])
        self.t0 = float(state["t0"])
        for name in ("s2_0", "surface_integral", "reaching_integral", "phi"):
            value = np.array(state[name], dtype=float)
            if value.shape != (self.n,):
                raise ParameterError(f"state {name}", state[name], f"{self.n} values")
            setattr(self, name, value)

"""The proposed controller: prescribed performance + adaptive super-twisting (paper eqs. 11-28).

Per joint (vectorised), with t counted from the first sample:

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

from ...errors import NonFiniteError, ParameterError, PrescribedPerformanceError
from ..params import finite, positive
from ..robot import RobotModel
from .common import (
    Computed,
    ControlLaw,
    ControlOutput,
    GainConditionWarning,
    OutputSpec,
    Vec,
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


def _euler(state: list[float], h: float, rates: list[float]) -> list[float]:
    """state + h rates, element by element (the floats of numpy's ``state + h * rates``)."""
    return [x + h * rate for x, rate in zip(state, rates, strict=True)]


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
        self._gap = gap.tolist()
        self._psi_inf = self.psi_inf.tolist()
        self._dpsi_gap = (-mu * gap).tolist()
        self._ddpsi_gap = (mu**2 * gap).tolist()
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
        joints = self._joint_samples(elapsed, np.asarray(e, float).tolist(), np.asarray(de, float).tolist())
        p = self.params
        if not all(-p.dl < sample[3] < p.du for sample in joints):
            raise ParameterError("e", np.asarray(e).tolist(), "errors strictly inside -dl psi < e < du psi")
        return PerformanceSample(*(np.array(column) for column in zip(*joints, strict=True)))

    def _joint_samples(self, elapsed: float, e: list[float], de: list[float]) -> list[tuple[float, ...]]:
        """Every joint's fields of :class:`PerformanceSample` (eqs. 12-19) at ``elapsed`` s, as floats
        (e, de as floats).

        Outside the envelope only psi, its derivatives and eps are numbers, the rest NaN.
        Plain floats: for a few joints this is several times cheaper than numpy on 3-vectors.
        """
        decay = math.exp(-self.params.mu * elapsed)
        dl, du = self.params.dl, self.params.du
        samples: list[tuple[float, ...]] = []
        factors = zip(self._gap, self._psi_inf, self._dpsi_gap, self._ddpsi_gap, e, de, strict=True)
        for gap, psi_inf, dpsi_gap, ddpsi_gap, ej, dej in factors:
            psi = gap * decay + psi_inf
            dpsi = dpsi_gap * decay
            ddpsi = ddpsi_gap * decay
            eps = ej / psi
            lower = eps + dl  # > 0 inside the envelope
            upper = du - eps  # > 0 inside the envelope
            if not (lower > 0.0 and upper > 0.0):  # False for a NaN too
                samples.append((psi, dpsi, ddpsi, eps) + (math.nan,) * 6)
                continue
            s1 = 0.5 * math.log(lower / upper)
            g = 1.0 / lower + 1.0 / upper  # = 1/(eps + dl) - 1/(eps - du)
            two_psi = 2.0 * psi
            psi_sq = psi * psi
            xi = g / two_psi
            theta1 = dej - ej * dpsi / psi
            theta2 = -dej * dpsi / psi - ej * ddpsi / psi + ej * (dpsi * dpsi) / psi_sq
            deps = theta1 / psi  # (de psi - e dpsi) / psi^2
            curvature = 1.0 / (lower * lower) - 1.0 / (upper * upper)
            dxi = -dpsi / (2.0 * psi_sq) * g - deps / two_psi * curvature
            samples.append((psi, dpsi, ddpsi, eps, s1, xi, dxi, theta1, theta2, xi * theta1))
        return samples

    def surface_rate(self, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
        """The integrand of eq. 22, sig(rho1 (sig(s2)^(3/2) + rho0 s1))^(1/3), 1/s^2."""
        rho0, rho1 = self.params.rho0, self.params.rho1
        return np.array([_surface_term(a, b, rho0, rho1) for a, b in _pairs(s1, s2)])

    def _check_envelope(self, t: float, e: list[float], eps: list[float]) -> None:
        """Raise if a joint's normalised error eps = e / psi is not inside (-dl, du)."""
        p = self.params
        lower, upper = -p.dl, p.du
        for value in eps:
            if not lower < value < upper:  # a NaN too
                break
        else:
            return
        j = next(j for j, value in enumerate(eps) if not lower < value < upper)
        if not self.started:
            raise ParameterError(
                f"psi0[{j + 1}]",
                float(self.psi0[j]),
                f"a bound with the initial error inside the envelope, -dl psi0 < e(0) < du psi0: "
                f"e(0) = {e[j]:.6g} rad gives e/psi0 = {eps[j]:.6g}, outside (-{p.dl:g}, {p.du:g}); "
                "the prescribed performance cannot hold from the start",
            )
        raise PrescribedPerformanceError(j + 1, t, float(eps[j]), p.dl, p.du)

    def _compute(self, t: float, q: Vec, dq: Vec, q_ref: Vec, dq_ref: Vec, ddq_ref: Vec) -> Computed:
        return self._compute_stacked(t, np.array([q, dq, q_ref, dq_ref, ddq_ref], dtype=float))

    def _compute_stacked(self, t: float, inputs: np.ndarray) -> Computed:
        """The step from the (5, n) inputs: one tolist() for the float arithmetic, q and dq as arrays."""
        q, dq = inputs[0], inputs[1]
        q_list, dq_list, q_ref, dq_ref, ddq_ref = inputs.tolist()
        t0 = self.t0 if self.started else t
        e = [a - b for a, b in zip(q_list, q_ref, strict=True)]
        de = [a - b for a, b in zip(dq_list, dq_ref, strict=True)]
        joints = self._joint_samples(t - t0, e, de)
        self._check_envelope(t, e, [sample[3] for sample in joints])
        s2_0 = self._s2_0 if self.started else [sample[9] for sample in joints]
        try:
            acceleration, S, rate, reaching_rate, phi_rate = self._reaching_law(joints, s2_0, ddq_ref)
        except OverflowError:
            raise NonFiniteError("output tau", t, [math.inf] * self.n) from None
        tau = self.computed_torque(q, dq, np.array(acceleration))
        pending = {
            "t0": t0,
            "s2_0": s2_0,
            "surface_rate": rate,
            "reaching_rate": reaching_rate,
            "phi_rate": phi_rate,
        }
        extras = {"psi": np.array([sample[0] for sample in joints]), "phi": np.array(self._phi)}
        return ControlOutput(tau=tau, e=np.array(e), S=np.array(S), extras=extras), pending

    def _reaching_law(
        self, joints: list[tuple[float, ...]], s2_start: list[float], ddq_ref: list[float]
    ) -> tuple[list[float], ...]:
        """Per joint: the commanded acceleration (eq. 26), S (eq. 22) and the rates of the law's states.

        ``joints`` are the joints' :meth:`_joint_samples`; returns the lists (acceleration, S,
        the eq. 22 integrand, the rate of the u_r integral, dphi/dt of eq. 6).
        """
        a10, a20, a30, a40, eps_phi, delta_w, rho0, rho1 = self._gains
        columns: tuple[list[float], ...] = ([], [], [], [], [])
        acceleration, sliding, rates, reaching_rates, phi_rates = columns
        states = zip(self._surface_integral, self._reaching_integral, self._phi, strict=True)
        for sample, start, (surface, reaching, phi), ddq in zip(
            joints, s2_start, states, ddq_ref, strict=True
        ):
            _, _, _, _, s1, xi, dxi, theta1, theta2, s2 = sample
            rate = _surface_term(s1, s2, rho0, rho1)
            S = s2 - start + surface
            u_r = a10 * math.sqrt(phi) * math.copysign(math.sqrt(abs(S)), S) + a20 * phi * S + reaching
            acceleration.append(ddq - theta2 - (dxi * theta1 + rate + u_r) / xi)
            sliding.append(S)
            rates.append(rate)
            sgn = 1.0 if S > 0.0 else -1.0 if S < 0.0 else S  # sgn(S) of eq. 1 (0 and NaN stay)
            reaching_rates.append(a30 * phi * sgn + a40 * (phi * phi) * S)
            phi_rates.append(eps_phi if abs(S) >= delta_w else 0.0)  # eps_phi while |S| >= delta_w
        return columns

    def _integrate(self, h: float, pending: dict[str, Any]) -> None:
        if not self.started:  # t0 and s2(0) are those of the first sample
            self.t0 = float(pending["t0"])
            self.s2_0 = np.array(pending["s2_0"])
            self.started = True
        self._surface_integral = _euler(self._surface_integral, h, pending["surface_rate"])
        self._reaching_integral = _euler(self._reaching_integral, h, pending["reaching_rate"])
        phi_max = self.params.phi_max
        grown = _euler(self._phi, h, pending["phi_rate"])
        self._phi = [phi_max if value > phi_max else value for value in grown]  # np.minimum's floats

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

"""Shared pieces of the four control laws (plain numpy, no FMI).

Every law is a sampled-data controller over the n joints of a robot model:

* :meth:`ControlLaw.compute` reads the measured and desired joint states at
  the sample instant t and returns the torque for the hold interval
  [t, t + h] with its diagnostics, without changing the law's state;
* :meth:`ControlLaw.advance` then integrates the law's internal states
  (integrals, adaptive gains) over h by forward Euler, with the rates of the
  last :meth:`~ControlLaw.compute`.

The torque always comes from the controllers' nominal model (paper Table 1,
M^, C^, G^ of eq. 10) through one computed-torque call,

    tau = M^(q) a + C^(q, dq) dq + G^(q)                     (N m)

where ``a`` (rad/s^2) is the law's commanded joint acceleration. For the
proposed controller this is exactly eq. 26, u = -M^ xi^-1 (u_eq + u_r),
with A(x) = -M^^-1 (C^ dq + G^); for the baselines it is the nominal-model
equivalent control (dS/dt = 0 on the nominal model) plus the reaching law.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar, NamedTuple

import numpy as np

from ...errors import NonFiniteError, ParameterError
from ..params import all_finite, field_default, finite, parameter, vector
from ..robot import RobotModel

__all__ = [
    "GainConditionWarning",
    "sig",
    "parameter",
    "check_elements",
    "OutputSpec",
    "ControlOutput",
    "ControlLaw",
    "FirstOrderSlidingModeLaw",
    "guarded_power",
    "sgn",
    "terminal_powers",
    "terminal_exponents",
    "field_default",
    "INPUT_NAMES",
    "BASELINE_SWITCHING_GAIN",
]

BASELINE_SWITCHING_GAIN = (4.0, 2.5, 8.5)
"""Default K (rad/s^2) of the baselines' -K sgn(S), per joint of the paper's arm (docs/controllers.md):
the proposed controller's initial feedback acceleration |a(0)| = (3.93, 1.72, 3.47), raised where
needed to about 1.5 times the largest lumped uncertainty |delta| = (0.57, 1.68, 5.57) along the task."""

INPUT_NAMES = ("q", "dq", "q_ref", "dq_ref", "ddq_ref")
"""The law's inputs, named as the controller FMUs' input variables."""


class GainConditionWarning(UserWarning):
    """A gain condition of the paper (Lemma 2, eq. 8) does not hold; the law still runs."""


def sig(x: np.ndarray | float, exponent: float) -> np.ndarray:
    """Paper eq. 2: sig(x)^a = |x|^a sgn(x), elementwise (sgn(0) = 0, eq. 1, also for a = 0)."""
    x = np.asarray(x, dtype=float)
    return np.sign(x) * np.abs(x) ** exponent


def guarded_power(error: np.ndarray, exponent: float, guard: float) -> np.ndarray:
    """|e|^(k - 1) with |e| clamped from below at ``guard`` (> 0): bounded by guard^(k - 1).

    The singularity guard of the terminal sliding surfaces (TSMC, FTSMC): the
    derivative of sig(e)^k is k |e|^(k-1) de, unbounded as e -> 0 with de != 0
    (paper Remark 3). Below ``guard`` the factor is frozen at guard^(k-1).
    """
    return np.maximum(np.abs(error), guard) ** (exponent - 1.0)


def sgn(x: float) -> float:
    """Paper eq. 1 for one float, as numpy's sign: 1, -1, 0 for either zero, NaN for NaN."""
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else abs(x)


def terminal_powers(e: list[float], exponents: np.ndarray, guard: float) -> tuple[list[float], list[float]]:
    """|e|^k of sig(e)^k (eq. 2) and |e|^(k - 1) clamped as :func:`guarded_power`, per joint, as floats;
    ``exponents`` from :func:`terminal_exponents`.

    The powers are numpy's float64 power, as in :func:`sig` and :func:`guarded_power` (it may differ
    from Python's ``**`` in the last bit), of one vector: |e| then max(|e|, guard).
    """
    magnitude = [abs(x) for x in e]
    clamped = [guard if value < guard else value for value in magnitude]  # np.maximum(|e|, guard)
    powers = (np.array(magnitude + clamped) ** exponents).tolist()
    n = len(e)
    return powers[:n], powers[n:]


def terminal_exponents(exponent: float, n: int) -> np.ndarray:
    """The exponents of :func:`terminal_powers` for k on n joints: k n times, then k - 1 n times."""
    return np.array([exponent] * n + [exponent - 1.0] * n)


# --- parameter dataclasses (fields: ppc_cosim.models.params.parameter) ---------------------
def check_elements(name: str, value: Any, *, minimum: float = 0.0, strict: bool = True) -> np.ndarray:
    """``value`` (a number or a sequence of numbers) as a finite 1-D array, each > minimum.

    With ``strict=False`` each element must be >= minimum. The joint count is
    checked later, against the robot (:meth:`ControlLaw.joint_vector`).
    """
    array = np.atleast_1d(np.asarray(value, dtype=object))
    if array.ndim != 1 or array.size == 0:
        raise ParameterError(name, value, "a number or a sequence of numbers (one per joint)")
    numbers = np.array([finite(name, item) for item in array])
    bad = numbers <= minimum if strict else numbers < minimum
    if np.any(bad):
        relation = ">" if strict else ">="
        raise ParameterError(name, value, f"every element {relation} {minimum:g}")
    return numbers


# --- outputs ----------------------------------------------------------------------------
@dataclass(frozen=True)
class OutputSpec:
    """A per-joint diagnostic output beyond tau, e and S (FMU variable name, unit, text)."""

    name: str
    unit: str
    description: str


_NO_EXTRAS: Mapping[str, np.ndarray] = MappingProxyType({})


class ControlOutput(NamedTuple):
    """One sample of a law: the torque to hold and the diagnostics at the sample instant.

    tau (N m), e = q - q_ref (rad), S the law's sliding variable (unit per
    law), ``extras`` the law's further per-joint diagnostics (e.g. psi, phi).
    A named tuple: one is made per step, and it is several times cheaper than a dataclass.
    """

    tau: np.ndarray
    e: np.ndarray
    S: np.ndarray
    extras: Mapping[str, np.ndarray] = _NO_EXTRAS


Computed = tuple[ControlOutput, Any]
"""What :meth:`ControlLaw._compute` returns: the output and the rates of the law's states (not None)."""


# --- the laws ---------------------------------------------------------------------------
class ControlLaw(ABC):
    """Base class of the laws: nominal model, input checks, compute/advance, state.

    Subclasses set ``parameters_class`` (a frozen dataclass built from
    :func:`parameter` fields), ``sliding_unit`` (the unit of S) and
    ``extra_outputs``, and implement :meth:`_compute` (returning the output
    and the pending rates) and :meth:`_integrate`.
    """

    parameters_class: ClassVar[type]
    sliding_unit: ClassVar[str] = "rad/s"
    sliding_description: ClassVar[str] = "Sliding variable"
    extra_outputs: ClassVar[tuple[OutputSpec, ...]] = ()

    def __init__(self, robot: RobotModel, params: Any = None) -> None:
        self.robot = robot
        self.params = self.parameters_class() if params is None else params
        if not isinstance(self.params, self.parameters_class):
            raise TypeError(f"{type(self).__name__} needs {self.parameters_class.__name__}")
        self._pending: Any = None
        self._input_shape = (len(INPUT_NAMES), robot.n)
        self.reset()

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.robot.n

    def joint_vector(self, name: str) -> np.ndarray:
        """The parameter ``name`` as one value per joint (ParameterError on a wrong length)."""
        return vector(name, getattr(self.params, name), self.n)

    # --- the sampled-data step
    def compute(
        self,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        q_ref: np.ndarray,
        dq_ref: np.ndarray,
        ddq_ref: np.ndarray,
    ) -> ControlOutput:
        """The torque held over [t, t + h] from the inputs at t; the law's state is unchanged.

        Raises NonFiniteError naming the input (``input q[2]``) if an input is
        NaN or infinite, or ``output tau`` if the torque would be.
        """
        values = (q, dq, q_ref, dq_ref, ddq_ref)
        try:  # one (5, n) copy of the inputs: the law never aliases them
            inputs = np.array(values, dtype=float)
        except (TypeError, ValueError):  # ragged or not numbers: the per-input check names the culprit
            inputs = None
        if inputs is None or inputs.shape != self._input_shape:
            inputs = self._checked_inputs(t, values)
        output, pending = self._sample(t, inputs)
        self._pending = pending
        return output

    def step(self, t: float, h: float, inputs: np.ndarray) -> ControlOutput:
        """:meth:`compute` at t then :meth:`advance` over h, the inputs given as the rows of one (5, n)
        float array in the order of INPUT_NAMES (the controller FMUs' input buffer); the same floats
        and errors, without stacking the inputs again."""
        if inputs.shape != self._input_shape:
            raise ParameterError("inputs", inputs.shape, f"a {self._input_shape} array (one row per input)")
        output, self._pending = self._sample(t, inputs)
        self.advance(h)
        return output

    def _sample(self, t: float, inputs: np.ndarray) -> Computed:
        """(output, pending rates) of the (5, n) float inputs; raises naming a non-finite input or tau."""
        if not all_finite(inputs.ravel().tolist()):
            self._checked_inputs(t, tuple(inputs))  # raises, naming the first non-finite input
        output, pending = self._compute(float(t), inputs)
        tau = output.tau.tolist()
        if not all_finite(tau):
            raise NonFiniteError("output tau", t, tau)
        return output, pending

    def _checked_inputs(self, t: float, values: tuple) -> np.ndarray:
        """The inputs stacked as (5, n); raises naming the first input of a wrong size or not finite."""
        for name, value in zip(INPUT_NAMES, values, strict=True):
            array = np.asarray(value, dtype=float)
            if array.shape != (self.n,):
                raise ParameterError(f"input {name}", array.tolist(), f"{self.n} values (one per joint)")
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise NonFiniteError(f"input {name}[{bad[0] + 1}]", t, array.tolist())
        return np.array(values, dtype=float)

    def advance(self, h: float) -> None:
        """Integrate the internal states over h (s) with the rates of the last compute (forward Euler)."""
        if self._pending is None:
            raise RuntimeError("advance() needs a compute() first")
        h = finite("h", h)
        if h < 0.0:
            raise ParameterError("h", h, "a step size >= 0")
        self._integrate(h, self._pending)
        self._pending = None

    def computed_torque(self, q: np.ndarray, dq: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        """Nominal inverse dynamics M^(q) a + C^(q, dq) dq + G^(q), N m (paper eq. 10, Table 1)."""
        return self.robot.inverse_dynamics(q, dq, acceleration)

    @abstractmethod
    def _compute(self, t: float, inputs: np.ndarray) -> Computed:
        """(output, pending rates) at the sample instant t from the checked, finite (5, n) inputs
        (rows q, dq, q_ref, dq_ref, ddq_ref); :meth:`compute` raises if the torque is not finite."""

    def _integrate(self, h: float, pending: Any) -> None:
        """Commit the pending rates over h (stateless laws: nothing)."""
        return None

    def initial_extras(self) -> dict[str, np.ndarray]:
        """The extra diagnostics' values before the first sample (none for the baselines)."""
        return {}

    # --- state
    def reset(self) -> None:
        """Back to the state before the first sample."""
        self._pending = None

    def get_state(self) -> dict:
        """The internal state, JSON-serialisable (plain floats and lists)."""
        return {}

    def set_state(self, state: dict) -> None:
        """Restore a state returned by :meth:`get_state`."""
        self._pending = None


class FirstOrderSlidingModeLaw(ControlLaw):
    """Baselines (paper eqs. 30-32): nominal-model equivalent control plus a switching reaching law.

    With the sliding variable S = de + sigma(e) (rad/s) and its derivative
    dS/dt = dde + sigma'(e) de, the commanded acceleration is

        a = ddq_ref - sigma'(e) de - K sgn(S) - K2 S      (rad/s^2)

    so that on the nominal model dS/dt = -K sgn(S) - K2 S; tau = M^ a + C^ dq + G^.
    Subclasses give S and sigma'(e) de per joint in floats in :meth:`_surface`; their
    parameters have the fields ``switching_gain`` (K) and ``linear_gain`` (K2). The step is
    Python float arithmetic (numpy only for the baselines' powers), so no numpy warning arises.
    """

    def __init__(self, robot: RobotModel, params: Any = None) -> None:
        super().__init__(robot, params)
        self.switching_gain = self.joint_vector("switching_gain")
        self.linear_gain = self.joint_vector("linear_gain")
        self._gains = tuple(zip(self.switching_gain.tolist(), self.linear_gain.tolist(), strict=True))

    def surface(self, e: np.ndarray, de: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(S, dS/dt - dde) of the errors e (rad) and de (rad/s): the sliding variable and the part of
        its derivative without dde (the floats of :meth:`_surface`)."""
        S, rate = self._surface(np.asarray(e, dtype=float).tolist(), np.asarray(de, dtype=float).tolist())
        return np.array(S), np.array(rate)

    @abstractmethod
    def _surface(self, e: list[float], de: list[float]) -> tuple[list[float], list[float]]:
        """:meth:`surface` of one float per joint."""

    def _compute(self, t: float, inputs: np.ndarray) -> Computed:
        """a = ddq_ref - sigma'(e) de - K sgn(S) - K2 S per joint, in floats (no numpy warnings)."""
        q, dq, q_ref, dq_ref, ddq_ref = inputs.tolist()
        e = [a - b for a, b in zip(q, q_ref, strict=True)]
        de = [a - b for a, b in zip(dq, dq_ref, strict=True)]
        S, surface_rate = self._surface(e, de)
        acceleration = [
            ddq - rate - K * sgn(s) - K2 * s
            for ddq, rate, s, (K, K2) in zip(ddq_ref, surface_rate, S, self._gains, strict=True)
        ]
        tau = self.computed_torque(inputs[0], inputs[1], np.array(acceleration))
        return ControlOutput(tau=tau, e=np.array(e), S=np.array(S)), ()

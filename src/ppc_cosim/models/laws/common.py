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


Vec = np.ndarray
"""One value per joint (a law's inputs: q, dq, q_ref, dq_ref, ddq_ref)."""

Computed = tuple[ControlOutput, dict[str, Any]]
"""What :meth:`ControlLaw._compute` returns: the output and the rates of the law's states."""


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
        self._pending: dict[str, Any] | None = None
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
        try:  # one (5, n) copy and one finiteness test for all inputs; the law never aliases them
            inputs = np.array(values, dtype=float)
        except (TypeError, ValueError):  # ragged or not numbers: the per-input check names the culprit
            inputs = None
        if inputs is None or inputs.shape != self._input_shape or not all_finite(inputs):
            inputs = self._checked_inputs(t, values)
        output, pending = self._compute_stacked(float(t), inputs)
        if not all_finite(output.tau):
            raise NonFiniteError("output tau", t, output.tau.tolist())
        self._pending = pending
        return output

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

    def _compute_stacked(self, t: float, inputs: np.ndarray) -> Computed:
        """:meth:`_compute` of the checked inputs stacked as (5, n) rows in the order of INPUT_NAMES
        (a law that wants them otherwise overrides this)."""
        return self._compute(t, *inputs)

    @abstractmethod
    def _compute(self, t: float, q: Vec, dq: Vec, q_ref: Vec, dq_ref: Vec, ddq_ref: Vec) -> Computed:
        """(output, pending rates) at the sample instant t (inputs already checked).

        A non-finite torque is raised by :meth:`compute`: a law doing numpy arithmetic silences
        numpy's overflow and invalid-value warnings meanwhile (``np.errstate``).
        """

    def _integrate(self, h: float, pending: dict[str, Any]) -> None:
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
    Subclasses give sigma(e) and sigma'(e) de in :meth:`surface`; their
    parameters have the fields ``switching_gain`` (K) and ``linear_gain`` (K2).
    """

    def __init__(self, robot: RobotModel, params: Any = None) -> None:
        super().__init__(robot, params)
        self.switching_gain = self.joint_vector("switching_gain")
        self.linear_gain = self.joint_vector("linear_gain")

    @abstractmethod
    def surface(self, e: np.ndarray, de: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(S, dS/dt - dde): the sliding variable and the part of its derivative without dde."""

    def _compute(self, t: float, q: Vec, dq: Vec, q_ref: Vec, dq_ref: Vec, ddq_ref: Vec) -> Computed:
        with np.errstate(all="ignore"):
            e = q - q_ref
            de = dq - dq_ref
            S, surface_rate = self.surface(e, de)
            acceleration = ddq_ref - surface_rate - self.switching_gain * np.sign(S) - self.linear_gain * S
        tau = self.computed_torque(q, dq, acceleration)
        return ControlOutput(tau=tau, e=e, S=S), {}

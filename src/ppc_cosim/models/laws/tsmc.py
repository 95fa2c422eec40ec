"""Baseline TSMC (paper eq. 31): terminal sliding surface, nominal equivalent control, switching.

    S1 = de + c11 sig(e)^k11,  0 < k11 < 1                     (eq. 31, rad/s)
    a = ddq_ref - c11 k11 max(|e|, e_guard)^(k11 - 1) de - K sgn(S1) - K2 S1   (rad/s^2)
    tau = M^ a + C^ dq + G^                                    (N m)

The derivative of sig(e)^k11 is k11 |e|^(k11 - 1) de, unbounded as e -> 0 with
de != 0 (paper Remark 3); ``error_guard`` clamps |e| from below in that
factor only (:func:`~ppc_cosim.models.laws.common.guarded_power`), S1 itself is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..params import in_open_interval, positive
from ..robot import RobotModel
from .common import (
    BASELINE_SWITCHING_GAIN,
    FirstOrderSlidingModeLaw,
    check_elements,
    parameter,
    sgn,
    terminal_exponents,
    terminal_powers,
)

__all__ = ["TsmcParameters", "Tsmc"]


@dataclass(frozen=True)
class TsmcParameters:
    """Gains of the TSMC baseline (not in the paper; chosen in docs/controllers.md)."""

    c11: float = parameter(
        3.0, "rad^(1-kappa11)/s", "Gain of the terminal surface S1 = de + c11 sig(e)^k11 (eq. 31), > 0"
    )
    kappa11: float = parameter(0.7, "1", "Exponent k11 of the terminal surface (eq. 31), in (0, 1)")
    switching_gain: float | tuple[float, ...] = parameter(
        BASELINE_SWITCHING_GAIN, "rad/s2", "Switching gain K of -K sgn(S), > 0", per_joint=True
    )
    linear_gain: float | tuple[float, ...] = parameter(
        0.0, "1/s", "Linear reaching gain K2 of -K2 S, >= 0 (0: pure switching)", per_joint=True
    )
    error_guard: float = parameter(
        1.0e-6, "rad", "Singularity guard: |e|^(k11 - 1) is evaluated at max(|e|, error_guard), > 0"
    )

    def __post_init__(self) -> None:
        positive("c11", self.c11)
        in_open_interval("kappa11", self.kappa11, 0.0, 1.0)
        check_elements("switching_gain", self.switching_gain)
        check_elements("linear_gain", self.linear_gain, strict=False)
        positive("error_guard", self.error_guard)


class Tsmc(FirstOrderSlidingModeLaw):
    """Terminal sliding-mode control on S1 = de + c11 sig(e)^k11 (eq. 31); stateless."""

    parameters_class = TsmcParameters
    sliding_description = "Sliding variable S1 = de + c11 sig(e)^k11 of eq. 31"

    def __init__(self, robot: RobotModel, params: TsmcParameters | None = None) -> None:
        super().__init__(robot, params)
        self._exponents = terminal_exponents(self.params.kappa11, self.n)

    def _surface(self, e: list[float], de: list[float]) -> tuple[list[float], list[float]]:
        """S1 = de + c11 sig(e)^k11 and dS1/dt - dde = c11 k11 |e|^(k11 - 1) de (guarded)."""
        p = self.params
        powers, guarded = terminal_powers(e, self._exponents, p.error_guard)
        c11, gain = p.c11, p.c11 * p.kappa11
        S = [d + c11 * (sgn(x) * power) for x, d, power in zip(e, de, powers, strict=True)]
        return S, [gain * factor * d for factor, d in zip(guarded, de, strict=True)]

"""Baseline SMC (paper eq. 30): linear sliding surface, nominal equivalent control, switching.

    S0 = de + c01 e                                            (eq. 30, rad/s)
    a = ddq_ref - c01 de - K sgn(S0) - K2 S0                   (rad/s^2)
    tau = M^ a + C^ dq + G^                                    (N m)

On the nominal model dS0/dt = -K sgn(S0) - K2 S0. The paper gives no gains:
the defaults are this project's choice (docs/controllers.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..params import positive
from .common import BASELINE_SWITCHING_GAIN, FirstOrderSlidingModeLaw, check_elements, parameter

__all__ = ["SmcParameters", "Smc"]


@dataclass(frozen=True)
class SmcParameters:
    """Gains of the SMC baseline (not in the paper; chosen in docs/controllers.md)."""

    c01: float = parameter(5.0, "1/s", "Slope of the sliding surface S0 = de + c01 e (eq. 30), > 0")
    switching_gain: float | tuple[float, ...] = parameter(
        BASELINE_SWITCHING_GAIN, "rad/s2", "Switching gain K of -K sgn(S), > 0", per_joint=True
    )
    linear_gain: float | tuple[float, ...] = parameter(
        0.0, "1/s", "Linear reaching gain K2 of -K2 S, >= 0 (0: pure switching)", per_joint=True
    )

    def __post_init__(self) -> None:
        positive("c01", self.c01)
        check_elements("switching_gain", self.switching_gain)
        check_elements("linear_gain", self.linear_gain, strict=False)


class Smc(FirstOrderSlidingModeLaw):
    """Conventional sliding-mode control on S0 = de + c01 e (eq. 30); stateless."""

    parameters_class = SmcParameters
    sliding_description = "Sliding variable S0 = de + c01 e of eq. 30"

    def _surface(self, e: list[float], de: list[float]) -> tuple[list[float], list[float]]:
        """S0 = de + c01 e and dS0/dt - dde = c01 de."""
        c01 = self.params.c01
        return [d + c01 * x for x, d in zip(e, de, strict=True)], [c01 * d for d in de]

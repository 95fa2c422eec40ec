"""Baseline FTSMC (paper eq. 32): fast terminal sliding surface, nominal equivalent control, switching.

    S2 = de + c21 e + c22 sig(e)^k22,  0 < k22 < 1             (eq. 32, rad/s)
    a = ddq_ref - (c21 + c22 k22 max(|e|, e_guard)^(k22 - 1)) de - K sgn(S2) - K2 S2   (rad/s^2)
    tau = M^ a + C^ dq + G^                                    (N m)

Same singularity guard as the TSMC (``error_guard``, in the derivative only).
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

__all__ = ["FtsmcParameters", "Ftsmc"]


@dataclass(frozen=True)
class FtsmcParameters:
    """Gains of the FTSMC baseline (not in the paper; chosen in docs/controllers.md)."""

    c21: float = parameter(5.0, "1/s", "Linear gain of S2 = de + c21 e + c22 sig(e)^k22 (eq. 32), > 0")
    c22: float = parameter(3.0, "rad^(1-kappa22)/s", "Terminal gain c22 of S2 (eq. 32), > 0")
    kappa22: float = parameter(0.7, "1", "Exponent k22 of the terminal term (eq. 32), in (0, 1)")
    switching_gain: float | tuple[float, ...] = parameter(
        BASELINE_SWITCHING_GAIN, "rad/s2", "Switching gain K of -K sgn(S), > 0", per_joint=True
    )
    linear_gain: float | tuple[float, ...] = parameter(
        0.0, "1/s", "Linear reaching gain K2 of -K2 S, >= 0 (0: pure switching)", per_joint=True
    )
    error_guard: float = parameter(
        1.0e-6, "rad", "Singularity guard: |e|^(k22 - 1) is evaluated at max(|e|, error_guard), > 0"
    )

    def __post_init__(self) -> None:
        positive("c21", self.c21)
        positive("c22", self.c22)
        in_open_interval("kappa22", self.kappa22, 0.0, 1.0)
        check_elements("switching_gain", self.switching_gain)
        check_elements("linear_gain", self.linear_gain, strict=False)
        positive("error_guard", self.error_guard)


class Ftsmc(FirstOrderSlidingModeLaw):
    """Fast terminal sliding-mode control on S2 = de + c21 e + c22 sig(e)^k22 (eq. 32); stateless."""

    parameters_class = FtsmcParameters
    sliding_description = "Sliding variable S2 = de + c21 e + c22 sig(e)^k22 of eq. 32"

    def __init__(self, robot: RobotModel, params: FtsmcParameters | None = None) -> None:
        super().__init__(robot, params)
        self._exponents = terminal_exponents(self.params.kappa22, self.n)

    def _surface(self, e: list[float], de: list[float]) -> tuple[list[float], list[float]]:
        """S2 = de + c21 e + c22 sig(e)^k22 and dS2/dt - dde = (c21 + c22 k22 |e|^(k22 - 1)) de (guarded)."""
        p = self.params
        powers, guarded = terminal_powers(e, self._exponents, p.error_guard)
        c21, c22, gain = p.c21, p.c22, p.c22 * p.kappa22
        S = [d + c21 * x + c22 * (sgn(x) * power) for x, d, power in zip(e, de, powers, strict=True)]
        return S, [(c21 + gain * factor) * d for factor, d in zip(guarded, de, strict=True)]

"""Baseline FTSMC (paper eq. 32): fast terminal sliding surface, nominal equivalent control, switching.

    S2 = de + c21 e + c22 sig(e)^k22,  0 < k22 < 1             (eq. 32, rad/s)
    a = ddq_ref - (c21 + c22 k22 max(|e|, e_guard)^(k22 - 1)) de - K sgn(S2) - K2 S2   (rad/s^2)
    tau = M^ a + C^ dq + G^                                    (N m)

Same singularity guard as the TSMC (``error_guard``, in the derivative only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import in_open_interval, positive
from .common import (
    BASELINE_SWITCHING_GAIN,
    FirstOrderSlidingModeLaw,
    check_elements,
    guarded_power,
    parameter,
    sig,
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

    def surface(self, e: np.ndarray, de: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """S2 and dS2/dt - dde = (c21 + c22 k22 |e|^(k22 - 1)) de (guarded)."""
        p = self.params
        S = de + p.c21 * e + p.c22 * sig(e, p.kappa22)
        rate = (p.c21 + p.c22 * p.kappa22 * guarded_power(e, p.kappa22, p.error_guard)) * de
        return S, rate

"""Metrics of a run, as pure functions of sampled signals (numpy arrays).

Signals are sampled at the communication points: ``time`` has shape (N,),
vector signals shape (N, k). Units follow the signals (m, rad, N m, s).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..errors import PpcCosimError

if TYPE_CHECKING:
    from .scenario import MetricsSpec

__all__ = [
    "RMS_WINDOW",
    "window_mask",
    "rms_error",
    "performance_bound",
    "prescribed_envelope",
    "envelope_margin",
    "envelope_violations",
    "convergence_time",
    "max_abs_after",
    "control_energy",
    "total_variation_rate",
]

RMS_WINDOW = (6.0, 20.0)
"""The paper's evaluation window for eq. 34, s."""


def window_mask(time: np.ndarray, start: float, stop: float) -> np.ndarray:
    """Boolean mask of the samples with start <= t <= stop (tolerant to t = k h rounding)."""
    time = np.asarray(time, dtype=float)
    eps = 1e-9 * max(1.0, float(np.max(np.abs(time)))) if time.size else 0.0
    mask = (time >= start - eps) & (time <= stop + eps)
    if not np.any(mask):
        raise PpcCosimError(f"no samples in the window [{start:g}, {stop:g}] s")
    return mask


def rms_error(
    time: np.ndarray, actual: np.ndarray, desired: np.ndarray, window: tuple[float, float] = RMS_WINDOW
) -> np.ndarray:
    """Paper eq. 34: sqrt(mean |desired - actual|^2) per column over the window."""
    mask = window_mask(time, *window)
    diff = np.asarray(desired, dtype=float)[mask] - np.asarray(actual, dtype=float)[mask]
    return np.sqrt(np.mean(diff**2, axis=0))


def performance_bound(time: np.ndarray, psi0: npt.ArrayLike, psi_inf: npt.ArrayLike, mu: float) -> np.ndarray:
    """Paper eq. 12: psi(t) = (psi0 - psi_inf) exp(-mu t) + psi_inf, shape (N, n), rad."""
    time = np.asarray(time, dtype=float)[:, None]
    psi0 = np.asarray(psi0, dtype=float)[None, :]
    psi_inf = np.asarray(psi_inf, dtype=float)[None, :]
    return (psi0 - psi_inf) * np.exp(-mu * time) + psi_inf


def prescribed_envelope(time: np.ndarray, spec: MetricsSpec, joints: int) -> np.ndarray | None:
    """Paper eq. 12 with the scenario's psi0, psi_inf (one for every joint, or one each) and mu,
    shape (N, joints), rad; None if the scenario gives no psi0 for ``joints`` joints."""
    if spec.psi0 is None or len(spec.psi0) != joints:
        return None
    psi_inf = np.broadcast_to(np.asarray(spec.psi_inf, dtype=float), (joints,))
    return performance_bound(time, spec.psi0, psi_inf, spec.mu)


def envelope_margin(error: np.ndarray, psi: np.ndarray, dl: float = 1.0, du: float = 1.0) -> np.ndarray:
    """Normalised distance to the envelope of eq. 13, min(du - e/psi, e/psi + dl); < 0 outside."""
    eps = np.asarray(error, dtype=float) / psi
    return np.minimum(du - eps, eps + dl)


def envelope_violations(
    error: np.ndarray, psi: np.ndarray, dl: float = 1.0, du: float = 1.0
) -> tuple[int, float]:
    """(samples with any joint outside -dl psi < e < du psi, worst normalised margin)."""
    margin = envelope_margin(error, psi, dl, du)
    count = int(np.count_nonzero(np.any(margin <= 0.0, axis=1)))
    return count, float(np.min(margin))


def convergence_time(time: np.ndarray, error: np.ndarray, threshold: npt.ArrayLike) -> float:
    """First time after which every |e_j| stays below threshold_j; NaN if never."""
    time = np.asarray(time, dtype=float)
    inside = np.all(np.abs(np.asarray(error, dtype=float)) < np.asarray(threshold, dtype=float), axis=1)
    if not inside[-1]:
        return float("nan")
    outside = np.flatnonzero(~inside)
    return float(time[0] if outside.size == 0 else time[outside[-1] + 1])


def max_abs_after(time: np.ndarray, signal: np.ndarray, t_after: float) -> np.ndarray:
    """max |signal| per column over t >= t_after."""
    mask = np.asarray(time, dtype=float) >= t_after
    if not np.any(mask):
        raise PpcCosimError(f"no samples after t = {t_after:g} s")
    return np.max(np.abs(np.asarray(signal, dtype=float)[mask]), axis=0)


def control_energy(time: np.ndarray, tau: np.ndarray) -> float:
    """Integral of ||tau||^2 dt with tau held over each step (zero-order hold), N^2 m^2 s."""
    time = np.asarray(time, dtype=float)
    tau = np.asarray(tau, dtype=float)
    return float(np.sum(np.sum(tau[:-1] ** 2, axis=1) * np.diff(time)))


def total_variation_rate(
    time: np.ndarray, tau: np.ndarray, window: tuple[float, float] = RMS_WINDOW
) -> float:
    """Chattering metric: sum over joints of the total variation of tau per second, N m/s.

    TV = (1 / T) sum_j sum_k |tau_j[k+1] - tau_j[k]| over the window; a smooth
    torque following the task scores a few N m/s, a switching one thousands.
    """
    mask = window_mask(time, *window)
    t = np.asarray(time, dtype=float)[mask]
    u = np.asarray(tau, dtype=float)[mask]
    duration = float(t[-1] - t[0])
    if duration <= 0.0:
        raise PpcCosimError("the chattering window holds fewer than two samples")
    return float(np.sum(np.abs(np.diff(u, axis=0))) / duration)

"""Rigid-body model of a fixed-base serial arm, from a URDF, on Pinocchio.

One :class:`RobotModel` serves the plant (true dynamics, scaled by the
parameter mismatch), the reference (kinematics) and the controllers'
nominal model (M^, C^, G^ of paper eq. 10). Units: SI (rad, m, kg, N m).

The URDF rules (docs/robots.md): a fixed base, one serial chain of n >= 1
revolute or prismatic joints (joint i's parent is joint i - 1), and the end
effector is the frame named ``ee`` (:data:`EE_FRAME`), else the description's
last frame (:attr:`RobotModel.ee_frame_is_fallback` says which).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError
from .robots import PAPER_URDF

__all__ = ["EE_FRAME", "RobotModel"]

EE_FRAME = "ee"
"""Name of the end-effector frame a URDF should define (else its last frame is used)."""

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel:
    """Dynamics and end-effector kinematics of one serial arm.

    The model's Pinocchio ``Data`` is allocated once and reused by every call:
    a ``RobotModel`` is not thread-safe; make one per thread or process.
    """

    def __init__(
        self, model: pin.Model, ee_frame: str, source: Path | None = None, ee_frame_is_fallback: bool = False
    ) -> None:
        _check_serial_chain(model, source)
        if not model.existFrame(ee_frame):
            raise RobotDescriptionError(
                f"{source or model.name}: no frame named {ee_frame!r} for the end effector"
            )
        self.model = model
        self.data = model.createData()
        self.source = source
        self.ee_frame = ee_frame
        self.ee_frame_id = model.getFrameId(ee_frame)
        self.ee_frame_is_fallback = ee_frame_is_fallback
        """True when the URDF has no frame named ``ee``: the end effector is then its last frame."""
        self._lower = np.tril_indices(model.nv, -1)

    @classmethod
    def from_urdf(cls, path: str | Path = PAPER_URDF, ee_frame: str = EE_FRAME) -> RobotModel:
        """Load a fixed-base arm from a URDF file (gravity 9.81 m/s^2 along -z).

        The end effector is the frame ``ee_frame``, else the URDF's last frame.
        """
        path = Path(path)
        if not path.is_file():
            raise RobotDescriptionError(f"robot description {path} does not exist")
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise RobotDescriptionError(f"cannot load URDF {path}: {exc}") from None
        fallback = not model.existFrame(ee_frame)
        if fallback:
            ee_frame = model.frames[len(model.frames) - 1].name
        return cls(model, ee_frame, source=path, ee_frame_is_fallback=fallback)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.model.nv

    @property
    def joint_names(self) -> list[str]:
        """Joint names in q order."""
        return [str(name) for name in self.model.names[1:]]

    def scaled(self, factor: float) -> RobotModel:
        """A copy whose every mass and rotational inertia is multiplied by ``factor``.

        Centres of mass stay put, so M, C and G all scale by exactly ``factor``.
        """
        if not np.isfinite(factor) or factor <= 0.0:
            raise RobotDescriptionError(f"inertia scale factor {factor!r} must be finite and > 0")
        model = self.model.copy()
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            model.inertias[i] = pin.Inertia(
                inertia.mass * factor, inertia.lever.copy(), inertia.inertia * factor
            )
        return RobotModel(model, self.ee_frame, self.source, self.ee_frame_is_fallback)

    def ee_frame_note(self) -> str | None:
        """One line saying which frame is the end effector when the URDF has no ``ee`` frame, else None."""
        if not self.ee_frame_is_fallback:
            return None
        return (
            f"{self.source or self.model.name}: no frame named {EE_FRAME!r}: the end effector (ee, ee_ref)"
            f" is the last frame, {self.ee_frame!r}"
        )

    # --- dynamics: M(q) ddq + C(q, dq) dq + G(q) = tau (paper eq. 9 without Fr, tau_d)
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q), symmetric, kg m^2."""
        mass = pin.crba(self.model, self.data, q).copy()  # crba fills the upper triangle only
        mass[self._lower] = mass.T[self._lower]
        return mass

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, dq) dq + G(q), N m."""
        return pin.nonLinearEffects(self.model, self.data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q), N m."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, dq) with dM/dt - 2C skew-symmetric, N m s."""
        return pin.computeCoriolisMatrix(self.model, self.data, q, dq).copy()

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ddq = M^-1 (tau - C dq - G), rad/s^2 (articulated-body algorithm)."""
        return pin.aba(self.model, self.data, q, dq, tau).copy()

    def forward_dynamics_of(self, q: list[float], dq: list[float], tau: list[float]) -> list[float]:
        """:meth:`forward_dynamics` of float lists, as a list (the same floats), rad/s^2."""
        return pin.aba(self.model, self.data, np.array(q), np.array(dq), np.array(tau)).tolist()

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """tau = M ddq + C dq + G, N m (recursive Newton-Euler; pinocchio's rnea returns a new array)."""
        return pin.rnea(self.model, self.data, q, dq, ddq)

    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """0.5 dq^T M(q) dq, J."""
        return float(pin.computeKineticEnergy(self.model, self.data, q, dq))

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy, J (zero at base height)."""
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    # --- end-effector kinematics
    def ee_position(self, q: np.ndarray) -> np.ndarray:
        """End-effector position p = FK(q) in the base frame, m."""
        pin.forwardKinematics(self.model, self.data, q)  # the joints, then only the end-effector frame
        return pin.updateFramePlacement(self.model, self.data, self.ee_frame_id).translation.copy()

    def ee_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Translational Jacobian J(q) with dp = J dq, shape (3, n), m/rad."""
        jac = pin.computeFrameJacobian(self.model, self.data, q, self.ee_frame_id, _WORLD_ALIGNED)
        return jac[:3, :].copy()

    def ee_jacobian_dot(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """dJ/dt(q, dq), shape (3, n), so that ddp = J ddq + dJ dq (analytic)."""
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, dq)
        # getFrameJacobianTimeVariation places the frame itself (no updateFramePlacements needed)
        djac = pin.getFrameJacobianTimeVariation(self.model, self.data, self.ee_frame_id, _WORLD_ALIGNED)
        return djac[:3, :].copy()

    def ee_jacobians(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`ee_jacobian` at every row of ``qs`` (N, n), (N, 3, n): the same Pinocchio call per row."""
        out = np.empty((len(qs), 6, self.n))  # whole 6 x n results: cheaper to store than their rows 0-2
        model, data, frame = self.model, self.data, self.ee_frame_id
        for k, q in enumerate(qs):
            out[k] = pin.computeFrameJacobian(model, data, q, frame, _WORLD_ALIGNED)
        return np.ascontiguousarray(out[:, :3])

    def ee_jacobian_dots(self, qs: np.ndarray, dqs: np.ndarray) -> np.ndarray:
        """:meth:`ee_jacobian_dot` at every row of ``qs``, ``dqs`` (N, n), (N, 3, n): the same calls."""
        out = np.empty((len(qs), 6, self.n))  # as in ee_jacobians
        model, data, frame = self.model, self.data, self.ee_frame_id
        for k, (q, dq) in enumerate(zip(qs, dqs, strict=True)):
            pin.computeJointJacobiansTimeVariation(model, data, q, dq)
            out[k] = pin.getFrameJacobianTimeVariation(model, data, frame, _WORLD_ALIGNED)
        return np.ascontiguousarray(out[:, :3])


def _check_serial_chain(model: pin.Model, source: Path | None) -> None:
    """RobotDescriptionError unless ``model`` is one chain of n >= 1 one-degree-of-freedom joints."""
    where = source or model.name
    if model.nq != model.nv:
        raise RobotDescriptionError(
            f"{where}: only revolute/prismatic joints are supported "
            f"(nq = {model.nq} differs from nv = {model.nv}: a continuous, floating or planar joint)"
        )
    if model.nv < 1:
        raise RobotDescriptionError(
            f"{where}: no movable joint; expected a chain of revolute/prismatic joints"
        )
    for i in range(1, model.njoints):
        if model.parents[i] != i - 1 or model.joints[i].nv != 1:
            raise RobotDescriptionError(
                f"{where}: joint {model.names[i]!r} does not continue the chain from {model.names[i - 1]!r};"
                " expected one serial chain (no branches) of revolute/prismatic joints"
            )

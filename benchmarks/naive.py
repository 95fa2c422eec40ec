"""The paper loop written the obvious way: numpy arrays, Pinocchio calls, no FMI, no caching.

    python benchmarks/naive.py CONTROLLER INTEGRATOR [--stop S] [--out FILE]

The yardstick of issue 17: the same models as the FMUs (paper eqs. 9-33, the FMUs' default
parameters, PPC_STSMC with phi_max = 1e6 as in scenarios/paper.toml), as a first script would
write them: the reference through inverse kinematics and ``np.linalg.solve`` at every step,
M^ from ``pin.crba`` and C^ dq + G^ from ``pin.nonLinearEffects``, the plant from ``pin.aba``,
plain RK4 (no friction-reversal location) or explicit Euler, one row per step written with
``np.savetxt``. Gauss-Seidel data flow: the law sees q(t) and the reference at t, the plant
integrates [t, t + h], the reference moves to t + h. Results agree with the co-simulation's to
rounding (benchmarks/fresh_runs.py compares the joint angles).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

STARTED = time.perf_counter()  # the wall time includes the imports, as a fresh `ppc-cosim run` does

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from ppc_cosim.models.laws import FtsmcParameters, PpcStsmcParameters, SmcParameters, TsmcParameters  # noqa: E402
from ppc_cosim.models.plant import PlantParameters  # noqa: E402
from ppc_cosim.models.reference import CartesianPath  # noqa: E402
from ppc_cosim.models.robots import PAPER_URDF  # noqa: E402

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def load_arm(mismatch: float) -> tuple[pin.Model, pin.Model, int]:
    """(nominal model, true model with every inertia divided by 1 - mismatch, end-effector frame id)."""
    nominal = pin.buildModelFromUrdf(str(PAPER_URDF))
    true = nominal.copy()
    for i in range(1, true.njoints):
        inertia = true.inertias[i]
        scale = 1.0 / (1.0 - mismatch)
        true.inertias[i] = pin.Inertia(inertia.mass * scale, inertia.lever, inertia.inertia * scale)
    return nominal, true, nominal.getFrameId("ee")


def reference(model: pin.Model, data: pin.Data, ee: int, path: CartesianPath, t: float) -> tuple:
    """(q_ref, dq_ref, ddq_ref, p): eq. 33, elbow-up inverse kinematics, J^-1 dp, J^-1 (ddp - dJ dq)."""
    p = np.array(
        [
            path.x0 + path.vx * t,
            path.y0 + path.ay * np.sin(path.wy * t),
            path.z0 + path.az * np.cos(path.wz * t),
        ]
    )
    dp = np.array(
        [path.vx, path.ay * path.wy * np.cos(path.wy * t), -path.az * path.wz * np.sin(path.wz * t)]
    )
    ddp = np.array(
        [0.0, -path.ay * path.wy**2 * np.sin(path.wy * t), -path.az * path.wz**2 * np.cos(path.wz * t)]
    )
    l1 = model.jointPlacements[2].translation[2]
    l2 = np.linalg.norm(model.jointPlacements[3].translation)
    l3 = np.linalg.norm(model.frames[ee].placement.translation)
    r, height = np.hypot(p[0], p[1]), p[2] - l1
    q3 = -np.arccos((r**2 + height**2 - l2**2 - l3**2) / (2 * l2 * l3))
    q2 = np.arctan2(height, r) - np.arctan2(l3 * np.sin(q3), l2 + l3 * np.cos(q3))
    q = np.array([np.arctan2(p[1], p[0]), q2, q3])
    jac = pin.computeFrameJacobian(model, data, q, ee, WORLD_ALIGNED)[:3]
    dq = np.linalg.solve(jac, dp)
    pin.computeJointJacobiansTimeVariation(model, data, q, dq)
    djac = pin.getFrameJacobianTimeVariation(model, data, ee, WORLD_ALIGNED)[:3]
    return q, dq, np.linalg.solve(jac, ddp - djac @ dq), p


def sig(x: np.ndarray, a: float) -> np.ndarray:
    """|x|^a sgn(x)."""
    return np.sign(x) * np.abs(x) ** a


def mass_and_bias(model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray) -> tuple:
    """(M^(q), C^ dq + G^)."""
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    return mass, pin.nonLinearEffects(model, data, q, dq)


class PpcLaw:
    """Paper eqs. 11-28 on numpy vectors; the state integrated by forward Euler."""

    def __init__(self, n: int) -> None:
        self.p = PpcStsmcParameters(phi_max=1.0e6)
        self.psi0, self.psi_inf = np.array(self.p.psi0), np.full(n, self.p.psi_inf)
        self.t0 = self.s2_0 = None
        self.surface, self.reaching, self.phi = np.zeros(n), np.zeros(n), np.full(n, self.p.phi0)

    def step(self, model, data, t, h, q, dq, q_ref, dq_ref, ddq_ref) -> tuple:
        """(tau, e, S, psi, phi) at t, then the state advanced by h."""
        p = self.p
        self.t0 = t if self.t0 is None else self.t0
        decay = np.exp(-p.mu * (t - self.t0))
        psi = (self.psi0 - self.psi_inf) * decay + self.psi_inf
        dpsi = -p.mu * (self.psi0 - self.psi_inf) * decay
        ddpsi = p.mu**2 * (self.psi0 - self.psi_inf) * decay
        e, de = q - q_ref, dq - dq_ref
        eps = e / psi
        if np.any(eps <= -p.dl) or np.any(eps >= p.du):
            raise RuntimeError(f"prescribed performance violated at t = {t}")
        s1 = 0.5 * np.log((eps + p.dl) / (p.du - eps))
        xi = (1 / (2 * psi)) * (1 / (eps + p.dl) - 1 / (eps - p.du))
        theta1 = de - e * dpsi / psi
        theta2 = -de * dpsi / psi - e * ddpsi / psi + e * dpsi**2 / psi**2
        deps = theta1 / psi
        dxi = -dpsi / (2 * psi**2) * (1 / (eps + p.dl) - 1 / (eps - p.du)) - deps / (2 * psi) * (
            1 / (eps + p.dl) ** 2 - 1 / (p.du - eps) ** 2
        )
        s2 = xi * theta1
        self.s2_0 = s2.copy() if self.s2_0 is None else self.s2_0
        surface_rate = sig(p.rho1 * (sig(s2, 1.5) + p.rho0 * s1), 1 / 3)
        S = s2 - self.s2_0 + self.surface
        u_r = p.a10 * np.sqrt(self.phi) * sig(S, 0.5) + p.a20 * self.phi * S + self.reaching
        mass, bias = mass_and_bias(model, data, q, dq)
        a_x = -np.linalg.solve(mass, bias)
        u_eq = dxi * theta1 + surface_rate + xi * (a_x - ddq_ref + theta2)
        tau = -mass @ ((u_eq + u_r) / xi)
        phi = self.phi.copy()
        self.surface = self.surface + h * surface_rate
        self.reaching = self.reaching + h * (p.a30 * self.phi * np.sign(S) + p.a40 * self.phi**2 * S)
        self.phi = np.minimum(self.phi + h * p.eps_phi * (np.abs(S) >= p.delta_w), p.phi_max)
        return tau, e, S, psi, phi


class SlidingModeLaw:
    """The baselines, eqs. 30-32: tau = M^ (ddq_ref - (dS/dt - dde) - K sgn S - K2 S) + C^ dq + G^."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.p = {"SMC": SmcParameters, "TSMC": TsmcParameters, "FTSMC": FtsmcParameters}[name]()

    def step(self, model, data, t, h, q, dq, q_ref, dq_ref, ddq_ref) -> tuple:
        """(tau, e, S) at t."""
        p, e, de = self.p, q - q_ref, dq - dq_ref
        if self.name == "SMC":
            S, rate = de + p.c01 * e, p.c01 * de
        elif self.name == "TSMC":
            S = de + p.c11 * sig(e, p.kappa11)
            rate = p.c11 * p.kappa11 * np.maximum(np.abs(e), p.error_guard) ** (p.kappa11 - 1) * de
        else:
            S = de + p.c21 * e + p.c22 * sig(e, p.kappa22)
            rate = (p.c21 + p.c22 * p.kappa22 * np.maximum(np.abs(e), p.error_guard) ** (p.kappa22 - 1)) * de
        mass, bias = mass_and_bias(model, data, q, dq)
        accel = ddq_ref - rate - np.array(p.switching_gain) * np.sign(S) - np.array(p.linear_gain) * S
        return mass @ accel + bias, e, S


def plant_acceleration(model, data, plant: PlantParameters, t, q, dq, tau) -> np.ndarray:
    """ddq of the true robot with Coulomb + viscous friction and tau_d = A sin(w t)."""
    friction = plant.coulomb * np.sign(dq) + plant.viscous * dq
    disturbance = np.array(plant.disturbance_amplitude or (4.0, 5.0, 6.0)) * np.sin(
        plant.disturbance_frequency * t
    )
    return pin.aba(model, data, q, dq, tau - disturbance - friction)


def plant_step(model, data, plant: PlantParameters, integrator: str, t, h, q, dq, tau) -> tuple:
    """(q, dq) at t + h with tau held: explicit Euler or classic RK4."""
    f = lambda s, x, v: plant_acceleration(model, data, plant, s, x, v, tau)  # noqa: E731
    if integrator == "euler":
        return q + h * dq, dq + h * f(t, q, dq)
    a1 = f(t, q, dq)
    q2, dq2 = q + h / 2 * dq, dq + h / 2 * a1
    a2 = f(t + h / 2, q2, dq2)
    q3, dq3 = q + h / 2 * dq2, dq + h / 2 * a2
    a3 = f(t + h / 2, q3, dq3)
    q4, dq4 = q + h * dq3, dq + h * a3
    a4 = f(t + h, q4, dq4)
    return q + h / 6 * (dq + 2 * dq2 + 2 * dq3 + dq4), dq + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


def run(controller: str, integrator: str, stop: float, h: float = 1e-3) -> np.ndarray:
    """The loop; one row per step: t, q, dq, ee, q_ref, dq_ref, ddq_ref, ee_ref, the law's outputs."""
    plant = PlantParameters()
    nominal, true, ee = load_arm(plant.mismatch)
    nominal_data, true_data, kinematics = nominal.createData(), true.createData(), nominal.createData()
    path = CartesianPath()
    law = PpcLaw(nominal.nv) if controller == "PPC_STSMC" else SlidingModeLaw(controller)
    ref = reference(nominal, kinematics, ee, path, 0.0)
    q, dq = ref[0] + 0.8 * np.array(PpcStsmcParameters().psi0), ref[1].copy()
    rows = []
    for k in range(round(stop / h)):
        t = k * h
        outputs = law.step(nominal, nominal_data, t, h, q, dq, *ref[:3])
        q, dq = plant_step(true, true_data, plant, integrator, t, h, q, dq, outputs[0])
        pin.forwardKinematics(true, true_data, q)
        pin.updateFramePlacements(true, true_data)
        ref = reference(nominal, kinematics, ee, path, t + h)
        rows.append(np.concatenate([[t + h], q, dq, true_data.oMf[ee].translation, *ref, *outputs]))
    return np.array(rows)


def main(argv: list[str] | None = None) -> int:
    """Run the loop, write its rows, print the wall time since the script started (imports included)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controller", choices=["PPC_STSMC", "SMC", "TSMC", "FTSMC"])
    parser.add_argument("integrator", choices=["euler", "rk4"])
    parser.add_argument("--stop", type=float, default=20.0, help="simulated time, s (20)")
    parser.add_argument("--out", type=Path, default=None, help="CSV of the rows (default: a temporary file)")
    args = parser.parse_args(argv)
    rows = run(args.controller, args.integrator, args.stop)
    out = args.out or Path(f"/tmp/naive_{args.controller}_{args.integrator}.csv")
    np.savetxt(out, rows, delimiter=",")
    print(
        f"naive {args.controller} {args.integrator}: {time.perf_counter() - STARTED:.3f} s wall", flush=True
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

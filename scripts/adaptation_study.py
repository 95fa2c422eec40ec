"""Why PPC_STSMC's adaptive gain needs a change at 1 ms sampling, and which change (docs/controllers.md).

Runs the proposed law on the uncertain plant (explicit Euler at 1 ms, the paper's uncertainties)
under the two couplings a master can use: Gauss-Seidel (the controller's torque reaches the plant in
the same step) and Jacobi (one step of torque delay, what most FMI masters do). Four adaptations of
phi (paper eq. 6) are compared:

- ``paper``: eq. 6 as printed, dphi/dt = eps_phi while |S| >= delta_w (delta_w = 0.001);
- ``bound``: the same, with phi held at phi_max = 20 (a projection; the FMU's default);
- ``dead zone``: the dead zone scaled with the sampling period, delta_w = 200 h = 0.2 at h = 1 ms;
- ``leakage``: outside the dead zone phi decays back to phi(0), dphi/dt = -sigma (phi - phi(0)),
  sigma = 10 1/s (a sigma-modification; only this script implements it).

The plain-Python models are the ones inside the FMUs, stepped in the FMU loop's order; the long runs
use the paper's path with vx = 0 (eq. 33 otherwise carries the end effector through the base's
vertical axis at t = 85 s, a singularity of the yaw joint that no controller can follow: see
docs/controllers.md). Writes a table to stdout and docs/figures/adaptation_*.png.

    python scripts/adaptation_study.py [--stop 120] [--out docs/figures]
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ppc_cosim.errors import PrescribedPerformanceError
from ppc_cosim.models.laws.common import GainConditionWarning
from ppc_cosim.models.laws.ppc_stsmc import PpcStsmc, PpcStsmcParameters
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.reference import CartesianPath, ReferenceTrajectory
from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import PAPER_URDF

H = 1e-3
"""Communication (sampling) period, s."""

SIGMA = 10.0
"""Leakage rate of the ``leakage`` variant, 1/s."""


class LeakyPpcStsmc(PpcStsmc):
    """The proposed law with a leakage term: inside the dead zone phi decays to phi(0) at rate SIGMA."""

    def _integrate(self, h: float, pending: dict[str, Any]) -> None:
        before = self.phi.copy()
        super()._integrate(h, pending)
        inside = np.asarray(pending["phi_rate"]) == 0.0
        decayed = np.maximum(before - h * SIGMA * (before - self.params.phi0), self.params.phi0)
        self.phi = np.where(inside, decayed, self.phi)


@dataclass(frozen=True)
class Variant:
    """One adaptation of phi: a law class and the parameters that differ from the defaults."""

    name: str
    law: type[PpcStsmc]
    parameters: dict[str, float] = field(default_factory=dict)


VARIANTS = (
    Variant("paper", PpcStsmc, {"phi_max": 1.0e6}),
    Variant("bound", PpcStsmc, {"phi_max": 20.0}),
    Variant("dead zone", PpcStsmc, {"phi_max": 1.0e6, "delta_w": 200 * H}),
    Variant("leakage", LeakyPpcStsmc, {"phi_max": 1.0e6}),
)


@dataclass
class Run:
    """One closed-loop run: when it left the envelope (or None), and decimated traces."""

    variant: str
    coupling: str
    left_at: float | None
    worst: float
    phi_end: float
    rms_after_6s: np.ndarray
    t: np.ndarray
    phi: np.ndarray
    ratio: np.ndarray


def closed_loop(variant: Variant, coupling: str, stop: float, vx: float) -> Run:
    """Step law and plant for ``stop`` s; Jacobi applies the torque of the previous sample."""
    robot = RobotModel.from_urdf(PAPER_URDF)
    q0, dq0 = paper_initial_state(robot)
    plant = ManipulatorPlant(robot, PlantParameters(integrator="euler", substeps=1), q0=q0, dq0=dq0)
    reference = ReferenceTrajectory(robot, CartesianPath(vx=vx))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainConditionWarning)
        law = variant.law(robot, PpcStsmcParameters(**variant.parameters))  # type: ignore[arg-type]
    steps, every = round(stop / H), 100
    times, phis, ratios = [], [], []
    squares, counted, worst, left_at = np.zeros(robot.n), 0, 0.0, None
    held = np.zeros(robot.n)
    ref = reference.sample(0.0)
    q, dq = plant.measure()
    for k in range(steps):
        t = k * H
        try:
            out = law.compute(t, q, dq, ref.q, ref.dq, ref.ddq)
        except PrescribedPerformanceError as exc:
            left_at = exc.time
            break
        law.advance(H)
        ratio = float(np.max(np.abs(out.e) / out.extras["psi"]))
        worst = max(worst, ratio)
        if t >= 6.0:
            squares += out.e**2
            counted += 1
        if k % every == 0:
            times.append(t)
            phis.append(out.extras["phi"].max())
            ratios.append(ratio)
        plant.step(t, H, out.tau if coupling == "gauss-seidel" else held)
        held = out.tau
        q, dq = plant.measure()
        ref = reference.sample(t + H)
    return Run(
        variant.name,
        coupling,
        left_at,
        worst,
        float(law.phi.max()),
        np.sqrt(squares / max(counted, 1)),
        np.array(times),
        np.array(phis),
        np.array(ratios),
    )


def table(runs: list[Run]) -> str:
    """Markdown table of the runs."""
    lines = [
        "| adaptation | coupling | envelope | worst max_j abs(e_j)/psi_j | phi at the end"
        " | RMS e after 6 s, rad |",
        "|:--|:--|:--|--:|--:|:--|",
    ]
    for r in runs:
        kept = "kept" if r.left_at is None else f"left at t = {r.left_at:.3f} s"
        rms = ", ".join(f"{v:.2e}" for v in r.rms_after_6s)
        lines.append(f"| {r.variant} | {r.coupling} | {kept} | {r.worst:.3f} | {r.phi_end:.1f} | {rms} |")
    return "\n".join(lines)


def figure(runs: list[Run], coupling: str, path: Path) -> None:
    """phi(t) and the worst normalised error of each adaptation under one coupling."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.5))
    for r in (r for r in runs if r.coupling == coupling):
        label = r.variant + ("" if r.left_at is None else f" (left at {r.left_at:.1f} s)")
        top.plot(r.t, r.phi, label=label)
        bottom.plot(r.t, r.ratio, label=label)
    top.set_ylabel("max_j phi_j")
    top.set_yscale("log")
    bottom.set_ylabel("max_j |e_j| / psi_j")
    bottom.set_yscale("log")
    bottom.set_ylim(1e-4, 2.0)
    bottom.axhline(1.0, color="k", lw=0.8, ls="--")
    bottom.set_xlabel("t, s")
    top.legend(fontsize=8)
    top.set_title(f"PPC_STSMC at h = 1 ms, {coupling} coupling, paper path with vx = 0")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run every variant under both couplings; print the table, write the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=120.0, help="simulated time of each run, s")
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), help="folder of the figures")
    args = parser.parse_args(argv)
    couplings = ("gauss-seidel", "jacobi")
    runs = [closed_loop(v, coupling, args.stop, vx=0.0) for coupling in couplings for v in VARIANTS]
    print(f"vx = 0, {args.stop:g} s, h = 1 ms, explicit Euler plant")
    print(table(runs))
    paper_path = [closed_loop(v, "jacobi", 60.0, vx=-0.01) for v in VARIANTS]
    print("\nthe paper's path (vx = -0.01 m/s), Jacobi, 60 s")
    print(table(paper_path))
    args.out.mkdir(parents=True, exist_ok=True)
    for coupling in ("gauss-seidel", "jacobi"):
        figure(runs, coupling, args.out / f"adaptation_{coupling.replace('-', '_')}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The in-process loops: the plant, reference and law of a co-simulation stepped in plain Python, no FMI.

They follow the Gauss-Seidel data flow of the co-simulation (controller, plant, reference) and copy
each step into a row as the master records it, so co-simulation wall / in-process wall is the
cost of FMI and the master.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
from derived_scenarios import JOINT_PLANT, JOINT_REF_OFFSET

from ppc_cosim.fmi.controller_slave import default_joint_vector
from ppc_cosim.models.laws import LAWS, GainConditionWarning
from ppc_cosim.models.laws.common import ControlLaw, field_default
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.reference import ReferenceTrajectory
from ppc_cosim.models.reference_grid import ReferenceGrid
from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import PAPER_URDF

InprocessRun = tuple[float, float, np.ndarray]
"""(wall time with set-up, s; loop time, s; the last plant q, rad)."""


def quiet_law(name: str, robot: RobotModel, start: Mapping[str, Any] | None = None) -> ControlLaw:
    """The law with the FMU's default parameters for this robot (per-joint defaults as the FMU sizes them),
    changed by the scalar start values ``start`` of the run's controller instance."""
    law_class = LAWS[name]
    values: dict[str, Any] = {}
    for item in fields(law_class.parameters_class):
        if item.name in (start or {}):
            values[item.name] = start[item.name]
        elif item.metadata.get("per_joint"):
            values[item.name] = tuple(default_joint_vector(field_default(item), robot.n))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainConditionWarning)
        return law_class(robot, law_class.parameters_class(**values))


def _paper_models(
    controller: str, integrator: str, substeps: int, start: Mapping[str, Any] | None
) -> tuple[ManipulatorPlant, ReferenceTrajectory, ControlLaw]:
    """The paper's arm from its initial state, the paper reference and the law (``start``: its values)."""
    robot = RobotModel.from_urdf(PAPER_URDF)
    q0, dq0 = paper_initial_state(robot)
    plant = ManipulatorPlant(robot, PlantParameters(integrator=integrator, substeps=substeps), q0=q0, dq0=dq0)
    return plant, ReferenceTrajectory(robot), quiet_law(controller, robot, start)


def inprocess_paper_run(
    controller: str,
    integrator: str,
    substeps: int,
    stop: float,
    h: float,
    parts: np.ndarray | None = None,
    start: Mapping[str, Any] | None = None,
) -> InprocessRun:
    """The paper loop with the plain-Python models, recording what the master records.

    The law samples q(t) and the reference at t, the plant integrates over [t, t + h], the
    reference moves to t + h (looked up on the grid, as the Reference FMU does). With ``parts``
    (shape (steps, 4)), times the controller (law.step, as the FMU calls it), the plant (step,
    measure, ee), the reference and the recording of each step, ns. ``start``: the run's start
    values of its controller (e.g. phi_max).
    """
    started = time.perf_counter()
    plant, reference, law = _paper_models(controller, integrator, substeps, start)
    n, steps = plant.n, round(stop / h)
    grid = ReferenceGrid(reference, 0.0, stop)
    ref = reference.sample(0.0)
    ref_q, ref_dq, ref_ddq, ref_ee = ref.q, ref.dq, ref.ddq, ref.ee
    q, dq = plant.measure()
    # tau, e, S, the law's extras, q, dq, q_ref, dq_ref, ddq_ref (n each); ee, ee_ref (3 each)
    width = (8 + len(law.initial_extras())) * n + 6
    data = np.full((steps + 1, width), np.nan)
    clock = time.perf_counter_ns
    loop_start = time.perf_counter()
    for k in range(steps):
        t = k * h
        t0 = clock() if parts is not None else 0
        out = law.step(t, h, np.array((q, dq, ref_q, ref_dq, ref_ddq)))  # compute at t, advance over h
        t1 = clock() if parts is not None else 0
        plant.step(t, h, out.tau)
        q, dq = plant.measure()
        ee = plant.ee_position()
        t2 = clock() if parts is not None else 0
        ref_q, ref_dq, ref_ddq, ref_ee = grid.after_step(t, h)
        t3 = clock() if parts is not None else 0
        np.concatenate(
            (out.tau, out.e, out.S, *out.extras.values(), q, dq, ee, ref_q, ref_dq, ref_ddq, ref_ee),
            out=data[k + 1],
        )
        if parts is not None:
            parts[k] = (t1 - t0, t2 - t1, t3 - t2, clock() - t3)
    done = time.perf_counter()
    return done - started, done - loop_start, q


def inprocess_joint_run(urdf: Path, stop: float, h: float) -> InprocessRun:
    """Plant (Euler, 1 substep) + SMC in-process, q0 = 0, constant reference q_ref = 0.2 rad."""
    started = time.perf_counter()
    robot = RobotModel.from_urdf(urdf)
    n = robot.n
    plant = ManipulatorPlant(robot, PlantParameters(integrator="euler", substeps=1, **JOINT_PLANT))
    law = quiet_law("SMC", robot)
    q_ref, zero = np.full(n, JOINT_REF_OFFSET), np.zeros(n)
    steps = round(stop / h)
    data = np.full((steps + 1, 5 * n + 3), np.nan)  # tau, e, S, q, dq, ee
    q, dq = plant.measure()
    loop_start = time.perf_counter()
    for k in range(steps):
        t = k * h
        out = law.step(t, h, np.array((q, dq, q_ref, zero, zero)))
        plant.step(t, h, out.tau)
        q, dq = plant.measure()
        ee = plant.ee_position()
        np.concatenate((out.tau, out.e, out.S, q, dq, ee), out=data[k + 1])
    done = time.perf_counter()
    return done - started, done - loop_start, q

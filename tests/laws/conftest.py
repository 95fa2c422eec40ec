"""Fixtures of the control-law unit tests (plain Python, no FMI)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pytest

from ppc_cosim.models.laws import LAWS, ControlLaw, GainConditionWarning
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.reference import ReferenceTrajectory


@dataclass
class LoopRecord:
    """Samples of a plain-Python closed loop: row k at t_k = k h (tau: held over [t_k, t_k + h])."""

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    S: np.ndarray


@pytest.fixture(scope="session")
def reference(robot) -> ReferenceTrajectory:
    """The paper's task (eq. 33) in joint space."""
    return ReferenceTrajectory(robot)


@pytest.fixture(scope="session")
def paper_start(robot):
    """(q0, dq0) of the paper's runs: e(0) = 0.8 psi0, de(0) = 0."""
    return paper_initial_state(robot)


@pytest.fixture
def make_law(robot):
    """make_law(name, params=None) -> the law, with the Lemma 2 warning of the paper's gains silenced."""

    def make(name: str, params=None) -> ControlLaw:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GainConditionWarning)
            return LAWS[name](robot, params)

    return make


@pytest.fixture
def closed_loop(robot, reference, paper_start):
    """closed_loop(law, duration, plant_params) -> LoopRecord: sampled-data loop, explicit Euler 1 ms."""

    def run(law: ControlLaw, duration: float, plant_params: PlantParameters, h: float = 1e-3) -> LoopRecord:
        q0, dq0 = paper_start
        plant = ManipulatorPlant(robot, plant_params, q0, dq0)
        steps = round(duration / h)
        t = np.arange(steps + 1) * h
        record = LoopRecord(t, *(np.zeros((steps + 1, robot.n)) for _ in range(4)))
        for k, tk in enumerate(t):
            sample = reference.sample(tk)
            record.q[k], record.q_ref[k] = plant.q, sample.q
            if k == steps:
                break
            output = law.compute(tk, plant.q, plant.dq, sample.q, sample.dq, sample.ddq)
            law.advance(h)
            record.tau[k], record.S[k] = output.tau, output.S
            plant.step(tk, h, output.tau)
        return record

    return run

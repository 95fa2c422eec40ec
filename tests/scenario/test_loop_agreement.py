"""The FMU co-simulation agrees with the plain-Python plant, reference and laws stepped in one
hand-written loop with the documented semantics (catches wiring and timing bugs)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cosim.runner import run_scenario
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.models.laws import LAWS
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.reference import ReferenceTrajectory

H = 0.001
STOP = 0.3
N = round(STOP / H)


def hand_loop(robot, controller: str, jacobi: bool) -> dict[str, np.ndarray]:
    """Rows k = 0..N as the master records them: plant q, ee, the torque the plant held, controller tau."""
    law = LAWS[controller](robot)
    q0, dq0 = paper_initial_state(robot)
    plant = ManipulatorPlant(robot, PlantParameters(integrator="euler", substeps=1), q0=q0, dq0=dq0)
    reference = ReferenceTrajectory(robot)
    held = np.zeros(robot.n)  # controller output before its first doStep
    rows = {
        "q": [plant.q.copy()],
        "ee": [plant.ee_position()],
        "plant_tau": [np.zeros(robot.n)],
        "tau": [held],
    }
    for k in range(N):
        t = k * H
        ref = reference.sample(t)
        out = law.compute(t, plant.q, plant.dq, ref.q, ref.dq, ref.ddq)
        law.advance(H)
        applied = held if jacobi else out.tau  # Jacobi: the plant steps on the torque standing at t_k
        plant.step(t, H, applied)
        held = out.tau
        rows["q"].append(plant.q.copy())
        rows["ee"].append(plant.ee_position())
        rows["plant_tau"].append(np.array(applied))
        rows["tau"].append(np.array(out.tau))
    return {key: np.array(value) for key, value in rows.items()}


@pytest.mark.filterwarnings("ignore::ppc_cosim.models.laws.GainConditionWarning")
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("controller", ["PPC_STSMC", "SMC", "TSMC", "FTSMC"])
def test_fmu_run_agrees_with_the_plain_python_loop(
    robot, paper_like_text, write_scenario, tmp_path, controller, algorithm
):
    """Plant state, end effector and both torques agree with the hand loop to 1e-9 at every row."""
    path = write_scenario(paper_like_text(controller=controller, algorithm=algorithm, stop=STOP))
    (result,) = run_scenario(load_scenario(path), tmp_path, show_progress=False)
    assert result.ok, result.message
    frame = pd.read_csv(result.csv)
    expected = hand_loop(robot, controller, jacobi=algorithm == "jacobi")
    n = robot.n

    def cols(name: str, count: int = n) -> np.ndarray:
        return frame[[f"{name}[{i}]" for i in range(1, count + 1)]].to_numpy()

    np.testing.assert_allclose(frame["time"], np.arange(N + 1) * H, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cols("plant.q"), expected["q"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(cols("plant.ee", 3), expected["ee"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(cols("controller.tau"), expected["tau"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(cols("plant.tau"), expected["plant_tau"], rtol=0, atol=1e-9)

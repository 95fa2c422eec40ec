"""Sensor noise through the Manipulator FMU: q and dq carry N(0, std^2) per joint, seeded; ee and the
state do not; zero noise is bit-identical to the FMU's defaults."""

from __future__ import annotations

import numpy as np
import pytest

from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters

STEPS = 2000
H = 1e-3
Q_STD = (1e-3, 2e-3, 0.0)
DQ_STD = (0.01, 0.0, 0.05)


def _run(instance, steps: int = STEPS) -> dict[str, np.ndarray]:
    """Step the FMU with zero torque; q, dq, ee at t0 and after every step, shape (steps + 1, 3)."""
    out = {key: np.empty((steps + 1, 3)) for key in ("q", "dq", "ee")}
    for k in range(steps + 1):
        if k:
            instance.slave.doStep((k - 1) * H, H)  # raises if not OK
        for key, rows in out.items():
            rows[k] = instance.get(key)
    return out


def _noise(seed: int) -> dict:
    start: dict = {"noise_seed": seed, "integrator": "euler"}
    for i in range(3):
        start[f"noise_q_std[{i + 1}]"] = Q_STD[i]
        start[f"noise_dq_std[{i + 1}]"] = DQ_STD[i]
    return start


@pytest.fixture(scope="module")
def run_manipulator(built_fmus, fmu_instance_class):
    """run_manipulator(start) -> the Manipulator's rows (_run) with those start values."""
    path = built_fmus["Manipulator"]

    def run(start: dict) -> dict[str, np.ndarray]:
        instance = fmu_instance_class(path, "plant", start)
        try:
            return _run(instance)
        finally:
            instance.close()

    return run


@pytest.fixture(scope="module")
def runs(run_manipulator):
    """The noise-free run, two runs with seed 7 and one with seed 8 (2000 steps of 1 ms, zero torque)."""
    return {
        "clean": run_manipulator({"integrator": "euler"}),
        "seed7": run_manipulator(_noise(7)),
        "seed7 again": run_manipulator(_noise(7)),
        "seed8": run_manipulator(_noise(8)),
    }


def test_noise_has_the_standard_deviation_each_joint_asks_for(runs):
    """q - q_clean and dq - dq_clean have zero mean and the per-joint std (10%); a zero std adds nothing."""
    for key, std in (("q", Q_STD), ("dq", DQ_STD)):
        noise = runs["seed7"][key] - runs["clean"][key]
        for j in range(3):
            if std[j] == 0.0:
                np.testing.assert_array_equal(noise[:, j], 0.0)
                continue
            assert abs(np.std(noise[:, j]) / std[j] - 1.0) < 0.1, (key, j)
            assert abs(np.mean(noise[:, j])) < 4.0 * std[j] / np.sqrt(len(noise)), (key, j)
        # independent samples: no correlation between successive samples
        lagged = np.corrcoef(noise[1:, 0], noise[:-1, 0])[0, 1] if std[0] else 0.0
        assert abs(lagged) < 0.1


def test_noise_touches_the_measurement_only(runs):
    """With the same torques the true end-effector position is identical with and without noise."""
    np.testing.assert_array_equal(runs["seed7"]["ee"], runs["clean"]["ee"])


def test_noise_is_reproducible_from_the_seed(runs):
    """The same seed gives bit-identical measurements; another seed gives other noise."""
    for key in ("q", "dq"):
        np.testing.assert_array_equal(runs["seed7"][key], runs["seed7 again"][key])
        assert not np.array_equal(runs["seed7"][key], runs["seed8"][key])


def test_fmu_noise_equals_the_python_plant_measurements(runs, robot):
    """The FMU's noisy q, dq equal ManipulatorPlant.measure() with the same parameters and seed."""
    q0, dq0 = paper_initial_state(robot)
    params = PlantParameters(integrator="euler", noise_q_std=Q_STD, noise_dq_std=DQ_STD, noise_seed=7)
    plant = ManipulatorPlant(robot, params, q0=q0, dq0=dq0)
    for k in range(201):
        if k:
            plant.step((k - 1) * H, H, np.zeros(3))
        q, dq = plant.measure()
        np.testing.assert_allclose(runs["seed7"]["q"][k], q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(runs["seed7"]["dq"][k], dq, rtol=0, atol=1e-12)


def test_zero_noise_is_identical_to_no_noise(run_manipulator, runs):
    """Explicit zero standard deviations (any seed) give bit-identical outputs to the FMU's defaults."""
    start = {"integrator": "euler", "noise_seed": 123}
    for i in (1, 2, 3):
        start[f"noise_q_std[{i}]"] = 0.0
        start[f"noise_dq_std[{i}]"] = 0.0
    zero = run_manipulator(start)
    for key in ("q", "dq", "ee"):
        np.testing.assert_array_equal(zero[key], runs["clean"][key])

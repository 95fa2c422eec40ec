"""Random steps of the four laws on the paper's arm, recorded to ``law_samples.json`` for test_law_samples.

Each case: a law state (PPC_STSMC: started or not, t0, s2(0), integrals, phi, some joints with S near
0 or phi at its bound), a sample time t, a hold interval h and inputs inside the envelope (baselines:
some joints with e = 0 or |e| below the singularity guard); recorded are the outputs of
``compute(t, ...)`` and the state after ``advance(h)``. The committed file was recorded with the laws
of commit 8ac42a9 (before the per-step fast paths); ``python tests/laws/law_samples.py`` re-records it.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ppc_cosim.models.laws import LAWS, ControlLaw, GainConditionWarning, PpcStsmc
from ppc_cosim.models.reference import ReferenceTrajectory
from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import PAPER_URDF

SAMPLES_FILE = Path(__file__).with_name("law_samples.json")
CASES = 40
STEPS = (1e-3, 1e-3, 0.05, 0.5)
"""Hold intervals h drawn from (s): 0.5 s lets phi cross its bound phi_max = 20 within one step."""


def new_law(name: str, robot: RobotModel) -> ControlLaw:
    """The law with its FMU defaults (the paper's gains warn about Lemma 2: silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainConditionWarning)
        return LAWS[name](robot)


def _ppc_state(law: PpcStsmc, rng: np.random.Generator, t: float, k: int) -> dict[str, Any]:
    """A random state of the proposed law at sample time t (case k: not started when k % 4 == 0)."""
    n = law.n
    return {
        "started": k % 4 != 0,
        "t0": float(rng.uniform(0.0, t)) if k % 4 else 0.0,
        "s2_0": rng.normal(0.0, 2.0, n).tolist(),
        "surface_integral": rng.normal(0.0, 1.0, n).tolist(),
        "reaching_integral": rng.normal(0.0, 5.0, n).tolist(),
        "phi": rng.choice([1.0, rng.uniform(1.0, 20.0), 19.999, 20.0], n).tolist(),
    }


def _near_zero_surface(
    law: PpcStsmc, rng: np.random.Generator, t: float, e: np.ndarray, de: np.ndarray
) -> None:
    """Set one joint's surface integral so that its S is 0 or within the dead zone delta_w (eq. 6)."""
    state = law.get_state()
    elapsed = t - state["t0"] if state["started"] else 0.0
    s2 = law.performance(elapsed, e, de).s2
    j = int(rng.integers(law.n))
    start = state["s2_0"][j] if state["started"] else float(s2[j])
    state["surface_integral"][j] = float(start - s2[j] + rng.choice([0.0, 1e-4, -5e-4, 2e-3]))
    law.set_state(state)


def _errors(law: ControlLaw, rng: np.random.Generator, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint errors inside the envelope (PPC_STSMC) or of the task's size, some 0 or tiny, and rates."""
    n = law.n
    if isinstance(law, PpcStsmc):
        state = law.get_state()
        elapsed = t - state["t0"] if state["started"] else 0.0
        psi = law.performance(elapsed, np.zeros(n), np.zeros(n)).psi
        e = rng.uniform(-0.95, 0.95, n) * psi
    else:
        e = rng.normal(0.0, 0.05, n) * rng.choice([1.0, 1.0, 0.0, 1e-5], n)
    de = rng.normal(0.0, 0.5, n) * rng.choice([1.0, 1.0, 1.0, 0.0], n)
    return e, de


def record_cases(name: str, robot: RobotModel, reference: ReferenceTrajectory, seed: int) -> list[dict]:
    """CASES random steps of law ``name``: t, h, inputs, state before, outputs, state after."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(CASES):
        law = new_law(name, robot)
        t = float(rng.uniform(0.0, 20.0))
        if isinstance(law, PpcStsmc):
            law.set_state(_ppc_state(law, rng, t, k))
        e, de = _errors(law, rng, t)
        if isinstance(law, PpcStsmc) and k % 2:
            _near_zero_surface(law, rng, t, e, de)
        sample = reference.sample(t)
        inputs = [sample.q + e, sample.dq + de, sample.q, sample.dq, sample.ddq]
        before = law.get_state()
        h = float(rng.choice(STEPS))
        output = law.compute(t, *inputs)
        law.advance(h)
        outputs = {"tau": output.tau, "e": output.e, "S": output.S, **output.extras}
        cases.append(
            {
                "t": t,
                "h": h,
                "inputs": [v.tolist() for v in inputs],
                "state": before,
                "outputs": {key: value.tolist() for key, value in outputs.items()},
                "state_after": law.get_state(),
            }
        )
    return cases


def main() -> None:
    """Record every law's cases to SAMPLES_FILE."""
    robot = RobotModel.from_urdf(PAPER_URDF)
    reference = ReferenceTrajectory(robot)
    samples = {name: record_cases(name, robot, reference, seed) for seed, name in enumerate(LAWS)}
    SAMPLES_FILE.write_text(json.dumps(samples, indent=0) + "\n")


if __name__ == "__main__":
    main()

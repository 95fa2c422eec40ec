"""The benchmark's scenarios: the shipped paper scenarios, and scenarios derived from scenarios/paper.toml.

A derived scenario is the shipped file read with tomllib, changed as a mapping and written with
``ppc_cosim.cosim.toml_writer.dumps``, its FMU paths pointing at the benchmark's FMU folder.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from ppc_cosim.cosim.scenario import RunPlan, load_scenario, plan_runs
from ppc_cosim.cosim.toml_writer import dumps

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = {"euler": ROOT / "scenarios" / "paper.toml", "rk4": ROOT / "scenarios" / "paper_rk4.toml"}
JOINT_REF_OFFSET = 0.2
"""rad: the joint-scaling runs hold every joint at q_ref = 0.2 rad from q0 = 0."""
JOINT_PLANT = {"coulomb": 0.0, "viscous": 0.0, "disturbance_amplitude": 0.0}
"""No friction or disturbance in the joint-scaling runs: on the 6-DoF arm's light last link the
default viscous term is too stiff for explicit Euler at 1 ms (viscous / inertia = 1.6e4 1/s: it
needs a step below about 0.13 ms) and the plant diverges within a few steps."""


def plans(path: Path, stop: float, fmu_dir: Path | None = None) -> list[RunPlan]:
    """The runs of a scenario file stopped at ``stop`` s (FMUs taken from ``fmu_dir`` if given)."""
    return plan_runs(load_scenario(path).with_options(stop=stop, fmu_dir=fmu_dir))


def run_plan(path: Path, stop: float, fmu_dir: Path | None = None, run: str = "PPC_STSMC") -> RunPlan:
    """The run called ``run`` of a scenario file (see :func:`plans`)."""
    return next(plan for plan in plans(path, stop, fmu_dir) if plan.name == run)


def _read(path: Path) -> dict[str, Any]:
    with path.open("rb") as handle:
        return tomllib.load(handle)


def _use_fmus(data: dict[str, Any], fmu_dir: Path) -> None:
    """Point every instance's FMU (a file or a list of files) at the file of that name in ``fmu_dir``."""
    for instance in data["instances"].values():
        files = instance["fmu"]
        named = [files] if isinstance(files, str) else files
        moved = [(fmu_dir / Path(f).name).as_posix() for f in named]
        instance["fmu"] = moved[0] if isinstance(files, str) else moved


def _write(data: dict[str, Any], fmu_dir: Path, path: Path) -> Path:
    _use_fmus(data, fmu_dir)
    path.write_text(dumps(data), encoding="utf-8")
    return path


def with_step(path: Path, step: float, fmu_dir: Path, out_dir: Path) -> Path:
    """A copy of the scenario file with communication step ``step`` s, written to ``out_dir``."""
    data = _read(path)
    data["experiment"]["step"] = step
    return _write(data, fmu_dir, out_dir / f"{path.stem}_h{step:g}.toml")


def joint_scenario(out_dir: Path, fmu_dir: Path, n: int) -> Path:
    """scenarios/paper.toml cut to plant + SMC of ``n`` joints, without friction or disturbance.

    Euler with 1 substep, q0 = dq0 = 0; the constant reference q_ref = JOINT_REF_OFFSET rad,
    dq_ref = ddq_ref = 0 is the start value of the controller's then unconnected inputs.
    """
    data = _read(SCENARIOS["euler"])
    data["name"] = f"joints{n}"
    data["description"] = f"benchmark: plant + SMC, {n} joints, constant reference"
    data["master"]["order"] = ["controller", "plant"]
    instances = data["instances"]
    del instances["reference"]
    instances["plant"]["start"] = {"integrator": "euler", "substeps": 1, "q0": 0.0, "dq0": 0.0, **JOINT_PLANT}
    instances["controller"] = {
        "fmu": "SMC.fmu",
        "start": {"q_ref": JOINT_REF_OFFSET, "dq_ref": 0.0, "ddq_ref": 0.0},
    }
    data["connections"] = [c for c in data["connections"] if not c["from"].startswith("reference.")]
    del data["metrics"]  # the paper's envelope is for its 3 joints
    return _write(data, fmu_dir, out_dir / f"joints{n}.toml")


def single_run(path: Path, controller: str, fmu_dir: Path, out_dir: Path, stop: float) -> Path:
    """The scenario file cut to one controller FMU (its ``run_start`` values as its start values), stopped
    at ``stop`` s."""
    data = _read(path)
    data["name"] = "fresh"  # the run's CSV: fresh.csv
    data["experiment"]["stop"] = stop
    controller_instance = data["instances"]["controller"]
    start = controller_instance.pop("run_start", {}).get(controller, {})
    data["instances"]["controller"] = {"fmu": f"{controller}.fmu", **({"start": start} if start else {})}
    return _write(data, fmu_dir, out_dir / f"{path.stem}_{controller}.toml")

"""Regenerate the reference results of the package's FMUs (tests/reference_results/*.csv).

    python tests/reference_results/regenerate.py            # builds the FMUs into a temporary folder
    python tests/reference_results/regenerate.py --fmus fmus

One CSV per FMU, as modelica/Reference-FMUs ships them: a ``time`` column, then the FMU's inputs
and outputs by variable name (which is which: the FMU's model description). Row k at the
communication point t_k = k h: the inputs set at t_k before doStep(t_k, h), and the outputs read
at t_k, before that doStep (a controller's are those of doStep(t_(k-1), h); row 0 holds the
initial outputs). Every FMU keeps its default start values.

The rows come from the project's master (ppc_cosim.cosim.runner, Gauss-Seidel controller ->
plant -> reference) on scenarios/paper.toml shortened to 0.2 s at 1 ms, one run per controller,
with the plant's defaults (RK4): the controllers' inputs are the paper's transient from
e(0) = 0.8 psi0, and the Manipulator's torques those of the PPC_STSMC run. The Reference has no
inputs; its file covers the whole 20 s task at 0.1 s.
"""

from __future__ import annotations

import argparse
import csv
import tempfile
import tomllib
from pathlib import Path

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.cosim.runner import run_scenario
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.toml_writer import dumps

HERE = Path(__file__).resolve().parent
PAPER_TOML = HERE.parents[1] / "scenarios" / "paper.toml"
CONTROLLERS = ("PPC_STSMC", "SMC", "TSMC", "FTSMC")
STEPS, STEP = 200, 0.001
INPUTS = {"q": "plant.q", "dq": "plant.dq", "q_ref": "reference.q_ref"}
INPUTS |= {"dq_ref": "reference.dq_ref", "ddq_ref": "reference.ddq_ref"}
OUTPUTS = {"Manipulator": ("q", "dq", "ee"), "Reference": ("q_ref", "dq_ref", "ddq_ref", "ee_ref")}
OUTPUTS |= {name: ("tau", "e", "S") for name in CONTROLLERS} | {"PPC_STSMC": ("tau", "e", "S", "psi", "phi")}


def read_columns(path: Path) -> dict[str, list[float]]:
    """A run CSV as {column: values}, every float exactly as written (repr)."""
    with path.open(encoding="utf-8", newline="") as stream:
        rows = list(csv.reader(stream))
    return {name: [float(row[i]) for row in rows[1:]] for i, name in enumerate(rows[0])}


def elements(table: dict[str, list[float]], prefix: str) -> list[str]:
    """The columns prefix[1], prefix[2], ... of a run CSV."""
    return [c for c in table if c.startswith(f"{prefix}[") and c[len(prefix) + 1 : -1].isdigit()]


def write_reference(path: Path, columns: dict[str, list[float]]) -> None:
    """Write {name: values} as a CSV, floats as repr (they read back exactly)."""
    names = list(columns)
    with path.open("w", encoding="utf-8", newline="\n") as stream:
        stream.write(",".join(names) + "\n")
        for row in zip(*columns.values(), strict=True):
            stream.write(",".join(map(repr, row)) + "\n")


def run(data: dict, folder: Path) -> dict[str, list[float]]:
    """Run one scenario mapping with the project's master; its one run's CSV as columns."""
    path = folder / f"{data['name']}.toml"
    path.write_text(dumps(data), encoding="utf-8")
    (result,) = run_scenario(load_scenario(path), folder / data["name"], show_progress=False)
    if not result.ok:
        raise SystemExit(f"{data['name']}: {result.message}")
    return read_columns(result.csv)


def loop_scenario(fmus: Path, controller: str) -> dict:
    """scenarios/paper.toml with one controller, every FMU's default start values, 0.2 s + one step."""
    data = tomllib.loads(PAPER_TOML.read_text(encoding="utf-8"))
    data["name"] = controller
    data["experiment"]["stop"] = (STEPS + 1) * STEP  # the plant's input at t_200 is the torque of t_200
    data["instances"]["plant"] = {"fmu": str(fmus / "Manipulator.fmu")}
    data["instances"]["reference"]["fmu"] = str(fmus / "Reference.fmu")
    data["instances"]["controller"] = {"fmu": str(fmus / f"{controller}.fmu")}
    data["record"] = {"plant": ["q", "dq", "ee", "tau"]}
    return data


def from_loop(table: dict[str, list[float]], model: str) -> dict[str, list[float]]:
    """The model's rows 0..STEPS from a loop run: a controller's inputs and outputs, or the plant's."""
    columns = {"time": table["time"][: STEPS + 1]}
    if model == "Manipulator":
        for name in elements(table, "plant.tau"):
            columns[name.removeprefix("plant.")] = table[name][1:]  # held over [t_k, t_k+1]
        sources = {name: f"plant.{name}" for name in OUTPUTS[model]}
    else:
        sources = INPUTS | {name: f"controller.{name}" for name in OUTPUTS[model]}
    for name, source in sources.items():
        for column in elements(table, source):
            columns[f"{name}{column[len(source) :]}"] = table[column][: STEPS + 1]
    return columns


def regenerate(fmus: Path, folder: Path, out: Path = HERE) -> list[Path]:
    """Run the scenarios in ``folder`` and write every reference CSV into ``out``; return their paths."""
    written = []
    for controller in CONTROLLERS:
        table = run(loop_scenario(fmus, controller), folder)
        models = ("Manipulator", controller) if controller == "PPC_STSMC" else (controller,)
        for model in models:
            written.append(out / f"{model}.csv")
            write_reference(written[-1], from_loop(table, model))
    reference = {
        "name": "Reference",
        "experiment": {"stop": 20.0, "step": 0.1},
        "instances": {"reference": {"fmu": str(fmus / "Reference.fmu")}},
    }
    table = run(reference, folder)
    columns = {"time": table["time"]}
    for name in OUTPUTS["Reference"]:
        columns |= {c.removeprefix("reference."): table[c] for c in elements(table, f"reference.{name}")}
    written.append(out / "Reference.csv")
    write_reference(written[-1], columns)
    return written


def main() -> None:
    """Command line: build (or take) the FMUs, run, write the CSVs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, help="a folder of built FMUs (default: build them now)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="reference_results_") as tmp:
        fmus = args.fmus.resolve() if args.fmus else build_fmus(Path(tmp) / "fmus")[0].parent
        for path in regenerate(fmus, Path(tmp)):
            print(path)


if __name__ == "__main__":
    main()

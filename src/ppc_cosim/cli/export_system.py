"""``ppc-cosim export-system SCENARIO``: write one run of a scenario as a single co-simulation FMU.

The FMU (FMI 2.0, FMPy 0.3.32's container FMU) holds every FMU of the run
(reference, controller, plant) with the scenario's connections and start
values. Its variables are ``instance.variable``: the recorded outputs (the
run CSV's columns), every parameter of every FMU, and the inputs no
connection feeds. It steps its FMUs Jacobi-style at the scenario's
communication step (its fixed internal step): a Gauss-Seidel scenario is
refused unless --master jacobi is given. FMPy runs it with

    fmpy.simulate_fmu(FILE, stop_time=..., output_interval=STEP)

(logging off, FMPy's default: see docs/other-tools.md, "One system FMU").
"""

from __future__ import annotations

import argparse

from ._options import add_deprecated_alias, add_start_options, export_file, start_settings

NAME = "export-system"
HELP = "write one run of a scenario as a single co-simulation FMU (FMPy's container FMU, Jacobi)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML, see docs/scenarios.md)")
    parser.add_argument(
        "--out",
        metavar="DIR",
        help="output folder (default: results/<scenario>); the file is <run>_system.fmu",
    )
    parser.add_argument("--file", metavar="FILE", help="the FMU file itself, instead of one in --out")
    parser.add_argument(
        "--run", metavar="NAME", help="the run to export, by name (default: the scenario's first run)"
    )
    add_deprecated_alias(parser, "--controller", "--run", dest="run", metavar="NAME")
    parser.add_argument(
        "--master", choices=("jacobi",), help="confirm Jacobi coupling for a Gauss-Seidel scenario"
    )
    parser.add_argument(
        "--stop", type=float, metavar="SECONDS", help="stop time of the FMU's default experiment, s"
    )
    parser.add_argument("--fmus", metavar="DIR", help="take every FMU file from DIR")
    add_start_options(parser)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..cosim.export import export_system
    from ..cosim.scenario import load_scenario

    scenario = load_scenario(args.scenario).with_options(
        stop=args.stop, fmu_dir=args.fmus, **start_settings(args)
    )
    runs = [name for name, _ in scenario.runs()]
    name = args.run or runs[0]
    out = export_file(args, Path("results") / scenario.name / f"{name}_system.fmu", ".fmu")
    path, plan = export_system(scenario, out, controller=args.run, algorithm=args.master)
    others = [r for r in runs if r != plan.name]
    note = f" (other runs: {', '.join(others)}; --run NAME picks one)" if others else ""
    e = plan.experiment
    print(f"{path}: run {plan.name}{note}, {len(plan.instances)} FMUs, Jacobi at {e.step:g} s")
    print(f"  fmpy.simulate_fmu({str(path)!r}, stop_time={e.stop:g}, output_interval={e.step:g})")
    return 0

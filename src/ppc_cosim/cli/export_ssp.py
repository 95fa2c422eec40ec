"""``ppc-cosim export-ssp SCENARIO``: write one run of a scenario as an SSP 1.0 archive (.ssp).

``SystemStructure.ssd`` has one component per instance with its FMU under
``resources/``, a connector for every input, output and parameter, the
scenario's connections, the units, the default experiment and an annotation
with the master algorithm and communication step;
``resources/<instance>_start_values.ssv`` holds the scenario's start values
of one instance (named as in its FMU), bound to its component. SSP 1.0
prescribes no master: the importing tool chooses (FMPy's ``simulate_ssp`` is
a fixed-step Jacobi loop; see docs/other-tools.md, "SSP", for what it does
differently).
"""

from __future__ import annotations

import argparse

from ._options import add_deprecated_alias, add_start_options, export_file, start_settings

NAME = "export-ssp"
HELP = "write one run of a scenario as an SSP 1.0 archive (system structure, FMUs, start values)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML, see docs/scenarios.md)")
    parser.add_argument(
        "--out", metavar="DIR", help="output folder (default: results/<scenario>); the file is <run>.ssp"
    )
    parser.add_argument("--file", metavar="FILE", help="the .ssp file itself, instead of one in --out")
    parser.add_argument(
        "--run", metavar="NAME", help="the run to export, by name (default: the scenario's first run)"
    )
    add_deprecated_alias(parser, "--controller", "--run", dest="run", metavar="NAME")
    parser.add_argument("--master", choices=("gauss-seidel", "jacobi"), help="master noted in the annotation")
    parser.add_argument(
        "--stop", type=float, metavar="SECONDS", help="stop time of the default experiment, s"
    )
    parser.add_argument("--fmus", metavar="DIR", help="take every FMU file from DIR")
    add_start_options(parser)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..cosim.export import export_ssp
    from ..cosim.scenario import load_scenario

    scenario = load_scenario(args.scenario).with_options(
        algorithm=args.master, stop=args.stop, fmu_dir=args.fmus, **start_settings(args)
    )
    runs = [name for name, _ in scenario.runs()]
    name = args.run or runs[0]
    out = export_file(args, Path("results") / scenario.name / f"{name}.ssp", ".ssp")
    path, plan = export_ssp(scenario, out, controller=args.run)
    others = [r for r in runs if r != plan.name]
    note = f" (other runs: {', '.join(others)}; --run NAME picks one)" if others else ""
    count = sum(len(spec.inputs) for spec in plan.instances)
    print(f"{path}: run {plan.name}{note}, {len(plan.instances)} components, {count} connections")
    return 0

#!/usr/bin/env python
"""Reproduce the Jacobi study of docs/other-tools.md ("Jacobi coupling: the one-step torque delay").

Runs every controller of the scenario (default scenarios/paper.toml) under
Jacobi coupling at each communication step (the controllers sample at it),
the Gauss-Seidel run at the scenario's step for reference, and PPC_STSMC
with each --phi-max bound as extra rows; prints a Markdown table, and the
largest step at which each controller keeps the prescribed envelope.

    .venv/bin/python scripts/jacobi_study.py                       # 1, 0.5, 0.25, 0.1 ms
    .venv/bin/python scripts/jacobi_study.py --steps 1e-3 5e-4 --phi-max 20 --jobs 2
    .venv/bin/python scripts/jacobi_study.py --fmus fmus --stop 20 --engine libcosim

Runs are in memory (no CSV). 20 s at 0.1 ms is 200 000 steps: about 30 s per
run with the fmpy engine on this machine.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    from ppc_cosim.cosim.jacobi_study import DEFAULT_STEPS, format_table, kept_steps, run_study, study_cases
    from ppc_cosim.cosim.scenario import load_scenario
    from ppc_cosim.errors import PpcCosimError

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default=str(REPO / "scenarios" / "paper.toml"))
    parser.add_argument("--fmus", metavar="DIR", help="take the FMU files from DIR")
    parser.add_argument("--stop", type=float, help="stop time, s (default: the scenario's)")
    parser.add_argument("--steps", type=float, nargs="+", default=list(DEFAULT_STEPS), help="steps, s")
    parser.add_argument("--phi-max", type=float, nargs="*", default=[], help="extra PPC_STSMC rows")
    parser.add_argument("--controllers", nargs="*", help="only these controllers (FMU names)")
    parser.add_argument("--no-gauss-seidel", action="store_true", help="skip the Gauss-Seidel rows")
    parser.add_argument("--engine", default="fmpy", help="fmpy (default) or libcosim")
    parser.add_argument("--jobs", type=int, default=1, help="runs in parallel (processes)")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario).with_options(stop=args.stop, fmu_dir=args.fmus)
        extras = [("PPC_STSMC", (("phi_max", value),)) for value in args.phi_max]
        cases = study_cases(scenario, args.steps, extras, gauss_seidel=not args.no_gauss_seidel)
        if args.controllers:
            cases = [c for c in cases if c.controller in args.controllers]

        def progress(row) -> None:
            print(f"{row.case.label}: {row.status}, {row.wall_time:.0f} s", file=sys.stderr, flush=True)

        rows = run_study(scenario, cases, args.engine, args.jobs, progress=progress)
    except PpcCosimError as exc:
        print(f"jacobi_study: error: {exc}", file=sys.stderr)
        return 1
    print(format_table(rows))
    print()
    for name, step in kept_steps(rows).items():
        text = f"{step * 1e3:g} ms" if step else f"none of {', '.join(f'{s * 1e3:g}' for s in args.steps)} ms"
        print(f"{name}: keeps the envelope under Jacobi from a step of {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``ppc-cosim info FMU [FMU...]``: every variable an FMU declares, parameters first.

Prints the model's name, FMI version, interfaces, generating tool, default
experiment and description, then one table of the variables (name,
causality, type, unit, start value and description) with the parameters
first, then the inputs, the outputs and the others. Reads only
modelDescription.xml, so it works on any tool's FMU (FMI 2.0, also 3.0),
whatever platforms its binaries are for. A file that is no FMU is one line
and exit status 1.
"""

from __future__ import annotations

import argparse

NAME = "info"
HELP = "list an FMU's variables (parameters first) with causality, type, unit, start and description"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FMU", help="FMU files")


def run(args: argparse.Namespace) -> int:
    from ..cosim.fmu_info import format_info, read_fmu_summary

    summaries = [read_fmu_summary(path) for path in args.files]  # every file is checked before printing
    print("\n\n".join(format_info(summary) for summary in summaries))
    return 0

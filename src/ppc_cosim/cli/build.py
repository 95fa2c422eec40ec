"""``ppc-cosim build [--out DIR] [--robot URDF] [--portable] [NAMES...]``."""

from __future__ import annotations

import argparse

from ..models.robots import PAPER_URDF

NAME = "build"
HELP = "build every FMU (or the named ones) into a folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="fmus", metavar="DIR", help="output folder (default: fmus)")
    parser.add_argument("--robot", default=str(PAPER_URDF), help="URDF robot description to embed")
    parser.add_argument(
        "--portable",
        action="store_true",
        help="vendor what the FMUs import (numpy, pin and its libraries) into each FMU, so that a host"
        " needs only CPython 3.11 (each FMU then holds about 44 MB)",
    )
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")


def run(args: argparse.Namespace) -> int:
    from ..cosim.build import build_fmus

    for path in build_fmus(args.out, robot_urdf=args.robot, names=args.names or None, portable=args.portable):
        print(path)
    return 0

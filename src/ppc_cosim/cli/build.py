"""``ppc-cosim build [--out DIR] [--robot URDF] [NAMES...]``."""

from __future__ import annotations

import argparse

from ..models.robots import PAPER_URDF

NAME = "build"
HELP = "build every FMU (or the named ones) into a folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    parser.add_argument("--robot", default=str(PAPER_URDF), help="URDF robot description to embed")
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")


def run(args: argparse.Namespace) -> int:
    from ..cosim.build import build_fmus

    for path in build_fmus(args.out, robot_urdf=args.robot, names=args.names or None):
        print(path)
    return 0

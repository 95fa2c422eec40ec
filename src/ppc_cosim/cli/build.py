"""``ppc-cosim build [--fmi 2|3] [--out DIR] [--robot URDF] [--portable] [NAMES...]``."""

from __future__ import annotations

import argparse

from ..errors import PpcCosimError
from ..models.robots import PAPER_URDF

NAME = "build"
HELP = "build every FMU (or the named ones) into a folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--fmi",
        default="2",
        help="FMI version of the FMUs: 2 (FMI 2.0, pythonfmu) or 3 (FMI 3.0, pythonfmu3; docs/fmi3.md)",
    )
    parser.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (default: fmus, or fmus3 with --fmi 3)"
    )
    parser.add_argument("--robot", default=str(PAPER_URDF), help="URDF robot description to embed")
    parser.add_argument(
        "--portable",
        action="store_true",
        help="vendor what the FMUs import (numpy, pin and its libraries) into each FMU, so that a host"
        " needs only CPython 3.11 (each FMU then holds about 44 MB)",
    )
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")


def run(args: argparse.Namespace) -> int:
    from ..cosim.build import DEFAULT_OUT, build_fmus

    version = {"2": "2.0", "3": "3.0"}.get(args.fmi)
    if version is None:
        raise PpcCosimError(f"--fmi {args.fmi!r}: expected 2 (FMI 2.0) or 3 (FMI 3.0)")
    out = args.out or DEFAULT_OUT[version]
    names = args.names or None
    if version == "3.0":
        if args.portable:
            raise PpcCosimError("--portable is for FMI 2.0 FMUs only; drop it or use --fmi 2")
        from ..cosim.build_fmi3 import build_fmi3_fmus

        paths = build_fmi3_fmus(out, robot_urdf=args.robot, names=names)
    else:
        paths = build_fmus(out, robot_urdf=args.robot, names=names, portable=args.portable)
    for path in paths:
        print(path)
    return 0

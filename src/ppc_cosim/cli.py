"""The ``ppc-cosim`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .errors import PpcCosimError

__all__ = ["main"]


def _cmd_build(args: argparse.Namespace) -> int:
    from .build import build_fmus

    paths = build_fmus(args.out, robot_urdf=args.robot, names=args.names or None)
    for path in paths:
        print(path)
    return 0


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from .robots import PAPER_URDF

    parser = argparse.ArgumentParser(
        prog="ppc-cosim",
        description="Prescribed-performance robot control as FMI 2.0 co-simulation FMUs.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    build = sub.add_parser("build", help="build every FMU into a folder", description="Build the FMUs.")
    build.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    build.add_argument("--robot", default=str(PAPER_URDF), help="URDF robot description to embed")
    build.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    build.set_defaults(func=_cmd_build)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: run one subcommand; package errors print one line and exit 1."""
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except PpcCosimError as exc:
        print(f"ppc-cosim {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"ppc-cosim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

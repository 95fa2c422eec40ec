"""The ``ppc-cosim`` command line.

Every module of this package not named with a leading underscore is one subcommand: it defines ``NAME``
(the subcommand), ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. :func:`make_parser` discovers them, so adding a
subcommand touches no shared file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import PpcCosimError

__all__ = ["main", "make_parser"]


def make_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser with every subcommand, or with only ``command`` if that names one (then only
    its module is imported: ``ppc-cosim run`` does not import what the other subcommands need)."""
    parser = argparse.ArgumentParser(
        prog="ppc-cosim",
        description="Prescribed-performance robot control as FMI 2.0 co-simulation FMUs.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    names = sorted(info.name for info in pkgutil.iter_modules(__path__) if not info.name.startswith("_"))
    wanted = None if command is None else command.replace("-", "_")
    for name in [wanted] if wanted in names else names:
        module = importlib.import_module(f"{__name__}.{name}")
        if name == wanted and command != module.NAME:  # a module named unlike its subcommand: all of them
            return make_parser()
        command_parser = sub.add_parser(module.NAME, help=module.HELP, description=module.__doc__)
        module.add_arguments(command_parser)
        command_parser.set_defaults(func=module.run)
    return parser


SIGPIPE_STATUS = 141
"""The exit status of a command whose standard output was closed (128 + SIGPIPE, as a shell reports it)."""


def _stdout_closed() -> bool:
    """True if the reader of standard output has gone (a pipe into ``head`` that has ended)."""
    import select

    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll (Windows), stdout not a real file
        return False


def _end_quietly() -> int:
    """Point standard output at /dev/null (so the interpreter's final flush cannot fail) and give 141."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return SIGPIPE_STATUS


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (its first word that is not an option), if any."""
    return next((word for word in argv if not word.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; a package error prints one line and exits 1, Ctrl-C exits 130, a closed
    standard output (``ppc-cosim compare ... | head``) ends quietly with 141."""
    words = sys.argv[1:] if argv is None else list(argv)
    parser = make_parser(_command(words))
    args = parser.parse_args(words)
    args.argv = words  # for provenance.toml
    try:
        return int(args.func(args) or 0)
    except PpcCosimError as exc:
        print(f"ppc-cosim {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"ppc-cosim {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _stdout_closed():
            raise
        return _end_quietly()

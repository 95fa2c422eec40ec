"""Options shared by several subcommands: start-value overrides, deprecated spellings, export targets.

The flag names are the same in every subcommand (docs/scenarios.md, "Command-line options"):
``--out DIR`` is always a folder, ``--file FILE`` a file, ``--workers N`` the parallel processes,
``--run NAME`` one run of a scenario. An older spelling still works as a deprecated alias: it
prints one line on stderr and does what the new one does.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..cosim.plotting import FigureOptions

__all__ = ["add_deprecated_alias", "add_start_options", "export_file", "start_settings"]


class _DeprecatedAlias(argparse.Action):
    """An old option spelling: a one-line note on stderr, then the new option's effect."""

    def __init__(self, option_strings: list[str], dest: str, new: str, **kwargs: Any) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: str | Sequence[Any] | None,
        option_string: str | None = None,
    ) -> None:
        print(f"{parser.prog}: {option_string} is deprecated; use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)


def add_deprecated_alias(
    parser: argparse.ArgumentParser | Any, old: str, new: str, dest: str, flag: bool = False, **kwargs: Any
) -> None:
    """``old`` as a hidden alias of the option ``new`` (whose value goes to ``dest``); ``flag``: it
    takes no value (a store_true option); ``kwargs`` (type, metavar) as the new option's."""
    if flag:
        kwargs.update(nargs=0, const=True)
    parser.add_argument(
        old, action=_DeprecatedAlias, new=new, dest=dest, default=argparse.SUPPRESS, help=argparse.SUPPRESS,
        **kwargs,
    )  # fmt: skip


def add_start_options(parser: argparse.ArgumentParser) -> None:
    """--set (repeatable) and --step: start values and the communication step without editing TOML."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="[RUN.]INSTANCE.VAR=VALUE",
        help="start value, checked like one in the file (repeatable): INSTANCE.VAR in every run, "
        "RUN.INSTANCE.VAR in that run; VALUE a number, true/false, a word, or a,b,c for a vector",
    )
    parser.add_argument(
        "--step", type=float, metavar="SECONDS", help="communication step in s, overriding the scenario's"
    )


def start_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of Scenario.with_options for --set and --step."""
    return {"step": args.step, "overrides": tuple(args.set)}


def export_file(args: argparse.Namespace, default: Path, suffix: str) -> Path:
    """The file an export writes: --file, else --out DIR / the default name (default: the default's
    folder). ``--out X<suffix>``, the old spelling of --file, still names the file (with a note)."""
    from ..errors import PpcCosimError

    out = getattr(args, "out", None)
    if args.file and out:
        raise PpcCosimError(f"--out {out} and --file {args.file}: expected one of them (a folder or a file)")
    if args.file:
        return Path(args.file)
    if out and out.endswith(suffix):
        print(
            f"ppc-cosim {args.command}: --out {out}: a file name after --out is deprecated"
            f" (--out is a folder); use --file {out}",
            file=sys.stderr,
        )
        return Path(out)
    return Path(out) / default.name if out else default


def add_figure_options(parser: argparse.ArgumentParser) -> None:
    """--figure-format and --dpi: how a command that draws figures writes them."""
    from ..cosim.plotting import DEFAULT_DPI, FIGURE_FORMATS

    parser.add_argument(
        "--figure-format",
        default="png",
        metavar="LIST",
        help=f"comma-separated figure formats among {','.join(FIGURE_FORMATS)} (default: png)",
    )
    parser.add_argument(
        "--dpi", type=int, default=DEFAULT_DPI, help=f"PNG resolution, dots per inch (default: {DEFAULT_DPI})"
    )


def figure_options(args: argparse.Namespace) -> FigureOptions:
    """The FigureOptions of --figure-format and --dpi (one-line PpcCosimError if bad)."""
    from ..cosim.plotting import FigureOptions

    return FigureOptions.parse(getattr(args, "figure_format", None), getattr(args, "dpi", None))

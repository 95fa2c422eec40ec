"""``ppc-cosim init DIR``: copy the example scenarios into DIR, to edit and run with ``ppc-cosim run``.

Copies every scenario the package ships (paper.toml, paper_rk4.toml,
robustness.toml: the files of the repository's scenarios/) into DIR, creating
it if needed. Nothing is overwritten: if one of the files exists in DIR,
nothing is copied. The scenarios name their FMUs ``../fmus/X.fmu``, relative
to the scenario file, so ``ppc-cosim init scenarios`` gives the repository's
layout: ./scenarios beside ./fmus, the folder that ``ppc-cosim paper`` builds
the FMUs into (or ``ppc-cosim build --out fmus``).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from ..errors import PpcCosimError

NAME = "init"
HELP = "copy the example scenarios into a folder, to edit and run"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "folder", metavar="DIR", help="folder to copy the scenarios into (created if missing)"
    )


def example_scenarios() -> list[Path]:
    """The scenario files the package ships, by name."""
    from .paper import scenarios_dir

    return sorted(scenarios_dir().glob("*.toml"))


def copy_scenarios(sources: list[Path], folder: Path) -> list[Path]:
    """Copy ``sources`` into ``folder``; refuse (copying nothing) if ``folder`` holds one of their names."""
    if folder.exists() and not folder.is_dir():
        raise PpcCosimError(f"{folder} is a file; expected a folder to copy the scenarios into")
    targets = [folder / source.name for source in sources]
    existing = [str(target) for target in targets if target.exists()]
    if existing:
        verb, them = ("exists", "it") if len(existing) == 1 else ("exist", "them")
        raise PpcCosimError(
            f"{', '.join(existing)} already {verb}: init overwrites nothing"
            f" (remove {them} or choose another DIR)"
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for source, target in zip(sources, targets, strict=True):
            shutil.copyfile(source, target)
    except OSError as exc:
        raise PpcCosimError(f"cannot copy the scenarios into {folder}: {exc.strerror or exc}") from None
    return targets


def run(args: argparse.Namespace) -> int:
    folder = Path(args.folder)
    copied = copy_scenarios(example_scenarios(), folder)
    fmus = (folder.resolve().parent / "fmus").resolve()
    print(f"copied {', '.join(p.name for p in copied)} into {folder}")
    print(f"their FMUs are {fmus} (build them with: ppc-cosim build --out {fmus})")
    print(f"run one with: ppc-cosim run {folder / copied[0].name}")
    return 0

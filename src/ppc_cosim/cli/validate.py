"""``ppc-cosim validate [FMU...]``: check FMUs against FMI 2.0 or 3.0 and the project's rules.

Runs FMPy's ``validate_fmu`` (XML schema, variable names, ModelStructure,
start values, causality/variability, units) and the project's own checks:
every variable has a description, no input has an ``initial`` attribute,
every Real (FMI 3.0: Float64) has a unit declared in ``UnitDefinitions``,
``ModelStructure`` has ``Outputs`` and ``InitialUnknowns`` (FMI 3.0: every
output is an ``Output`` with dependencies and an ``InitialUnknown``, and
there is one independent variable). Prints the problems per FMU; the exit status is 1 if
any FMU has a problem (or none was found).
"""

from __future__ import annotations

import argparse
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from ..errors import PpcCosimError

NAME = "validate"
HELP = "check FMUs with fmpy's validation and the project's rules (default: every FMU in --fmus DIR)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="*", metavar="FMU", help="FMU files (default: every *.fmu in --fmus)")
    parser.add_argument("--fmus", metavar="DIR", default="fmus", help="FMU folder (default: fmus)")


def problems_of(path: str | Path) -> list[str]:
    """Every problem of one FMU file: fmpy's first, then the project's."""
    from fmpy.validation import validate_fmu

    from ..fmi.model_description import check_model_description
    from ..fmi3.model_description import check_fmi3_description

    path = Path(path)
    if not path.is_file():
        return [f"no such file {path}"]
    try:
        with zipfile.ZipFile(path) as archive:
            xml = archive.read("modelDescription.xml")
    except (zipfile.BadZipFile, KeyError, OSError) as exc:
        return [f"not a readable FMU (a zip file with modelDescription.xml): {exc}"]
    problems = [f"fmpy: {p}" for p in validate_fmu(str(path))]
    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as exc:
        return [*problems, f"modelDescription.xml is not well-formed XML: {exc}"]
    if root.get("fmiVersion", "").startswith("3."):
        return problems + check_fmi3_description(root)
    return problems + check_model_description(root)


def run(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.files] or sorted(Path(args.fmus).glob("*.fmu"))
    if not paths:
        raise PpcCosimError(
            f"no FMU given and none in {args.fmus}: run `ppc-cosim build --out {args.fmus}` first"
        )
    failed = 0
    for path in paths:
        problems = problems_of(path)
        if problems:
            failed += 1
            print(f"{path}: {len(problems)} problem{'s' if len(problems) != 1 else ''}")
            for problem in problems:
                print(f"  - {problem}")
        else:
            print(f"{path}: ok")
    if failed:
        print(f"{failed} of {len(paths)} FMU(s) have problems")
    return 1 if failed else 0

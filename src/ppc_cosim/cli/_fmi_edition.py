"""The ``--fmi 2|3`` option of a command that runs the package's FMUs: their default folder and a
one-line refusal of an FMU of the other edition."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ScenarioError

if TYPE_CHECKING:
    from ..cosim.scenario import Scenario

VERSIONS = {"2": "2.0", "3": "3.0"}
"""--fmi value -> the fmiVersion of the FMUs."""


def add_fmi_option(parser: argparse.ArgumentParser) -> None:
    """--fmi 2 (FMI 2.0, the default) or 3 (FMI 3.0: the FMUs of ``ppc-cosim build --fmi 3``)."""
    parser.add_argument(
        "--fmi",
        choices=sorted(VERSIONS),
        default="2",
        help="FMI edition of the FMUs: 2 (FMI 2.0, default folder fmus) or 3 (FMI 3.0, default folder"
        " fmus3; docs/fmi3.md)",
    )


def default_fmu_folder(fmi: str) -> str:
    """The folder ``ppc-cosim build --fmi FMI`` writes to by default (fmus, fmus3)."""
    from ..cosim.build import DEFAULT_OUT

    return str(DEFAULT_OUT[VERSIONS[fmi]])


def check_edition(scenarios: list[Scenario], fmi: str) -> None:
    """ScenarioError (one line) naming the first FMU of the scenarios that is not of edition ``fmi``."""
    from ..cosim.fmu_loader import fmi_version

    expected = VERSIONS[fmi]
    for fmu in dict.fromkeys(f for s in scenarios for i in s.instances for f in i.fmus):
        found = fmi_version(Path(fmu))
        if found is not None and found != expected:
            raise ScenarioError(
                f"{fmu} is an FMI {found} FMU; expected FMI {expected} (--fmi {fmi}): take the FMUs of"
                f" `ppc-cosim build --fmi {fmi}` (--fmus {default_fmu_folder(fmi)})"
            )

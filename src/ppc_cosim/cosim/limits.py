"""The documented limits on what one command may ask for, checked before anything runs.

Each limit has a default and an environment variable that raises (or lowers) it; a plan beyond one is
refused with one line naming the limit and the variable (docs/scenarios.md, "Limits and what a failure
leaves on disk"):

* ``PPC_COSIM_MAX_STEPS``: communication steps of one run (default 1,000,000, e.g. 1000 s at 1 ms);
  a run keeps 8 bytes per step and metric column in memory and writes about 20 bytes per step and
  recorded column to disk;
* ``PPC_COSIM_MAX_SWEEP_RUNS``: runs of one sweep, points times swept runs (default 100,000);
* ``PPC_COSIM_MAX_FMU_BYTES``: the size of an FMU's files once extracted (default 1 GiB);
* ``PPC_COSIM_MAX_XML_BYTES``: the size of an FMU's modelDescription.xml (default 64 MiB).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import PpcCosimError

__all__ = [
    "LimitError",
    "Limit",
    "MAX_STEPS",
    "MAX_SWEEP_RUNS",
    "MAX_FMU_BYTES",
    "MAX_XML_BYTES",
]


class LimitError(PpcCosimError):
    """A plan beyond one of the documented limits (or a limit's environment variable is not a number)."""


@dataclass(frozen=True)
class Limit:
    """One limit: ``what`` it counts, the environment variable that sets it and its default."""

    what: str
    variable: str
    default: int

    def value(self) -> int:
        """The limit in force: the environment variable's value, else the default."""
        text = os.environ.get(self.variable, "").strip().replace("_", "")
        if not text:
            return self.default
        try:
            value = int(text)
        except ValueError:
            value = -1
        if value < 1:
            raise LimitError(
                f"{self.variable} = {os.environ[self.variable]!r}: expected a whole number >= 1 "
                f"(the limit on {self.what}; default {self.default:,})"
            )
        return value

    def check(self, amount: int, where: str) -> None:
        """Raise LimitError (one line, prefixed ``where``) if ``amount`` is beyond the limit."""
        limit = self.value()
        if amount > limit:
            raise LimitError(
                f"{where}: {amount:,} {self.what} exceed the limit of {limit:,}; "
                f"set {self.variable} to a larger number to allow it"
            )


MAX_STEPS = Limit("steps", "PPC_COSIM_MAX_STEPS", 1_000_000)
"""Communication steps of one run."""

MAX_SWEEP_RUNS = Limit("sweep runs", "PPC_COSIM_MAX_SWEEP_RUNS", 100_000)
"""Runs of one sweep (points times swept runs)."""

MAX_FMU_BYTES = Limit("bytes extracted", "PPC_COSIM_MAX_FMU_BYTES", 1 << 30)
"""The total size of an FMU's files once extracted."""

MAX_XML_BYTES = Limit("bytes of modelDescription.xml", "PPC_COSIM_MAX_XML_BYTES", 64 << 20)
"""The size of an FMU's modelDescription.xml."""

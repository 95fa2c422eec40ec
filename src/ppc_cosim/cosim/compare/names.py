"""Column names as other tools write them, reduced to one comparable form; and name patterns.

A header cell is normalised by: stripping spaces and double quotes; dropping
trailing bracket or parenthesis groups that are annotations rather than an
index (``x [REAL]``, ``x [OUTPUT]``, libcosim's ``q[1] [0 real output]``, a
unit ``v (m/s)`` after a space); and reading a MATLAB-style index ``q(1)`` as
``q[1]``. The normalised name is split into components at ``::`` and at every
``.`` outside brackets: ``model.root.plant.q[1]`` is (model, root, plant, q[1]).
docs/comparing.md gives the rules with examples.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

__all__ = [
    "normalise",
    "components",
    "is_time_name",
    "is_counter_name",
    "instance_hint",
    "Pattern",
]

_INDEX = re.compile(r"^\s*\d+(\s*,\s*\d+)*\s*$")
_TRAILING_BRACKET = re.compile(r"\s*\[([^\[\]]*)\]$")
_TRAILING_UNIT = re.compile(r"\s+\(([^()]*)\)$")
_MATLAB_INDEX = re.compile(r"\((\s*\d+(?:\s*,\s*\d+)*\s*)\)$")
_TIME_NAMES = frozenset({"time", "t", "times", "simulation time", "simtime", "sim_time", "time_s"})
_COUNTER_NAMES = frozenset({"stepcount", "step_count", "step", "stepnumber", "step_number", "iterations"})
_LIBCOSIM_STAMP = re.compile(r"_\d{8}_\d{6}_\d{6}$")
"""libcosim's file observer names a file ``<instance>_%Y%m%d_%H%M%S_%f.csv`` unless told otherwise."""


def normalise(raw: str) -> str:
    """The comparable form of a header cell: annotations dropped, index as ``[i]``."""
    name = raw.strip().strip('"').strip()
    while True:
        bracket = _TRAILING_BRACKET.search(name)
        if bracket and not _INDEX.match(bracket.group(1)) and bracket.start() > 0:
            name = name[: bracket.start()].rstrip()
            continue
        unit = _TRAILING_UNIT.search(name)
        if unit and unit.start() > 0:
            name = name[: unit.start()].rstrip()
            continue
        break
    index = _MATLAB_INDEX.search(name)
    if index and index.start() > 0:
        name = f"{name[: index.start()]}[{index.group(1).replace(' ', '')}]"
    return name


def components(name: str) -> tuple[str, ...]:
    """A normalised name split at ``::`` and at dots outside brackets."""
    parts: list[str] = []
    for piece in name.split("::"):
        depth, start = 0, 0
        for i, char in enumerate(piece):
            if char == "[":
                depth += 1
            elif char == "]":
                depth = max(0, depth - 1)
            elif char == "." and depth == 0:
                parts.append(piece[start:i])
                start = i + 1
        parts.append(piece[start:])
    return tuple(part.strip() for part in parts if part.strip())


def is_time_name(name: str) -> bool:
    """True for a time column's header: ``time``, ``Time``, ``t``, ``Time [s]``, ``time (s)``, ..."""
    return normalise(name).strip().lower() in _TIME_NAMES


def is_counter_name(name: str) -> bool:
    """True for a step counter (libcosim's ``StepCount``, Ecos' ``iterations``): bookkeeping, not a signal."""
    return normalise(name).strip().lower() in _COUNTER_NAMES


def instance_hint(stem: str) -> str:
    """The instance a per-instance file is named after: ``plant_20240101_120000_000001`` -> ``plant``."""
    return _LIBCOSIM_STAMP.sub("", stem)


class Pattern:
    """A name pattern where ``*`` stands for any text and ``?`` for one character; all else is literal.

    Unlike :mod:`fnmatch`, brackets are literal, so ``plant.q[1]`` means that name.
    """

    def __init__(self, text: str) -> None:
        self.text = text
        pieces = []
        for char in text:
            if char == "*":
                pieces.append("(.*)")
            elif char == "?":
                pieces.append("(.)")
            else:
                pieces.append(re.escape(char))
        self._regex = re.compile("".join(pieces) + r"\Z", re.DOTALL)
        self.wildcards = text.count("*") + text.count("?")

    def match(self, name: str) -> tuple[str, ...] | None:
        """The texts the wildcards stand for, or None if ``name`` does not match as a whole."""
        found = self._regex.match(name)
        return found.groups() if found else None

    def substitute(self, template: str, name: str) -> str | None:
        """``template`` with its wildcards replaced, in order, by what they stand for in ``name``."""
        groups = self.match(name)
        if groups is None:
            return None
        result, k = [], 0
        for char in template:
            if char in "*?" and k < len(groups):
                result.append(groups[k])
                k += 1
            else:
                result.append(char)
        return "".join(result)

    def __repr__(self) -> str:
        return f"Pattern({self.text!r})"


def any_match(patterns: Iterable[Pattern], name: str) -> bool:
    """True if ``name`` matches one of ``patterns``."""
    return any(p.match(name) is not None for p in patterns)

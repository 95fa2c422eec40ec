"""Readable axis labels for run-CSV columns: ``plant.q[1]`` -> "joint 1 angle q1 (rad)".

One table, :data:`LABELS`, of the FMU variables the figures draw (their meaning and unit as
docs/fmu-interface.md gives them); a column of another variable keeps its own name.
"""

from __future__ import annotations

import re

__all__ = ["LABELS", "column_label", "variable_label"]

LABELS: dict[str, tuple[str, str, str]] = {
    "q": ("joint {i} angle", "q{i}", "rad"),
    "dq": ("joint {i} velocity", "dq{i}", "rad/s"),
    "q_ref": ("joint {i} reference angle", "q_ref{i}", "rad"),
    "dq_ref": ("joint {i} reference velocity", "dq_ref{i}", "rad/s"),
    "ddq_ref": ("joint {i} reference acceleration", "ddq_ref{i}", "rad/s^2"),
    "tau": ("joint {i} torque", "tau{i}", "N m"),
    "e": ("joint {i} error", "e{i} = q{i} - q_ref{i}", "rad"),
    "|e|": ("joint {i} error", "|e{i}|", "rad"),
    "ee": ("end-effector position", "{axis}", "m"),
    "ee_ref": ("reference end-effector position", "{axis}_ref", "m"),
    "ee_error": ("end-effector error", "{axis}_ref - {axis}", "m"),
    "psi": ("prescribed bound", "psi{i}", "rad"),
    "phi": ("adaptive gain", "phi{i}", "1"),
    "time": ("time", "t", "s"),
}
"""{variable: (meaning, symbol, unit)}; ``{i}`` is the element's index, ``{axis}`` x, y or z for it."""

_COLUMN = re.compile(r"(?:[^.]+\.)?(?P<name>[^.\[]+)(?:\[(?P<index>\d+)\])?")


def variable_label(variable: str, index: int | None = None) -> str:
    """ "meaning symbol (unit)" of ``variable`` (element ``index``, from 1); the name if not in LABELS."""
    if variable not in LABELS:
        return variable if index is None else f"{variable}[{index}]"
    meaning, symbol, unit = LABELS[variable]
    i = "" if index is None else str(index)
    axis = "xyz"[index - 1] if index is not None and 1 <= index <= 3 else i
    text = f"{meaning} {symbol}".format(i=i, axis=axis).replace("  ", " ").strip()
    return f"{text} ({unit})"


def column_label(column: str) -> str:
    """The label of a run-CSV column ``instance.variable[i]`` (or ``time``); the column if unknown."""
    match = _COLUMN.fullmatch(column)
    if match is None or match["name"] not in LABELS:
        return column
    index = int(match["index"]) if match["index"] else None
    return variable_label(match["name"], index)

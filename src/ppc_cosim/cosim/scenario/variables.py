"""A scenario's names and values against an FMU's scalar variables.

The checks shared by the runs (:mod:`.resolve`) and the sweep
(:mod:`.sweep_plan`): what scalars a name means (a vector base name means
``name[1..n]``), whether a variable takes a start value, whether a value
fits its type, and one value per element (or one for all). Each raises a
:class:`~ppc_cosim.errors.ScenarioError` through the file's
:class:`~.file_reader.FileReader`.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any

from ..fmu_loader import FmuInfo, FmuVariable, read_fmu_description
from .file_reader import FileReader, describe, is_finite_number

__all__ = [
    "ModelDescriptions",
    "expand",
    "causality",
    "check_takes_start",
    "typed_value",
    "per_element",
    "FMI_INTEGER_MIN",
    "FMI_INTEGER_MAX",
]

_ELEMENT = re.compile(r"(.*)\[(\d+)\]")
FMI_INTEGER_MIN, FMI_INTEGER_MAX = -(2**31), 2**31 - 1
"""The range of fmi2Integer (a C int of 32 bits)."""
_PYTHON_TYPES = {
    "Real": ((int, float), "a number"),
    "Integer": ((int,), "an integer"),
    "Enumeration": ((int,), "an integer (enumeration)"),
    "Boolean": ((bool,), "a boolean"),
    "String": ((str,), "a string"),
}


class ModelDescriptions:
    """The model descriptions read so far, by FMU path (each file is read once)."""

    def __init__(self) -> None:
        self._infos: dict[Path, FmuInfo] = {}

    def read(self, path: Path) -> FmuInfo:
        """The model description of the FMU at ``path`` (FMUFileError if the file is unusable)."""
        if path not in self._infos:
            self._infos[path] = read_fmu_description(path)
        return self._infos[path]


def _base_names(info: FmuInfo) -> list[str]:
    """The variable names with vector elements ``name[i]`` folded into ``name``, in FMU order."""
    names = []
    for v in info.variables:
        match = _ELEMENT.fullmatch(v.name)
        base = match.group(1) if match else v.name
        if base not in names:
            names.append(base)
    return names


def expand(f: FileReader, info: FmuInfo, variable: str, key: str, instance: str) -> list[FmuVariable]:
    """The scalars a name means: itself, or name[1..n] for a vector base name."""
    by_name = info.by_name()
    if variable in by_name:
        return [by_name[variable]]
    pattern = re.compile(rf"{re.escape(variable)}\[(\d+)\]")
    elements = sorted(
        ((int(m.group(1)), v) for v in info.variables if (m := pattern.fullmatch(v.name))), key=lambda p: p[0]
    )
    if elements:
        return [v for _, v in elements]
    hint = difflib.get_close_matches(variable, _base_names(info) + list(by_name), n=3)
    suggestion = f" (close: {', '.join(hint)})" if hint else ""
    raise f.error(
        key,
        f"{instance}.{variable}: no variable {variable!r} in {info.path.name}{suggestion}",
        f"a variable of {info.model_identifier}",
    )


def causality(var: FmuVariable) -> str:
    """``a constant``, ``an input``, ``a parameter``, ... for messages."""
    if var.variability == "constant":
        return "a constant"
    article = "an" if var.causality[0] in "aeiou" else "a"
    return f"{article} {var.causality}"


def check_takes_start(f: FileReader, key: str, instance: str, var: FmuVariable) -> None:
    """Refuse a variable that takes no start value (only non-constant parameters and inputs do)."""
    if var.causality not in ("parameter", "input") or var.variability == "constant":
        raise f.error(
            key,
            f"{instance}.{var.name} is {causality(var)}",
            "a parameter or an input (only those take start values)",
        )


def typed_value(f: FileReader, key: str, instance: str, var: FmuVariable, value: Any) -> Any:
    """``value`` if it fits the variable's type and range: a finite float for a Real, an integer of 32
    bits (fmi2Integer) for an Integer or Enumeration, a string without NUL (a C string) for a String;
    a boolean is no number."""
    types, text = _PYTHON_TYPES.get(var.type, ((), var.type))
    ok = isinstance(value, types) and (var.type == "Boolean" or not isinstance(value, bool))
    if not ok:
        raise f.error(key, f"{instance}.{var.name} is {var.type}, the value is {describe(value)}", text)
    problem = _out_of_range(var.type, value)
    if problem:
        raise f.error(key, f"{instance}.{var.name} is {var.type}, the value is {describe(value)}", problem)
    return float(value) if var.type == "Real" else value


def _out_of_range(kind: str, value: Any) -> str:
    """What a value of the FMI type ``kind`` should be, if ``value`` is out of its range ("" if in)."""
    if kind == "Real" and not is_finite_number(value):
        return "a finite number"
    if kind in ("Integer", "Enumeration") and not FMI_INTEGER_MIN <= value <= FMI_INTEGER_MAX:
        return f"an integer from {FMI_INTEGER_MIN} to {FMI_INTEGER_MAX} (fmi2Integer has 32 bits)"
    if kind == "String" and "\0" in value:
        return "a string without NUL characters (FMI passes C strings)"
    return ""


def per_element(f: FileReader, key: str, value: Any, count: int, name: str) -> tuple[Any, ...]:
    """One value per element of ``name`` (``count`` of them): the tuple ``value``, or it repeated."""
    values = value if isinstance(value, tuple) else (value,) * count
    if len(values) != count:
        raise f.error(
            key,
            f"{len(values)} value(s) for {count} element(s) of {name}",
            f"{count} values (or one for all)",
        )
    return values

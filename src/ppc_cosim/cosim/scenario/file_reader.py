"""Typed reading of a scenario file's TOML values, with one-line errors.

A :class:`FileReader` belongs to one file: each reader checks one value and
returns it, or raises a :class:`~ppc_cosim.errors.ScenarioError` whose
message is ``file: key: problem; expected what`` (:meth:`FileReader.error`,
also used by the later checks against the FMUs).
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

from ...errors import ScenarioError

__all__ = ["FileReader", "describe"]


def describe(value: Any) -> str:
    """A short description of a TOML value for messages."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}" if value else "an empty string"
    if isinstance(value, list):
        return f"a list of {len(value)} item(s)"
    if isinstance(value, dict):
        return "a table"
    return f"a {type(value).__name__}"


class FileReader:
    """The typed readers of one scenario file: every message starts with the file name and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, key: str, problem: str, expected: str) -> ScenarioError:
        """The error ``path: key: problem; expected what`` (to raise)."""
        return ScenarioError(f"{self.path}: {key}: {problem}; expected {expected}")

    def keys(self, table: dict, allowed: tuple[str, ...], where: str) -> None:
        """Refuse a key of ``table`` not in ``allowed`` (suggesting the closest); ``where`` prefixes it."""
        for key in table:
            if key not in allowed:
                hint = difflib.get_close_matches(key, allowed, n=1)
                extra = f" (did you mean {hint[0]!r}?)" if hint else ""
                raise self.error(
                    f"{where}{key}" if where else key,
                    f"unknown key{extra}",
                    f"one of {', '.join(allowed)}",
                )

    def table(self, value: Any, key: str) -> dict:
        """``value``, a TOML table."""
        if not isinstance(value, dict):
            raise self.error(key, f"is {describe(value)}", "a table")
        return value

    def string(self, value: Any, key: str) -> str:
        """``value``, a non-empty string."""
        if not isinstance(value, str) or not value:
            raise self.error(key, f"is {describe(value)}", "a non-empty string")
        return value

    def number(self, value: Any, key: str) -> float:
        """``value``, a finite number (not a boolean), as a float."""
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.error(key, f"is {describe(value)}", "a finite number")
        return float(value)

    def numbers(self, value: Any, key: str, size: int | None = None) -> tuple[float, ...]:
        """``value``, a non-empty list of finite numbers (of ``size`` items if given)."""
        if not isinstance(value, list) or not value or (size is not None and len(value) != size):
            count = f"a list of {size} numbers" if size else "a non-empty list of numbers"
            raise self.error(key, f"is {describe(value)}", count)
        return tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(value))

    def strings(self, value: Any, key: str, allow_empty: bool = False) -> tuple[str, ...]:
        """``value``, a list of non-empty strings (non-empty unless ``allow_empty``)."""
        if not isinstance(value, list) or (not value and not allow_empty):
            raise self.error(key, f"is {describe(value)}", "a list of strings")
        return tuple(self.string(v, f"{key}[{i}]") for i, v in enumerate(value))

    def integer(self, value: Any, key: str, minimum: int) -> int:
        """``value``, an integer (not a boolean) >= ``minimum``."""
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.error(key, f"is {describe(value)}", f"an integer >= {minimum}")
        return value

    def choice(self, value: Any, key: str, allowed: tuple[str, ...]) -> str:
        """``value``, one of the strings ``allowed``."""
        if value not in allowed:
            raise self.error(key, f"is {describe(value)}", f"one of {', '.join(map(repr, allowed))}")
        return value

    def instance(self, name: str, key: str, names: list[str]) -> str:
        """``name``, one of the scenario's instance ``names``."""
        if name not in names:
            raise self.error(key, f"unknown instance {name!r}", f"one of {', '.join(names)}")
        return name

    def target(self, text: str, key: str, names: list[str]) -> tuple[str, str]:
        """(instance, variable) of ``'instance.variable'``; the instance one of ``names``."""
        instance, dot, variable = text.partition(".")
        if not dot or not variable:
            raise self.error(key, f"{text!r} has no variable", "'instance.variable', e.g. 'plant.q'")
        return self.instance(instance, key, names), variable

"""Typed reading of a scenario file's TOML values, with one-line errors.

A :class:`FileReader` belongs to one file: each reader checks one value and
returns it, or raises a :class:`~ppc_cosim.errors.ScenarioError` whose
message is ``file: key: problem; expected what`` (:meth:`FileReader.error`,
also used by the later checks against the FMUs).

A value that becomes a file name (the scenario's name, a run's name) must be a
*plain name* (:data:`PLAIN_NAME_RULE`); every text check is a full match.
"""

from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Any

from ...errors import ScenarioError

__all__ = [
    "PLAIN_NAME_RULE",
    "FileReader",
    "describe",
    "is_finite_number",
    "is_plain_name",
    "one_line",
    "shorten",
]

_PLAIN_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}")
PLAIN_NAME_RULE = (
    "a plain name: 1 to 100 of the characters A-Z a-z 0-9 _ . + -, "
    "starting with a letter, a digit or _, without '..'"
)
"""What a value that becomes a file name may be (no path separator, no leading dot, no control character)."""
_SHORT = 60
"""Characters of a value kept in a message."""


def is_plain_name(text: str) -> bool:
    """Whether ``text`` is a plain name (:data:`PLAIN_NAME_RULE`), safe as a file name in any folder."""
    return _PLAIN_NAME.fullmatch(text) is not None and ".." not in text


def shorten(text: str) -> str:
    """``repr(text)``, cut to about 60 characters (with its length) for a message."""
    if len(text) <= _SHORT:
        return repr(text)
    return f"{text[:_SHORT]!r}... ({len(text)} characters)"


def describe(value: Any) -> str:
    """A short description of a TOML value for messages."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int) and abs(value) >= 10**_SHORT:
        return f"an integer of {len(str(abs(value)))} digits"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {shorten(value)}" if value else "an empty string"
    if isinstance(value, list):
        return f"a list of {len(value)} item(s)"
    if isinstance(value, dict):
        return "a table"
    return f"a {type(value).__name__}"


def one_line(text: str) -> str:
    """``text`` with its non-printable characters escaped (a newline as \\n): one line of a message."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _key_text(key: str) -> str:
    """A key for a message: one line, cut to about 120 characters."""
    text = one_line(key)
    return text if len(text) <= 2 * _SHORT else f"{text[: 2 * _SHORT]}..."


def is_finite_number(value: Any) -> bool:
    """Whether ``value`` is an int or float (not a boolean) with a finite float value."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond the float range
        return False


class FileReader:
    """The typed readers of one scenario file: every message starts with the file name and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, key: str, problem: str, expected: str) -> ScenarioError:
        """The error ``path: key: problem; expected what`` (to raise); one line, whatever the key holds."""
        where = f"{one_line(str(self.path))}: {_key_text(key)}"
        return ScenarioError(f"{where}: {one_line(problem)}; expected {one_line(expected)}")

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
        if not is_finite_number(value):
            raise self.error(key, f"is {describe(value)}", "a finite number")
        return float(value)

    def plain_name(self, value: Any, key: str, what: str = "") -> str:
        """``value``, a plain name (:data:`PLAIN_NAME_RULE`); ``what`` says where the name came from."""
        name = self.string(value, key)
        if not is_plain_name(name):
            raise self.error(
                key, f"{what or 'the name'} {shorten(name)} is not a plain name", PLAIN_NAME_RULE
            )
        return name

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
            raise self.error(key, f"unknown instance {shorten(name)}", f"one of {', '.join(names)}")
        return name

    def target(self, text: str, key: str, names: list[str]) -> tuple[str, str]:
        """(instance, variable) of ``'instance.variable'``; the instance one of ``names``."""
        instance, dot, variable = text.partition(".")
        if not dot or not variable:
            raise self.error(key, f"{shorten(text)} has no variable", "'instance.variable', e.g. 'plant.q'")
        return self.instance(instance, key, names), variable

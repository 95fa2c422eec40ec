"""Write scenario tables back as TOML text (the standard library reads TOML but cannot write it).

Used wherever a scenario is derived from another one (tests, benchmarks, commands that write a
runnable scenario): read a shipped file with :func:`tomllib.load`, change the mapping, write it
with :func:`dumps`. ``tomllib.loads(dumps(data)) == data`` for every mapping of strings, booleans,
integers, floats (NaN compares unequal, but is written as ``nan``), arrays and tables.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import PpcCosimError

__all__ = ["dumps"]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(name: str) -> str:
    return name if _BARE_KEY.fullmatch(name) else json.dumps(name, ensure_ascii=False)


def _value(value: Any, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value)
    if isinstance(value, str | Path):
        return json.dumps(str(value), ensure_ascii=False)
    if isinstance(value, Mapping):
        items = ", ".join(f"{_key(k)} = {_value(v, f'{where}.{k}')}" for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    if isinstance(value, Sequence):
        return "[" + ", ".join(_value(v, f"{where}[{i}]") for i, v in enumerate(value)) + "]"
    raise PpcCosimError(f"{where}: cannot write a {type(value).__name__} as TOML")


def _is_table_array(value: Any) -> bool:
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and bool(value)
        and all(isinstance(v, Mapping) for v in value)
    )


def _table(data: Mapping[str, Any], path: tuple[str, ...], lines: list[str]) -> None:
    """Append ``data``'s plain keys, then its sub-tables and arrays of tables, under header ``path``."""
    where = ".".join(path) or "<top>"
    plain = {k: v for k, v in data.items() if not isinstance(v, Mapping) and not _is_table_array(v)}
    for k, v in plain.items():
        lines.append(f"{_key(k)} = {_value(v, f'{where}.{k}')}")
    for k, v in data.items():
        header = ".".join(_key(p) for p in (*path, k))
        if isinstance(v, Mapping):
            lines += ["", f"[{header}]"]
            _table(v, (*path, k), lines)
        elif _is_table_array(v):
            for item in v:
                lines += ["", f"[[{header}]]"]
                _table(item, (*path, k), lines)


def dumps(data: Mapping[str, Any]) -> str:
    """TOML text of ``data`` (top-level keys first, then one ``[table]`` per nested mapping)."""
    lines: list[str] = []
    _table(data, (), lines)
    return "\n".join(lines).lstrip("\n") + "\n"

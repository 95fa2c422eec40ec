"""Rows of doubles as CSV lines, every number exactly as Python's ``repr`` writes it.

``repr`` of a double (the shortest string that reads back as the same double) costs about 0.4 us,
so a 20 s run at 1 ms (20001 rows of 37 values) spends 0.4 s writing its CSV. orjson's compiled
formatter finds the same shortest round-trip digits about twenty times faster, but writes them in
JSON's notation, which differs from ``repr`` in two ways that :func:`format_rows` rewrites:

* a one-digit exponent: orjson ``1.5e-7``, repr ``1.5e-07``;
* some numbers below 1e-4 written positionally: orjson ``0.00001``, repr ``1e-05``.

Rows holding a NaN or an infinity (JSON has no such numbers), and every row when orjson is not
installed, are written with ``repr`` itself. tests/test_csv_numbers.py compares the two on millions
of doubles (random bit patterns, every decade, the boundaries of both notations).
"""

from __future__ import annotations

import re

import numpy as np

try:
    import orjson
except ImportError:  # pragma: no cover - orjson is a dependency; without it repr does the work
    orjson = None  # type: ignore[assignment]

__all__ = ["format_rows", "format_rows_repr"]

_SHORT_EXPONENT = re.compile(rb"e-([1-9])([,\]])")
_POSITIONAL_SMALL = re.compile(rb"0\.0000(0*)([1-9])([0-9]*)")
_FIELD_START = frozenset(b",[")


def format_rows_repr(rows: np.ndarray) -> bytes:
    """The CSV lines of ``rows`` (2-D floats), each number its ``repr``, each line ending in a newline."""
    return ("\n".join(",".join(map(repr, row)) for row in rows.tolist()) + "\n").encode()


def format_rows(rows: np.ndarray) -> bytes:
    """:func:`format_rows_repr`'s bytes, faster (orjson's digits in repr's notation) when every value
    is finite."""
    if orjson is None or not rows.size or not np.isfinite(rows).all():
        return format_rows_repr(rows)
    text = orjson.dumps(np.ascontiguousarray(rows, dtype=np.float64), option=orjson.OPT_SERIALIZE_NUMPY)
    text = _SHORT_EXPONENT.sub(rb"e-0\1\2", text)
    text = _POSITIONAL_SMALL.sub(lambda match: _scientific(match, text), text)
    return text[2:-2].replace(b"],[", b"\n") + b"\n"


def _scientific(match: re.Match[bytes], text: bytes) -> bytes:
    """repr's form of a positional 0.0000ddd (``1.25e-05``); unchanged if the match starts inside a
    number (``10.00002``)."""
    start = match.start()
    before = text[start - 1]
    if before == ord("-"):
        before = text[start - 2]
    if before not in _FIELD_START:
        return match.group(0)
    zeros, first, rest = match.groups()
    mantissa = first + b"." + rest if rest else first
    return mantissa + b"e-%02d" % (5 + len(zeros))

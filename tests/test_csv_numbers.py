"""The fast CSV number formatter against Python's repr (ppc_cosim.cosim.csv_numbers)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ppc_cosim.cosim import csv_numbers
from ppc_cosim.cosim.csv_numbers import format_rows

REFERENCE_RESULTS = Path(__file__).resolve().parent / "reference_results"


def _repr_lines(rows: np.ndarray) -> bytes:
    """The expected text, built here from repr alone (an independent copy of the format)."""
    return b"".join((",".join(repr(float(x)) for x in row) + "\n").encode() for row in rows)


def test_orjson_is_installed() -> None:
    """The dependency behind the fast path is importable (else every test below tests repr against itself)."""
    assert csv_numbers.orjson is not None


def test_random_bit_patterns_match_repr() -> None:
    """A million doubles of random bit patterns (every exponent, subnormals) are written as repr does."""
    rng = np.random.default_rng(20261215)
    rows = rng.integers(0, 2**64, (20000, 50), dtype=np.uint64).view(np.float64)
    rows[~np.isfinite(rows)] = 0.5
    assert format_rows(rows) == _repr_lines(rows)


def test_every_decade_and_digit_count_matches_repr() -> None:
    """Mantissas of 1 to 17 digits in every decade from 1e-323 to 1e308, both signs, match repr."""
    rng = np.random.default_rng(7)
    exponents = np.arange(-323, 309)
    values = []
    for digits in range(1, 18):
        mantissa = rng.integers(10 ** (digits - 1), 10**digits, exponents.size).astype(float)
        with np.errstate(over="ignore", under="ignore"):
            scaled = mantissa * 10.0 ** (exponents - digits + 1).astype(float)
        values.append(scaled)
    rows = np.concatenate(values)
    rows = rows[np.isfinite(rows)]
    rows = np.concatenate([rows, -rows])[: (2 * rows.size // 40) * 40].reshape(-1, 40)
    assert format_rows(rows) == _repr_lines(rows)


@pytest.mark.parametrize("boundary", [1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1.0, 1e15, 1e16, 1e17])
def test_values_around_a_notation_boundary_match_repr(boundary: float) -> None:
    """The 200 doubles either side of a power of ten where a notation may switch match repr."""
    below, above = [boundary], [boundary]
    for _ in range(100):
        below.append(math.nextafter(below[-1], 0.0))
        above.append(math.nextafter(above[-1], math.inf))
    rows = np.array(below + above + [-x for x in below + above]).reshape(-1, 2)
    assert format_rows(rows) == _repr_lines(rows)


def test_special_values_match_repr() -> None:
    """Zeros of both signs, the smallest subnormal, the largest double and short decimals match repr."""
    rows = np.array([[0.0, -0.0, 5e-324, -5e-324, 1.7976931348623157e308, 0.1, 100.0, 1e-05, 2.5e-06]])
    assert format_rows(rows) == _repr_lines(rows)


def test_non_finite_values_are_written_by_repr() -> None:
    """A row with NaN or an infinity is written as repr writes it (nan, inf, -inf)."""
    rows = np.array([[0.001, math.nan], [math.inf, -math.inf]])
    assert format_rows(rows) == b"0.001,nan\ninf,-inf\n"


def test_numbers_read_back_exactly() -> None:
    """Every number written reads back as the same double."""
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((500, 30)) * 10.0 ** rng.integers(-12, 12, (500, 30))
    lines = format_rows(rows).decode().splitlines()
    read = np.array([[float(token) for token in line.split(",")] for line in lines])
    assert np.array_equal(read.view(np.uint64), rows.view(np.uint64))


def test_committed_results_are_reproduced_byte_for_byte() -> None:
    """The rows of the committed reference CSVs, formatted again, give the committed bytes."""
    for path in sorted(REFERENCE_RESULTS.glob("*.csv")):
        _header, body = path.read_bytes().split(b"\n", 1)
        rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        assert format_rows(rows) == body, path.name

"""Tests of ppc_cosim.cosim.toml_writer: scenario mappings survive a write and a read."""

import math
import tomllib
from pathlib import Path

import pytest

from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.errors import PpcCosimError

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.mark.parametrize("name", sorted(p.name for p in SCENARIOS.glob("*.toml")))
def test_shipped_scenarios_round_trip(name):
    """Every shipped scenario, read by tomllib, written and read again, is the same mapping."""
    data = tomllib.loads((SCENARIOS / name).read_text())
    assert tomllib.loads(dumps(data)) == data


def test_odd_keys_strings_and_numbers_round_trip():
    """Quoted keys, escapes, non-ASCII text, infinities, exponents and nested tables survive."""
    data = {
        "name": 'a "quoted" \\ name\nwith é',
        "x.y": 1e-300,
        "big": 10**18,
        "flags": [True, False],
        "inf": math.inf,
        "t": {"inner": {"v": -0.0, "list": [[1, 2], []]}, "inline": [{"a": 1}, {"a": 2}]},
    }
    assert tomllib.loads(dumps(data)) == data


def test_nan_is_written_as_toml_nan():
    """NaN (which compares unequal to itself) is written as TOML's nan."""
    assert math.isnan(tomllib.loads(dumps({"v": math.nan}))["v"])


def test_an_unwritable_value_names_its_key():
    """A value TOML cannot hold gives a one-line error naming where it is."""
    with pytest.raises(PpcCosimError, match=r"^t\.bad: cannot write a object as TOML$"):
        dumps({"t": {"bad": object()}})

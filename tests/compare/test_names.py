"""Normalising column names and name patterns (src/ppc_cosim/cosim/compare/names.py)."""

from __future__ import annotations

import pytest

from ppc_cosim.cosim.compare.names import Pattern, components, instance_hint, is_time_name, normalise


@pytest.mark.parametrize(
    "raw, expected",
    [
        ("plant.q[1]", "plant.q[1]"),
        ('"plant.q[1]"', "plant.q[1]"),
        ("  plant.q[1] ", "plant.q[1]"),
        ("q[1] [0 real output]", "q[1]"),
        ("plant::q[1][REAL]", "plant::q[1]"),
        ("x [OUTPUT]", "x"),
        ("v (m/s)", "v"),
        ("q(2)", "q[2]"),
        ("A[1,2]", "A[1,2]"),
        ("q[1] [REAL] [OUTPUT]", "q[1]"),
    ],
)
def test_normalise(raw, expected):
    """Quotes, spaces and annotation suffixes go; an index stays, a (i) index becomes [i]."""
    assert normalise(raw) == expected


@pytest.mark.parametrize(
    "name, parts",
    [
        ("plant.q[1]", ("plant", "q[1]")),
        ("model.root.plant.q[1]", ("model", "root", "plant", "q[1]")),
        ("plant::q[1]", ("plant", "q[1]")),
        ("q[1]", ("q[1]",)),
        ("body.r[x.y]", ("body", "r[x.y]")),
    ],
)
def test_components(name, parts):
    """Split at :: and at dots outside brackets."""
    assert components(name) == parts


def test_time_names():
    """time, Time, t, Time [s] and time (s) name a time column; timer and step do not."""
    assert all(is_time_name(n) for n in ("time", "Time", "TIME", "t", '"time"', "Time [s]", "time (s)"))
    assert not any(is_time_name(n) for n in ("timer", "step", "plant.time"))


def test_libcosim_time_stamp_leaves_the_instance_name():
    """plant_20240101_120000_000001 (libcosim's %Y%m%d_%H%M%S_%f) -> plant; other names are kept."""
    assert instance_hint("plant_20240101_120000_000001") == "plant"
    assert instance_hint("my_plant") == "my_plant"


def test_patterns_take_brackets_literally_and_carry_wildcards():
    """plant.q[1] matches only itself; q[*] -> plant.q[*] keeps the index."""
    assert Pattern("plant.q[1]").match("plant.q[1]") == ()
    assert Pattern("plant.q[1]").match("plant.q1") is None
    assert Pattern("q[*]").substitute("plant.q[*]", "q[3]") == "plant.q[3]"
    assert Pattern("model.root.*").substitute("*", "model.root.plant.tau[2]") == "plant.tau[2]"
    assert Pattern("x?").match("x12") is None

"""Pairing the compared file's signals with the reference's (src/ppc_cosim/cosim/compare/matching.py)."""

from __future__ import annotations

from ppc_cosim.cosim.compare.matching import match_signals, parse_maps
from ppc_cosim.cosim.compare.names import Pattern


def _names(*names):
    return {n: n for n in names}


def _pairs(matching):
    return {p.other: (p.reference, p.how) for p in matching.pairs}


def test_same_names_and_tails():
    """Same name first; model.root.plant.q[1] and a bare tau[1] find their unique longer or shorter name."""
    ref = _names("plant.q[1]", "plant.q[2]", "controller.tau[1]")
    other = _names("plant.q[2]", "model.root.plant.q[1]", "tau[1]", "extra")
    matching = match_signals(ref, other)
    assert _pairs(matching) == {
        "plant.q[2]": ("plant.q[2]", "same name"),
        "model.root.plant.q[1]": ("plant.q[1]", "tail of the name"),
        "tau[1]": ("controller.tau[1]", "tail of the name"),
    }
    assert matching.only_other == ["extra"] and matching.only_reference == []


def test_a_bare_name_of_two_instances_is_ambiguous_not_guessed():
    """q[1] against plant.q[1] and controller.q[1]: no pair, both candidates reported."""
    matching = match_signals(_names("plant.q[1]", "controller.q[1]"), _names("q[1]"))
    assert matching.pairs == []
    assert matching.ambiguous == {"q[1]": ["controller.q[1]", "plant.q[1]"]}
    assert matching.only_reference == ["plant.q[1]", "controller.q[1]"]


def test_a_file_named_after_an_instance_qualifies_its_bare_names():
    """In plant.csv, q[1] is plant.q[1] even though controller.q[1] exists too."""
    matching = match_signals(_names("plant.q[1]", "controller.q[1]"), _names("q[1]"), hints=("", "plant"))
    assert _pairs(matching) == {"q[1]": ("plant.q[1]", "instance from the file name")}


def test_maps_with_wildcards_rename_before_matching():
    """--map 'x*=plant.q[*]' pairs x1, x2 with plant.q[1], plant.q[2]."""
    ref = _names("plant.q[1]", "plant.q[2]")
    matching = match_signals(ref, _names("x1", "x2"), maps=parse_maps(["x*=plant.q[*]"]))
    assert _pairs(matching) == {"x1": ("plant.q[1]", "--map"), "x2": ("plant.q[2]", "--map")}


def test_signals_pattern_restricts_pairs_and_leftovers():
    """--signals 'plant.*' keeps the plant's pairs and leftovers only."""
    ref = _names("plant.q[1]", "plant.dq[1]", "controller.tau[1]")
    other = _names("plant.q[1]", "controller.tau[1]", "controller.e[1]")
    matching = match_signals(ref, other, selection=[Pattern("plant.*")])
    assert [p.reference for p in matching.pairs] == ["plant.q[1]"]
    assert matching.only_reference == ["plant.dq[1]"] and matching.only_other == []


def test_normalised_headers_that_are_written_differently():
    """A quoted or suffixed header equal after normalising is reported as a normalised-name pair."""
    matching = match_signals({"plant.q[1]": "plant.q[1]"}, {"plant.q[1]": "plant.q[1] [REAL]"})
    assert _pairs(matching) == {"plant.q[1]": ("plant.q[1]", "normalised name")}

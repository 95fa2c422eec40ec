"""Bad input to ``ppc-cosim compare``: exit 1, one line on stderr naming the file (and line), no traceback."""

from __future__ import annotations

import pytest

from .conftest import DATA


def _one_line_error(outcome) -> str:
    assert outcome.code == 1
    assert outcome.err.count("\n") == 1 and "Traceback" not in outcome.err, outcome.err
    assert outcome.err.startswith("ppc-cosim compare: error: ")
    return outcome.err


def _file(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_files_without_a_common_signal(cli, tmp_path):
    """Two files whose signals share no name: the error names both files and says --map."""
    other = _file(tmp_path, "other.csv", "time,x,y\n0,1,2\n1,2,3\n")
    err = _one_line_error(cli("compare", DATA / "ppc_cosim.csv", other))
    assert "no common signal" in err and "ppc_cosim.csv" in err and "other.csv" in err and "--map" in err


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "{path}: empty file"),
        ("time,plant.q[1]\n", "{path}: no data rows"),
        (
            "time,plant.q[1]\n0.0,1.0\n0.001,2.0\n0.002,abc\n0.003,4.0\n",
            "{path}: line 4, column 2 (plant.q[1]): 'abc' is not a number",
        ),
        (
            "time,plant.q[1]\n0.0,1.0\n\n0.001,x\n",
            "{path}: line 4, column 2 (plant.q[1]): 'x' is not a number",
        ),
        ("step,plant.q[1]\n0,1.0\n1,2.0\n", "{path}: no time column in the header (step, plant.q[1])"),
        ("time,plant.q[1]\n0,1\n1,2,3\n", "{path}: not a CSV table: Expected 2 fields in line 3, saw 3"),
        ("time,plant.q[1]\n0.0,1\n0.002,2\n0.001,3\n", "{path}: line 4: time goes backwards"),
    ],
    ids=["empty", "no-rows", "non-numeric", "non-numeric-after-blank", "no-time", "long-row", "backwards"],
)
def test_a_file_that_cannot_be_read(cli, tmp_path, text, words):
    """Empty, header only, a non-numeric cell (its physical line, blank lines counted), no time column,
    a row longer than the header, time going backwards: each named with the file and line."""
    bad = _file(tmp_path, "bad.csv", text)
    assert words.format(path=bad) in _one_line_error(cli("compare", DATA / "ppc_cosim.csv", bad))


def test_a_missing_file(cli, tmp_path):
    """A path that does not exist is named."""
    err = _one_line_error(cli("compare", DATA / "ppc_cosim.csv", tmp_path / "nope.csv"))
    assert "nope.csv: no such file" in err


@pytest.mark.parametrize(
    "options, words",
    [
        (["--atol", "small"], "--atol 'small': 'small' is not a number"),
        (["--rtol", "1.5"], "--rtol '1.5': expected 0 <= rtol < 1"),
        (["--tube-dt", "-1"], "--tube-dt '-1': expected a time >= 0"),
        (["--map", "q[1]"], "--map 'q[1]': expected OLD=NEW"),
        (["--signals", "nothing.*"], "fits --signals nothing.*"),
    ],
)
def test_bad_options(cli, options, words):
    """Malformed --atol, --rtol, --tube-dt, --map, and a --signals that keeps nothing: one line each."""
    err = _one_line_error(cli("compare", DATA / "ppc_cosim.csv", DATA / "omsimulator.csv", *options))
    assert words in err


def test_one_file_or_a_file_and_a_folder(cli):
    """One CSV alone, or files mixed with folders, is refused."""
    assert "expected two or more" in _one_line_error(cli("compare", DATA / "ppc_cosim.csv"))
    assert "not both" in _one_line_error(cli("compare", DATA / "ppc_cosim.csv", DATA))

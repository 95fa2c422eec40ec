"""What ``ppc-cosim compare`` prints and writes: the table, --csv, --figure, several files, folders."""

from __future__ import annotations

import csv

import numpy as np

from .conftest import write_csv

T = np.round(np.arange(0, 1001) * 0.001, 12)


def _pair(tmp_path, offset_after: float = 0.3, offset: float = 0.05):
    """a.csv (reference) and b.csv: plant.x equal, plant.y + offset from offset_after on."""
    y = np.sin(3 * T)
    ref = write_csv(tmp_path / "a.csv", {"time": T, "plant.x": np.cos(T), "plant.y": y})
    shifted = np.where(offset_after <= T, y + offset, y)
    other = write_csv(tmp_path / "b.csv", {"time": T, "plant.x": np.cos(T), "plant.y": shifted})
    return ref, other


def test_the_table_gives_the_max_difference_its_time_and_the_first_time_out(cli, tmp_path):
    """plant.y + 0.05 from 0.3 s: max |b-a| 5.000e-02, first out 0.300, FAIL; plant.x exact, never out, ok."""
    ref, other = _pair(tmp_path)
    outcome = cli("compare", ref, other)
    assert outcome.code == 1
    rows = {line.split()[0]: line.split() for line in outcome.out.splitlines()[-4:-1]}
    assert rows["plant.x"][1:] == ["0.000e+00", "0.000", "0.000e+00", "never", "ok"]
    assert rows["plant.y"][1] == "5.000e-02" and rows["plant.y"][-2:] == ["0.300", "FAIL"]
    assert outcome.out.splitlines()[-1].startswith("summary: 1 of 2 signals within tolerance, 1 outside")


def test_csv_table_holds_every_signal_with_an_independently_computed_maximum(cli, tmp_path):
    """--csv: one row per signal; max_abs_diff and max_rel_diff equal numpy's over the same arrays."""
    ref, other = _pair(tmp_path)
    table = tmp_path / "out" / "table.csv"
    cli("compare", ref, other, "--csv", table)
    with table.open(newline="") as stream:
        rows = {r["signal"]: r for r in csv.DictReader(stream)}
    y = np.sin(3 * T)
    d = np.abs(np.where(T >= 0.3, y + 0.05, y) - y)
    assert float(rows["plant.y"]["max_abs_diff"]) == np.max(d)
    nonzero = y != 0
    assert float(rows["plant.y"]["max_rel_diff"]) == np.max(d[nonzero] / np.abs(y[nonzero]))
    assert float(rows["plant.y"]["first_out_s"]) == 0.3 and rows["plant.y"]["verdict"] == "fail"
    assert rows["plant.x"]["first_out_s"] == "" and rows["plant.x"]["verdict"] == "ok"
    assert rows["plant.y"]["samples"] == "1001" and rows["plant.y"]["match"] == "same name"


def test_figures_for_the_failing_signal_and_on_request_for_every_signal(cli, tmp_path):
    """--figure draws plant.y only (it fails); with --figure-all plant.x as well; PNG files."""
    ref, other = _pair(tmp_path)
    cli("compare", ref, other, "--figure", tmp_path / "fail")
    assert sorted(p.name for p in (tmp_path / "fail").iterdir()) == ["plant.y.png"]
    cli("compare", ref, other, "--figure", tmp_path / "all", "--figure-all")
    drawn = sorted((tmp_path / "all").iterdir())
    assert [p.name for p in drawn] == ["plant.x.png", "plant.y.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in drawn)


def test_figures_in_the_formats_asked_and_a_bad_resolution_refused(cli, tmp_path):
    """--figure-format pdf,svg writes plant.y.pdf and plant.y.svg (no PNG); --dpi 5 is one line, exit 1."""
    ref, other = _pair(tmp_path)
    cli("compare", ref, other, "--figure", tmp_path / "vector", "--figure-format", "pdf,svg")
    drawn = sorted((tmp_path / "vector").iterdir())
    assert [p.name for p in drawn] == ["plant.y.pdf", "plant.y.svg"]
    assert drawn[0].read_bytes()[:5] == b"%PDF-" and b"<svg" in drawn[1].read_bytes()[:1000]
    outcome = cli("compare", ref, other, "--figure", tmp_path / "bad", "--dpi", "5")
    assert outcome.code == 1 and "--dpi 5: expected dots per inch from 10 to 2400" in outcome.err
    assert not (tmp_path / "bad").exists()


def test_three_files_are_each_compared_with_the_first(cli, tmp_path):
    """a b c: b and c against a; exit 1 because b differs, c (a copy of a) agrees."""
    ref, other = _pair(tmp_path)
    same = tmp_path / "c.csv"
    same.write_bytes(ref.read_bytes())
    outcome = cli("compare", ref, other, same)
    assert outcome.code == 1
    assert f"{other} against the reference {ref}" in outcome.out
    assert f"{same} against the reference {ref}" in outcome.out
    assert "overall: 1 of 2 comparisons within tolerance" in outcome.out


def test_failing_only_lists_just_the_failing_signals(cli, tmp_path):
    """--failing-only: plant.y's line is printed, plant.x's is not."""
    ref, other = _pair(tmp_path)
    lines = cli("compare", ref, other, "--failing-only").out.splitlines()
    assert any(line.split()[:1] == ["plant.y"] for line in lines)
    assert not any(line.split()[:1] == ["plant.x"] for line in lines)


def test_two_folders_show_the_summaries_and_compare_runs_of_the_same_name(cli, tmp_path):
    """Folders A and B with run1.csv each (and run2.csv only in B): the summary table, then run1 compared."""
    for folder in ("A", "B"):
        (tmp_path / folder).mkdir()
    ref, other = _pair(tmp_path)
    (tmp_path / "A" / "run1.csv").write_bytes(ref.read_bytes())
    (tmp_path / "B" / "run1.csv").write_bytes(other.read_bytes())
    (tmp_path / "B" / "run2.csv").write_bytes(other.read_bytes())
    outcome = cli("compare", tmp_path / "A", tmp_path / "B", "--metrics", "rms_x,status")
    assert outcome.code == 1
    assert outcome.out.splitlines()[0].split()[:2] == ["run", "metric"]
    assert f"{tmp_path / 'B' / 'run1.csv'} against the reference {tmp_path / 'A' / 'run1.csv'}" in outcome.out
    assert "run2.csv against" not in outcome.out

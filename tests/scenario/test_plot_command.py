"""ppc-cosim plot DIR: the figures of a result folder drawn again from its CSVs (cli/plot.py)."""

from __future__ import annotations

import contextlib
import io
import shutil
from pathlib import Path

import pytest

from ppc_cosim.cli import main

SAMPLES = Path(__file__).resolve().parents[1] / "compare" / "data"


def _plot(*args: object) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["plot", *(str(a) for a in args)])
    return code, out.getvalue(), err.getvalue()


def test_plot_draws_the_paper_folders_figures_again(paper_run, tmp_path):
    """plot of each paper folder writes the same figure files as the paper command drew, byte for byte."""
    out, _, _ = paper_run
    for k, folder in enumerate((out, out / "rk4")):
        again = tmp_path / str(k)
        code, stdout, _ = _plot(folder, "--out", again)
        assert code == 0 and f"into {again}" in stdout
        drawn = sorted(p.name for p in (folder / "figures").iterdir())
        assert sorted(p.name for p in again.iterdir()) == drawn
        for name in drawn:
            assert (again / name).read_bytes() == (folder / "figures" / name).read_bytes(), name


def test_a_folder_without_provenance_or_summary_takes_the_default_roles(paper_run, tmp_path):
    """One paper CSV alone in a folder: plot draws the seven figures with plant, reference, controller."""
    out, _, _ = paper_run
    shutil.copy(out / "SMC.csv", tmp_path / "SMC.csv")
    code, _, err = _plot(tmp_path, "--figure-format", "png")
    assert code == 0, err
    assert len(list((tmp_path / "figures").glob("*.png"))) == 7


@pytest.mark.parametrize(
    ("setup", "expected"),
    [
        ("empty", "no completed run CSV (NAME.csv); expected a folder written by ppc-cosim run or paper"),
        ("missing", "no such result folder"),
        ("foreign", "fmpy.csv: column 'q[1]' is not instance.variable; expected a ppc-cosim run CSV"),
        ("no time", "x.csv: no 'time' column; expected a ppc-cosim run CSV"),
        ("bad format", "--figure-format 'gif': expected a comma-separated list of png, pdf, svg"),
    ],
)
def test_what_plot_cannot_draw_is_one_line(tmp_path, setup, expected):
    """An empty folder, a missing one, FMPy's CSV, a CSV without time, a bad format: exit 1, one line."""
    folder = tmp_path / "results"
    folder.mkdir()
    extra: list[str] = []
    if setup == "missing":
        folder = tmp_path / "nowhere"
    elif setup == "foreign":
        shutil.copy(SAMPLES / "fmpy_Manipulator.csv", folder / "fmpy.csv")
    elif setup == "no time":
        (folder / "x.csv").write_text("a,b\n1,2\n", encoding="utf-8")
    elif setup == "bad format":
        extra = ["--figure-format", "gif"]
    code, stdout, err = _plot(folder, *extra)
    assert code == 1 and stdout == ""
    assert err.count("\n") == 1 and err.startswith("ppc-cosim plot: error: ") and expected in err

"""A quick look does not mislead: a run shorter than the metrics window says so, Table 4 only for the
paper's scenarios, no empty inset, and a file that is no scenario is one line."""

from __future__ import annotations

import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.results import read_run_csv
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.errors import ScenarioError


def _scenario(folder: Path, text: str, paper_table4: bool | None = None) -> Path:
    data = tomllib.loads(text)
    data.pop("paper_table4", None)
    if paper_table4 is not None:
        data = {"paper_table4": paper_table4, **data}
    path = folder / "s.toml"
    path.write_text(dumps(data), encoding="utf-8")
    return path


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["run", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_shipped_paper_scenarios_are_marked_and_the_others_are_not():
    """paper.toml and paper_rk4.toml say paper_table4 = true; fair.toml and robustness.toml do not."""
    folder = Path(__file__).resolve().parents[2] / "scenarios"
    marked = {path.name for path in folder.glob("*.toml") if load_scenario(path).paper_table4}
    assert marked == {"paper.toml", "paper_rk4.toml"}


def test_a_run_before_the_window_says_so_in_one_line(tmp_path, fmu_dir, paper_scenario_text, capsys):
    """A paper scenario stopped at 0.3 s (window 6-20 s) prints one note line and no Table 4 (no paper column,
    no "-" cells of RMS), but the envelope and torque metrics of summary.csv."""
    path = _scenario(
        tmp_path, paper_scenario_text(fmu_dir, ["PPC_STSMC", "SMC"], stop=0.3), paper_table4=True
    )
    code, out, _ = _run(capsys, str(path), "--out", str(tmp_path / "o"))
    assert code == 0
    notes = [line for line in out.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and "end at 0.3 s, before the metrics window 6-20 s ends" in notes[0]
    assert "no Table 4" in notes[0]
    assert "measured/paper" not in out and "1.8896e-04" not in out  # the paper's SMC x figure
    from ppc_cosim.cosim.results import read_summary

    for row in read_summary(tmp_path / "o" / "summary.csv"):
        line = next(line for line in out.splitlines() if line.startswith(row["run"] + " "))
        assert f"{row['max_abs_tau']:.4g}" in line


def test_a_run_into_the_window_reports_the_rms_of_the_covered_part(
    tmp_path, fmu_dir, paper_scenario_text, capsys
):
    """Window 0.2-1 s, stop 0.5 s: the printed RMS is eq. 34 over 0.2-0.5 s, recomputed here from the CSV."""
    text = paper_scenario_text(fmu_dir, "SMC", stop=0.5, window=[0.2, 1.0])
    path = _scenario(tmp_path, text)
    code, out, _ = _run(capsys, str(path), "--out", str(tmp_path / "o"))
    assert code == 0
    assert "the RMS error over 0.2-0.5 s instead" in out
    frame = read_run_csv(tmp_path / "o" / f"{load_scenario(path).name}.csv")
    t = frame["time"].to_numpy()
    rows = (t >= 0.2 - 1e-12) & (t <= 0.5 + 1e-12)
    for i, axis in enumerate("xyz"):
        diff = (
            frame[f"reference.ee_ref[{i + 1}]"].to_numpy()[rows]
            - frame[f"plant.ee[{i + 1}]"].to_numpy()[rows]
        )
        expected = float(np.sqrt(np.mean(diff**2)))
        assert f"{expected:.4g}" in out, axis


@pytest.mark.parametrize("paper_table4", [True, False])
def test_table4_only_for_a_paper_scenario(tmp_path, fmu_dir, paper_scenario_text, capsys, paper_table4):
    """With the window covered, the paper's column appears only when the file says paper_table4 = true."""
    text = paper_scenario_text(fmu_dir, "SMC", stop=0.2, window=[0.1, 0.2], name="SMC")
    path = _scenario(tmp_path, text, paper_table4=paper_table4)
    code, out, _ = _run(capsys, str(path), "--out", str(tmp_path / "o"))
    assert code == 0
    assert "RMS end-effector error over 0.1-0.2 s (paper eq. 34), m" in out
    assert ("measured/paper" in out) is paper_table4
    assert ("1.8896e-04" in out) is paper_table4  # the paper's SMC x figure, Table 4


def test_paper_table4_must_be_a_boolean(tmp_path, fmu_dir, paper_scenario_text):
    """paper_table4 = "yes" is refused in one line naming the key."""
    path = _scenario(tmp_path, paper_scenario_text(fmu_dir, "SMC"))
    path.write_text('paper_table4 = "yes"\n' + path.read_text(encoding="utf-8"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"paper_table4: is the string 'yes'; expected true or false"):
        load_scenario(path)


def test_no_empty_inset_when_the_runs_end_before_the_window(
    tmp_path, fmu_dir, paper_scenario_text, monkeypatch
):
    """run --figures of a 0.3 s run draws the joint-error figures without the zoomed inset (which would start
    at 6 s); with the window start inside the run the inset is there."""
    from matplotlib.figure import Figure

    insets: dict[str, int] = {}
    save = Figure.savefig

    def counting(fig: Figure, path, *args, **kwargs):
        insets[Path(path).name] = sum(len(ax.child_axes) for ax in fig.axes)
        return save(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", counting)
    for window, expected in (([6.0, 20.0], 0), ([0.1, 20.0], 1)):
        text = paper_scenario_text(fmu_dir, "SMC", stop=0.3, window=window)
        path = _scenario(tmp_path, text)
        assert main(["run", str(path), "--out", str(tmp_path / f"o{expected}"), "--figures"]) == 0
        assert [insets[f"joint_error_{j}.png"] for j in (1, 2, 3)] == [expected] * 3


def test_an_fmu_given_as_a_scenario_is_one_line(built_fmus, capsys):
    """ppc-cosim run SMC.fmu exits 1 with one line saying it is an FMU and how to list its variables."""
    path = built_fmus["SMC"]
    code, _, err = _run(capsys, str(path))
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert f"{path} is an FMU, not a TOML scenario" in lines[0] and f"ppc-cosim info {path}" in lines[0]


@pytest.mark.parametrize("kind", ["binary", "zip"])
def test_another_non_toml_file_is_one_line(tmp_path, capsys, kind):
    """Random bytes, or a zip that is no FMU, given as a scenario: exit 1, one line 'not a TOML scenario'."""
    path = tmp_path / "thing.toml"
    if kind == "binary":
        path.write_bytes(bytes(range(128, 256)) * 4)
    else:
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("a.txt", "a")
    code, _, err = _run(capsys, str(path))
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1 and "not a TOML scenario" in lines[0], lines

"""The run figures (cosim/figures.py, plotting.py, figure_labels.py) on made-up runs: the formats, the
resolution, one y-scale per torque row, the log |e| panel, the labels, the inset only when reached."""

from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cosim.figure_labels import column_label
from ppc_cosim.cosim.figures import draw_figures, make_figures
from ppc_cosim.cosim.plotting import FigureOptions, pyplot
from ppc_cosim.cosim.scenario import MetricsSpec
from ppc_cosim.errors import PpcCosimError

SPEC = MetricsSpec(plant="plant", reference="reference", controller="controller")
STEMS = ["joint_error_1", "joint_error_2", "joint_error_3", "ee_tracking_3d", "ee_tracking_axes", "ee_errors"]
STEMS.append("torques")
SVG = "{http://www.w3.org/2000/svg}"


def _run(error: float, torque: float, stop: float = 10.0) -> pd.DataFrame:
    """A run CSV's columns: q = q_ref + error sin(t) (rad), ee likewise (m), tau = torque (j+1) cos(5t)."""
    t = np.linspace(0.0, stop, 201)
    columns: dict[str, np.ndarray] = {"time": t}
    for i in range(1, 4):
        columns[f"reference.q_ref[{i}]"] = 0.1 * i * np.sin(t)
        columns[f"plant.q[{i}]"] = columns[f"reference.q_ref[{i}]"] + error * np.sin(t + i)
        columns[f"reference.ee_ref[{i}]"] = 0.5 + 0.1 * np.cos(t + i)
        columns[f"plant.ee[{i}]"] = columns[f"reference.ee_ref[{i}]"] - error * np.cos(t)
        columns[f"controller.tau[{i}]"] = torque * i * np.cos(5 * t)
    return pd.DataFrame(columns)


RUNS = {"PROPOSED": _run(1e-6, 2.0), "BASELINE": _run(1e-3, 40.0)}


def _figures(runs: dict[str, pd.DataFrame] = RUNS) -> dict:
    return dict(draw_figures(runs, SPEC))


def _close(figures: dict) -> None:
    for fig in figures.values():
        pyplot().close(fig)


def _png_dpi(path: Path) -> tuple[int, int, float]:
    """(width, height, dots per inch) from the PNG's IHDR and pHYs chunks (PNG specification, 11.2, 11.3)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    at = data.index(b"pHYs")
    per_metre, _, unit = struct.unpack(">IIB", data[at + 4 : at + 13])
    assert unit == 1  # the metre
    return width, height, per_metre * 0.0254


def test_each_format_is_written_and_parses(tmp_path):
    """png,pdf,svg writes every figure three times: a PNG signature, a PDF header and trailer, SVG XML."""
    written = make_figures(RUNS, tmp_path, SPEC, FigureOptions.parse("png,pdf,svg"))
    assert sorted(p.name for p in written) == sorted(f"{s}.{f}" for s in STEMS for f in ("png", "pdf", "svg"))
    for stem in STEMS:
        assert (tmp_path / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        pdf = (tmp_path / f"{stem}.pdf").read_bytes()
        assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
        assert ET.parse(tmp_path / f"{stem}.svg").getroot().tag == f"{SVG}svg"


def test_the_torque_svg_has_one_axes_per_panel_and_its_labels_as_text(tmp_path):
    """torques.svg: 3 joints x 2 runs = 6 axes groups, and each row's label once as SVG text."""
    make_figures(RUNS, tmp_path, SPEC, FigureOptions.parse("svg"))
    root = ET.parse(tmp_path / "torques.svg").getroot()
    axes = [g for g in root.iter(f"{SVG}g") if (g.get("id") or "").startswith("axes_")]
    assert len(axes) == 6
    texts = ["".join(t.itertext()) for t in root.iter(f"{SVG}text")]
    for j in (1, 2, 3):
        assert texts.count(f"joint {j} torque tau{j} (N m)") == 1


def test_vector_files_are_the_same_when_drawn_twice(tmp_path):
    """The PDF and SVG of one figure carry no date and fixed ids: two drawings are byte for byte equal."""
    options = FigureOptions.parse("pdf,svg")
    runs = {"PROPOSED": RUNS["PROPOSED"]}
    first = {p.name: p.read_bytes() for p in make_figures(runs, tmp_path / "a", SPEC, options)}
    second = {p.name: p.read_bytes() for p in make_figures(runs, tmp_path / "b", SPEC, options)}
    assert first == second


def test_the_dpi_is_the_one_asked_for(tmp_path):
    """--dpi 300: the PNG's pHYs chunk says 300 dpi and it has 2.5 times the pixels of the 120 dpi one."""
    runs = {"PROPOSED": RUNS["PROPOSED"]}
    make_figures(runs, tmp_path / "hi", SPEC, FigureOptions.parse("png", 300))
    make_figures(runs, tmp_path / "default", SPEC)
    width, height, dpi = _png_dpi(tmp_path / "hi" / "torques.png")
    base_width, base_height, base_dpi = _png_dpi(tmp_path / "default" / "torques.png")
    assert math.isclose(dpi, 300, abs_tol=0.5) and math.isclose(base_dpi, 120, abs_tol=0.5)
    assert (width, height) == (base_width * 5 // 2, base_height * 5 // 2)


def test_the_torque_panels_of_a_joint_share_one_y_scale_that_holds_every_run():
    """Each row of torques (one joint) has one y-range over its runs, covering every run's min and max."""
    figures = _figures()
    axes = np.array(figures["torques"].axes).reshape(3, 2)
    for j in range(3):
        limits = {axes[j][c].get_ylim() for c in range(2)}
        assert len(limits) == 1
        low, high = limits.pop()
        for frame in RUNS.values():
            tau = frame[f"controller.tau[{j + 1}]"]
            assert low <= tau.min() and tau.max() <= high
    _close(figures)


def test_the_log_panel_shows_a_1e_6_error_beside_a_1e_3_one():
    """Under each joint error, a log-scale axes holds |e| of both runs: 1e-6 and 1e-3 rad both in range."""
    figures = _figures()
    main, log_axes = figures["joint_error_1"].axes
    (inset,) = main.child_axes
    assert log_axes.get_yscale() == "log" and main.get_yscale() == "linear"
    low, high = log_axes.get_ylim()
    assert low <= 1e-6 * 0.5 and high >= 1e-3  # the proposed run's peaks and the baseline's
    assert log_axes.get_ylabel() == "joint 1 error |e1| (rad)"
    assert inset.get_title() == "t >= 6 s"
    _close(figures)


def test_no_inset_when_the_runs_end_before_the_metrics_window():
    """Runs of 2 s with the window from 6 s: the joint error figure has its two panels and no inset."""
    figures = _figures({name: _run(1e-3, 1.0, stop=2.0) for name in ("A", "B")})
    main, _ = figures["joint_error_1"].axes
    assert main.child_axes == []
    _close(figures)


def test_axis_labels_are_readable():
    """Columns become 'meaning symbol (unit)', units as in docs/fmu-interface.md; others keep their name."""
    assert column_label("plant.q[1]") == "joint 1 angle q1 (rad)"
    assert column_label("plant.dq[2]") == "joint 2 velocity dq2 (rad/s)"
    assert column_label("controller.tau[3]") == "joint 3 torque tau3 (N m)"
    assert column_label("plant.ee[2]") == "end-effector position y (m)"
    assert column_label("reference.ddq_ref[1]") == "joint 1 reference acceleration ddq_ref1 (rad/s^2)"
    assert column_label("time") == "time t (s)"
    assert column_label("controller.S[1]") == "controller.S[1]"
    figures = _figures()
    assert figures["ee_tracking_axes"].axes[0].get_ylabel() == "end-effector position x (m)"
    assert figures["joint_error_2"].axes[0].get_ylabel() == "joint 2 error e2 = q2 - q_ref2 (rad)"
    _close(figures)


@pytest.mark.parametrize(
    ("formats", "dpi", "expected"),
    [
        ("png,jpg", None, "--figure-format 'png,jpg': expected a comma-separated list of png, pdf, svg"),
        (",", None, "--figure-format ',': expected"),
        ("png", 0, "--dpi 0: expected dots per inch from 10 to 2400"),
    ],
)
def test_bad_figure_options_are_one_line(formats, dpi, expected):
    """An unknown format, no format, or a dpi out of range is refused with one line naming it."""
    with pytest.raises(PpcCosimError) as info:
        FigureOptions.parse(formats, dpi)
    assert str(info.value).startswith(expected) and "\n" not in str(info.value)


def test_the_default_is_png_at_120_dpi():
    """Without options a figure is one PNG at 120 dpi (what make demo has always written)."""
    assert FigureOptions.parse() == FigureOptions(("png",), 120)

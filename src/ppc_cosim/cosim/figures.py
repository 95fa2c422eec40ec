"""Figures from run CSVs (matplotlib, Agg backend): counterparts of the paper's Figs 3-9 (docs/figures.md).

* ``joint_error_J`` (Figs 3-5): e_J(t) of every run with the envelope +-psi_J(t) of the
  proposed controller and, when the runs reach it, an inset of t >= the metrics window's start;
  below, |e_J(t)| on a logarithmic scale with psi_J(t) (1e-6 rad and 0.1 rad on one axis);
* ``ee_tracking_3d`` (Figs 6-7): the reference path and every run's path in 3-D;
* ``ee_tracking_axes`` (Figs 6-7 per axis): x, y, z against time;
* ``ee_errors`` (Fig. 8): the Cartesian errors ee_ref - ee per axis;
* ``torques`` (Fig. 9): every run's torques, one column per run, one y-scale per joint (row).

Each is written in the formats of :class:`~.plotting.FigureOptions` (PNG at 120 dpi unless told
otherwise; PDF, SVG). Axis labels come from :mod:`.figure_labels`. Roles (plant, reference,
controller) and the envelope come from the scenario's :class:`~ppc_cosim.cosim.scenario.MetricsSpec`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .figure_labels import variable_label
from .metrics import prescribed_envelope
from .plotting import FigureOptions, figure_folder, pyplot, save_figure
from .results import vector_columns
from .scenario import MetricsSpec

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["draw_figures", "make_figures"]


def _columns(frame: pd.DataFrame, instance: str | None, variable: str) -> np.ndarray | None:
    cols = vector_columns(frame.columns, instance, variable)
    return frame[cols].to_numpy(dtype=float) if cols else None


def _measured_and_reference(
    frame: pd.DataFrame, spec: MetricsSpec, measured: str, reference: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(time, the plant's ``measured`` columns, the reference's ``reference`` ones), or None."""
    plant = _columns(frame, spec.plant, measured)
    desired = _columns(frame, spec.reference, reference)
    if plant is None or desired is None:
        return None
    return frame["time"].to_numpy(dtype=float), plant, desired


Runs = Mapping[str, "pd.DataFrame"]
_LOG_FLOOR = 1e-9
"""The lowest |e| the log panels show, rad (below it only the spikes of sign changes)."""


def make_figures(
    runs: Runs, out_dir: str | Path, spec: MetricsSpec, options: FigureOptions | None = None
) -> list[Path]:
    """Draw the figures of ``runs`` ({run name: DataFrame of its CSV}) into ``out_dir``; return the files."""
    out = figure_folder(out_dir)
    written: list[Path] = []
    for stem, fig in draw_figures(runs, spec):
        written += save_figure(fig, out, stem, options)
    return written


def draw_figures(runs: Runs, spec: MetricsSpec) -> list[tuple[str, Figure]]:
    """(file stem, open matplotlib Figure) of every figure of ``runs``; the caller saves or closes them."""
    if not runs:
        return []
    colours = {name: f"C{i}" for i, name in enumerate(runs)}
    return [
        *_joint_error_figures(runs, spec, colours),
        *_end_effector_figures(runs, spec, colours),
        *_torque_figure(runs, spec, colours),
    ]


def _joint_count(runs: Runs, spec: MetricsSpec) -> int:
    q_ref = _columns(next(iter(runs.values())), spec.reference, "q_ref")
    return q_ref.shape[1] if q_ref is not None else 0


def _joint_error_figures(runs: Runs, spec: MetricsSpec, colours: dict[str, str]) -> list[tuple[str, Figure]]:
    """Figs 3-5: per joint, e_j(t) with the envelope (and the late inset), and |e_j(t)| in log scale."""
    plt = pyplot()
    errors = {}
    for name, frame in runs.items():
        if (joints := _measured_and_reference(frame, spec, "q", "q_ref")) is not None:
            t, q, q_ref = joints
            errors[name] = (t, q - q_ref)
    zoom_from = spec.window[0]
    reaches = any(t[-1] > zoom_from for t, _ in errors.values())  # else the inset would be empty
    figures = []
    for j in range(_joint_count(runs, spec)):
        fig, (ax, log_ax) = plt.subplots(
            2, 1, figsize=(7.5, 6.4), sharex=True, gridspec_kw={"height_ratios": [3, 2]}
        )
        inset = ax.inset_axes([0.5, 0.45, 0.46, 0.5]) if reaches else None
        for name, (t, e) in errors.items():
            ax.plot(t, e[:, j], color=colours[name], lw=1.0, label=name)
            log_ax.plot(t, np.abs(e[:, j]), color=colours[name], lw=0.8, label=name)
            if inset is not None:
                late = t >= zoom_from
                inset.plot(t[late], e[late, j], color=colours[name], lw=0.8)
        if errors:
            _draw_envelope(ax, log_ax, inset, *next(iter(errors.values())), j, spec)
        ax.set_ylabel(variable_label("e", j + 1), fontsize=9)
        ax.set_title(f"Joint {j + 1} tracking error and the prescribed envelope")
        ax.legend(loc="lower right", fontsize=8)
        log_ax.set_yscale("log", nonpositive="mask")
        log_ax.set_ylim(bottom=max(log_ax.get_ylim()[0], _LOG_FLOOR))
        log_ax.set_ylabel(variable_label("|e|", j + 1), fontsize=9)
        log_ax.set_xlabel(variable_label("time"))
        for axes in (ax, log_ax):
            axes.grid(alpha=0.3)
        if inset is not None:
            inset.set_title(f"t >= {zoom_from:g} s", fontsize=8)
            inset.tick_params(labelsize=7)
        fig.tight_layout()
        figures.append((f"joint_error_{j + 1}", fig))
    return figures


def _draw_envelope(
    ax: Axes, log_ax: Axes, inset: Axes | None, t: np.ndarray, e: np.ndarray, j: int, spec: MetricsSpec
) -> None:
    """+du psi_j and -dl psi_j (paper eq. 13) on the linear axes, du psi_j on the log axes."""
    envelope = prescribed_envelope(t, spec, e.shape[1])
    if envelope is None:
        return
    psi = envelope[:, j]
    late = t >= spec.window[0]
    for sign, factor in ((1.0, spec.du), (-1.0, spec.dl)):
        ax.plot(t, sign * factor * psi, "k--", lw=0.8, label="envelope" if sign > 0 else None)
        if inset is not None:
            inset.plot(t[late], sign * factor * psi[late], "k--", lw=0.6)
    log_ax.plot(t, max(spec.du, spec.dl) * psi, "k--", lw=0.8, label="envelope")


def _end_effector_figures(runs: Runs, spec: MetricsSpec, colours: dict[str, str]) -> list[tuple[str, Figure]]:
    """Figs 6-7 (3-D and per axis) and Fig. 8 (per-axis Cartesian errors)."""
    plt = pyplot()
    first = next(iter(runs.values()))
    ee_ref = _columns(first, spec.reference, "ee_ref")
    if ee_ref is None or ee_ref.shape[1] < 3:
        return []
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    for name, frame in runs.items():
        ee = _columns(frame, spec.plant, "ee")
        if ee is not None:
            ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color=colours[name], lw=0.9, label=name)
    ax.plot(ee_ref[:, 0], ee_ref[:, 1], ee_ref[:, 2], "k--", lw=1.4, label="reference")
    ax.set_xlabel(variable_label("ee", 1))
    ax.set_ylabel(variable_label("ee", 2))
    ax.set_zlabel(variable_label("ee", 3))
    ax.set_title("End-effector tracking")
    ax.legend(fontsize=8)

    fig7, axes7 = plt.subplots(3, 1, figsize=(7.5, 7), sharex=True)
    fig8, axes8 = plt.subplots(3, 1, figsize=(7.5, 7), sharex=True)
    t0 = first["time"].to_numpy(dtype=float)
    for i in range(3):
        axes7[i].plot(t0, ee_ref[:, i], "k--", lw=1.2, label="reference")
    for name, frame in runs.items():
        if (positions := _measured_and_reference(frame, spec, "ee", "ee_ref")) is None:
            continue
        t, ee, ref = positions
        for i in range(3):
            axes7[i].plot(t, ee[:, i], color=colours[name], lw=0.9, label=name)
            axes8[i].plot(t, ref[:, i] - ee[:, i], color=colours[name], lw=0.9, label=name)
    for i in range(3):
        axes7[i].set_ylabel(variable_label("ee", i + 1))
        axes8[i].set_ylabel(variable_label("ee_error", i + 1))
        axes8[i].set_yscale("symlog", linthresh=1e-6)
        for axes in (axes7[i], axes8[i]):
            axes.grid(alpha=0.3)
    axes7[-1].set_xlabel(variable_label("time"))
    axes8[-1].set_xlabel(variable_label("time"))
    axes7[0].legend(fontsize=8, ncol=3)
    axes8[0].legend(fontsize=8, ncol=2)
    fig7.suptitle("End-effector position per axis")
    fig8.suptitle("Cartesian tracking error ee_ref - ee (symmetric log scale, linear below 1e-6 m)")
    fig7.tight_layout()
    fig8.tight_layout()
    return [("ee_tracking_3d", fig), ("ee_tracking_axes", fig7), ("ee_errors", fig8)]


def _torque_figure(runs: Runs, spec: MetricsSpec, colours: dict[str, str]) -> list[tuple[str, Figure]]:
    """Fig. 9: one column per run, one row per joint; the panels of a row share their y-scale."""
    plt = pyplot()
    found = {name: _columns(frame, spec.controller, "tau") for name, frame in runs.items()}
    torques = {name: tau for name, tau in found.items() if tau is not None}
    if not torques:
        return []
    n_tau = next(iter(torques.values())).shape[1]
    fig, axes = plt.subplots(
        n_tau,
        len(torques),
        figsize=(3.2 * len(torques), 2.2 * n_tau),
        squeeze=False,
        sharex=True,
        sharey="row",
    )
    for c, (name, tau) in enumerate(torques.items()):
        t = runs[name]["time"].to_numpy(dtype=float)
        for j in range(min(n_tau, tau.shape[1])):
            ax = axes[j][c]
            ax.plot(t, tau[:, j], color=colours[name], lw=0.6)
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_title(name)
            if c == 0:
                ax.set_ylabel(variable_label("tau", j + 1), fontsize=8)
            if j == n_tau - 1:
                ax.set_xlabel(variable_label("time"))
    fig.suptitle("Control torques (one y-scale per joint)")
    fig.tight_layout()
    return [("torques", fig)]

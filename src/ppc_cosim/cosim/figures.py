"""Figures from run CSVs (matplotlib, Agg backend, PNG): counterparts of the paper's Figs 3-9.

* ``joint_error_J.png`` (Figs 3-5): e_J(t) of every run with the envelope
  +-psi_J(t) of the proposed controller, and a zoomed inset of the steady state;
* ``ee_tracking_3d.png`` (Figs 6-7): the reference path and every run's path in 3-D;
* ``ee_tracking_axes.png`` (Figs 6-7 per axis): x, y, z against time;
* ``ee_errors.png`` (Fig. 8): the Cartesian errors ee_ref - ee per axis;
* ``torques.png`` (Fig. 9): every run's torques, one column per run.

Roles (plant, reference, controller) and the envelope come from the
scenario's :class:`~ppc_cosim.cosim.scenario.MetricsSpec`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .metrics import prescribed_envelope
from .plotting import figure_folder, pyplot
from .results import vector_columns
from .scenario import MetricsSpec

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["make_figures"]

_AXES = ("x", "y", "z")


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


def make_figures(runs: Mapping[str, pd.DataFrame], out_dir: str | Path, spec: MetricsSpec) -> list[Path]:
    """Draw the figures of ``runs`` ({run name: DataFrame of its CSV}) into ``out_dir``; return the files."""
    plt = pyplot()
    out_dir = figure_folder(out_dir)
    written: list[Path] = []
    if not runs:
        return written

    def save(fig: Figure, name: str) -> None:
        path = out_dir / name
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)

    names = list(runs)
    colours = {name: f"C{i}" for i, name in enumerate(names)}
    zoom_from = spec.window[0]
    zoomed = any(float(frame["time"].iloc[-1]) > zoom_from for frame in runs.values())  # else no inset

    # Figs 3-5: joint errors with the envelope
    first = runs[names[0]]
    q_ref0 = _columns(first, spec.reference, "q_ref")
    n = q_ref0.shape[1] if q_ref0 is not None else 0
    for j in range(n):
        fig, ax = plt.subplots(figsize=(7.5, 4.2))
        inset = ax.inset_axes([0.5, 0.45, 0.46, 0.5])
        psi_drawn = False
        for name, frame in runs.items():
            if (joints := _measured_and_reference(frame, spec, "q", "q_ref")) is None:
                continue
            t, q, q_ref = joints
            e = q[:, j] - q_ref[:, j]
            ax.plot(t, e, color=colours[name], lw=1.0, label=name)
            late = t >= zoom_from
            inset.plot(t[late], e[late], color=colours[name], lw=0.8)
            envelope = prescribed_envelope(t, spec, n) if not psi_drawn else None
            if envelope is not None:
                psi = envelope[:, j]
                for sign, factor in ((1.0, spec.du), (-1.0, spec.dl)):
                    ax.plot(t, sign * factor * psi, "k--", lw=0.8, label="envelope" if sign > 0 else None)
                    inset.plot(t[late], sign * factor * psi[late], "k--", lw=0.6)
                psi_drawn = True
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"e{j + 1} = q{j + 1} - q_ref{j + 1} (rad)")
        ax.set_title(f"Joint {j + 1} tracking error and the prescribed envelope")
        inset.set_title(f"t >= {zoom_from:g} s", fontsize=8)
        inset.tick_params(labelsize=7)
        if not zoomed:
            inset.remove()
        ax.legend(loc="lower right", fontsize=8)
        ax.grid(alpha=0.3)
        save(fig, f"joint_error_{j + 1}.png")

    # Figs 6-7: 3-D tracking
    ee_ref = _columns(first, spec.reference, "ee_ref")
    if ee_ref is not None and ee_ref.shape[1] >= 3:
        fig = plt.figure(figsize=(6.5, 5.5))
        ax = fig.add_subplot(projection="3d")
        for name, frame in runs.items():
            ee = _columns(frame, spec.plant, "ee")
            if ee is not None:
                ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color=colours[name], lw=0.9, label=name)
        ax.plot(ee_ref[:, 0], ee_ref[:, 1], ee_ref[:, 2], "k--", lw=1.4, label="reference")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title("End-effector tracking")
        ax.legend(fontsize=8)
        save(fig, "ee_tracking_3d.png")

        # Figs 6-7 per axis; Fig. 8: per-axis errors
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
        for i, label in enumerate(_AXES):
            axes7[i].set_ylabel(f"{label} (m)")
            axes8[i].set_ylabel(f"e_{label} (m)")
            axes8[i].set_yscale("symlog", linthresh=1e-6)
            for ax in (axes7[i], axes8[i]):
                ax.grid(alpha=0.3)
        axes7[-1].set_xlabel("t (s)")
        axes8[-1].set_xlabel("t (s)")
        axes7[0].legend(fontsize=8, ncol=3)
        axes8[0].legend(fontsize=8, ncol=2)
        fig7.suptitle("End-effector position per axis")
        fig8.suptitle("Cartesian tracking error ee_ref - ee (symmetric log scale, linear below 1e-6 m)")
        fig7.tight_layout()
        fig8.tight_layout()
        save(fig7, "ee_tracking_axes.png")
        save(fig8, "ee_errors.png")

    # Fig. 9: torques side by side
    found = {name: _columns(frame, spec.controller, "tau") for name, frame in runs.items()}
    torques = {name: tau for name, tau in found.items() if tau is not None}
    if torques:
        n_tau = next(iter(torques.values())).shape[1]
        fig, axes = plt.subplots(
            n_tau, len(torques), figsize=(3.2 * len(torques), 2.2 * n_tau), squeeze=False
        )
        for c, (name, tau) in enumerate(torques.items()):
            t = runs[name]["time"].to_numpy(dtype=float)
            for j in range(n_tau):
                ax = axes[j][c]
                ax.plot(t, tau[:, j], color=colours[name], lw=0.6)
                ax.grid(alpha=0.3)
                if j == 0:
                    ax.set_title(name)
                if c == 0:
                    ax.set_ylabel(f"tau{j + 1} (N m)")
                if j == n_tau - 1:
                    ax.set_xlabel("t (s)")
        fig.suptitle("Control torques")
        fig.tight_layout()
        save(fig, "torques.png")
    return written

"""Fixtures of the interop tests: paper scenarios written from scenarios/paper.toml.

The closed loop over the FMUs (``closed_loop``) is the suite's one harness (tests/conftest.py):
written independently of the project's master, so that the C host (interop/c_host/host.c) and
the FMU-state tests compare against a loop whose every call is visible.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pytest


@pytest.fixture
def paper_scenario(tmp_path, fmu_dir, paper_scenario_text) -> Callable[..., Path]:
    """paper_scenario(controllers, step=0.001, stop=2.0, master="jacobi", plant_start=None,
    controller_start=None) -> scenarios/paper.toml with the session's FMUs and those runs, grid, master
    and start values, written to tmp_path (plant_start replaces the plant's start table)."""
    count = itertools.count(1)

    def write(
        controllers: Sequence[str],
        step: float = 0.001,
        stop: float = 2.0,
        master: str = "jacobi",
        plant_start: Mapping[str, Any] | None = None,
        controller_start: Mapping[str, Any] | None = None,
    ) -> Path:
        text = paper_scenario_text(
            fmu_dir,
            list(controllers),
            step=step,
            stop=stop,
            algorithm=master,
            plant_start=plant_start,
            controller_start=controller_start,
        )
        path = tmp_path / f"paper_{next(count)}.toml"
        path.write_text(text, encoding="utf-8")
        return path

    return write

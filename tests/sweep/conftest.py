"""Fixtures of the sweep tests: a 2-worker LocalCluster and short scenario texts."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import pytest


@pytest.fixture(scope="session")
def client():
    """A dask.distributed Client of a LocalCluster: 2 worker processes, 1 thread each, no dashboard."""
    from ppc_cosim.cosim.sweep import dask_client

    with dask_client(workers=2) as dask:
        yield dask


@pytest.fixture(scope="session")
def paper_loop_text(fmu_dir, paper_scenario_text) -> Callable[..., str]:
    """paper_loop_text(controllers=("PPC_STSMC", "SMC"), stop=0.3, plant_start=None): scenarios/paper.toml
    named "short" with those runs, metrics window 0.1-stop s (plant_start replaces the plant's start)."""

    def text(
        controllers: tuple[str, ...] = ("PPC_STSMC", "SMC"),
        stop: float = 0.3,
        plant_start: Mapping[str, Any] | None = None,
    ) -> str:
        window = [0.1, stop]
        return paper_scenario_text(
            fmu_dir, list(controllers), name="short", stop=stop, plant_start=plant_start, window=window
        )

    return text


@pytest.fixture(scope="session")
def tiny_loop_text(test_fmus, tiny_scenario_text) -> Callable[..., str]:
    """tiny_loop_text(stop=0.1): TinyGain (k = 2) feeding TinyIntegrator (x0 = 1), named "tiny"."""
    return lambda stop=0.1: tiny_scenario_text(test_fmus, stop=stop, gain={"k": 2.0}, integrator={"x0": 1.0})

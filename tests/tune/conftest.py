"""Fixtures of the tuning tests: a 2-worker LocalCluster and short versions of scenarios/fair.toml."""

from __future__ import annotations

import csv
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from ppc_cosim.cosim.toml_writer import dumps

FAIR_TOML = Path(__file__).resolve().parents[2] / "scenarios" / "fair.toml"


@pytest.fixture(scope="session")
def tune_client():
    """A dask.distributed Client of a LocalCluster: 2 worker processes, 1 thread each."""
    from ppc_cosim.cosim.sweep import dask_client

    with dask_client(workers=2) as dask:
        yield dask


def fair_data() -> dict[str, Any]:
    """scenarios/fair.toml as a mapping."""
    return tomllib.loads(FAIR_TOML.read_text(encoding="utf-8"))


@pytest.fixture
def short_fair(fmu_dir, tmp_path) -> Callable[..., Path]:
    """short_fair(runs=("PPC_STSMC", "SMC"), trials=4, batch=2, stop=0.3, edit=None) -> a scenario file:
    scenarios/fair.toml with those controllers only, stop s, metrics window 0.1-stop s, the built
    FMUs; ``edit(data)`` may change the mapping before it is written."""

    def write(
        runs: tuple[str, ...] = ("PPC_STSMC", "SMC"),
        trials: int = 4,
        batch: int = 2,
        stop: float = 0.3,
        edit: Callable[[dict[str, Any]], None] | None = None,
        name: str = "short.toml",
    ) -> Path:
        data = fair_data()
        data["experiment"]["stop"] = stop
        data["metrics"]["window"] = [0.1, stop]
        instances = data["instances"]
        instances["plant"]["fmu"] = str(fmu_dir / "Manipulator.fmu")
        instances["reference"]["fmu"] = str(fmu_dir / "Reference.fmu")
        instances["controller"]["fmu"] = [str(fmu_dir / f"{run}.fmu") for run in runs]
        run_start = {k: v for k, v in instances["controller"].pop("run_start").items() if k in runs}
        if run_start:
            instances["controller"]["run_start"] = run_start
        tune = data["tune"]
        tune.update(trials=trials, batch=batch)
        tune["parameters"] = {k: v for k, v in tune["parameters"].items() if k in runs}
        if edit is not None:
            edit(data)
        path = tmp_path / name
        path.write_text(dumps(data), encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="session")
def read_trials() -> Callable[[Path], list[dict[str, str]]]:
    """read_trials(path) -> trials.csv as text cells, without the wall-clock column wall_time_s."""

    def read(path: Path) -> list[dict[str, str]]:
        with path.open(encoding="utf-8", newline="") as stream:
            return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in csv.DictReader(stream)]

    return read

"""``ppc-cosim build``: turn the pythonfmu scripts into FMUs.

Every FMU carries the robot description as ``resources/robot.urdf`` and a
copy of the :mod:`ppc_cosim` core (so a host needs numpy and pin installed,
not this package). Script file names are unique (pythonfmu loads FMUs whose
scripts share a name into one module: upstream issue #228).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import logging
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .errors import PpcCosimError
from .robot import RobotModel
from .robots import PAPER_URDF

__all__ = ["FmuRecipe", "RECIPES", "build_fmus", "script_path"]

PACKAGE_DIR = Path(__file__).resolve().parent


@dataclass(frozen=True)
class FmuRecipe:
    """One FMU: its model identifier and the pythonfmu script that defines it."""

    name: str
    package: str
    script: str


RECIPES: tuple[FmuRecipe, ...] = (
    FmuRecipe("Manipulator", "plant_fmu", "manipulator_slave.py"),
    FmuRecipe("Reference", "plant_fmu", "reference_slave.py"),
    FmuRecipe("PPC_STSMC", "controller_fmu", "ppc_stsmc_slave.py"),
    FmuRecipe("SMC", "controller_fmu", "smc_slave.py"),
    FmuRecipe("TSMC", "controller_fmu", "tsmc_slave.py"),
    FmuRecipe("FTSMC", "controller_fmu", "ftsmc_slave.py"),
)


def script_path(recipe: FmuRecipe) -> Path:
    """Where the recipe's script is installed (the package directory of plant_fmu/controller_fmu)."""
    spec = importlib.util.find_spec(recipe.package)
    if spec is None or not spec.submodule_search_locations:
        raise PpcCosimError(f"package {recipe.package} is not installed: reinstall ppc-cosim")
    return Path(next(iter(spec.submodule_search_locations))) / recipe.script


def build_fmus(
    out_dir: str | Path = "fmus",
    robot_urdf: str | Path = PAPER_URDF,
    names: list[str] | None = None,
    quiet: bool = True,
) -> list[Path]:
    """Build the FMUs named in ``names`` (default: all) into ``out_dir``; return their paths."""
    from pythonfmu.builder import FmuBuilder

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    robot_urdf = Path(robot_urdf)
    RobotModel.from_urdf(robot_urdf)  # fail early and clearly on a bad description
    known = {r.name: r for r in RECIPES}
    wanted = names or list(known)
    unknown = [n for n in wanted if n not in known]
    if unknown:
        raise PpcCosimError(f"unknown FMU name(s) {unknown}: expected some of {sorted(known)}")
    built: list[Path] = []
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_build_") as tmp:
        staged_robot = Path(tmp) / "robot.urdf"
        shutil.copyfile(robot_urdf, staged_robot)
        staged_core = Path(tmp) / "ppc_cosim"
        shutil.copytree(PACKAGE_DIR, staged_core, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        for name in wanted:
            recipe = known[name]
            script = script_path(recipe)
            if not script.is_file():
                raise PpcCosimError(f"FMU script {script} for {name} is missing")
            sink = io.StringIO()
            logging.getLogger("pythonfmu").setLevel(logging.WARNING)
            with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
                fmu = FmuBuilder.build_FMU(
                    script,
                    dest=out_dir / f"{name}.fmu",
                    project_files=[staged_robot, staged_core],
                    canGetAndSetFMUstate=True,
                    canSerializeFMUstate=True,
                )
            sys.modules.pop(script.stem, None)
            built.append(Path(fmu))
    return built

"""``ppc-cosim build --fmi 3``: the six FMUs as FMI 3.0 co-simulation FMUs (pythonfmu3 0.3.4).

Each FMU is built by pythonfmu3 from a generated module
(:mod:`ppc_cosim.cosim.fmi3_entry`) that binds the FMU's script class, the
one of the FMI 2.0 FMU, to the FMI 3.0 base (:mod:`ppc_cosim.fmi3`). The
FMU carries, besides pythonfmu3, the robot description, the FMU-side package
(:data:`ppc_cosim.cosim.build.FMU_SIDE`), the script and pythonfmu's Python
files (the script's FMI 2.0 base class imports them; nothing of them runs).

What the build changes in pythonfmu3's output (docs/fmi3.md):

- it passes canGetAndSetFMUState, canSerializeFMUState and
  canHandleVariableCommunicationStepSize (pythonfmu3 writes the last
  "false" whatever it is told unless passed to the builder);
- in the x86_64-linux binary, ``finalizePythonInterpreter`` returns at once
  (the same exit-time use of freed memory as pythonfmu 0.7.0:
  :mod:`ppc_cosim.cosim.exit_hook`), and with the PyPI ``patchelf`` the
  binary records the build interpreter's libpython, which it does not link;
- ``resources/guid.txt`` holds the instantiation token, as in FMI 2.0.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import TextIO
from xml.etree import ElementTree

from ..errors import PpcCosimError
from .build import (
    GUID_RESOURCE,
    FmuRecipe,
    _c_host_support,
    _stage_fmu_side,
    patch_linux_binary,
    recipes_for,
    script_path,
    staged_robot,
)
from .fmi3_entry import FMI3_ENTRY_SUFFIX, fmi3_entry_text
from .robot_build import staged_output

__all__ = ["FMI3_OPTIONS", "build_fmi3_fmus"]

FMI3_OPTIONS = {
    "canGetAndSetFMUState": True,
    "canSerializeFMUState": True,
    "canHandleVariableCommunicationStepSize": True,
}
"""The CoSimulation capabilities the build passes to pythonfmu3's builder."""


def build_fmi3_fmus(
    out_dir: str | Path,
    robot_urdf: str | Path,
    names: list[str] | None = None,
    quiet: bool = True,
    c_host: bool = True,
    stream: TextIO | None = None,
) -> list[Path]:
    """Build the named FMUs (default: all the robot can have) as FMI 3.0 FMUs into ``out_dir``; return
    their paths. As :func:`ppc_cosim.cosim.build.build_fmus`: they reach ``out_dir`` only if every one
    was built, errors name ``robot_urdf``, notes go to ``stream`` (default stderr).

    ``c_host``: on Linux, record the libpython dependency (as :func:`ppc_cosim.cosim.build.build_fmus`).
    """
    out_dir, robot_urdf = Path(out_dir), Path(robot_urdf)
    recipes = recipes_for(out_dir, robot_urdf, names, "3.0", stream)
    support = _c_host_support() if c_host else None
    built: list[Path] = []
    with staged_output(out_dir) as staging, tempfile.TemporaryDirectory(prefix="ppc_cosim_build3_") as tmp:
        shared = [
            staged_robot(robot_urdf, Path(tmp)),
            _stage_fmu_side(Path(tmp) / "ppc_cosim"),
            _stage_pythonfmu(Path(tmp) / "pythonfmu"),
        ]
        for recipe in recipes:
            fmu = _pythonfmu3_build(recipe, shared, Path(tmp) / recipe.name, staging, quiet)
            _finish_fmi3_fmu(fmu, support)
            built.append(out_dir / fmu.name)
    return built


def _stage_pythonfmu(target: Path) -> Path:
    """pythonfmu's Python files (what its builder embeds in an FMI 2.0 FMU), copied to ``target``."""
    import pythonfmu

    target.mkdir()
    for source in Path(pythonfmu.__file__).parent.glob("*.py"):
        shutil.copyfile(source, target / source.name)
    return target


def _pythonfmu3_build(recipe: FmuRecipe, shared: list[Path], work: Path, out_dir: Path, quiet: bool) -> Path:
    """pythonfmu3's FMU of one recipe, built from its generated FMI 3.0 module."""
    from pythonfmu3.builder import FmuBuilder, get_class_name

    script = script_path(recipe)
    if not script.is_file():
        raise PpcCosimError(f"FMU script {script} for {recipe.name} is missing")
    work.mkdir()
    entry = work / f"{script.stem}{FMI3_ENTRY_SUFFIX}.py"
    entry.write_text(fmi3_entry_text(recipe.name, script.stem, recipe.name))
    if get_class_name(entry) != recipe.name:  # what pythonfmu3 and its binary will look for
        raise PpcCosimError(f"pythonfmu3 does not find the class {recipe.name} in {entry.name}")
    sink = io.StringIO()
    logging.getLogger("pythonfmu3").setLevel(logging.WARNING)
    try:
        with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
            fmu = FmuBuilder.build_FMU(entry, dest=out_dir, project_files=[*shared, script], **FMI3_OPTIONS)
    except ImportError as exc:  # the generated module's class stands for a failed import or binding
        raise PpcCosimError(str(exc)) from None
    finally:
        sys.modules.pop(script.stem, None)
    if Path(fmu).name != f"{recipe.name}.fmu":
        raise PpcCosimError(f"pythonfmu3 built {fmu}, expected {recipe.name}.fmu")
    return Path(fmu)


def _finish_fmi3_fmu(fmu: Path, support: tuple[Path, Path] | None) -> None:
    """Patch the x86_64-linux binary (exit hook, libpython) and add ``resources/guid.txt``."""
    with zipfile.ZipFile(fmu) as archive:
        infos = archive.infolist()
        contents = {info.filename: archive.read(info) for info in infos}
    patch_linux_binary(contents, fmu, "binaries/x86_64-linux/", support)
    token = ElementTree.fromstring(contents["modelDescription.xml"]).get("instantiationToken", "")
    staged = fmu.with_name(fmu.name + ".tmp")
    with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as archive:
        for info in infos:
            archive.writestr(info, contents[info.filename])
        archive.writestr(f"resources/{GUID_RESOURCE}", token)
    os.replace(staged, fmu)

"""``export_system``: one run of a scenario as a single FMU, on FMPy 0.3.32's container FMU.

The FMU (FMI 2.0 co-simulation) holds every FMU of the run (reference,
controller, plant) under ``resources/<instance>/``, their start values and
connections in ``resources/container.json`` (:mod:`.container_config`), its
own model description (:mod:`.container_model`) and FMPy's prebuilt
container binary, which reads that configuration. Two defects of that FMPy
release are worked around in those two modules, and nowhere else.

The container steps its FMUs Jacobi-style at a fixed internal step (the
scenario's communication step): at t_n = t0 + n h every FMU does
``doStep(t_n, h)``, then every connection is transferred; before
initialisation ends it transfers once. That is the project's Jacobi master
step for step, so :func:`export_system` refuses a Gauss-Seidel scenario
unless ``algorithm="jacobi"`` is passed.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import zipfile
from pathlib import Path

from ..archive import zip_folder
from ..scenario import RunPlan, Scenario
from .common import ExportError, read_descriptions, select_run
from .container_config import container_json
from .container_model import container_model_description, system_variables

__all__ = ["export_system"]

_CONTAINER_BINARIES = {
    "linux64": ("x86_64-linux", "container_fmu.so"),
    "win64": ("x86_64-windows", "container_fmu.dll"),
    "darwin64": ("x86_64-darwin", "container_fmu.dylib"),
}
"""FMI 2.0 platform -> (folder, file) of the container binary in FMPy's ``container_fmu/binaries``."""


def export_system(
    scenario: Scenario, out: str | Path, controller: str | None = None, algorithm: str | None = None
) -> tuple[Path, RunPlan]:
    """Write one run of ``scenario`` as a single co-simulation FMU at ``out``; return (path, the run).

    ``algorithm``: the master the user asks for; the container is Jacobi, so
    a Gauss-Seidel scenario is refused unless ``algorithm == "jacobi"``.
    """
    from fmpy.model_description import write_model_description

    _check_jacobi(scenario, algorithm)
    plan = select_run(scenario, controller)
    descriptions = read_descriptions(plan)
    variables = system_variables(plan, descriptions)
    md = container_model_description(plan, scenario, variables, descriptions)
    data = container_json(plan, md, variables, descriptions)
    platforms = _platforms(plan)
    if not platforms:
        raise ExportError(
            f"{scenario.path}: the FMUs of run {plan.name} share no platform with FMPy's container"
        )
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_system_") as tmp:
        root = Path(tmp)
        _stage_inner_fmus(plan, root / "resources")
        (root / "resources" / "container.json").write_text(json.dumps(data, indent=2), encoding="utf-8")
        write_model_description(md, root / "modelDescription.xml")
        _stage_binaries(platforms, root / "binaries")
        zip_folder(root, out)
    return out, plan


def _check_jacobi(scenario: Scenario, algorithm: str | None) -> None:
    if (algorithm or scenario.algorithm) != "jacobi":
        raise ExportError(
            f"{scenario.path}: the container FMU steps its FMUs Jacobi-style (all step, then the outputs "
            f"are transferred) but this scenario's master is {scenario.algorithm}; "
            "pass --master jacobi to export it with Jacobi coupling"
        )


def _platforms(plan: RunPlan) -> list[str]:
    """The FMI 2.0 platforms for which every inner FMU has a binary and FMPy ships the container's."""
    common = None
    for spec in plan.instances:
        with zipfile.ZipFile(spec.fmu) as archive:
            found = {
                n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/") and n.count("/") >= 2
            }
        common = found if common is None else common & found
    return sorted((common or set()) & set(_CONTAINER_BINARIES))


def _stage_inner_fmus(plan: RunPlan, resources: Path) -> None:
    """Unpack each instance's FMU into ``resources/<instance>`` (two instances may share an FMU file)."""
    for spec in plan.instances:
        with zipfile.ZipFile(spec.fmu) as archive:
            archive.extractall(resources / spec.name)


def _stage_binaries(platforms: list[str], binaries: Path) -> None:
    """Copy FMPy's container binary of each platform to ``binaries/<platform>/``."""
    import fmpy.container_fmu

    shipped = Path(fmpy.container_fmu.__file__).parent / "binaries"
    for platform in platforms:
        source_dir, library = _CONTAINER_BINARIES[platform]
        target = binaries / platform
        target.mkdir(parents=True)
        shutil.copyfile(shipped / source_dir / library, target / library)

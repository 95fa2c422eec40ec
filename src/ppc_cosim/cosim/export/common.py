"""What both exports share: their error, the run chosen, its FMUs' model descriptions, value literals."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...errors import PpcCosimError
from ..scenario import RunPlan, Scenario, plan_runs

if TYPE_CHECKING:
    from fmpy.model_description import ModelDescription

__all__ = ["ExportError", "literal", "read_descriptions", "select_run"]


class ExportError(PpcCosimError):
    """A scenario cannot be exported as asked."""


def select_run(scenario: Scenario, controller: str | None = None) -> RunPlan:
    """The run of ``scenario`` named ``controller`` (its FMU's file stem), or the first one."""
    plans = plan_runs(scenario)
    if controller is None:
        return plans[0]
    names = [plan.name for plan in plans]
    if controller not in names:
        raise ExportError(f"{scenario.path}: no run named {controller!r}; expected one of {', '.join(names)}")
    return plans[names.index(controller)]


def read_descriptions(plan: RunPlan) -> list[ModelDescription]:
    """FMPy's ``ModelDescription`` of each instance's FMU, in plan order (ExportError for an FMI 3.0
    FMU: both exports name scalar FMI 2.0 variables, ``q[1]``, where FMI 3.0 has the array ``q``)."""
    from fmpy import read_model_description

    descriptions = [read_model_description(str(spec.fmu), validate=False) for spec in plan.instances]
    for spec, md in zip(plan.instances, descriptions, strict=True):
        if md.fmiVersion != "2.0":
            raise ExportError(
                f"{spec.fmu}: instance {spec.name} is an FMI {md.fmiVersion} FMU; the exports take FMI 2.0"
                " FMUs only (their connectors are scalars such as q[1]): use the FMUs of ppc-cosim build"
            )
    return descriptions


def literal(value: object) -> str:
    """A start value as written in XML: ``true``/``false``, a float's shortest round-trip repr, else str."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)

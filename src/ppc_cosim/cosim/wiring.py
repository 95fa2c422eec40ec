"""The wiring of one run: which instance owns each value the master reads, and the scalar connections.

A :class:`~ppc_cosim.cosim.scenario.RunPlan` stores its connections as
indices: ``plan.sources[i][k]`` is the position, in the master's value
vector, of the source of instance i's k-th connected input, and that vector
is every instance's ``reads`` one after the other. This module turns those
indices back into instances and variables, for the tools that need names
(an exported SSP or container FMU, libcosim) rather than positions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .fmu_loader import FmuVariable

if TYPE_CHECKING:
    from .scenario import RunPlan

__all__ = ["Wire", "value_owners", "wires"]


@dataclass(frozen=True)
class Wire:
    """One scalar connection: ``source_var`` of instance ``source`` feeds ``target_var`` of ``target``.

    ``source`` and ``target`` index ``plan.instances``.
    """

    source: int
    source_var: FmuVariable
    target: int
    target_var: FmuVariable


def value_owners(plan: RunPlan) -> list[tuple[int, FmuVariable]]:
    """(instance index, variable) of each entry of the master's value vector, in vector order."""
    return [(index, var) for index, spec in enumerate(plan.instances) for var in spec.reads]


def wires(plan: RunPlan) -> list[Wire]:
    """Every scalar connection of ``plan``, by target instance (plan order), then by its connected inputs."""
    owners = value_owners(plan)
    result = []
    for target, spec in enumerate(plan.instances):
        for var, position in zip(spec.inputs, plan.sources[target], strict=True):
            source, source_var = owners[position]
            result.append(Wire(source, source_var, target, var))
    return result

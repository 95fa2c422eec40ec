"""FMI 3.0 co-simulation FMUs for the loader: their variables scalarised, and their instantiation.

The scenario layer and the master's value vector see scalars, as with FMI 2.0: an FMI 3.0 array
``q`` of dimension 3 is listed as ``q[1]``, ``q[2]``, ``q[3]`` (one-based, row-major; a
two-dimensional array as ``A[i,j]``), each knowing its array's value reference, its element
number and the array's size (:class:`~ppc_cosim.cosim.fmu_loader.FmuVariable`). The FMI 3.0 types
the scenario files know get the FMI 2.0 name (:data:`SCENARIO_TYPE`), so the same scenario works
with either edition; the others keep their FMI 3.0 name, which the scenario layer refuses.
Instantiation routes the FMU's log messages to its :class:`~ppc_cosim.cosim.fmu_loader.LoadedFMU`
by the instance environment pointer (:mod:`.fmu_logger`).
"""

from __future__ import annotations

import ctypes
import itertools
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import FMUFileError
from . import fmu_loader
from .fmu_logger import fmi3_logger

__all__ = ["SCENARIO_TYPE", "instantiate_cosimulation", "scalar_variables"]

SCENARIO_TYPE: dict[str, str] = {
    "Float64": "Real",
    "Int32": "Integer",
    "Int64": "Integer",
    "Boolean": "Boolean",
    "String": "String",
    "Enumeration": "Enumeration",
}
"""The FMI 2.0 type name a scenario uses for each FMI 3.0 type it can set or record."""


def _shape(path: Path, variable: Any) -> tuple[int, ...]:
    """The array's size in each dimension (() for a scalar): a Dimension's start, or the start value
    of the structural parameter it names."""
    shape = []
    for dimension in variable.dimensions:
        size = dimension.start
        if size is None and dimension.variable is not None:
            size = dimension.variable.start
        try:
            shape.append(int(size))
        except (TypeError, ValueError):
            raise FMUFileError(
                f"{path}: array {variable.name} has a dimension of unknown size ({size!r});"
                " expected a Dimension start or a structural parameter with a start value"
            ) from None
    return tuple(shape)


def _element_starts(variable: Any, count: int) -> list[Any]:
    """One start value per element (the start attribute's space-separated list; None if absent)."""
    if variable.start is None:
        return [None] * count
    starts: list[Any] = str(variable.start).split() if variable.type != "String" else [variable.start]
    if len(starts) == 1 and count > 1:
        starts *= count
    return starts if len(starts) == count else [None] * count


def _scalars(path: Path, variable: Any) -> Iterator[fmu_loader.FmuVariable]:
    shape = _shape(path, variable)
    common = {
        "vr": int(variable.valueReference),
        "type": SCENARIO_TYPE.get(variable.type, variable.type),
        "causality": variable.causality or "local",
        "variability": variable.variability or "continuous",
        "native_type": variable.type,
    }
    if not shape:
        yield fmu_loader.FmuVariable(name=variable.name, start=variable.start, **common)
        return
    size = math.prod(shape)
    starts = _element_starts(variable, size)
    indices = itertools.product(*(range(1, n + 1) for n in shape))
    for element, (index, start) in enumerate(zip(indices, starts, strict=True), start=1):
        name = f"{variable.name}[{','.join(map(str, index))}]"
        yield fmu_loader.FmuVariable(name=name, start=start, element=element, size=size, **common)


def scalar_variables(path: Path, model_description: Any) -> tuple[fmu_loader.FmuVariable, ...]:
    """Every variable of an FMI 3.0 model description (fmpy's), arrays as their elements in order."""
    return tuple(s for v in model_description.modelVariables for s in _scalars(path, v))


def instantiate_cosimulation(fmu: Any, key: int) -> None:
    """fmi3InstantiateCoSimulation with logging on, no event mode, no early return, and the
    instance environment ``key`` (which LoadedFMU gets its messages); raises if it returns NULL."""
    from fmpy.fmi3 import fmi3Boolean, fmi3IntermediateUpdateCallback, fmi3ValueReference

    fmu.logMessage = fmi3_logger()
    fmu.intermediateUpdate = fmi3IntermediateUpdateCallback()  # NULL: no intermediate updates
    resources = os.path.join(fmu.unzipDirectory, "resources") + os.path.sep
    fmu.component = fmu.fmi3InstantiateCoSimulation(
        fmu.instanceName.encode("utf-8"),
        fmu.guid.encode("utf-8"),
        resources.encode("utf-8"),
        fmi3Boolean(False),  # visible
        fmi3Boolean(True),  # loggingOn
        fmi3Boolean(False),  # eventModeUsed
        fmi3Boolean(False),  # earlyReturnAllowed
        (fmi3ValueReference * 0)(),
        0,
        ctypes.c_void_p(key),
        fmu.logMessage,
        fmu.intermediateUpdate,
    )
    if not fmu.component:
        raise RuntimeError("fmi3InstantiateCoSimulation returned NULL")

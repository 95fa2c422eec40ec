"""Run as a script: one pythonfmu3 trap exercised in a fresh process (tests/fmi3/test_traps.py).

``python trap_probe.py values FMU...``: instantiate and initialise each FMU, print the first output
of each (one JSON list). ``python trap_probe.py instantiate FMU [MODULE]``: instantiate with MODULE
made unimportable (None in sys.modules), print "instantiated" or "refused". ``python trap_probe.py
failures FMU N``: N times instantiate, initialise, set every Float64 input to NaN, doStep (which
fails), free. The exit status tells whether the process crashed.
"""

from __future__ import annotations

import contextlib
import json
import math
import sys

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave


def slave_of(path: str, name: str) -> tuple[FMU3Slave, object]:
    """A not yet instantiated FMU3Slave of the FMU file ``path`` and its model description."""
    description = read_model_description(path)
    slave = FMU3Slave(
        guid=description.guid,
        unzipDirectory=extract(path),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName=name,
    )
    return slave, description


def values(paths: list[str]) -> None:
    found = []
    for i, path in enumerate(paths):
        slave, description = slave_of(path, f"fmu{i}")
        slave.instantiate()
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        output = next(v for v in description.modelVariables if v.causality == "output")
        found.append(slave.getFloat64([output.valueReference])[0])
    print(json.dumps(found), flush=True)


def instantiate(path: str, blocked: str | None) -> None:
    if blocked:
        sys.modules[blocked] = None  # type: ignore[assignment]  # import raises ModuleNotFoundError
    slave, _ = slave_of(path, "probe")
    try:
        slave.instantiate()
    except Exception:
        print("refused", flush=True)
        return
    print("instantiated", flush=True)


def failures(path: str, count: int) -> None:
    slave, description = slave_of(path, "probe")
    inputs = [v for v in description.modelVariables if v.causality == "input" and v.type == "Float64"]
    for _ in range(count):
        slave.instantiate()
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for v in inputs:
            size = int(v.dimensions[0].start) if v.dimensions else 1
            slave.setFloat64([v.valueReference], [math.nan] * size)
        with contextlib.suppress(Exception):  # the failure is the point
            slave.doStep(0.0, 1e-3)
        slave.freeInstance()
    print("done", flush=True)


if __name__ == "__main__":
    mode, args = sys.argv[1], sys.argv[2:]
    if mode == "values":
        values(args)
    elif mode == "instantiate":
        instantiate(args[0], args[1] if len(args) > 1 else None)
    else:
        failures(args[0], int(args[1]))

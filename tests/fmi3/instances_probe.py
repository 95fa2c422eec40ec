"""Run as a script: many instances of one FMI 3.0 FMU in one process (tests/fmi3/test_instances.py).

``python instances_probe.py FMU CYCLES LIVE`` extracts the FMU once; then CYCLES times instantiates,
initialises, steps 10 times by 1 ms, reads every output, terminates and frees one instance; then
opens LIVE instances at once, steps each 10 times, reads them and frees them all. It prints one JSON
line {"cycles": [outputs...], "live": [outputs...]} and returns from the script normally, so the
FMU binary's exit handlers run (a crash there shows as the exit status).
"""

from __future__ import annotations

import json
import sys

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave


def main(path: str, cycles: int, live: int) -> None:
    description = read_model_description(path)
    folder = extract(path)
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    count = sum(int(v.dimensions[0].start) if v.dimensions else 1 for v in outputs)

    def opened(name: str) -> FMU3Slave:
        slave = FMU3Slave(
            guid=description.guid,
            unzipDirectory=folder,
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName=name,
        )
        slave.instantiate()
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for k in range(10):
            slave.doStep(k * 1e-3, 1e-3)
        return slave

    def values(slave: FMU3Slave) -> list[float]:
        return list(slave.getFloat64([v.valueReference for v in outputs], nValues=count))

    results: dict[str, list] = {"cycles": [], "live": []}
    for i in range(cycles):
        slave = opened(f"cycle{i}")
        results["cycles"].append(values(slave))
        slave.terminate()
        slave.freeInstance()
    slaves = [opened(f"live{i}") for i in range(live)]
    results["live"] = [values(slave) for slave in slaves]
    for slave in slaves:
        slave.terminate()
        slave.freeInstance()
    print(json.dumps(results), flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))

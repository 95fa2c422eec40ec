"""Many instances of each FMI 3.0 FMU in one process: 20 instantiate/free cycles, then 20 live at once."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ppc_cosim.cosim.build import RECIPES

PROBE = Path(__file__).with_name("instances_probe.py")


@pytest.mark.parametrize("name", [r.name for r in RECIPES])
def test_twenty_cycles_and_twenty_live_instances(name, fmi3_fmus) -> None:
    """In a fresh Python host, 20 instantiate/step/free cycles and then 20 instances alive together give
    the same finite outputs every time, and the process exits 0 (no crash when the FMU is unloaded)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    result = subprocess.run(
        [sys.executable, str(PROBE), str(fmi3_fmus[name]), "20", "20"],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    found = json.loads(result.stdout.strip().splitlines()[-1])
    values = found["cycles"] + found["live"]
    assert len(found["cycles"]) == len(found["live"]) == 20
    assert all(math.isfinite(v) for v in values[0]) and len(values[0]) >= 3
    assert all(row == values[0] for row in values)


def test_fmi3_module_is_not_balanced_by_the_loader(fmi3_fmus, open_fmu_instance) -> None:
    """The FMI 3.0 module defines the entry marker (value 0), so the FMI 2.0 loader's compensation of
    pythonfmu 0.7.0's stolen references skips it; pythonfmu3 steals none (the cycles above)."""
    from ppc_cosim.cosim.build import ENTRY_MARKER

    from .conftest import Fmi3Instance

    instance = open_fmu_instance(fmi3_fmus["SMC"], "smc", opener=Fmi3Instance)
    name = (instance.folder / "resources" / "slavemodule.txt").read_text().strip()
    assert sys.modules[name].__dict__[ENTRY_MARKER] == 0

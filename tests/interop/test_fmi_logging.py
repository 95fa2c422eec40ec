"""FMI logging reaches the user: PPC_STSMC's eq. 8 warning, logged through the FMI logger at initialisation,
appears on the stderr of ``ppc-cosim run`` with either engine (Python's own warnings channel switched off,
so only the FMI path can deliver it)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

MESSAGE = "Lemma 2 gain condition (paper eq. 8) violated: 4 a30 a40 = 4000 < (8 a30 + 9 a10^2) a20^2 = 4176"
FMI_LINE = {
    "fmpy": "[controller] WARNING: controller: " + MESSAGE,  # ppc_cosim.cosim.fmu_loader's echo
    "libcosim": "[FMI status=warning, category=logStatusWarning] controller: " + MESSAGE,  # libcosim's logger
}


@pytest.mark.parametrize("engine", ["fmpy", "libcosim"])
def test_eq8_warning_reaches_the_command_line(engine, paper_scenario, tmp_path):
    """The controller's FMI warning is on stderr once, not on stdout, and the run still succeeds."""
    path = paper_scenario(["PPC_STSMC"], stop=0.01)
    command = [sys.executable, "-m", "ppc_cosim.cli", "run", str(path), "--engine", engine]
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    result = subprocess.run(
        [*command, "--out", str(tmp_path / "out")], capture_output=True, text=True, env=env, timeout=300
    )
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if MESSAGE in line]
    assert len(lines) == 1 and FMI_LINE[engine] in lines[0], result.stderr
    assert MESSAGE not in result.stdout

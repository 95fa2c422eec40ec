"""Export one run of a scenario for other tools: one system FMU, or an SSP archive.

* :func:`export_system` (:mod:`.container`) writes a single FMI 2.0
  co-simulation FMU holding every FMU of the run, built on FMPy 0.3.32's
  container FMU, which steps them Jacobi-style at the communication step;
* :func:`export_ssp` (:mod:`.ssp`) writes an SSP 1.0 archive: the system
  structure, its FMUs and the start values, without a master algorithm.

What both share (the run chosen, its model descriptions) is in
:mod:`.common`; how docs/other-tools.md runs the results with FMPy and
libcosim is described there.
"""

from __future__ import annotations

from .common import ExportError, select_run
from .container import export_system
from .container_model import SystemVariable, system_variables
from .ssp import export_ssp, fmpy_parameter_set, start_values_path

__all__ = [
    "ExportError",
    "SystemVariable",
    "export_ssp",
    "export_system",
    "fmpy_parameter_set",
    "select_run",
    "start_values_path",
    "system_variables",
]

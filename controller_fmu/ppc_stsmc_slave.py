"""FMU adapter of the proposed controller: ``PPC_STSMC`` (FMI 2.0 co-simulation).

Law: :class:`ppc_cosim.models.laws.ppc_stsmc.PpcStsmc` (paper eqs. 11-28); variables and
sampled-data semantics: :mod:`ppc_cosim.fmi.controller_slave`.
"""

from __future__ import annotations

from ppc_cosim.fmi.controller_slave import ControllerSlave
from ppc_cosim.models.laws.ppc_stsmc import PpcStsmc


class PPC_STSMC(ControllerSlave):  # noqa: N801 - the class name is the FMU's model identifier
    """Prescribed-performance adaptive super-twisting sliding-mode controller (paper eq. 26)."""

    law_class = PpcStsmc
    description = (
        "Prescribed-performance adaptive super-twisting sliding-mode controller of Vo, Truong, Kang"
        " (Sensors 2022, eqs. 11-28); sampled-data, nominal (Table 1) model"
    )

"""FMU adapter of the SMC baseline: ``SMC`` (FMI 2.0 co-simulation).

Law: :class:`ppc_cosim.models.laws.smc.Smc` (paper eq. 30); variables and sampled-data
semantics: :mod:`ppc_cosim.fmi.controller_slave`.
"""

from __future__ import annotations

from ppc_cosim.fmi.controller_slave import ControllerSlave
from ppc_cosim.models.laws.smc import Smc


class SMC(ControllerSlave):
    """Sliding-mode control on S0 = de + c01 e with nominal equivalent control (paper eq. 30)."""

    law_class = Smc
    description = "SMC baseline (Vo, Truong, Kang, Sensors 2022, eq. 30); sampled-data, nominal model"

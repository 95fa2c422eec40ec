"""FMU adapter of the FTSMC baseline: ``FTSMC`` (FMI 2.0 co-simulation).

Law: :class:`ppc_cosim.models.laws.ftsmc.Ftsmc` (paper eq. 32); variables and sampled-data
semantics: :mod:`ppc_cosim.fmi.controller_slave`.
"""

from __future__ import annotations

from ppc_cosim.fmi.controller_slave import ControllerSlave
from ppc_cosim.models.laws.ftsmc import Ftsmc


class FTSMC(ControllerSlave):
    """Fast terminal sliding-mode control on S2 = de + c21 e + c22 sig(e)^k22 (paper eq. 32)."""

    law_class = Ftsmc
    description = "FTSMC baseline (Vo, Truong, Kang, Sensors 2022, eq. 32); sampled-data, nominal model"

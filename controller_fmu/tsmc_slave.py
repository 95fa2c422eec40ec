"""FMU adapter of the TSMC baseline: ``TSMC`` (FMI 2.0 co-simulation).

Law: :class:`ppc_cosim.models.laws.tsmc.Tsmc` (paper eq. 31); variables and sampled-data
semantics: :mod:`ppc_cosim.fmi.controller_slave`.
"""

from __future__ import annotations

from ppc_cosim.fmi.controller_slave import ControllerSlave
from ppc_cosim.models.laws.tsmc import Tsmc


class TSMC(ControllerSlave):
    """Terminal sliding-mode control on S1 = de + c11 sig(e)^k11 (paper eq. 31)."""

    law_class = Tsmc
    description = "TSMC baseline (Vo, Truong, Kang, Sensors 2022, eq. 31); sampled-data, nominal model"

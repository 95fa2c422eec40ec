"""The four control laws as plain numpy (no FMI): the proposed PPC super-twisting
controller (paper eqs. 11-28) and the SMC, TSMC and FTSMC baselines (eqs. 30-32).

Each law: ``law.compute(t, q, dq, q_ref, dq_ref, ddq_ref)`` -> torque and
diagnostics from the inputs at t (no state change), then ``law.advance(h)``
integrates its internal states over the hold interval (forward Euler).
"""

from .common import ControlLaw, ControlOutput, GainConditionWarning, OutputSpec, sig
from .ftsmc import Ftsmc, FtsmcParameters
from .ppc_stsmc import PpcStsmc, PpcStsmcParameters
from .smc import Smc, SmcParameters
from .tsmc import Tsmc, TsmcParameters

__all__ = [
    "ControlLaw",
    "ControlOutput",
    "GainConditionWarning",
    "OutputSpec",
    "sig",
    "PpcStsmc",
    "PpcStsmcParameters",
    "Smc",
    "SmcParameters",
    "Tsmc",
    "TsmcParameters",
    "Ftsmc",
    "FtsmcParameters",
    "LAWS",
]

LAWS: dict[str, type[ControlLaw]] = {"PPC_STSMC": PpcStsmc, "SMC": Smc, "TSMC": Tsmc, "FTSMC": Ftsmc}
"""The laws by FMU model identifier."""

"""pythonfmu scripts of the controller FMUs (PPC_STSMC, SMC, TSMC, FTSMC).

Each script is a thin adapter over one law in :mod:`ppc_cosim.models.laws`;
``ppc-cosim build`` turns it into an FMU.
"""

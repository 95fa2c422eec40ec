"""pythonfmu scripts of the plant-side FMUs (Manipulator, Reference).

Each script is a thin adapter over :mod:`ppc_cosim.models.plant` or
:mod:`ppc_cosim.models.reference`; ``ppc-cosim build`` turns it into an FMU.
"""

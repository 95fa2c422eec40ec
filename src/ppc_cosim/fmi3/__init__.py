"""The FMI 3.0 edition of the package's slaves (pythonfmu3 0.3.4), shipped inside the FMI 3.0 FMUs.

The models and their FMI metadata are those of the FMI 2.0 slaves
(:mod:`ppc_cosim.fmi`): :class:`~ppc_cosim.fmi3.slave.Fmi3VectorSlave` publishes
each per-joint vector as one Float64 array variable with a fixed Dimension,
and :func:`~ppc_cosim.fmi3.bases.fmi3_edition` binds a plant_fmu/controller_fmu
script's class to it. docs/fmi3.md lists what it works around in pythonfmu3.
"""

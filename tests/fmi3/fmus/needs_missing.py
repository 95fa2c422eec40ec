"""A pythonfmu3 slave whose module imports a package the host lacks (tests/fmi3/test_traps.py, trap 6)."""

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Float64

import ppc_cosim_absent_package  # noqa: F401  (present only while the FMU is built)


class NeedsMissing(Fmi3Slave):
    """Needs ppc_cosim_absent_package."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, getter=lambda: 0.0))

    def do_step(self, current_time, step_size):
        return True

"""A pythonfmu3 slave ``Twin`` with the constant output y = 2 (tests/fmi3/test_traps.py, trap 5)."""

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Float64


class Twin(Fmi3Slave):
    """Output y = 2."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 2.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, getter=lambda: 0.0))
        self.register_variable(Float64("y", causality=Fmi3Causality.output))

    def do_step(self, current_time, step_size):
        return True

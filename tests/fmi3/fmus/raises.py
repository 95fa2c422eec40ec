"""A pythonfmu3 slave whose doStep raises (tests/fmi3/test_traps.py, trap 6)."""

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Float64


class Raises(Fmi3Slave):
    """doStep raises RuntimeError."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 1.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, getter=lambda: 0.0))
        self.register_variable(Float64("y", causality=Fmi3Causality.output))

    def do_step(self, current_time, step_size):
        raise RuntimeError("doStep fails")

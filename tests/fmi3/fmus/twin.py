"""A pythonfmu3 slave ``Twin`` with the constant output y = 1 (tests/fmi3/test_traps.py, traps 5 and 6).

The tests write variants of it: another y, a doStep that raises.
"""

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Float64


class Twin(Fmi3Slave):
    """Output y = 1."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 1.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, getter=lambda: 0.0))
        self.register_variable(Float64("y", causality=Fmi3Causality.output))

    def do_step(self, current_time, step_size):
        return True

"""TinyGain: a sampled-data feedback y = -k x (test FMU of the scenario tests).

In doStep(t, h) it reads its input x (its value at t) and outputs
y = -k x, held over [t, t + h]; before its first doStep y = 0.
"""

from pythonfmu import Fmi2Slave, Real
from slave_variables import declare


class TinyGain(Fmi2Slave):
    """y = -k x, computed at the sample instant and held."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        declare(self, "input", [(Real, "x", 0.0)])
        declare(self, "output", [(Real, "y", 0.0)])
        declare(self, "parameter", [(Real, "k", 2.0)])

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.y = -self.k * self.x
        return True

"""TinyGain: a sampled-data feedback y = -k x (test FMU of the scenario tests).

In doStep(t, h) it reads its input x (its value at t) and outputs
y = -k x, held over [t, t + h]; before its first doStep y = 0.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial


class TinyGain(Fmi2Slave):
    """y = -k x, computed at the sample instant and held."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.x = 0.0
        self.y = 0.0
        self.k = 2.0
        self.register_variable(
            Real("x", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous, initial=Fmi2Initial.exact)
        )
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(
            Real(
                "k",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                initial=Fmi2Initial.exact,
            )
        )

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.y = -self.k * self.x
        return True

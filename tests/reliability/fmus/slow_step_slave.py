"""SlowStep: x' = -x whose every doStep sleeps ``delay`` s (test FMU of the reliability tests).

Each doStep first appends a line to the file ``marker`` (if set), so a test sees the run stepping,
then sleeps: a signal sent during a run then almost surely arrives inside the FMU's own code.
"""

import time

from pythonfmu import Fmi2Slave, Real, String
from slave_variables import output_variable, parameter_variable


class SlowStep(Fmi2Slave):
    """x(t + h) = x(t) - h x(t), after ``delay`` s of sleep."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.x = 1.0
        self.delay = 0.01
        self.marker = ""
        self.register_variable(output_variable(Real, "x"))
        self.register_variable(parameter_variable(Real, "delay"))
        self.register_variable(parameter_variable(String, "marker"))

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.marker:
            with open(self.marker, "a", encoding="utf-8") as stream:
                stream.write(f"{current_time!r}\n")
        time.sleep(self.delay)
        self.x = self.x - step_size * self.x
        return True

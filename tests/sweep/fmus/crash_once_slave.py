"""CrashOnce: x' = -x (test FMU of the sweep tests) that can kill its host process.

At the first doStep with t >= crash_at: crash_mode 1 kills the process
(os._exit) if the file ``marker`` does not exist yet, after creating it (so
the retry of the same task on a fresh worker goes through); crash_mode 2
kills it every time. crash_mode 0 never crashes.
"""

import os

from pythonfmu import Fmi2Slave, Integer, Real, String
from slave_variables import output_variable, parameter_variable


class CrashOnce(Fmi2Slave):
    """x(t + h) = x(t) - h x(t), or the end of the process."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.x = 0.0
        self.x0 = 1.0
        self.crash_at = 0.05
        self.crash_mode = 0
        self.marker = ""
        self.register_variable(output_variable(Real, "x"))
        for kind, name in ((Real, "x0"), (Real, "crash_at"), (Integer, "crash_mode"), (String, "marker")):
            self.register_variable(parameter_variable(kind, name))

    def exit_initialization_mode(self) -> None:
        self.x = self.x0

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.crash_mode and current_time >= self.crash_at - 1e-12:
            if self.crash_mode == 2 or not os.path.exists(self.marker):
                with open(self.marker, "a", encoding="utf-8") as stream:
                    stream.write(f"crashed pid {os.getpid()}\n")
                os._exit(17)
        self.x = self.x - step_size * self.x
        return True

"""CrashOnce: x' = -x (test FMU of the sweep tests) that can kill its host process.

At the first doStep with t >= crash_at: crash_mode 1 kills the process
(os._exit) if the file ``marker`` does not exist yet, after creating it (so
the retry of the same task on a fresh worker goes through); crash_mode 2
kills it every time. crash_mode 0 never crashes.
"""

import os

from pythonfmu import Fmi2Slave, Integer, Real, String
from slave_variables import declare


class CrashOnce(Fmi2Slave):
    """x(t + h) = x(t) - h x(t), or the end of the process."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        declare(self, "output", [(Real, "x", 0.0)])
        parameters = [(Real, "x0", 1.0), (Real, "crash_at", 0.05), (Integer, "crash_mode", 0)]
        declare(self, "parameter", [*parameters, (String, "marker", "")])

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

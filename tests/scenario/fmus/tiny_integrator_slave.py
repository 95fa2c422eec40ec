"""TinyIntegrator: x' = u with u held over each step (test FMU of the scenario tests).

Input u; outputs x (its value at the FMU's current time) and t_seen (the
current communication point of the last doStep, s). Parameters: x0, and
fail_at / fail_mode to end a run on purpose: at the first doStep with
t >= fail_at, fail_mode 1 returns discard, 2 raises (fmi2Error). label
(String), flag (Boolean), count (Integer) and the Integer input mode_in
exist for type checks.
"""

from pythonfmu import Boolean, Fmi2Slave, Integer, Real, String
from pythonfmu.enums import Fmi2Status
from slave_variables import declare


class TinyIntegrator(Fmi2Slave):
    """x(t + h) = x(t) + h u."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        declare(self, "input", [(Real, "u", 0.0), (Integer, "mode_in", 0)])
        declare(self, "output", [(Real, "x", 0.0), (Real, "t_seen", -1.0)])
        parameters = [(Real, "x0", 1.0), (Real, "fail_at", -1.0), (Integer, "fail_mode", 0)]
        declare(self, "parameter", [*parameters, (String, "label", "tiny"), (Boolean, "flag", False)])
        declare(self, "parameter", [(Integer, "count", 3)])

    def exit_initialization_mode(self) -> None:
        if self.x0 < 0.0:
            self.log(f"{self.instance_name}: x0 = {self.x0!r} is invalid: expected x0 >= 0", Fmi2Status.error)
            raise ValueError("x0 < 0")
        self.x = self.x0

    def do_step(self, current_time: float, step_size: float) -> bool:
        if 0.0 <= self.fail_at <= current_time + 1e-12:
            if self.fail_mode == 1:
                message = f"{self.instance_name}: discard requested at t = {current_time:g}"
                self.log(message, Fmi2Status.warning)
                return False
            if self.fail_mode == 2:
                self.log(f"{self.instance_name}: failure requested at t = {current_time:g}", Fmi2Status.error)
                raise RuntimeError("requested failure")
        self.t_seen = current_time
        self.x = self.x + step_size * self.u
        return True

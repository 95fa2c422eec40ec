"""A tiny FMI 3.0 co-simulation slave (pythonfmu3) for the master's tests: arrays, scalars, a failure.

y = k u + offset (element-wise, u and y Float64 arrays of 3), x' = u[1] + u[2] + u[3] integrated by
explicit Euler over each step (x(t + h) = x(t) + h sum(u)), count = the number of steps taken.
seed (Int64) only exists for type checks. It logs an error and returns fmi3Error in the step that starts at t >= fail_at (if fail_at >= 0), and
asks to terminate the simulation in the step that starts at t >= stop_at (if stop_at >= 0).
Works around pythonfmu3 0.3.4: explicit array setters (its default calls np.reshape(newshape=)),
an independent ``time`` variable, nothing raised into the wrapper.
"""

from __future__ import annotations

import numpy as np
from pythonfmu3 import (
    Boolean,
    Dimension,
    Fmi3Causality,
    Fmi3Slave,
    Fmi3Status,
    Fmi3StepResult,
    Fmi3Variability,
    Float64,
    Int32,
    Int64,
    String,
)

N = 3


class Fmi3TinyVector(Fmi3Slave):
    """y = k u + offset, x' = sum(u), count of steps; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.description = "FMI 3.0 test FMU: array input u, array output y, parameters"
        self.time = 0.0
        self.u = np.array([0.5, 1.5, 2.5])
        self.y = np.zeros(N)
        self.k = 2.0
        self.offset = 0
        self.seed = 7
        self.negate = False
        self.label = "tiny"
        self.fail_at = -1.0
        self.stop_at = -1.0
        self.x = 0.0
        self.count = 0
        dims = [Dimension(start=str(N))]
        self.register_variable(
            Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous)
        )
        self.register_variable(
            Float64("u", causality=Fmi3Causality.input, variability=Fmi3Variability.continuous,
                    dimensions=dims, unit="m", setter=self._set_u)
        )
        self.register_variable(
            Float64("y", causality=Fmi3Causality.output, variability=Fmi3Variability.continuous,
                    dimensions=dims, unit="m", setter=self._set_y)
        )
        for name in ("k", "fail_at", "stop_at"):
            self.register_variable(
                Float64(name, causality=Fmi3Causality.parameter, variability=Fmi3Variability.tunable)
            )
        self.register_variable(Int32("offset", causality=Fmi3Causality.parameter,
                                     variability=Fmi3Variability.tunable))
        self.register_variable(Int64("seed", causality=Fmi3Causality.parameter,
                                     variability=Fmi3Variability.tunable))
        self.register_variable(Boolean("negate", causality=Fmi3Causality.parameter,
                                       variability=Fmi3Variability.tunable))
        self.register_variable(String("label", causality=Fmi3Causality.parameter,
                                      variability=Fmi3Variability.tunable))
        self.register_variable(Float64("x", causality=Fmi3Causality.output,
                                       variability=Fmi3Variability.continuous))
        self.register_variable(Int32("count", causality=Fmi3Causality.output,
                                     variability=Fmi3Variability.discrete))
        self._publish()

    def _set_u(self, values) -> None:
        self.u = np.asarray(values, dtype=float).reshape(N)

    def _set_y(self, values) -> None:
        self.y = np.asarray(values, dtype=float).reshape(N)

    def _publish(self) -> None:
        sign = -1.0 if self.negate else 1.0
        self.y = sign * self.k * self.u + self.offset

    def exit_initialization_mode(self) -> None:
        self._publish()

    def do_step(self, current_time: float, step_size: float) -> Fmi3StepResult:
        try:
            if 0.0 <= self.fail_at <= current_time:
                self.log(f"fail_at = {self.fail_at} reached at t = {current_time}", Fmi3Status.error)
                return Fmi3StepResult(status=Fmi3Status.error)
            self.x += step_size * float(np.sum(self.u))
            self.count += 1
            self.time = current_time + step_size
            self._publish()
            stop = 0.0 <= self.stop_at <= current_time
            return Fmi3StepResult(status=Fmi3Status.ok, terminateSimulation=stop)
        except Exception as exc:  # never raise into the wrapper (pythonfmu3 0.3.4 may crash the host)
            self.log(f"do_step failed: {exc}", Fmi3Status.error)
            return Fmi3StepResult(status=Fmi3Status.error)

"""The package's one error hierarchy.

Every error the package raises on purpose derives from :class:`PpcCosimError`,
so a caller (the command line, an FMU adapter, a test) can catch them all and
show the one-line message without a traceback.
"""

from __future__ import annotations


class PpcCosimError(Exception):
    """Base class of every error this package raises on purpose."""


class ParameterError(PpcCosimError, ValueError):
    """A parameter is out of its allowed range or has the wrong type/shape."""

    def __init__(self, field: str, value: object, expected: str) -> None:
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field} = {value!r} is invalid: expected {expected}")


class RobotDescriptionError(PpcCosimError):
    """A robot description (URDF) cannot be loaded or does not fit the use."""


class PrescribedPerformanceError(PpcCosimError):
    """A joint's normalised error reached the prescribed bound (paper eq. 13)."""

    def __init__(self, joint: int, time: float, eps: float, lower: float, upper: float) -> None:
        self.joint = joint
        self.time = time
        self.eps = eps
        self.bound = upper if eps >= upper else -lower
        side = "upper" if eps >= upper else "lower"
        super().__init__(
            f"prescribed performance violated at joint {joint} (1-based) at t = {time:.6g} s: "
            f"normalised error e/psi = {eps:.6g} reached the {side} bound {self.bound:.6g} "
            f"(allowed open interval (-{lower:g}, {upper:g}))"
        )


class NonFiniteError(PpcCosimError, FloatingPointError):
    """A value that must be finite (an input, a state) is NaN or infinite."""

    def __init__(self, what: str, time: float, values: object) -> None:
        self.what = what
        self.time = time
        super().__init__(f"{what} is not finite at t = {time:.6g} s: {values}")


class ScenarioError(PpcCosimError):
    """A scenario file is malformed or inconsistent with its FMUs."""


class FMUFileError(PpcCosimError):
    """An FMU file cannot be used (not a zip, wrong FMI version, ...)."""


class SimulationError(PpcCosimError):
    """A co-simulation ended early because an FMU failed."""

"""Variable declarations shared by the test FMUs (TinyIntegrator, TinyGain, CrashOnce).

Built into each FMU as a project file; the scripts import it by this (unique) module name.
"""

from collections.abc import Iterable
from typing import Any

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Initial
from pythonfmu.variables import ScalarVariable


def _variability(kind: type[ScalarVariable]) -> Fmi2Variability:
    """Continuous for Real, discrete for Integer, Boolean and String."""
    return Fmi2Variability.continuous if kind.__name__ == "Real" else Fmi2Variability.discrete


def input_variable(kind: type[ScalarVariable], name: str) -> ScalarVariable:
    """An input with an exact start value."""
    return kind(
        name, causality=Fmi2Causality.input, variability=_variability(kind), initial=Fmi2Initial.exact
    )


def output_variable(kind: type[ScalarVariable], name: str) -> ScalarVariable:
    """An output."""
    return kind(name, causality=Fmi2Causality.output, variability=_variability(kind))


def parameter_variable(kind: type[ScalarVariable], name: str) -> ScalarVariable:
    """A fixed parameter with an exact start value."""
    fixed = Fmi2Variability.fixed
    return kind(name, causality=Fmi2Causality.parameter, variability=fixed, initial=Fmi2Initial.exact)


def declare(
    slave: Fmi2Slave, causality: str, variables: Iterable[tuple[type[ScalarVariable], str, Any]]
) -> None:
    """Give ``slave`` each (kind, name, start value) as an attribute and register it, in order."""
    make = {"input": input_variable, "output": output_variable, "parameter": parameter_variable}[causality]
    for kind, name, start in variables:
        setattr(slave, name, start)
        slave.register_variable(make(kind, name))

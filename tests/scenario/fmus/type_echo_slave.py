"""TypeEcho: outputs, as Reals, the start values of one parameter of each FMI type (test FMU).

Parameters r (Real), i (Integer), b (Boolean), e (Integer here; the start-value test
declares it an Enumeration in the model description) and s (String). After
initialisation and every step the Real outputs are r_out = r, i_out = i,
b_out = 1 or 0, e_out = e and s_out = the sum of the code points of s.
"""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial

_PARAMETER = {
    "causality": Fmi2Causality.parameter,
    "variability": Fmi2Variability.fixed,
    "initial": Fmi2Initial.exact,
}
_OUTPUT = {"causality": Fmi2Causality.output, "variability": Fmi2Variability.continuous}


class TypeEcho(Fmi2Slave):
    """Echo typed parameters on Real outputs."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.r, self.i, self.b, self.e, self.s = 0.5, 1, False, 1, "a"
        self.r_out = self.i_out = self.b_out = self.e_out = self.s_out = 0.0
        self.register_variable(Real("r", **_PARAMETER))
        self.register_variable(Integer("i", **_PARAMETER))
        self.register_variable(Boolean("b", **_PARAMETER))
        self.register_variable(Integer("e", **_PARAMETER))
        self.register_variable(String("s", **_PARAMETER))
        for name in ("r_out", "i_out", "b_out", "e_out", "s_out"):
            self.register_variable(Real(name, **_OUTPUT))

    def _echo(self) -> None:
        self.r_out, self.i_out, self.e_out = float(self.r), float(self.i), float(self.e)
        self.b_out = 1.0 if self.b else 0.0
        self.s_out = float(sum(map(ord, self.s)))

    def exit_initialization_mode(self) -> None:
        self._echo()

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._echo()
        return True

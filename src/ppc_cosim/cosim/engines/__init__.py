"""Co-simulation engines besides the FMPy master (:func:`ppc_cosim.cosim.master.simulate`).

An engine is a function ``engine(plan, recorder, progress) -> Outcome``
(docs/scenarios.md, "Engines"). The ones here depend on optional or heavy
packages, so :mod:`ppc_cosim.cosim.runner` registers them as :class:`LazyEngine`
entries: the engine's module is imported on first use only, and that
module imports its third-party package only inside the run.

An engine module may define ``check_scenario(scenario)``: it raises
:class:`EngineError` (one line) for a scenario the engine cannot run, and
``ppc-cosim run`` calls it before anything runs.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from ...errors import PpcCosimError

__all__ = ["EngineError", "LazyEngine"]


class EngineError(PpcCosimError):
    """An engine cannot run this scenario, or its package is missing."""


class LazyEngine:
    """An engine given by the name of its module, imported on the first call.

    The module defines ``simulate(plan, recorder, progress) -> Outcome`` and
    optionally ``check_scenario(scenario)``.
    """

    def __init__(self, module: str, function: str = "simulate") -> None:
        self.module_name = module
        self.function = function
        self._module: ModuleType | None = None

    def load(self) -> ModuleType:
        """The engine's module (imported once)."""
        if self._module is None:
            self._module = importlib.import_module(self.module_name)
        return self._module

    def __call__(self, plan, recorder=None, progress=None):
        return getattr(self.load(), self.function)(plan, recorder, progress)

    def check_scenario(self, scenario) -> None:
        """Raise EngineError if the engine cannot run ``scenario`` (a no-op if the module has no check)."""
        check = getattr(self.load(), "check_scenario", None)
        if check is not None:
            check(scenario)

    def __repr__(self) -> str:
        return f"LazyEngine({self.module_name!r}, {self.function!r})"

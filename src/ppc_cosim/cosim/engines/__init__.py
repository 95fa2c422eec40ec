"""The co-simulation engines by name, looked up in one place: :func:`engine_named`.

An engine is a function ``engine(plan, recorder, progress) -> Outcome``
(docs/scenarios.md, "Engines"): ``"fmpy"`` is the project's FMPy master
(:func:`ppc_cosim.cosim.master.simulate`), ``"libcosim"`` the Open
Simulation Platform's (:mod:`ppc_cosim.cosim.engines.libcosim`, Jacobi
only). Each is a :class:`LazyEngine`: its module is imported on first use
only, and libcosim's imports its third-party package only inside the run.

An engine module may define ``check_scenario(scenario)``: it raises
:class:`EngineError` (one line) for a scenario the engine cannot run, and
``ppc-cosim run`` calls it before anything runs.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from types import ModuleType
from typing import TYPE_CHECKING

from ...errors import PpcCosimError

if TYPE_CHECKING:
    from ..outcome import Outcome, ProgressFn, Recorder
    from ..scenario import RunPlan, Scenario

__all__ = ["ENGINES", "Engine", "EngineError", "LazyEngine", "engine_named"]

Engine = Callable[["RunPlan", "Recorder | None", "ProgressFn | None"], "Outcome"]


class EngineError(PpcCosimError):
    """An engine cannot run this scenario, or its package is missing, or there is no engine of that name."""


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

    def __call__(
        self, plan: RunPlan, recorder: Recorder | None = None, progress: ProgressFn | None = None
    ) -> Outcome:
        return getattr(self.load(), self.function)(plan, recorder, progress)

    def check_scenario(self, scenario: Scenario) -> None:
        """Raise EngineError if the engine cannot run ``scenario`` (a no-op if the module has no check)."""
        check = getattr(self.load(), "check_scenario", None)
        if check is not None:
            check(scenario)

    def __repr__(self) -> str:
        return f"LazyEngine({self.module_name!r}, {self.function!r})"


ENGINES: dict[str, LazyEngine] = {
    "fmpy": LazyEngine("ppc_cosim.cosim.master"),
    "libcosim": LazyEngine("ppc_cosim.cosim.engines.libcosim"),
}
"""The engines by name; "fmpy" is the default."""


def engine_named(name: str) -> LazyEngine:
    """The engine called ``name`` (EngineError, one line, if there is none)."""
    try:
        return ENGINES[name]
    except KeyError:
        raise EngineError(f"unknown engine {name!r}: expected one of {', '.join(sorted(ENGINES))}") from None

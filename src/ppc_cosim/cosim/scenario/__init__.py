"""Scenario files (TOML): what to co-simulate, and their validation.

Three steps, all before anything runs:

* :func:`load_scenario` reads the file and checks its structure (known keys,
  types, instance names, the experiment grid) without opening an FMU
  (:mod:`.loader`; the ``[sweep]`` table in :mod:`.sweep_table`);
* :func:`plan_runs` reads the model description of every FMU the scenario
  names and resolves variables, connections, start values and recorded
  columns into one :class:`RunPlan` per run (a list of FMUs for an instance
  means one run per FMU) (:mod:`.resolve`);
* :func:`plan_sweep` resolves the optional ``[sweep]`` table (a grid or a
  seeded Monte Carlo over start values) into one :class:`SweepRun` per
  (point, run), each holding a :class:`RunPlan` with the changed start values
  (:mod:`.sweep_plan`).

The dataclasses are in :mod:`.model`. Every error is a
:class:`~ppc_cosim.errors.ScenarioError` whose one-line message names the
file, the key and what was expected. The format is documented in
docs/scenarios.md, the ``[sweep]`` table in docs/robustness.md.
"""

from .loader import load_scenario
from .model import (
    ALGORITHMS,
    ConnectionSpec,
    Experiment,
    InstancePlan,
    InstanceSpec,
    MetricsSpec,
    RunPlan,
    Scenario,
    SweepParameter,
    SweepRun,
    SweepSpec,
)
from .resolve import plan_runs
from .sweep_plan import plan_sweep
from .sweep_table import SWEEP_MODES

__all__ = [
    "ALGORITHMS",
    "Experiment",
    "InstanceSpec",
    "ConnectionSpec",
    "MetricsSpec",
    "Scenario",
    "InstancePlan",
    "RunPlan",
    "SWEEP_MODES",
    "SweepParameter",
    "SweepSpec",
    "SweepRun",
    "load_scenario",
    "plan_runs",
    "plan_sweep",
]

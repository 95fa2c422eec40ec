"""The data model of a scenario: the parsed file, the resolved runs and the sweep's runs.

Plain frozen dataclasses. :class:`Scenario` and what it holds come from
reading the file (:func:`~ppc_cosim.cosim.scenario.load_scenario`);
:class:`RunPlan`, :class:`InstancePlan` and :class:`SweepRun` from resolving
it against the FMUs' model descriptions (:func:`~ppc_cosim.cosim.scenario.plan_runs`,
:func:`~ppc_cosim.cosim.scenario.plan_sweep`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ...errors import ScenarioError
from ..fmu_loader import FmuVariable

ALGORITHMS = ("gauss-seidel", "jacobi")
"""Master algorithms; the first is the default."""


# --- the parsed scenario --------------------------------------------------------------
@dataclass(frozen=True)
class Experiment:
    """The communication grid t_k = start + k step, k = 0..steps (s)."""

    start: float
    stop: float
    step: float
    steps: int

    def time(self, k: int) -> float:
        """t_k = start + k step, from the integer counter (no accumulated rounding), s."""
        return self.start + k * self.step


def experiment_grid(start: float, stop: float, step: float, where: str) -> Experiment:
    """The grid from start to stop (s) in steps of ``step`` (s); ScenarioError (prefixed ``where``)
    unless the three are finite, step > 0 and above the times' floating-point resolution
    (t + step != t at start and stop), and stop - start is a whole number (>= 1) of steps."""
    for key, value in (("start", start), ("stop", stop), ("step", step)):
        if not math.isfinite(value):
            raise ScenarioError(f"{where}: {key} = {value!r}; expected a finite number of seconds")
    if step <= 0.0:
        raise ScenarioError(f"{where}: step = {step!r}; expected a communication step > 0 s")
    span = stop - start
    if span <= 0.0:
        raise ScenarioError(f"{where}: stop = {stop!r} is not after start = {start!r}; expected stop > start")
    if start + step == start or stop + step == stop or not math.isfinite(span):
        raise ScenarioError(
            f"{where}: step = {step!r} is below the resolution of the times from {start!r} to {stop!r} s "
            f"(t + step == t); expected a step above {math.ulp(max(abs(start), abs(stop))):.3g} s"
        )
    steps = round(span / step)
    if steps < 1 or abs(steps * step - span) > 1e-9 * max(1.0, abs(span)):
        raise ScenarioError(
            f"{where}: stop - start = {span!r} s is not a whole number of steps of {step!r} s; "
            "expected a multiple of the step"
        )
    return Experiment(start=start, stop=start + steps * step, step=step, steps=steps)


@dataclass(frozen=True)
class InstanceSpec:
    """One FMU instance: its name, its FMU file(s) and its start values (in file order).

    ``run_start``: (run name, start values) for an instance with a list of FMUs: the values a run
    sets on top of ``start`` (a variable named in both takes the run's value). ``overrides``: the
    command line's ``--set`` values as (run, or None for every run, key, variable, value), on top of
    both (:mod:`.overrides`).
    """

    name: str
    fmus: tuple[Path, ...]
    start: tuple[tuple[str, Any], ...] = ()
    run_start: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()
    overrides: tuple[tuple[str | None, str, str, Any], ...] = ()

    def for_run(self, fmu: Path) -> InstanceSpec:
        """This instance played by ``fmu`` alone: its run's ``run_start`` values folded into ``start``."""
        start = tuple((name, value) for _, name, value in self.start_of_run(fmu.stem))
        return InstanceSpec(name=self.name, fmus=(fmu,), start=start)

    def start_of_run(self, run: str) -> tuple[tuple[str, str, Any], ...]:
        """(key, variable, value) of the run's start values, in layers: ``start``, the run's
        ``run_start``, ``--set`` for every run, ``--set`` for this run; a later layer's variable
        replaces an earlier one's."""
        base = f"instances.{self.name}"
        layers = [
            [(f"{base}.start.{n}", n, v) for n, v in self.start],
            [(f"{base}.run_start.{run}.{n}", n, v) for n, v in dict(self.run_start).get(run, ())],
            [(key, n, v) for r, key, n, v in self.overrides if r is None],
            [(key, n, v) for r, key, n, v in self.overrides if r == run],
        ]
        result: list[tuple[str, str, Any]] = []
        for i, layer in enumerate(layers):
            later = {n for above in layers[i + 1 :] for _, n, _ in above}
            result += [item for item in layer if item[1] not in later]
        return tuple(result)


def varied_instance(instances: tuple[InstanceSpec, ...]) -> InstanceSpec | None:
    """The instance with a list of FMUs (one run each), if any."""
    return next((i for i in instances if len(i.fmus) > 1), None)


@dataclass(frozen=True)
class ConnectionSpec:
    """``source`` (instance.output) feeds ``target`` (instance.input); ``key`` locates it in the file."""

    source: str
    target: str
    key: str


@dataclass(frozen=True)
class MetricsSpec:
    """Which instances play plant, reference and controller for the metrics, and their settings.

    window: the RMS/chattering window (s); transient: the start of "after the
    transient" (s); convergence_threshold: |e_j| bound (rad); psi0, psi_inf,
    mu, dl, du: the envelope of paper eq. 12-13 (rad, rad, 1/s, 1, 1).
    """

    plant: str | None = None
    reference: str | None = None
    controller: str | None = None
    window: tuple[float, float] = (6.0, 20.0)
    transient: float = 6.0
    convergence_threshold: float | tuple[float, ...] = 1.0e-3
    psi0: tuple[float, ...] | None = (0.34, 0.15, 0.30)
    psi_inf: float | tuple[float, ...] = 1.0e-3
    mu: float = 1.5
    dl: float = 1.0
    du: float = 1.0


@dataclass(frozen=True)
class SweepParameter:
    """One swept start value of the ``[sweep]`` table.

    ``target`` is ``instance.variable`` (a scalar, or a vector base name for
    every element); ``apply`` is ``"value"`` (the swept number is the start
    value) or ``"scale"`` (it multiplies the base value: the scenario's start
    value, else the FMU's default). Exactly one of ``values`` (a grid axis, or
    the choices of a Monte Carlo draw) and ``distribution`` (``("uniform",
    low, high)`` or ``("normal", mean, std)``, Monte Carlo only) is set. A
    value of a vector variable is one value for every element or a tuple of
    one per element. ``label`` names the sweep.csv column; ``key`` locates the
    parameter in the file; ``kind`` is the key that gave the values (values,
    linspace, uniform or normal).
    """

    target: str
    instance: str
    variable: str
    apply: str
    values: tuple[Any, ...] | None
    distribution: tuple[str, float, float] | None
    label: str
    key: str
    kind: str = "values"


@dataclass(frozen=True)
class SweepSpec:
    """The ``[sweep]`` table: a grid (every combination of the parameters' values, the first
    parameter varying slowest) or ``samples`` seeded Monte Carlo draws, for each of ``runs``
    (None: every run of the scenario)."""

    mode: str
    parameters: tuple[SweepParameter, ...]
    runs: tuple[str, ...] | None = None
    samples: int | None = None
    seed: int = 0

    @property
    def labels(self) -> list[str]:
        """The sweep.csv column of each parameter, in file order."""
        return [p.label for p in self.parameters]

    def points(self) -> list[tuple[Any, ...]]:
        """The swept values of every point: one value (or scale factor) per parameter.

        Grid: the Cartesian product in file order (the last parameter varies
        fastest). Monte Carlo: numpy's PCG64 generator seeded with ``seed``
        draws sample by sample, parameter by parameter in file order, so the
        first k samples do not change when ``samples`` grows.
        """
        if self.mode == "grid":
            return list(itertools.product(*(p.values or () for p in self.parameters)))
        import numpy as np

        rng = np.random.Generator(np.random.PCG64(self.seed))
        points = []
        for _ in range(self.samples or 0):
            point = []
            for p in self.parameters:
                if p.distribution is None:
                    choices = p.values or ()  # a Monte Carlo parameter has values or a distribution
                    point.append(choices[int(rng.integers(len(choices)))])
                elif p.distribution[0] == "uniform":
                    point.append(float(rng.uniform(p.distribution[1], p.distribution[2])))
                else:
                    point.append(float(rng.normal(p.distribution[1], p.distribution[2])))
            points.append(tuple(point))
        return points


@dataclass(frozen=True)
class Scenario:
    """A parsed, structurally valid scenario file."""

    path: Path
    name: str
    description: str
    experiment: Experiment
    algorithm: str
    order: tuple[str, ...]
    instances: tuple[InstanceSpec, ...]
    connections: tuple[ConnectionSpec, ...]
    record: tuple[tuple[str, tuple[str, ...]], ...]
    metrics: MetricsSpec
    sweep: SweepSpec | None = None
    metrics_given: tuple[str, ...] = ()
    """The [metrics] settings the file gives (the others are MetricsSpec's defaults)."""
    paper_table4: bool = False
    """The file's ``paper_table4 = true``: one of the paper's scenarios, whose RMS errors are printed
    beside the paper's Table 4."""
    robot: Path | None = None
    """The URDF the package's FMUs of this scenario are built for when missing (None: the paper's arm)."""

    def instance(self, name: str) -> InstanceSpec:
        """The instance called ``name``."""
        return next(i for i in self.instances if i.name == name)

    @property
    def varied(self) -> InstanceSpec | None:
        """The instance with a list of FMUs (one run each), if any."""
        return varied_instance(self.instances)

    def runs(self) -> list[tuple[str, dict[str, Path]]]:
        """[(run name, {instance: FMU file})]: one per FMU of the varied instance, else one."""
        varied = self.varied
        if varied is None:
            return [(self.name, {i.name: i.fmus[0] for i in self.instances})]
        return [
            (fmu.stem, {i.name: (fmu if i is varied else i.fmus[0]) for i in self.instances})
            for fmu in varied.fmus
        ]

    def with_options(
        self,
        algorithm: str | None = None,
        stop: float | None = None,
        fmu_dir: str | Path | None = None,
        step: float | None = None,
        overrides: Sequence[str] = (),
    ) -> Scenario:
        """A copy with the master algorithm, the stop time, the communication step, the FMU folder or
        start values (``--set`` texts, :mod:`.overrides`) overridden."""
        scenario = self
        if algorithm is not None:
            if algorithm not in ALGORITHMS:
                raise ScenarioError(
                    f"master algorithm {algorithm!r}: expected one of {', '.join(ALGORITHMS)}"
                )
            scenario = replace(scenario, algorithm=algorithm)
        if stop is not None or step is not None:
            scenario = replace(scenario, experiment=_overridden_grid(scenario, stop, step))
        if fmu_dir is not None:
            folder = _fmu_folder(fmu_dir)
            instances = tuple(
                replace(i, fmus=tuple(folder / f.name for f in i.fmus)) for i in scenario.instances
            )
            scenario = replace(scenario, instances=instances)
        if overrides:
            from .overrides import with_start_overrides

            scenario = with_start_overrides(scenario, overrides)
        return scenario


def _overridden_grid(scenario: Scenario, stop: float | None, step: float | None) -> Experiment:
    """The experiment with --stop and/or --step (s), checked like the file's values."""
    e = scenario.experiment
    flags = " and ".join(f for f, v in (("--stop", stop), ("--step", step)) if v is not None)
    for flag, value, what in (("--stop", stop, "stop time"), ("--step", step, "communication step")):
        if value is not None and not math.isfinite(value):
            raise ScenarioError(f"{scenario.path}: {flag} {value!r}: expected a finite {what} in s")
    new_stop = e.stop if stop is None else float(stop)
    new_step = e.step if step is None else float(step)
    return experiment_grid(e.start, new_stop, new_step, f"{scenario.path}: {flags}")


def resolved_path(path: Path) -> Path:
    """``path`` absolute, its symbolic links resolved; ValueError (a phrase for a message) for a link
    loop or a NUL character."""
    try:
        return path.resolve()
    except RuntimeError:  # Python 3.11: "Symlink loop from ..."
        raise ValueError("is a symbolic link loop") from None
    except ValueError:
        raise ValueError("holds a NUL character") from None
    except OSError as exc:  # ELOOP from later Pythons
        raise ValueError(f"cannot be resolved ({exc.strerror})") from None


def _fmu_folder(fmu_dir: str | Path) -> Path:
    """The --fmus folder, resolved (it may not exist yet: the paper command builds into it)."""
    try:
        folder = resolved_path(Path(fmu_dir))
    except ValueError as exc:
        raise ScenarioError(f"--fmus {str(fmu_dir)!r} {exc}; expected a folder of FMU files") from None
    if folder.exists() and not folder.is_dir():
        raise ScenarioError(f"--fmus {str(fmu_dir)!r} is not a folder; expected a folder of FMU files")
    return folder


# --- the resolved runs ----------------------------------------------------------------
@dataclass(frozen=True)
class InstancePlan:
    """One instance of one run, resolved against its FMU's model description.

    ``inputs``: the connected inputs (set by the master before each step);
    ``reads``: the variables read after each step (every output, then the
    recorded inputs); ``start_values``: (variable, value) set in
    initialisation mode; ``start_keys``: (variable name, the scenario key
    that gave its start value), for the message of an FMU refusing it.
    """

    name: str
    fmu: Path
    model_identifier: str
    guid: str
    start_values: tuple[tuple[FmuVariable, Any], ...]
    inputs: tuple[FmuVariable, ...]
    reads: tuple[FmuVariable, ...]
    start_keys: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class RunPlan:
    """Everything the master needs for one run; plain data (picklable for a process pool).

    ``sources[i]``: for each connected input of instance i, the index of its
    source in the master's value vector (the concatenation of every
    instance's ``reads``). ``columns``: (CSV column name, value index).
    """

    name: str
    scenario: Path
    experiment: Experiment
    algorithm: str
    order: tuple[int, ...]
    instances: tuple[InstancePlan, ...]
    sources: tuple[tuple[int, ...], ...]
    columns: tuple[tuple[str, int], ...]
    metrics: MetricsSpec = field(default_factory=MetricsSpec)

    @property
    def column_names(self) -> list[str]:
        """The CSV header: time, then instance.variable."""
        return ["time", *(name for name, _ in self.columns)]


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: point ``point`` (its swept ``values``, one per parameter, as in the
    file: a value or a scale factor) for the scenario's run ``run``; ``plan`` is that run's
    RunPlan with the swept start values set (picklable, for a Dask worker)."""

    point: int
    run: str
    values: tuple[Any, ...]
    plan: RunPlan

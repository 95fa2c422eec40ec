"""Scenario files (TOML): what to co-simulate, and their validation.

Two stages, both before anything runs:

* :func:`load_scenario` reads the file and checks its structure (known keys,
  types, instance names, the experiment grid);
* :func:`plan_runs` reads the model description of every FMU the scenario
  names and resolves variables, connections, start values and recorded
  columns into one :class:`RunPlan` per run (a list of FMUs for an instance
  means one run per FMU);
* :func:`plan_sweep` resolves the optional ``[sweep]`` table (a grid or a
  seeded Monte Carlo over start values) into one :class:`SweepRun` per
  (point, run), each holding a :class:`RunPlan` with the changed start values.

Every error is a :class:`~ppc_cosim.errors.ScenarioError` whose one-line
message names the file, the key and what was expected. The format is
documented in docs/scenarios.md, the ``[sweep]`` table in docs/robustness.md.
"""

from __future__ import annotations

import difflib
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import FMUFileError, ScenarioError
from .fmu_loader import FmuInfo, FmuVariable, read_fmu_description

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

ALGORITHMS = ("gauss-seidel", "jacobi")
"""Master algorithms; the first is the default."""

TOP_KEYS = (
    "name",
    "description",
    "experiment",
    "master",
    "instances",
    "connections",
    "record",
    "metrics",
    "sweep",
)
EXPERIMENT_KEYS = ("start", "stop", "step")
MASTER_KEYS = ("algorithm", "order")
INSTANCE_KEYS = ("fmu", "start")
CONNECTION_KEYS = ("from", "to")
METRICS_KEYS = (
    "plant",
    "reference",
    "controller",
    "window",
    "transient",
    "convergence_threshold",
    "psi0",
    "psi_inf",
    "mu",
    "dl",
    "du",
)
SWEEP_KEYS = ("mode", "runs", "samples", "seed", "parameters")
SWEEP_PARAMETER_KEYS = ("values", "linspace", "uniform", "normal", "apply", "label")
SWEEP_MODES = ("grid", "monte-carlo")
"""Sweep modes; the first is the default."""
SWEEP_APPLY = ("value", "scale")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_ELEMENT = re.compile(r"^(.*)\[(\d+)\]$")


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


@dataclass(frozen=True)
class InstanceSpec:
    """One FMU instance: its name, its FMU file(s) and its start values (in file order)."""

    name: str
    fmus: tuple[Path, ...]
    start: tuple[tuple[str, Any], ...] = ()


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
            return list(itertools.product(*(p.values for p in self.parameters)))
        import numpy as np

        rng = np.random.Generator(np.random.PCG64(self.seed))
        points = []
        for _ in range(self.samples or 0):
            point = []
            for p in self.parameters:
                if p.distribution is None:
                    point.append(p.values[int(rng.integers(len(p.values)))])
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

    def instance(self, name: str) -> InstanceSpec:
        """The instance called ``name``."""
        return next(i for i in self.instances if i.name == name)

    @property
    def varied(self) -> InstanceSpec | None:
        """The instance with a list of FMUs (one run each), if any."""
        return next((i for i in self.instances if len(i.fmus) > 1), None)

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
        self, algorithm: str | None = None, stop: float | None = None, fmu_dir: str | Path | None = None
    ) -> Scenario:
        """A copy with the master algorithm, the stop time or the FMU folder overridden."""
        scenario = self
        if algorithm is not None:
            if algorithm not in ALGORITHMS:
                raise ScenarioError(
                    f"master algorithm {algorithm!r}: expected one of {', '.join(ALGORITHMS)}"
                )
            scenario = replace(scenario, algorithm=algorithm)
        if stop is not None:
            e = scenario.experiment
            experiment = _experiment_grid(e.start, float(stop), e.step, f"{scenario.path}: --stop")
            scenario = replace(scenario, experiment=experiment)
        if fmu_dir is not None:
            folder = Path(fmu_dir).resolve()
            instances = tuple(
                replace(i, fmus=tuple(folder / f.name for f in i.fmus)) for i in scenario.instances
            )
            scenario = replace(scenario, instances=instances)
        return scenario


# --- the resolved runs ----------------------------------------------------------------
@dataclass(frozen=True)
class InstancePlan:
    """One instance of one run, resolved against its FMU's model description.

    ``inputs``: the connected inputs (set by the master before each step);
    ``reads``: the variables read after each step (every output, then the
    recorded inputs); ``start_values``: (variable, value) set in
    initialisation mode.
    """

    name: str
    fmu: Path
    model_identifier: str
    guid: str
    start_values: tuple[tuple[FmuVariable, Any], ...]
    inputs: tuple[FmuVariable, ...]
    reads: tuple[FmuVariable, ...]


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


# --- stage 1: the file ----------------------------------------------------------------
class _File:
    """Error helper: every message starts with the file name and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, key: str, problem: str, expected: str) -> ScenarioError:
        return ScenarioError(f"{self.path}: {key}: {problem}; expected {expected}")

    def keys(self, table: dict, allowed: tuple[str, ...], where: str) -> None:
        for key in table:
            if key not in allowed:
                hint = difflib.get_close_matches(key, allowed, n=1)
                extra = f" (did you mean {hint[0]!r}?)" if hint else ""
                raise self.error(
                    f"{where}{key}" if where else key,
                    f"unknown key{extra}",
                    f"one of {', '.join(allowed)}",
                )

    def table(self, value: Any, key: str) -> dict:
        if not isinstance(value, dict):
            raise self.error(key, f"is {_kind(value)}", "a table")
        return value

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.error(key, f"is {_kind(value)}", "a non-empty string")
        return value

    def number(self, value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.error(key, f"is {_kind(value)}", "a finite number")
        return float(value)

    def numbers(self, value: Any, key: str, size: int | None = None) -> tuple[float, ...]:
        if not isinstance(value, list) or not value or (size is not None and len(value) != size):
            count = f"a list of {size} numbers" if size else "a non-empty list of numbers"
            raise self.error(key, f"is {_kind(value)}", count)
        return tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(value))

    def strings(self, value: Any, key: str, allow_empty: bool = False) -> tuple[str, ...]:
        if not isinstance(value, list) or (not value and not allow_empty):
            raise self.error(key, f"is {_kind(value)}", "a list of strings")
        return tuple(self.string(v, f"{key}[{i}]") for i, v in enumerate(value))


def _kind(value: Any) -> str:
    """A short description of a TOML value for messages."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}" if value else "an empty string"
    if isinstance(value, list):
        return f"a list of {len(value)} item(s)"
    if isinstance(value, dict):
        return "a table"
    return f"a {type(value).__name__}"


def _experiment_grid(start: float, stop: float, step: float, where: str) -> Experiment:
    if step <= 0.0:
        raise ScenarioError(f"{where}: step = {step!r}; expected a communication step > 0 s")
    span = stop - start
    if span <= 0.0:
        raise ScenarioError(f"{where}: stop = {stop!r} is not after start = {start!r}; expected stop > start")
    steps = round(span / step)
    if steps < 1 or abs(steps * step - span) > 1e-9 * max(1.0, abs(span)):
        raise ScenarioError(
            f"{where}: stop - start = {span!r} s is not a whole number of steps of {step!r} s; "
            "expected a multiple of the step"
        )
    return Experiment(start=start, stop=start + steps * step, step=step, steps=steps)


def load_scenario(path: str | Path) -> Scenario:
    """Read and structurally validate a scenario file (no FMU is opened)."""
    path = Path(path)
    f = _File(path)
    try:
        with path.open("rb") as stream:
            data = tomllib.load(stream)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the file: {exc.strerror}") from None
    f.keys(data, TOP_KEYS, "")
    base = path.resolve().parent

    name = f.string(data.get("name", path.stem), "name")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise f.error("description", f"is {_kind(description)}", "a string")

    if "experiment" not in data:
        raise f.error("experiment", "missing", "an [experiment] table with stop and step")
    exp = f.table(data["experiment"], "experiment")
    f.keys(exp, EXPERIMENT_KEYS, "experiment.")
    for required in ("stop", "step"):
        if required not in exp:
            raise f.error(f"experiment.{required}", "missing", "a number of seconds")
    experiment = _experiment_grid(
        f.number(exp.get("start", 0.0), "experiment.start"),
        f.number(exp["stop"], "experiment.stop"),
        f.number(exp["step"], "experiment.step"),
        f"{path}: experiment",
    )

    if "instances" not in data:
        raise f.error("instances", "missing", "an [instances.NAME] table per FMU instance")
    instances = _instances(f, f.table(data["instances"], "instances"), base)
    names = [i.name for i in instances]

    algorithm, order = _master(f, data.get("master", {}), names)
    connections = _connections(f, data.get("connections", []), names)
    record = _record(f, data.get("record", {}), names)
    metrics = _metrics(f, data.get("metrics", {}), names)
    run_names = _run_names(name, instances)
    sweep = _sweep(f, data["sweep"], names, run_names) if "sweep" in data else None
    return Scenario(
        path=path,
        name=name,
        description=description,
        experiment=experiment,
        algorithm=algorithm,
        order=order,
        instances=instances,
        connections=connections,
        record=record,
        metrics=metrics,
        sweep=sweep,
    )


def _run_names(name: str, instances: tuple[InstanceSpec, ...]) -> list[str]:
    """The run names Scenario.runs() will give (before the Scenario exists)."""
    varied = next((i for i in instances if len(i.fmus) > 1), None)
    return [name] if varied is None else [fmu.stem for fmu in varied.fmus]


def _instances(f: _File, table: dict, base: Path) -> tuple[InstanceSpec, ...]:
    if not table:
        raise f.error("instances", "is empty", "at least one [instances.NAME] table")
    result = []
    varied = None
    for name, spec in table.items():
        key = f"instances.{name}"
        if not _NAME.match(name):
            raise f.error(key, f"instance name {name!r} is not an identifier", "letters, digits, _")
        spec = f.table(spec, key)
        f.keys(spec, INSTANCE_KEYS, f"{key}.")
        if "fmu" not in spec:
            raise f.error(f"{key}.fmu", "missing", "an FMU file (or a list of them, one run each)")
        raw = spec["fmu"]
        files = (f.string(raw, f"{key}.fmu"),) if isinstance(raw, str) else f.strings(raw, f"{key}.fmu")
        fmus = tuple((base / file).resolve() for file in files)
        if len(fmus) > 1:
            if varied is not None:
                raise f.error(
                    f"{key}.fmu",
                    f"a second list of FMUs (instances.{varied}.fmu is one already)",
                    "a list of FMUs on one instance only (one run per FMU)",
                )
            varied = name
            stems = [p.stem for p in fmus]
            dup = next((s for s in stems if stems.count(s) > 1), None)
            if dup:
                raise f.error(
                    f"{key}.fmu", f"two FMUs named {dup}", "distinct file names (they name the runs)"
                )
        start = f.table(spec.get("start", {}), f"{key}.start")
        for var, value in start.items():
            _check_start_value(f, f"{key}.start.{var}", value)
        items = tuple((var, tuple(v) if isinstance(v, list) else v) for var, v in start.items())
        result.append(InstanceSpec(name=name, fmus=fmus, start=items))
    return tuple(result)


def _check_start_value(f: _File, key: str, value: Any) -> None:
    items = value if isinstance(value, list) else [value]
    if not items:
        raise f.error(key, "is an empty list", "a value or a list of values")
    for item in items:
        if isinstance(item, dict | list) or not isinstance(item, bool | int | float | str):
            raise f.error(key, f"holds {_kind(item)}", "a number, boolean, string or a list of them")


def _master(f: _File, value: Any, names: list[str]) -> tuple[str, tuple[str, ...]]:
    if isinstance(value, str):
        value = {"algorithm": value}
        where = "master"
    else:
        value = f.table(value, "master")
        where = "master.algorithm"
    f.keys(value, MASTER_KEYS, "master.")
    algorithm = value.get("algorithm", ALGORITHMS[0])
    if algorithm not in ALGORITHMS:
        raise f.error(where, f"is {_kind(algorithm)}", f"one of {', '.join(map(repr, ALGORITHMS))}")
    if "order" not in value:
        return algorithm, tuple(names)
    order = f.strings(value["order"], "master.order")
    for i, name in enumerate(order):
        if name not in names:
            raise f.error(f"master.order[{i}]", f"unknown instance {name!r}", f"one of {', '.join(names)}")
        if order.count(name) > 1:
            raise f.error("master.order", f"instance {name!r} appears twice", "each instance once")
    missing = [n for n in names if n not in order]
    if missing:
        raise f.error("master.order", f"lacks {', '.join(missing)}", "every instance exactly once")
    return algorithm, order


def _split(f: _File, text: str, key: str, names: list[str]) -> tuple[str, str]:
    instance, dot, variable = text.partition(".")
    if not dot or not variable:
        raise f.error(key, f"{text!r} has no variable", "'instance.variable', e.g. 'plant.q'")
    if instance not in names:
        raise f.error(key, f"unknown instance {instance!r}", f"one of {', '.join(names)}")
    return instance, variable


def _connections(f: _File, value: Any, names: list[str]) -> tuple[ConnectionSpec, ...]:
    if not isinstance(value, list):
        raise f.error("connections", f"is {_kind(value)}", "[[connections]] tables with from and to")
    result = []
    for i, item in enumerate(value):
        key = f"connections[{i}]"
        item = f.table(item, key)
        f.keys(item, CONNECTION_KEYS, f"{key}.")
        for side in CONNECTION_KEYS:
            if side not in item:
                raise f.error(f"{key}.{side}", "missing", "'instance.variable'")
            _split(f, f.string(item[side], f"{key}.{side}"), f"{key}.{side}", names)
        result.append(ConnectionSpec(source=item["from"], target=item["to"], key=key))
    return tuple(result)


def _record(f: _File, value: Any, names: list[str]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    value = f.table(value, "record")
    result = []
    for instance, variables in value.items():
        if instance not in names:
            raise f.error(f"record.{instance}", "unknown instance", f"one of {', '.join(names)}")
        result.append((instance, f.strings(variables, f"record.{instance}", allow_empty=True)))
    return tuple(result)


def _metrics(f: _File, value: Any, names: list[str]) -> MetricsSpec:
    value = f.table(value, "metrics")
    f.keys(value, METRICS_KEYS, "metrics.")
    roles = {}
    for role in ("plant", "reference", "controller"):
        if role in value:
            name = f.string(value[role], f"metrics.{role}")
            if name not in names:
                raise f.error(f"metrics.{role}", f"unknown instance {name!r}", f"one of {', '.join(names)}")
            roles[role] = name
        else:
            roles[role] = role if role in names else None
    spec = MetricsSpec(**roles)
    options: dict[str, Any] = {}
    if "window" in value:
        window = f.numbers(value["window"], "metrics.window", size=2)
        if window[1] <= window[0]:
            raise f.error(
                "metrics.window", f"[{window[0]:g}, {window[1]:g}] is empty", "[start, stop], start < stop"
            )
        options["window"] = window
        options["transient"] = window[0]
    for key in ("transient", "mu", "dl", "du"):
        if key in value:
            options[key] = f.number(value[key], f"metrics.{key}")
    for key in ("convergence_threshold", "psi_inf"):
        if key in value:
            raw = value[key]
            options[key] = (
                f.numbers(raw, f"metrics.{key}") if isinstance(raw, list) else f.number(raw, f"metrics.{key}")
            )
    if "psi0" in value:
        options["psi0"] = f.numbers(value["psi0"], "metrics.psi0")
    return replace(spec, **options)


def _sweep(f: _File, value: Any, names: list[str], run_names: list[str]) -> SweepSpec:
    value = f.table(value, "sweep")
    f.keys(value, SWEEP_KEYS, "sweep.")
    mode = value.get("mode", SWEEP_MODES[0])
    if mode not in SWEEP_MODES:
        raise f.error("sweep.mode", f"is {_kind(mode)}", f"one of {', '.join(map(repr, SWEEP_MODES))}")
    runs = None
    if "runs" in value:
        runs = f.strings(value["runs"], "sweep.runs")
        for i, run in enumerate(runs):
            if run not in run_names:
                raise f.error(
                    f"sweep.runs[{i}]",
                    f"unknown run {run!r}",
                    f"one of the scenario's runs: {', '.join(run_names)}",
                )
            if runs.count(run) > 1:
                raise f.error("sweep.runs", f"run {run!r} appears twice", "each run once")
    monte_carlo = mode == "monte-carlo"
    samples = None
    seed = 0
    for key in ("samples", "seed"):
        if key in value and not monte_carlo:
            raise f.error(f"sweep.{key}", "is only for a Monte Carlo sweep", "mode = 'monte-carlo' with it")
    if monte_carlo:
        if "samples" not in value:
            raise f.error("sweep.samples", "missing", "the number of Monte Carlo samples (an integer >= 1)")
        samples = _integer(f, value["samples"], "sweep.samples", 1)
        seed = _integer(f, value.get("seed", 0), "sweep.seed", 0)
    if "parameters" not in value:
        raise f.error(
            "sweep.parameters",
            "missing",
            'a [sweep.parameters] table: "instance.variable" = { values = [...] }',
        )
    table = f.table(value["parameters"], "sweep.parameters")
    if not table:
        raise f.error("sweep.parameters", "is empty", "at least one swept start value")
    parameters = []
    labels: dict[str, str] = {}
    for target, spec in table.items():
        key = f"sweep.parameters.{target}"
        instance, variable = _split(f, target, key, names)
        spec = f.table(spec, key)
        f.keys(spec, SWEEP_PARAMETER_KEYS, f"{key}.")
        apply = spec.get("apply", SWEEP_APPLY[0])
        if apply not in SWEEP_APPLY:
            raise f.error(f"{key}.apply", f"is {_kind(apply)}", f"one of {', '.join(map(repr, SWEEP_APPLY))}")
        given = [k for k in ("values", "linspace", "uniform", "normal") if k in spec]
        allowed = ("uniform", "normal", "values") if monte_carlo else ("values", "linspace")
        if len(given) != 1 or given[0] not in allowed:
            problem = (
                f"has {' and '.join(given)}" if given else "has none of values, linspace, uniform, normal"
            )
            raise f.error(key, f"{problem} (mode = {mode!r})", f"exactly one of {', '.join(allowed)}")
        values = None
        distribution = None
        kind = given[0]
        if kind == "values":
            raw = spec["values"]
            if not isinstance(raw, list) or not raw:
                raise f.error(f"{key}.values", f"is {_kind(raw)}", "a non-empty list of values")
            values = tuple(_sweep_value(f, item, f"{key}.values[{i}]") for i, item in enumerate(raw))
        elif kind == "linspace":
            raw = spec["linspace"]
            if not isinstance(raw, list) or len(raw) != 3:
                raise f.error(f"{key}.linspace", f"is {_kind(raw)}", "[start, stop, count]")
            start = f.number(raw[0], f"{key}.linspace[0]")
            stop = f.number(raw[1], f"{key}.linspace[1]")
            count = _integer(f, raw[2], f"{key}.linspace[2]", 2)
            values = tuple(start + (stop - start) * i / (count - 1) for i in range(count))
        else:
            raw = spec[kind]
            if not isinstance(raw, list) or len(raw) != 2:
                what = "[low, high]" if kind == "uniform" else "[mean, standard deviation]"
                raise f.error(f"{key}.{kind}", f"is {_kind(raw)}", what)
            a = f.number(raw[0], f"{key}.{kind}[0]")
            b = f.number(raw[1], f"{key}.{kind}[1]")
            if kind == "uniform" and not a < b:
                raise f.error(f"{key}.uniform", f"[{a:g}, {b:g}] is empty", "[low, high] with low < high")
            if kind == "normal" and not b > 0.0:
                raise f.error(f"{key}.normal[1]", f"is {b:g}", "a standard deviation > 0")
            distribution = (kind, a, b)
        default_label = f"{target}.scale" if apply == "scale" else target
        label = f.string(spec.get("label", default_label), f"{key}.label")
        if label in labels or label in _SWEEP_RESERVED:
            where = f"the label of {labels[label]}" if label in labels else "a column of sweep.csv"
            raise f.error(f"{key}.label", f"{label!r} is {where}", "a distinct column name (label = ...)")
        labels[label] = key
        parameters.append(
            SweepParameter(
                target=target,
                instance=instance,
                variable=variable,
                apply=apply,
                values=values,
                distribution=distribution,
                label=label,
                key=key,
                kind=kind,
            )
        )
    return SweepSpec(mode=mode, parameters=tuple(parameters), runs=runs, samples=samples, seed=seed)


_SWEEP_RESERVED = ("point", "run", "status", "message")


def _integer(f: _File, value: Any, key: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise f.error(key, f"is {_kind(value)}", f"an integer >= {minimum}")
    return value


def _sweep_value(f: _File, item: Any, key: str) -> Any:
    """A swept value: a number, boolean or string, or a list of numbers (one per element)."""
    if isinstance(item, list):
        if not item:
            raise f.error(key, "is an empty list", "a value or a list of one value per element")
        for i, element in enumerate(item):
            if isinstance(element, bool) or not isinstance(element, int | float):
                raise f.error(f"{key}[{i}]", f"is {_kind(element)}", "a number")
        return tuple(item)
    if isinstance(item, dict) or not isinstance(item, bool | int | float | str):
        raise f.error(key, f"is {_kind(item)}", "a number, boolean, string or a list of numbers")
    return item


# --- stage 2: against the FMUs --------------------------------------------------------
def _base_names(info: FmuInfo) -> list[str]:
    names = []
    for v in info.variables:
        match = _ELEMENT.match(v.name)
        base = match.group(1) if match else v.name
        if base not in names:
            names.append(base)
    return names


def _expand(f: _File, info: FmuInfo, variable: str, key: str, instance: str) -> list[FmuVariable]:
    """The scalars a name means: itself, or name[1..n] for a vector base name."""
    by_name = info.by_name()
    if variable in by_name:
        return [by_name[variable]]
    pattern = re.compile(rf"^{re.escape(variable)}\[(\d+)\]$")
    elements = sorted(
        ((int(m.group(1)), v) for v in info.variables if (m := pattern.match(v.name))), key=lambda p: p[0]
    )
    if elements:
        return [v for _, v in elements]
    hint = difflib.get_close_matches(variable, _base_names(info) + list(by_name), n=3)
    suggestion = f" (close: {', '.join(hint)})" if hint else ""
    raise f.error(
        key,
        f"{instance}.{variable}: no variable {variable!r} in {info.path.name}{suggestion}",
        f"a variable of {info.model_identifier}",
    )


_PYTHON_TYPES = {
    "Real": ((int, float), "a number"),
    "Integer": ((int,), "an integer"),
    "Enumeration": ((int,), "an integer (enumeration)"),
    "Boolean": ((bool,), "a boolean"),
    "String": ((str,), "a string"),
}


def _start_values(f: _File, spec: InstanceSpec, info: FmuInfo) -> list[tuple[FmuVariable, Any]]:
    result: list[tuple[FmuVariable, Any]] = []
    seen: dict[str, str] = {}
    for name, value in spec.start:
        key = f"instances.{spec.name}.start.{name}"
        scalars = _expand(f, info, name, key, spec.name)
        values = value if isinstance(value, tuple) else (value,) * len(scalars)
        if len(values) != len(scalars):
            raise f.error(
                key,
                f"{len(values)} value(s) for {len(scalars)} element(s) of {name}",
                f"{len(scalars)} values (or one for all)",
            )
        for var, item in zip(scalars, values, strict=True):
            if var.causality not in ("parameter", "input") or var.variability == "constant":
                raise f.error(
                    key,
                    f"{spec.name}.{var.name} is {_causality(var)}",
                    "a parameter or an input (only those take start values)",
                )
            types, text = _PYTHON_TYPES.get(var.type, ((), var.type))
            ok = isinstance(item, types) and (var.type == "Boolean" or not isinstance(item, bool))
            if not ok:
                raise f.error(key, f"{spec.name}.{var.name} is {var.type}, the value is {_kind(item)}", text)
            if var.name in seen:
                raise f.error(
                    key,
                    f"{spec.name}.{var.name} already set by {seen[var.name]}",
                    "one start value per variable",
                )
            seen[var.name] = key
            result.append((var, float(item) if var.type == "Real" else item))
    return result


def _causality(var: FmuVariable) -> str:
    if var.variability == "constant":
        return "a constant"
    article = "an" if var.causality[0] in "aeiou" else "a"
    return f"{article} {var.causality}"


def _resolve_run(f: _File, scenario: Scenario, name: str, files: dict[str, Path], cache: dict) -> RunPlan:
    infos: dict[str, FmuInfo] = {}
    for spec in scenario.instances:
        path = files[spec.name]
        if path not in cache:
            try:
                cache[path] = read_fmu_description(path)
            except FMUFileError as exc:
                raise ScenarioError(f"{f.path}: instances.{spec.name}.fmu: {exc}") from None
        infos[spec.name] = cache[path]
    index = {spec.name: i for i, spec in enumerate(scenario.instances)}

    # connections, expanded to scalars
    links: list[tuple[str, FmuVariable, str, FmuVariable, str]] = []
    targets: dict[tuple[str, str], str] = {}
    for conn in scenario.connections:
        src_inst, src_var = conn.source.split(".", 1)
        dst_inst, dst_var = conn.target.split(".", 1)
        sources = _expand(f, infos[src_inst], src_var, f"{conn.key}.from", src_inst)
        dests = _expand(f, infos[dst_inst], dst_var, f"{conn.key}.to", dst_inst)
        if len(sources) != len(dests):
            raise f.error(
                conn.key,
                f"{conn.source} has {len(sources)} element(s), {conn.target} has {len(dests)}",
                "the same number of elements on both sides",
            )
        for s, d in zip(sources, dests, strict=True):
            if s.causality != "output":
                raise f.error(
                    f"{conn.key}.from",
                    f"{src_inst}.{s.name} is {_causality(s)}",
                    "an output (a connection goes from an output to an input)",
                )
            if d.causality != "input":
                extra = (
                    f" (set a {d.causality} in [instances.{dst_inst}.start])"
                    if d.causality == "parameter"
                    else ""
                )
                raise f.error(
                    f"{conn.key}.to",
                    f"{dst_inst}.{d.name} is {_causality(d)}{extra}",
                    "an input (a connection goes from an output to an input)",
                )
            if s.type != d.type:
                raise f.error(
                    conn.key,
                    f"{src_inst}.{s.name} is {s.type}, {dst_inst}.{d.name} is {d.type}",
                    "the same type on both sides",
                )
            if s.type != "Real":
                raise f.error(
                    conn.key,
                    f"{src_inst}.{s.name} is {s.type}",
                    "Real variables (the master connects Real only)",
                )
            previous = targets.get((dst_inst, d.name))
            if previous:
                raise f.error(
                    conn.key, f"{dst_inst}.{d.name} is already fed by {previous}", "one source per input"
                )
            targets[(dst_inst, d.name)] = conn.key
            links.append((src_inst, s, dst_inst, d, conn.key))

    # start values
    starts = {spec.name: _start_values(f, spec, infos[spec.name]) for spec in scenario.instances}
    for spec in scenario.instances:
        for var, _ in starts[spec.name]:
            if (spec.name, var.name) in targets:
                raise f.error(
                    f"instances.{spec.name}.start.{var.name}",
                    f"{spec.name}.{var.name} is also fed by {targets[(spec.name, var.name)]}",
                    "a start value only for an unconnected input (the connection overrides it)",
                )

    # what to read after each step: every output, then the recorded inputs
    recorded: dict[str, list[FmuVariable]] = {}
    explicit = dict(scenario.record)
    for spec in scenario.instances:
        info = infos[spec.name]
        outputs = [v for v in info.variables if v.causality == "output"]
        if spec.name not in explicit:
            recorded[spec.name] = [v for v in outputs if v.type == "Real"]
            continue
        chosen: list[FmuVariable] = []
        for i, variable in enumerate(explicit[spec.name]):
            key = f"record.{spec.name}[{i}]"
            for var in _expand(f, info, variable, key, spec.name):
                if var.causality not in ("output", "input") or var.type != "Real":
                    raise f.error(
                        key,
                        f"{spec.name}.{var.name} is {_causality(var)} ({var.type})",
                        "a Real output or input",
                    )
                if var not in chosen:
                    chosen.append(var)
        recorded[spec.name] = chosen
    plans = []
    offsets: dict[str, dict[str, int]] = {}
    position = 0
    for spec in scenario.instances:
        info = infos[spec.name]
        outputs = [v for v in info.variables if v.causality == "output" and v.type == "Real"]
        reads = outputs + [v for v in recorded[spec.name] if v.causality == "input"]
        offsets[spec.name] = {v.name: position + k for k, v in enumerate(reads)}
        position += len(reads)
        inputs = [d for (_, _, dst, d, _) in links if dst == spec.name]
        plans.append(
            InstancePlan(
                name=spec.name,
                fmu=info.path,
                model_identifier=info.model_identifier,
                guid=info.guid,
                start_values=tuple(starts[spec.name]),
                inputs=tuple(inputs),
                reads=tuple(reads),
            )
        )
    sources = tuple(
        tuple(offsets[src][s.name] for (src, s, dst, _, _) in links if dst == spec.name)
        for spec in scenario.instances
    )
    columns = tuple(
        (f"{spec.name}.{v.name}", offsets[spec.name][v.name])
        for spec in scenario.instances
        for v in recorded[spec.name]
    )
    return RunPlan(
        name=name,
        scenario=scenario.path,
        experiment=scenario.experiment,
        algorithm=scenario.algorithm,
        order=tuple(index[n] for n in scenario.order),
        instances=tuple(plans),
        sources=sources,
        columns=columns,
        metrics=scenario.metrics,
    )


def plan_runs(scenario: Scenario) -> list[RunPlan]:
    """Resolve every run of ``scenario`` against its FMUs' model descriptions (ScenarioError if any fails)."""
    f = _File(scenario.path)
    cache: dict[Path, FmuInfo] = {}
    return [_resolve_run(f, scenario, name, files, cache) for name, files in scenario.runs()]


def plan_sweep(scenario: Scenario) -> list[SweepRun]:
    """Every (point, run) of the scenario's ``[sweep]``, resolved and validated against the FMUs.

    Runs :func:`plan_runs` first (the whole scenario is validated), then checks
    every swept variable in the FMU of every swept run: it exists, takes a
    start value (a parameter or an unconnected input), each value has the
    variable's type and size; ``apply = "scale"``, ``linspace``, ``uniform``
    and ``normal`` need Real variables. Order: point by point, the runs in the
    scenario's order within a point. ScenarioError on the first problem.
    """
    f = _File(scenario.path)
    spec = scenario.sweep
    if spec is None:
        raise ScenarioError(f"{scenario.path}: sweep: missing; expected a [sweep] table (docs/robustness.md)")
    chosen = spec.runs or tuple(name for name, _ in scenario.runs())
    base = {plan.name: plan for plan in plan_runs(scenario)}
    plans = [base[name] for name in chosen]
    infos: dict[Path, FmuInfo] = {}

    def info_of(path: Path) -> FmuInfo:
        if path not in infos:
            infos[path] = read_fmu_description(path)
        return infos[path]

    # resolved[run][parameter] = (instance index, [(variable, base value or None)])
    resolved: dict[str, list[tuple[int, list[tuple[FmuVariable, Any]]]]] = {}
    for plan in plans:
        per_run = []
        taken: dict[tuple[str, str], str] = {}
        for p in spec.parameters:
            index = next(i for i, inst in enumerate(plan.instances) if inst.name == p.instance)
            inst = plan.instances[index]
            info = info_of(inst.fmu)
            try:
                scalars = _expand(f, info, p.variable, p.key, p.instance)
            except ScenarioError:
                if len(plans) > 1 and any(
                    p.variable in info_of(other.instances[index].fmu).by_name()
                    or any(
                        v.name.startswith(f"{p.variable}[")
                        for v in info_of(other.instances[index].fmu).variables
                    )
                    for other in plans
                ):
                    raise f.error(
                        p.key,
                        f"{p.target}: no variable {p.variable!r} in {inst.fmu.name} (run {plan.name})",
                        "a variable of every swept run's FMU (sweep.runs lists the runs to sweep)",
                    ) from None
                raise
            starts = {var.name: value for var, value in inst.start_values}
            connected = {var.name for var in inst.inputs}
            elements = []
            for var in scalars:
                if var.causality not in ("parameter", "input") or var.variability == "constant":
                    raise f.error(
                        p.key,
                        f"{p.instance}.{var.name} is {_causality(var)}",
                        "a parameter or an input (only those take start values)",
                    )
                if var.name in connected:
                    raise f.error(
                        p.key,
                        f"{p.instance}.{var.name} is fed by a connection",
                        "a parameter or an unconnected input (the connection would override it)",
                    )
                if (p.instance, var.name) in taken:
                    raise f.error(
                        p.key,
                        f"{p.instance}.{var.name} is also swept by {taken[(p.instance, var.name)]}",
                        "each variable swept once",
                    )
                taken[(p.instance, var.name)] = p.key
                real_only = p.apply == "scale" or p.kind != "values"
                if real_only and var.type != "Real":
                    what = "apply = 'scale'" if p.apply == "scale" else p.kind
                    raise f.error(
                        p.key, f"{p.instance}.{var.name} is {var.type}", f"a Real variable (for {what})"
                    )
                base_value = None
                if p.apply == "scale":
                    base_value = starts.get(var.name, var.start)
                    try:
                        base_value = float(base_value)
                    except (TypeError, ValueError):
                        raise f.error(
                            p.key,
                            f"{p.instance}.{var.name} has no default start value to scale",
                            "apply = 'value' (or a start value in the scenario)",
                        ) from None
                elements.append((var, base_value))
            if p.values is not None:
                for i, item in enumerate(p.values):
                    _sweep_elements(f, p, f"{p.key}.values[{i}]", item, elements)
            per_run.append((index, elements))
        resolved[plan.name] = per_run

    points = spec.points()
    width = max(2, len(str(len(points) - 1)))
    result = []
    for number, point in enumerate(points):
        for plan in plans:
            instances = list(plan.instances)
            for p, item, (index, elements) in zip(spec.parameters, point, resolved[plan.name], strict=True):
                values = _sweep_elements(f, p, p.key, item, elements)
                inst = instances[index]
                start = list(inst.start_values)
                position = {var.name: k for k, (var, _) in enumerate(start)}
                for (var, _), value in zip(elements, values, strict=True):
                    if var.name in position:
                        start[position[var.name]] = (var, value)
                    else:
                        start.append((var, value))
                instances[index] = replace(inst, start_values=tuple(start))
            variant = replace(plan, name=f"{plan.name}_p{number:0{width}d}", instances=tuple(instances))
            result.append(SweepRun(point=number, run=plan.name, values=point, plan=variant))
    return result


def _sweep_elements(
    f: _File, p: SweepParameter, key: str, item: Any, elements: list[tuple[FmuVariable, Any]]
) -> list[Any]:
    """The start value of each element for one swept value (checked against the types)."""
    items = item if isinstance(item, tuple) else (item,) * len(elements)
    if len(items) != len(elements):
        raise f.error(
            key,
            f"{len(items)} value(s) for {len(elements)} element(s) of {p.target}",
            f"{len(elements)} values (or one for all)",
        )
    result = []
    for (var, base_value), value in zip(elements, items, strict=True):
        if p.apply == "scale":
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise f.error(key, f"the scale factor is {_kind(value)}", "a number")
            result.append(float(value) * base_value)
            continue
        types, text = _PYTHON_TYPES.get(var.type, ((), var.type))
        ok = isinstance(value, types) and (var.type == "Boolean" or not isinstance(value, bool))
        if not ok:
            raise f.error(key, f"{p.instance}.{var.name} is {var.type}, the value is {_kind(value)}", text)
        result.append(float(value) if var.type == "Real" else value)
    return result

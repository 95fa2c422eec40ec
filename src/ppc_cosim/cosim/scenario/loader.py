"""Reading a scenario file: :func:`load_scenario` and the readers of its tables.

Checks the structure only (known keys, types, instance names, the
experiment grid); no FMU is opened. The ``[sweep]`` table has its own
reader (:mod:`.sweep_table`).
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any

from ...errors import ScenarioError
from ...models.robots import ROBOTS_DIR
from .file_reader import FileReader, describe, shorten
from .model import (
    ALGORITHMS,
    ConnectionSpec,
    Experiment,
    InstanceSpec,
    MetricsSpec,
    Scenario,
    experiment_grid,
    resolved_path,
    varied_instance,
)
from .sweep_table import read_sweep

__all__ = ["load_scenario"]

TOP_KEYS = (
    "name",
    "description",
    "paper_table4",
    "robot",
    "experiment",
    "master",
    "instances",
    "connections",
    "record",
    "metrics",
    "sweep",
    "tune",  # read by ppc-cosim tune (cosim.tune, docs/tuning.md); the other commands ignore it
)
EXPERIMENT_KEYS = ("start", "stop", "step")
MASTER_KEYS = ("algorithm", "order")
INSTANCE_KEYS = ("fmu", "start", "run_start")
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
METRICS_ROLES = ("plant", "reference", "controller")
METRICS_LOWEST = {
    "psi0": (0.0, True),
    "psi_inf": (0.0, True),
    "convergence_threshold": (0.0, True),
    "mu": (0.0, False),
    "dl": (0.0, True),
    "du": (0.0, True),
}
"""(lowest value, strictly above it) of the metrics settings: the envelope psi(t) > 0 (paper eq. 12)."""
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def load_scenario(path: str | Path) -> Scenario:
    """Read and structurally validate a scenario file (no FMU is opened)."""
    path = Path(path)
    f = FileReader(path)
    data = _read_toml(path)
    f.keys(data, TOP_KEYS, "")
    name = _name(f, data, path)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise f.error("description", f"is {describe(description)}", "a string")
    paper_table4 = data.get("paper_table4", False)
    if not isinstance(paper_table4, bool):
        raise f.error("paper_table4", f"is {describe(paper_table4)}", "true or false")
    robot = _robot(f, data["robot"], path.resolve().parent) if "robot" in data else None
    experiment = _experiment(f, data)
    if "instances" not in data:
        raise f.error("instances", "missing", "an [instances.NAME] table per FMU instance")
    instances = _instances(f, f.table(data["instances"], "instances"), path.resolve().parent)
    names = [i.name for i in instances]
    algorithm, order = _master(f, data.get("master", {}), names)
    connections = _connections(f, data.get("connections", []), names)
    record = _record(f, data.get("record", {}), names)
    metrics_table = f.table(data.get("metrics", {}), "metrics")
    metrics = _metrics(f, metrics_table, names)
    sweep = read_sweep(f, data["sweep"], names, _run_names(name, instances)) if "sweep" in data else None
    return Scenario(
        path=path,
        name=name,
        description=description,
        robot=robot,
        experiment=experiment,
        algorithm=algorithm,
        order=order,
        instances=instances,
        connections=connections,
        record=record,
        metrics=metrics,
        sweep=sweep,
        metrics_given=tuple(k for k in metrics_table if k not in METRICS_ROLES),
        paper_table4=paper_table4,
    )


def _read_toml(path: Path) -> dict[str, Any]:
    """The file's TOML document (ScenarioError if it is missing, unreadable, an FMU or another binary
    file, not UTF-8 or not TOML)."""
    try:
        with path.open("rb") as stream:
            if stream.read(4) == ZIP_MAGIC:
                raise ScenarioError(_zip_message(path))
            stream.seek(0)
            return tomllib.load(stream)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: not a TOML scenario (binary data: not UTF-8 text at byte {exc.start}); "
            "expected a TOML file in UTF-8"
        ) from None
    except RecursionError:
        raise ScenarioError(f"{path}: not valid TOML here: arrays or tables nested too deeply") from None
    except ValueError as exc:  # TOMLDecodeError, and int() refusing an integer of more than 4300 digits
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the file: {exc.strerror}") from None


ZIP_MAGIC = b"PK\x03\x04"
"""The first bytes of a zip archive (an FMU, an SSP archive)."""


def _zip_message(path: Path) -> str:
    """The one line for a zip archive given as a scenario: an FMU (it has modelDescription.xml) or not."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            fmu = "modelDescription.xml" in archive.namelist()
    except (zipfile.BadZipFile, OSError):
        fmu = False
    if fmu:
        return (
            f"{path} is an FMU, not a TOML scenario; list its variables with `ppc-cosim info {path}`, "
            "or run it from a scenario that names it in [instances] (docs/scenarios.md)"
        )
    return f"{path} is a zip archive, not a TOML scenario; expected a TOML file (docs/scenarios.md)"


def _name(f: FileReader, data: dict[str, Any], path: Path) -> str:
    """The scenario's ``name`` (default: the file's stem), a plain name: it names the runs' CSV files."""
    if "name" in data:
        return f.plain_name(data["name"], "name")
    return f.plain_name(path.stem, "name", "the name (from the file name)")


def _robot(f: FileReader, value: Any, folder: Path) -> Path:
    """The ``robot`` key: a shipped robot's name (ppc_cosim/models/robots/NAME.urdf) or a URDF file
    relative to the scenario's folder; the robot the missing package FMUs are built for."""
    text = f.string(value, "robot")
    shipped = sorted(p.stem for p in ROBOTS_DIR.glob("*.urdf"))
    if "/" not in text and "\\" not in text and not text.endswith(".urdf"):
        if text not in shipped:
            expected = f"one of {', '.join(shipped)} or a URDF file"
            raise f.error("robot", f"no shipped robot {shorten(text)}", expected)
        return ROBOTS_DIR / f"{text}.urdf"
    urdf = folder / text
    if not urdf.is_file():
        raise f.error("robot", f"{urdf}: no such file", "a URDF file (relative to the scenario's folder)")
    return urdf


def _experiment(f: FileReader, data: dict[str, Any]) -> Experiment:
    """The ``[experiment]`` table: start (default 0 s), stop and step (s)."""
    if "experiment" not in data:
        raise f.error("experiment", "missing", "an [experiment] table with stop and step")
    exp = f.table(data["experiment"], "experiment")
    f.keys(exp, EXPERIMENT_KEYS, "experiment.")
    for required in ("stop", "step"):
        if required not in exp:
            raise f.error(f"experiment.{required}", "missing", "a number of seconds")
    return experiment_grid(
        f.number(exp.get("start", 0.0), "experiment.start"),
        f.number(exp["stop"], "experiment.stop"),
        f.number(exp["step"], "experiment.step"),
        f"{f.path}: experiment",
    )


def _run_names(name: str, instances: tuple[InstanceSpec, ...]) -> list[str]:
    """The run names Scenario.runs() will give (before the Scenario exists)."""
    varied = varied_instance(instances)
    return [name] if varied is None else [fmu.stem for fmu in varied.fmus]


# --- [instances] ----------------------------------------------------------------------
def _instances(f: FileReader, table: dict, base: Path) -> tuple[InstanceSpec, ...]:
    """The ``[instances.NAME]`` tables, FMU paths relative to ``base``; one instance may list FMUs."""
    if not table:
        raise f.error("instances", "is empty", "at least one [instances.NAME] table")
    result = []
    varied = None
    for name, spec in table.items():
        key = f"instances.{name}"
        if not _IDENTIFIER.fullmatch(name):
            raise f.error(key, f"instance name {name!r} is not an identifier", "letters, digits, _")
        spec = f.table(spec, key)
        f.keys(spec, INSTANCE_KEYS, f"{key}.")
        fmus = _fmu_files(f, spec, key, base)
        if len(fmus) > 1:
            _check_fmu_list(f, key, fmus, varied)
            varied = name
        start = _start_table(f, spec.get("start", {}), f"{key}.start")
        run_start = _run_start_table(f, spec, key, fmus)
        result.append(InstanceSpec(name=name, fmus=fmus, start=start, run_start=run_start))
    return tuple(result)


def _run_start_table(
    f: FileReader, spec: dict, key: str, fmus: tuple[Path, ...]
) -> tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]:
    """``run_start.RUN``: start values of one run of an instance with a list of FMUs."""
    if "run_start" not in spec:
        return ()
    runs = [p.stem for p in fmus]
    table = f.table(spec["run_start"], f"{key}.run_start")
    if len(fmus) < 2:
        raise f.error(f"{key}.run_start", "is given for a single FMU", "run_start only with a list of FMUs")
    result = []
    for run, values in table.items():
        if run not in runs:
            expected = f"one of the runs {', '.join(runs)} (the FMU file names)"
            raise f.error(f"{key}.run_start.{run}", f"names no run ({run!r})", expected)
        result.append((run, _start_table(f, values, f"{key}.run_start.{run}")))
    return tuple(result)


def _fmu_files(f: FileReader, spec: dict, key: str, base: Path) -> tuple[Path, ...]:
    """The instance's ``fmu``: one file or a list of them, resolved against ``base``."""
    if "fmu" not in spec:
        raise f.error(f"{key}.fmu", "missing", "an FMU file (or a list of them, one run each)")
    raw = spec["fmu"]
    if isinstance(raw, str):
        return (_fmu_path(f, base, f.string(raw, f"{key}.fmu"), f"{key}.fmu"),)
    files = f.strings(raw, f"{key}.fmu")
    return tuple(_fmu_path(f, base, file, f"{key}.fmu[{i}]") for i, file in enumerate(files))


def _fmu_path(f: FileReader, base: Path, file: str, key: str) -> Path:
    """``file`` resolved against ``base`` (ScenarioError for a symbolic link loop or a NUL character)."""
    try:
        return resolved_path(base / file)
    except ValueError as exc:
        raise f.error(key, f"{shorten(file)} {exc}", "the path of an FMU file") from None


def _check_fmu_list(f: FileReader, key: str, fmus: tuple[Path, ...], varied: str | None) -> None:
    """A list of FMUs: on no other instance (``varied``), with distinct stems (they name the runs)."""
    if varied is not None:
        raise f.error(
            f"{key}.fmu",
            f"a second list of FMUs (instances.{varied}.fmu is one already)",
            "a list of FMUs on one instance only (one run per FMU)",
        )
    stems = [p.stem for p in fmus]
    for i, stem in enumerate(stems):
        f.plain_name(stem, f"{key}.fmu[{i}]", "the file name (it names a run)")
    dup = next((s for s in stems if stems.count(s) > 1), None)
    if dup:
        raise f.error(f"{key}.fmu", f"two FMUs named {dup}", "distinct file names (they name the runs)")


def _start_table(f: FileReader, value: Any, key: str) -> tuple[tuple[str, Any], ...]:
    """A start table (``key``) as (variable, value) in file order, a list as a tuple."""
    start = f.table(value, key)
    for var, value in start.items():
        _check_start_value(f, f"{key}.{var}", value)
    return tuple((var, tuple(v) if isinstance(v, list) else v) for var, v in start.items())


def _check_start_value(f: FileReader, key: str, value: Any) -> None:
    """A start value: a number, boolean or string, or a non-empty list of them."""
    items = value if isinstance(value, list) else [value]
    if not items:
        raise f.error(key, "is an empty list", "a value or a list of values")
    for item in items:
        if isinstance(item, dict | list) or not isinstance(item, bool | int | float | str):
            raise f.error(key, f"holds {describe(item)}", "a number, boolean, string or a list of them")


# --- [master], [[connections]], [record] ----------------------------------------------
def _master(f: FileReader, value: Any, names: list[str]) -> tuple[str, tuple[str, ...]]:
    """(algorithm, order): ``master = "NAME"`` or a table; the order defaults to the file's."""
    if isinstance(value, str):
        value = {"algorithm": value}
        where = "master"
    else:
        value = f.table(value, "master")
        where = "master.algorithm"
    f.keys(value, MASTER_KEYS, "master.")
    algorithm = f.choice(value.get("algorithm", ALGORITHMS[0]), where, ALGORITHMS)
    if "order" not in value:
        return algorithm, tuple(names)
    order = f.strings(value["order"], "master.order")
    for i, name in enumerate(order):
        f.instance(name, f"master.order[{i}]", names)
        if order.count(name) > 1:
            raise f.error("master.order", f"instance {name!r} appears twice", "each instance once")
    missing = [n for n in names if n not in order]
    if missing:
        raise f.error("master.order", f"lacks {', '.join(missing)}", "every instance exactly once")
    return algorithm, order


def _connections(f: FileReader, value: Any, names: list[str]) -> tuple[ConnectionSpec, ...]:
    """The ``[[connections]]`` tables, each ``from`` and ``to`` an ``'instance.variable'``."""
    if not isinstance(value, list):
        raise f.error("connections", f"is {describe(value)}", "[[connections]] tables with from and to")
    result = []
    for i, item in enumerate(value):
        key = f"connections[{i}]"
        item = f.table(item, key)
        f.keys(item, CONNECTION_KEYS, f"{key}.")
        for side in CONNECTION_KEYS:
            if side not in item:
                raise f.error(f"{key}.{side}", "missing", "'instance.variable'")
            f.target(f.string(item[side], f"{key}.{side}"), f"{key}.{side}", names)
        result.append(ConnectionSpec(source=item["from"], target=item["to"], key=key))
    return tuple(result)


def _record(f: FileReader, value: Any, names: list[str]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """The ``[record]`` table: (instance, variables to record) in file order."""
    value = f.table(value, "record")
    result = []
    for instance, variables in value.items():
        if instance not in names:
            raise f.error(f"record.{instance}", "unknown instance", f"one of {', '.join(names)}")
        result.append((instance, f.strings(variables, f"record.{instance}", allow_empty=True)))
    return tuple(result)


# --- [metrics] ------------------------------------------------------------------------
def _metrics(f: FileReader, value: Any, names: list[str]) -> MetricsSpec:
    """The ``[metrics]`` table: the roles, then the settings that differ from the defaults."""
    value = f.table(value, "metrics")
    f.keys(value, METRICS_KEYS, "metrics.")
    return replace(MetricsSpec(**_metric_roles(f, value, names)), **_metric_settings(f, value))


def _metric_roles(f: FileReader, value: dict, names: list[str]) -> dict[str, Any]:
    """The instance of each role; by default the instance named like the role, if any."""
    roles: dict[str, str | None] = {}
    for role in METRICS_ROLES:
        if role in value:
            roles[role] = f.instance(f.string(value[role], f"metrics.{role}"), f"metrics.{role}", names)
        else:
            roles[role] = role if role in names else None
    return roles


def _metric_settings(f: FileReader, value: dict) -> dict[str, Any]:
    """The given settings; a window also sets the transient to its start."""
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
    for key, lowest in METRICS_LOWEST.items():
        if key in options:
            _at_least(f, f"metrics.{key}", options[key], *lowest)
    return options


def _at_least(f: FileReader, key: str, value: float | tuple[float, ...], lowest: float, strict: bool) -> None:
    """Every number of ``value`` is >= ``lowest`` (> if ``strict``)."""
    for number in value if isinstance(value, tuple) else (value,):
        if number < lowest or (strict and number == lowest):
            relation = ">" if strict else ">="
            raise f.error(key, f"holds {number!r}", f"numbers {relation} {lowest:g}")

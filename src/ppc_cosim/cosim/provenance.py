"""How a result folder was made: ``OUT/provenance.toml``, written beside the CSVs (docs/provenance.md).

:func:`write_provenance` takes the resolved run plans, so whatever changed a run (the scenario
file, its ``run_start``, a command-line override) is recorded as the value the FMUs were given. The
file holds: the command line and its options, the package versions, the scenario file(s) and each
FMU with its GUID and SHA-256, and per run the experiment, master, order, connections, metrics
settings and, per instance, the start values set (with the scenario key that set each) and the
parameters left at the FMU's model-description default. Only ``created`` depends on the clock;
the rest is the same for the same command in the same folder. No CSV is touched.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import platform
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..errors import PpcCosimError
from .fmu_loader import FmuVariable
from .output_dir import part_path, prepare_folder
from .scenario import InstancePlan, RunPlan
from .scenario.variables import ModelDescriptions
from .toml_writer import dumps

__all__ = [
    "PROVENANCE_NAME",
    "PROVENANCE_PACKAGES",
    "Invocation",
    "provenance_data",
    "read_provenance",
    "write_provenance",
]

PROVENANCE_NAME = "provenance.toml"
PROVENANCE_PACKAGES = ("ppc-cosim", "fmpy", "pythonfmu", "pin", "numpy")
"""The distributions whose versions are recorded (with Python's)."""
FORMAT = 1


@dataclass(frozen=True)
class Invocation:
    """The command that made a folder: its arguments and its parsed options (None values left out)."""

    argv: tuple[str, ...] = ()
    options: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, argv: Sequence[str], options: Mapping[str, Any]) -> Invocation:
        """``ppc-cosim ARGV...`` with the options that have a value (lists and paths as TOML can hold)."""
        kept = {k: _plain(v) for k, v in options.items() if v is not None and not callable(v) and k != "argv"}
        return cls(("ppc-cosim", *argv), kept)

    @classmethod
    def from_args(cls, args: object) -> Invocation:
        """The invocation of a parsed command line (``args.argv`` as ``ppc_cosim.cli.main`` sets it)."""
        import sys

        return cls.of(getattr(args, "argv", sys.argv[1:]), vars(args))


def _plain(value: Any) -> Any:
    """``value`` as a TOML value: bool/int/float/str as they are, sequences element-wise, others as text."""
    if isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return str(value)


def package_versions() -> dict[str, str]:
    """{distribution: installed version} of PROVENANCE_PACKAGES ("not installed" if absent), and python."""
    from importlib.metadata import PackageNotFoundError, version

    versions = {"python": platform.python_version()}
    for name in PROVENANCE_PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def file_sha256(path: Path) -> str:
    """The SHA-256 of the file's bytes, hexadecimal ("missing" if it cannot be read)."""
    digest = hashlib.sha256()
    try:
        with path.open("rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return "missing"
    return digest.hexdigest()


def _keyed_by_name(
    paths: Sequence[Path], describe: Callable[[Path], dict[str, Any]]
) -> dict[str, dict[str, Any]]:
    """{file name without suffix (``-2``, ... if two files share it): describe(path)}, first seen first."""
    table: dict[str, dict[str, Any]] = {}
    for path in dict.fromkeys(paths):
        key, n = path.stem, 1
        while key in table:
            n += 1
            key = f"{path.stem}-{n}"
        table[key] = describe(path)
    return table


def _file_entry(path: Path) -> dict[str, Any]:
    return {"path": str(path.resolve()), "sha256": file_sha256(path)}


def _typed_default(variable: FmuVariable) -> Any:
    """The model description's start text of ``variable`` as its FMI type's Python value."""
    text = str(variable.start)
    if variable.type == "Real":
        return float(text)
    if variable.type in ("Integer", "Enumeration"):
        return int(text)
    if variable.type == "Boolean":
        return text.strip().lower() in ("true", "1")
    return text


def _defaults(instance: InstancePlan, descriptions: ModelDescriptions) -> dict[str, Any]:
    """The parameters and unconnected inputs of the instance's FMU that keep their default start value
    (as its model description states it)."""
    chosen = {var.name for var, _ in instance.start_values} | {var.name for var in instance.inputs}
    variables = descriptions.read(instance.fmu).variables
    return {
        v.name: _typed_default(v)
        for v in variables
        if v.causality in ("parameter", "input") and v.start is not None and v.name not in chosen
    }


def _instance_entry(instance: InstancePlan, descriptions: ModelDescriptions) -> dict[str, Any]:
    return {
        "fmu": str(instance.fmu),
        "model_identifier": instance.model_identifier,
        "guid": instance.guid,
        "start": {var.name: value for var, value in instance.start_values},
        "start_from": dict(instance.start_keys),
        "defaults": _defaults(instance, descriptions),
    }


def _connections(plan: RunPlan) -> list[str]:
    """Each scalar connection as ``source.output -> target.input``."""
    owners = [(spec.name, var.name) for spec in plan.instances for var in spec.reads]
    return [
        f"{owners[source][0]}.{owners[source][1]} -> {spec.name}.{var.name}"
        for spec, sources in zip(plan.instances, plan.sources, strict=True)
        for var, source in zip(spec.inputs, sources, strict=True)
    ]


def _metrics_entry(plan: RunPlan) -> dict[str, Any]:
    """The metrics settings (roles, window, envelope) with the unset roles left out."""
    return {k: _plain(v) for k, v in dataclasses.asdict(plan.metrics).items() if v is not None}


def _scenario_files(plans: Sequence[RunPlan]) -> dict[str, Any]:
    """``scenario``: the one scenario file (path, SHA-256) of the runs, or ``scenarios``: each, by name."""
    files = list(dict.fromkeys(Path(plan.scenario) for plan in plans))
    if len(files) == 1:
        return {"scenario": _file_entry(files[0])}
    return {"scenarios": _keyed_by_name(files, _file_entry)}


def _run_entry(plan: RunPlan, descriptions: ModelDescriptions, name_scenario: bool) -> dict[str, Any]:
    e = plan.experiment
    return {
        **({"scenario": str(Path(plan.scenario).resolve())} if name_scenario else {}),
        "algorithm": plan.algorithm,
        "start": e.start,
        "stop": e.stop,
        "step": e.step,
        "steps": e.steps,
        "order": [plan.instances[i].name for i in plan.order],
        "connections": _connections(plan),
        "metrics": _metrics_entry(plan),
        "instances": {spec.name: _instance_entry(spec, descriptions) for spec in plan.instances},
    }


def provenance_data(
    plans: Sequence[RunPlan], invocation: Invocation, engine: str, created: str | None = None
) -> dict[str, Any]:
    """The provenance mapping of ``plans`` (run names unique); ``created`` an ISO 8601 UTC time (now)."""
    stamp = created or datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    guids = {spec.fmu: spec.guid for plan in plans for spec in plan.instances}
    several = len({Path(plan.scenario) for plan in plans}) > 1  # then each run names its own
    descriptions = ModelDescriptions()

    def fmu_entry(path: Path) -> dict[str, Any]:
        return {**_file_entry(path), "guid": guids[path]}

    return {
        "format": FORMAT,
        "created": stamp,
        "cwd": os.getcwd(),
        "engine": engine,
        "command": {"argv": list(invocation.argv), "options": dict(invocation.options)},
        "versions": package_versions(),
        **_scenario_files(plans),
        "fmus": _keyed_by_name(list(guids), fmu_entry),
        "runs": {plan.name: _run_entry(plan, descriptions, several) for plan in plans},
    }


def write_provenance(
    out_dir: str | Path,
    plans: Sequence[RunPlan],
    invocation: Invocation | None = None,
    engine: str = "fmpy",
    created: str | None = None,
) -> Path:
    """Write ``OUT/provenance.toml`` for the resolved ``plans`` (atomically); its path."""
    folder = prepare_folder(out_dir)
    path = folder / PROVENANCE_NAME
    text = "# How this folder was made (ppc-cosim; docs/provenance.md)\n"
    text += dumps(provenance_data(plans, invocation or Invocation(), engine, created))
    part = part_path(path)
    try:
        part.write_text(text, encoding="utf-8")
        os.replace(part, path)
    except OSError as exc:
        part.unlink(missing_ok=True)
        raise PpcCosimError(f"{path}: cannot write the provenance file: {exc.strerror or exc}") from None
    return path


def read_provenance(folder: str | Path) -> dict[str, Any] | None:
    """The provenance mapping of a result folder; None if it has no provenance.toml.

    PpcCosimError (one line) if the file is there but is not TOML.
    """
    import tomllib

    path = Path(folder) / PROVENANCE_NAME
    if not path.is_file():
        return None
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise PpcCosimError(f"{path}: cannot read the provenance file: {exc}") from None

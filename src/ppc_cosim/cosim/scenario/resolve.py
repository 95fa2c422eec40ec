"""Resolving a scenario's runs against the FMUs' model descriptions: :func:`plan_runs`.

For each run (one per FMU of a varied instance, else one) every name the
file uses is matched to the FMU's scalar variables: the connections
(output to input, Real, one source per input), the start values and the
recorded columns; the result is one :class:`~.model.RunPlan` per run.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, NamedTuple

from ...errors import FMUFileError, ScenarioError
from ..fmu_loader import FmuInfo, FmuVariable
from .file_reader import FileReader, one_line
from .model import InstancePlan, InstanceSpec, RunPlan, Scenario
from .variables import ModelDescriptions, causality, check_takes_start, expand, per_element, typed_value

__all__ = ["plan_runs", "resolve_runs"]

_StartValues = list[tuple[FmuVariable, Any, str]]
"""(variable, start value, the scenario key that set it)."""


class _Link(NamedTuple):
    """One scalar connection: ``source``.``output`` feeds ``target``.``input``."""

    source: str
    output: FmuVariable
    target: str
    input: FmuVariable


def plan_runs(scenario: Scenario) -> list[RunPlan]:
    """Resolve every run of ``scenario`` against its FMUs' model descriptions (ScenarioError if any fails)."""
    return resolve_runs(scenario, ModelDescriptions())


def resolve_runs(scenario: Scenario, descriptions: ModelDescriptions) -> list[RunPlan]:
    """:func:`plan_runs`, reading the model descriptions through ``descriptions``."""
    f = FileReader(scenario.path)
    return [_resolve_run(f, scenario, name, files, descriptions) for name, files in scenario.runs()]


def _resolve_run(
    f: FileReader, scenario: Scenario, name: str, files: dict[str, Path], descriptions: ModelDescriptions
) -> RunPlan:
    """The run ``name``, its instances played by the FMU ``files[instance]``."""
    infos = _read_descriptions(f, scenario, files, descriptions)
    links, targets = _links(f, scenario, infos)
    starts = _all_start_values(f, scenario, name, infos, targets)
    recorded = _recorded(f, scenario, infos)
    _check_metric_sizes(f, scenario, recorded)
    plans, offsets = _instance_plans(scenario, infos, starts, links, recorded)
    index = {spec.name: i for i, spec in enumerate(scenario.instances)}
    sources = tuple(
        tuple(offsets[link.source][link.output.name] for link in links if link.target == spec.name)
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


def _read_descriptions(
    f: FileReader, scenario: Scenario, files: dict[str, Path], descriptions: ModelDescriptions
) -> dict[str, FmuInfo]:
    """{instance: its FMU's model description}; an unusable FMU is a ScenarioError naming the instance."""
    infos = {}
    for spec in scenario.instances:
        try:
            infos[spec.name] = descriptions.read(files[spec.name])
        except FMUFileError as exc:
            raise ScenarioError(f"{f.path}: instances.{spec.name}.fmu: {one_line(str(exc))}") from None
    return infos


# --- connections ----------------------------------------------------------------------
def _links(
    f: FileReader, scenario: Scenario, infos: dict[str, FmuInfo]
) -> tuple[list[_Link], dict[tuple[str, str], str]]:
    """The connections expanded to scalars, and {(instance, input): the connection's key}."""
    links: list[_Link] = []
    targets: dict[tuple[str, str], str] = {}
    for conn in scenario.connections:
        src_inst, src_var = conn.source.split(".", 1)
        dst_inst, dst_var = conn.target.split(".", 1)
        sources = expand(f, infos[src_inst], src_var, f"{conn.key}.from", src_inst)
        dests = expand(f, infos[dst_inst], dst_var, f"{conn.key}.to", dst_inst)
        if len(sources) != len(dests):
            raise f.error(
                conn.key,
                f"{conn.source} has {len(sources)} element(s), {conn.target} has {len(dests)}",
                "the same number of elements on both sides",
            )
        for s, d in zip(sources, dests, strict=True):
            link = _Link(src_inst, s, dst_inst, d)
            _check_link(f, conn.key, link)
            previous = targets.get((dst_inst, d.name))
            if previous:
                raise f.error(
                    conn.key, f"{dst_inst}.{d.name} is already fed by {previous}", "one source per input"
                )
            targets[(dst_inst, d.name)] = conn.key
            links.append(link)
    return links, targets


def _check_link(f: FileReader, key: str, link: _Link) -> None:
    """A scalar connection goes from a Real output to a Real input."""
    s, d = link.output, link.input
    if s.causality != "output":
        raise f.error(
            f"{key}.from",
            f"{link.source}.{s.name} is {causality(s)}",
            "an output (a connection goes from an output to an input)",
        )
    if d.causality != "input":
        extra = (
            f" (set a {d.causality} in [instances.{link.target}.start])" if d.causality == "parameter" else ""
        )
        raise f.error(
            f"{key}.to",
            f"{link.target}.{d.name} is {causality(d)}{extra}",
            "an input (a connection goes from an output to an input)",
        )
    if s.type != d.type:
        raise f.error(
            key,
            f"{link.source}.{s.name} is {s.type}, {link.target}.{d.name} is {d.type}",
            "the same type on both sides",
        )
    if s.type != "Real":
        raise f.error(
            key, f"{link.source}.{s.name} is {s.type}", "Real variables (the master connects Real only)"
        )


# --- start values ---------------------------------------------------------------------
def _all_start_values(
    f: FileReader,
    scenario: Scenario,
    run: str,
    infos: dict[str, FmuInfo],
    targets: dict[tuple[str, str], str],
) -> dict[str, _StartValues]:
    """{instance: its start values in the run ``run``}; none may be for a connected input."""
    starts = {spec.name: _start_values(f, spec, run, infos[spec.name]) for spec in scenario.instances}
    for spec in scenario.instances:
        for var, _, key in starts[spec.name]:
            if (spec.name, var.name) in targets:
                raise f.error(
                    key,
                    f"{spec.name}.{var.name} is also fed by {targets[(spec.name, var.name)]}",
                    "a start value only for an unconnected input (the connection overrides it)",
                )
    return starts


def _start_values(f: FileReader, spec: InstanceSpec, run: str, info: FmuInfo) -> _StartValues:
    """The instance's start values as (scalar variable, value), a vector's expanded, each set once."""
    result: _StartValues = []
    seen: dict[str, str] = {}
    for key, name, value in spec.start_of_run(run):
        scalars = _expand_start(f, info, name, key, spec)
        for var, item in zip(scalars, per_element(f, key, value, len(scalars), name), strict=True):
            check_takes_start(f, key, spec.name, var)
            item = typed_value(f, key, spec.name, var, item)
            if var.name in seen:
                raise f.error(
                    key,
                    f"{spec.name}.{var.name} already set by {seen[var.name]}",
                    "one start value per variable",
                )
            seen[var.name] = key
            result.append((var, item, key))
    return result


def _expand_start(f: FileReader, info: FmuInfo, name: str, key: str, spec: InstanceSpec) -> list[FmuVariable]:
    """:func:`expand` of a start value; a ``--set`` for every run of a list of FMUs that one of them
    lacks says how to set it in one run alone."""
    try:
        return expand(f, info, name, key, spec.name)
    except ScenarioError as exc:
        if len(spec.fmus) > 1 and key == f"--set {spec.name}.{name}":
            hint = f" (to set it in one run alone: --set RUN.{spec.name}.{name}=VALUE)"
            raise ScenarioError(f"{exc}{hint}") from None
        raise


# --- what to read after each step -----------------------------------------------------
def _real_outputs(info: FmuInfo) -> list[FmuVariable]:
    """The FMU's Real outputs, in model-description order."""
    return [v for v in info.variables if v.causality == "output" and v.type == "Real"]


def _recorded(f: FileReader, scenario: Scenario, infos: dict[str, FmuInfo]) -> dict[str, list[FmuVariable]]:
    """{instance: its recorded variables}: the ``[record]`` list, else every Real output."""
    explicit = dict(scenario.record)
    recorded: dict[str, list[FmuVariable]] = {}
    for spec in scenario.instances:
        info = infos[spec.name]
        if spec.name in explicit:
            recorded[spec.name] = _record_list(f, spec.name, info, explicit[spec.name])
        else:
            recorded[spec.name] = _real_outputs(info)
    return recorded


def _record_list(
    f: FileReader, instance: str, info: FmuInfo, variables: tuple[str, ...]
) -> list[FmuVariable]:
    """The scalars of ``record.instance``, each a Real output or input, each once."""
    chosen: list[FmuVariable] = []
    for i, variable in enumerate(variables):
        key = f"record.{instance}[{i}]"
        for var in expand(f, info, variable, key, instance):
            if var.causality not in ("output", "input") or var.type != "Real":
                raise f.error(
                    key, f"{instance}.{var.name} is {causality(var)} ({var.type})", "a Real output or input"
                )
            if var not in chosen:
                chosen.append(var)
    return chosen


# --- the metrics' vectors -------------------------------------------------------------
def _joints(scenario: Scenario, recorded: dict[str, list[FmuVariable]]) -> int:
    """The joints the metrics see: the recorded plant.q[i] if as many reference.q_ref[i] are (else 0)."""
    spec = scenario.metrics

    def size(instance: str | None, name: str) -> int:
        pattern = re.compile(rf"{name}\[\d+\]")
        return sum(1 for v in recorded.get(instance or "", []) if pattern.fullmatch(v.name))

    q = size(spec.plant, "q")
    return q if q == size(spec.reference, "q_ref") else 0


def _check_metric_sizes(f: FileReader, scenario: Scenario, recorded: dict[str, list[FmuVariable]]) -> None:
    """The [metrics] vectors the file gives have one value per joint (psi_inf, convergence_threshold: or
    one for all), so the metrics of a finished run cannot fail on them."""
    joints = _joints(scenario, recorded)
    spec = scenario.metrics
    if not joints:
        return
    for key in ("psi0", "psi_inf", "convergence_threshold"):
        value = getattr(spec, key)
        sizes = (joints,) if key == "psi0" else (1, joints)
        if key in scenario.metrics_given and isinstance(value, tuple) and len(value) not in sizes:
            expected = f"{joints} values (one per joint)" + ("" if key == "psi0" else " or one for all")
            raise f.error(
                f"metrics.{key}",
                f"{len(value)} value(s) for the {joints} joints of {spec.plant}.q",
                expected,
            )


def _instance_plans(
    scenario: Scenario,
    infos: dict[str, FmuInfo],
    starts: dict[str, _StartValues],
    links: list[_Link],
    recorded: dict[str, list[FmuVariable]],
) -> tuple[list[InstancePlan], dict[str, dict[str, int]]]:
    """The instance plans, and {instance: {variable read: its index in the master's value vector}}.

    An instance reads every Real output, then its recorded inputs; the value
    vector is the instances' reads one after the other.
    """
    plans = []
    offsets: dict[str, dict[str, int]] = {}
    position = 0
    for spec in scenario.instances:
        info = infos[spec.name]
        reads = _real_outputs(info) + [v for v in recorded[spec.name] if v.causality == "input"]
        offsets[spec.name] = {v.name: position + k for k, v in enumerate(reads)}
        position += len(reads)
        plans.append(
            InstancePlan(
                name=spec.name,
                fmu=info.path,
                model_identifier=info.model_identifier,
                guid=info.guid,
                start_values=tuple((var, value) for var, value, _ in starts[spec.name]),
                inputs=tuple(link.input for link in links if link.target == spec.name),
                reads=tuple(reads),
                start_keys=tuple((var.name, key) for var, _, key in starts[spec.name]),
            )
        )
    return plans, offsets

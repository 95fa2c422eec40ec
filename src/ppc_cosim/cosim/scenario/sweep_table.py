"""Reading the ``[sweep]`` table of a scenario file (docs/robustness.md).

Checks its structure only: the mode, the swept runs, the Monte Carlo
sample count and seed, and each swept parameter's values (a list, a
linspace or a distribution) and sweep.csv label. The swept variables are
checked against the FMUs later (:mod:`.sweep_plan`).
"""

from __future__ import annotations

import math
from typing import Any

from .file_reader import FileReader, describe, shorten
from .model import SweepParameter, SweepSpec

__all__ = ["SWEEP_MODES", "read_sweep"]

SWEEP_KEYS = ("mode", "runs", "samples", "seed", "parameters")
SWEEP_PARAMETER_KEYS = ("values", "linspace", "uniform", "normal", "apply", "label")
SWEEP_MODES = ("grid", "monte-carlo")
"""Sweep modes; the first is the default."""
SWEEP_APPLY = ("value", "scale")
SWEEP_VALUE_KEYS = ("values", "linspace", "uniform", "normal")
LABEL_RULE = (
    "a column name of 1 to 100 printable characters, no comma or double quote, no space at either end"
)
"""What a sweep.csv label may be."""


def read_sweep(f: FileReader, value: Any, names: list[str], run_names: list[str]) -> SweepSpec:
    """The ``[sweep]`` table of a scenario with instances ``names`` and runs ``run_names``."""
    value = f.table(value, "sweep")
    f.keys(value, SWEEP_KEYS, "sweep.")
    mode = f.choice(value.get("mode", SWEEP_MODES[0]), "sweep.mode", SWEEP_MODES)
    runs = _runs(f, value["runs"], run_names) if "runs" in value else None
    samples, seed = _samples_and_seed(f, value, mode == "monte-carlo")
    parameters = _parameters(f, value, names, mode)
    return SweepSpec(mode=mode, parameters=parameters, runs=runs, samples=samples, seed=seed)


def _runs(f: FileReader, value: Any, run_names: list[str]) -> tuple[str, ...]:
    """``sweep.runs``: distinct names of the scenario's runs."""
    runs = f.strings(value, "sweep.runs")
    for i, run in enumerate(runs):
        if run not in run_names:
            raise f.error(
                f"sweep.runs[{i}]",
                f"unknown run {run!r}",
                f"one of the scenario's runs: {', '.join(run_names)}",
            )
        if runs.count(run) > 1:
            raise f.error("sweep.runs", f"run {run!r} appears twice", "each run once")
    return runs


def _samples_and_seed(f: FileReader, value: dict, monte_carlo: bool) -> tuple[int | None, int]:
    """(samples, seed): required resp. defaulting to 0 for Monte Carlo, refused for a grid."""
    for key in ("samples", "seed"):
        if key in value and not monte_carlo:
            raise f.error(f"sweep.{key}", "is only for a Monte Carlo sweep", "mode = 'monte-carlo' with it")
    if not monte_carlo:
        return None, 0
    if "samples" not in value:
        raise f.error("sweep.samples", "missing", "the number of Monte Carlo samples (an integer >= 1)")
    return f.integer(value["samples"], "sweep.samples", 1), f.integer(value.get("seed", 0), "sweep.seed", 0)


def _parameters(f: FileReader, value: dict, names: list[str], mode: str) -> tuple[SweepParameter, ...]:
    """The ``[sweep.parameters]`` table: at least one parameter, their labels distinct."""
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
        parameter = _parameter(f, target, spec, names, mode)
        _check_label(f, parameter, "label" in spec, labels)
        labels[parameter.label] = parameter.key
        parameters.append(parameter)
    return tuple(parameters)


def _check_label(f: FileReader, parameter: SweepParameter, given: bool, labels: dict[str, str]) -> None:
    """The parameter's sweep.csv label: a column name (:data:`LABEL_RULE`) distinct from the other
    columns and from the earlier ``labels`` {label: key}, also as a figure's file name (rms_vs_LABEL.png)."""
    from ..sweep.figures import safe_name
    from ..sweep.table import sweep_columns

    label = parameter.label
    key = f"{parameter.key}.label" if given else parameter.key
    what = "the label" if given else "the label (the target, as no label is given)"
    bad = (
        len(label) > 100 or label != label.strip() or not label.isprintable() or any(c in label for c in ',"')
    )
    if bad:
        raise f.error(key, f"{what} {shorten(label)} is not a column name", LABEL_RULE)
    files = {safe_name(other): other_key for other, other_key in labels.items()}
    if label in labels or label in sweep_columns([]):
        where = f"the label of {labels[label]}" if label in labels else "a column of sweep.csv"
        raise f.error(key, f"{what} {label!r} is {where}", "a distinct column name (label = ...)")
    if safe_name(label) in files:
        raise f.error(
            key,
            f"{what} {label!r} gives the figure rms_vs_{safe_name(label)}.png, as the label of "
            f"{files[safe_name(label)]} does",
            "labels that differ in their letters, digits, '-', '_' or '.'",
        )


def _parameter(f: FileReader, target: str, spec: Any, names: list[str], mode: str) -> SweepParameter:
    """One ``"instance.variable" = { ... }`` entry of ``[sweep.parameters]``."""
    key = f"sweep.parameters.{target}"
    instance, variable = f.target(target, key, names)
    spec = f.table(spec, key)
    f.keys(spec, SWEEP_PARAMETER_KEYS, f"{key}.")
    apply = f.choice(spec.get("apply", SWEEP_APPLY[0]), f"{key}.apply", SWEEP_APPLY)
    kind = _value_key(f, spec, key, mode)
    values = None
    distribution = None
    if kind == "values":
        values = _listed_values(f, spec[kind], f"{key}.{kind}")
    elif kind == "linspace":
        values = _linspace(f, spec[kind], f"{key}.{kind}")
    else:
        distribution = _distribution(f, kind, spec[kind], f"{key}.{kind}")
    default_label = f"{target}.scale" if apply == "scale" else target
    return SweepParameter(
        target=target,
        instance=instance,
        variable=variable,
        apply=apply,
        values=values,
        distribution=distribution,
        label=f.string(spec.get("label", default_label), f"{key}.label"),
        key=key,
        kind=kind,
    )


def _value_key(f: FileReader, spec: dict, key: str, mode: str) -> str:
    """The one key giving the values: values or linspace (grid); uniform, normal or values (Monte Carlo)."""
    given = [k for k in SWEEP_VALUE_KEYS if k in spec]
    allowed = ("uniform", "normal", "values") if mode == "monte-carlo" else ("values", "linspace")
    if len(given) != 1 or given[0] not in allowed:
        problem = f"has {' and '.join(given)}" if given else "has none of values, linspace, uniform, normal"
        raise f.error(key, f"{problem} (mode = {mode!r})", f"exactly one of {', '.join(allowed)}")
    return given[0]


def _listed_values(f: FileReader, raw: Any, key: str) -> tuple[Any, ...]:
    """``values = [...]``: a non-empty list of swept values."""
    if not isinstance(raw, list) or not raw:
        raise f.error(key, f"is {describe(raw)}", "a non-empty list of values")
    return tuple(_sweep_value(f, item, f"{key}[{i}]") for i, item in enumerate(raw))


def _linspace(f: FileReader, raw: Any, key: str) -> tuple[float, ...]:
    """``linspace = [start, stop, count]``: count >= 2 evenly spaced values, both ends included."""
    if not isinstance(raw, list) or len(raw) != 3:
        raise f.error(key, f"is {describe(raw)}", "[start, stop, count]")
    start = f.number(raw[0], f"{key}[0]")
    stop = f.number(raw[1], f"{key}[1]")
    count = f.integer(raw[2], f"{key}[2]", 2)
    return tuple(start + (stop - start) * i / (count - 1) for i in range(count))


def _distribution(f: FileReader, kind: str, raw: Any, key: str) -> tuple[str, float, float]:
    """``uniform = [low, high]`` (low < high) or ``normal = [mean, std]`` (std > 0)."""
    if not isinstance(raw, list) or len(raw) != 2:
        what = "[low, high]" if kind == "uniform" else "[mean, standard deviation]"
        raise f.error(key, f"is {describe(raw)}", what)
    a = f.number(raw[0], f"{key}[0]")
    b = f.number(raw[1], f"{key}[1]")
    if kind == "uniform" and not a < b:
        raise f.error(key, f"[{a:g}, {b:g}] is empty", "[low, high] with low < high")
    if kind == "uniform" and not math.isfinite(b - a):
        raise f.error(key, f"[{a:g}, {b:g}] is wider than a float", "[low, high] with a finite high - low")
    if kind == "normal" and not b > 0.0:
        raise f.error(f"{key}[1]", f"is {b:g}", "a standard deviation > 0")
    return (kind, a, b)


def _sweep_value(f: FileReader, item: Any, key: str) -> Any:
    """A swept value: a number, boolean or string, or a list of numbers (one per element)."""
    if isinstance(item, list):
        if not item:
            raise f.error(key, "is an empty list", "a value or a list of one value per element")
        for i, element in enumerate(item):
            if isinstance(element, bool) or not isinstance(element, int | float):
                raise f.error(f"{key}[{i}]", f"is {describe(element)}", "a number")
        return tuple(item)
    if isinstance(item, dict) or not isinstance(item, bool | int | float | str):
        raise f.error(key, f"is {describe(item)}", "a number, boolean, string or a list of numbers")
    return item

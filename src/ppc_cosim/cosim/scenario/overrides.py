"""Start values from the command line: ``--set [RUN.]INSTANCE.VARIABLE=VALUE``.

``INSTANCE.VARIABLE=VALUE`` sets the start value in every run, on top of the
file's ``start`` and ``run_start``; ``RUN.INSTANCE.VARIABLE=VALUE`` (RUN one
of the scenario's runs, e.g. ``PPC_STSMC``) in that run alone, on top of
that. The first dot ends the instance (or run) name, so a variable name may
hold dots. VALUE is read as a TOML value (``120``, ``1e6``, ``true``,
``"text"``, ``[0.5, 1.2, -0.9]``), a bare word as a string (``rk4``), and
comma-separated values as a vector (``0.5,1.2,-0.9``: one per element).
The names and values are then checked against the FMUs exactly like a start
value in the file (:func:`~.resolve.plan_runs`), with the flag as the key.
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from .file_reader import FileReader, describe, shorten
from .model import InstanceSpec, Scenario

__all__ = ["SET_FORM", "parse_value", "with_start_overrides"]

SET_FORM = "INSTANCE.VARIABLE=VALUE or RUN.INSTANCE.VARIABLE=VALUE"
"""The two forms of a ``--set`` text, for messages."""

_Override = tuple[str | None, str, str, Any]
"""(run or None, key for messages, variable, value): an entry of InstanceSpec.overrides."""


def with_start_overrides(scenario: Scenario, texts: Sequence[str]) -> Scenario:
    """``scenario`` with the ``--set`` ``texts`` added to its instances (ScenarioError, one line,
    for a text that is not of :data:`SET_FORM`, names no instance or run, or repeats a variable)."""
    f = FileReader(scenario.path)
    added: dict[str, list[_Override]] = {spec.name: list(spec.overrides) for spec in scenario.instances}
    seen: dict[tuple[str | None, str, str], str] = {}
    for text in texts:
        run, instance, variable, value, key = _parse(f, scenario, text)
        target = (run, instance, variable)
        if target in seen:
            raise f.error(key, f"given twice ({seen[target]} and {shorten(text)})", "each variable set once")
        seen[target] = shorten(text)
        added[instance].append((run, key, variable, value))
    instances = tuple(_with(spec, added[spec.name]) for spec in scenario.instances)
    return replace(scenario, instances=instances)


def _with(spec: InstanceSpec, overrides: list[_Override]) -> InstanceSpec:
    return replace(spec, overrides=tuple(overrides)) if overrides else spec


def _parse(f: FileReader, scenario: Scenario, text: str) -> tuple[str | None, str, str, Any, str]:
    """(run or None, instance, variable, value, key) of one ``--set`` text."""
    target, equals, raw = text.partition("=")
    key = f"--set {target.strip() or shorten(text)}"
    if not equals or not target.strip():
        raise f.error(key, f"{shorten(text)} has no '='", SET_FORM)
    instances = [spec.name for spec in scenario.instances]
    runs = [name for name, _ in scenario.runs()] if scenario.varied is not None else []
    head, _, rest = target.strip().partition(".")
    run = None
    if head not in instances and head in runs:
        run = head
        head, _, rest = rest.partition(".")
    if head not in instances:
        within = f"run {run}: " if run else ""
        choices = f"INSTANCE one of {', '.join(instances)}"
        choices += f", RUN one of {', '.join(runs)}" if runs else ""
        raise f.error(key, f"{within}unknown instance {shorten(head)}", f"{SET_FORM} with {choices}")
    if not rest:
        raise f.error(key, f"{shorten(target)} names no variable", SET_FORM)
    return run, head, rest, parse_value(f, key, raw), key


def parse_value(f: FileReader, key: str, raw: str) -> Any:
    """The start value of a ``--set`` text: a TOML value, a bare word as a string, ``a,b,c`` as a
    vector (a tuple, like a list in the file)."""
    text = raw.strip()
    if not text:
        raise f.error(key, "has no value after '='", "a number, true/false, a string or values a,b,c")
    if text.startswith("["):
        try:
            items = _toml_value(text)
        except ValueError:
            items = None
        if not isinstance(items, list) or not items:
            raise f.error(key, f"{shorten(text)} is not a non-empty TOML list", "[v1, v2, ...] or v1,v2,...")
        return tuple(_scalar(f, key, item) for item in items)
    if "," in text and not text.startswith(('"', "'")):
        return tuple(_scalar(f, key, _word(f, key, part)) for part in text.split(","))
    return _scalar(f, key, _word(f, key, text))


def _word(f: FileReader, key: str, text: str) -> Any:
    """One value: TOML if it parses as such, else the text itself (a bare string such as rk4)."""
    text = text.strip()
    if not text:
        raise f.error(key, "has an empty element", "values a,b,c with none empty")
    try:
        return _toml_value(text)
    except ValueError:
        return text


def _toml_value(text: str) -> Any:
    """``text`` read as the TOML value of ``v = text`` (ValueError if it is not exactly one value)."""
    document = tomllib.loads(f"v = {text}")
    if list(document) != ["v"]:
        raise ValueError(f"{text!r} is more than one TOML value")
    return document["v"]


def _scalar(f: FileReader, key: str, value: Any) -> Any:
    """A number, boolean or string, as in a start table of the file."""
    if isinstance(value, dict | list) or not isinstance(value, bool | int | float | str):
        raise f.error(key, f"holds {describe(value)}", "a number, boolean, string or a list of them")
    return value

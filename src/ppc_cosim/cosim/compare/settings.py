"""Where two result folders' settings differ: their provenance.toml files, key by key.

Each file is flattened to dotted keys (``runs.PPC_STSMC.instances.controller.start.a40``) with
arrays kept whole; a key present in one file only is shown as ``(absent)`` in the other. The
``created`` time is not compared (it differs for every run).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..provenance import PROVENANCE_NAME, read_provenance

__all__ = ["NOT_COMPARED", "flatten", "format_settings", "settings_differences"]

NOT_COMPARED = ("created",)
"""Top-level provenance keys left out of the comparison."""

_ABSENT = object()


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{dotted key: value} of every non-table value of ``data`` (nested tables joined with '.')."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def settings_differences(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """(key, value in a, value in b) of every key whose values differ, in a's order then b's extras;
    a missing key's value is the module's ``_ABSENT`` marker (shown as "(absent)")."""
    flat_a, flat_b = (
        {k: v for k, v in flatten(d).items() if k.split(".", 1)[0] not in NOT_COMPARED} for d in (a, b)
    )
    keys = list(flat_a) + [k for k in flat_b if k not in flat_a]
    return [
        (k, flat_a.get(k, _ABSENT), flat_b.get(k, _ABSENT))
        for k in keys
        if flat_a.get(k, _ABSENT) != flat_b.get(k, _ABSENT)
    ]


def _shown(value: Any) -> str:
    return "(absent)" if value is _ABSENT else repr(value)


def format_settings(folders: Sequence[Path]) -> str:
    """The settings of every folder against the first one's, from their provenance.toml; one line
    naming the folders that have none."""
    provenances = {folder: read_provenance(folder) for folder in folders}
    missing = [str(f) for f, p in provenances.items() if p is None]
    if missing:
        return (
            f"settings: not compared: no {PROVENANCE_NAME} in {', '.join(missing)} "
            "(ppc-cosim run and paper write one)"
        )
    first = provenances[folders[0]] or {}
    blocks = []
    for folder in folders[1:]:
        diffs = settings_differences(first, provenances[folder] or {})
        head = f"settings ({PROVENANCE_NAME}), {folders[0]}  |  {folder}: "
        if not diffs:
            blocks.append(head + "the same (created times not compared)")
            continue
        lines = [head + f"{len(diffs)} differ (created times not compared)"]
        width = max(len(k) for k, _, _ in diffs)
        lines += [f"  {k:<{width}}  {_shown(va)}  |  {_shown(vb)}" for k, va, vb in diffs]
        blocks.append("\n".join(lines))
    return "\n".join(blocks)

"""The summary table a tuning prints at the end (Markdown), from the rows of trials.csv."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .spec import TuneSpec
from .trial import Limits

__all__ = ["format_tune_summary"]

Row = dict[str, object]


def _g(value: object) -> str:
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return f"{value:.3g}"
    return "-"


def _trial_cells(row: Row | None, spec: TuneSpec) -> list[str]:
    """objectives, peak |tau|, chattering, feasible of one row (dashes for none)."""
    if row is None:
        return ["-"] * (len(spec.objectives) + 3)
    feasible = "yes" if row["feasible"] is True else ("failed" if row["status"] == "failed" else "no")
    return [*(_g(row[o]) for o in spec.objectives), _g(row["max_abs_tau"]), _g(row["chattering"]), feasible]


def format_tune_summary(
    rows: Sequence[Row], spec: TuneSpec, labels: dict[str, list[str]], limits: Limits
) -> str:
    """Per controller: trials, feasible trials, the default gains' (trial 0) and the best feasible
    trial's objectives, peak |tau| and chattering, and the best gains."""
    metrics = [*spec.objectives, "peak |tau| (N m)", "chattering (N m/s)", "feasible"]
    head = [
        "controller",
        "trials",
        "feasible",
        *(f"default {m}" for m in metrics),
        "best trial",
        *(f"best {m}" for m in metrics[:-1]),
        "best gains",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for run, names in labels.items():
        mine = [r for r in rows if r["controller"] == run and r["status"] != "pending"]
        default = next((r for r in mine if r["trial"] == 0), None)
        best = next((r for r in mine if r["best"] is True), None)
        gains = ", ".join(f"{n} = {_g(best[n])}" for n in names) if best else "no feasible trial"
        cells = [
            run,
            str(len(mine)),
            str(sum(r["feasible"] is True for r in mine)),
            *_trial_cells(default, spec),
            str(best["trial"]) if best else "-",
            *(_trial_cells(best, spec)[:-1]),
            gains,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    bound = f", chattering <= {limits.chattering:.3g} N m/s" if limits.chattering is not None else ""
    lines.append("")
    lines.append(f"Constraints: peak |tau| <= {limits.max_abs_tau:.4g} N m{bound}, the run completes.")
    return "\n".join(lines)

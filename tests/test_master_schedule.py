"""The order of the FMI calls in one communication step (ppc_cosim.cosim.master.schedule)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from ppc_cosim.cosim.master import schedule


def _slot(name: str, n_in: int, n_read: int, gather: bool = False) -> Any:
    """A stand-in for a run-time slot: its calls are named after it."""
    return SimpleNamespace(
        name=name,
        n_in=n_in,
        n_read=n_read,
        gather=gather,
        src=np.arange(n_in),
        in_view=np.zeros(n_in),
        set_fn=f"{name}.set",
        step_fn=f"{name}.step",
        get_fn=f"{name}.get",
        set_args=(),
        step_args=(),
        get_args=(),
        SET_CALL="fmi2SetReal",
        STEP_CALL="fmi2DoStep",
        GET_CALL="fmi2GetReal",
    )


def _names(calls: list) -> list[str]:
    return [fn for fn, *_ in calls]


def test_gauss_seidel_sets_steps_and_gets_each_instance_in_turn() -> None:
    """Gauss-Seidel: each instance takes its inputs, steps and publishes before the next one; an
    instance without inputs makes no set call."""
    controller, plant, reference = _slot("c", 15, 15, gather=True), _slot("p", 3, 9), _slot("r", 0, 12)
    calls = schedule([[controller], [plant], [reference]])
    assert _names(calls) == ["c.set", "c.step", "c.get", "p.set", "p.step", "p.get", "r.step", "r.get"]


def test_jacobi_sets_all_then_steps_all_then_gets_all() -> None:
    """Jacobi: every instance's inputs are set from the same values, then all step, then all publish."""
    controller, plant, reference = _slot("c", 15, 15), _slot("p", 3, 9), _slot("r", 0, 12)
    calls = schedule([[controller, plant, reference]])
    assert _names(calls) == ["c.set", "p.set", "c.step", "p.step", "r.step", "c.get", "p.get", "r.get"]


def test_a_call_carries_its_gather_name_and_failure_time() -> None:
    """A gathering instance's set call carries its sources and buffer; only gets fail at t + h."""
    controller, sink = _slot("c", 4, 2, gather=True), _slot("s", 2, 0)
    calls = schedule([[controller], [sink]])
    gathers = {fn: gather for fn, _, gather, *_ in calls}
    assert gathers["c.set"][0] is controller.src and gathers["c.set"][1] is controller.in_view
    assert gathers["s.set"] is None
    assert [(fn, name, after) for fn, _, _, _, name, after in calls] == [
        ("c.set", "fmi2SetReal", False),
        ("c.step", "fmi2DoStep", False),
        ("c.get", "fmi2GetReal", True),
        ("s.set", "fmi2SetReal", False),
        ("s.step", "fmi2DoStep", False),
    ]

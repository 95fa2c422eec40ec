"""cosim.wiring: a run's value-vector owners and scalar connections, named again from the plan's indices."""

from __future__ import annotations

from ppc_cosim.cosim import wiring
from ppc_cosim.cosim.scenario import load_scenario, plan_runs


def _plan(text: str, write_scenario):
    (plan,) = plan_runs(load_scenario(write_scenario(text)))
    return plan


def test_wires_are_the_scenario_connections(tiny_loop_text, write_scenario):
    """The wires of the tiny loop are its two [[connections]], by target instance in file order."""
    plan = _plan(tiny_loop_text("jacobi"), write_scenario)
    got = [
        (plan.instances[w.source].name, w.source_var.name, plan.instances[w.target].name, w.target_var.name)
        for w in wiring.wires(plan)
    ]
    assert got == [("integrator", "x", "gain", "x"), ("gain", "y", "integrator", "u")]


def test_value_owners_name_the_recorded_columns(tiny_loop_text, write_scenario):
    """Each recorded column's value index is owned by the instance and variable the column is named after."""
    plan = _plan(tiny_loop_text("gauss-seidel"), write_scenario)
    owners = wiring.value_owners(plan)
    assert len(owners) == sum(len(spec.reads) for spec in plan.instances)
    names = []
    for name, position in plan.columns:
        instance, var = owners[position]
        names.append(f"{plan.instances[instance].name}.{var.name}")
        assert names[-1] == name
    assert sorted(names) == ["gain.y", "integrator.t_seen", "integrator.u", "integrator.x"]

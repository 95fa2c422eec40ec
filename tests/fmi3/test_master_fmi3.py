"""The FMPy master with FMI 3.0 FMUs: arrays wired whole or by element, start values, mixed editions,
failures and the libcosim engine's refusal, against the test FMU's formulas (tests/fmi3/fmus)."""

from __future__ import annotations

import numpy as np
import pytest

from ppc_cosim.cosim.master import simulate
from ppc_cosim.cosim.scenario import load_scenario, plan_runs

H, STEPS = 0.01, 5


def _chain(fmu, algorithm: str) -> str:
    """a -> b whole arrays, b.y[3] -> c.u[2] alone; a's u[2], c's u[1] and u[3] set as start values."""
    return f"""
name = "chain"
[experiment]
start = 0.0
stop = {STEPS * H}
step = {H}
[master]
algorithm = "{algorithm}"
order = ["a", "b", "c"]
[instances.a]
fmu = "{fmu}"
start = {{ k = 3.0, "u[2]" = 4.0, offset = 1, seed = 5, label = "A" }}
[instances.b]
fmu = "{fmu}"
[instances.c]
fmu = "{fmu}"
start = {{ "u[1]" = 7.0, "u[3]" = 9.0, negate = true }}
[[connections]]
from = "a.y"
to = "b.u"
[[connections]]
from = "b.y[3]"
to = "c.u[2]"
[record]
a = ["y", "x", "u"]
b = ["y"]
c = ["u[3]", "y", "x", "u[2]", "u[1]"]
"""


def _run(tmp_path, text: str):
    path = tmp_path / "scenario.toml"
    path.write_text(text, encoding="utf-8")
    (plan,) = plan_runs(load_scenario(path))
    return simulate(plan)


def _expected_chain(algorithm: str) -> dict[str, np.ndarray]:
    """The chain's columns from the test FMU's formulas: y = +-k u + offset, x(t + h) = x(t) + h sum(u);
    in initialisation every instance reads its inputs from the outputs as they stand before any
    exitInitializationMode (the defaults' y = 2 (0.5, 1.5, 2.5))."""
    steps = STEPS + 1
    a_u = np.array([0.5, 4.0, 2.5])
    a_y = 3.0 * a_u + 1.0
    b_y0 = 2.0 * np.array([1.0, 3.0, 5.0])
    b_y = np.vstack([b_y0] + [2.0 * a_y] * STEPS)
    c_u2 = np.empty(steps)
    c_u2[0] = 5.0  # b.y[3] before b left initialisation
    late = 1 if algorithm == "jacobi" else 0  # Jacobi: c steps on b's outputs of t_k
    for k in range(1, steps):
        c_u2[k] = b_y[k - late, 2]
    c_u = np.column_stack([np.full(steps, 7.0), c_u2, np.full(steps, 9.0)])
    c_x = np.concatenate([[0.0], np.cumsum(H * c_u[1:].sum(axis=1))])
    columns = {"a.x": H * 7.0 * np.arange(steps), "c.x": c_x}
    for i in range(3):
        columns[f"a.y[{i + 1}]"] = np.full(steps, a_y[i])
        columns[f"a.u[{i + 1}]"] = np.full(steps, a_u[i])
        columns[f"b.y[{i + 1}]"] = b_y[:, i]
        columns[f"c.u[{i + 1}]"] = c_u[:, i]
        columns[f"c.y[{i + 1}]"] = -2.0 * c_u[:, i]
    return columns


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_arrays_connected_whole_and_by_element(tiny3_fmu, tmp_path, algorithm):
    """Whole arrays, one element (its neighbours keep their start values), scalars and recorded inputs
    in any order give exactly the columns the test FMU's formulas predict, with either master."""
    outcome = _run(tmp_path, _chain(tiny3_fmu, algorithm))
    assert outcome.ok, outcome.message
    table = outcome.table
    np.testing.assert_allclose(table["time"], H * np.arange(STEPS + 1), rtol=0, atol=1e-15)
    for name, column in _expected_chain(algorithm).items():
        np.testing.assert_allclose(table[name], column, rtol=1e-14, atol=1e-15, err_msg=name)


def test_fmi2_and_fmi3_instances_in_one_loop(tiny3_fmu, test_fmus, tmp_path):
    """An FMI 2.0 TinyGain (y = -k x) and an FMI 3.0 instance in one Gauss-Seidel loop follow the
    recursion g(k+1) = -k w(k), w(k+1) = 2 g(k+1) + 1, with the unconnected elements held."""
    text = f"""
name = "mixed"
[experiment]
start = 0.0
stop = {STEPS * H}
step = {H}
[master]
order = ["gain", "v"]
[instances.gain]
fmu = "{test_fmus / "TinyGain.fmu"}"
start = {{ k = 0.25 }}
[instances.v]
fmu = "{tiny3_fmu}"
start = {{ offset = 1 }}
[[connections]]
from = "gain.y"
to = "v.u[2]"
[[connections]]
from = "v.y[2]"
to = "gain.x"
[record]
gain = ["y"]
v = ["y"]
"""
    outcome = _run(tmp_path, text)
    assert outcome.ok, outcome.message
    g, w = [0.0], [1.0]  # before any step TinyGain outputs 0, so v starts from y[2] = 2 * 0 + 1
    for _ in range(STEPS):
        g.append(-0.25 * w[-1])
        w.append(2.0 * g[-1] + 1.0)
    table = outcome.table
    np.testing.assert_allclose(table["gain.y"], g, rtol=1e-15, atol=0)
    np.testing.assert_allclose(table["v.y[2]"], w, rtol=1e-15, atol=0)
    assert set(table["v.y[1]"]) == {2.0} and set(table["v.y[3]"]) == {6.0}  # 2 * (0.5, 2.5) + 1


def _two(fmu, a_start: str, b_start: str) -> str:
    return f"""
name = "two"
[experiment]
start = 0.0
stop = 0.1
step = {H}
[instances.a]
fmu = "{fmu}"
start = {{ {a_start} }}
[instances.b]
fmu = "{fmu}"
start = {{ {b_start} }}
[[connections]]
from = "a.y"
to = "b.u"
"""


def test_an_error_status_names_the_instance_the_call_and_the_logged_text(tiny3_fmu, tmp_path):
    """fmi3DoStep returning fmi3Error ends the run with the rows before it and the FMU's logged message."""
    outcome = _run(tmp_path, _two(tiny3_fmu, "fail_at = 0.03", "k = 1.0"))
    assert outcome.status == "failed"
    assert outcome.message == (
        "run two: instance a (Fmi3TinyVector.fmu): fmi3DoStep at t = 0.03 s returned ERROR:"
        " fail_at = 0.03 reached at t = 0.03"
    )
    assert (outcome.failure.instance, outcome.failure.call, outcome.failure.status) == (
        "a",
        "fmi3DoStep",
        "ERROR",
    )
    assert outcome.table["time"].tolist() == [0.0, 0.01, 0.02, 0.03]
    assert [r.message for r in outcome.logs["a"]] == ["fail_at = 0.03 reached at t = 0.03"]


def test_terminate_simulation_ends_the_run_and_says_so(tiny3_fmu, tmp_path):
    """An FMU setting terminateSimulation in fmi3DoStep (status OK) ends the run at that step, saying why."""
    outcome = _run(tmp_path, _two(tiny3_fmu, "k = 1.0", "stop_at = 0.05"))
    assert outcome.status == "failed"
    assert "instance b (Fmi3TinyVector.fmu): fmi3DoStep at t = 0.05 s returned OK: terminateSimulation" in (
        outcome.message
    )
    assert outcome.table["time"].tolist() == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], abs=1e-15)


def _cli(tmp_path, fmu, *args: str) -> tuple[int, str]:
    """Exit code and stderr of ``ppc-cosim ARGS[0] TWO.toml ARGS[1:]`` on a Jacobi scenario of ``fmu``."""
    import contextlib
    import io

    from ppc_cosim.cli import main

    path = tmp_path / "two.toml"
    path.write_text(_two(fmu, "k = 1.0", "k = 2.0") + '[master]\nalgorithm = "jacobi"\n', encoding="utf-8")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main([args[0], str(path), *args[1:]])
    return code, err.getvalue()


def test_libcosim_refuses_an_fmi3_fmu_in_one_line(tiny3_fmu, tmp_path):
    """`run --engine libcosim` on an FMI 3.0 FMU: exit 1, one line naming the FMU and --engine fmpy."""
    code, err = _cli(tmp_path, tiny3_fmu, "run", "--engine", "libcosim", "--out", str(tmp_path / "out"))
    assert code == 1 and err.count("\n") == 1 and "Traceback" not in err, err
    assert str(tiny3_fmu) in err and "FMI 3.0" in err and "--engine fmpy" in err


@pytest.mark.parametrize("command", ["export-ssp", "export-system"])
def test_the_exports_refuse_an_fmi3_fmu_in_one_line(tiny3_fmu, tmp_path, command):
    """export-ssp and export-system (scalar FMI 2.0 connectors) refuse an FMI 3.0 FMU in one line."""
    code, err = _cli(tmp_path, tiny3_fmu, command, "--out", str(tmp_path / "export.out"))
    assert code == 1 and err.count("\n") == 1 and "Traceback" not in err, err
    assert str(tiny3_fmu) in err and "FMI 3.0 FMU" in err

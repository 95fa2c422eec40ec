"""Start values of every FMI type (Real, Integer, Boolean, Enumeration, String) reach the FMU through
both engines, by the one table of ppc_cosim.cosim.start_values."""

from __future__ import annotations

import contextlib
import io
import sys
import zipfile
from pathlib import Path

import pandas as pd
import pytest

from ppc_cosim.cosim.fmu_loader import FmuVariable, read_fmu_description
from ppc_cosim.cosim.runner import run_scenario
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.start_values import StartValueError, set_start_values

HERE = Path(__file__).resolve().parent
TYPE_DEFINITIONS = (
    '<TypeDefinitions><SimpleType name="Mode"><Enumeration>'
    '<Item name="first" value="1"/><Item name="second" value="2"/><Item name="third" value="3"/>'
    "</Enumeration></SimpleType></TypeDefinitions>\n\t"
)
START = {"r": 2.25, "i": -7, "b": True, "e": 3, "s": "ppc-cosim"}
"""The start values the test sets, one per type (e is the Enumeration)."""


def _declare_enumeration(fmu: Path) -> None:
    """Rewrite the FMU's model description: parameter e becomes an Enumeration of type Mode."""
    with zipfile.ZipFile(fmu) as archive:
        entries = {info: archive.read(info) for info in archive.infolist()}
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for info, data in entries.items():
            if info.filename == "modelDescription.xml":
                text = data.decode("utf-8")
                text = text.replace("<LogCategories>", TYPE_DEFINITIONS + "<LogCategories>", 1)
                head, tail = text.split('<ScalarVariable name="e"', 1)
                tail = tail.replace("<Integer ", '<Enumeration declaredType="Mode" ', 1)
                data = (head + '<ScalarVariable name="e"' + tail).encode("utf-8")
            archive.writestr(info, data)


@pytest.fixture(scope="module")
def echo_fmu(tmp_path_factory) -> Path:
    """TypeEcho.fmu (tests/scenario/fmus/type_echo_slave.py) with e declared an Enumeration."""
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("type_echo")
    with contextlib.redirect_stdout(io.StringIO()):
        FmuBuilder.build_FMU(HERE / "fmus" / "type_echo_slave.py", dest=out)
    sys.modules.pop("type_echo_slave", None)
    fmu = out / "TypeEcho.fmu"
    _declare_enumeration(fmu)
    return fmu


def test_the_echo_fmu_has_one_parameter_of_each_type(echo_fmu):
    """TypeEcho's model description declares r, i, b, e, s as Real, Integer, Boolean, Enumeration, String."""
    types = {v.name: v.type for v in read_fmu_description(echo_fmu).variables}
    assert {name: types[name] for name in START} == {
        "r": "Real",
        "i": "Integer",
        "b": "Boolean",
        "e": "Enumeration",
        "s": "String",
    }


def _run_echo(write_scenario, fmu: Path, out: Path, engine: str, start: dict[str, object]):
    """Run TypeEcho with ``start`` under Jacobi for two steps of 0.1 s: (result, its CSV or None)."""
    if engine == "libcosim":
        pytest.importorskip("libcosimpy")
    values = ", ".join(f"{k} = {_toml(v)}" for k, v in start.items())
    text = f"""
        name = "echo"
        [experiment]
        stop = 0.2
        step = 0.1
        [master]
        algorithm = "jacobi"
        [instances.echo]
        fmu = "{fmu}"
        start = {{ {values} }}
    """
    (result,) = run_scenario(load_scenario(write_scenario(text)), out, engine=engine, show_progress=False)
    return result, (pd.read_csv(result.csv) if result.ok else None)


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    return f'"{value}"' if isinstance(value, str) else repr(value)


ECHOES = {
    "r": ("echo.r_out", 2.25),
    "i": ("echo.i_out", -7.0),
    "b": ("echo.b_out", 1.0),
    "e": ("echo.e_out", 3.0),
    "s": ("echo.s_out", float(sum(ord(c) for c in "ppc-cosim"))),
}
"""What TypeEcho outputs for each of START (its docstring's rules, worked out by hand)."""


@pytest.mark.parametrize(
    ("engine", "names"),
    [("fmpy", "ribes"), ("libcosim", "ribs")],
    ids=["fmpy", "libcosim"],
)
def test_every_type_of_start_value_reaches_the_fmu(echo_fmu, write_scenario, tmp_path, engine, names):
    """With either engine the FMU's Real echoes of its typed parameters equal the scenario's start values
    at every row (libcosim: all but the Enumeration, which libcosim 0.0.6 does not support)."""
    result, frame = _run_echo(write_scenario, echo_fmu, tmp_path, engine, {n: START[n] for n in names})
    assert result.ok, result.message
    assert len(frame) == 3
    for name in names:
        column, value = ECHOES[name]
        assert (frame[column] == value).all(), (column, frame[column].tolist())


def test_libcosim_refuses_an_enumeration_start_value_in_one_line(echo_fmu, write_scenario, tmp_path):
    """libcosim ignores Enumeration variables: a start value of one fails the run, naming it, in one line."""
    result, _ = _run_echo(write_scenario, echo_fmu, tmp_path, "libcosim", START)
    assert result.status == "failed" and "\n" not in result.message
    assert "instance echo: libcosim rejected the start value e = 3" in result.message


def _variable(name: str, type_: str, vr: int) -> FmuVariable:
    return FmuVariable(name, vr, type_, "parameter", "fixed")


def test_an_enumeration_is_set_with_the_integer_setter_and_a_rejection_names_the_value():
    """An Enumeration goes to fmi2SetInteger (FMI 2.0); a setter returning False or raising is refused."""
    calls: list[tuple[str, int, object]] = []

    def setter(kind: str, accept: bool = True):
        def set_one(vr: int, value: object) -> bool:
            calls.append((kind, vr, value))
            return accept

        return set_one

    setters = {kind: setter(kind) for kind in ("Real", "Integer", "Boolean", "String")}
    values = [
        (_variable(n, t, vr), v)
        for vr, (n, t, v) in enumerate(
            [
                ("r", "Real", 1.5),
                ("i", "Integer", 2),
                ("b", "Boolean", True),
                ("e", "Enumeration", 3),
                ("s", "String", "x"),
            ]
        )
    ]
    set_start_values(values, setters)
    assert calls == [
        ("Real", 0, 1.5),
        ("Integer", 1, 2),
        ("Boolean", 2, True),
        ("Integer", 3, 3),
        ("String", 4, "x"),
    ]
    with pytest.raises(StartValueError, match=r"the start value e = 3 was rejected") as caught:
        set_start_values(values, {**setters, "Integer": lambda vr, value: vr != 3})
    assert caught.value.variable.name == "e" and caught.value.status == 3

    class RefusedError(Exception):
        status = 2

    def refuse(vr: int, value: object) -> None:
        raise RefusedError

    with pytest.raises(StartValueError) as caught:
        set_start_values(values, {**setters, "Boolean": refuse})
    assert caught.value.variable.name == "b" and caught.value.status == 2

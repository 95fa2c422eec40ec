"""Each built FMU reproduces its committed reference result (tests/reference_results/NAME.csv).

The files and their format: tests/reference_results/README.md; regenerate them with
``python tests/reference_results/regenerate.py`` after a deliberate change of a model.
"""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

REFERENCE_RESULTS = Path(__file__).resolve().parents[1] / "reference_results"
MODELS = ["Manipulator", "Reference", "PPC_STSMC", "SMC", "TSMC", "FTSMC"]
RTOL = 1e-9


def read_reference(name: str) -> tuple[list[str], np.ndarray]:
    """The header and the rows of NAME.csv (every float parsed exactly)."""
    lines = (REFERENCE_RESULTS / f"{name}.csv").read_text(encoding="utf-8").splitlines()
    return lines[0].split(","), np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


@pytest.mark.parametrize("name", MODELS)
def test_fmu_reproduces_its_reference_result(open_fmu_instance, built_fmus, name):
    """Fed the file's inputs at each t_k, the FMU's outputs at t_k are the file's, to 1e-9 of each column.

    Each output's error is measured against the column's largest magnitude, so that columns
    crossing zero (e, S) are compared at their own size. On the machine that wrote the files the
    outputs are bit-identical (the same float operations in the same order); the tolerance leaves
    room for another platform's libm, BLAS or Pinocchio build (a few ulp per operation, grown over
    200 steps) and stays 100 times below a change of one parameter by one part in a million
    (a40 = 100.0001, mismatch = 0.2000001, c01 = 5.000001, ... move some output by 1.6e-7 to
    1.1e-6 of its column, measured).
    """
    header, rows = read_reference(name)
    fmu = open_fmu_instance(built_fmus[name], name.lower())
    causality = {column: fmu.variables[column].causality for column in header[1:]}
    inputs = [i for i, column in enumerate(header) if causality.get(column) == "input"]
    outputs = [i for i, column in enumerate(header) if causality.get(column) == "output"]
    declared = {v.name for v in fmu.variables.values() if v.causality in ("input", "output")}
    assert {header[i] for i in inputs + outputs} == declared, "the file must cover every input and output"
    t = rows[:, 0]
    h = t[1] - t[0]
    np.testing.assert_array_equal(t, t[0] + np.arange(len(t)) * h)
    input_refs = [fmu.variables[header[i]].vr for i in inputs]
    output_refs = [fmu.variables[header[i]].vr for i in outputs]
    actual = np.empty((len(rows), len(outputs)))
    for k, row in enumerate(rows):
        actual[k] = fmu.slave.getReal(output_refs)
        fmu.slave.setReal(input_refs, list(row[inputs]))
        if k + 1 < len(rows):
            fmu.slave.doStep(t[k], h)
    expected = rows[:, outputs]
    scale = np.max(np.abs(expected), axis=0)
    worst = np.max(np.abs(actual - expected) / np.where(scale > 0.0, scale, 1.0))
    assert worst <= RTOL, (name, worst)


def test_the_regeneration_script_writes_the_committed_files(fmu_dir, tmp_path):
    """regenerate.py (the project's master on the shortened paper loops) writes the committed CSVs byte
    for byte: the files are current, and the master and this test's per-FMU stepping agree."""
    spec = importlib.util.spec_from_file_location("regenerate", REFERENCE_RESULTS / "regenerate.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    (tmp_path / "out").mkdir()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        written = script.regenerate(fmu_dir, tmp_path, tmp_path / "out")
    assert sorted(path.stem for path in written) == sorted(MODELS)
    for path in written:
        assert path.read_bytes() == (REFERENCE_RESULTS / path.name).read_bytes(), path.name

"""The libcosim engine: a second, independent Jacobi master running the same FMUs (docs/other-tools.md).

libcosim counts time in integer nanoseconds and hands the FMUs t_k = (k step_ns) / 1e9 and
h_k = t_(k+1) - t_k; the project's master hands them t0 + k h and h. The two clocks agree bit for
bit when h is a power of two in seconds that is also a whole number of ns (2^-9 s = 1953125 ns):
there the two masters must give identical CSVs. At the paper's 1 ms they differ in the last bit
of t and h, which PPC_STSMC and SMC carry to about 1e-12 over 2 s; TSMC and FTSMC amplify it past
1e-9 within 1.2 s, so the 1 ms comparison covers PPC_STSMC and SMC (the runs are kept short: a
libcosim step costs about twice an FMPy step here).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pandas as pd

from ppc_cosim.cli import main
from ppc_cosim.cosim.runner import run_scenario
from ppc_cosim.cosim.scenario import load_scenario

CONTROLLERS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]
BINARY_STEP = 2.0**-9  # s: exact in binary and 1953125 ns


def _run_both(path, out):
    scenario = load_scenario(path)
    ours = run_scenario(scenario, out / "fmpy", engine="fmpy", show_progress=False)
    theirs = run_scenario(scenario, out / "libcosim", engine="libcosim", show_progress=False)
    return ours, theirs


def test_libcosim_equals_the_jacobi_master_bit_for_bit_on_a_binary_step(paper_scenario, tmp_path):
    """At h = 2^-9 s every row of the four controllers' CSVs is identical, PPC_STSMC's failure too."""
    path = paper_scenario(CONTROLLERS, step=BINARY_STEP, stop=7.0)
    ours, theirs = _run_both(path, tmp_path)
    statuses = {r.name: r.status for r in ours}
    assert statuses == {r.name: r.status for r in theirs}
    # under Jacobi at 1.95 ms the proposed controller leaves its envelope before 7 s (measured 6.418 s)
    assert statuses == {"PPC_STSMC": "failed", "SMC": "ok", "TSMC": "ok", "FTSMC": "ok"}
    for a, b in zip(ours, theirs, strict=True):
        x, y = pd.read_csv(a.csv), pd.read_csv(b.csv)
        assert list(x.columns) == list(y.columns)
        assert x.shape == y.shape and x.shape[0] > 3000
        np.testing.assert_array_equal(x.to_numpy(), y.to_numpy(), err_msg=a.name)
    # the failure's fields: the same time and envelope exit (from the same rows); libcosim cannot name the FMU
    fmpy_failure, libcosim_failure = ours[0].failure, theirs[0].failure
    assert (fmpy_failure.instance, fmpy_failure.call) == ("controller", "fmi2DoStep")
    assert (libcosim_failure.instance, libcosim_failure.call, libcosim_failure.status) == (
        None,
        "cosim_execution_step",
        None,
    )
    assert libcosim_failure.time == fmpy_failure.time and libcosim_failure.envelope == fmpy_failure.envelope
    assert fmpy_failure.envelope is not None and abs(fmpy_failure.envelope.normalised_error) >= 1.0


def test_libcosim_matches_the_jacobi_master_on_the_paper_task(paper_scenario, tmp_path):
    """At the paper's 1 ms, 2 s: q and tau of PPC_STSMC and SMC agree to 1e-9 at every communication point."""
    path = paper_scenario(["PPC_STSMC", "SMC"], step=0.001, stop=2.0)
    ours, theirs = _run_both(path, tmp_path)
    for a, b in zip(ours, theirs, strict=True):
        assert a.ok and b.ok, (a.message, b.message)
        x, y = pd.read_csv(a.csv), pd.read_csv(b.csv)
        assert list(x.columns) == list(y.columns) and x.shape == y.shape == (2001, x.shape[1])
        np.testing.assert_array_equal(x["time"], y["time"])
        columns = [c for c in x.columns if c.startswith(("plant.q[", "controller.tau["))]
        assert len(columns) == 6
        worst = np.max(np.abs(x[columns].to_numpy() - y[columns].to_numpy()))
        assert worst <= 1e-9, f"{a.name}: max |difference| {worst:.3g}"
        # row k holds the outputs before stepping at t_k: the controller's tau of row 0 is 0 in both
        assert (x.loc[0, columns[3:]] == 0).all() and (y.loc[0, columns[3:]] == 0).all()


def test_libcosim_refuses_a_gauss_seidel_scenario(paper_scenario, tmp_path, capsys):
    """--engine libcosim refuses a Gauss-Seidel scenario: exit 1, one line naming --master jacobi, no run."""
    path = paper_scenario(["SMC"], stop=0.01, master="gauss-seidel")
    out = tmp_path / "out"
    code = main(["run", str(path), "--engine", "libcosim", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 1
    assert len(err.splitlines()) == 1 and "--master jacobi" in err and "Jacobi" in err
    assert not out.exists()
    assert main(["run", str(path), "--engine", "libcosim", "--master", "jacobi", "--out", str(out)]) == 0
    assert (out / "paper.csv").is_file()  # a list of one FMU is one run, named after the scenario


def test_libcosim_reports_a_start_value_the_fmu_rejects(paper_scenario, tmp_path):
    """A plant start value the FMU rejects ends the libcosim run as failed at t = 0, naming the plant.

    libcosim does not treat an error the FMU logs in initialisation as a failure (the FMPy
    master does): the run fails at the plant's first doStep, so row 0 (the initial state) is kept.
    """
    path = paper_scenario(["SMC"], stop=0.01, plant_start={"integrator": "bogus"})
    (result,) = run_scenario(load_scenario(path), tmp_path, engine="libcosim", show_progress=False)
    assert result.status == "failed"
    assert "libcosim step failed at t = 0 s" in result.message and "plant" in result.message
    assert "\n" not in result.message
    assert result.csv.name == "paper.failed.csv" and len(pd.read_csv(result.csv)) == 1


def test_the_runner_does_not_import_libcosimpy():
    """Importing ppc_cosim.cosim.runner (and listing its engines) leaves libcosimpy unimported until a run."""
    code = (
        "import sys, ppc_cosim.cosim.runner as r; assert sorted(r.ENGINES) == ['fmpy', 'libcosim'];"
        " assert 'libcosimpy' not in sys.modules, 'eager import'"
    )
    subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})

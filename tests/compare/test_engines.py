"""Our FMPy run against our libcosim run of the same scenario (Jacobi), and a copy with one signal changed.

The engines hand the FMUs the same t_k but for the last bit (libcosim counts integer ns; the FMPy
master computes t0 + k h: src/ppc_cosim/cosim/engines/libcosim.py), so their results agree to
round-off where the control law is smooth (PPC_STSMC, SMC), and the terminal sliding surfaces of
TSMC and FTSMC amplify that last bit (tests/interop/test_libcosim.py).
"""

from __future__ import annotations

import csv

from .conftest import Outcome


def _signal_count(path) -> int:
    with path.open(newline="") as stream:
        return len(next(csv.reader(stream))) - 1


def _row(outcome: Outcome, signal: str) -> list[str]:
    return next(line.split() for line in outcome.out.splitlines() if line.split()[:1] == [signal])


def test_smooth_laws_agree_across_engines_within_the_default_tolerance(engine_runs, cli):
    """PPC_STSMC, SMC: every signal of the libcosim run is within 1e-9 + 1e-5 |a| of the FMPy run, 0-2 s."""
    fmpy, libcosim = engine_runs
    for name in ("PPC_STSMC", "SMC"):
        outcome = cli("compare", fmpy / f"{name}.csv", libcosim / f"{name}.csv")
        count = _signal_count(fmpy / f"{name}.csv")
        assert outcome.code == 0, outcome.out
        assert "identical time grids, compared point by point" in outcome.out
        assert "common range 0 to 2 s, 2001 reference samples" in outcome.out
        assert f"summary: {count} of {count} signals within tolerance" in outcome.out


def test_all_four_runs_agree_across_engines_at_atol_1e_7(engine_runs, cli):
    """The two folders, paired by run name, agree at --atol 1e-7 over the common 0-2 s.

    Why 1e-7: TSMC's and FTSMC's terminal terms carry the clocks' last-bit difference to 7.7e-9
    (TSMC's S[2], measured) by t = 2 s; 1e-7 is 13 times that, and 100 times below the tracking
    errors e (about 1e-5 rad) that the comparison is meant to watch.
    """
    fmpy, libcosim = engine_runs
    outcome = cli("compare", fmpy, libcosim, "--atol", "1e-7")
    assert outcome.code == 0, outcome.out
    assert "metric" in outcome.out.splitlines()[0]
    for name in ("PPC_STSMC", "SMC", "TSMC", "FTSMC"):
        count = _signal_count(fmpy / f"{name}.csv")
        assert f"summary: {count} of {count} signals within tolerance: {libcosim / name}.csv" in outcome.out
    assert "overall: 4 of 4 comparisons within tolerance" in outcome.out


def test_a_copy_with_one_signal_shifted_after_5_s_fails_naming_it_and_5_000_s(engine_runs, cli, tmp_path):
    """plant.q[2] + 1e-4 rad from t = 5 s on: exit 1, plant.q[2] alone outside, first out at t = 5.000 s."""
    fmpy, _ = engine_runs
    source, copy = fmpy / "PPC_STSMC.csv", tmp_path / "PPC_STSMC_shifted.csv"
    with source.open(newline="") as stream:
        rows = list(csv.reader(stream))
    column = rows[0].index("plant.q[2]")
    first = None
    for row in rows[1:]:
        if float(row[0]) >= 5.0:
            first = first or row[0]
            row[column] = repr(float(row[column]) + 1e-4)
    with copy.open("w", newline="") as stream:
        csv.writer(stream, lineterminator="\n").writerows(rows)
    assert first is not None and float(first) == 5.0
    outcome = cli("compare", source, copy)
    assert outcome.code == 1
    assert _row(outcome, "plant.q[2]")[-2:] == ["5.000", "FAIL"]
    others = [line for line in outcome.out.splitlines() if line.endswith("FAIL")]
    assert len(others) == 1
    assert "1 outside: plant.q[2] (from t = 5.000 s)" in outcome.out

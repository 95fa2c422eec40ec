"""Bounded memory and the documented limits (issue 12, item 5): rows stream to disk from a buffer of
one chunk, and a plan beyond a limit (steps, sweep runs, extracted FMU size, modelDescription.xml size)
is refused before anything runs, in one line naming the limit's environment variable."""

from __future__ import annotations

import math
import time
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ppc_cosim.cosim.fmu_loader import read_fmu_description
from ppc_cosim.cosim.limits import LimitError
from ppc_cosim.cosim.master import CHUNK, simulate
from ppc_cosim.cosim.results import read_summary, run_metrics
from ppc_cosim.cosim.runner import run_one
from ppc_cosim.cosim.scenario import load_scenario, plan_runs
from ppc_cosim.cosim.sweep import run_sweep
from ppc_cosim.errors import FMUFileError


def _last_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    return stderr.strip().splitlines()[-1]


def test_a_run_beyond_the_step_limit_is_refused_before_anything_and_the_variable_raises_it(
    tiny_file, ppc_cosim, tmp_path
):
    """100 steps against PPC_COSIM_MAX_STEPS = 50: one line naming the run, the count, the limit and the
    variable, exit 1, no output folder; with the limit at 100 the same run goes."""
    scenario = tiny_file(stop=1.0, step=0.01)
    out = tmp_path / "out"
    refused = ppc_cosim("run", scenario, "--out", out, env={"PPC_COSIM_MAX_STEPS": "50"})
    assert refused.returncode == 1
    assert _last_line(refused.stderr) == (
        f"ppc-cosim run: error: {scenario}: run tiny (0 to 1 s in steps of 0.01 s): 100 steps exceed the "
        "limit of 50; set PPC_COSIM_MAX_STEPS to a larger number to allow it"
    )
    assert not out.exists()
    allowed = ppc_cosim("run", scenario, "--out", out, env={"PPC_COSIM_MAX_STEPS": "100"})
    assert allowed.returncode == 0, allowed.stderr
    assert len(pd.read_csv(out / "tiny.csv")) == 101


def test_the_default_step_limit_refuses_stop_20000_at_1_ms(tiny_file, ppc_cosim, tmp_path):
    """--stop 20000 at a 1 ms step (2e7 steps, the 5 GB allocation of the issue) is refused at once by
    the default limit of 1,000,000 steps."""
    done = ppc_cosim("run", tiny_file(), "--stop", "20000", "--out", tmp_path / "out")
    assert done.returncode == 1
    expected = "20,000,000 steps exceed the limit of 1,000,000; set PPC_COSIM_MAX_STEPS"
    assert expected in _last_line(done.stderr)
    assert not (tmp_path / "out").exists()


def test_a_10_to_the_12_step_plan_streams_instead_of_allocating(tiny_file, ppc_cosim, tmp_path):
    """step = 1e-6, stop = 1e6 (10^12 steps, a 36 TiB result array before) with the limit raised: the
    run starts at once and ends with the integrator's discard at t = 1 ms, 1001 rows on disk, exit 1."""
    scenario = tiny_file(stop=1e6, step=1e-6, fail_at=0.001, fail_mode=1)
    out = tmp_path / "out"
    done = ppc_cosim("run", scenario, "--out", out, env={"PPC_COSIM_MAX_STEPS": str(10**13)})
    assert done.returncode == 1
    *_, failure, closing = done.stderr.strip().splitlines()  # the run's failure, then the command's line
    assert "fmi2DoStep at t = 0.001 s returned DISCARD" in failure
    assert closing.endswith(f"1 of 1 run(s) did not complete (summary.csv in {out})")
    (row,) = read_summary(out / "summary.csv")
    assert (row["status"], row["rows"]) == ("failed", 1001)
    assert len(pd.read_csv(out / "tiny.failed.csv")) == 1001


class _Counter:
    """A recorder that only counts the rows it is sent and the largest chunk."""

    def __init__(self) -> None:
        self.rows = 0
        self.largest = 0

    def write(self, rows: np.ndarray) -> None:
        self.rows += len(rows)
        self.largest = max(self.largest, len(rows))


def _engine_peak(tiny_file, steps: int) -> tuple[int, _Counter]:
    """Peak traced memory (bytes) of the FMPy master running ``steps`` steps into a counting recorder."""
    (plan,) = plan_runs(load_scenario(tiny_file(stop=steps * 0.001, step=0.001, name=f"n{steps}")))
    counter = _Counter()
    simulate(plan, counter)  # once, so imports and caches do not count
    counter = _Counter()
    tracemalloc.start()
    try:
        outcome = simulate(plan, counter)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert outcome.ok
    return peak, counter


def test_the_master_holds_one_chunk_of_rows_whatever_the_run_length(tiny_file):
    """Ten times the steps costs the engine no more memory: the rows come in chunks of at most CHUNK and
    the peak grows by far less than the 1.8 MB the extra rows would take (5 columns of 8 bytes)."""
    short_peak, short = _engine_peak(tiny_file, 5_000)
    long_peak, long = _engine_peak(tiny_file, 50_000)
    extra_rows_bytes = 45_000 * 5 * 8
    assert long_peak - short_peak < extra_rows_bytes / 10
    assert (short.rows, long.rows) == (5_001, 50_001)
    assert long.largest <= CHUNK


def test_the_summary_from_the_kept_columns_equals_the_one_of_the_whole_csv(
    fmu_dir, paper_scenario_text, write_scenario, tmp_path
):
    """A paper run's summary metrics (kept in memory: only the metric columns) are exactly those
    computed from every column of its CSV read back."""
    text = paper_scenario_text(fmu_dir, "PPC_STSMC", name="short", stop=0.6, window=[0.1, 0.6])
    (plan,) = plan_runs(load_scenario(write_scenario(text)))
    result = run_one(plan, tmp_path / "out")
    assert result.ok
    frame = pd.read_csv(result.csv)
    expected = run_metrics(frame, plan.metrics)
    assert len(frame.columns) > 16  # more columns than the metrics need
    for key, value in expected.items():
        got = result.summary[key]
        assert (math.isnan(got) and math.isnan(value)) or got == value, key


def _sweep_text(fmus: Path) -> str:
    """The tiny loop with a 1000 x 1000 grid (10^6 points)."""
    return (
        'name = "huge"\n[experiment]\nstop = 0.1\nstep = 0.01\n'
        f'[instances.gain]\nfmu = "{fmus / "TinyGain.fmu"}"\n'
        f'[instances.integrator]\nfmu = "{fmus / "TinyIntegrator.fmu"}"\n'
        '[[connections]]\nfrom = "integrator.x"\nto = "gain.x"\n'
        '[[connections]]\nfrom = "gain.y"\nto = "integrator.u"\n'
        "[sweep]\n[sweep.parameters]\n"
        '"integrator.x0" = { linspace = [0.0, 1.0, 1000] }\n'
        '"gain.k" = { linspace = [1.0, 2.0, 1000] }\n'
    )


def test_a_sweep_of_a_million_points_is_refused_at_once(test_fmus, write_scenario, ppc_cosim, tmp_path):
    """10^6 points x 1 run beyond PPC_COSIM_MAX_SWEEP_RUNS (100,000): refused before planning (in seconds,
    not the minute and 2 GB of planning), in one line, by run_sweep and by ppc-cosim sweep (exit 1)."""
    path = write_scenario(_sweep_text(test_fmus), "huge.toml")
    out = tmp_path / "out"
    began = time.monotonic()
    with pytest.raises(LimitError) as caught:
        run_sweep(load_scenario(path), out, show_progress=False)
    assert time.monotonic() - began < 10
    assert str(caught.value) == (
        f"{path}: sweep (1,000,000 points x 1 run(s)): 1,000,000 sweep runs exceed the limit of 100,000; "
        "set PPC_COSIM_MAX_SWEEP_RUNS to a larger number to allow it"
    )
    done = ppc_cosim("sweep", path, "--out", out)
    assert done.returncode == 1
    assert _last_line(done.stderr) == f"ppc-cosim sweep: error: {caught.value}"
    assert not out.exists()


def _rebuilt(source: Path, target: Path, extra: dict[str, bytes], xml_padding: int = 0) -> Path:
    """``source`` copied to ``target`` with the entries ``extra`` added and modelDescription.xml padded
    with a comment of ``xml_padding`` bytes."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as new:
        for info in old.infolist():
            data = old.read(info)
            if info.filename == "modelDescription.xml" and xml_padding:
                head, _, rest = data.partition(b"?>")
                data = head + b"?>\n<!--" + b" " * xml_padding + b"-->" + rest
            new.writestr(info, data)
        for name, data in extra.items():
            new.writestr(name, data)
    return target


def test_an_fmu_that_expands_beyond_the_limit_is_refused_before_extracting(test_fmus, tmp_path, monkeypatch):
    """TinyGain.fmu plus 3 MB of zeros (a few kB compressed) against PPC_COSIM_MAX_FMU_BYTES = 2 MB:
    FMUFileError naming the file, the size, the limit and the variable; with 4 MB it is accepted."""
    fmu = _rebuilt(test_fmus / "TinyGain.fmu", tmp_path / "Bomb.fmu", {"resources/zeros.bin": bytes(3 << 20)})
    assert fmu.stat().st_size < 1 << 20
    monkeypatch.setenv("PPC_COSIM_MAX_FMU_BYTES", str(2 << 20))
    with pytest.raises(FMUFileError) as caught:
        read_fmu_description(fmu)
    message = str(caught.value)
    assert message.startswith(f"{fmu}: refused before extracting: ")
    assert "bytes extracted exceed the limit of 2,097,152; set PPC_COSIM_MAX_FMU_BYTES" in message
    monkeypatch.setenv("PPC_COSIM_MAX_FMU_BYTES", str(4 << 20))
    assert read_fmu_description(fmu).model_identifier == "TinyGain"


def test_a_model_description_beyond_the_limit_is_refused_before_it_is_read(test_fmus, tmp_path, monkeypatch):
    """A modelDescription.xml padded to over 2 MB against PPC_COSIM_MAX_XML_BYTES = 1 MB: refused naming
    the limit, without parsing (memory stays far below the XML's size); accepted with 4 MB."""
    fmu = _rebuilt(test_fmus / "TinyGain.fmu", tmp_path / "Big.fmu", {}, xml_padding=2 << 20)
    monkeypatch.setenv("PPC_COSIM_MAX_XML_BYTES", str(1 << 20))
    tracemalloc.start()
    try:
        with pytest.raises(FMUFileError) as caught:
            read_fmu_description(fmu)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert f"{fmu}: modelDescription.xml refused before reading it: " in str(caught.value)
    assert "exceed the limit of 1,048,576; set PPC_COSIM_MAX_XML_BYTES" in str(caught.value)
    assert peak < 1 << 20
    monkeypatch.setenv("PPC_COSIM_MAX_XML_BYTES", str(4 << 20))
    assert read_fmu_description(fmu).model_identifier == "TinyGain"


def test_a_limit_variable_that_is_not_a_number_is_one_line(tiny_file, ppc_cosim, tmp_path):
    """PPC_COSIM_MAX_STEPS = "lots": one line saying what is expected, exit 1."""
    done = ppc_cosim("run", tiny_file(), "--out", tmp_path / "out", env={"PPC_COSIM_MAX_STEPS": "lots"})
    assert done.returncode == 1
    assert _last_line(done.stderr) == (
        "ppc-cosim run: error: PPC_COSIM_MAX_STEPS = 'lots': expected a whole number >= 1 "
        "(the limit on steps; default 1,000,000)"
    )

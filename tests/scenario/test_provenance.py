"""provenance.toml: a result folder of run or paper says how it was made (cosim/provenance.py)."""

from __future__ import annotations

import contextlib
import hashlib
import io
import platform
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy

from ppc_cosim.cli import main
from ppc_cosim.cli.paper import scenarios_dir
from ppc_cosim.cosim.provenance import PROVENANCE_NAME, Invocation, write_provenance
from ppc_cosim.cosim.scenario import load_scenario, plan_runs

CONTROLLERS = ["PPC_STSMC", "SMC", "TSMC", "FTSMC"]
FMUS = ["Manipulator", "Reference", *CONTROLLERS]


def _read(folder: Path) -> dict:
    return tomllib.loads((folder / PROVENANCE_NAME).read_text(encoding="utf-8"))


def _guid(fmu: Path) -> str:
    """The guid attribute of the FMU's modelDescription.xml, read with the standard library."""
    with zipfile.ZipFile(fmu) as archive:
        return ET.fromstring(archive.read("modelDescription.xml")).attrib["guid"]


def test_paper_folders_name_the_command_the_versions_and_every_fmu(paper_run, fmu_dir):
    """Both paper folders: the command line, Python's and numpy's versions, the scenario file's and each
    FMU's SHA-256 (hashlib over the files) and GUID (the model description's), the four runs."""
    out, code, _ = paper_run
    assert code == 0
    for folder, scenario in ((out, "paper.toml"), (out / "rk4", "paper_rk4.toml")):
        data = _read(folder)
        assert data["command"]["argv"] == ["ppc-cosim", "paper", "--out", str(out), "--fmus", str(fmu_dir)]
        assert data["engine"] == "fmpy"
        versions = data["versions"]
        assert versions["python"] == platform.python_version() and versions["numpy"] == numpy.__version__
        assert {"ppc-cosim", "fmpy", "pythonfmu", "pin"} <= set(versions)
        path = scenarios_dir() / scenario
        assert data["scenario"] == {
            "path": str(path.resolve()),
            "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        }
        assert sorted(data["fmus"]) == sorted(FMUS)
        for name, entry in data["fmus"].items():
            fmu = fmu_dir / f"{name}.fmu"
            assert entry["path"] == str(fmu.resolve())
            assert entry["sha256"] == hashlib.sha256(fmu.read_bytes()).hexdigest()
            assert entry["guid"] == _guid(fmu)
        assert list(data["runs"]) == CONTROLLERS


def test_each_run_keeps_its_start_values_with_their_keys_and_the_defaults_it_used(paper_run):
    """PPC_STSMC has run_start's phi_max = 1e6 and SMC none; the plant's integrator is the file's; the
    defaults are the FMUs' (docs/fmu-interface.md: a40 = 100, c01 = 5, mismatch = 0.2) less what is set."""
    out, _, _ = paper_run
    for folder, integrator in ((out, "euler"), (out / "rk4", "rk4")):
        runs = _read(folder)["runs"]
        ppc, smc = runs["PPC_STSMC"]["instances"]["controller"], runs["SMC"]["instances"]["controller"]
        assert ppc["start"] == {"phi_max": 1.0e6}
        assert ppc["start_from"] == {"phi_max": "instances.controller.run_start.PPC_STSMC.phi_max"}
        assert ppc["defaults"]["a40"] == 100.0 and "phi_max" not in ppc["defaults"]
        assert smc["start"] == {} and smc["defaults"]["c01"] == 5.0
        for run in runs.values():
            plant = run["instances"]["plant"]
            assert plant["start"] == {"integrator": integrator, "substeps": 1}
            assert plant["defaults"]["mismatch"] == 0.2 and "integrator" not in plant["defaults"]
            assert "tau[1]" not in plant["defaults"]  # a connected input is not a default
            assert (run["stop"], run["step"], run["steps"]) == (20.0, 0.001, 20000)
            assert run["order"] == ["controller", "plant", "reference"]
            assert len(run["connections"]) == 18  # q, dq, q_ref, dq_ref, ddq_ref, tau: 3 joints each
            assert "plant.q[1] -> controller.q[1]" in run["connections"]
            assert run["metrics"]["window"] == [6.0, 20.0]


def test_run_records_its_command_line_overrides(fmu_dir, tmp_path):
    """run --stop 0.05 --master jacobi: the options are in command.options and in every run's settings."""
    out = tmp_path / "out"
    scenario = scenarios_dir() / "paper.toml"
    args = ["run", str(scenario), "--fmus", str(fmu_dir), "--stop", "0.05", "--master", "jacobi"]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main([*args, "--out", str(out)]) == 0
    data = _read(out)
    assert data["command"]["argv"] == ["ppc-cosim", *args, "--out", str(out)]
    assert data["command"]["options"]["stop"] == 0.05 and data["command"]["options"]["master"] == "jacobi"
    for run in data["runs"].values():
        assert (run["stop"], run["steps"], run["algorithm"]) == (0.05, 50, "jacobi")


def test_the_file_is_the_same_for_the_same_plans_but_for_its_time(fmu_dir, tmp_path):
    """Written twice from the same plans: identical bytes with one created time; another time changes
    exactly the created line."""
    plans = plan_runs(load_scenario(scenarios_dir() / "paper.toml").with_options(fmu_dir=fmu_dir))
    invocation = Invocation.of(["paper"], {"stop": 2.0})
    texts = []
    for folder, created in (("a", "2026-01-01T00:00:00Z"), ("b", "2026-01-01T00:00:00Z"), ("c", "later")):
        path = write_provenance(tmp_path / folder, plans, invocation, created=created)
        texts.append(path.read_text(encoding="utf-8").splitlines())
    assert texts[0] == texts[1]
    changed = [(a, c) for a, c in zip(texts[0], texts[2], strict=True) if a != c]
    assert changed == [('created = "2026-01-01T00:00:00Z"', 'created = "later"')]

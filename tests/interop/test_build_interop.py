"""What ``ppc-cosim build`` adds for other hosts: the entry module and the libpython record."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import zipfile

import pytest

from ppc_cosim.cli.validate import problems_of
from ppc_cosim.cosim import build

MANY_INSTANCES = textwrap.dedent(
    """
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path, count = sys.argv[1], int(sys.argv[2])
    md = read_model_description(path)
    folder = extract(path)
    for i in range(count):
        slave = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"i{i}")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.doStep(0.0, 1e-3)
        slave.terminate()
        slave.freeInstance()
    print("done", count)
    """
)


@pytest.mark.parametrize("name", ["PPC_STSMC", "Manipulator"])
def test_many_instances_in_one_process(built_fmus, name):
    """Twenty instances of one FMU in one process run and the process exits cleanly (without the entry
    module's reference balance, pythonfmu 0.7.0 crashed PPC_STSMC at the 4th or 5th instance)."""
    if name not in built_fmus:
        pytest.skip(f"{name} is not built")
    result = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", MANY_INSTANCES, str(built_fmus[name]), "20"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip() == "done 20"


def test_entry_module_names_the_slave(built_fmus):
    """slavemodule.txt names the entry module, which imports the FMU's own class from its script."""
    for name, path in built_fmus.items():
        with zipfile.ZipFile(path) as archive:
            entry = archive.read("resources/slavemodule.txt").decode()
            text = archive.read(f"resources/{entry}.py").decode()
        script = entry.removesuffix("_entry")
        assert f"\n    from {script} import {name}  # noqa: E402, F401\n" in text, name
        compile(text, entry, "exec")


def test_without_shared_libpython_the_build_warns_and_still_works(tmp_path, monkeypatch):
    """With Py_ENABLE_SHARED=0 the build warns, leaves the binary unpatched and the FMU valid."""
    real = build.sysconfig.get_config_var
    monkeypatch.setattr(
        build.sysconfig, "get_config_var", lambda key: 0 if key == "Py_ENABLE_SHARED" else real(key)
    )
    with pytest.warns(build.LibpythonWarning, match="Py_ENABLE_SHARED=0"):
        (fmu,) = build.build_fmus(tmp_path, names=["Reference"])
    monkeypatch.undo()
    assert problems_of(fmu) == []
    if sys.platform == "linux" and build.patchelf_executable() is not None:
        binary = tmp_path / "Reference.so"
        with zipfile.ZipFile(fmu) as archive:
            binary.write_bytes(archive.read("binaries/linux64/Reference.so"))
        tool = str(build.patchelf_executable())
        needed = subprocess.run([tool, "--print-needed", str(binary)], capture_output=True, text=True)
        assert needed.returncode == 0
        assert "libpython" not in needed.stdout


def test_build_command_passes_portable(monkeypatch, tmp_path, capsys):
    """`ppc-cosim build --portable NAMES` asks build_fmus for portable FMUs of those names."""
    from ppc_cosim.cli import main

    calls = []
    monkeypatch.setattr(build, "build_fmus", lambda out, **kwargs: calls.append((out, kwargs)) or [])
    assert main(["build", "--portable", "--out", str(tmp_path), "Reference"]) == 0
    assert calls == [
        (str(tmp_path), {"robot_urdf": calls[0][1]["robot_urdf"], "names": ["Reference"], "portable": True})
    ]

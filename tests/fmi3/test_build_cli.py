"""``ppc-cosim build --fmi 2|3``: the edition switch, its default folders, and its one-line refusals."""

from __future__ import annotations

import zipfile

import pytest

from ppc_cosim.cli import main


def fmi_version(path) -> str:
    """The fmiVersion attribute of an FMU file's model description."""
    with zipfile.ZipFile(path) as archive:
        text = archive.read("modelDescription.xml").decode()
    return text.split('fmiVersion="', 1)[1].split('"', 1)[0]


@pytest.mark.parametrize("value", ["4", "3.0", "two", ""])
def test_unknown_fmi_version_is_one_line(value, capsys) -> None:
    """``--fmi`` other than 2 or 3 exits 1 with one line naming the value and what is expected."""
    assert main(["build", "--fmi", value]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ppc-cosim build: error: --fmi {value!r}: expected 2 (FMI 2.0) or 3 (FMI 3.0)"]


def test_fmi3_default_folder_is_fmus3(tmp_path, monkeypatch, capsys) -> None:
    """``build --fmi 3 SMC`` without --out writes fmus3/SMC.fmu, an FMI 3.0 FMU, and prints its path."""
    monkeypatch.chdir(tmp_path)
    assert main(["build", "--fmi", "3", "SMC"]) == 0
    assert capsys.readouterr().out.split() == ["fmus3/SMC.fmu"]
    assert fmi_version(tmp_path / "fmus3" / "SMC.fmu") == "3.0"


def test_editions_never_overwrite_each_other(tmp_path, capsys) -> None:
    """Building one edition into a folder holding the other's FMU of that name is refused in one line, and
    the FMU there is left as it was."""
    assert main(["build", "--fmi", "3", "--out", str(tmp_path), "SMC"]) == 0
    before = (tmp_path / "SMC.fmu").read_bytes()
    capsys.readouterr()
    assert main(["build", "--out", str(tmp_path), "SMC"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is an FMI 3.0 FMU; build the FMI 2.0 FMUs into another folder" in err[0]
    assert (tmp_path / "SMC.fmu").read_bytes() == before


def test_portable_is_refused_for_fmi3(tmp_path, capsys) -> None:
    """``--portable`` with ``--fmi 3`` exits 1 with one line (vendoring is for the FMI 2.0 FMUs)."""
    assert main(["build", "--fmi", "3", "--portable", "--out", str(tmp_path)]) == 1
    assert "--portable is for FMI 2.0 FMUs only" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_fmi3_fmu_contents(fmi3_fmus) -> None:
    """Each FMI 3.0 FMU carries its generated module (named in slavemodule.txt), its FMI 2.0 script, the
    FMU-side package only, pythonfmu3 and pythonfmu, the robot, guid.txt = its instantiationToken, and
    the two binaries."""
    from ppc_cosim.cosim.build import RECIPES

    scripts = {r.name: r.script for r in RECIPES}
    for name, path in fmi3_fmus.items():
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            module = archive.read("resources/slavemodule.txt").decode().strip()
            token = archive.read("resources/guid.txt").decode()
        assert module == scripts[name].removesuffix(".py") + "_fmi3"
        assert {f"resources/{module}.py", f"resources/{scripts[name]}", "resources/robot.urdf"} <= names
        assert {"resources/pythonfmu3/fmi3slave.py", "resources/pythonfmu/fmi2slave.py"} <= names
        package = {n.split("/")[2] for n in names if n.startswith("resources/ppc_cosim/")}
        assert package == {"__init__.py", "errors.py", "models", "fmi", "fmi3"}
        assert {f"binaries/x86_64-linux/{name}.so", f"binaries/x86_64-windows/{name}.dll"} <= names
        assert f'instantiationToken="{token}"' in zipfile.ZipFile(path).read("modelDescription.xml").decode()

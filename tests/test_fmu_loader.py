"""Bad FMU files given to the master: each refused with a one-line error naming the file and the cause."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from ppc_cosim.cosim.fmu_loader import read_fmu_description
from ppc_cosim.errors import FMUFileError

FMI1_EXTRA = 'modelIdentifier="m"'
MINIMAL_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{version}" modelName="m" guid="{{1}}" {extra}>
  {kind}
  <ModelVariables/>
  <ModelStructure/>
</fmiModelDescription>
"""


def rewrite(source: Path, target: Path, drop=(), replace=None, add=None) -> Path:
    """A copy of an FMU archive without the ``drop`` prefixes, with entries replaced or added."""
    replace = replace or {}
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w") as dst:
        for info in src.infolist():
            if any(info.filename.startswith(prefix) for prefix in drop):
                continue
            data = replace.get(info.filename, src.read(info))
            dst.writestr(info.filename, data)
        for name, data in (add or {}).items():
            dst.writestr(name, data)
    return target


def archive_with(target: Path, entries: dict[str, str]) -> Path:
    """A zip archive holding exactly ``entries``."""
    with zipfile.ZipFile(target, "w") as archive:
        for name, text in entries.items():
            archive.writestr(name, text)
    return target


@pytest.fixture(scope="module")
def manipulator(built_fmus) -> Path:
    """The package's Manipulator FMU."""
    return built_fmus["Manipulator"]


def bad_fmus(manipulator: Path, tmp: Path) -> dict[str, tuple[Path, str]]:
    """Every kind of bad FMU file, with the words its error must contain."""
    md = zipfile.ZipFile(manipulator).read("modelDescription.xml").decode()
    cs = '<CoSimulation modelIdentifier="m"/>'
    me = '<ModelExchange modelIdentifier="m"/>'
    not_zip = tmp / "not_a_zip.fmu"
    not_zip.write_text("this is not an FMU")
    slip = rewrite(manipulator, tmp / "slip.fmu", add={"../../escaped.txt": "boom"})
    absolute = rewrite(manipulator, tmp / "absolute.fmu", add={"/tmp/absolute.txt": "boom"})
    return {
        "not a zip": (not_zip, "not a zip archive"),
        "zip slip": (slip, "refused before extracting"),
        "absolute entry": (absolute, "absolute path"),
        "no model description": (
            rewrite(manipulator, tmp / "no_md.fmu", drop=("modelDescription.xml",)),
            "no modelDescription.xml",
        ),
        "FMI 1.0": (
            archive_with(
                tmp / "fmi1.fmu",
                {
                    "modelDescription.xml": MINIMAL_MD.format(
                        version="1.0", extra='modelIdentifier="m"', kind=""
                    )
                },
            ),
            "expected an FMI 2.0",
        ),
        "FMI 3.0 co-simulation without binary": (
            archive_with(
                tmp / "fmi3.fmu",
                {
                    "modelDescription.xml": MINIMAL_MD.format(
                        version="3.0", extra="", kind='<CoSimulation modelIdentifier="m"/>'
                    )
                },
            ),
            "binaries/x86_64-linux/m.so is missing",  # FMI 3.0's platform tuple, not FMI 2.0's linux64
        ),
        "FMI 3.0 model exchange only": (
            archive_with(
                tmp / "fmi3me.fmu",
                {"modelDescription.xml": MINIMAL_MD.format(version="3.0", extra="", kind=me)},
            ),
            "expected an FMI 3.0 co-simulation FMU",
        ),
        "model exchange only": (
            archive_with(
                tmp / "me.fmu", {"modelDescription.xml": MINIMAL_MD.format(version="2.0", extra="", kind=me)}
            ),
            "model-exchange-only",
        ),
        "GUID mismatch": (
            rewrite(
                manipulator,
                tmp / "guid.fmu",
                replace={"modelDescription.xml": md.replace('guid="', 'guid="0', 1).encode()},
            ),
            "GUID mismatch",
        ),
        "missing binary": (
            rewrite(manipulator, tmp / "nobinary.fmu", drop=("binaries/linux64/",)),
            "no binary for this platform",
        ),
        "co-simulation without binary": (
            archive_with(
                tmp / "cs_nobin.fmu",
                {"modelDescription.xml": MINIMAL_MD.format(version="2.0", extra="", kind=cs)},
            ),
            "binaries/linux64/m.so is missing",
        ),
    }


def test_each_bad_fmu_file_is_refused_with_its_cause(manipulator, tmp_path):
    """read_fmu_description raises FMUFileError naming the file and the specific cause, for every kind."""
    for kind, (path, words) in bad_fmus(manipulator, tmp_path).items():
        with pytest.raises(FMUFileError) as info:
            read_fmu_description(path)
        message = str(info.value)
        assert str(path) in message, kind
        assert words in message, (kind, message)
        assert "\n" not in message, kind


def test_zip_slip_is_refused_before_anything_is_extracted(manipulator, tmp_path):
    """The escaping entry is never written anywhere: the check happens before extraction."""
    bad = bad_fmus(manipulator, tmp_path)["zip slip"][0]
    with pytest.raises(FMUFileError):
        read_fmu_description(bad)
    assert not (tmp_path.parent / "escaped.txt").exists()
    assert not (tmp_path.parent.parent / "escaped.txt").exists()


def test_the_good_fmu_passes(manipulator):
    """The package's own FMU passes every check (the checks do not refuse valid files)."""
    info = read_fmu_description(manipulator)
    assert info.model_identifier == "Manipulator"


def test_a_pythonfmu_fmu_is_known_to_run_python(manipulator):
    """The package's FMU (a pythonfmu binary: its archive names the slave module) opens with
    runs_python set, the loop's cue to keep the GIL in its calls."""
    from ppc_cosim.cosim.fmu_loader import open_fmu

    assert "resources/slavemodule.txt" in zipfile.ZipFile(manipulator).namelist()
    loaded = open_fmu(manipulator, "plant")
    try:
        assert loaded.runs_python
    finally:
        loaded.close()


def test_bad_fmus_through_the_command_line(manipulator, tmp_path):
    """`ppc-cosim run` on a scenario naming a bad FMU prints one error line, no traceback, exit 1."""
    for kind, (path, words) in bad_fmus(manipulator, tmp_path).items():
        scenario = tmp_path / f"{path.stem}.toml"
        scenario.write_text(
            f'name = "bad"\n[experiment]\nstop = 0.01\nstep = 0.001\n[instances.plant]\nfmu = "{path.name}"\n'
        )
        result = subprocess.run(
            [sys.executable, "-m", "ppc_cosim.cli", "run", str(scenario), "--out", str(tmp_path / "out")],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 1, (kind, result.stderr)
        assert "Traceback" not in result.stderr, kind
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and words in lines[0], (kind, result.stderr)

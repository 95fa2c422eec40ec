"""Every built FMU suggests the paper's experiment and carries documentation/index.html of its variables."""

from __future__ import annotations

import tomllib
import zipfile
from html.parser import HTMLParser
from pathlib import Path
from xml.etree import ElementTree

import pytest

from ppc_cosim.cosim.build import RECIPES
from ppc_cosim.cosim.fmu_documentation import with_default_experiment

PAPER_TOML = Path(__file__).resolve().parents[2] / "scenarios" / "paper.toml"

PAPER_EQUATIONS = {
    "PPC_STSMC": ("eq. 6", "eq. 7", "eq. 11", "eq. 12", "eq. 17", "eq. 18", "eq. 22", "eq. 26"),
    "SMC": ("eq. 30",),
    "TSMC": ("eq. 31",),
    "FTSMC": ("eq. 32",),
    "Reference": ("eq. 33",),
    "Manipulator": ("eq. 9",),
    "JointTrajectory": (),
}
"""The equations of each model in Vo, Truong, Kang (Sensors 2022), as docs/paper-model.md numbers them
(JointTrajectory is not in the paper: its page shows its own formulas, unnumbered)."""


class _Cells(HTMLParser):
    """The text of every <td> and the tags still open at the end (none, for well-formed HTML)."""

    def __init__(self) -> None:
        super().__init__()
        self.cells: list[str] = []
        self.open: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list) -> None:
        if tag not in ("meta", "br"):
            self.open.append(tag)

    def handle_endtag(self, tag: str) -> None:
        assert self.open and self.open[-1] == tag, (self.open, tag)
        self.open.pop()

    def handle_data(self, data: str) -> None:
        self.text.append(data)
        if self.open and self.open[-1] == "td":
            self.cells.append(data)


def _read(path: Path, name: str) -> bytes:
    with zipfile.ZipFile(path) as archive:
        return archive.read(name)


@pytest.mark.parametrize("name", [r.name for r in RECIPES])
def test_every_fmu_suggests_the_paper_experiment(built_fmus, name):
    """The DefaultExperiment fmpy reads is scenarios/paper.toml's [experiment] (0 to 20 s, step 1 ms)."""
    from fmpy import read_model_description

    experiment = tomllib.loads(PAPER_TOML.read_text(encoding="utf-8"))["experiment"]
    default = read_model_description(str(built_fmus[name]), validate=False).defaultExperiment
    assert default is not None
    assert float(default.startTime) == experiment["start"]
    assert float(default.stopTime) == experiment["stop"]
    assert float(default.stepSize) == experiment["step"]


@pytest.mark.parametrize("name", [r.name for r in RECIPES])
def test_every_fmu_documents_its_variables_and_equations(built_fmus, name):
    """documentation/index.html is well-formed, names every variable of the model description with its
    description, and quotes the model's equation numbers of the paper."""
    from fmpy import read_model_description

    path = built_fmus[name]
    page = _read(path, "documentation/index.html").decode("utf-8")
    cells = _Cells()
    cells.feed(page)
    cells.close()
    assert cells.open == []
    md = read_model_description(str(path), validate=False)
    for variable in md.modelVariables:
        assert variable.name in cells.cells, variable.name
        assert " ".join(variable.description.split()) in cells.cells, variable.name
    text = "".join(cells.text)
    for equation in PAPER_EQUATIONS[name]:
        assert equation in text, equation


def test_the_default_experiment_is_inserted_and_nothing_else_changes(built_fmus, test_fmus):
    """Removing the inserted line from a built FMU's model description gives pythonfmu's text back; a model
    description that has a DefaultExperiment is left as it is."""
    built = _read(built_fmus["SMC"], "modelDescription.xml")
    lines = built.splitlines(keepends=True)
    inserted = [line for line in lines if b"<DefaultExperiment" in line]
    assert len(inserted) == 1
    original = b"".join(line for line in lines if line not in inserted)
    assert with_default_experiment(original) == built
    assert with_default_experiment(built) == built
    plain = _read(test_fmus / "TinyGain.fmu", "modelDescription.xml")
    added = with_default_experiment(plain)
    new = [line for line in added.splitlines(keepends=True) if b"<DefaultExperiment" in line]
    assert b"<DefaultExperiment" not in plain and len(new) == 1
    assert added.replace(new[0], b"", 1) == plain
    tags = [child.tag for child in ElementTree.fromstring(added)]
    assert tags[tags.index("DefaultExperiment") + 1] == "ModelVariables"  # where FMI 2.0's schema wants it

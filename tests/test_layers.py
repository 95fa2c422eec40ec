"""The package's layers: models, fmi, fmi3, cosim, cli in that order; a layer imports only those above it."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "ppc_cosim"
LAYERS = ["models", "fmi", "fmi3", "cosim", "cli"]


def _imported_layers(path: Path, package_dir: Path = PACKAGE) -> set[str]:
    """The ppc_cosim layers a module imports (absolute or relative imports, at any depth)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    parts = path.relative_to(package_dir.parent).with_suffix("").parts
    package = parts if path.name == "__init__.py" else parts[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(package[: len(package) - node.level + 1])
                names = base + (node.module.split(".") if node.module else [])
                targets = [names] if node.module else [[*base, a.name] for a in node.names]
            else:
                targets = [(node.module or "").split(".")]
        elif isinstance(node, ast.Import):
            targets = [a.name.split(".") for a in node.names]
        else:
            continue
        for target in targets:
            if len(target) > 1 and target[0] == "ppc_cosim" and target[1] in LAYERS:
                found.add(target[1])
    return found


@pytest.mark.parametrize("layer", LAYERS)
def test_a_layer_imports_only_the_layers_above_it(layer):
    """No module of a layer imports a layer below it (models < fmi < fmi3 < cosim < cli)."""
    allowed = set(LAYERS[: LAYERS.index(layer) + 1])
    offenders = {
        str(p.relative_to(PACKAGE)): sorted(_imported_layers(p) - allowed)
        for p in sorted((PACKAGE / layer).rglob("*.py"))
        if _imported_layers(p) - allowed
    }
    assert offenders == {}


def test_the_check_sees_a_relative_import_of_a_lower_layer(tmp_path):
    """The import walk resolves ``from ..cosim import x`` inside models/ to the cosim layer."""
    probe = tmp_path / "ppc_cosim" / "models" / "probe.py"
    probe.parent.mkdir(parents=True)
    probe.write_text("from ..cosim import master\nfrom . import robot\nimport ppc_cosim.cli.run\n")
    assert _imported_layers(probe, tmp_path / "ppc_cosim") == {"cosim", "models", "cli"}

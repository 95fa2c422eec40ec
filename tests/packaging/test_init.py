"""``ppc-cosim init DIR``: the example scenarios copied byte for byte, and nothing overwritten."""

from __future__ import annotations

from pathlib import Path

from ppc_cosim.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def expected_names() -> list[str]:
    return sorted(p.name for p in SCENARIOS.glob("*.toml"))


def test_init_creates_the_folder_with_every_scenario_byte_for_byte(tmp_path, capsys):
    """init into a missing nested folder creates it and writes each scenarios/*.toml unchanged."""
    target = tmp_path / "a" / "b"
    assert main(["init", str(target)]) == 0
    assert sorted(p.name for p in target.iterdir()) == expected_names()
    for name in expected_names():
        assert (target / name).read_bytes() == (SCENARIOS / name).read_bytes(), name
    assert f"their FMUs are {tmp_path / 'a' / 'fmus'}" in capsys.readouterr().out


def test_init_refuses_when_one_file_exists_and_copies_nothing(tmp_path, capsys):
    """One existing scenario name in DIR: exit 1, one line naming it, the file and the folder unchanged."""
    (tmp_path / "paper.toml").write_text("mine\n")
    assert main(["init", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{tmp_path / 'paper.toml'} already exists" in err
    assert [p.name for p in tmp_path.iterdir()] == ["paper.toml"]
    assert (tmp_path / "paper.toml").read_text() == "mine\n"


def test_init_refuses_a_file_as_the_folder(tmp_path, capsys):
    """DIR naming a file: exit 1 and one line saying a folder was expected."""
    path = tmp_path / "file"
    path.write_text("")
    assert main(["init", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "expected a folder" in err

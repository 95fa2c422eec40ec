"""Flag names are the same across subcommands; the old spellings still work, with a one-line note."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from ppc_cosim.cli import main, make_parser
from ppc_cosim.cli._options import export_file
from ppc_cosim.errors import PpcCosimError

OLD_SPELLINGS = {"--jobs": "--workers", "--controller": "--run", "--csv": "--run-csvs"}
"""Deprecated option -> its new name (docs/scenarios.md, "Command-line options")."""


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = make_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _visible_options(sub: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {
        flag: action
        for action in sub._actions
        if action.help != argparse.SUPPRESS
        for flag in action.option_strings
    }


def test_out_is_a_folder_in_every_subcommand():
    """No subcommand's --out takes a file: where one is written, --file names it."""
    for name, sub in _subcommands().items():
        out = _visible_options(sub).get("--out")
        if out is not None:
            assert out.metavar == "DIR", (name, out.metavar)
            assert "file" not in (out.help or "").split("(")[0].lower(), (name, out.help)


def test_no_subcommand_shows_an_old_spelling():
    """--jobs, --controller and sweep's boolean --csv appear in no subcommand's help (compare's --csv FILE,
    a file to write, is another option and stays)."""
    for name, sub in _subcommands().items():
        visible = _visible_options(sub)
        for old in ("--jobs", "--controller"):
            assert old not in visible, (name, old)
        if "--csv" in visible:
            assert visible["--csv"].metavar == "FILE", name


def test_parallel_processes_are_workers_everywhere():
    """paper, sweep and tune all take --workers N."""
    for name in ("paper", "sweep", "tune"):
        assert "--workers" in _visible_options(_subcommands()[name]), name


@pytest.mark.parametrize(
    ("argv", "dest", "value"),
    [
        (["paper", "--jobs", "3"], "workers", 3),
        (["sweep", "s.toml", "--csv"], "run_csvs", True),
        (["export-ssp", "s.toml", "--controller", "SMC"], "run", "SMC"),
        (["export-system", "s.toml", "--controller", "SMC"], "run", "SMC"),
    ],
)
def test_an_old_spelling_does_what_the_new_one_does_with_one_note(argv, dest, value, capsys):
    """The deprecated option sets the new option's value and prints one line on stderr naming the new one."""
    old = next(a for a in argv if a in OLD_SPELLINGS)
    new_argv = [OLD_SPELLINGS[old] if a == old else a for a in argv]
    parsed = make_parser().parse_args(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert getattr(parsed, dest) == value == getattr(make_parser().parse_args(new_argv), dest)
    assert len(err) == 1 and f"{old} is deprecated; use {OLD_SPELLINGS[old]}" in err[0]
    assert capsys.readouterr().err == ""  # the new spelling is silent


def _export_args(out: str | None = None, file: str | None = None) -> argparse.Namespace:
    return argparse.Namespace(command="export-ssp", out=out, file=file)


def test_export_target_from_out_and_file(capsys):
    """An export goes to --file, else into the --out folder, else to the default; --out X.ssp (the old
    spelling) is still the file, with a note; --out and --file together are refused."""
    default = Path("results/paper/PPC_STSMC.ssp")
    assert export_file(_export_args(), default, ".ssp") == default
    assert export_file(_export_args(out="here"), default, ".ssp") == Path("here/PPC_STSMC.ssp")
    assert export_file(_export_args(file="x/y.ssp"), default, ".ssp") == Path("x/y.ssp")
    assert capsys.readouterr().err == ""
    assert export_file(_export_args(out="old.ssp"), default, ".ssp") == Path("old.ssp")
    assert "use --file old.ssp" in capsys.readouterr().err
    with pytest.raises(PpcCosimError, match="expected one of them"):
        export_file(_export_args(out="d", file="f.ssp"), default, ".ssp")


def test_export_ssp_writes_into_the_out_folder(tmp_path, fmu_dir, paper_scenario_text):
    """ppc-cosim export-ssp SCENARIO --out DIR --run SMC writes DIR/SMC.ssp."""
    scenario = tmp_path / "s.toml"
    scenario.write_text(paper_scenario_text(fmu_dir, ["PPC_STSMC", "SMC"], stop=0.1), encoding="utf-8")
    assert main(["export-ssp", str(scenario), "--out", str(tmp_path / "o"), "--run", "SMC"]) == 0
    assert (tmp_path / "o" / "SMC.ssp").is_file()


def test_validate_takes_the_fmu_folder(built_fmus, capsys):
    """ppc-cosim validate --fmus DIR checks every FMU in DIR, like --fmus in the other commands."""
    folder = built_fmus["SMC"].parent
    assert main(["validate", "--fmus", str(folder)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sorted(lines) == sorted(f"{p}: ok" for p in folder.glob("*.fmu"))

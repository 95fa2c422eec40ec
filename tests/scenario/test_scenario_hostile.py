"""Hostile scenario input (issue 12, items 1, 3b and 7): every value that becomes a file name is a plain
name, every name check is a full match, and odd files, numbers and options give a one-line error
naming the file (or the option) instead of a traceback, before anything is written."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim.fmu_loader import FmuInfo, FmuVariable
from ppc_cosim.cosim.scenario import load_scenario, plan_runs
from ppc_cosim.cosim.scenario.file_reader import FileReader
from ppc_cosim.cosim.scenario.variables import expand
from ppc_cosim.errors import ScenarioError


def tiny(fmus: Path, head: str = 'name = "tiny"\n', gain_fmu: str = "", stop: str = "0.1") -> str:
    """TinyGain feeding TinyIntegrator, 10 steps of 0.01 s (flush-left TOML); ``head`` opens the file."""
    gain = gain_fmu or f'"{fmus / "TinyGain.fmu"}"'
    return (
        f"{head}[experiment]\nstop = {stop}\nstep = 0.01\n"
        f"[instances.gain]\nfmu = {gain}\n"
        f'[instances.integrator]\nfmu = "{fmus / "TinyIntegrator.fmu"}"\nstart = {{ x0 = 1.0 }}\n'
        '[[connections]]\nfrom = "integrator.x"\nto = "gain.x"\n'
        '[[connections]]\nfrom = "gain.y"\nto = "integrator.u"\n'
    )


def _one_line_error(path: Path, *parts: str) -> str:
    """The ScenarioError of planning ``path``, asserted one line naming the file and every part."""
    with pytest.raises(ScenarioError) as info:
        plan_runs(load_scenario(path))
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path)), message
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"
    return message


def _cli(args: list[str], capsys) -> tuple[int, str]:
    """(exit code, stderr) of ``ppc-cosim ARGS`` run in-process."""
    code = main(args)
    return code, capsys.readouterr().err


def _assert_one_line(err: str, *parts: str) -> None:
    """stderr is one line, no traceback, holding every part."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for part in parts:
        assert part in lines[0], f"{part!r} not in {lines[0]!r}"


# --- item 1: names that become file names ----------------------------------------------------
BAD_NAMES = [
    "/tmp/x/victim",
    "../../x/victim",
    "a/b",
    "a\\b",
    ".hidden",
    "..",
    "x..y",
    "-rf",
    "plant\n",
    "a\tb",
    "a\x7fb",
    "a b",
    "é",
    "x" * 101,
]


@pytest.mark.parametrize("name", BAD_NAMES, ids=[repr(n)[:20] for n in BAD_NAMES])
def test_scenario_name_must_be_a_plain_name(test_fmus, write_scenario, name):
    """A scenario name with a path separator, '..', a leading dot, a control character, ... is refused."""
    escaped = "".join(c if " " <= c <= "~" and c not in '"\\' else f"\\u{ord(c):04x}" for c in name)
    path = write_scenario(tiny(test_fmus, head=f'name = "{escaped}"\n'))
    _one_line_error(path, ": name: ", "a plain name")


@pytest.mark.parametrize("name", ["tiny", "Run_2", "paper_rk4", "a.b-c+d", "_x", "9", "x" * 100])
def test_plain_names_are_accepted(test_fmus, write_scenario, name):
    """Letters, digits, _ . + - (not first, except _ and digits), up to 100 characters, are a plain name."""
    (plan,) = plan_runs(load_scenario(write_scenario(tiny(test_fmus, head=f'name = "{name}"\n'))))
    assert plan.name == name


def test_a_name_that_climbs_out_of_out_writes_nothing(test_fmus, write_scenario, tmp_path, capsys):
    """name = '../victim' used to overwrite victim.csv next to --out; now exit 1, victim untouched."""
    victim = tmp_path / "victim.csv"
    victim.write_text("precious\n", encoding="utf-8")
    path = write_scenario(tiny(test_fmus, head='name = "../victim"\n'))
    out = tmp_path / "out"
    code, err = _cli(["run", str(path), "--out", str(out)], capsys)
    assert code == 1
    _assert_one_line(err, str(path), "name")
    assert victim.read_text(encoding="utf-8") == "precious\n"
    assert not out.exists()


def test_the_default_name_from_the_file_name_is_checked(test_fmus, write_scenario):
    """Without a name key the file's stem names the run; a stem with a space is refused under 'name'."""
    path = write_scenario(tiny(test_fmus, head=""), "my scenario.toml")
    _one_line_error(path, ": name: ", "'my scenario'", "from the file name")


@pytest.mark.parametrize("stem", [".hidden", "two words", "-x"])
def test_run_names_from_fmu_file_names_are_checked(test_fmus, write_scenario, tmp_path, stem):
    """A list of FMUs names one run per file: a file whose stem is no plain name is refused by its key."""
    odd = tmp_path / f"{stem}.fmu"
    shutil.copy(test_fmus / "TinyGain.fmu", odd)
    files = f'["{test_fmus / "TinyGain.fmu"}", "{odd}"]'
    path = write_scenario(tiny(test_fmus, gain_fmu=files))
    _one_line_error(path, "instances.gain.fmu[1]", repr(stem), "a plain name")


# --- item 3b: full matches --------------------------------------------------------------------
def test_instance_name_with_a_trailing_newline_is_refused(test_fmus, write_scenario):
    """'integrator\\n' used to pass the ^...$ check (a $ matches before a final newline)."""
    text = tiny(test_fmus).replace("[instances.integrator]", '[instances."integrator\\n"]')
    text = text.replace('"integrator.x"', '"integrator\\n.x"')
    _one_line_error(write_scenario(text), "instances.integrator", "is not an identifier")


def test_vector_elements_are_matched_as_whole_names(tmp_path):
    """A variable named 'v[1]\\n' is not element 1 of v: only whole names v[i] make up the vector."""
    variables = (
        FmuVariable("v[1]\n", 1, "Real", "output", "continuous"),
        FmuVariable("v[2]", 2, "Real", "output", "continuous"),
    )
    info = FmuInfo(tmp_path / "x.fmu", "x", "{guid}", variables)
    assert [v.name for v in expand(FileReader(tmp_path / "s.toml"), info, "v", "key", "i")] == ["v[2]"]


# --- item 7: tracebacks that are now one line -------------------------------------------------
@pytest.mark.parametrize("stop", ["nan", "inf", "-inf"])
def test_stop_option_must_be_finite(test_fmus, write_scenario, tmp_path, capsys, stop):
    """--stop nan / inf raised ValueError / OverflowError from round(); now one line naming --stop."""
    path = write_scenario(tiny(test_fmus))
    code, err = _cli(["run", str(path), f"--stop={stop}", "--out", str(tmp_path / "out")], capsys)
    assert code == 1
    _assert_one_line(err, str(path), "--stop", "a finite")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("step", ["1e-300", "5e-324"])
def test_step_below_the_time_resolution_is_refused(test_fmus, write_scenario, step):
    """step = 1e-300 used to allocate 2e302 rows; t + step == t at stop = 0.1 s, so it is refused."""
    text = tiny(test_fmus).replace("step = 0.01", f"step = {step}")
    _one_line_error(write_scenario(text), ": experiment: ", f"step = {step}", "resolution")


def test_symlink_loop_as_fmu_path(test_fmus, write_scenario, tmp_path):
    """An FMU path that is a symbolic link loop raised RuntimeError from Path.resolve(); now one line."""
    (tmp_path / "a.fmu").symlink_to(tmp_path / "b.fmu")
    (tmp_path / "b.fmu").symlink_to(tmp_path / "a.fmu")
    path = write_scenario(tiny(test_fmus, gain_fmu=f'"{tmp_path / "a.fmu"}"'))
    _one_line_error(path, "instances.gain.fmu", "symbolic link loop")


def test_symlink_loop_as_fmus_folder(test_fmus, write_scenario, tmp_path, capsys):
    """--fmus naming a symbolic link loop raised RuntimeError; now one line naming --fmus."""
    (tmp_path / "x").symlink_to(tmp_path / "y")
    (tmp_path / "y").symlink_to(tmp_path / "x")
    path = write_scenario(tiny(test_fmus))
    code, err = _cli(["run", str(path), "--fmus", str(tmp_path / "x"), "--out", str(tmp_path / "o")], capsys)
    assert code == 1
    _assert_one_line(err, "--fmus", "symbolic link loop")


def test_fmus_option_naming_a_file_is_refused(test_fmus, write_scenario, tmp_path, capsys):
    """--fmus naming an existing file (not a folder) is one line naming --fmus."""
    path = write_scenario(tiny(test_fmus))
    code, err = _cli(["run", str(path), "--fmus", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 1
    _assert_one_line(err, "--fmus", "not a folder")


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b'name = "\xff"\n', "not UTF-8"),
        (b"x = " + b"[" * 100_000 + b"]" * 100_000 + b"\n", "nested too deeply"),
        (b"x = " + b"9" * 5000 + b"\n", "not valid TOML"),
    ],
    ids=["not utf-8", "nested 100000 deep", "5000-digit integer"],
)
def test_unreadable_toml_is_one_line(tmp_path, content, expected):
    """A file that is not UTF-8, an array nested 100,000 deep, a 5000-digit integer: ScenarioError."""
    path = tmp_path / "odd.toml"
    path.write_bytes(content)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path)) and expected in message, message


def test_integer_beyond_the_float_range_is_refused(test_fmus, write_scenario):
    """stop = 10**400 (a TOML integer) raised OverflowError in math.isfinite; now 'a finite number'."""
    text = tiny(test_fmus, stop="1" + "0" * 400)
    _one_line_error(write_scenario(text), "experiment.stop", "a finite number")


def test_long_values_are_shortened_in_messages(test_fmus, write_scenario):
    """A 100,000-character string is described in a short message, not copied into it."""
    text = tiny(test_fmus).replace("stop = 0.1", f'stop = "{"x" * 100_000}"')
    message = _one_line_error(write_scenario(text), "experiment.stop")
    assert len(message) < 500


@pytest.mark.parametrize(
    "address", ["foo://x", "tcp://", "tcp://host:notaport", "tcp://host:99999", "inproc://x", "host"]
)
def test_scheduler_address_is_checked_first(test_fmus, write_scenario, tmp_path, capsys, address):
    """--scheduler foo://x raised ValueError inside dask; now one line naming --scheduler, nothing started."""
    path = write_scenario(
        tiny(test_fmus) + '[sweep]\n[sweep.parameters]\n"integrator.x0" = { values = [1.0] }\n'
    )
    code, err = _cli(["sweep", str(path), "--scheduler", address, "--out", str(tmp_path / "o")], capsys)
    assert code == 1
    _assert_one_line(err, "--scheduler", repr(address))
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("address", ["tcp://10.0.0.5:8786", "127.0.0.1:8786", "tls://[::1]:8786", "ws://h:1"])
def test_dask_addresses_pass_the_scheduler_check(address):
    """SCHEME://HOST:PORT with a Dask scheme, or HOST:PORT (tcp), passes the check unchanged."""
    from ppc_cosim.cli.sweep import _address_problem

    assert _address_problem(address) == ""

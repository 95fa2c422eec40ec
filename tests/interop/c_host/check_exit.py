"""The exit checks of `make check-exit` (valgrind, 50 threaded runs): too slow for the normal suite,
which does not collect this file (its name does not start with test_); the Makefile target installs
valgrind when it is missing and runs it with pytest -s, so the measured counts are printed.

valgrind runs the C hosts (interop/c_host), which return from main normally, over the session's FMUs
and over copies whose finalizePythonInterpreter has pythonfmu 0.7.0's original code back (taken from
the binary pythonfmu ships): the first must show no invalid access in the FMUs' binaries, the second
the use after free the build's exit fix removes (docs/known-issues.md). The same for the FMI 3.0
build over a tiny pythonfmu3 FMU (fmi3_host.c).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest
import pythonfmu

from ppc_cosim.cosim.elf import symbol_file_offset
from ppc_cosim.cosim.exit_hook import EXIT_HOOK, exit_hook_disabled

from .conftest import extract_all

SHIPPED = Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so"
RUNS = 50
STOP = "10.0"


@pytest.fixture(scope="module")
def valgrind() -> str:
    """The valgrind program; its absence fails the checks (`make check-exit` installs it)."""
    found = shutil.which("valgrind")
    assert found, (
        "valgrind is not installed: run `make check-exit` (it installs it) or apt-get install valgrind"
    )
    return found


@pytest.fixture(scope="module")
def unfixed(extracted, tmp_path_factory) -> dict[str, Path]:
    """Copies of the extracted plant, reference and PPC_STSMC with pythonfmu's original exit hook."""
    offset, size = symbol_file_offset(SHIPPED.read_bytes(), EXIT_HOOK)
    original = SHIPPED.read_bytes()[offset : offset + size]
    folder = tmp_path_factory.mktemp("unfixed")
    copies = {}
    for name in ("Manipulator", "Reference", "PPC_STSMC"):
        copy = shutil.copytree(extracted[name], folder / name)
        binary = copy / "binaries" / "linux64" / f"{name}.so"
        data = bytearray(binary.read_bytes())
        at, _ = symbol_file_offset(bytes(data), EXIT_HOOK)
        data[at : at + size] = original
        binary.write_bytes(bytes(data))
        assert not exit_hook_disabled(bytes(data))
        copies[name] = copy
    return copies


def memcheck(
    valgrind: str, exe: Path, args: list[str], env: dict[str, str], xml: Path, status: int = 0
) -> list[ElementTree.Element]:
    """Run a host under valgrind's memcheck; its errors (after checking the host's exit status)."""
    command = [valgrind, "--error-limit=no", "--num-callers=40", "--xml=yes", f"--xml-file={xml}", str(exe)]
    result = subprocess.run(
        [*command, *args, "--quiet"], env=env, capture_output=True, text=True, timeout=1200
    )
    assert result.returncode == status, result.stderr[-3000:]
    return ElementTree.parse(xml).getroot().findall("error")


def in_folders(error: ElementTree.Element, folders: list[Path]) -> bool:
    """Whether a frame of the error's stacks lies in a binary under one of the folders."""
    objects = [Path(obj.text or "") for obj in error.iter("obj")]
    return any(obj.is_relative_to(folder) for obj in objects for folder in folders)


def summary(errors: list[ElementTree.Element], xml: Path) -> str:
    """'N error contexts (M occurrences): n x kind in function, ...' of a valgrind run."""
    counts = {
        p.findtext("unique"): int(p.findtext("count") or 0) for p in ElementTree.parse(xml).iter("pair")
    }
    labels: dict[str, int] = {}
    for error in errors:
        label = f"{error.findtext('kind')} in {error.findtext('stack/frame/fn')}"
        labels[label] = labels.get(label, 0) + counts.get(error.findtext("unique"), 1)
    total = sum(labels.values())
    return f"{len(errors)} error contexts ({total} occurrences)" + "".join(
        f"; {n} x {label}" for label, n in sorted(labels.items())
    )


def test_valgrind_finds_the_use_after_free_only_without_the_fix(
    valgrind, c_hosts, extracted, unfixed, closed_loop_args, environment, tmp_path
):
    """host.c over plant + reference + PPC_STSMC, returning from main: with pythonfmu's original exit hook
    valgrind reports invalid reads in finalizePythonInterpreter (one per FMU library), with the build's fix
    no error of any kind in the FMUs' binaries."""
    args = [*closed_loop_args(extracted), "--stop", "0.01"]
    fixed = memcheck(valgrind, c_hosts["host"], args, environment("path"), tmp_path / "fixed.xml")
    before = memcheck(
        valgrind,
        c_hosts["host"],
        [*closed_loop_args(unfixed), "--stop", "0.01"],
        environment("path"),
        tmp_path / "b.xml",
    )
    print(f"\nvalgrind, host.c, pythonfmu's exit hook: {summary(before, tmp_path / 'b.xml')}")
    print(f"valgrind, host.c, the build's exit fix: {summary(fixed, tmp_path / 'fixed.xml')}")
    hook_errors = [e for e in before if e.findtext("stack/frame/fn") == EXIT_HOOK]
    assert len({e.findtext("stack/frame/obj") for e in hook_errors}) == 3
    assert all(e.findtext("kind") == "InvalidRead" for e in hook_errors)
    assert [e for e in fixed if in_folders(e, list(extracted.values()))] == []


@pytest.mark.parametrize("case", ["threaded", "failed instantiation"])
def test_valgrind_finds_nothing_in_the_fmus_at_exit(
    valgrind, c_hosts, extracted, closed_loop_args, environment, bare_python_home, tmp_path, case
):
    """The threaded host, and host.c after a failed instantiation (a bare CPython, exit status 2), leave
    through the exit handlers with no valgrind error in the FMUs' binaries."""
    if case == "threaded":
        exe, env, status = c_hosts["threaded"], environment("path"), 0
        args = [*closed_loop_args(extracted), "--stop", "0.01"]
    else:
        exe, env, status = c_hosts["host"], environment("bare", bare_python_home), 2
        args = [*closed_loop_args(extracted, None), "--stop", "0.01"]
    errors = memcheck(valgrind, exe, args, env, tmp_path / "run.xml", status)
    print(f"\nvalgrind, {case}: {summary(errors, tmp_path / 'run.xml')}")
    assert [e for e in errors if in_folders(e, list(extracted.values()))] == []


@pytest.mark.parametrize("blas_threads", [None, "4"])
def test_fifty_threaded_runs_all_exit_with_status_0(
    c_hosts, extracted, closed_loop_args, environment, launcher, blas_threads
):
    """50 runs of the threaded host over a 10 s PPC_STSMC loop (loggingOn false) all exit with status 0
    and write the same rows; also with OpenBLAS's thread pool at 4 threads (OPENBLAS_NUM_THREADS)."""
    env = environment("path")
    if blas_threads:
        env["OPENBLAS_NUM_THREADS"] = blas_threads
    args = [*closed_loop_args(extracted), "--stop", STOP, "--logging-off"]
    runs = RUNS if blas_threads is None else 10
    results = [launcher(c_hosts["threaded"], args, env, timeout=600) for _ in range(runs)]
    statuses = [r.returncode for r in results]
    pool = blas_threads or f"unset, {os.cpu_count()} CPUs"
    print(f"\n{runs} threaded runs (OPENBLAS_NUM_THREADS {pool}): exit statuses {sorted(set(statuses))}")
    assert statuses == [0] * runs, next(r.stderr for r in results if r.returncode)[-2000:]
    assert len({r.stdout for r in results}) == 1
    assert results[0].stdout.count("\n") == int(float(STOP) / 1e-3) + 2


def test_exit_fix_removes_pythonfmu3s_use_after_free(valgrind, fmi3_host, fmi3_fmus, tmp_path) -> None:
    """valgrind on the C host (which returns from main) over a tiny pythonfmu3 FMU: with pythonfmu3's own
    finalizePythonInterpreter it reads freed memory at exit; with the build's patch (the one the six FMUs
    carry) there is no invalid access in it."""
    import contextlib
    import io

    from pythonfmu3.builder import FmuBuilder

    from ppc_cosim.cosim.build import _c_host_support, _record_libpython, patch_linux_binary
    from ppc_cosim.cosim.exit_hook import exit_hook_disabled

    support = _c_host_support()
    assert support is not None
    for path in fmi3_fmus.values():
        with zipfile.ZipFile(path) as archive:
            assert exit_hook_disabled(archive.read(f"binaries/x86_64-linux/{path.stem}.so")), path.name
    script = Path(__file__).resolve().parents[2] / "fmi3" / "fmus" / "twin.py"
    with contextlib.redirect_stdout(io.StringIO()):
        fmu = Path(FmuBuilder.build_FMU(script, dest=tmp_path / "out"))
    folder = extract_all({"Twin": fmu}, tmp_path)["Twin"]
    binary = folder / "binaries/x86_64-linux/Twin.so"
    original = binary.read_bytes()
    contents = {"Twin.so": original}
    patch_linux_binary(contents, fmu, "", support)
    token = ElementTree.parse(folder / "modelDescription.xml").getroot().get("instantiationToken", "")
    env = {"PATH": "/usr/bin:/bin", "PYTHONHOME": sys.base_prefix}
    reads = {}
    for label, data in (
        ("original", _record_libpython(original, "Twin.so", support)),
        ("patched", contents["Twin.so"]),
    ):
        binary.write_bytes(data)
        command = [
            valgrind,
            "--error-limit=no",
            str(fmi3_host),
            str(folder),
            "Twin",
            token,
            "1",
            "1",
            "3",
            "--global",
        ]
        result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600, check=False)
        assert result.returncode == 0, result.stderr[-2000:]
        reads[label] = result.stderr.count("finalizePythonInterpreter (in ")
    assert reads["original"] > 0 and reads["patched"] == 0, reads

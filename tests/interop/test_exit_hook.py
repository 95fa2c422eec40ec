"""The exit fix in pythonfmu's linux64 binary (ppc_cosim.cosim.exit_hook): finalizePythonInterpreter, which
the library's ELF destructor runs after the exit handlers freed its state, becomes an immediate return."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
import pythonfmu

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.cosim.exit_hook import EXIT_HOOK, ExitHookWarning, disable_exit_hook, exit_hook_disabled

SHIPPED = Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so"
ENDBR64_RET = bytes.fromhex("f30f1efa") + b"\xc3"


def nm_symbol(binary: Path, name: str) -> tuple[int, int]:
    """(address, size) of a defined dynamic symbol as binutils' nm prints it."""
    if shutil.which("nm") is None:
        pytest.skip("binutils' nm is not installed")
    listing = subprocess.run(
        ["nm", "-D", "-S", "--defined-only", str(binary)], capture_output=True, text=True
    )
    for line in listing.stdout.splitlines():
        address, size, _, symbol = line.split()
        if symbol == name:
            return int(address, 16), int(size, 16)
    raise AssertionError(f"nm lists no {name}")


def test_only_the_first_instruction_after_endbr64_changes_to_ret():
    """On pythonfmu 0.7.0's binary the patch writes one byte, 0xc3 (ret) right after the endbr64 that
    starts finalizePythonInterpreter at the address and with the size nm gives (file offset = address)."""
    original = SHIPPED.read_bytes()
    address, size = nm_symbol(SHIPPED, EXIT_HOOK)
    patched = disable_exit_hook(original, "shipped")
    changed = [i for i, (a, b) in enumerate(zip(original, patched, strict=True)) if a != b]
    assert changed == [address + 4]
    assert patched[address : address + 5] == ENDBR64_RET
    assert size == 156
    assert not exit_hook_disabled(original) and exit_hook_disabled(patched)
    assert disable_exit_hook(patched, "again") == patched  # idempotent


def test_other_code_is_left_alone_with_a_warning():
    """A binary whose finalizePythonInterpreter is not pythonfmu 0.7.0's stays unchanged, with a warning."""
    address, _ = nm_symbol(SHIPPED, EXIT_HOOK)
    other = bytearray(SHIPPED.read_bytes())
    other[address + 20] ^= 0xFF
    with pytest.warns(ExitHookWarning, match="not pythonfmu 0.7.0's code"):
        assert disable_exit_hook(bytes(other), "other") == bytes(other)


@pytest.mark.parametrize("c_host", [True, False])
def test_every_build_disables_the_exit_hook(tmp_path, c_host):
    """The FMUs' linux64 binaries have the hook disabled, with or without the libpython record."""
    (fmu,) = build_fmus(tmp_path, names=["Reference"], c_host=c_host)
    with zipfile.ZipFile(fmu) as archive:
        binary = archive.read("binaries/linux64/Reference.so")
    assert exit_hook_disabled(binary)

"""Stop pythonfmu 0.7.0's library destructor from touching freed memory at process exit.

pythonfmu's binary (``PySlaveInstance.cpp``) keeps the embedded interpreter's
state in a global ``std::shared_ptr<PyState> pyState`` and also registers an
ELF destructor, ``onLibraryUnload``, that calls the exported
``finalizePythonInterpreter``, which does ``pyState = nullptr``. When a host
returns from main (or calls exit), glibc runs the C++ static destructors first
(``__run_exit_handlers``): ``~shared_ptr`` releases the ``PyState`` (its
destructor finalises the interpreter) and frees the block that
``pythonfmu::createInstance`` allocated with ``make_shared``, but leaves the
pointer in ``pyState``. The dynamic loader's ``_dl_fini`` then runs
``onLibraryUnload``, and ``pyState = nullptr`` decrements the use count inside
the freed block (valgrind: "Invalid read of size 4 ... in
finalizePythonInterpreter", 8 bytes inside a block of size 128 freed by the
exit handlers). The decrement lands on malloc's free-list pointers; in a
process that steps FMUs in worker threads it aborted at exit with
"corrupted double-linked list".

The fix turns ``finalizePythonInterpreter`` into an immediate return (its
``endbr64`` is kept, then ``ret``). Nothing is lost: when it runs, the static
destructor has already finalised the interpreter. ``dlclose`` changes
nothing: the binary defines ``STB_GNU_UNIQUE`` symbols, so glibc keeps it
loaded (measured: after ``dlclose`` it is still loaded and the interpreter
still initialised), and both destructors run only at exit. The patch is
applied only to the exact code of pythonfmu 0.7.0 (checked by its SHA-256),
or of pythonfmu3 0.3.4, whose binary has the same two destructors (docs/fmi3.md),
so any other binary is left alone with a warning.
"""

from __future__ import annotations

import hashlib
import warnings

from .elf import symbol_file_offset

__all__ = ["EXIT_HOOK", "ExitHookWarning", "disable_exit_hook", "exit_hook_disabled"]

EXIT_HOOK = "finalizePythonInterpreter"
"""The exported function that pythonfmu's ELF destructor calls."""

_KNOWN_CODE = {
    "73fb84208087fff925419477b1bf643bed4ebdd50f1f2b82b7577aabce3b77ed": 4,
    "e86c0fdbcc6538f97664f7041ae846b403373d35a011c7288f1a9181d9e1ee06": 0,
}
"""SHA-256 of finalizePythonInterpreter's code -> where the ``ret`` goes: the 156 bytes of
pythonfmu 0.7.0's linux64 binary (after its endbr64) and the 137 bytes of pythonfmu3 0.3.4's
x86_64-linux binary (its first instruction, ``push %rbx``: it has no endbr64)."""

_ENDBR64 = bytes.fromhex("f30f1efa")
_RET = b"\xc3"


class ExitHookWarning(UserWarning):
    """pythonfmu's binary is not the one the exit fix was written for; it was left unpatched."""


def exit_hook_disabled(binary: bytes) -> bool:
    """Whether ``finalizePythonInterpreter`` of this binary already returns at once (endbr64; ret)."""
    offset, _ = symbol_file_offset(binary, EXIT_HOOK)
    return binary[offset : offset + 5] == _ENDBR64 + _RET or binary[offset : offset + 1] == _RET


def disable_exit_hook(binary: bytes, name: str) -> bytes:
    """``binary`` with ``finalizePythonInterpreter`` made an immediate return (idempotent).

    ``name`` names the binary in the warning given when its code is none of :data:`_KNOWN_CODE`.
    """
    if exit_hook_disabled(binary):
        return binary
    offset, size = symbol_file_offset(binary, EXIT_HOOK)
    kept = _KNOWN_CODE.get(hashlib.sha256(binary[offset : offset + size]).hexdigest())
    if kept is None:
        warnings.warn(
            f"{name}: {EXIT_HOOK} is not pythonfmu 0.7.0's code (nor pythonfmu3 0.3.4's);"
            " the exit fix was not applied"
            " (a C host may crash at exit: docs/known-issues.md)",
            ExitHookWarning,
            stacklevel=3,
        )
        return binary
    start = offset + kept
    return binary[:start] + _RET + binary[start + 1 :]

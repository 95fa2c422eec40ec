"""An output folder (``--out``) is used by one command at a time, and its temporary files are unique.

A command that writes into a folder holds a lock on ``OUT/.ppc-cosim.lock`` (which names its
process) while it runs: a second command into the same folder is refused with one line saying which
process holds it. The lock dies with its process, however it ends. A file being written is
``FINAL.PID-XXXXXX.part`` next to its final name and renamed to it in one step (``os.replace``); the
``.part`` files of processes that are gone are removed when the next command takes the folder.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from ..errors import PpcCosimError
from .workdir import process_alive

try:
    import fcntl
except ImportError:  # pragma: no cover - not on POSIX: folders are not locked
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_NAME", "OutputError", "prepare_folder", "locked_output", "part_path", "remove_stale_parts"]

LOCK_NAME = ".ppc-cosim.lock"
_PART = re.compile(r".+\.(\d+)-[0-9a-f]{6}\.part")
_HELD: dict[Path, tuple[IO[str], int]] = {}  # folder -> (its locked file, how many holders here)


class OutputError(PpcCosimError):
    """An output folder cannot be used: not a folder, not writable, or in use by another process."""


def prepare_folder(folder: str | Path) -> Path:
    """Make ``folder`` (and its parents) if needed; OutputError (one line) if it cannot be."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: is a file, not a folder; expected an output folder (--out)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot create the output folder: {exc.strerror or exc}") from None
    return folder


def part_path(final: Path) -> Path:
    """A unique temporary name for ``final`` in its folder: ``FINAL.PID-XXXXXX.part``."""
    return final.with_name(f"{final.name}.{os.getpid()}-{secrets.token_hex(3)}.part")


def remove_stale_parts(folder: Path) -> list[Path]:
    """Remove the ``.part`` files in ``folder`` whose process is gone; the removed ones."""
    removed = []
    with contextlib.suppress(OSError):
        for entry in folder.iterdir():
            match = _PART.fullmatch(entry.name)
            if match and int(match[1]) != os.getpid() and not process_alive(int(match[1])):
                with contextlib.suppress(OSError):
                    entry.unlink()
                    removed.append(entry)
    return removed


@contextlib.contextmanager
def locked_output(*folders: str | Path) -> Iterator[list[Path]]:
    """Hold the lock of each folder (made if needed) while the block runs; the folders.

    OutputError (one line) if a folder cannot be made or written, or another process holds it. A
    folder this process holds already is taken again (nested commands). The stale ``.part`` files of
    each folder are removed once it is held.
    """
    paths = [prepare_folder(f) for f in folders]
    with contextlib.ExitStack() as stack:
        for path in paths:
            stack.enter_context(_locked(path))
            remove_stale_parts(path)
        yield paths


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    key = folder.resolve()
    if key in _HELD:
        stream, count = _HELD[key]
        _HELD[key] = (stream, count + 1)
    else:
        _HELD[key] = (_acquire(folder), 1)
    try:
        yield
    finally:
        stream, count = _HELD[key]
        if count > 1:
            _HELD[key] = (stream, count - 1)
        else:
            del _HELD[key]
            _release(folder, stream)


def _acquire(folder: Path) -> IO[str]:
    """Open and lock ``folder``'s lock file, and write this process into it."""
    path = folder / LOCK_NAME
    while True:
        try:
            stream = path.open("a+", encoding="utf-8")
        except OSError as exc:
            reason = exc.strerror or exc
            raise OutputError(f"{folder}: cannot write into the output folder: {reason}") from None
        if fcntl is None:
            return stream
        try:
            fcntl.flock(stream.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = _holder(stream)
            stream.close()
            raise OutputError(
                f"{folder}: in use by another ppc-cosim process ({holder}); "
                "wait for it to end or choose another output folder (--out)"
            ) from None
        if _same_file(stream, path):  # not a file its last holder unlinked after we opened it
            break
        stream.close()
    stream.seek(0)
    stream.truncate()
    stream.write(f"{os.getpid()} {_command()}\n")
    stream.flush()
    return stream


def _release(folder: Path, stream: IO[str]) -> None:
    with contextlib.suppress(OSError):
        (folder / LOCK_NAME).unlink()
    stream.close()


def _same_file(stream: IO[str], path: Path) -> bool:
    try:
        return os.stat(path).st_ino == os.fstat(stream.fileno()).st_ino
    except OSError:
        return False


def _holder(stream: IO[str]) -> str:
    """'pid 1234: ppc-cosim run x.toml', from the lock file (as far as its holder wrote it)."""
    stream.seek(0)
    pid, _, command = stream.readline().strip().partition(" ")
    return f"pid {pid}: {command}" if pid.isdigit() else "its process has not named itself yet"


def _command() -> str:
    """This process's command line in one line (``ppc-cosim ...`` for the package's CLI)."""
    argv = list(sys.argv)
    if argv and ("ppc_cosim" in argv[0] or argv[0].endswith("ppc-cosim")):
        argv[0] = "ppc-cosim"
    return " ".join(argv).replace("\n", " ")[:300]

"""The folder FMUs are extracted into: one per process, ``ppc-cosim-PID-XXXXXXXX`` in a temporary
folder whose path a pythonfmu FMU can read.

pythonfmu 0.7.0 does not decode the resource URI it is handed (``file:///tmp/tmp%C3%A9/...``): a
temporary folder whose path holds ``#``, ``%``, ``?`` or a non-ASCII character made its FMUs crash the
process. So the folder is ``PPC_COSIM_WORK_DIR`` if set, else the first of the system's temporary folder,
``/tmp`` and ``/var/tmp`` whose path has only the characters a URI keeps as they are (letters, digits,
``/ . _ - ~``); a one-line error if none has. The process holds a lock on the folder's ``.owner.lock``
while it lives; the folder is removed at exit, and the folders of processes that are gone (killed) are
removed the first time another process needs one.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path, PurePath
from typing import IO
from urllib.parse import quote

from ..errors import FMUFileError

try:
    import fcntl
except ImportError:  # pragma: no cover - not on POSIX: no lock, so no stale folder is ever removed
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "WORK_DIR_VARIABLE",
    "uri_safe",
    "work_root",
    "process_dir",
    "extraction_dir",
    "process_alive",
    "remove_stale",
    "temporary_folder_for_children",
]

WORK_DIR_VARIABLE = "PPC_COSIM_WORK_DIR"
_PREFIX = "ppc-cosim-"
_NAME = re.compile(r"ppc-cosim-(\d+)-[A-Za-z0-9_]{8}")
_LOCK = ".owner.lock"


def uri_safe(path: str | Path) -> bool:
    """True if ``path`` has only characters a file URI keeps as they are (letters, digits, / . _ - ~)."""
    pure = PurePath(path)
    text = pure.as_posix()[len(pure.drive) :]  # a Windows drive's colon is kept in a URI too
    return quote(text, safe="/") == text


def _usable(folder: Path) -> bool:
    return uri_safe(folder) and folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)


def work_root() -> Path:
    """The temporary folder to extract FMUs under (FMUFileError, one line, if there is none)."""
    chosen = os.environ.get(WORK_DIR_VARIABLE)
    if chosen:
        folder = Path(chosen).absolute()
        if not uri_safe(folder):
            raise FMUFileError(f"{WORK_DIR_VARIABLE} = {chosen}: {_unsafe_reason(folder)}")
        if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
            raise FMUFileError(f"{WORK_DIR_VARIABLE} = {chosen}: not a folder this process can write into")
        return folder
    system = Path(tempfile.gettempdir()).absolute()
    for folder in (system, Path("/tmp"), Path("/var/tmp")):
        if _usable(folder):
            return folder
    raise FMUFileError(
        f"cannot extract FMUs: the temporary folder {system}: {_unsafe_reason(system)}; "
        f"set {WORK_DIR_VARIABLE} (or TMPDIR) to a writable folder with such a path"
    )


def _unsafe_reason(folder: Path) -> str:
    odd = sorted({c for c in str(folder) if not uri_safe(c)})
    shown = " ".join(repr(c) for c in odd) or "none"
    return (
        f"its path has characters a pythonfmu FMU cannot read in its resource URI ({shown}); "
        "expected only letters, digits and / . _ - ~"
    )


class _ProcessDir:
    """This process's folder and the open, locked ``.owner.lock`` that marks it alive."""

    def __init__(self) -> None:
        self.pid = 0
        self.path: Path | None = None
        self.lock: IO[bytes] | None = None

    def get(self) -> Path:
        if self.path is None or self.pid != os.getpid():  # none yet, or inherited through fork
            if self.lock is not None and self.pid != os.getpid():
                self.lock.close()  # the parent's: its lock stays with the parent
            root = work_root()
            remove_stale(root)
            path = Path(tempfile.mkdtemp(prefix=f"{_PREFIX}{os.getpid()}-", dir=root))
            lock = (path / _LOCK).open("wb")
            if fcntl is not None:
                fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            self.pid, self.path, self.lock = os.getpid(), path, lock
        return self.path

    def remove(self) -> None:
        if self.path is not None and self.pid == os.getpid():
            shutil.rmtree(self.path, ignore_errors=True)
            if self.lock is not None:
                self.lock.close()
        self.path, self.lock = None, None


_CURRENT = _ProcessDir()
atexit.register(_CURRENT.remove)


def process_dir() -> Path:
    """This process's extraction folder (made on first use; removed at exit)."""
    return _CURRENT.get()


def extraction_dir(prefix: str = "fmu-") -> Path:
    """A new empty folder in :func:`process_dir` (its name ``prefix`` plus random characters)."""
    return Path(tempfile.mkdtemp(prefix=prefix, dir=process_dir()))


def remove_stale(root: Path) -> list[Path]:
    """Remove the ``ppc-cosim-PID-*`` folders in ``root`` whose process is gone; the removed ones.

    A folder is stale when no process PID exists and nobody holds the lock on its ``.owner.lock``
    (the lock dies with its process, however it ends; it also guards against a reused PID).
    """
    if fcntl is None:
        return []
    removed = []
    try:
        entries = list(root.iterdir())
    except OSError:
        return []
    for entry in entries:
        match = _NAME.fullmatch(entry.name)
        if match and not entry.is_symlink() and entry.is_dir() and _gone(entry, int(match[1])):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def _gone(folder: Path, pid: int) -> bool:
    """True if the process that made ``folder`` has ended: PID is not alive and the lock is free."""
    if process_alive(pid):
        return False
    try:
        with (folder / _LOCK).open("rb") as lock:
            try:
                fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return False
            return True
    except FileNotFoundError:
        return True
    except OSError:
        return False


def process_alive(pid: int) -> bool:
    """True if a process ``pid`` exists (also one of another user)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


@contextlib.contextmanager
def temporary_folder_for_children() -> Iterator[str]:
    """Point TMPDIR at :func:`process_dir` while native code of this process makes its own temporary
    folders (libcosim extracts FMUs under TMPDIR too), then restore it."""
    folder = str(process_dir())
    saved = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = folder
    try:
        yield folder
    finally:
        if saved is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = saved

"""Writing a zip archive atomically: staged beside its target, then moved onto it with ``os.replace``.

A reader never sees a half-written archive (an FMU, an SSP): until the
archive is complete the target keeps its old content, or does not exist.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .output_dir import part_path

__all__ = ["atomic_zip", "zip_folder"]


@contextmanager
def atomic_zip(path: str | Path) -> Iterator[zipfile.ZipFile]:
    """A deflated :class:`zipfile.ZipFile` whose content replaces ``path`` when the block ends.

    The archive is written to a name of its own, ``<path>.PID-XXXXXX.part``
    (:func:`~.output_dir.part_path`; its parent folder created if need be), so two
    processes writing the same archive do not share a file, and moved onto ``path``
    with ``os.replace`` once closed; if the block raises, the staged file is removed
    and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    staged = part_path(path)
    try:
        with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as archive:
            yield archive
        os.replace(staged, path)
    finally:
        staged.unlink(missing_ok=True)


def zip_folder(root: Path, path: str | Path) -> None:
    """Write every file under ``root``, sorted, named relative to it, to the archive ``path`` (atomically)."""
    with atomic_zip(path) as archive:
        for file in sorted(root.rglob("*")):
            if file.is_file():
                archive.write(file, file.relative_to(root).as_posix())

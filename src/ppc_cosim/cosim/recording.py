"""Where an engine's rows go, chunk by chunk: :class:`CsvRecorder` streams them to a run CSV,
:class:`RowKeeper` keeps the columns someone needs in memory (and passes every row on).

A run CSV is written to ``NAME.csv.PID-XXXXXX.part`` while the run goes and renamed to ``NAME.csv`` when
it reaches the stop time, or to ``NAME.failed.csv`` when it ends early; a crash leaves only the
``.part`` file. Numbers are written in Python's shortest round-trip form (``repr``'s text;
:mod:`.csv_numbers`), so reading a CSV gives back exactly the values the master recorded. A write
that fails (disk full, a file-size limit) ends the recording with :class:`ResultWriteError`; the
file keeps every complete row written before it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import numpy as np

from ..errors import PpcCosimError
from .csv_numbers import format_rows
from .output_dir import part_path, prepare_folder

__all__ = ["Recorder", "ResultWriteError", "CsvRecorder", "RowKeeper"]


class Recorder(Protocol):
    """Where an engine sends recorded rows (time first, then the columns), chunk by chunk."""

    def write(self, rows: np.ndarray) -> None: ...


class ResultWriteError(PpcCosimError):
    """A result file could not be written (its path and the system's reason in the message)."""


def write_error(path: Path, exc: OSError) -> ResultWriteError:
    """The one-line error of a failed write to ``path``."""
    return ResultWriteError(f"cannot write {path}: {exc.strerror or exc}")


class CsvRecorder:
    """Writes one run's rows to a unique ``.part`` file in ``out_dir``; :meth:`finish` renames it.

    ``rows`` counts the rows in the file. ResultWriteError, one line, if the file cannot be made or
    written; after a failed write the recorder ignores further rows, and :meth:`finish` keeps the
    complete rows written before it.
    """

    def __init__(self, out_dir: str | Path, name: str, columns: Sequence[str]) -> None:
        out_dir = prepare_folder(out_dir)
        self.name = name
        self.final = out_dir / f"{name}.csv"
        self.failed = out_dir / f"{name}.failed.csv"
        self.part = part_path(self.final)
        self.rows = 0
        self.error: ResultWriteError | None = None
        self._written = 0  # bytes of complete rows in the file
        try:
            self._fd = os.open(self.part, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except OSError as exc:
            raise write_error(self.final, exc) from None
        try:
            self._append((",".join(columns) + "\n").encode("utf-8"))
        except ResultWriteError:
            self.abandon()
            raise

    def _append(self, data: bytes) -> None:
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(self._fd, view) :]
        except OSError as exc:
            self.error = write_error(self.final, exc)
            raise self.error from None
        self._written += len(data)

    def write(self, rows: np.ndarray) -> None:
        """Append rows (time first) to the file (ResultWriteError if that fails; nothing after)."""
        if len(rows) and self.error is None:
            self._append(format_rows(rows))
            self.rows += len(rows)

    def finish(self, ok: bool) -> Path:
        """Close and rename to NAME.csv (ok) or NAME.failed.csv, removing the other; the final path.

        ResultWriteError if the rename fails (the ``.part`` file then stays).
        """
        self._close()
        target, other = (self.final, self.failed) if ok else (self.failed, self.final)
        try:
            os.replace(self.part, target)
        except OSError as exc:
            raise ResultWriteError(f"cannot rename {self.part} to {target.name}: {exc.strerror}") from None
        with contextlib.suppress(OSError):
            other.unlink(missing_ok=True)
        return target

    def abandon(self) -> None:
        """Close and delete the partial file (the run never started)."""
        self._close()
        with contextlib.suppress(OSError):
            self.part.unlink(missing_ok=True)

    def _close(self) -> None:
        if self._fd < 0:
            return
        with contextlib.suppress(OSError):  # a partial last row (disk full, a Ctrl-C) is cut off
            os.ftruncate(self._fd, self._written)
        os.close(self._fd)
        self._fd = -1


class RowKeeper:
    """Keeps the rows an engine records, the columns ``keep`` of them (None: all), and passes every
    row on to ``forward`` first (so a row is kept only once it is written)."""

    def __init__(
        self, columns: Sequence[str], keep: Sequence[str] | None = None, forward: Recorder | None = None
    ) -> None:
        wanted = None if keep is None else set(keep)
        self.columns = [c for c in columns if wanted is None or c in wanted]
        self._index = None if wanted is None else np.flatnonzero([c in wanted for c in columns])
        self.forward = forward
        self._chunks: list[np.ndarray] = []
        self.count = 0

    def write(self, rows: np.ndarray) -> None:
        """Pass ``rows`` on, then keep a copy of the kept columns."""
        if self.forward is not None:
            self.forward.write(rows)
        self._chunks.append(rows.copy() if self._index is None else rows[:, self._index])
        self.count += len(rows)

    def rows(self) -> np.ndarray:
        """Every kept row, shape (count, kept columns)."""
        if not self._chunks:
            return np.empty((0, len(self.columns)))
        if len(self._chunks) > 1:
            self._chunks = [np.concatenate(self._chunks)]
        return self._chunks[0]

    def table(self) -> dict[str, np.ndarray]:
        """The kept columns by name."""
        data = self.rows()
        return {name: data[:, i] for i, name in enumerate(self.columns)}

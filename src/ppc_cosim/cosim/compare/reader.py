"""Reading result CSVs of ppc-cosim and of other tools into time vectors and named signals.

What is accepted (docs/comparing.md lists the tools each form comes from):

* a first line ``"sep=,"`` (OMSimulator), a UTF-8 byte-order mark, blank lines before the header;
* a comma, semicolon or tab delimiter; names and numbers quoted or not, spaces after delimiters;
* a time column named ``time``, ``Time``, ``t``, ``Time [s]``, ... anywhere in the header; several
  time columns, each timing the signals to its right up to the next one, and rows of labelled metadata
  (``Unit:``, ``Type:``, ...) under the header (the Simulation Data Inspector's format);
* extra columns: step counters and text columns (string variables) are set aside and listed.

The numbers are read by pandas' C reader in one pass. Bad input raises
:class:`~ppc_cosim.errors.PpcCosimError` naming the file and the line.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...errors import PpcCosimError
from .names import instance_hint, is_counter_name, is_time_name, normalise

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Signal", "ResultFile", "read_result"]

_HEAD_LINES = 64
"""Lines read in Python to find the header and any metadata rows; the rest goes to pandas."""
_SEP_LINE = re.compile(r'^\s*"?sep=(.)"?\s*$')
_METADATA_LABELS = ("Type:", "Unit:", "Interp:", "BlockPath:", "PortIndex:", "Enum:")


@dataclass(frozen=True)
class Signal:
    """One numeric column: its normalised name, the header as written, where it is, its values."""

    name: str
    header: str
    column: int
    block: int
    values: np.ndarray = field(repr=False)


@dataclass
class ResultFile:
    """A result CSV: one time vector per block of columns and the signals by normalised name."""

    path: Path
    times: list[np.ndarray]
    signals: dict[str, Signal]
    set_aside: list[str]
    hint: str

    def time(self, signal: Signal) -> np.ndarray:
        """The time vector of ``signal`` (s)."""
        return self.times[signal.block]

    @property
    def rows(self) -> int:
        """Samples in the first time vector."""
        return int(self.times[0].size)


@dataclass(frozen=True)
class _Head:
    delimiter: str
    header: list[str]
    skip: int


def _fail(path: Path, message: str) -> PpcCosimError:
    return PpcCosimError(f"{path}: {message}")


def _delimiter_of(line: str) -> str:
    unquoted = re.sub(r'"[^"]*"', "", line)
    for candidate in (",", ";", "\t"):
        if candidate in unquoted:
            return candidate
    return ","


def _split(line: str, delimiter: str) -> list[str]:
    return next(csv.reader([line], delimiter=delimiter, skipinitialspace=True), [])


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _is_metadata_row(cells: list[str]) -> bool:
    stripped = [c.strip() for c in cells]
    return not any(_is_number(c) for c in stripped if c) and any(
        c.startswith(_METADATA_LABELS) for c in stripped
    )


def _encoding_of(path: Path) -> str:
    """UTF-8 (with or without a byte-order mark) unless the file's first 64 KiB are not UTF-8."""
    try:
        with path.open("rb") as stream:
            raw = stream.read(1 << 16)
    except OSError as exc:
        raise _fail(path, f"cannot read: {exc.strerror}") from None
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        # A multi-byte character cut at the 64 KiB boundary is still UTF-8.
        return "utf-8-sig" if exc.start >= len(raw) - 3 else "latin-1"
    return "utf-8-sig"


def _read_head(path: Path, encoding: str) -> _Head:
    with path.open(encoding=encoding, newline="") as stream:
        lines = [line for _, line in zip(range(_HEAD_LINES), stream, strict=False)]
    number = 0
    while number < len(lines) and not lines[number].strip():
        number += 1
    if number == len(lines):
        raise _fail(path, "empty file; expected a header line naming a time column and the signals")
    delimiter = ""
    sep = _SEP_LINE.match(lines[number])
    if sep:
        delimiter = sep.group(1)
        number += 1
        if number == len(lines):
            raise _fail(path, "only a sep= line; expected a header line after it")
    header_line = lines[number]
    delimiter = delimiter or _delimiter_of(header_line)
    header = _split(header_line, delimiter)
    skip = number + 1
    while skip < len(lines) and lines[skip].strip() and _is_metadata_row(_split(lines[skip], delimiter)):
        skip += 1
    return _Head(delimiter, header, skip)


def _data_line(path: Path, encoding: str, skip: int, row: int) -> int:
    """The physical line number (1-based) of data row ``row`` (pandas skips blank lines)."""
    with path.open(encoding=encoding, newline="") as stream:
        seen = -1
        for number, line in enumerate(stream, start=1):
            if number <= skip or not line.strip():
                continue
            seen += 1
            if seen == row:
                return number
    return skip + row + 1


def _read_table(path: Path, encoding: str, head: _Head) -> pd.DataFrame:
    import pandas as pd

    ids = [f"c{i}" for i in range(len(head.header))]
    try:
        return pd.read_csv(
            path,
            sep=head.delimiter,
            header=None,
            names=ids,
            skiprows=head.skip,
            skipinitialspace=True,
            index_col=False,
            low_memory=False,
            encoding=encoding,
            engine="c",
        )
    except pd.errors.EmptyDataError:
        return pd.DataFrame(columns=ids)
    except pd.errors.ParserError as exc:
        detail = str(exc).replace("Error tokenizing data. C error: ", "").strip()
        raise _fail(path, f"not a CSV table: {detail} (the header has {len(ids)} columns)") from None
    except (OSError, ValueError) as exc:
        raise _fail(path, f"cannot read: {exc}") from None


class _Columns:
    """Turns the pandas columns of one file into float arrays, or says which cell is wrong."""

    def __init__(self, path: Path, encoding: str, head: _Head, frame: pd.DataFrame) -> None:
        self.path, self.encoding, self.head, self.frame = path, encoding, head, frame

    def header(self, index: int) -> str:
        return self.head.header[index].strip()

    def numeric(self, index: int) -> np.ndarray | None:
        """Column ``index`` as floats; None for a text column (its first cell is not a number)."""
        import pandas as pd

        column = self.frame[f"c{index}"]
        if pd.api.types.is_numeric_dtype(column.dtype) or pd.api.types.is_bool_dtype(column.dtype):
            return column.to_numpy(dtype=float)
        present = column.notna().to_numpy()
        parsed = pd.to_numeric(column, errors="coerce")
        bad = np.flatnonzero(present & parsed.isna().to_numpy())
        if bad.size == 0:
            return parsed.to_numpy(dtype=float)
        first_present = int(np.argmax(present))
        if bad[0] == first_present:
            return None
        row = int(bad[0])
        line = _data_line(self.path, self.encoding, self.head.skip, row)
        raise _fail(
            self.path,
            f"line {line}, column {index + 1} ({self.header(index)}): "
            f"{str(column.iloc[row]).strip()!r} is not a number",
        )

    def line_of(self, row: int) -> int:
        return _data_line(self.path, self.encoding, self.head.skip, row)


def _block_of_columns(header: list[str], time_columns: list[int]) -> list[int]:
    block, blocks = 0, []
    for index in range(len(header)):
        if index in time_columns:
            block = time_columns.index(index)
        blocks.append(block)
    return blocks


def _time_vector(columns: _Columns, index: int, members: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The block's time (s) and the mask of its rows (trailing padding rows dropped)."""
    time = columns.numeric(index)
    if time is None:
        column = columns.frame[f"c{index}"]
        row = int(np.argmax(column.notna().to_numpy()))
        raise _fail(
            columns.path,
            f"line {columns.line_of(row)}, column {index + 1} ({columns.header(index)}): "
            f"{str(column.iloc[row]).strip()!r} is not a number; expected the time in seconds",
        )
    keep = ~np.isnan(time)
    if not keep.any():
        raise _fail(columns.path, f"column {index + 1} ({columns.header(index)}): no time values")
    if not keep.all():
        values = [columns.frame[f"c{m}"].notna().to_numpy() for m in members]
        filled = np.logical_or.reduce(values) if values else np.zeros_like(keep)
        orphan = np.flatnonzero(~keep & filled)
        if orphan.size:
            line = columns.line_of(int(orphan[0]))
            raise _fail(
                columns.path, f"line {line}: no time value in column {index + 1} ({columns.header(index)})"
            )
    kept: np.ndarray = time[keep]
    backwards = np.flatnonzero(np.diff(kept) < 0)
    if backwards.size:
        row = int(np.flatnonzero(keep)[backwards[0] + 1])
        raise _fail(
            columns.path,
            f"line {columns.line_of(row)}: time goes backwards ({kept[backwards[0] + 1]!r} after "
            f"{kept[backwards[0]]!r}); expected non-decreasing times",
        )
    return kept, keep


def read_result(path: str | Path) -> ResultFile:
    """Read one result CSV (ours or another tool's); PpcCosimError names the file and line if it cannot."""
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "no such file")
    encoding = _encoding_of(path)
    head = _read_head(path, encoding)
    time_columns = [i for i, name in enumerate(head.header) if is_time_name(name)]
    if not time_columns:
        shown = ", ".join(h.strip() for h in head.header[:6])
        raise _fail(path, f"no time column in the header ({shown}); expected one named time, Time or t")
    frame = _read_table(path, encoding, head)
    if len(frame) == 0:
        raise _fail(path, "no data rows after the header")
    columns = _Columns(path, encoding, head, frame)
    blocks = _block_of_columns(head.header, time_columns)
    times, masks = [], []
    for k, index in enumerate(time_columns):
        members = [i for i, b in enumerate(blocks) if b == k and i not in time_columns]
        time, mask = _time_vector(columns, index, members)
        times.append(time)
        masks.append(mask)
    signals: dict[str, Signal] = {}
    set_aside: list[str] = []
    for index, header in enumerate(head.header):
        if index in time_columns:
            continue
        label = header.strip() or f"column {index + 1}"
        values = columns.numeric(index)
        name = normalise(header)
        if not name:
            if values is not None and not np.all(np.isnan(values)):
                set_aside.append(f"{label} (no name)")
            continue
        if values is None:
            set_aside.append(f"{label} (text)")
        elif is_counter_name(header):
            set_aside.append(f"{label} (step counter)")
        elif name in signals:
            set_aside.append(f"{label} (same name as column {signals[name].column})")
        else:
            block = blocks[index]
            signals[name] = Signal(name, header.strip(), index + 1, block, values[masks[block]])
    return ResultFile(path, times, signals, set_aside, instance_hint(path.stem))

"""Shared machinery of the text readers (Qualisys TSV, Vicon Nexus CSV, TRC).

Each reader parses its few header lines itself, in Python, and hands the numeric block to
:func:`parse_numeric_block`, which reads it with the pandas C parser and checks it with numpy
(field counts per line, non-numeric cells, ±inf) so that any defect of the file becomes a
one-line :class:`kinelab.FileReadError` that names the line and column concerned.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import re
import sys
import warnings
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from kinelab.errors import FileReadError, KinelabError, KinelabWarning

__all__ = [
    "TextFile",
    "LineCursor",
    "DataBlock",
    "read_text",
    "reading",
    "is_blank",
    "take_block",
    "parse_numeric_block",
    "positive_rate",
    "length_units",
    "coordinates",
    "frame_numbers",
    "check_time_column",
    "check_trailing_text",
    "check_unique",
    "warn_empty_markers",
    "warn",
    "describe_axes",
    "strip_trailing",
    "is_number",
]

#: Encodings tried in order; latin-1 decodes any byte string, so it is the last resort.
ENCODINGS = ("utf-8", "cp1252", "latin-1")

# Control bytes that do not occur in text files (NUL..BS, VT, FF, SO..US, DEL).
_CONTROL = np.zeros(256, dtype=bool)
_CONTROL[[*range(0, 9), 11, 12, *range(14, 32), 127]] = True
# More control bytes than this fraction of the file means binary content.
_MAX_CONTROL_FRACTION = 1e-3

# Length units a file may declare, as (unit kept, factor to it).
_UNITS = {
    "mm": ("mm", 1.0),
    "millimeter": ("mm", 1.0),
    "millimeters": ("mm", 1.0),
    "m": ("m", 1.0),
    "meter": ("m", 1.0),
    "meters": ("m", 1.0),
    "cm": ("mm", 10.0),
    "centimeter": ("mm", 10.0),
    "centimeters": ("mm", 10.0),
    "dm": ("mm", 100.0),
    "in": ("mm", 25.4),
    "inch": ("mm", 25.4),
    "inches": ("mm", 25.4),
    "ft": ("mm", 304.8),
    "feet": ("mm", 304.8),
}


@dataclass(frozen=True)
class TextFile:
    r"""A decoded text file: BOM removed, line breaks normalised to ``"\n"``."""

    path: Path
    text: str
    encoding: str


@dataclass(frozen=True)
class DataBlock:
    """Consecutive non-blank lines of a file, ``first_line`` being the 1-based number."""

    text: str
    first_line: int
    n_lines: int


def read_text(path: str | os.PathLike[str]) -> TextFile:
    r"""Read a whole text file, refusing binary content; decode UTF-8, else cp1252/latin-1.

    Parameters
    ----------
    path : str or os.PathLike
        The file (only ever opened for reading).

    Returns
    -------
    TextFile
        The decoded text with ``"\r\n"`` and ``"\r"`` turned into ``"\n"``.

    Raises
    ------
    kinelab.FileReadError
        If the file cannot be opened, is empty or holds binary data.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError as exc:
        raise FileReadError(path, "no such file") from exc
    except IsADirectoryError as exc:
        raise FileReadError(path, "is a directory, not a file") from exc
    except PermissionError as exc:
        raise FileReadError(path, "permission denied") from exc
    except OSError as exc:
        raise FileReadError(path, f"cannot open: {exc.strerror or exc}") from exc
    if not raw:
        raise FileReadError(path, "file is empty (0 bytes)")
    raw = raw.rstrip(b"\x1a")  # DOS end-of-file mark
    codes = np.frombuffer(raw, dtype=np.uint8)
    n_control = int(np.count_nonzero(_CONTROL[codes]))
    if b"\x00" in raw or n_control > _MAX_CONTROL_FRACTION * codes.size:
        raise FileReadError(
            path, f"not a text file: binary content ({n_control} control bytes in {codes.size})"
        )
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    for encoding in ENCODINGS:
        try:
            text = raw.decode(encoding)
        except UnicodeDecodeError:
            continue
        break
    else:  # pragma: no cover - latin-1 decodes every byte string
        raise FileReadError(path, "cannot decode the text (not UTF-8, cp1252 or latin-1)")
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return TextFile(path, text, encoding)


@contextlib.contextmanager
def reading(path: str | os.PathLike[str]) -> Iterator[None]:
    """Turn any stray parsing exception into a one-line FileReadError naming ``path``."""
    try:
        yield
    except KinelabError:
        raise
    except (
        ValueError,
        IndexError,
        KeyError,
        TypeError,
        OverflowError,
        UnicodeError,
        pd.errors.ParserError,
    ) as exc:
        raise FileReadError(path, f"cannot parse the file ({type(exc).__name__}: {exc})") from exc


class LineCursor:
    """Walk the lines of a text one at a time (for headers; data goes through pandas)."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0
        self.line_no = 0  # number of the line last returned (1-based)

    def at_end(self) -> bool:
        """Whether every line has been consumed."""
        return self.pos >= len(self.text)

    def peek(self) -> str | None:
        """The next line without consuming it, or None at the end."""
        if self.at_end():
            return None
        end = self.text.find("\n", self.pos)
        return self.text[self.pos : end if end >= 0 else len(self.text)]

    def next(self) -> str | None:
        """Consume and return the next line, or None at the end."""
        line = self.peek()
        if line is not None:
            self.pos += len(line) + 1
            self.line_no += 1
        return line


def is_blank(line: str, sep: str) -> bool:
    """Whether a line holds nothing but separators and white space."""
    return not line.replace(sep, "").strip()


def take_block(cursor: LineCursor, sep: str) -> DataBlock:
    """Skip blank lines, then consume the lines up to the next blank line or the end.

    Parameters
    ----------
    cursor : LineCursor
        Positioned at the start of a line; left after the block.
    sep : str
        The column separator (a line of separators only counts as blank).

    Returns
    -------
    DataBlock
        The block (possibly empty, ``n_lines == 0``).
    """
    while (line := cursor.peek()) is not None and is_blank(line, sep):
        cursor.next()
    start = cursor.pos
    first_line = cursor.line_no + 1
    blank = re.compile(rf"^[ \t{re.escape(sep)}]*$", re.MULTILINE)
    match = blank.search(cursor.text, start)
    end = match.start() if match is not None else len(cursor.text)
    text = cursor.text[start:end]
    n_lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
    cursor.pos = end
    cursor.line_no += n_lines
    return DataBlock(text, first_line, n_lines)


def parse_numeric_block(
    path: str | os.PathLike[str], block: DataBlock, sep: str, labels: Sequence[str]
) -> np.ndarray:
    """Read a block of numbers, one row per line, into a float64 array.

    Parameters
    ----------
    path : str or os.PathLike
        The file, for messages.
    block : DataBlock
        The data lines (no blank lines inside).
    sep : str
        The single-character column separator.
    labels : sequence of str
        One name per expected column, used in messages; every line must have at least this
        many fields, and any further fields must be empty (trailing separators).

    Returns
    -------
    numpy.ndarray, shape (block.n_lines, len(labels))
        The values; empty cells (and ``NaN``) are NaN.

    Raises
    ------
    kinelab.FileReadError
        Naming the first line that is short, has extra values, holds a non-numeric or
        infinite cell, and the column concerned.
    """
    n_expected = len(labels)
    fields = _fields_per_line(block.text, sep)
    short = np.flatnonzero(fields < n_expected)
    if short.size:
        i = int(short[0])
        why = (
            "the file is truncated inside the last row"
            if i == block.n_lines - 1
            else "a row or column is missing values"
        )
        raise FileReadError(
            path,
            f"line {block.first_line + i} has {int(fields[i])} values, expected {n_expected} "
            f"({why})",
        )
    width = int(fields.max())
    try:
        table = pd.read_csv(
            io.StringIO(block.text),
            sep=sep,
            header=None,
            names=list(range(width)),
            index_col=False,
            engine="c",
            quoting=csv.QUOTE_NONE,
            skip_blank_lines=False,
            low_memory=False,
        )
    except (ValueError, pd.errors.ParserError) as exc:
        raise FileReadError(path, f"cannot parse the data lines: {exc}") from exc
    if len(table) != block.n_lines:
        raise FileReadError(
            path,
            f"read {len(table)} data rows from {block.n_lines} lines starting at line "
            f"{block.first_line}",
        )
    columns = []
    for j in range(width):
        column = table[j]
        label = labels[j] if j < n_expected else f"#{j + 1}"
        values = _numeric_column(path, column, block.first_line, label)
        if j >= n_expected:
            extra = np.flatnonzero(~np.isnan(values))
            if extra.size:
                raise FileReadError(
                    path,
                    f"line {block.first_line + int(extra[0])} has values beyond the "
                    f"{n_expected} expected columns (column {j + 1})",
                )
            continue
        columns.append(values)
    data = np.column_stack(columns)
    infinite = np.argwhere(np.isinf(data))
    if infinite.size:
        i, j = (int(v) for v in infinite[0])
        raise FileReadError(
            path, f"line {block.first_line + i}, column {labels[j]!r}: infinite value"
        )
    return data


def _fields_per_line(text: str, sep: str) -> np.ndarray:
    """Number of fields on each line of ``text`` (vectorised over the bytes)."""
    raw = np.frombuffer(text.encode("utf-8", "surrogatepass"), dtype=np.uint8)
    ends = np.flatnonzero(raw == ord("\n"))
    if raw.size and raw[-1] != ord("\n"):
        ends = np.append(ends, raw.size)
    starts = np.concatenate(([0], ends[:-1] + 1)).astype(np.intp)
    seps = np.concatenate(([0], np.cumsum(raw == ord(sep))))
    return seps[ends] - seps[starts] + 1


def _numeric_column(
    path: str | os.PathLike[str], column: pd.Series, first_line: int, label: str
) -> np.ndarray:
    """Float values of one parsed column, or an error naming its first non-numeric cell."""
    dtype = column.dtype
    if pd.api.types.is_numeric_dtype(dtype) and not pd.api.types.is_bool_dtype(dtype):
        return column.to_numpy(dtype=np.float64, na_value=np.nan)
    if pd.api.types.is_bool_dtype(dtype):  # "True"/"False" cells
        numbers = pd.Series(np.nan, index=column.index)
    else:
        numbers = pd.to_numeric(column.astype("object"), errors="coerce")
    bad = np.flatnonzero(numbers.isna().to_numpy() & column.notna().to_numpy())
    if bad.size:
        i = int(bad[0])
        cell = str(column.iloc[i])
        if len(cell) > 30:
            cell = cell[:27] + "..."
        raise FileReadError(
            path, f"line {first_line + i}, column {label!r}: {cell!r} is not a number"
        )
    return numbers.to_numpy(dtype=np.float64, na_value=np.nan)


def positive_rate(path: str | os.PathLike[str], value: str | None, field: str) -> float:
    """Parse a sampling rate (Hz) from header text; it must be a finite number > 0."""
    if value is None or not value.strip():
        raise FileReadError(path, f"header has no {field} value (sampling rate in Hz)")
    try:
        rate = float(value.strip())
    except ValueError:
        rate = float("nan")
    if not (np.isfinite(rate) and rate > 0):
        raise FileReadError(path, f"{field} must be a number > 0 Hz, got {value.strip()!r}")
    return rate


def length_units(path: str | os.PathLike[str], unit: str, where: str) -> tuple[str, float]:
    """Map a declared length unit to ``("mm" | "m", factor)``, warning when converting.

    Units other than millimetres and metres (cm, dm, inches, feet) are converted to
    millimetres; the factor multiplies the file's values.
    """
    key = unit.strip().lower()
    if key not in _UNITS:
        raise FileReadError(
            path, f"unknown length unit {unit.strip()!r} in {where} (expected mm or m)"
        )
    kept, factor = _UNITS[key]
    if factor != 1.0:
        warn(path, f"coordinates in {unit.strip()!r} converted to mm (x {factor:g})")
    return kept, factor


def coordinates(values: np.ndarray, columns: Sequence[tuple[int, int, int]]) -> np.ndarray:
    """Gather (x, y, z) columns per marker into (frames, markers, 3).

    A sample with any coordinate missing is missing as a whole (all three NaN).
    """
    index = np.asarray(columns, dtype=np.intp).reshape(-1, 3)
    data = values[:, index]  # (frames, markers, 3), a copy
    data[np.isnan(data).any(axis=-1)] = np.nan
    return data


def frame_numbers(
    path: str | os.PathLike[str], frames: np.ndarray, first_line: int, label: str
) -> int:
    """Check a frame-number column; return the first frame number (int).

    Empty or fractional frame numbers are an error; numbers that do not step by one give
    a warning (times are still computed as ``i / rate``).
    """
    bad = np.flatnonzero(~np.isfinite(frames) | (frames != np.round(frames)))
    if bad.size:
        i = int(bad[0])
        what = "empty cell" if np.isnan(frames[i]) else f"{frames[i]:g}"
        raise FileReadError(
            path, f"line {first_line + i}, column {label!r}: {what}, expected a whole frame number"
        )
    if frames.size > 1:
        jumps = np.flatnonzero(np.diff(frames) != 1)
        if jumps.size:
            i = int(jumps[0])
            warn(
                path,
                f"{label} numbers do not step by 1 ({int(frames[i])} then {int(frames[i + 1])} "
                f"at line {first_line + i + 1}, {jumps.size} such jump(s)); times assume a "
                "constant rate",
            )
    return int(frames[0])


def check_time_column(
    path: str | os.PathLike[str], times: np.ndarray, rate: float, field: str
) -> None:
    """Warn when a time column's mean step disagrees with the header's rate (rtol 1e-3)."""
    finite = times[np.isfinite(times)]
    if finite.size < 2 or np.isnan(times).any():
        return
    step = (times[-1] - times[0]) / (times.size - 1)
    if not np.isclose(step, 1.0 / rate, rtol=1e-3, atol=0.0):
        implied = 1.0 / step if step > 0 else float("nan")
        warn(
            path,
            f"the Time column advances {step:.6g} s per row ({implied:.6g} Hz) but {field} "
            f"says {rate:g} Hz; using {rate:g} Hz",
        )


def check_unique(path: str | os.PathLike[str], names: Sequence[str]) -> None:
    """Refuse empty or duplicate marker names."""
    if any(not n.strip() for n in names):
        raise FileReadError(path, "empty marker name in the header")
    dups = sorted(n for n, count in Counter(names).items() if count > 1)
    if dups:
        raise FileReadError(path, f"duplicate marker names: {', '.join(dups)}")


def warn_empty_markers(
    path: str | os.PathLike[str], data: np.ndarray, names: Sequence[str]
) -> list[str]:
    """Warn once, listing the markers that have no sample at all; return their names."""
    empty = [names[k] for k in np.flatnonzero(np.isnan(data).all(axis=(0, 2))).tolist()]
    if empty:
        warn(
            path,
            f"{len(empty)} marker(s) have no data in the whole trial (kept as all-NaN): "
            f"{', '.join(empty)}",
        )
    return empty


def warn(path: str | os.PathLike[str], message: str) -> None:
    """Issue a KinelabWarning about a file, naming it first."""
    warnings.warn(f"{os.fspath(path)!r}: {message}", KinelabWarning, stacklevel=_caller_level())


def _caller_level() -> int:
    """Stack level of the first frame outside kinelab, so a warning points at user code."""
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    frame = sys._getframe(1)  # the caller of warnings.warn, i.e. warn()
    level = 1
    while frame.f_back is not None and frame.f_code.co_filename.startswith(package):
        frame = frame.f_back
        level += 1
    return level


def describe_axes(name: str, found: Sequence[str]) -> str:
    """Message for a marker whose X/Y/Z columns are incomplete."""
    missing = [a for a in "XYZ" if a not in found]
    if not found:
        return f"marker {name!r} has no X, Y, Z columns"
    return f"marker {name!r} has {', '.join(found)} but no {', '.join(missing)} column"


def check_trailing_text(path: str | os.PathLike[str], cursor: LineCursor, sep: str) -> None:
    """Refuse non-blank text after the data block (data resumed after a blank line)."""
    while (line := cursor.next()) is not None:
        if not is_blank(line, sep):
            raise FileReadError(
                path,
                f"unexpected text after a blank line at line {cursor.line_no} "
                f"({line[:40]!r}); the data must be one block of rows",
            )


def strip_trailing(values: Sequence[str]) -> list[str]:
    """Drop the empty fields at the end of a split line (trailing separators)."""
    out = list(values)
    while out and not out[-1]:
        out.pop()
    return out


def is_number(text: str) -> bool:
    """Whether ``text`` parses as a float."""
    try:
        float(text)
    except ValueError:
        return False
    return True

"""Reader of Vicon Nexus CSV exports (the ``Trajectories`` section), ``.csv`` files.

A Nexus export holds one or more sections (``Devices``, ``Trajectories``, ...), each made of
a title line, a rate line, a name row, a ``Frame,Sub Frame,...`` row, a units row and data
rows, and ended by a blank line. In the Trajectories section the name row gives each
``Subject:Marker`` label once, above the first of its X, Y, Z columns.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import xarray as xr

from kinelab.errors import FileReadError
from kinelab.io import _text
from kinelab.io.registry import register_reader
from kinelab.model.positions import make_positions

__all__ = ["read_vicon_csv"]

_SEP = ","
_SECTION = re.compile(r"^Trajectories[ \t,]*$", re.MULTILINE)
_SECTION_TITLES = (b"Trajectories", b"Devices", b"Joints", b"Segments", b"Model Outputs")


def _sniff(head: bytes) -> bool:
    lines = head.removeprefix(b"\xef\xbb\xbf").splitlines()
    if len(lines) < 2 or lines[0].rstrip(b", \t") not in _SECTION_TITLES:
        return False
    try:
        float(lines[1].split(b",")[0])
    except ValueError:
        return False
    return True


@register_reader(
    "vicon_csv",
    (".csv",),
    sniff=_sniff,
    description="Vicon Nexus CSV export, Trajectories section (.csv, mm)",
)
def read_vicon_csv(path: str | os.PathLike[str], /, *, strip_subject: bool = True) -> xr.Dataset:
    r"""Read the Trajectories section of a Vicon Nexus CSV export into a position dataset.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.csv`` file (opened for reading only). UTF-8 (with or without BOM), else
        cp1252/latin-1 text. Other sections (``Devices`` ...) before or after are skipped.
    strip_subject : bool, default True
        When every label carries the same subject prefix (``"ADL001:RSHO1"``), drop it
        (``"RSHO1"``). Labels of several subjects always keep their prefixes.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` in the file's units (mm or m; cm and other units
        are converted to mm), frame *i* at ``i / rate`` seconds, with attrs ``rate`` (Hz,
        from the line under ``Trajectories``), ``units``, ``source``, ``format="vicon_csv"``,
        ``first_frame`` (first number of the ``Frame`` column) and ``subjects`` (list of
        str: the ``Subject:`` prefixes found in the labels, in order, possibly empty).

    Raises
    ------
    kinelab.FileReadError
        For a file without a Trajectories section (e.g. an export of angles), binary or
        truncated files, a rate <= 0, a marker lacking one of X/Y/Z, non-numeric cells
        (the message names line and column), or no data rows.

    Warns
    -----
    kinelab.KinelabWarning
        Once, listing the markers whose columns are empty for the whole trial (they are
        kept, all NaN); also when frame numbers skip or units are converted.

    Notes
    -----
    Empty cells are missing samples (NaN); a sample with any coordinate missing is missing
    as a whole. Subject prefixes are handled as by the C3D reader.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> text = ("Trajectories\n100\n,,Sub:RFTP,,,Sub:RTHUM,,\n"
    ...         "Frame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n"
    ...         "5,0,1.5,2,3,,,\n6,0,1.6,2,3,,,\n")
    >>> import warnings
    >>> with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")  # RTHUM is empty: a KinelabWarning says so
    ...     path = pathlib.Path(tmp, "trial.csv")
    ...     _ = path.write_text(text)
    ...     ds = read_vicon_csv(path)
    >>> list(ds.marker.values), ds.attrs["subjects"], ds.attrs["first_frame"]
    (['RFTP', 'RTHUM'], ['Sub'], 5)
    >>> ds.position.values[1]
    array([[1.6, 2. , 3. ],
           [nan, nan, nan]])
    """
    path = Path(path)
    with _text.reading(path):
        return _read(path, strip_subject=bool(strip_subject))


def _read(path: Path, *, strip_subject: bool) -> xr.Dataset:
    source = _text.read_text(path)
    text = source.text
    match = _SECTION.search(text)
    if match is None:
        first = text.split("\n", 1)[0]
        if len(first) > 40:
            first = first[:37] + "..."
        raise FileReadError(
            path,
            f"no 'Trajectories' section: not a Vicon Nexus trajectories export "
            f"(first line: {first!r})",
        )
    cursor = _text.LineCursor(text)
    cursor.pos = match.end() + 1
    cursor.line_no = text.count("\n", 0, match.start()) + 1

    def header_line(what: str) -> str:
        line = cursor.next()
        if line is None or _text.is_blank(line, _SEP):
            raise FileReadError(
                path,
                f"the Trajectories section ends after line {cursor.line_no} without {what} "
                "(file truncated in the header?)",
            )
        return line

    rate_text = header_line("its rate line").split(_SEP)[0]
    rate = _text.positive_rate(path, rate_text, "the Trajectories rate")
    names_row = [f.strip() for f in header_line("its marker-name row").split(_SEP)]
    axis_line = header_line("its 'Frame,Sub Frame,X,Y,Z,...' row")
    axis_no = cursor.line_no
    axis_row = _text.strip_trailing([f.strip() for f in axis_line.split(_SEP)])
    if axis_row[:2] != ["Frame", "Sub Frame"]:
        raise FileReadError(
            path,
            f"line {axis_no} should start with 'Frame,Sub Frame,X,Y,Z', got {axis_line[:40]!r}",
        )
    names, columns, labels = _layout(path, names_row, axis_row, axis_no)

    units, factor = "mm", 1.0
    units_line = cursor.peek()
    if units_line is not None and not _text.is_blank(units_line, _SEP):
        units_row = [f.strip() for f in units_line.split(_SEP)]
        if not units_row[0] and not _text.is_number(next((u for u in units_row if u), "0")):
            cursor.next()
            declared = sorted({units_row[c] for col in columns for c in col if c < len(units_row)})
            declared = [u for u in declared if u]
            if len(declared) > 1:
                raise FileReadError(
                    path, f"line {cursor.line_no}: mixed units {', '.join(declared)}"
                )
            if declared:
                units, factor = _text.length_units(
                    path, declared[0], f"the units row (line {cursor.line_no})"
                )

    block = _text.take_block(cursor, _SEP) if _starts_data(cursor) else None
    if block is None or block.n_lines == 0:
        raise FileReadError(path, "no data rows in the Trajectories section")
    _check_section_end(path, cursor)
    values = _text.parse_numeric_block(path, block, _SEP, labels)
    first_frame = _text.frame_numbers(path, values[:, 0], block.first_line, "Frame")

    data = _text.coordinates(values, columns)
    if factor != 1.0:
        data *= factor
    names, subjects = _strip_subject(names, strip_subject)
    _text.check_unique(path, names)
    _text.warn_empty_markers(path, data, names)
    attrs: dict[str, object] = {"first_frame": first_frame, "subjects": subjects}
    return make_positions(
        data, names, rate, units=units, source=path.name, format="vicon_csv", attrs=attrs
    )


def _check_section_end(path: Path, cursor: _text.LineCursor) -> None:
    """After the blank line that ends the section, only another section may follow."""
    while (line := cursor.peek()) is not None and _text.is_blank(line, _SEP):
        cursor.next()
    if line is not None and _text.is_number(line.split(_SEP, 1)[0].strip()):
        raise FileReadError(
            path,
            f"data rows resume after a blank line at line {cursor.line_no + 1}; the "
            "Trajectories section must be one block of rows",
        )


def _starts_data(cursor: _text.LineCursor) -> bool:
    """Whether the section continues (a blank line right after the header ends it)."""
    line = cursor.peek()
    return line is not None and not _text.is_blank(line, _SEP)


def _layout(
    path: Path, names_row: list[str], axis_row: list[str], axis_no: int
) -> tuple[list[str], list[tuple[int, int, int]], list[str]]:
    """Marker names, their (X, Y, Z) column indices and a label for every column."""
    width = len(axis_row)
    starts = [j for j in range(2, len(names_row)) if names_row[j]]
    if not starts:
        raise FileReadError(
            path, f"line {axis_no - 1}: no marker names in the Trajectories section"
        )
    if starts[0] > 2 and any(axis_row[2 : starts[0]]):
        raise FileReadError(path, f"line {axis_no}: column 3 has no marker name above it")
    labels = ["Frame", "Sub Frame"] + [f"#{j + 1}" for j in range(2, width)]
    names: list[str] = []
    columns: list[tuple[int, int, int]] = []
    for k, start in enumerate(starts):
        stop = starts[k + 1] if k + 1 < len(starts) else max(width, start + 1)
        name = names_row[start]
        axes: dict[str, int] = {}
        for j in range(start, min(stop, width)):
            if axis_row[j] in ("X", "Y", "Z") and axis_row[j] not in axes:
                axes[axis_row[j]] = j
                labels[j] = f"{name} {axis_row[j]}"
        if sorted(axes) != ["X", "Y", "Z"]:
            raise FileReadError(path, _text.describe_axes(name, sorted(axes)))
        names.append(name)
        columns.append((axes["X"], axes["Y"], axes["Z"]))
    return names, columns, labels


def _strip_subject(names: list[str], strip: bool) -> tuple[list[str], list[str]]:
    """Subjects in order of appearance; drop the prefix when all labels share one."""
    prefixes = [n.split(":", 1)[0].strip() if ":" in n else None for n in names]
    subjects = list(dict.fromkeys(p for p in prefixes if p))
    if strip and len(subjects) == 1 and all(p == subjects[0] for p in prefixes):
        stripped = [n.split(":", 1)[1].strip() for n in names]
        if all(stripped) and len(set(stripped)) == len(stripped):
            return stripped, subjects
    return names, subjects

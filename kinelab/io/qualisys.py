"""Reader of Qualisys Track Manager (QTM) 3-D exports, tab-separated ``.tsv`` files.

A QTM 3-D export starts with ``KEY<TAB>value...`` header lines (``NO_OF_FRAMES``,
``NO_OF_CAMERAS``, ``NO_OF_MARKERS``, ``FREQUENCY``, ``NO_OF_ANALOG``,
``ANALOG_FREQUENCY``, ``DESCRIPTION``, ``TIME_STAMP``, ``DATA_INCLUDED``, ``MARKER_NAMES``,
maybe ``TRAJECTORY_TYPES``), then optionally a column-header row
(``Frame<TAB>Time<TAB>Shoulder X<TAB>Shoulder Y<TAB>...``), then one row per frame.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import xarray as xr

from kinelab.errors import FileReadError
from kinelab.io import _text
from kinelab.io.registry import register_reader
from kinelab.model.positions import make_positions

__all__ = ["read_qualisys"]

_SEP = "\t"
_KEY = re.compile(r"^[A-Z][A-Z0-9_]*$")
_COORD = re.compile(r"^(.*\S)\s+([XYZ])$")
_SNIFF = re.compile(rb"^(?:\xef\xbb\xbf)?(?:NO_OF_FRAMES|NO_OF_CAMERAS|NO_OF_MARKERS|FREQUENCY)\t")


def _sniff(head: bytes) -> bool:
    return _SNIFF.match(head) is not None


@register_reader(
    "qualisys",
    (".tsv",),
    sniff=_sniff,
    description="Qualisys Track Manager 3-D export (.tsv, mm)",
)
def read_qualisys(path: str | os.PathLike[str], /, *, zeros_are_missing: bool = True) -> xr.Dataset:
    r"""Read a Qualisys (QTM) 3-D TSV export into a position dataset.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.tsv`` file (opened for reading only). UTF-8, else cp1252/latin-1 text.
    zeros_are_missing : bool, default True
        Treat a sample whose three coordinates are exactly 0 mm as missing (NaN): older
        QTM versions export gaps that way.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` in mm, frame *i* at ``i / FREQUENCY`` seconds, with
        attrs ``rate`` (Hz, from ``FREQUENCY``), ``units="mm"``, ``source``,
        ``format="qualisys"``, ``first_frame`` (the first number of the ``Frame`` column,
        or 1 when the export has no Frame column) and ``time_stamp`` when the header has one.

    Raises
    ------
    kinelab.FileReadError
        For binary or truncated files, a header without ``FREQUENCY`` or ``MARKER_NAMES``,
        a rate <= 0, incomplete X/Y/Z columns, non-numeric cells (the message names line and
        column), or no data rows.

    Warns
    -----
    kinelab.KinelabWarning
        When ``NO_OF_FRAMES`` disagrees with the number of data rows (the rows are kept),
        when frame numbers skip, when the Time column disagrees with ``FREQUENCY``, or when
        some markers have no sample at all.

    Notes
    -----
    QTM exports positions in millimetres. Samples with any coordinate missing are missing
    as a whole. Marker names come from ``MARKER_NAMES``; when a column-header row is
    present, each marker's columns are found by their ``<name> X/Y/Z`` labels.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> text = ("NO_OF_FRAMES\t2\nNO_OF_CAMERAS\t4\nNO_OF_MARKERS\t1\nFREQUENCY\t100\n"
    ...         "NO_OF_ANALOG\t0\nANALOG_FREQUENCY\t0\nDESCRIPTION\t--\n"
    ...         "TIME_STAMP\t2024-01-01, 10:00:00\nDATA_INCLUDED\t3D\nMARKER_NAMES\tHand\n"
    ...         "Frame\tTime\tHand X\tHand Y\tHand Z\n"
    ...         "7\t0.06000\t10.5\t20.0\t30.0\n8\t0.07000\t0.000\t0.000\t0.000\n")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp, "trial.tsv")
    ...     _ = path.write_text(text)
    ...     ds = read_qualisys(path)
    >>> ds.sizes["time"], list(ds.marker.values), ds.attrs["rate"], ds.attrs["first_frame"]
    (2, ['Hand'], 100.0, 7)
    >>> ds.position.values[:, 0]  # the all-zero sample is missing
    array([[10.5, 20. , 30. ],
           [ nan,  nan,  nan]])
    """
    path = Path(path)
    with _text.reading(path):
        return _read(path, zeros_are_missing=bool(zeros_are_missing))


def _read(path: Path, *, zeros_are_missing: bool) -> xr.Dataset:
    source = _text.read_text(path)
    cursor = _text.LineCursor(source.text)
    header = _read_header(path, cursor)
    ended = cursor.at_end()

    def required(key: str) -> list[str]:
        if key not in header:
            where = " (the file ends inside the header)" if ended else ""
            raise FileReadError(path, f"header has no {key} line{where}")
        return header[key]

    rate = _text.positive_rate(path, next(iter(required("FREQUENCY")), None), "FREQUENCY")
    names = _text.strip_trailing(required("MARKER_NAMES"))
    if not names:
        raise FileReadError(path, "MARKER_NAMES lists no markers")
    _text.check_unique(path, names)
    if "NO_OF_MARKERS" in header:
        declared = _as_int(header["NO_OF_MARKERS"])
        if declared != len(names):
            raise FileReadError(
                path,
                f"header NO_OF_MARKERS = {_first(header['NO_OF_MARKERS'])!r} but MARKER_NAMES "
                f"lists {len(names)} names",
            )
    included = _first(header.get("DATA_INCLUDED", ["3D"])).upper()
    if included and included != "3D":
        raise FileReadError(
            path, f"DATA_INCLUDED is {included!r}: only 3-D marker exports (3D) can be read"
        )

    while (line := cursor.peek()) is not None and _text.is_blank(line, _SEP):
        cursor.next()
    line = cursor.peek()
    if line is None:
        raise FileReadError(path, "no data rows after the header (file truncated?)")
    first_cell = line.split(_SEP, 1)[0].strip()
    if first_cell and not _text.is_number(first_cell):
        cursor.next()
        labels, columns, frame_col, time_col = _layout_from_labels(
            path, line.split(_SEP), names, cursor.line_no
        )
    else:
        labels, columns, frame_col, time_col = _layout_from_count(len(line.split(_SEP)), names)

    block = _text.take_block(cursor, _SEP)
    if block.n_lines == 0:
        raise FileReadError(path, "no data rows after the header (file truncated?)")
    _text.check_trailing_text(path, cursor, _SEP)
    values = _text.parse_numeric_block(path, block, _SEP, labels)

    first_frame = 1
    if frame_col is not None:
        first_frame = _text.frame_numbers(path, values[:, frame_col], block.first_line, "Frame")
    if time_col is not None:
        _text.check_time_column(path, values[:, time_col], rate, "FREQUENCY")
    n_frames = values.shape[0]
    if "NO_OF_FRAMES" in header and _as_int(header["NO_OF_FRAMES"]) != n_frames:
        span = (
            f", frames {first_frame}-{first_frame + n_frames - 1}" if frame_col is not None else ""
        )
        _text.warn(
            path,
            f"header NO_OF_FRAMES = {_first(header['NO_OF_FRAMES'])!r} but the file has "
            f"{n_frames} data rows{span}; using the rows",
        )

    data = _text.coordinates(values, columns)
    if zeros_are_missing:
        data[(data == 0.0).all(axis=-1)] = np.nan
    _text.warn_empty_markers(path, data, names)
    attrs: dict[str, object] = {"first_frame": first_frame}
    if header.get("TIME_STAMP"):
        attrs["time_stamp"] = " ".join(_text.strip_trailing(header["TIME_STAMP"]))
    return make_positions(
        data, names, rate, units="mm", source=path.name, format="qualisys", attrs=attrs
    )


def _read_header(path: Path, cursor: _text.LineCursor) -> dict[str, list[str]]:
    """Consume the ``KEY<TAB>values`` lines; the first occurrence of a key wins."""
    header: dict[str, list[str]] = {}
    while (line := cursor.peek()) is not None:
        if _text.is_blank(line, _SEP):
            cursor.next()
            continue
        fields = line.split(_SEP)
        key = fields[0].strip()
        if not _KEY.match(key):
            break
        cursor.next()
        header.setdefault(key, [f.strip() for f in fields[1:]])
    if not header:
        first = _excerpt(cursor)
        raise FileReadError(
            path,
            f"not a Qualisys TSV export: no NO_OF_FRAMES/FREQUENCY/MARKER_NAMES header lines "
            f"(first line: {first!r})",
        )
    return header


def _excerpt(cursor: _text.LineCursor) -> str:
    """The next line, shortened for a message."""
    line = cursor.peek() or ""
    return line if len(line) <= 40 else line[:37] + "..."


def _layout_from_labels(
    path: Path, fields: list[str], names: list[str], line_no: int
) -> tuple[list[str], list[tuple[int, int, int]], int | None, int | None]:
    """Map each marker to its X/Y/Z columns using the column-header row."""
    labels = _text.strip_trailing([f.strip() for f in fields])
    known = set(names)
    found: dict[str, dict[str, int]] = {}
    frame_col = time_col = None
    for j, label in enumerate(labels):
        match = _COORD.match(label)
        if match is None:
            if label == "Frame" and frame_col is None:
                frame_col = j
            elif label == "Time" and time_col is None:
                time_col = j
            continue
        name, axis = match.group(1), match.group(2)
        if name not in known:
            raise FileReadError(
                path,
                f"line {line_no}, column {j + 1} {label!r}: no marker {name!r} in MARKER_NAMES",
            )
        axes = found.setdefault(name, {})
        if axis in axes:
            raise FileReadError(path, f"line {line_no}: two {label!r} columns")
        axes[axis] = j
    columns = []
    for name in names:
        axes = found.get(name, {})
        if sorted(axes) != ["X", "Y", "Z"]:
            raise FileReadError(path, _text.describe_axes(name, sorted(axes)))
        columns.append((axes["X"], axes["Y"], axes["Z"]))
    return labels, columns, frame_col, time_col


def _layout_from_count(
    n_fields: int, names: list[str]
) -> tuple[list[str], list[tuple[int, int, int]], int | None, int | None]:
    """Layout of an export without column-header row: ``[Frame, Time,] X, Y, Z, ...``."""
    with_frame = n_fields >= 3 * len(names) + 2
    lead = ["Frame", "Time"] if with_frame else []
    labels = lead + [f"{name} {axis}" for name in names for axis in "XYZ"]
    start = len(lead)
    columns = [(start + 3 * k, start + 3 * k + 1, start + 3 * k + 2) for k in range(len(names))]
    return labels, columns, (0 if with_frame else None), (1 if with_frame else None)


def _first(values: list[str]) -> str:
    return values[0] if values else ""


def _as_int(values: list[str]) -> int | None:
    try:
        return int(_first(values))
    except ValueError:
        return None

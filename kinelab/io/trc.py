"""Reader of TRC marker files (OpenSim / Motion Analysis track row column), ``.trc``.

Layout::

    PathFileType  4  (X/Y/Z)  trial.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame ...
    100       100         93         51          mm     100           1                  ...
    Frame#  Time  M1              M2 ...
                  X1  Y1  Z1      X2  Y2  Z2 ...
    (optional blank line)
    1       0.00  ...

Columns are tab-separated in the standard; some writers use commas, which is detected from
the header line.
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

__all__ = ["read_trc"]

_AXIS_LABEL = re.compile(r"^([XYZ])\d*$", re.IGNORECASE)


def _sniff(head: bytes) -> bool:
    return head.removeprefix(b"\xef\xbb\xbf").startswith(b"PathFileType")


@register_reader(
    "trc",
    (".trc",),
    sniff=_sniff,
    description="TRC marker file (OpenSim), tab- or comma-separated (.trc, mm or m)",
)
def read_trc(path: str | os.PathLike[str], /) -> xr.Dataset:
    r"""Read a TRC marker file into a position dataset.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.trc`` file (opened for reading only), tab- or comma-separated; UTF-8, else
        cp1252/latin-1 text.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` in the file's ``Units`` (mm or m; cm, dm, inches
        and feet are converted to mm with a warning), frame *i* at ``i / DataRate``
        seconds, with attrs ``rate`` (Hz, from ``DataRate``), ``units``, ``source``,
        ``format="trc"`` and ``first_frame`` (the first ``Frame#`` number).

    Raises
    ------
    kinelab.FileReadError
        For a file that does not start with ``PathFileType``, binary or truncated files, a
        header without ``DataRate`` or ``Units``, a rate <= 0, ``NumMarkers`` disagreeing
        with the marker names, a marker lacking one of X/Y/Z, non-numeric cells (the
        message names line and column), or no data rows.

    Warns
    -----
    kinelab.KinelabWarning
        When ``NumFrames`` disagrees with the number of data rows (the rows are kept), when
        the Time column disagrees with ``DataRate``, when frame numbers skip, when units are
        converted, or when some markers have no sample at all.

    Notes
    -----
    Empty cells and ``NaN`` are missing samples; a sample with any coordinate missing is
    missing as a whole. Each marker's columns are found from the ``X1 Y1 Z1`` line, between
    its name and the next one.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> rows = ["PathFileType\t4\t(X/Y/Z)\ttrial.trc",
    ...         "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate"
    ...         "\tOrigDataStartFrame\tOrigNumFrames",
    ...         "50\t50\t2\t1\tmm\t50\t1\t2",
    ...         "Frame#\tTime\tRFTP\t\t", "\t\tX1\tY1\tZ1", "",
    ...         "1\t0.00\t1.5\t2.0\t3.0", "2\t0.02\t1.6\t2.0\t3.0"]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp, "trial.trc")
    ...     _ = path.write_text("\n".join(rows) + "\n")
    ...     ds = read_trc(path)
    >>> ds.attrs["rate"], ds.attrs["units"], ds.sizes["time"], list(ds.marker.values)
    (50.0, 'mm', 2, ['RFTP'])
    >>> ds.position.values[1, 0]
    array([1.6, 2. , 3. ])
    """
    path = Path(path)
    with _text.reading(path):
        return _read(path)


def _read(path: Path) -> xr.Dataset:
    source = _text.read_text(path)
    cursor = _text.LineCursor(source.text)
    first = cursor.next() or ""
    if not first.startswith("PathFileType"):
        excerpt = first if len(first) <= 40 else first[:37] + "..."
        raise FileReadError(
            path, f"not a TRC file: the first line does not start with 'PathFileType' ({excerpt!r})"
        )

    def header_line(what: str) -> str:
        line = cursor.next()
        if line is None or not line.strip():
            raise FileReadError(
                path, f"the file ends inside the header: no {what} (line {cursor.line_no + 1})"
            )
        return line

    keys_line = header_line("'DataRate CameraRate NumFrames ...' line")
    sep = "\t" if "\t" in keys_line else "," if "," in keys_line else None
    if sep is None:
        raise FileReadError(
            path, "line 2: cannot tell the column separator (expected tabs or commas)"
        )
    keys = [k.strip() for k in keys_line.split(sep)]
    if "DataRate" not in keys:
        raise FileReadError(path, "header has no DataRate field (line 2)")
    values_line = header_line("line of header values under DataRate ...")
    header = {k: v.strip() for k, v in zip(keys, values_line.split(sep), strict=False) if k}
    rate = _text.positive_rate(path, header.get("DataRate"), "DataRate")
    if "Units" not in keys:
        raise FileReadError(path, "header has no Units field (line 2)")
    if not header.get("Units"):
        raise FileReadError(path, "header has no Units value (line 3)")
    units, factor = _text.length_units(path, header["Units"], "the Units field")

    names_line = header_line("'Frame# Time <marker names>' line")
    names_row = [f.strip() for f in names_line.split(sep)]
    if len(names_row) < 2 or names_row[0].lower() != "frame#" or names_row[1].lower() != "time":
        raise FileReadError(
            path,
            f"line {cursor.line_no} should start with 'Frame#' and 'Time', got {names_line[:40]!r}",
        )
    axis_line = header_line("'X1 Y1 Z1 ...' line")
    axis_row = _text.strip_trailing([f.strip() for f in axis_line.split(sep)])
    names, columns, labels = _layout(path, names_row, axis_row, cursor.line_no)
    _text.check_unique(path, names)
    if "NumMarkers" in header and header["NumMarkers"]:
        if _as_int(header["NumMarkers"]) != len(names):
            raise FileReadError(
                path,
                f"header NumMarkers = {header['NumMarkers']!r} but line 4 names "
                f"{len(names)} markers",
            )

    block = _text.take_block(cursor, sep)
    if block.n_lines == 0:
        raise FileReadError(path, "no data rows after the header (file truncated?)")
    _text.check_trailing_text(path, cursor, sep)
    values = _text.parse_numeric_block(path, block, sep, labels)
    first_frame = _text.frame_numbers(path, values[:, 0], block.first_line, "Frame#")
    _text.check_time_column(path, values[:, 1], rate, "DataRate")
    n_frames = values.shape[0]
    declared = header.get("NumFrames")
    if declared and _as_int(declared) != n_frames:
        _text.warn(
            path,
            f"header NumFrames = {declared!r} but the file has {n_frames} data rows; "
            "using the rows",
        )

    data = _text.coordinates(values, columns)
    if factor != 1.0:
        data *= factor
    _text.warn_empty_markers(path, data, names)
    return make_positions(
        data,
        names,
        rate,
        units=units,
        source=path.name,
        format="trc",
        attrs={"first_frame": first_frame},
    )


def _layout(
    path: Path, names_row: list[str], axis_row: list[str], axis_no: int
) -> tuple[list[str], list[tuple[int, int, int]], list[str]]:
    """Marker names, their (X, Y, Z) column indices and a label for every column."""
    starts = [j for j in range(2, len(names_row)) if names_row[j]]
    if not starts:
        raise FileReadError(path, f"line {axis_no - 1}: no marker names")
    width = max(len(axis_row), 2)
    if any(axis_row[2 : starts[0]]):
        raise FileReadError(path, f"line {axis_no}: column 3 has no marker name above it")
    labels = ["Frame#", "Time"] + [f"#{j + 1}" for j in range(2, width)]
    names: list[str] = []
    columns: list[tuple[int, int, int]] = []
    for k, start in enumerate(starts):
        stop = starts[k + 1] if k + 1 < len(starts) else width
        name = names_row[start]
        axes: dict[str, int] = {}
        for j in range(start, min(stop, width)):
            match = _AXIS_LABEL.match(axis_row[j])
            if match is not None and match.group(1).upper() not in axes:
                axes[match.group(1).upper()] = j
                labels[j] = f"{name} {match.group(1).upper()}"
        if sorted(axes) != ["X", "Y", "Z"]:
            raise FileReadError(path, _text.describe_axes(name, sorted(axes)))
        names.append(name)
        columns.append((axes["X"], axes["Y"], axes["Z"]))
    return names, columns, labels


def _as_int(text: str) -> int | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return int(value) if value.is_integer() else None

"""The one C3D parser (header, parameter section, data layout) and the fast point decoder.

Everything kinelab reads from a C3D file goes through here: :func:`kinelab.io.c3d.reader.read_c3d`
uses it for both of its engines (this module's vectorised decoder, or ezc3d's full read).
The header and the parameter section are parsed in pure Python; the 3D point block is
decoded with numpy, a few megabytes at a time, without any per-frame Python loop. Every
size a file claims (parameter records, point and frame counts, data start) is checked
against the file size *before* anything is read or allocated, so a truncated or corrupt
file raises :class:`kinelab.errors.FileReadError` quickly and with bounded memory.

Public functions
----------------
- :func:`read_c3d_header` -- the 512-byte header, decoded for the file's processor type.
- :func:`read_c3d_parameters` -- the parameter section as ``{group: {parameter: value}}``.
- :func:`open_c3d` -- header and parameter section together, with what the walk noticed.
- :func:`point_layout` -- where the 3D point block is, how it is stored, how many frames.
- :func:`decode` -- the frames of a checked layout, vectorised.
- :func:`decode_points` -- positions (NaN where invalid) and residuals of every frame.
- :func:`read_c3d_points` -- all of the above plus labels, rate and units in one call.
- :func:`point_labels` -- ``POINT:LABELS`` + ``LABELS2`` + ... cut to the points stored.

Notes
-----
Layout followed (Motion Lab Systems, *The C3D File Format User Guide*, c3d.org):

- The file is made of 512-byte blocks. Header (block 1), 16-bit words: 1 = parameter
  block number (byte 1) and key 0x50 (byte 2); 2 = number of 3D points; 3 = analog
  measurements per 3D frame (all channels); 4-5 = first and last frame numbers; 6 = max
  interpolation gap; 7-8 = POINT:SCALE (float); 9 = first block of the data section;
  10 = analog samples per channel per 3D frame; 11-12 = frame rate (float).
- The parameter section starts with 4 bytes: two ignored bytes, the number of parameter
  blocks, and the processor type 83 + n: 84 Intel (little-endian IEEE), 85 DEC
  (little-endian integers, VAX F-floats), 86 MIPS/SGI (big-endian IEEE). Records follow:
  signed name length (negative = locked, 0 = end), signed id (negative = group, positive =
  parameter of group ``id``), name, 16-bit offset from that word to the next record
  (0 = last record); groups then hold a description, parameters a type (-1 char, 1 byte,
  2 int16, 4 float), a dimension count, the dimensions (first index fastest), the data and
  a description (a length byte, 0-127, then the text).
- VAX F-floats are IEEE single floats with their two 16-bit words swapped and an exponent
  larger by 2: value = IEEE(swapped words) / 4, done exactly by subtracting 2 from the
  exponent field; exponent 0 means 0.
- Data section: one record per frame, ``4 * points`` point values then the analog
  samples, int16 when POINT:SCALE > 0 (coordinates x POINT:SCALE) or float32 when
  POINT:SCALE < 0 (coordinates stored as they are). The 4th value of each point is the
  residual/camera word: read as a signed integer (a float is truncated to one), a negative
  value marks an invalid point; otherwise the low byte x abs(POINT:SCALE) is the residual
  and the high byte the camera mask.
- The header and POINT:FRAMES hold 16-bit frame counts, so files of more than 65 535 frames
  carry the count in ``POINT:LONG_FRAMES`` and/or ``TRIAL:ACTUAL_START_FIELD`` /
  ``ACTUAL_END_FIELD`` (two 16-bit words each, low word first); see
  :func:`point_layout` for how the count is chosen.

The parameter section is walked strictly: the records must chain exactly (each offset
points to the byte after the record's description), group ids are non-zero, descriptions
at most 127 characters. Damage anywhere in it is reported rather than skipped, so the
values read are the ones the file's writer stored.

Conventions of ezc3d 1.7.2 followed so that positions are identical: POINT:SCALE is taken
from the parameter section, and a point is invalid (NaN) when the sign bit of its 4th
value is set.
"""

from __future__ import annotations

import os
import struct
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np

from kinelab.errors import FileReadError, KinelabWarning

__all__ = [
    "read_c3d_header",
    "read_c3d_parameters",
    "open_c3d",
    "point_layout",
    "parameter_counts",
    "point_rate",
    "get_parameter",
    "rate_ratio",
    "parameter_word",
    "first_frame",
    "decode",
    "decode_points",
    "read_c3d_points",
    "point_labels",
    "C3DFile",
    "PointLayout",
    "C3DPoints",
    "UnsupportedLayout",
]

BLOCK = 512
_KEY = 0x50
PROCESSORS = {84: "intel", 85: "dec", 86: "mips"}
_PROCESSOR_NAMES = {"intel": "Intel", "dec": "DEC", "mips": "MIPS (SGI, big-endian)"}
_UINT16_MAX = 65535
# Largest parameter section a C3D file can declare (the block count is one byte).
_MAX_PARAMETER_BYTES = 255 * BLOCK
# Raw bytes decoded per chunk of frames in decode_points (bounds temporary memory).
_CHUNK_BYTES = 8 * 1024 * 1024

PathLike = str | os.PathLike[str]


class UnsupportedLayout(FileReadError):
    """The header and the parameters describe different frame records.

    The fast decoder takes the record layout (points and analog values per frame) from the
    header; it does not guess when the parameters (``POINT:USED``, ``ANALOG:USED`` x analog
    samples per frame) say otherwise. ``point_layout(..., counts="parameters")`` follows
    the parameters instead, as ezc3d does.
    """


# --------------------------------------------------------------------------- low level


def _int_dtype(processor: str, size: int, signed: bool = True) -> np.dtype:
    order = ">" if processor == "mips" else "<"
    return np.dtype(f"{order}{'i' if signed else 'u'}{size}")


def _dec_bits_to_float32(bits: np.ndarray) -> np.ndarray:
    """Convert VAX F-floats, given as little-endian uint32 of the raw bytes, to float32."""
    bits = np.asarray(bits, dtype=np.uint32)
    swapped = (bits << np.uint32(16)) | (bits >> np.uint32(16))
    exponent = (swapped >> np.uint32(23)) & np.uint32(0xFF)
    # exponent >= 3: subtracting 2 from the exponent field divides by 4 exactly.
    out_bits = np.where(exponent > 2, swapped - np.uint32(2 << 23), np.uint32(0))
    out = out_bits.astype(np.uint32).view(np.float32)
    tiny = (exponent == 1) | (exponent == 2)
    if np.any(tiny):  # results are IEEE subnormals: divide (rounded) instead
        out = out.copy()
        out[tiny] = swapped[tiny].view(np.float32) * np.float32(0.25)
    return out


def _floats(raw: bytes, processor: str) -> np.ndarray:
    """Decode consecutive 4-byte floats of the given processor type to float32."""
    if processor == "dec":
        return _dec_bits_to_float32(np.frombuffer(raw, dtype="<u4"))
    dtype = ">f4" if processor == "mips" else "<f4"
    return np.frombuffer(raw, dtype=dtype).astype(np.float32)


def _file_size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError as exc:
        raise FileReadError(path, f"cannot read the file: {exc.strerror or exc}") from None


def _read_at(path: Path, offset: int, size: int) -> bytes:
    try:
        with open(path, "rb") as handle:
            handle.seek(offset)
            return handle.read(size)
    except OSError as exc:
        raise FileReadError(path, f"cannot read the file: {exc.strerror or exc}") from None


def _is_text(head: bytes) -> bool:
    """Printable ASCII only: a C3D header is mostly zero bytes."""
    return head.isascii() and all(c >= 32 or c in b"\t\r\n" for c in head)


# --------------------------------------------------------------------------- header


def read_c3d_header(path: PathLike) -> dict[str, Any]:
    """Read and decode the header (first 512-byte block) of a C3D file.

    The processor type, needed to decode the header's integers and floats, is read from
    the 4-byte preamble of the parameter section the header points to.

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file (opened for reading only).

    Returns
    -------
    dict
        ``processor`` ("intel", "dec" or "mips"); ``parameter_block`` (1-based block
        number of the parameter section); ``parameter_blocks`` (blocks it declares);
        ``point_count`` (3D points per frame); ``analog_per_frame`` (analog values per
        3D frame, all channels); ``analog_samples_per_frame`` (per channel);
        ``first_frame`` and ``last_frame`` (frame numbers, 16-bit); ``max_gap`` (frames);
        ``scale`` (POINT:SCALE copy, float); ``data_block`` (1-based first block of the
        data section); ``rate`` (3D frame rate, Hz); ``file_size`` (bytes).

    Raises
    ------
    kinelab.errors.FileReadError
        If the file is empty, text, lacks the C3D key byte, is shorter than a header, or
        the parameter section it points to is missing or names an unknown processor type.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> path = tempfile.mkdtemp() + "/tiny.c3d"
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0)
    >>> header = read_c3d_header(path)
    >>> header["processor"], header["point_count"], header["rate"]
    ('intel', 2, 100.0)
    >>> header["last_frame"] - header["first_frame"] + 1
    5
    """
    path = Path(path)
    size = _file_size(path)
    if size == 0:
        raise FileReadError(path, "file is empty (0 bytes)")
    head = _read_at(path, 0, min(size, BLOCK))
    if _is_text(head):
        raise FileReadError(path, "not a C3D file: it is text")
    if len(head) < 2 or head[1] != _KEY:
        found = f"{head[1]:#04x}" if len(head) >= 2 else "missing"
        raise FileReadError(path, f"not a C3D file: header key byte (byte 2) is {found}, not 0x50")
    if len(head) < BLOCK:
        raise FileReadError(path, f"truncated inside the 512-byte header (file is {size} bytes)")
    parameter_block = head[0]
    if parameter_block < 2:
        raise FileReadError(
            path, f"corrupt header: the parameter section is said to start at block {head[0]}"
        )
    parameter_start = (parameter_block - 1) * BLOCK
    if parameter_start + 4 > size:
        raise FileReadError(
            path,
            f"truncated before the parameter section (block {parameter_block} starts at byte "
            f"{parameter_start}, file is {size} bytes)",
        )
    preamble = _read_at(path, parameter_start, 4)
    processor = PROCESSORS.get(preamble[3])
    if processor is None:
        raise FileReadError(
            path,
            f"corrupt parameter section: unknown processor type {preamble[3]} "
            "(expected 84 Intel, 85 DEC or 86 MIPS)",
        )
    words = np.frombuffer(head[:24], dtype=_int_dtype(processor, 2, signed=False))
    scale, rate = (float(v) for v in _floats(head[12:16] + head[20:24], processor))
    return {
        "processor": processor,
        "parameter_block": int(parameter_block),
        "parameter_blocks": int(preamble[2]),
        "point_count": int(words[1]),
        "analog_per_frame": int(words[2]),
        "first_frame": int(words[3]),
        "last_frame": int(words[4]),
        "max_gap": int(words[5]),
        "scale": scale,
        "data_block": int(words[8]),
        "analog_samples_per_frame": int(words[9]),
        "rate": rate,
        "file_size": size,
    }


# --------------------------------------------------------------------------- parameters


def _decode_text(raw: bytes) -> str:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return text.rstrip(" \x00")


def _parameter_value(
    kind: int, dims: tuple[int, ...], raw: bytes, processor: str
) -> int | float | list[str] | np.ndarray:
    """Decode one parameter's data (already bounds-checked) to python/numpy values."""
    if kind == -1:
        if not dims:
            return [_decode_text(raw)]
        width = dims[0]
        count = int(np.prod(dims[1:], dtype=np.int64)) if len(dims) > 1 else 1
        if width == 0:
            return [""] * count if len(dims) > 1 else [""]
        return [_decode_text(raw[i * width : (i + 1) * width]) for i in range(count)]
    if kind == 1:
        values: np.ndarray = np.frombuffer(raw, dtype=np.int8).astype(np.int64)
    elif kind == 2:
        values = np.frombuffer(raw, dtype=_int_dtype(processor, 2)).astype(np.int64)
    else:
        values = _floats(raw, processor).astype(np.float64)
    if not dims:
        return values[0].item()
    return values.reshape(dims, order="F")


@dataclass(frozen=True)
class C3DFile:
    """The header and the parameter section of a C3D file, as :func:`open_c3d` read them.

    Attributes
    ----------
    path : pathlib.Path
        The file.
    header : dict
        From :func:`read_c3d_header`.
    parameters : dict
        From :func:`read_c3d_parameters`.
    parameter_end : int
        Byte offset just past the last parameter record.
    quirks : tuple of str
        Legal but unusual things the walk met, which other readers may resolve
        differently: a group or parameter stored twice (the last record is used here),
        a character parameter without dimensions, a last record with a wrong offset.
    types : dict of (str, str) to int
        Data type of each parameter (-1 char, 1 byte, 2 int16, 4 float) by (group, name).
    """

    path: Path
    header: dict[str, Any] = field(repr=False)
    parameters: dict[str, dict[str, Any]] = field(repr=False)
    parameter_end: int
    quirks: tuple[str, ...]
    types: dict[tuple[str, str], int] = field(default_factory=dict, repr=False)


def read_c3d_parameters(
    path: PathLike, *, header: Mapping[str, Any] | None = None
) -> dict[str, dict[str, Any]]:
    """Read the parameter section of a C3D file.

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file (opened for reading only).
    header : dict, optional
        The file's header from :func:`read_c3d_header`, to avoid reading it again.

    Returns
    -------
    dict of str to dict of str to value
        Group names to parameter names (as stored, up to the first NUL byte; C3D names
        are normally upper case) to values:
        character parameters are a ``list`` of ``str`` (trailing blanks removed; one
        string per column of the character array, first dimension = string length);
        numeric parameters without dimensions are a python ``int`` (types 1 and 2) or
        ``float`` (type 4); others are numpy arrays (int64 or float64) of the stored
        dimensions in C3D order (first index fastest, like ezc3d). A parameter whose
        group is never declared is dropped; when a name repeats, the last record wins.

    Raises
    ------
    kinelab.errors.FileReadError
        If a record is truncated or points past the end of the file, does not end where
        its offset says, has group id 0, an unknown data type, more than 7 dimensions or
        a description longer than 127 characters, or the file ends before the declared
        blocks.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> path = tempfile.mkdtemp() + "/tiny.c3d"
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0, units="m")
    >>> params = read_c3d_parameters(path)
    >>> params["POINT"]["LABELS"], params["POINT"]["UNITS"], params["POINT"]["RATE"]
    (['A', 'B'], ['m'], 100.0)
    """
    path = Path(path)
    if header is None:
        header = read_c3d_header(path)
    return _walk_parameters(path, header).parameters


def open_c3d(path: PathLike) -> C3DFile:
    """Read and check the header and the whole parameter section of a C3D file.

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file (opened for reading only).

    Returns
    -------
    C3DFile
        Header, parameters, where the parameter records end, and the quirks met.

    Raises
    ------
    kinelab.errors.FileReadError
        See :func:`read_c3d_header` and :func:`read_c3d_parameters`.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> path = tempfile.mkdtemp() + "/tiny.c3d"
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0)
    >>> c3d = open_c3d(path)
    >>> c3d.header["point_count"], c3d.parameters["POINT"]["USED"], c3d.quirks
    (2, 2, ())
    """
    path = Path(path)
    return _walk_parameters(path, read_c3d_header(path))


def _walk_parameters(path: Path, header: Mapping[str, Any]) -> C3DFile:
    size = int(header["file_size"])
    processor = str(header["processor"])
    start = (int(header["parameter_block"]) - 1) * BLOCK
    available = min(size - start, _MAX_PARAMETER_BYTES)
    raw = _read_at(path, start, available)
    if len(raw) < available:
        raise FileReadError(path, "the file changed size while being read")
    # Records are read until a terminator, up to the end of the declared blocks (or of the
    # bytes read, when the declared count is 0 or too large).
    declared = int(header["parameter_blocks"]) * BLOCK
    end = min(declared, len(raw)) if declared > 0 else len(raw)
    uint16 = struct.Struct(">H" if processor == "mips" else "<H")
    # A wrong processor byte makes every record unreadable: say how the section was read.
    read_as = "" if processor == "intel" else f" (read as {_PROCESSOR_NAMES[processor]})"

    def fail(problem: str) -> FileReadError:
        return FileReadError(path, f"corrupt parameter section{read_as}: {problem}")

    def need(position: int, count: int, what: str) -> None:
        if position + count > len(raw):
            raise FileReadError(
                path,
                f"truncated inside the parameter section ({what} at byte {start + position} "
                f"needs {count} bytes; file is {size} bytes)",
            )

    def signed(position: int) -> int:
        return int.from_bytes(raw[position : position + 1], "little", signed=True)

    groups: dict[int, str] = {}
    by_group: dict[int, dict[str, Any]] = {}
    types: dict[int, dict[str, int]] = {}
    quirks: list[str] = []
    pos = 4
    while True:
        if pos >= end:
            if end < declared:  # the file ends before the blocks the section declares
                raise FileReadError(
                    path,
                    f"truncated inside the parameter section (it declares {declared} bytes "
                    f"from byte {start}; file is {size} bytes)",
                )
            break
        need(pos, 2, "record header")
        name_length = abs(signed(pos))
        if name_length == 0:
            break
        ident = signed(pos + 1)
        if ident == 0:
            raise fail(f"record at byte {start + pos} has group id 0")
        need(pos + 2, name_length + 2, "record name")
        name = _decode_text(raw[pos + 2 : pos + 2 + name_length].split(b"\0", 1)[0])
        offset_at = pos + 2 + name_length
        offset = uint16.unpack_from(raw, offset_at)[0]
        next_pos = offset_at + offset if offset else None
        if next_pos is not None and start + next_pos > size:
            if start + declared > size:
                raise FileReadError(
                    path,
                    f"truncated inside the parameter section (it declares {declared} bytes "
                    f"from byte {start}; file is {size} bytes)",
                )
            raise fail(
                f"record {name!r} at byte {start + pos} points to byte {start + next_pos}, "
                f"past the end of the file ({size} bytes)"
            )
        cursor = offset_at + 2
        if ident < 0:
            if -ident in groups or name in groups.values():
                quirks.append(f"group {name!r} (id {-ident}) is declared twice")
            groups[-ident] = name
            description_at = cursor
        else:
            need(cursor, 2, f"parameter {name!r}")
            kind = signed(cursor)
            ndims = raw[cursor + 1]
            if kind not in (-1, 1, 2, 4):
                raise fail(f"parameter {name!r} at byte {start + pos} has data type {kind}")
            if ndims > 7:
                raise fail(f"parameter {name!r} at byte {start + pos} has {ndims} dimensions")
            need(cursor + 2, ndims, f"dimensions of {name!r}")
            dims = tuple(raw[cursor + 2 : cursor + 2 + ndims])
            nbytes = abs(kind) * int(np.prod(dims, dtype=np.int64))
            if kind == -1 and len(dims) > 1 and int(np.prod(dims[1:], dtype=np.int64)) > 65535:
                raise fail(f"parameter {name!r} at byte {start + pos} claims dims {dims}")
            if kind == -1 and not dims:
                quirks.append(f"character parameter {name!r} has no dimensions")
            data_at = cursor + 2 + ndims
            need(data_at, nbytes, f"data of {name!r}")
            value = _parameter_value(kind, dims, raw[data_at : data_at + nbytes], processor)
            params = by_group.setdefault(ident, {})
            if name in params:
                quirks.append(f"parameter {name!r} of group id {ident} is stored twice")
            params[name] = value
            types.setdefault(ident, {})[name] = kind
            description_at = data_at + nbytes
        need(description_at, 1, f"description of {name!r}")
        description_length = signed(description_at)
        if description_length < 0:
            raise fail(
                f"record {name!r} has a description of {description_length & 0xFF} "
                "characters (at most 127)"
            )
        record_end = description_at + 1 + description_length
        need(description_at + 1, description_length, f"description of {name!r}")
        if next_pos is None:
            pos = record_end
            break
        if next_pos != record_end and record_end < len(raw) and raw[record_end] == 0:
            # The terminator follows: the last record, with a wrong offset (sgi_int.c3d of
            # the c3d.org Sample02 stores its POINT:LABELS offset little-endian).
            quirks.append(
                f"record {name!r} is followed by the end of the section, not by "
                f"byte {start + next_pos} as its offset says"
            )
            pos = record_end
            break
        if next_pos != record_end:
            raise fail(
                f"record {name!r} says the next one is at byte {start + next_pos}, but it "
                f"ends at byte {start + record_end}"
            )
        pos = next_pos  # always forward: a record is at least 4 bytes long
    result: dict[str, dict[str, Any]] = {}
    kinds: dict[tuple[str, str], int] = {}
    for ident, group_name in groups.items():
        result.setdefault(group_name, {}).update(by_group.get(ident, {}))
        kinds.update({(group_name, n): k for n, k in types.get(ident, {}).items()})
    return C3DFile(path, dict(header), result, start + pos, tuple(quirks), kinds)


# --------------------------------------------------------------------------- helpers


def _lookup(mapping: Mapping[str, Any], key: str) -> Any:
    """``mapping[key]``, else the first entry whose name matches ignoring case, else None."""
    if key in mapping:
        return mapping[key]
    for name, value in mapping.items():
        if name.upper() == key:
            return value
    return None


def get_parameter(parameters: Mapping[str, Mapping[str, Any]], group: str, name: str) -> Any:
    """Value of ``GROUP:NAME`` (names compared ignoring case), or None.

    Examples
    --------
    >>> params = {"point": {"Rate": 100.0, "LABELS": ["A", "B"]}}
    >>> get_parameter(params, "POINT", "RATE"), get_parameter(params, "POINT", "LABELS")
    (100.0, ['A', 'B'])
    >>> get_parameter(params, "ANALOG", "RATE") is None
    True
    """
    found = _lookup(parameters, group)
    return _lookup(found, name) if isinstance(found, Mapping) else None


def _first_number(value: Any) -> float | None:
    """First element of a numeric parameter as a float, or None."""
    if value is None or isinstance(value, list):
        return None
    array = np.ravel(np.asarray(value, dtype=np.float64))
    return float(array[0]) if array.size else None


def parameter_word(value: Any) -> int | None:
    """A count stored in one 16-bit parameter word, read as unsigned (None if absent).

    Examples
    --------
    >>> import numpy as np
    >>> parameter_word(np.array([-1], dtype=np.int16)), parameter_word(np.array([12.0]))
    (65535, 12)
    >>> parameter_word(None) is None
    True
    """
    number = _first_number(value)
    if number is None or not np.isfinite(number) or abs(number) >= 2**31:
        return None
    return int(number) & 0xFFFF


def _long_count(value: Any) -> int | None:
    """A 32-bit count stored as a float, one 16-bit word, or two 16-bit words (low first)."""
    if value is None or isinstance(value, list):
        return None
    array = np.ravel(np.asarray(value))
    if array.size == 0:
        return None
    if array.dtype.kind == "f":
        number = float(array[0])
        if not np.isfinite(number) or number < 0 or number != int(number):
            return None
        return int(number)
    words = [int(w) & 0xFFFF for w in array[:2]]
    return words[0] + (words[1] << 16 if len(words) > 1 else 0)


def point_labels(parameters: Mapping[str, Mapping[str, Any]], count: int) -> list[str]:
    """Labels of the first ``count`` points: POINT:LABELS, then LABELS2, LABELS3, ...

    Parameters
    ----------
    parameters : dict
        From :func:`read_c3d_parameters`.
    count : int
        Number of points stored in the data section (header word 2).

    Returns
    -------
    list of str
        ``count`` labels, as stored (possibly empty or repeated); labels missing from the
        file are returned as ``""``.

    Examples
    --------
    >>> point_labels({"POINT": {"LABELS": ["A", "B"], "LABELS2": ["C"]}}, 3)
    ['A', 'B', 'C']
    >>> point_labels({"POINT": {"LABELS": ["A", "B", "C"]}}, 2)
    ['A', 'B']
    """
    labels: list[str] = []
    key, index = "LABELS", 1
    while len(labels) < count and isinstance(get_parameter(parameters, "POINT", key), list):
        labels.extend(get_parameter(parameters, "POINT", key))
        index += 1
        key = f"LABELS{index}"
    labels = labels[:count]
    return labels + [""] * (count - len(labels))


def point_rate(c3d: C3DFile) -> float:
    """POINT:RATE in Hz; the header's rate when the parameter is absent or 0 (may be 0).

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = os.path.join(tmp.name, "tiny.c3d")
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0)
    >>> point_rate(open_c3d(path))
    100.0
    >>> tmp.cleanup()
    """
    rate = _first_number(get_parameter(c3d.parameters, "POINT", "RATE"))
    return float(c3d.header["rate"]) if rate is None or rate == 0 else rate


def first_frame(c3d: C3DFile) -> int:
    """Number of the first frame: TRIAL:ACTUAL_START_FIELD (32-bit) if present, else header.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = os.path.join(tmp.name, "tiny.c3d")
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0)
    >>> first_frame(open_c3d(path))
    1
    >>> tmp.cleanup()
    """
    start = _long_count(get_parameter(c3d.parameters, "TRIAL", "ACTUAL_START_FIELD"))
    return int(c3d.header["first_frame"]) if start is None else start


def parameter_counts(c3d: C3DFile) -> tuple[int, int]:
    """Points and analog values per frame according to the parameters.

    ``POINT:USED``, and ``ANALOG:USED`` x samples per channel per frame, the samples being
    the larger of header word 10 and ``ANALOG:RATE / POINT:RATE`` (the way ezc3d 1.7.2
    sizes a frame record). A parameter that is absent leaves the header's count.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = os.path.join(tmp.name, "tiny.c3d")
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0)
    >>> parameter_counts(open_c3d(path))  # 2 points, no analog values
    (2, 0)
    >>> tmp.cleanup()
    """
    header, params = c3d.header, c3d.parameters
    points = parameter_word(get_parameter(params, "POINT", "USED"))
    points = int(header["point_count"]) if points is None else points
    channels = parameter_word(get_parameter(params, "ANALOG", "USED"))
    if channels is None:
        return points, int(header["analog_per_frame"])
    samples = int(header["analog_samples_per_frame"])
    analog_rate = _first_number(get_parameter(params, "ANALOG", "RATE"))
    if channels and analog_rate is not None:
        ratio = rate_ratio(analog_rate, point_rate(c3d))
        if ratio is not None:
            samples = max(samples, ratio)
    return points, channels * samples


def rate_ratio(numerator: float, denominator: float) -> int | None:
    """``int(numerator / denominator)``, or None unless both are finite, the divisor > 0.

    Examples
    --------
    >>> rate_ratio(1000.0, 120.0)
    8
    >>> rate_ratio(1000.0, 0.0) is None, rate_ratio(float("nan"), 100.0) is None
    (True, True)
    """
    with np.errstate(all="ignore"):
        ratio = np.float64(numerator) / np.float64(denominator)
    if not (np.isfinite(ratio) and denominator > 0):
        return None
    return int(ratio)


# --------------------------------------------------------------------------- layout


@dataclass(frozen=True)
class PointLayout:
    """Where the frame records are and how the 3D points are stored in them.

    Attributes
    ----------
    processor : str
        "intel", "dec" or "mips".
    offset : int
        Byte offset of the first frame.
    frames, points : int
        Frames to read and 3D points per frame.
    analog : int
        Analog values per frame (skipped).
    is_float : bool
        float32 storage (else int16 x ``scale``).
    scale : float
        POINT:SCALE.
    stride : int
        Bytes per frame record.
    frame_source : str
        Where the frame count came from: "the header", "POINT:LONG_FRAMES",
        "TRIAL:ACTUAL_START/END_FIELD" or "the data section size".
    """

    processor: str
    offset: int
    frames: int
    points: int
    analog: int
    is_float: bool
    scale: float
    stride: int
    frame_source: str


def point_layout(c3d: C3DFile, *, counts: str = "header") -> PointLayout:
    """Where the point block is, how it is stored and how many frames it holds.

    Every size is checked against the file before anything is read or allocated.

    Parameters
    ----------
    c3d : C3DFile
        From :func:`open_c3d`.
    counts : {"header", "parameters"}, default "header"
        Where the points and analog values per frame come from. With "header" (the fast
        decoder), a file whose parameters (see :func:`parameter_counts`) say otherwise
        raises :class:`UnsupportedLayout`; "parameters" follows them, as ezc3d does.

    Returns
    -------
    PointLayout

    Raises
    ------
    UnsupportedLayout
        With ``counts="header"``, when the header and the parameters disagree on the
        points or analog values per frame.
    kinelab.errors.FileReadError
        If POINT:SCALE is not finite or disagrees with the header's on integer or float
        storage, the data section starts inside the parameter section, or the frames
        declared do not fit in the file (see Notes).

    Warns
    -----
    kinelab.errors.KinelabWarning
        When frame counts disagree (header, POINT:LONG_FRAMES, TRIAL fields, data size) or
        have to be taken from the data section size, naming the number used; when the
        header's data block is invalid and POINT:DATA_START is used.

    Notes
    -----
    Frame count: the header's ``last - first + 1``, unless it is capped at 65 535 (or
    POINT:FRAMES is), in which case ``POINT:LONG_FRAMES``, then ``TRIAL:ACTUAL_END_FIELD -
    ACTUAL_START_FIELD + 1``, then the number of whole frames in the data section (a
    warning says so; all-zero frames in the last block's padding are dropped). A count
    above 65 535 from those parameters also overrides a smaller (wrapped) header count.
    The count must fit in the file, else the file is reported truncated -- except when the
    data end on a frame boundary where the file ends off a 512-byte block boundary (a writer
    that stopped before the count it declared, as NDI Optotrak exports do): the frames
    present are read, with a warning (ezc3d reads them too).

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = os.path.join(tmp.name, "tiny.c3d")
    >>> _write_float_c3d(path, np.zeros((5, 2, 3)), ["A", "B"], rate=100.0)
    >>> layout = point_layout(open_c3d(path))
    >>> layout.frames, layout.points, layout.is_float, layout.stride, layout.frame_source
    (5, 2, True, 32, 'the header')
    >>> tmp.cleanup()
    """
    path, header, parameters = c3d.path, c3d.header, c3d.parameters
    size = int(header["file_size"])
    processor = str(header["processor"])
    by_header = int(header["point_count"]), int(header["analog_per_frame"])
    by_parameters = parameter_counts(c3d)
    if counts == "header":
        points, analog = by_header
        if by_parameters[0] != points:
            raise UnsupportedLayout(
                path,
                f"the header stores {points} points per frame but POINT:USED is {by_parameters[0]}",
            )
        if by_parameters[1] != analog:
            raise UnsupportedLayout(
                path,
                f"the header stores {analog} analog values per frame but ANALOG:USED x "
                f"samples per frame is {by_parameters[1]}",
            )
    elif counts == "parameters":
        points, analog = by_parameters
    else:
        raise ValueError(f"counts must be 'header' or 'parameters', not {counts!r}")

    # Storage format and scale: POINT:SCALE (as ezc3d), falling back on the header copy.
    header_scale = float(header["scale"])
    scale = _first_number(get_parameter(parameters, "POINT", "SCALE"))
    if scale is None:
        scale = header_scale
    if not np.isfinite(scale):
        raise FileReadError(path, f"corrupt parameter POINT:SCALE ({scale}; not a finite number)")
    is_float = scale < 0
    if np.isfinite(header_scale) and (header_scale < 0) != is_float:
        raise FileReadError(
            path,
            f"corrupt file: the header scale factor ({header_scale:g}) and POINT:SCALE "
            f"({scale:g}) disagree on integer or float storage",
        )
    width = 4 if is_float else 2
    stride = (4 * points + analog) * width

    # Data start: header word 9, else POINT:DATA_START.
    notes: list[str] = []
    parameter_block = int(header["parameter_block"])
    block = int(header["data_block"])
    if block <= parameter_block:
        from_parameter = parameter_word(get_parameter(parameters, "POINT", "DATA_START"))
        if stride and from_parameter is not None and from_parameter > parameter_block:
            notes.append(
                f"the header's data block ({block}) is not after the parameter section; "
                f"using POINT:DATA_START ({from_parameter})"
            )
        block = from_parameter or 0
    if stride and block <= parameter_block:
        raise FileReadError(
            path,
            f"corrupt header: the data section is said to start at block {block}, not "
            f"after the parameter section (block {parameter_block})",
        )
    offset = max(block - 1, 0) * BLOCK
    if stride and offset < c3d.parameter_end:
        raise FileReadError(
            path,
            f"corrupt header: the data section (block {block}) starts inside the parameter "
            f"section (which ends at byte {c3d.parameter_end})",
        )
    frames, source = _frame_count(path, header, parameters, size, offset, stride)
    for note in notes:  # only once the file is known to be readable
        warnings.warn(f"{str(path)!r}: {note}", KinelabWarning, stacklevel=3)
    return PointLayout(processor, offset, frames, points, analog, is_float, scale, stride, source)


def _frame_count(
    path: Path,
    header: Mapping[str, Any],
    parameters: Mapping[str, Any],
    size: int,
    offset: int,
    stride: int,
) -> tuple[int, str]:
    """Number of frames, from the header or, beyond 16 bits, LONG_FRAMES / TRIAL / size."""
    first, last = int(header["first_frame"]), int(header["last_frame"])
    header_count = last - first + 1 if last >= first else 0
    if stride == 0:
        return header_count, "the header"
    if offset > size:
        raise FileReadError(
            path,
            f"truncated before the data section (it starts at byte {offset}; file is {size} bytes)",
        )
    whole, tail = divmod(size - offset, stride)  # whole frames held (may include padding)

    candidates: list[tuple[str, int]] = []
    long_frames = _long_count(get_parameter(parameters, "POINT", "LONG_FRAMES"))
    if long_frames:
        candidates.append(("POINT:LONG_FRAMES", long_frames))
    start_field = _long_count(get_parameter(parameters, "TRIAL", "ACTUAL_START_FIELD"))
    end_field = _long_count(get_parameter(parameters, "TRIAL", "ACTUAL_END_FIELD"))
    if start_field is not None and end_field is not None and end_field >= start_field:
        candidates.append(("TRIAL:ACTUAL_START/END_FIELD", end_field - start_field + 1))
    point_frames = _long_count(get_parameter(parameters, "POINT", "FRAMES"))
    capped = header_count in (0, _UINT16_MAX) or point_frames == _UINT16_MAX

    chosen: tuple[str, int] = ("the header", header_count)
    if not capped:
        # A count above 16 bits with a smaller header count: the header count wrapped.
        bigger = [c for c in candidates if c[1] > _UINT16_MAX]
        if bigger:
            chosen = bigger[0]
    elif candidates:
        chosen = candidates[0]
    else:
        held = _trim_padding(path, offset, stride, whole, size)
        if held > header_count:
            warnings.warn(
                f"{str(path)!r}: the header frame count ({header_count}) is capped at 16 bits "
                f"and neither POINT:LONG_FRAMES nor TRIAL:ACTUAL_*_FIELD is present; using "
                f"the data section size: {held} frames",
                KinelabWarning,
                stacklevel=4,
            )
            return held, "the data section size"

    others = [("the header", header_count), *candidates]
    disagree = [
        f"{name} says {count}"
        for name, count in others
        if name != chosen[0] and count != chosen[1] and not (name == "the header" and capped)
    ]
    if chosen[1] > whole and tail == 0 and size % BLOCK != 0 and whole:
        # The data end on a frame boundary where the file ends, off a block boundary: a
        # writer that declared more frames than it wrote and stopped (ezc3d reads the frames
        # present too). Anything else (data ending inside a frame, or exactly at a block
        # boundary as cut copies do) is truncated.
        warnings.warn(
            f"{str(path)!r}: {chosen[0]} declares {chosen[1]} frames but the file holds only "
            f"{whole} whole frames; using {whole}",
            KinelabWarning,
            stacklevel=4,
        )
        return whole, "the data section size"
    if chosen[1] > whole:
        where = f"inside frame {whole + 1}" if tail else f"after {whole} whole frames"
        raise FileReadError(
            path,
            f"truncated inside the data section: {chosen[0]} says {chosen[1]} frames of "
            f"{stride} bytes from byte {offset}, but the file ({size} bytes) ends {where}",
        )
    declared_end = offset + chosen[1] * stride
    padded_end = -(-declared_end // BLOCK) * BLOCK  # the last declared frame's block, padded
    if size - padded_end >= stride and not disagree:
        # Whole frames beyond the padding of the last block: the header under-counts. (Bytes
        # within that last block are padding, often not zeroed, and are not counted.)
        held = _trim_padding(path, offset, stride, whole, size)
        if held > chosen[1]:
            warnings.warn(
                f"{str(path)!r}: {chosen[0]} declares {chosen[1]} frames but the data section "
                f"holds {held} whole frames; reading the {chosen[1]} declared (the other "
                f"{held - chosen[1]} are ignored)",
                KinelabWarning,
                stacklevel=4,
            )
    if disagree:
        warnings.warn(
            f"{str(path)!r}: frame counts disagree ({'; '.join(disagree)}); using "
            f"{chosen[1]} frames from {chosen[0]}",
            KinelabWarning,
            stacklevel=4,
        )
    return chosen[1], chosen[0]


def _trim_padding(path: Path, offset: int, stride: int, whole: int, size: int) -> int:
    """Drop all-zero frames lying in the zero padding of the last 512-byte block."""
    last_block_start = size - BLOCK
    first_candidate = max(0, (last_block_start - offset) // stride)
    tail = _read_at(path, offset + first_candidate * stride, (whole - first_candidate) * stride)
    frames = np.frombuffer(tail, dtype=np.uint8).reshape(-1, stride)
    count = whole
    for row in frames[::-1]:  # at most 512 / stride + 1 rows
        if row.any():
            break
        count -= 1
    return count


# --------------------------------------------------------------------------- points


def decode_points(
    path: PathLike,
    *,
    header: Mapping[str, Any] | None = None,
    parameters: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Decode every frame of the 3D point block of a C3D file.

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file (opened for reading only).
    header : dict, optional
        From :func:`read_c3d_header` (read if not given).
    parameters : dict, optional
        From :func:`read_c3d_parameters` (read if not given; the parameter section is
        then also checked to end before the data section).

    Returns
    -------
    positions : numpy.ndarray, shape (frames, points, 3), float64
        Coordinates in POINT:UNITS; NaN where the point is invalid (negative residual
        word) or stored as NaN.
    residuals : numpy.ndarray, shape (frames, points), float64
        Residual in POINT:UNITS (low byte of the residual word x abs(POINT:SCALE)),
        -1.0 for invalid points, NaN where a float residual word is not finite.

    Raises
    ------
    kinelab.errors.FileReadError
        If the header, parameters or data section are corrupt or truncated; checked
        against the file size before anything is allocated (see :func:`point_layout`).

    Warns
    -----
    kinelab.errors.KinelabWarning
        See :func:`point_layout`.

    Notes
    -----
    The data are read in chunks of about 8 MB (``readinto`` a reused buffer), each viewed
    as ``(frames, points, 4)`` of the stored type and cast into the preallocated float64
    output in one numpy operation; integer coordinates are multiplied by POINT:SCALE in
    float64 (as ezc3d does); DEC floats are converted exactly (see module Notes).

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> path = tempfile.mkdtemp() + "/tiny.c3d"
    >>> xyz = np.arange(5 * 2 * 3, dtype=float).reshape(5, 2, 3)
    >>> xyz[2, 1] = np.nan  # written as an invalid point (residual word -1)
    >>> _write_float_c3d(path, xyz, ["A", "B"], rate=100.0)
    >>> positions, residuals = decode_points(path)
    >>> positions.shape, float(positions[4, 1, 2]), bool(np.isnan(positions[2, 1]).all())
    ((5, 2, 3), 29.0, True)
    >>> float(residuals[2, 1]), float(residuals[0, 0])
    (-1.0, 0.0)
    """
    path = Path(path)
    if parameters is None:
        c3d = _walk_parameters(path, read_c3d_header(path) if header is None else header)
    else:
        given = read_c3d_header(path) if header is None else header
        groups = {group: dict(values) for group, values in parameters.items()}
        c3d = C3DFile(path, dict(given), groups, 0, ())
    return decode(path, point_layout(c3d))


@overload
def decode(
    path: PathLike, layout: PointLayout, *, residuals: Literal[True] = ...
) -> tuple[np.ndarray, np.ndarray]: ...
@overload
def decode(
    path: PathLike, layout: PointLayout, *, residuals: bool
) -> tuple[np.ndarray, np.ndarray | None]: ...
def decode(
    path: PathLike, layout: PointLayout, *, residuals: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Decode the frame records described by ``layout`` (from :func:`point_layout`).

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file.
    layout : PointLayout
        Where and how the points are stored (already checked against the file size).
    residuals : bool, default True
        Also compute the residuals (else None is returned in their place).

    Returns
    -------
    positions, residuals : numpy.ndarray
        As :func:`decode_points`.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = os.path.join(tmp.name, "tiny.c3d")
    >>> xyz = np.arange(5 * 2 * 3, dtype=float).reshape(5, 2, 3)
    >>> _write_float_c3d(path, xyz, ["A", "B"], rate=100.0)
    >>> positions, residuals = decode(path, point_layout(open_c3d(path)), residuals=False)
    >>> positions.shape, float(positions[4, 1, 2]), residuals
    ((5, 2, 3), 29.0, None)
    >>> tmp.cleanup()
    """
    path = Path(path)
    frames, points = layout.frames, layout.points
    positions = np.empty((frames, points, 3), dtype=np.float64)
    res = np.empty((frames, points), dtype=np.float64) if residuals else None
    if frames == 0 or points == 0:
        return positions, res
    processor = layout.processor
    if layout.is_float:
        stored = np.dtype("<u4") if processor == "dec" else _float_dtype(processor)
    else:
        stored = _int_dtype(processor, 2)
    point_bytes = 4 * points * stored.itemsize
    per_chunk = max(1, _CHUNK_BYTES // layout.stride)
    buffer = bytearray(min(per_chunk, frames) * layout.stride)
    abs_scale = abs(layout.scale)
    try:
        handle = open(path, "rb")
    except OSError as exc:
        raise FileReadError(path, f"cannot read the file: {exc.strerror or exc}") from None
    with handle:
        handle.seek(layout.offset)
        for first in range(0, frames, per_chunk):
            count = min(per_chunk, frames - first)
            view = memoryview(buffer)[: count * layout.stride]
            if handle.readinto(view) != len(view):
                raise FileReadError(path, "truncated inside the data section while reading")
            block = np.frombuffer(view, dtype=np.uint8).reshape(count, layout.stride)
            values = block[:, :point_bytes].view(stored).reshape(count, points, 4)
            out = positions[first : first + count]
            word = values[..., 3]
            if not layout.is_float:
                np.copyto(out, values[..., :3], casting="unsafe")
                out *= layout.scale
                invalid = word < 0
                if res is not None:
                    np.multiply(
                        word & 0xFF, abs_scale, out=res[first : first + count], casting="unsafe"
                    )
            else:
                if processor == "dec":
                    invalid = (word & np.uint32(0x8000)) != 0
                    out[...] = _dec_bits_to_float32(values[..., :3])
                    word = _dec_bits_to_float32(word)
                else:
                    invalid = np.signbit(word)
                    np.copyto(out, values[..., :3], casting="unsafe")
                if res is not None:
                    chunk = res[first : first + count]
                    finite = np.isfinite(word)
                    safe = np.where(finite & (np.abs(word) < 2.0**31), word, 0)
                    np.multiply(
                        safe.astype(np.int64) & 0xFF, abs_scale, out=chunk, casting="unsafe"
                    )
                    chunk[~finite] = np.nan
            out[invalid] = np.nan
            if res is not None:
                res[first : first + count][invalid] = -1.0
            del block, values, word, view
    return positions, res


def _float_dtype(processor: str) -> np.dtype:
    return np.dtype(">f4" if processor == "mips" else "<f4")


# --------------------------------------------------------------------------- all in one


@dataclass(frozen=True)
class C3DPoints:
    """Everything :func:`read_c3d_points` decodes from a C3D file.

    Attributes
    ----------
    positions : numpy.ndarray, shape (frames, points, 3)
        float64 coordinates in ``units``; NaN where invalid.
    residuals : numpy.ndarray, shape (frames, points)
        float64 residuals in ``units``; -1 where invalid.
    labels : list of str
        One label per point, as stored (may be empty or repeated).
    rate : float
        POINT:RATE in Hz (header rate if the parameter is absent or 0); may be 0.
    units : str
        POINT:UNITS (``""`` if absent).
    first_frame : int
        Number of the first frame (TRIAL:ACTUAL_START_FIELD when present, else header).
    frame_source : str
        Where the frame count came from: "the header", "POINT:LONG_FRAMES",
        "TRIAL:ACTUAL_START/END_FIELD" or "the data section size".
    header : dict
        From :func:`read_c3d_header`.
    parameters : dict
        From :func:`read_c3d_parameters`.
    """

    positions: np.ndarray
    residuals: np.ndarray
    labels: list[str]
    rate: float
    units: str
    first_frame: int
    frame_source: str
    header: dict[str, Any] = field(repr=False)
    parameters: dict[str, dict[str, Any]] = field(repr=False)


def read_c3d_points(path: PathLike) -> C3DPoints:
    """Read header, parameters and 3D points of a C3D file in one call (the fast decoder).

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file (opened for reading only).

    Returns
    -------
    C3DPoints
        Positions (frames, points, 3) in ``units`` with NaN for invalid samples,
        residuals, labels, rate (Hz), units, first frame number and the raw header and
        parameters.

    Raises
    ------
    kinelab.errors.FileReadError
        If the file is not a readable C3D file (see :func:`point_layout`);
        :class:`UnsupportedLayout` if the header and the parameters disagree on the
        frame record.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> path = tempfile.mkdtemp() + "/tiny.c3d"
    >>> _write_float_c3d(path, np.ones((4, 1, 3)), ["HEAD"], rate=120.0)
    >>> c3d = read_c3d_points(path)
    >>> c3d.labels, c3d.rate, c3d.units, c3d.positions.shape
    (['HEAD'], 120.0, 'mm', (4, 1, 3))
    """
    c3d = open_c3d(path)
    layout = point_layout(c3d)
    positions, residuals = decode(c3d.path, layout)
    units = get_parameter(c3d.parameters, "POINT", "UNITS")
    return C3DPoints(
        positions=positions,
        residuals=residuals,
        labels=point_labels(c3d.parameters, layout.points),
        rate=point_rate(c3d),
        units=units[0].strip() if isinstance(units, list) and units else "",
        first_frame=first_frame(c3d),
        frame_source=layout.frame_source,
        header=c3d.header,
        parameters=c3d.parameters,
    )


# --------------------------------------------------------------------------- writing


def _write_float_c3d(
    path: PathLike,
    positions: np.ndarray,
    labels: list[str],
    *,
    rate: float,
    units: str = "mm",
    first_frame: int = 1,
) -> None:
    """Write a minimal Intel float C3D (points only), any number of frames.

    For tests, examples and benchmarks. NaN samples are written as invalid points
    (coordinates 0, residual word -1). Above 65 534 frames the header and POINT:FRAMES
    hold 65 535 and the real count goes to POINT:LONG_FRAMES (float) and
    TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two 16-bit words each).
    """
    xyz = np.asarray(positions, dtype=np.float64)
    frames, points, _ = xyz.shape
    width = max([len(label) for label in labels] + [1])
    last = first_frame + frames - 1

    def words(value: int) -> list[int]:
        return [value & 0xFFFF, value >> 16]

    params: list[tuple[str, str, int, tuple[int, ...], bytes]] = [
        ("POINT", "USED", 2, (), struct.pack("<h", points)),
        ("POINT", "FRAMES", 2, (), struct.pack("<H", min(frames, _UINT16_MAX))),
        ("POINT", "SCALE", 4, (), struct.pack("<f", -1.0)),
        ("POINT", "RATE", 4, (), struct.pack("<f", rate)),
        ("POINT", "DATA_START", 2, (), b"\0\0"),
        ("POINT", "UNITS", -1, (len(units),), units.encode()),
        (
            "POINT",
            "LABELS",
            -1,
            (width, points),
            b"".join(label.ljust(width).encode() for label in labels),
        ),
        ("ANALOG", "USED", 2, (), b"\0\0"),
        ("ANALOG", "RATE", 4, (), struct.pack("<f", 0.0)),
        ("TRIAL", "ACTUAL_START_FIELD", 2, (2,), struct.pack("<2H", *words(first_frame))),
        ("TRIAL", "ACTUAL_END_FIELD", 2, (2,), struct.pack("<2H", *words(last))),
    ]
    if frames >= _UINT16_MAX:
        params.append(("POINT", "LONG_FRAMES", 4, (), struct.pack("<f", frames)))
    group_ids = {"POINT": 1, "ANALOG": 2, "TRIAL": 3}
    body = bytearray()
    for group, ident in group_ids.items():
        name = group.encode()
        body += struct.pack("<bb", len(name), -ident) + name + struct.pack("<H", 3) + b"\0"
        for g, pname, kind, dims, data in params:
            if g != group:
                continue
            entry = struct.pack("<bB", kind, len(dims)) + bytes(dims) + data + b"\0"
            encoded = pname.encode()
            body += struct.pack("<bb", len(encoded), ident) + encoded
            body += struct.pack("<H", 2 + len(entry)) + entry
    body += b"\0\0"
    blocks = (4 + len(body) + BLOCK - 1) // BLOCK
    data_block = 2 + blocks
    start = body.find(b"DATA_START") + len("DATA_START") + 2 + 2
    body[start : start + 2] = struct.pack("<H", data_block)
    section = (bytes([1, _KEY, blocks, 84]) + bytes(body)).ljust(blocks * BLOCK, b"\0")
    header = bytearray(BLOCK)
    struct.pack_into(
        "<BBHHHHHfHHf",
        header,
        0,
        2,
        _KEY,
        points,
        0,
        min(first_frame, _UINT16_MAX),
        min(last, _UINT16_MAX),
        0,
        -1.0,
        data_block,
        0,
        rate,
    )
    record = np.zeros((frames, points, 4), dtype="<f4")
    valid = np.all(np.isfinite(xyz), axis=-1)
    record[..., :3] = np.where(valid[..., None], xyz, 0.0)
    record[..., 3] = np.where(valid, 0.0, -1.0)
    data = record.tobytes()
    padding = (-len(data)) % BLOCK
    with open(path, "wb") as handle:
        handle.write(header)
        handle.write(section)
        handle.write(data)
        handle.write(b"\0" * padding)

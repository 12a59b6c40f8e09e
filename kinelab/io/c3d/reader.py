"""C3D reader and writer (3-D points only): a fast numpy decoder, with ezc3d as a fallback.

C3D (https://www.c3d.org) is the binary exchange format of optical motion capture. A file
is a sequence of 512-byte blocks: a header block, a parameter section (groups such as
``POINT`` or ``ANALOG`` holding typed parameters such as ``POINT:RATE``), then the data
section, one record per frame holding every 3-D point (x, y, z, residual) followed by the
analog samples of that frame.

:func:`read_c3d` parses the header and the parameter section once, with bounds checks
(:mod:`kinelab.io.c3d.decoder`), then decodes the points with one of two engines:

- ``"fast"``: the vectorised numpy decoder of :mod:`kinelab.io.c3d.decoder` (Intel, DEC
  and MIPS processors, integer or float storage, files beyond 65 535 frames); about 20x
  faster than ezc3d's full read on long files.
- ``"ezc3d"``: ezc3d's full read. ezc3d 1.7.2 trusts the file: damaged parameter values
  can make it crash the interpreter (segmentation fault), ask for gigabytes of memory, or
  return fewer frames than declared, so this engine first checks, in pure Python, every
  value ezc3d relies on (:func:`_check_for_ezc3d`).

Both give identical positions; kinelab's rules (missing samples, units, rate, labels,
subjects) are then applied in one place, :func:`_to_dataset`, whichever engine decoded.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from kinelab.errors import FileReadError, KinelabError, KinelabWarning, OutputError
from kinelab.io.c3d import decoder as binary
from kinelab.io.c3d.decoder import BLOCK, C3DFile, PointLayout
from kinelab.io.registry import register_reader
from kinelab.io.writers import register_writer
from kinelab.model.contracts import validate_positions
from kinelab.model.positions import make_positions

__all__ = ["read_c3d", "write_c3d", "MAX_FRAMES", "ENGINES"]

#: Longest recording :func:`write_c3d` can store: the C3D header (and ezc3d 1.7.2's writer)
#: hold the last frame number in an unsigned 16-bit word.
MAX_FRAMES = 65535

#: Values of ``read_c3d(..., engine=)``.
ENGINES = ("auto", "fast", "ezc3d")

# Coordinates handled at a time when applying the missing-sample rules (bounds temporaries).
_RULE_VALUES = 1 << 18

# Length units accepted in POINT:UNITS, as (units of the dataset, factor to apply).
_UNITS: dict[str, tuple[str, float]] = {
    **dict.fromkeys(["mm", "millimeter", "millimeters", "millimetre", "millimetres"], ("mm", 1.0)),
    **dict.fromkeys(["m", "meter", "meters", "metre", "metres"], ("m", 1.0)),
    **dict.fromkeys(["cm", "centimeter", "centimeters", "centimetre", "centimetres"], ("mm", 10.0)),
    **dict.fromkeys(["dm", "decimeter", "decimeters", "decimetre", "decimetres"], ("mm", 100.0)),
    **dict.fromkeys(["um", "µm", "μm", "micrometer", "micrometers", "micron"], ("mm", 1e-3)),
    **dict.fromkeys(["in", "inch", "inches"], ("mm", 25.4)),
    **dict.fromkeys(["ft", "foot", "feet"], ("mm", 304.8)),
}


def _sniff(head: bytes) -> bool:
    """Recognise a C3D file from its first bytes.

    The second byte is 0x50; the first is the parameter section's block number (2 or
    more) and, when that block is within ``head``, its 4th byte a processor type.
    """
    if len(head) < 2 or head[1] != 0x50 or head[0] < 2:
        return False
    at = (head[0] - 1) * BLOCK + 3
    return at >= len(head) or head[at] in binary.PROCESSORS


# --------------------------------------------------------------------------------------
# Reading.


@register_reader(
    "c3d",
    (".c3d",),
    sniff=_sniff,
    description="C3D motion capture (3-D points; Intel, DEC or MIPS, integer or float)",
)
def read_c3d(
    path: str | os.PathLike[str],
    /,
    *,
    zeros_are_missing: bool = True,
    strip_subject: bool = True,
    engine: str = "auto",
) -> xr.Dataset:
    """Read the 3-D points of a C3D file into a position dataset.

    Parameters
    ----------
    path : str or os.PathLike
        The C3D file (Intel, DEC or MIPS processor type, integer or floating-point
        storage, any number of frames). It is only opened for reading.
    zeros_are_missing : bool, default True
        Treat points stored exactly at (0, 0, 0) (in the file's length unit) as missing
        (NaN), as many systems write occluded markers that way.
    strip_subject : bool, default True
        When every label carries the same subject prefix (``"Derrick:LSHO"``), drop it
        (``"LSHO"``) and record the subject in ``attrs["subjects"]``. Labels of files with
        several subjects always keep their prefixes, so they stay unique and traceable.
    engine : {"auto", "fast", "ezc3d"}, default "auto"
        Which decoder reads the frames. ``"fast"``: kinelab's numpy decoder, which takes
        the frame record (points and analog values per frame) from the header and refuses
        a file whose parameters say otherwise. ``"ezc3d"``: ezc3d's full read (after the
        checks that keep ezc3d from crashing), which follows the parameters; it cannot
        read MIPS files. ``"auto"``: the fast decoder, and ezc3d only for the files it
        refuses that way (a warning says so). Where both read a file, the datasets are
        identical.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` in ``"mm"`` or ``"m"`` (as in the file; other
        length units are converted to mm), with attrs ``rate`` (Hz, the stored float32
        rounded to its shortest exact decimal, e.g. 69.99), ``units``, ``format="c3d"``,
        ``source``, ``first_frame`` (number of the first frame, 1-based as stored:
        ``TRIAL:ACTUAL_START_FIELD`` when present, else the header's) and ``subjects``
        (list of str: subject prefixes found in the labels, possibly empty). Analog
        channels, rotations and events are ignored.

    Raises
    ------
    kinelab.FileReadError
        If the file is not a C3D file, is truncated or corrupt, holds no 3-D points or no
        frames, declares an unknown length unit, or the chosen engine cannot read it
        (``"fast"``: header and parameters disagree on the frame record; ``"ezc3d"``: MIPS
        files, or values ezc3d would mishandle). The one-line message names the file.
    kinelab.KinelabError
        If ``engine`` is not one of ``"auto"``, ``"fast"``, ``"ezc3d"``.

    Warns
    -----
    kinelab.KinelabWarning
        When labels are renamed (duplicates get ``_2``, ``_3`` suffixes; empty labels are
        named ``point_<n>``, the 1-based point number), when units are converted to mm,
        when ``POINT:UNITS`` is missing and mm is assumed, when the file ends exactly on
        a frame boundary before the declared number of frames (as NDI Optotrak exports
        do: the complete frames are read), when frame counts disagree, and when
        ``engine="auto"`` reads the file with ezc3d.

    Notes
    -----
    Missing samples become NaN: points whose residual (4th word of a point record) is
    negative, the C3D mark of an invalid sample, points with a coordinate stored as NaN,
    and, with ``zeros_are_missing``, points stored exactly at the origin. Integer files
    are scaled by ``POINT:SCALE``, so their precision is that scale factor. Only the first
    ``POINT:USED`` labels are used (``LABELS`` may hold more entries); beyond 255 points
    they continue in ``LABELS2``, ``LABELS3`` ... Labels of a file with several subjects
    (``"boite:avant_droit"``, ``"Daphnee:ACRO_tip"``) keep their prefixes, so every label
    stays unique and names its subject.

    The header and the parameter section are parsed once, in pure Python, with every read
    bounds-checked and the records required to chain exactly
    (:func:`kinelab.io.c3d.decoder.open_c3d`); the data section the parameters describe
    must fit in the file (:func:`kinelab.io.c3d.decoder.point_layout`), which also finds
    the frame count of files longer than 65 535 frames (``POINT:LONG_FRAMES``,
    ``TRIAL:ACTUAL_*_FIELD``).

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from kinelab import make_positions, save, load
    >>> ds = make_positions(np.arange(18.0).reshape(3, 2, 3), ["A", "B"], rate=69.99)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "walk.c3d"
    >>> _ = save(ds, path)
    >>> back = load(path)
    >>> back.attrs["rate"], list(back.marker.values), float(back.position[2, 1, 2])
    (69.99, ['A', 'B'], 17.0)
    >>> load(path, engine="ezc3d").identical(back)
    True
    """
    if engine not in ENGINES:
        raise KinelabError(f"engine must be one of {', '.join(map(repr, ENGINES))}, not {engine!r}")
    path = Path(path)
    c3d = binary.open_c3d(path)
    fallback = None
    try:
        layout = binary.point_layout(c3d, counts="parameters" if engine == "ezc3d" else "header")
    except binary.UnsupportedLayout as exc:  # the header's counts only
        if engine == "fast":
            raise FileReadError(
                path,
                f"{exc.problem}; the fast decoder does not choose between them "
                "(engine='ezc3d' follows the parameters)",
            ) from None
        fallback = exc.problem
        layout = binary.point_layout(c3d, counts="parameters")
    _check_points(path, c3d, layout)
    rate = _rate(path, c3d)
    units, factor = _units(path, c3d)
    labels = binary.point_labels(c3d.parameters, layout.points)
    if engine == "ezc3d" or fallback is not None:
        positions = _ezc3d_positions(path, c3d, layout)
        if fallback is not None:
            warnings.warn(
                f"{path.name!r}: {fallback}; read with ezc3d, which follows the parameters",
                KinelabWarning,
                stacklevel=3,
            )
    else:
        positions = binary.decode(path, layout, residuals=False)[0]
    return _to_dataset(
        path,
        positions,
        labels,
        rate,
        units,
        factor,
        first_frame=binary.first_frame(c3d),
        zeros_are_missing=zeros_are_missing,
        strip_subject=strip_subject,
    )


def _check_points(path: Path, c3d: C3DFile, layout: PointLayout) -> None:
    """Refuse files without 3-D points or without frames (kinelab reads nothing else)."""
    if layout.points == 0:
        params = c3d.parameters
        rotations = binary.parameter_word(binary.get_parameter(params, "ROTATION", "USED")) or 0
        analogs = binary.parameter_word(binary.get_parameter(params, "ANALOG", "USED")) or 0
        kind = "rotations only" if rotations else "analog-only" if analogs else "empty"
        raise FileReadError(path, f"no 3-D points (POINT:USED is 0; the file is {kind})")
    if layout.frames == 0:
        raise FileReadError(path, "no frames (the file holds zero frames of 3-D points)")


def _rate(path: Path, c3d: C3DFile) -> float:
    """The frame rate (Hz): the stored float32 as its shortest decimal (69.98999786 -> 69.99)."""
    rate = binary.point_rate(c3d)
    if not np.isfinite(rate) or rate <= 0:
        raise FileReadError(path, f"invalid POINT:RATE ({rate:g} Hz); the sampling rate is unknown")
    return float(np.format_float_positional(np.float32(rate), unique=True, trim="-"))


def _units(path: Path, c3d: C3DFile) -> tuple[str, float]:
    """Units of the dataset and the factor that converts the stored values to them."""
    values = binary.get_parameter(c3d.parameters, "POINT", "UNITS")
    values = values if isinstance(values, list) else []  # absent, or not text
    distinct = sorted({v.strip() for v in values if v.strip()})
    if len(distinct) > 1:
        raise FileReadError(path, f"POINT:UNITS mixes several units: {', '.join(distinct)}")
    if not distinct:
        warnings.warn(
            f"{path.name!r}: POINT:UNITS is missing (or not text); assuming mm (the C3D default)",
            KinelabWarning,
            stacklevel=4,
        )
        return "mm", 1.0
    unit = distinct[0]
    if unit.lower() not in _UNITS:
        raise FileReadError(
            path, f"unknown POINT:UNITS {unit!r}; kinelab reads mm, m, cm, dm, um, in and ft"
        )
    units, factor = _UNITS[unit.lower()]
    if factor != 1.0:
        warnings.warn(
            f"{path.name!r}: positions were stored in {unit!r}; converted to mm (x {factor:g})",
            KinelabWarning,
            stacklevel=4,
        )
    return units, factor


def _to_dataset(
    path: Path,
    positions: np.ndarray,
    raw_labels: Sequence[str],
    rate: float,
    units: str,
    factor: float,
    *,
    first_frame: int,
    zeros_are_missing: bool,
    strip_subject: bool,
) -> xr.Dataset:
    """Apply kinelab's rules to decoded positions (frames, points, 3), from either engine.

    ``positions`` (a fresh array, modified in place) is NaN where the file marks a point
    invalid; a point with any non-finite coordinate, and with ``zeros_are_missing`` a point
    at exactly (0, 0, 0), becomes NaN as a whole; then the unit factor is applied.
    """
    # A few thousand frames at a time (cache-sized), one comparison per axis: about 3x
    # faster on long files than whole-array reductions over the 3-long last axis.
    step = max(1, _RULE_VALUES // max(1, positions.shape[1] * 3))
    for start in range(0, positions.shape[0], step):
        block = positions[start : start + step]
        finite = np.isfinite(block)
        missing = ~(finite[..., 0] & finite[..., 1] & finite[..., 2])
        if zeros_are_missing:
            zero = block == 0.0
            missing |= zero[..., 0] & zero[..., 1] & zero[..., 2]
        block[missing] = np.nan
        if factor != 1.0:
            block *= factor
    labels, subjects = _labels(path, raw_labels, strip_subject)
    return make_positions(
        positions,
        labels,
        rate,
        units=units,
        source=path.name,
        format="c3d",
        attrs={"first_frame": int(first_frame), "subjects": subjects},
    )


def _labels(path: Path, raw: Sequence[str], strip_subject: bool) -> tuple[list[str], list[str]]:
    """Trim, strip a common subject prefix, name empty labels and make labels unique."""
    labels = [label.replace("\x00", " ").strip() for label in raw]
    prefixes = [label.split(":", 1)[0].strip() if ":" in label else None for label in labels]
    subjects = list(dict.fromkeys(p for p in prefixes if p))
    if strip_subject and len(subjects) == 1 and all(p == subjects[0] for p in prefixes):
        stripped = [label.split(":", 1)[1].strip() for label in labels]
        if all(stripped):
            labels = stripped

    renamed: list[str] = []
    empty = [i for i, label in enumerate(labels) if not label]
    for i in empty:
        labels[i] = f"point_{i + 1}"
    taken = set(labels)
    seen: set[str] = set()
    for i, label in enumerate(labels):
        if label not in seen:
            seen.add(label)
            continue
        k = 2
        while f"{label}_{k}" in taken:
            k += 1
        labels[i] = f"{label}_{k}"
        taken.add(labels[i])
        seen.add(labels[i])
        if label not in renamed:
            renamed.append(label)
    notes = []
    if renamed:
        notes.append(f"duplicate labels made unique with _2, _3 ... suffixes: {', '.join(renamed)}")
    if empty:
        shown = ", ".join(f"point_{i + 1}" for i in empty[:5]) + (" ..." if len(empty) > 5 else "")
        notes.append(f"{len(empty)} empty label(s) named {shown}")
    if notes:
        warnings.warn(f"{path.name!r}: {'; '.join(notes)}", KinelabWarning, stacklevel=4)
    return labels, subjects


# --------------------------------------------------------------------------------------
# The ezc3d engine: what ezc3d 1.7.2 needs checked before it sees a file.

# Parameters ezc3d reads as a single number without checking that one is there.
_SCALARS = (
    ("POINT", "USED"),
    ("POINT", "FRAMES"),
    ("POINT", "SCALE"),
    ("POINT", "RATE"),
    ("POINT", "DATA_START"),
    ("ANALOG", "USED"),
    ("ANALOG", "RATE"),
    ("ANALOG", "GEN_SCALE"),
    ("ROTATION", "USED"),
    ("ROTATION", "RATIO"),
    ("ROTATION", "RATE"),
    ("ROTATION", "DATA_START"),
)
# Of those, the counts and block numbers (non-negative integers).
_COUNTS = {
    ("POINT", "USED"),
    ("POINT", "FRAMES"),
    ("POINT", "DATA_START"),
    ("ANALOG", "USED"),
    ("ROTATION", "USED"),
    ("ROTATION", "RATIO"),
    ("ROTATION", "DATA_START"),
}


def _numbers(c3d: C3DFile, group: str, name: str) -> np.ndarray | None:
    """A numeric parameter's values as ezc3d reads them (float64, flat).

    16-bit integers are read as unsigned words; None if the parameter is absent; a text
    parameter gives no values. Names are compared ignoring case.
    """
    value = binary.get_parameter(c3d.parameters, group, name)
    if value is None:
        return None
    if isinstance(value, list):
        return np.empty(0)
    values = np.ravel(np.asarray(value, dtype=np.float64))
    kind = next(
        (k for (g, n), k in c3d.types.items() if (g.upper(), n.upper()) == (group, name)), None
    )
    return values % 65536 if kind == 2 else values


def _check_for_ezc3d(path: Path, c3d: C3DFile, layout: PointLayout) -> None:
    """Refuse what would make ezc3d 1.7.2 crash, hang, allocate gigabytes or misread.

    Run after :func:`kinelab.io.c3d.decoder.point_layout` (``counts="parameters"``, the
    record ezc3d reads) has checked that the frames fit in the file.
    """
    header = c3d.header
    if header["processor"] == "mips":
        raise FileReadError(
            path,
            "MIPS (SGI, big-endian) processor type is not supported by ezc3d; "
            "read it with engine='fast' (the default, 'auto', does)",
        )
    if c3d.quirks:
        raise FileReadError(path, f"not safe to give to ezc3d: {c3d.quirks[0]}")
    for group, name in _SCALARS:
        values = _numbers(c3d, group, name)
        if values is None:
            continue
        if values.size == 0 or not np.isfinite(values[0]):
            raise FileReadError(path, f"corrupt parameter {group}:{name} (no numeric value)")
        counted = (group, name) in _COUNTS
        if ((counted or name == "RATE") and values[0] < 0) or (counted and values[0] >= 2**31):
            raise FileReadError(path, f"corrupt parameter {group}:{name} = {values[0]:g}")
    # ezc3d decides between integer and float storage on POINT:SCALE alone (-1 if absent).
    if _numbers(c3d, "POINT", "SCALE") is None and not layout.is_float:
        raise FileReadError(path, "missing parameter POINT:SCALE for integer-stored points")
    # ezc3d reads the data from the header's block, never from POINT:DATA_START.
    if header["data_block"] <= header["parameter_block"]:
        raise FileReadError(
            path,
            f"corrupt header: the data section is said to start at block "
            f"{header['data_block']} (ezc3d reads no other)",
        )

    # ezc3d builds one object per analog sub-frame and sample even when no channel is
    # used, and indexes the per-channel scale and offset arrays up to ANALOG:USED.
    used = _numbers(c3d, "ANALOG", "USED")
    analogs = int(used[0]) if used is not None else 0
    analog_rate = _numbers(c3d, "ANALOG", "RATE")
    rate = binary.point_rate(c3d)
    ratio = binary.rate_ratio(analog_rate[0], rate) if analog_rate is not None else None
    subframes = max(int(header["analog_samples_per_frame"]), ratio or 0)
    for name in ("SCALE", "OFFSET") if analogs > 0 else ():
        count = 0
        for suffix in ["", *map(str, range(2, 1000))]:
            more = _numbers(c3d, "ANALOG", name + suffix)
            if more is None:
                break
            count += more.size
        if count < analogs:
            raise FileReadError(
                path,
                f"corrupt parameter ANALOG:{name}: {count} values for {analogs} analog channels",
            )
    # ezc3d's frame count: POINT:FRAMES when non-zero, else the header's.
    frames = _numbers(c3d, "POINT", "FRAMES")
    declared = (int(frames[0]) & 0xFFFF if frames is not None else 0) or layout.frames
    if declared * subframes * (64 + 48 * analogs) > max(64 << 20, 16 * header["file_size"]):
        raise FileReadError(
            path,
            f"corrupt analog parameters: {subframes} analog sub-frames per frame "
            f"(ANALOG:RATE {analog_rate[0] if analog_rate is not None else 0:g} Hz, "
            f"POINT:RATE {rate:g} Hz)",
        )
    available, partial = divmod(header["file_size"] - layout.offset, layout.stride)
    if declared > available and (partial or available == 0):
        raise FileReadError(
            path,
            f"truncated inside the data section: POINT:FRAMES says {declared} frames of "
            f"{layout.stride} bytes from byte {layout.offset}, but the file "
            f"({header['file_size']} bytes) ends inside frame {available + 1}",
        )
    rotations = _numbers(c3d, "ROTATION", "USED")
    if rotations is not None and rotations[0] > 0:
        _check_rotations(path, c3d, int(rotations[0]), declared, rate)


def _check_rotations(path: Path, c3d: C3DFile, used: int, n_frames: int, rate: float) -> None:
    ratio_value = _numbers(c3d, "ROTATION", "RATIO")
    rate_value = _numbers(c3d, "ROTATION", "RATE")
    start_value = _numbers(c3d, "ROTATION", "DATA_START")
    ratio = int(ratio_value[0]) if ratio_value is not None else 1
    rotation_rate = rate_value[0] if rate_value is not None else 0.0
    ratio = max(ratio, binary.rate_ratio(rotation_rate, rate) or 0, 1)
    start = int(start_value[0]) if start_value is not None else 0
    if start < 2:
        raise FileReadError(path, f"corrupt parameter ROTATION:DATA_START ({start})")
    # A 4x4 matrix and a reliability value, float32, per rotation and sub-frame.
    needed = (start - 1) * BLOCK + used * ratio * n_frames * 17 * 4
    if needed > c3d.header["file_size"]:
        raise FileReadError(
            path,
            f"truncated inside the rotation data ({c3d.header['file_size']} bytes, "
            f"{needed} needed)",
        )


def _ezc3d_positions(path: Path, c3d: C3DFile, layout: PointLayout) -> np.ndarray:
    """Let ezc3d decode the (checked) file: positions (frames, points, 3), NaN if invalid."""
    _check_for_ezc3d(path, c3d, layout)
    try:
        from ezc3d import ezc3d as swig
    except ImportError as exc:  # pragma: no cover - ezc3d is a dependency
        raise FileReadError(
            path, "reading C3D with engine='ezc3d' needs the ezc3d package (pip install ezc3d)"
        ) from exc
    try:
        reader = swig.c3d(str(path), swig.Options(False, False))
        points = np.asarray(reader.get_points())
        residuals = np.asarray(reader.get_point_residuals())
    except Exception as exc:  # ezc3d raises RuntimeError, OSError, ValueError ...
        raise FileReadError(path, f"ezc3d cannot decode the file: {exc}") from None
    expected = (4, layout.points, layout.frames)
    if points.shape != expected or residuals.shape != (1,) + expected[1:]:
        raise FileReadError(
            path,
            f"ezc3d decoded {points.shape[1:]} (points, frames) where the parameters declare "
            f"{expected[1:]}",
        )
    positions = np.transpose(points[:3], (2, 1, 0)).astype(np.float64)  # (frames, points, 3)
    with np.errstate(invalid="ignore"):
        positions[residuals[0].T < 0] = np.nan
    return positions


# --------------------------------------------------------------------------------------
# Writing.


@register_writer(".c3d")
def write_c3d(ds: xr.Dataset, path: str | os.PathLike[str], /) -> None:
    """Write a position dataset as a floating-point (Intel) C3D file of 3-D points.

    Parameters
    ----------
    ds : xarray.Dataset
        A valid position dataset; positions are stored as float32 in ``attrs["units"]``
        (mm or m), at ``attrs["rate"]`` Hz (stored as float32). ``attrs["first_frame"]``
        (1-based), when present, goes into the header.
    path : str or os.PathLike
        The file to write (:func:`kinelab.save` passes a temporary path, then renames it).

    Raises
    ------
    kinelab.OutputError
        If the dataset has more than :data:`MAX_FRAMES` (65 535) frames, which C3D (and
        ezc3d's writer) cannot store, or a label longer than 255 bytes, or ezc3d fails.

    Notes
    -----
    A sample with any NaN coordinate is written as a missing point: coordinates 0 and
    residual -1, which :func:`read_c3d` reads back as NaN. Valid points get residual 0.
    Labels are written as they are (a stripped subject prefix is not restored). The output
    is deterministic: the same dataset always gives the same bytes.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from kinelab import make_positions
    >>> ds = make_positions(np.ones((4, 1, 3)), ["A"], rate=100.0)
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "a.c3d"
    >>> write_c3d(ds, out)
    >>> out.read_bytes()[1] == 0x50
    True
    """
    validate_positions(ds)
    path = Path(path)
    shown = _target_name(path)
    pos = np.asarray(ds["position"].values, dtype=np.float64)
    n_frames, n_points, _ = pos.shape
    if n_frames > MAX_FRAMES:
        raise OutputError(
            f"{shown!r}: {n_frames} frames is more than C3D can store ({MAX_FRAMES}); "
            "split the recording or save it as .nc"
        )
    labels = [str(m) for m in ds["marker"].values]
    too_long = [m for m in labels if len(m.encode("utf-8")) > 255]
    if too_long:
        raise OutputError(f"{shown!r}: label(s) longer than 255 bytes: {too_long[0][:40]}...")
    first_frame = ds.attrs.get("first_frame", 1)
    try:
        first_frame = int(first_frame)
    except (TypeError, ValueError):
        first_frame = 1
    first_frame = min(max(first_frame, 1), MAX_FRAMES - n_frames + 1)

    missing = ~np.all(np.isfinite(pos), axis=-1)  # (frames, points)
    points = np.ones((4, n_points, n_frames), dtype=np.float64)
    points[:3] = np.where(missing[..., None], 0.0, pos).transpose(2, 1, 0)
    residuals = np.where(missing, -1.0, 0.0).T[None, :, :]

    import ezc3d

    c3d = ezc3d.c3d()
    point = c3d["parameters"]["POINT"]
    point["RATE"]["value"] = [float(ds.attrs["rate"])]
    point["LABELS"]["value"] = labels
    point["DESCRIPTIONS"]["value"] = [""] * n_points
    point["UNITS"]["value"] = [str(ds.attrs["units"])]
    c3d["header"]["points"]["first_frame"] = first_frame - 1  # ezc3d counts from 0
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"] = {
        "residuals": residuals,
        "camera_masks": np.zeros((7, n_points, n_frames), dtype=bool),
    }
    # ezc3d appends ".c3d" to any other file name, so write in a private folder and copy.
    with tempfile.TemporaryDirectory(prefix="kinelab-c3d-") as folder:
        out = os.path.join(folder, "out.c3d")
        try:
            c3d.write(out)
        except Exception as exc:
            raise OutputError(f"{shown!r}: ezc3d could not write the C3D file: {exc}") from None
        shutil.copyfile(out, path)


def _target_name(path: Path) -> str:
    """The file the user asked for, when ``path`` is :func:`kinelab.save`'s temporary file.

    ``atomic_path`` names it ``.<name>.<random>.part`` beside the target.
    """
    name = path.name
    if name.startswith(".") and name.endswith(".part") and name.count(".") >= 3:
        return str(path.with_name(name[1:-5].rsplit(".", 1)[0]))
    return str(path)

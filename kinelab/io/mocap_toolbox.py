"""MoCap Toolbox reader: MATLAB ``.mat`` files holding MoCap Toolbox data structures.

The MoCap Toolbox (University of Jyväskylä) keeps a recording in a MATLAB struct with
fields ``type`` (``'MoCap data'``), ``filename``, ``nFrames``, ``nCameras``, ``nMarkers``,
``freq`` (Hz), ``nAnalog``, ``anaFreq``, ``timederOrder`` (0 = positions, 1 = velocities,
2 = accelerations), ``markerName``, ``data`` (nFrames × 3·nMarkers: x, y, z of marker 1,
then marker 2, …), ``analogdata`` and ``other``. A ``.mat`` file may hold several such
structs (and other variables); choose one with ``name=``.

Only MATLAB v5/v7 MAT-files are read (through :func:`scipy.io.loadmat`); v7.3 files are
HDF5 and are refused with a hint to re-save them with ``save(..., '-v7')``.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import FileReadError, KinelabWarning, ValidationError
from kinelab.io.registry import register_reader
from kinelab.model.positions import make_positions

__all__ = ["read_mocap_toolbox", "mocap_structs"]

_MAT5_MAGIC = b"MATLAB 5.0 MAT-file"

# Length units the toolbox (or a user) may record, and the data-model unit + factor they map to.
_UNIT_ALIASES: dict[str, tuple[str, float]] = {
    "mm": ("mm", 1.0),
    "millimeter": ("mm", 1.0),
    "millimeters": ("mm", 1.0),
    "millimetre": ("mm", 1.0),
    "millimetres": ("mm", 1.0),
    "cm": ("mm", 10.0),
    "centimeter": ("mm", 10.0),
    "centimeters": ("mm", 10.0),
    "centimetre": ("mm", 10.0),
    "centimetres": ("mm", 10.0),
    "m": ("m", 1.0),
    "meter": ("m", 1.0),
    "meters": ("m", 1.0),
    "metre": ("m", 1.0),
    "metres": ("m", 1.0),
}


def _sniff(head: bytes) -> bool:
    return head.startswith(_MAT5_MAGIC) or head.startswith(b"MATLAB 7.3 MAT-file")


def _load_mat(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            head = fh.read(128)
    except OSError as exc:
        raise FileReadError(path, f"cannot open: {exc.strerror or exc}") from exc
    if head.startswith(b"MATLAB 7.3") or head.startswith(b"\x89HDF"):
        raise FileReadError(
            path,
            "MATLAB v7.3 (HDF5) MAT-file: not supported; re-save it in MATLAB with "
            "save(filename, 'name', '-v7')",
        )
    if len(head) < 128 or head[126:128] not in (b"IM", b"MI"):
        # Checked before scipy sees the file: scipy would otherwise try MAT v4 and allocate
        # arrays from whatever the first bytes say (184 MB for a 156 kB C3D named .mat).
        raise FileReadError(
            path, "not a MATLAB MAT-file (no v5/v7 MAT-file header with an endian indicator)"
        )
    import scipy.io

    try:
        return scipy.io.loadmat(
            path, squeeze_me=True, struct_as_record=False, chars_as_strings=True
        )
    except NotImplementedError as exc:
        raise FileReadError(path, f"unsupported MAT-file: {exc}") from exc
    except Exception as exc:  # scipy raises MatReadError, OSError, ValueError, zlib.error, ...
        if not head.startswith(_MAT5_MAGIC):
            raise FileReadError(
                path, "not a MATLAB MAT-file (no 'MATLAB 5.0 MAT-file' header)"
            ) from exc
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise FileReadError(
            path, f"cannot read MAT-file (truncated or corrupt?): {reason:.160}"
        ) from exc


def _is_mocap(value: Any) -> bool:
    return hasattr(value, "_fieldnames") and getattr(value, "type", None) == "MoCap data"


def _derivative_order(struct: Any) -> int | None:
    order = getattr(struct, "timederOrder", 0)
    try:
        return int(np.asarray(order).item()) if np.size(order) else 0
    except (TypeError, ValueError):
        return None


def _is_positions(struct: Any) -> bool:
    names = getattr(struct, "markerName", None)
    return _derivative_order(struct) == 0 and names is not None and np.size(names) > 0


def mocap_structs(contents: dict[str, Any]) -> list[str]:
    """Names of the MoCap Toolbox marker-position structs in a loaded MAT-file.

    Parameters
    ----------
    contents : dict
        What ``scipy.io.loadmat(..., squeeze_me=True, struct_as_record=False)`` returned.

    Returns
    -------
    list of str
        Variables of ``type == 'MoCap data'`` with ``timederOrder == 0`` (positions, not
        velocities or accelerations) and marker names, in file order.

    Examples
    --------
    >>> import tempfile, numpy as np, scipy.io
    >>> from pathlib import Path
    >>> walk = {"type": "MoCap data", "filename": "walk.tsv", "nFrames": 2, "nCameras": 8,
    ...         "nMarkers": 1, "freq": 60, "nAnalog": 0, "anaFreq": 0, "timederOrder": 0,
    ...         "markerName": np.array(["Head"], dtype=object),
    ...         "data": np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]),
    ...         "analogdata": np.zeros((0, 0)), "other": {}}
    >>> velocity = dict(walk, timederOrder=1)  # mcvelocity's output: not positions
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "walk.mat"
    ...     scipy.io.savemat(path, {"walk": walk, "walk_v": velocity, "note": "take 1"})
    ...     contents = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    >>> mocap_structs(contents)
    ['walk']
    """
    return [
        key
        for key, value in contents.items()
        if not key.startswith("__") and _is_mocap(value) and _is_positions(value)
    ]


def _field(path: Path, name: str, struct: Any, field: str) -> Any:
    if field not in getattr(struct, "_fieldnames", ()):
        raise FileReadError(path, f"MoCap struct {name!r} has no field {field!r}")
    return getattr(struct, field)


def _units(path: Path, name: str, struct: Any) -> tuple[str, float]:
    """Data-model unit of a struct and the factor that converts its data to it."""
    recorded: Any = getattr(struct, "units", None)
    other = getattr(struct, "other", None)
    if recorded is None and hasattr(other, "_fieldnames"):
        recorded = getattr(other, "units", None)
    if recorded is None or (not isinstance(recorded, str) and np.size(recorded) == 0):
        return "mm", 1.0
    text = str(recorded).strip()
    key = text.lower()
    if key not in _UNIT_ALIASES:
        raise FileReadError(
            path, f"MoCap struct {name!r}: length unit {text!r} not understood (mm, cm or m)"
        )
    return _UNIT_ALIASES[key]


def _scalar(value: Any) -> float | None:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return float(array.item()) if array.size == 1 else None


@register_reader(
    "mocap_toolbox",
    (".mat",),
    sniff=_sniff,
    description="MoCap Toolbox MATLAB struct (v5/v7 .mat; choose a struct with name=)",
)
def read_mocap_toolbox(path: Path, /, *, name: str | None = None) -> xr.Dataset:
    """Read one MoCap Toolbox marker struct from a MATLAB ``.mat`` file.

    Parameters
    ----------
    path : pathlib.Path
        A MATLAB v5/v7 MAT-file.
    name : str, optional
        The MATLAB variable to read (e.g. ``"dance1"``). Needed when the file holds more
        than one marker-position struct.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` at ``freq`` Hz, in millimetres (the toolbox's
        convention) unless the struct records other units in a ``units`` field (or
        ``other.units``): centimetres are converted to mm, metres kept. NaN samples are
        missing data, as in the toolbox. Attributes ``mat_variable`` (the struct's name),
        ``original_file`` (its ``filename`` field) and ``n_cameras`` (when recorded).

    Raises
    ------
    kinelab.FileReadError
        For a file that is not a v5/v7 MAT-file (v7.3/HDF5 included), is truncated, holds
        no marker struct, or holds several and ``name`` is missing or wrong (the message
        lists the structs available), or a struct whose fields disagree.

    Notes
    -----
    Structs of ``type 'MoCap data'`` with ``timederOrder`` > 0 (velocities, accelerations,
    such as the demo file's Wii accelerometer data) are not positions and are not offered.
    Analog data are not read.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, scipy.io, kinelab
    >>> walk = {"type": "MoCap data", "filename": "walk.tsv", "nFrames": 2, "nCameras": 8,
    ...         "nMarkers": 1, "freq": 60, "nAnalog": 0, "anaFreq": 0, "timederOrder": 0,
    ...         "markerName": np.array(["Head"], dtype=object),
    ...         "data": np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]),
    ...         "analogdata": np.zeros((0, 0)), "other": {}}
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "walk.mat"
    >>> scipy.io.savemat(path, {"walk": walk})
    >>> ds = kinelab.load(path)
    >>> ds.attrs["rate"], ds.attrs["units"], ds.position.values[1, 0].tolist()
    (60.0, 'mm', [4.0, 5.0, 6.0])
    """
    path = Path(path)
    contents = _load_mat(path)
    variables = [k for k in contents if not k.startswith("__")]
    available = mocap_structs(contents)
    if name is None:
        if len(available) == 1:
            name = available[0]
        elif available:
            raise FileReadError(
                path,
                f"holds {len(available)} MoCap Toolbox structs ({', '.join(available)}); "
                "choose one with name=...",
            )
        else:
            raise FileReadError(
                path,
                "no MoCap Toolbox marker data (a struct with type 'MoCap data' and "
                f"timederOrder 0) among its variables: {', '.join(variables) or 'none'}",
            )
    elif name not in available:
        listed = ", ".join(available) or "none"
        if name in contents and _is_mocap(contents[name]):
            order = _derivative_order(contents[name])
            why = (
                f"{name!r} is not marker positions (timederOrder={order})"
                if order != 0
                else f"{name!r} has no marker names"
            )
        elif name in contents:
            why = f"{name!r} is not a MoCap Toolbox struct"
        else:
            why = f"no variable {name!r}"
        raise FileReadError(path, f"{why}; marker structs in the file: {listed}")
    struct = contents[name]

    names_field = _field(path, name, struct, "markerName")
    markers = [names_field] if isinstance(names_field, str) else list(np.ravel(names_field))
    if not all(isinstance(m, str) for m in markers):
        raise FileReadError(path, f"MoCap struct {name!r}: markerName is not a list of strings")
    markers = [m.strip() for m in markers]
    n_markers = len(markers)
    try:
        data = np.asarray(_field(path, name, struct, "data"), dtype=np.float64)
    except (TypeError, ValueError):
        raise FileReadError(path, f"MoCap struct {name!r}: data is not numeric") from None
    if data.ndim == 1 and data.size == 3 * n_markers:  # squeeze_me turned 1 frame into 1-D
        data = data.reshape(1, -1)
    if data.ndim != 2 or data.shape[1] != 3 * n_markers or data.shape[0] == 0:
        raise FileReadError(
            path,
            f"MoCap struct {name!r}: data has shape {data.shape}, expected "
            f"(frames, {3 * n_markers}) for {n_markers} markers",
        )
    declared = _scalar(getattr(struct, "nMarkers", n_markers))
    if declared is not None and int(declared) != n_markers:
        raise FileReadError(
            path, f"MoCap struct {name!r}: nMarkers is {int(declared)} but {n_markers} names"
        )
    n_frames = _scalar(getattr(struct, "nFrames", data.shape[0]))
    if n_frames is not None and int(n_frames) != data.shape[0]:
        warnings.warn(
            f"{str(path)!r}: MoCap struct {name!r} says nFrames={int(n_frames)} but data has "
            f"{data.shape[0]} rows; using the data",
            KinelabWarning,
            stacklevel=2,
        )
    rate = _scalar(_field(path, name, struct, "freq"))
    if rate is None or not (np.isfinite(rate) and rate > 0):
        raise FileReadError(
            path, f"MoCap struct {name!r}: freq must be a rate > 0 Hz, got {struct.freq!r}"
        )
    units, factor = _units(path, name, struct)
    attrs: dict[str, Any] = {"mat_variable": name}
    original = getattr(struct, "filename", None)
    if isinstance(original, str):
        attrs["original_file"] = original
    cameras = _scalar(getattr(struct, "nCameras", None))
    if cameras is not None and np.isfinite(cameras):
        attrs["n_cameras"] = int(cameras)
    try:
        return make_positions(
            data.reshape(data.shape[0], n_markers, 3) * factor,
            markers,
            rate,
            units=units,
            source=path.name,
            format="mocap_toolbox",
            attrs=attrs,
        )
    except ValidationError as exc:
        raise FileReadError(path, f"MoCap struct {name!r}: {'; '.join(exc.problems)}") from exc

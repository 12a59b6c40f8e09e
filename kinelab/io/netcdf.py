"""netCDF-4 reader and writer: kinelab's lossless storage format.

``kinelab.save(ds, "trial.nc")`` writes a position dataset as netCDF-4 (HDF5, through
:mod:`h5netcdf`); ``kinelab.load("trial.nc")`` gives back a dataset for which
``xarray.testing.assert_identical`` holds: the same float values (NaN included), the same
coordinates (marker labels in any script, time in float64 seconds, bit for bit) and the same
attributes on the dataset and on every variable.

Attribute encoding
------------------
netCDF attributes hold strings, numbers and 1-D arrays of one type only. So that every
attribute comes back as it was saved, :func:`encode_attr` stores

- ``str`` (without NUL characters or lone surrogates), ``int`` (64-bit range) and ``float``
  values as themselves;
- lists (or tuples, 1-D arrays) of two or more items that are all ``str``, all ``int`` or
  all ``float`` as a netCDF array attribute;
- everything else (``bool``, ``None``, ``dict``, empty or one-item lists, mixed lists,
  nested lists, strings that start with ``"json:"`` or hold NUL) as a string
  ``"json:" + json.dumps(value)``.

:func:`decode_attr` reverses this on load (array attributes become Python lists again, numpy
scalars Python numbers). Tuples come back as lists. Attribute names that netCDF or xarray
keep for themselves (starting with ``_``, ``coordinates``, ``scale_factor``, ``add_offset``,
``missing_value``, and HDF5's ``CLASS``, ``NAME``, ``DIMENSION_LIST``, ``REFERENCE_LIST``)
are refused with :class:`kinelab.OutputError` rather than silently lost or reinterpreted.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import FileReadError, KinelabError, OutputError, ValidationError
from kinelab.io.registry import register_reader
from kinelab.io.writers import register_writer
from kinelab.model.contracts import validate_positions

__all__ = ["read_netcdf", "write_netcdf", "encode_attr", "decode_attr", "JSON_PREFIX"]

#: Prefix of an attribute string that holds a JSON-encoded value.
JSON_PREFIX = "json:"

_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1

# Names netCDF/HDF5/xarray give a meaning to; an attribute called so would be lost or would
# change how the data are decoded.
_RESERVED_NAMES = frozenset(
    {
        "CLASS",
        "NAME",
        "DIMENSION_LIST",
        "REFERENCE_LIST",
        "coordinates",
        "scale_factor",
        "add_offset",
        "missing_value",
    }
)

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_NETCDF3_SIGNATURE = b"CDF"


def _sniff(head: bytes) -> bool:
    return head.startswith(_HDF5_SIGNATURE) or head[:4] in (b"CDF\x01", b"CDF\x02", b"CDF\x05")


def _is_plain_str(value: Any) -> bool:
    if not isinstance(value, str) or "\x00" in value or value.startswith(JSON_PREFIX):
        return False
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:  # lone surrogates
        return False
    return True


def _is_int(value: Any) -> bool:
    return (
        isinstance(value, (int, np.integer))
        and not isinstance(value, (bool, np.bool_))
        and _INT64_MIN <= int(value) <= _INT64_MAX
    )


def _json_default(value: Any) -> Any:
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot store a {type(value).__name__} value in a netCDF attribute")


def _to_json(value: Any) -> str:
    try:
        text = json.dumps(value, ensure_ascii=True, allow_nan=True, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise OutputError(f"attribute value {value!r:.80}: {exc}") from exc
    return JSON_PREFIX + text


def encode_attr(value: Any) -> Any:
    """Return the netCDF-storable form of one attribute value (see the module notes).

    Parameters
    ----------
    value : str, int, float, bool, None, list, tuple, dict or 1-D numpy array
        The attribute value (no units: it is stored as given).

    Returns
    -------
    str, int, float or numpy.ndarray
        What to write; :func:`decode_attr` turns it back into ``value``.

    Raises
    ------
    kinelab.OutputError
        For a value JSON cannot represent (e.g. a complex number or an object).

    Examples
    --------
    >>> encode_attr(True)
    'json:true'
    >>> encode_attr(["Hips", "Spine"])
    array(['Hips', 'Spine'], dtype=object)
    >>> decode_attr(encode_attr({"gap": None}))
    {'gap': None}
    """
    if isinstance(value, (bool, np.bool_)) or value is None or isinstance(value, dict):
        return _to_json(value)
    if isinstance(value, str):
        return value if _is_plain_str(value) else _to_json(value)
    if isinstance(value, (int, np.integer)):
        return int(value) if _is_int(value) else _to_json(int(value))
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, np.ndarray):
        if value.ndim != 1:
            return _to_json(value.tolist())
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = list(value)
        if len(items) >= 2:
            if all(_is_plain_str(x) for x in items):
                return np.array(items, dtype=object)
            if all(_is_int(x) for x in items):
                return np.array([int(x) for x in items], dtype=np.int64)
            if all(isinstance(x, (float, np.floating)) for x in items):
                return np.array([float(x) for x in items], dtype=np.float64)
        return _to_json(items)
    return _to_json(value)


def decode_attr(value: Any) -> Any:
    """Return the Python value of an attribute read from netCDF (inverse of :func:`encode_attr`).

    Parameters
    ----------
    value : str, bytes, number or numpy.ndarray
        The attribute as xarray reads it.

    Returns
    -------
    object
        ``json:`` strings decoded, arrays as lists, numpy scalars as Python numbers. A string
        that starts with ``json:`` but is not valid JSON is returned unchanged.

    Examples
    --------
    >>> decode_attr("json:[1, 2.5]")
    [1, 2.5]
    >>> decode_attr(np.array([1, 2]))
    [1, 2]
    """
    if isinstance(value, bytes):
        value = value.decode("utf-8", errors="replace")
    if isinstance(value, str):
        if value.startswith(JSON_PREFIX):
            try:
                return json.loads(value[len(JSON_PREFIX) :])
            except ValueError:
                return value
        return value
    if isinstance(value, np.ndarray):
        value = value.tolist() if value.ndim else value.item()
        if not isinstance(value, list):
            return decode_attr(value)
    if isinstance(value, (list, tuple)):
        return [
            x.decode("utf-8", errors="replace") if isinstance(x, bytes) else _py_scalar(x)
            for x in value
        ]
    return _py_scalar(value)


def _py_scalar(value: Any) -> Any:
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _encode_attrs(attrs: dict[Any, Any], where: str) -> dict[str, Any]:
    out = {}
    for key, value in attrs.items():
        if not isinstance(key, str) or not key:
            raise OutputError(f"{where}: attribute names must be non-empty strings, got {key!r}")
        if key.startswith("_") or key in _RESERVED_NAMES:
            raise OutputError(
                f"{where}: attribute name {key!r} is reserved by netCDF/xarray; rename it"
            )
        out[key] = encode_attr(value)
    return out


def _check_strings(ds: xr.Dataset, path: Path) -> None:
    for name, var in ds.variables.items():
        if var.dtype.kind in "OU" and var.size:
            flat = np.asarray(var.values, dtype=object).ravel()
            if any(isinstance(s, str) and "\x00" in s for s in flat):
                raise OutputError(
                    f"{str(path)!r}: variable {name!r} holds strings with NUL characters, "
                    "which netCDF cannot store"
                )


@register_writer(".nc")
def write_netcdf(ds: xr.Dataset, path: Path) -> None:
    """Write a position dataset to a netCDF-4 file, losslessly.

    Usually called through ``kinelab.save(ds, "name.nc")``, which validates the dataset and
    makes the write atomic.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset (positions in its ``units``, time in seconds). It is not modified.
    path : pathlib.Path
        File to write (netCDF-4/HDF5 via h5netcdf).

    Raises
    ------
    kinelab.OutputError
        If an attribute name is reserved, a value cannot be encoded, or strings hold NUL.

    Notes
    -----
    Values are stored in their own dtype (float64 stays float64, no packing or compression),
    with no ``_FillValue`` (NaN is stored as NaN). Attributes are encoded by
    :func:`encode_attr`. Any ``encoding`` carried over from an earlier read is dropped.

    Examples
    --------
    >>> import tempfile, numpy as np, kinelab
    >>> from pathlib import Path
    >>> ds = kinelab.make_positions(np.ones((2, 1, 3)), ["Hand"], rate=60.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_netcdf(ds, Path(tmp) / "a.nc")
    ...     back = read_netcdf(Path(tmp) / "a.nc")
    >>> back.identical(ds), back.attrs["rate"]
    (True, 60.0)
    """
    path = Path(path)
    _check_strings(ds, path)
    out = ds.copy(deep=False)
    out.attrs = _encode_attrs(ds.attrs, f"{str(path)!r}: dataset")
    out.encoding = {}
    encoding: dict[str, dict[str, Any]] = {}
    for name, var in out.variables.items():
        var.attrs = _encode_attrs(ds.variables[name].attrs, f"{str(path)!r}: variable {name!r}")
        var.encoding = {}
        if var.dtype.kind in "fiucb":
            encoding[str(name)] = {"_FillValue": None}
    try:
        out.to_netcdf(path, engine="h5netcdf", format="NETCDF4", encoding=encoding)
    except KinelabError:
        raise
    except (OSError, ValueError, TypeError) as exc:
        raise OutputError(f"{str(path)!r}: cannot write netCDF: {exc}") from exc


def read_netcdf(path: Path) -> xr.Dataset:
    """Read a position dataset from a netCDF file written by :func:`kinelab.save`.

    Parameters
    ----------
    path : pathlib.Path
        A netCDF-4 (HDF5) file; netCDF-3 classic files are read too (through scipy).

    Returns
    -------
    xarray.Dataset
        The dataset as saved (positions in its ``units`` attr, time in seconds), all values in
        memory and the file closed; attributes decoded by :func:`decode_attr`.

    Raises
    ------
    kinelab.FileReadError
        If the file is not netCDF, is truncated or corrupt, or does not hold a valid position
        dataset (every problem is listed).

    Notes
    -----
    Times are not CF-decoded (``decode_times=False``): kinelab stores float seconds. Masking
    of a ``_FillValue`` is kept, for files written by other tools.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, kinelab
    >>> ds = kinelab.make_positions(
    ...     np.ones((2, 1, 3)), ["Hand"], rate=60.0, source="a.c3d", format="c3d"
    ... )
    >>> out = kinelab.save(ds, pathlib.Path(tempfile.mkdtemp()) / "a.nc")
    >>> kinelab.load(out).identical(ds)
    True
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise FileReadError(path, f"cannot open: {exc.strerror or exc}") from exc
    if head.startswith(_NETCDF3_SIGNATURE):
        engine = "scipy"
    elif head.startswith(_HDF5_SIGNATURE):
        engine = "h5netcdf"
    else:
        raise FileReadError(path, "not a netCDF file (no netCDF-4/HDF5 or netCDF-3 signature)")
    try:
        ds = xr.load_dataset(path, engine=engine, decode_times=False, decode_timedelta=False)
    except KinelabError:
        raise
    except Exception as exc:  # h5py/scipy raise many types on corrupt files
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise FileReadError(
            path, f"cannot read netCDF (truncated or corrupt?): {reason:.200}"
        ) from exc
    ds.attrs = {k: decode_attr(v) for k, v in ds.attrs.items()}
    for var in ds.variables.values():
        var.attrs = {k: decode_attr(v) for k, v in var.attrs.items()}
    ds = _strings_as_objects(ds)
    try:
        validate_positions(ds, what="position dataset")
    except ValidationError as exc:
        raise FileReadError(
            path, f"not a kinelab position dataset: {'; '.join(exc.problems)}"
        ) from exc
    return ds


def _strings_as_objects(ds: xr.Dataset) -> xr.Dataset:
    """Give fixed-width unicode coordinates back the object dtype the data model uses."""
    fixed = [name for name, var in ds.variables.items() if var.dtype.kind == "U"]
    for name in fixed:
        ds[name] = ds[name].astype(object)
    return ds


@register_reader(
    "netcdf",
    (".nc",),
    sniff=_sniff,
    description="netCDF-4 written by kinelab.save (lossless round trip)",
)
def _read(path: Path, /) -> xr.Dataset:
    return read_netcdf(path)

"""The position data model: one constructor and explicit unit conversion.

A recording is an :class:`xarray.Dataset` with one variable, ``position``, on dims
``("time", "marker", "axis")``:

- ``time``: float64 seconds; readers and :func:`make_positions` number frame *i* as
  ``i / rate`` (0-based, from the first frame). Slicing keeps the original times.
- ``marker``: unique string labels (markers, or joint centres after the joint-centre step).
- ``axis``: exactly ``["x", "y", "z"]``.
- attrs: ``rate`` (Hz, float), ``units`` (``"mm"`` or ``"m"``), ``source`` (file name or
  ``""``), ``format`` (the reader's name, or ``"array"``). Readers may add more.
- Missing samples (occlusions) are NaN.

:func:`kinelab.validate_positions` checks all of this.
"""

from __future__ import annotations

import functools
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from xarray.indexes import PandasIndex

from kinelab.model.contracts import UNITS_TO_METRES, validate_positions

__all__ = ["make_positions", "derived_positions", "to_units", "AXES"]

AXES = ("x", "y", "z")


def make_positions(
    data: Any,
    markers: Sequence[str],
    rate: float,
    *,
    units: str = "mm",
    source: str = "",
    format: str = "array",
    attrs: dict[str, Any] | None = None,
) -> xr.Dataset:
    """Build a validated position dataset from an array of marker coordinates.

    Parameters
    ----------
    data : array_like, shape (n_frames, n_markers, 3)
        Marker coordinates in ``units``; NaN marks a missing sample.
    markers : sequence of str
        One unique label per marker.
    rate : float
        Sampling rate in Hz (frames per second); frame *i* is at ``i / rate`` seconds.
    units : {"mm", "m"}, default "mm"
        Length unit of ``data``.
    source : str, optional
        Where the data came from (file name), stored in ``attrs["source"]``.
    format : str, default "array"
        Name of the reader that produced the data, stored in ``attrs["format"]``.
    attrs : dict, optional
        Further attributes (netCDF-compatible values: str, numbers, lists of those).

    Returns
    -------
    xarray.Dataset
        Variable ``position`` (float64) on ``("time", "marker", "axis")``.

    Raises
    ------
    kinelab.ValidationError
        If the result would not follow the data model; every problem is listed.

    Examples
    --------
    >>> import numpy as np
    >>> ds = make_positions(np.zeros((3, 2, 3)), ["A", "B"], rate=100.0)
    >>> ds.position.dims
    ('time', 'marker', 'axis')
    >>> ds.time.values
    array([0.  , 0.01, 0.02])
    """
    array = np.asarray(data, dtype=np.float64)
    problems = []
    if array.ndim != 3 or array.shape[-1] != 3:
        problems.append(f"data must have shape (frames, markers, 3), got {array.shape}")
    labels = [str(m) for m in markers]
    if array.ndim == 3 and len(labels) != array.shape[1]:
        problems.append(f"{len(labels)} marker labels for {array.shape[1]} markers in data")
    try:
        rate_f = float(rate)
    except (TypeError, ValueError):
        rate_f = float("nan")
        problems.append(f"rate must be a number in Hz, got {rate!r}")
    if problems:
        from kinelab.errors import ValidationError

        raise ValidationError(problems, what=f"position data{_from(source)}")
    n_frames = array.shape[0]
    if np.isfinite(rate_f) and rate_f > 0:
        time = np.arange(n_frames, dtype=np.float64) / rate_f
    else:
        time = np.arange(n_frames, dtype=np.float64)  # validator will report the rate
    all_attrs: dict[str, Any] = {
        "rate": rate_f,
        "units": units,
        "source": str(source),
        "format": str(format),
    }
    all_attrs.update(attrs or {})
    ds = xr.Dataset(
        {"position": (("time", "marker", "axis"), array)},
        coords={
            "time": ("time", time, {"units": "s"}),
            "marker": ("marker", np.array(labels, dtype=object)),
            "axis": ("axis", np.array(AXES, dtype=object)),
        },
        attrs=all_attrs,
    )
    return validate_positions(ds)


def derived_positions(
    ds: xr.Dataset,
    data: Any,
    names: Sequence[str],
    /,
    *,
    attrs: dict[str, Any],
) -> xr.Dataset:
    """Positions computed from ``ds`` (its joint centres, one subject's joints, ...).

    The result has ``ds``'s times, rate, units, source, format and ``position`` attributes;
    ``attrs`` are its other attributes.

    Parameters
    ----------
    ds : xarray.Dataset
        The position dataset the points were computed from (already validated; only its
        attributes and times are read).
    data : array_like, shape (n_frames of ``ds``, len(names), 3)
        The points, in ``ds``'s units; NaN marks a missing sample.
    names : sequence of str
        One unique label per point.
    attrs : dict
        Further attributes (netCDF-compatible values).

    Returns
    -------
    xarray.Dataset
        A validated position dataset (:func:`make_positions`).

    Raises
    ------
    kinelab.ValidationError
        If ``data`` has another number of frames than ``ds`` or the result would not
        follow the data model.

    Examples
    --------
    >>> import numpy as np
    >>> ds = make_positions(np.ones((3, 2, 3)), ["A", "B"], rate=100.0, source="trial.c3d")
    >>> mid = derived_positions(ds, ds.position.values.mean(axis=1, keepdims=True), ["AB"],
    ...                         attrs={"kind": "joints"})
    >>> list(mid.marker.values), mid.attrs["source"], mid.attrs["kind"]
    (['AB'], 'trial.c3d', 'joints')
    """
    array = np.asarray(data, dtype=np.float64)
    if array.ndim != 3 or array.shape[0] != ds.sizes["time"]:
        from kinelab.errors import ValidationError

        raise ValidationError(
            [f"{array.shape} points for {ds.sizes['time']} frames"],
            what=f"derived positions{_from(str(ds.attrs.get('source', '')))}",
        )
    labels = [str(m) for m in names]
    if array.shape[-1] != 3 or len(labels) != array.shape[1]:
        make_positions(array, labels, float(ds.attrs["rate"]))  # raises make_positions' error
    all_attrs: dict[str, Any] = {
        "rate": float(ds.attrs["rate"]),
        "units": str(ds.attrs["units"]),
        "source": str(ds.attrs.get("source", "")),
        "format": str(ds.attrs.get("format", "array")),
    }
    all_attrs.update(attrs)
    # one construction with ds's times: the dataset make_positions builds and then gives ds's
    # time coordinate (assign_coords), with its coordinates in that order (time, and any
    # other coordinate along time, last). The indexes are given, not built: ds's own for
    # its times (an xarray index is immutable, its values read-only), one kept for the axis
    # labels, a new one for the point labels only; building them was most of the cost of
    # the joints of a short recording (1.4 ms of 120 frames' 7 ms).
    marker = PandasIndex(pd.Index(np.array(labels, dtype=object), dtype=object), "marker")
    variables: dict[Hashable, xr.Variable] = dict(marker.create_variables())
    indexes: dict[Hashable, Any] = {"marker": marker, "axis": _axis_index()}
    variables.update(indexes["axis"].create_variables())
    for name in ds["time"].coords:
        if name in ds.xindexes:
            variables[name] = ds.variables[name].copy(deep=False)  # its attrs a copy
            indexes[name] = ds.xindexes[name]
        elif name == "time":  # a time coordinate without an index gets the default one
            index = PandasIndex.from_variables({name: ds.variables[name]}, options={})
            indexes[name] = index
            variables.update(index.create_variables({name: ds.variables[name].copy(deep=True)}))
        else:
            variables[name] = ds.variables[name].copy(deep=True)
    out = xr.Dataset(
        {"position": (("time", "marker", "axis"), array, dict(ds["position"].attrs))},
        coords=xr.Coordinates(variables, indexes=indexes),
        attrs=all_attrs,
    )
    return validate_positions(out)


@functools.cache
def _axis_index() -> PandasIndex:
    """The index of the ``axis`` coordinate ``["x", "y", "z"]`` (made once, immutable)."""
    return PandasIndex(pd.Index(np.array(AXES, dtype=object), dtype=object), "axis")


def _from(source: str) -> str:
    return f" from {source!r}" if source else ""


def to_units(ds: xr.Dataset, units: str, /) -> xr.Dataset:
    """Return a copy of a position dataset expressed in other length units.

    Parameters
    ----------
    ds : xarray.Dataset
        A valid position dataset.
    units : {"mm", "m"}
        Target length unit.

    Returns
    -------
    xarray.Dataset
        New dataset with ``position`` scaled and ``attrs["units"]`` set; the input is not
        modified. Returns a copy even when the units already match.

    Examples
    --------
    >>> import numpy as np
    >>> ds = make_positions(np.full((2, 1, 3), 1500.0), ["A"], rate=50.0, units="mm")
    >>> float(to_units(ds, "m").position[0, 0, 0])
    1.5
    """
    validate_positions(ds)
    if units not in UNITS_TO_METRES:
        from kinelab.errors import KinelabError

        raise KinelabError(
            f"unknown length unit {units!r}; choose one of {sorted(UNITS_TO_METRES)}"
        )
    factor = UNITS_TO_METRES[ds.attrs["units"]] / UNITS_TO_METRES[units]
    out = ds.copy(deep=True)
    if factor != 1.0:
        out["position"] = out["position"] * factor
    out["position"].attrs = dict(ds["position"].attrs)
    out.attrs = dict(ds.attrs, units=units)
    return out

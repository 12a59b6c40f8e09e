"""The data contracts: validators at the door of every public function, and table schemas.

:func:`validate_positions` collects *every* problem it finds and raises one
:class:`kinelab.ValidationError` that lists them all, so a user fixes a dataset in one go;
:func:`validate_speed` checks a speed array (steps 3-5), :func:`validate_bells` a bells
table (step 5). :data:`BELL_COLUMNS` is the schema of the bells table.
"""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from kinelab.errors import ValidationError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "validate_positions",
    "validate_speed",
    "validate_bells",
    "BELL_COLUMNS",
    "PRUNE_COLUMNS",
    "is_dask",
    "raise_if_inf",
    "UNITS_TO_METRES",
    "DIMS",
]

#: Length units of the data model and their size in metres.
UNITS_TO_METRES: dict[str, float] = {"mm": 1e-3, "m": 1.0}

#: Columns of the bells table of :func:`kinelab.find_bells` (the pipeline contract),
#: followed by the kinds of the two boundaries.
BELL_COLUMNS = (
    "joint",
    "start",
    "middle",
    "end",
    "peak_speed",
    "distance",
    "duration",
    "start_index",
    "middle_index",
    "end_index",
    "start_kind",
    "end_kind",
)

#: The columns of a bells table that :func:`kinelab.prune` needs (the first six of
#: :data:`BELL_COLUMNS`; any others are kept).
PRUNE_COLUMNS = BELL_COLUMNS[:6]

#: Dimensions of the ``position`` variable, in this order.
DIMS = ("time", "marker", "axis")

# Relative tolerance on the sampling interval: times computed as i / rate, or read from a
# file with 4-6 significant digits, must agree with 1 / rate to this precision.
_TIME_RTOL = 1e-3


def validate_positions(ds: Any, /, *, what: str | None = None) -> xr.Dataset:
    """Check that ``ds`` follows kinelab's position data model; return it unchanged.

    The checks, all made before anything is raised:

    1. ``ds`` is an :class:`xarray.Dataset` holding a variable ``position``;
    2. ``position`` has dims exactly ``("time", "marker", "axis")`` and a float dtype;
    3. ``axis`` is ``["x", "y", "z"]``; ``marker`` labels are unique non-empty strings;
    4. there is at least one frame and one marker;
    5. ``time`` is 1-D float seconds, strictly increasing, spaced ``1 / rate`` apart
       (relative tolerance 1e-3);
    6. ``attrs["rate"]`` is a finite positive number (Hz);
    7. ``attrs["units"]`` is ``"mm"`` or ``"m"``;
    8. positions are finite or NaN (no ±inf).

    Parameters
    ----------
    ds : xarray.Dataset
        The dataset to check.
    what : str, optional
        How to name the dataset in the message; defaults to its ``source`` attribute.

    Returns
    -------
    xarray.Dataset
        ``ds`` itself, so calls can be chained.

    Raises
    ------
    kinelab.ValidationError
        Listing every problem found, in one line.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> bad = xr.Dataset({"position": (("time", "marker"), np.zeros((2, 1)))})
    >>> validate_positions(bad)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    kinelab.errors.ValidationError: invalid position dataset: 5 problems: position has dims ...
    """
    problems: list[str] = []
    if not isinstance(ds, xr.Dataset):
        raise ValidationError(
            [f"expected an xarray.Dataset, got {type(ds).__name__}"], what=what or "positions"
        )
    source = ds.attrs.get("source") or ""
    label = what or (f"position dataset from {source!r}" if source else "position dataset")
    if "position" not in ds.data_vars:
        raise ValidationError(
            [f"no variable 'position' (variables: {list(ds.data_vars) or 'none'})"], what=label
        )
    pos = ds.variables["position"]  # the Variable: no DataArray built (a fixed cost)
    if pos.dims != DIMS:
        problems.append(f"position has dims {pos.dims}, expected {DIMS}")
    if not np.issubdtype(pos.dtype, np.floating):
        problems.append(f"position dtype is {pos.dtype}, expected a float type")

    if "axis" in pos.dims:
        if "axis" not in ds.coords:
            problems.append("no 'axis' coordinate (expected ['x', 'y', 'z'])")
        elif [str(a) for a in ds.variables["axis"].values] != ["x", "y", "z"]:
            problems.append(f"axis is {list(ds['axis'].values)}, expected ['x', 'y', 'z']")

    if "marker" in pos.dims:
        problems.extend(_check_markers(ds))

    rate = ds.attrs.get("rate")
    rate_ok = False
    if rate is None:
        problems.append("attrs['rate'] is missing (sampling rate in Hz)")
    else:
        try:
            rate_f = float(rate)
            rate_ok = bool(np.isfinite(rate_f) and rate_f > 0)
        except (TypeError, ValueError):
            rate_f = float("nan")
        if not rate_ok:
            problems.append(f"attrs['rate'] must be a finite number > 0 Hz, got {rate!r}")

    units = ds.attrs.get("units")
    if units not in UNITS_TO_METRES:
        problems.append(f"attrs['units'] must be one of {sorted(UNITS_TO_METRES)}, got {units!r}")

    if "time" in pos.dims:
        n = pos.sizes["time"]
        if n == 0:
            problems.append("no frames (time has length 0)")
        if "time" not in ds.coords:
            problems.append("no 'time' coordinate (seconds)")
        else:
            problems.extend(_check_time(ds.variables["time"].values, rate_f if rate_ok else None))
    if "marker" in pos.dims and pos.sizes["marker"] == 0:
        problems.append("no markers (marker has length 0)")

    if np.issubdtype(pos.dtype, np.floating) and pos.size:
        values = pos.data
        if not hasattr(values, "compute"):  # do not force dask-backed data into memory
            if np.isinf(values).any():
                problems.append("position holds ±inf values (use NaN for missing samples)")

    if problems:
        raise ValidationError(problems, what=label)
    return ds


def _check_markers(ds: xr.Dataset) -> list[str]:
    if "marker" not in ds.coords:
        return ["no 'marker' coordinate (labels)"]
    labels = [m for m in ds.variables["marker"].values]
    problems = []
    not_str = [m for m in labels if not isinstance(m, str)]
    if not_str:
        problems.append(f"marker labels must be strings, got {not_str[:3]!r}")
    if any(isinstance(m, str) and not m.strip() for m in labels):
        problems.append("empty marker label(s)")
    dups = sorted({str(m) for m, count in Counter(labels).items() if count > 1})
    if dups:
        problems.append(f"duplicate marker labels: {', '.join(dups)}")
    return problems


def _check_time(time: np.ndarray, rate: float | None) -> list[str]:
    problems = []
    if time.ndim != 1:
        return [f"time must be 1-D, got shape {time.shape}"]
    if not np.issubdtype(time.dtype, np.floating):
        problems.append(f"time dtype is {time.dtype}, expected float seconds")
        return problems
    if not np.isfinite(time).all():
        problems.append("time holds non-finite values")
        return problems
    if time.size > 1:
        step = np.diff(time)
        if (step <= 0).any():
            problems.append("time is not strictly increasing")
        elif rate is not None:
            expected = 1.0 / rate
            worst = float(np.max(np.abs(step - expected)))
            if worst > _TIME_RTOL * expected:
                problems.append(
                    f"time is not sampled at attrs['rate'] = {rate:g} Hz "
                    f"(steps differ from {expected:.6g} s by up to {worst:.3g} s)"
                )
    return problems


def is_dask(array: xr.DataArray) -> bool:
    """True when ``array`` holds a chunked (dask) array, whose values are computed on demand.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> is_dask(xr.DataArray(np.zeros(3))), is_dask(xr.DataArray(np.zeros(3)).chunk())
    (False, True)
    """
    if isinstance(array.data, np.ndarray):  # in memory: no need of xarray's protocol check
        return False
    return array.chunks is not None


def raise_if_inf(ds: xr.Dataset, values: np.ndarray, /, **where: slice | list[int]) -> None:
    """Raise :func:`validate_positions`' error when computed ``values`` hold ±inf.

    ``values`` are ``ds["position"].isel(**where)`` of a dask-backed ``ds``, computed. This
    is the check :func:`validate_positions` skips for such data (it would have to compute
    them), made on values computed anyway, and it raises the in-memory message.

    Raises
    ------
    kinelab.ValidationError
        When ``values`` hold ±inf (the message of :func:`validate_positions`).

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.model.positions import make_positions
    >>> ds = make_positions(np.zeros((4, 2, 3)), ["A", "B"], rate=100.0)
    >>> raise_if_inf(ds, np.zeros((2, 2, 3)), time=slice(0, 2))     # finite: nothing
    >>> raise_if_inf(ds, np.full((2, 2, 3), np.inf), time=slice(0, 2))
    Traceback (most recent call last):
    ...
    kinelab.errors.ValidationError: ...
    """
    if np.isinf(values).any():
        part = ds[["position"]].isel(where)
        validate_positions(part.copy(data={"position": values}))


def validate_speed(speed: xr.DataArray, /) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Validate a speed array; return (values (time, marker), times, joint names).

    The contract of the speed stage (:func:`kinelab.speed`): an ``xarray.DataArray`` on
    ``("time", "marker")`` with both coordinates, times strictly increasing (s), values
    floats in m/s, >= 0 or NaN (unknown).

    Parameters
    ----------
    speed : xarray.DataArray
        The speed array to check.

    Returns
    -------
    tuple of (numpy.ndarray, numpy.ndarray, list of str)
        The values (float64, time × marker, m/s), the times (s) and the joint names.

    Raises
    ------
    kinelab.ValidationError
        Listing every problem of the array's structure, or its first value problem.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> v = xr.DataArray(np.zeros((3, 1)), dims=("time", "marker"),
    ...                  coords={"time": [0.0, 0.1, 0.2], "marker": ["RHand"]})
    >>> values, times, joints = validate_speed(v)
    >>> values.shape, joints
    ((3, 1), ['RHand'])
    """
    what = "speed array"
    if not isinstance(speed, xr.DataArray):
        raise ValidationError([f"expected an xarray.DataArray, got {type(speed).__name__}"], what)
    problems = []
    if speed.dims != ("time", "marker"):
        problems.append(f"dims are {speed.dims}, expected ('time', 'marker')")
    if "time" not in speed.coords:
        problems.append("no 'time' coordinate (seconds)")
    if "marker" not in speed.coords:
        problems.append("no 'marker' coordinate (joint names)")
    if not np.issubdtype(speed.dtype, np.number):
        problems.append(f"dtype is {speed.dtype}, expected floats (m/s)")
    if problems:
        raise ValidationError(problems, what)
    times = np.asarray(speed["time"].values, dtype=np.float64)
    if times.size > 1 and not (np.diff(times) > 0).all():
        raise ValidationError(["time is not strictly increasing"], what)
    values = np.asarray(speed.values, dtype=np.float64)
    if np.isinf(values).any():
        raise ValidationError(["speed holds ±inf values (use NaN for unknown)"], what)
    if (values < 0).any():
        raise ValidationError(["speed holds negative values (expected m/s >= 0)"], what)
    return values, times, [str(m) for m in speed["marker"].values]


def validate_bells(bells: Any, /, *, needs: tuple[str, ...] = PRUNE_COLUMNS) -> pd.DataFrame:
    """Validate a bells table; return it unchanged.

    The contract of step 5 (:func:`kinelab.prune`): a :class:`pandas.DataFrame` with the
    columns ``needs``, a unique index, finite ``start``/``end`` times (s) and no bell ending
    before it starts.

    Parameters
    ----------
    bells : pandas.DataFrame
        The table to check.
    needs : tuple of str, default :data:`PRUNE_COLUMNS`
        The columns it must have.

    Returns
    -------
    pandas.DataFrame
        ``bells`` itself.

    Raises
    ------
    kinelab.ValidationError
        Naming the first problem found.

    Examples
    --------
    >>> import pandas as pd
    >>> bells = pd.DataFrame({"joint": ["RHand"], "start": [0.5], "middle": [1.0],
    ...                       "end": [1.5], "peak_speed": [0.6], "distance": [0.38]})
    >>> validate_bells(bells) is bells
    True
    >>> validate_bells(bells.drop(columns="distance"))
    Traceback (most recent call last):
    ...
    kinelab.errors.ValidationError: invalid bells table: 1 problem: it lacks column(s) distance (needs joint, start, middle, end, peak_speed, distance; has joint, start, middle, end, peak_speed)
    """  # noqa: E501
    import pandas as pd

    what = "bells table"
    if not isinstance(bells, pd.DataFrame):
        raise ValidationError([f"expected a pandas.DataFrame, got {type(bells).__name__}"], what)
    missing = [c for c in needs if c not in bells.columns]
    if missing:
        has = ", ".join(map(str, bells.columns)) or "none"
        raise ValidationError(
            [f"it lacks column(s) {', '.join(missing)} (needs {', '.join(needs)}; has {has})"],
            what,
        )
    if not bells.index.is_unique:
        raise ValidationError(["its index has duplicates; reset it (bells.reset_index())"], what)
    if len(bells) and {"start", "end"} <= set(bells.columns):
        starts = bells["start"].to_numpy(dtype=float)
        ends = bells["end"].to_numpy(dtype=float)
        if not (np.isfinite(starts).all() and np.isfinite(ends).all()):
            raise ValidationError(["it has non-finite start or end times"], what)
        if (ends < starts).any():
            n = int((ends < starts).sum())
            raise ValidationError([f"it has {n} bell(s) ending before they start"], what)
    return bells

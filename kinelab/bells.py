"""Step 4 of the method: bell-shaped speed waveforms from the velocity-based extrema.

A bell is a boundary–maximum–boundary triple of consecutive extrema of one joint
(:func:`kinelab.extrema.find_extrema`): one goal-directed sub-movement.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from kinelab._tables import frame_of_arrays
from kinelab.errors import MissingMarkersError, ValidationError
from kinelab.extrema import END_KINDS, EXTREMA_COLUMNS, START_KINDS
from kinelab.model.contracts import BELL_COLUMNS, validate_speed

__all__ = ["find_bells", "BELL_COLUMNS"]


def find_bells(extrema: pd.DataFrame, speed: xr.DataArray, /) -> pd.DataFrame:
    """Bell-shaped waveforms: consecutive boundary–max–boundary triples of each joint.

    Parameters
    ----------
    extrema : pandas.DataFrame
        Extrema as returned by :func:`kinelab.extrema.find_extrema` (columns ``joint``,
        ``index``, ``time``, ``kind``, ``speed``).
    speed : xarray.DataArray
        The speed (m/s, dims ``("time", "marker")``) the extrema were found on; used for the
        travelled distance and to refuse bells across NaN.

    Returns
    -------
    pandas.DataFrame
        One row per bell, sorted by joint then start: ``joint`` (str), ``start``,
        ``middle``, ``end`` (s; middle is the time of peak speed), ``peak_speed`` (m/s),
        ``distance`` (m, ∫ speed dt over [start, end], trapezoid rule), ``duration`` (s),
        ``start_index``, ``middle_index``, ``end_index`` (int frames), ``start_kind`` and
        ``end_kind`` (the kinds of the two boundaries). ``.attrs`` copies the extrema's.

    Raises
    ------
    kinelab.ValidationError
        If ``extrema`` lacks a column or ``speed`` is not a valid speed array.
    kinelab.MissingMarkersError
        If ``extrema`` names joints that ``speed`` does not hold.

    Notes
    -----
    Within each joint, extrema are taken in frame order (stable, so ties keep the order of
    :func:`~kinelab.extrema.find_extrema`). A bell is formed by three consecutive extrema
    ``a, b, c`` with ``b`` a ``"max"``, ``a`` a ``"min"``, ``"rest-end"`` or ``"edge"``,
    and ``c`` a ``"min"``, ``"rest-start"`` or ``"edge"``, and no NaN speed in frames
    ``a..c``. Hence adjacent bells share their boundary when it is a minimum, while a rest
    separates them into an arrival (``rest-start``, end of one bell) and a departure
    (``rest-end``, start of the next). A max without a valid boundary on each side (peak
    at a run's edge when ``edges=False``, or unobserved start) forms no bell.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> from kinelab.extrema import find_extrema
    >>> t = np.arange(300) / 100.0
    >>> bell = np.clip(np.sin(np.pi * (t - 1.0)), 0, None) * (t < 2.0)
    >>> v = xr.DataArray(bell[:, None], dims=("time", "marker"),
    ...                  coords={"time": t, "marker": ["RHand"]})
    >>> bells = find_bells(find_extrema(v), v)
    >>> bells[["start_kind", "middle", "end_kind"]].to_records(index=False).tolist()
    [('rest-end', 1.5, 'rest-start')]
    >>> round(float(bells.distance.iloc[0]), 3)  # ≈ 2/π m: a 1 s half-sine of 1 m/s
    0.637
    """
    values, times, joints = validate_speed(speed)
    if not isinstance(extrema, pd.DataFrame):
        raise ValidationError(
            [f"expected a pandas.DataFrame, got {type(extrema).__name__}"], "extrema table"
        )
    missing_cols = [c for c in EXTREMA_COLUMNS if c not in extrema.columns]
    if missing_cols:
        raise ValidationError([f"missing column(s) {', '.join(missing_cols)}"], "extrema table")
    column_of = {name: j for j, name in enumerate(joints)}
    # the columns read once, from a frame without the attrs (each column of a table with
    # attrs, and each conversion of it, gets a deep copy of them)
    bare = pd.DataFrame(extrema, copy=False)
    bare.attrs = {}
    names = bare["joint"].astype(str).to_numpy()
    unknown = set(names.tolist()) - set(column_of)
    if unknown:
        raise MissingMarkersError(unknown, needed_for="find_bells (not in the speed array)")

    n_time = times.size
    # one pass over the table's columns (no per-joint pandas: a group of a table with
    # attrs copies them deeply); rows by joint (sorted names), then frame, stable
    all_idx = bare["index"].to_numpy(dtype=np.int64)
    all_kind = bare["kind"].astype(str).to_numpy()
    uniq, code = np.unique(names, return_inverse=True)
    order = np.lexsort((all_idx, code))
    code, all_idx, all_kind = code[order], all_idx[order], all_kind[order]
    outside = (all_idx < 0) | (all_idx >= n_time)
    if outside.any():
        joint = uniq[code[np.flatnonzero(outside)[0]]]
        raise ValidationError(
            [f"joint {joint!r} has frame indices outside 0..{n_time - 1}"], "extrema table"
        )
    # candidate triples a, b, c: three consecutive rows of one joint
    a, b, c = all_idx[:-2], all_idx[1:-1], all_idx[2:]
    ok = (
        (code[:-2] == code[2:])
        & (all_kind[1:-1] == "max")
        & np.isin(all_kind[:-2], START_KINDS)
        & np.isin(all_kind[2:], END_KINDS)
        & (a < b)
        & (b < c)
    )
    parts: list[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    steps = np.diff(times)
    for k in np.flatnonzero(np.bincount(code[:-2][ok], minlength=uniq.size)):
        mine = np.flatnonzero(ok & (code[:-2] == k))
        s = values[:, column_of[str(uniq[k])]]
        finite = np.isfinite(s)
        filled = s
        if not finite.all():  # refuse bells across NaN; NaN counts as 0 in the distance
            nan_before = np.concatenate(([0], np.cumsum(~finite)))
            mine = mine[nan_before[c[mine] + 1] - nan_before[a[mine]] == 0]
            if not mine.size:
                continue
            filled = np.where(finite, s, 0.0)
        ja, jc = a[mine], c[mine]
        cum = np.concatenate(([0.0], np.cumsum(0.5 * (filled[1:] + filled[:-1]) * steps)))
        parts.append((str(uniq[k]), mine, s[b[mine]], cum[jc] - cum[ja], np.full(mine.size, k)))
    if parts:
        rows = np.concatenate([p[1] for p in parts])
        ja, jb, jc = a[rows], b[rows], c[rows]
        table = frame_of_arrays(  # fresh arrays; the str columns objects from the start
            {
                "joint": np.asarray(uniq, dtype=object)[np.concatenate([p[4] for p in parts])],
                "start": times[ja],
                "middle": times[jb],
                "end": times[jc],
                "peak_speed": np.concatenate([p[2] for p in parts]),
                "distance": np.concatenate([p[3] for p in parts]),
                "duration": times[jc] - times[ja],
                "start_index": ja,
                "middle_index": jb,
                "end_index": jc,
                "start_kind": np.asarray(all_kind[:-2][rows], dtype=object),
                "end_kind": np.asarray(all_kind[2:][rows], dtype=object),
            }
        )
    else:
        table = pd.DataFrame({c: pd.Series([], dtype=_DTYPES[c]) for c in BELL_COLUMNS})
    table.attrs = dict(extrema.attrs)
    return table


_DTYPES = {
    "joint": object,
    "start": np.float64,
    "middle": np.float64,
    "end": np.float64,
    "peak_speed": np.float64,
    "distance": np.float64,
    "duration": np.float64,
    "start_index": np.int64,
    "middle_index": np.int64,
    "end_index": np.int64,
    "start_kind": object,
    "end_kind": object,
}

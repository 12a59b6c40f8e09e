"""Step 4 of the method: bell-shaped speed waveforms from the velocity-based extrema.

A bell is a boundary–maximum–boundary triple of consecutive extrema of one joint
(:func:`kinelab.extrema.find_extrema`): one goal-directed sub-movement.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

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
    unknown = set(extrema["joint"].astype(str)) - set(column_of)
    if unknown:
        raise MissingMarkersError(unknown, needed_for="find_bells (not in the speed array)")

    n_time = times.size
    rows: list[pd.DataFrame] = []
    for joint, group in extrema.groupby(extrema["joint"].astype(str), sort=True):
        group = group.sort_values("index", kind="stable")
        idx = group["index"].to_numpy(dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= n_time):
            raise ValidationError(
                [f"joint {joint!r} has frame indices outside 0..{n_time - 1}"], "extrema table"
            )
        kind = group["kind"].astype(str).to_numpy()
        if idx.size < 3:
            continue
        s = values[:, column_of[joint]]
        a, b, c = idx[:-2], idx[1:-1], idx[2:]
        ok = (
            (kind[1:-1] == "max")
            & np.isin(kind[:-2], START_KINDS)
            & np.isin(kind[2:], END_KINDS)
            & (a < b)
            & (b < c)
        )
        finite = np.isfinite(s)
        nan_before = np.concatenate(([0], np.cumsum(~finite)))
        ok &= nan_before[c + 1] - nan_before[a] == 0
        if not ok.any():
            continue
        a, b, c = a[ok], b[ok], c[ok]
        filled = np.where(finite, s, 0.0)
        cum = np.concatenate(([0.0], np.cumsum(0.5 * (filled[1:] + filled[:-1]) * np.diff(times))))
        rows.append(
            pd.DataFrame(
                {
                    "joint": joint,
                    "start": times[a],
                    "middle": times[b],
                    "end": times[c],
                    "peak_speed": s[b],
                    "distance": cum[c] - cum[a],
                    "duration": times[c] - times[a],
                    "start_index": a,
                    "middle_index": b,
                    "end_index": c,
                    "start_kind": kind[:-2][ok],
                    "end_kind": kind[2:][ok],
                }
            )
        )
    if rows:
        table = pd.concat(rows, ignore_index=True)
        table = table.sort_values(["joint", "start"], kind="stable", ignore_index=True)
    else:
        table = pd.DataFrame({c: pd.Series([], dtype=_DTYPES[c]) for c in BELL_COLUMNS})
    for c in ("start_kind", "end_kind", "joint"):
        table[c] = table[c].astype(object)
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

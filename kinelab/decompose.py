"""Minimum-jerk submovements of each joint's 3-D velocity, stage 4b of the pipeline.

Cutting speed at its minima (:func:`kinelab.find_bells`) merges two movements that
overlap in time into one bell, or places their shared boundary at the dip instead of the
second movement's onset. :func:`decompose` instead models each joint's velocity *vector*
as a sum of minimum-jerk submovements (Flash & Hogan 1985) and reports each one's onset,
peak, end, amplitude, direction and a confidence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from kinelab._params import record_params
from kinelab.bells import find_bells
from kinelab.errors import KinelabError
from kinelab.extrema import PAPER, find_extrema
from kinelab.model.contracts import UNITS_TO_METRES, validate_positions
from kinelab.settings import DEFAULTS
from kinelab.settings import PAPER as PAPER_SETTINGS
from kinelab.speed import speed as joint_speed
from kinelab.speed import valid_runs

__all__ = [
    "decompose",
    "reconstruct",
    "submovement_bells",
    "submovement_boundaries",
    "submovement_segments",
    "SEGMENT_COLUMNS",
    "SUBMOVEMENT_COLUMNS",
    "minimum_jerk_velocity",
]

#: Columns of the table returned by :func:`decompose`.
SUBMOVEMENT_COLUMNS = (
    "joint",
    "group",
    "start",
    "peak",
    "end",
    "duration",
    "amplitude",
    "direction_x",
    "direction_y",
    "direction_z",
    "peak_speed",
    "confidence",
    "onset_spread",
    "r2",
)
#: Columns :func:`submovement_segments` adds to a submovements table.
SEGMENT_COLUMNS = ("unit", "evidence", "segment_start", "segment_end")

# Normalised minimum-jerk speed 30 s² (1 − s)² has its half maximum at s = HALF and
# 1 − HALF: full width at half maximum FWHM = (1 − 2·HALF) · D ≈ 0.541 D.
#: R² above which the first start of a fit is not retried from other starts.
_GOOD_R2 = 0.995
_HALF = 0.5 - 0.5 * math.sqrt(1.0 - 4.0 * math.sqrt(1.0 / 32.0))
_FWHM = 1.0 - 2.0 * _HALF


def minimum_jerk_velocity(
    t: np.ndarray, /, *, start: float, duration: float, amplitude: np.ndarray | float = 1.0
) -> np.ndarray:
    """Velocity of one minimum-jerk submovement (Flash & Hogan 1985).

    Parameters
    ----------
    t : numpy.ndarray
        Times in s.
    start : float
        Onset in s.
    duration : float
        Duration in s (> 0).
    amplitude : float or numpy.ndarray of shape (3,), default 1.0
        Displacement in m (a scalar gives a speed, a vector a 3-D velocity).

    Returns
    -------
    numpy.ndarray
        ``amplitude / duration · 30 s² (1 − s)²`` with ``s = (t − start) / duration``,
        zero outside ``[start, start + duration]``; shape ``t.shape`` (scalar amplitude)
        or ``t.shape + (3,)``; m/s.

    Examples
    --------
    >>> import numpy as np
    >>> v = minimum_jerk_velocity(np.array([0.0, 0.5, 1.0]), start=0.0, duration=1.0,
    ...                           amplitude=0.2)
    >>> v.round(3).tolist()  # peak 1.875 · A / D at the middle
    [0.0, 0.375, 0.0]
    """
    s = np.clip((np.asarray(t, dtype=float) - start) / duration, 0.0, 1.0)
    profile = 30.0 * s**2 * (1.0 - s) ** 2 / duration
    amp = np.asarray(amplitude, dtype=float)
    return profile * amp if amp.ndim == 0 else profile[..., None] * amp


def _check_submovements(submovements: object, need: tuple[str, ...]) -> None:
    """A :class:`KinelabError` unless ``submovements`` is a table with the columns ``need``."""
    if not isinstance(submovements, pd.DataFrame):
        raise KinelabError("submovements must be a pandas.DataFrame from kinelab.decompose")
    missing = [c for c in need if c not in submovements.columns]
    if missing:
        raise KinelabError(f"submovements table lacks column(s) {', '.join(missing)}")


def reconstruct(submovements: pd.DataFrame, times: np.ndarray, /, *, joint: str) -> np.ndarray:
    """The 3-D velocity of one joint rebuilt from its submovements (the fitted model).

    Parameters
    ----------
    submovements : pandas.DataFrame
        A table from :func:`decompose` (``joint``, ``start``, ``duration``, ``amplitude``,
        ``direction_x/y/z``).
    times : numpy.ndarray
        Times in s.
    joint : str
        Whose submovements are summed.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(times), 3)``, m/s: the sum of the submovements' minimum-jerk
        velocities.

    Raises
    ------
    kinelab.KinelabError
        If the table lacks a column.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> subs = pd.DataFrame({"joint": ["RHand"], "start": [0.0], "duration": [1.0],
    ...                      "amplitude": [0.2], "direction_x": [1.0], "direction_y": [0.0],
    ...                      "direction_z": [0.0]})
    >>> reconstruct(subs, np.array([0.5]), joint="RHand").tolist()
    [[0.375, 0.0, 0.0]]
    """
    need = ("joint", "start", "duration", "amplitude", "direction_x", "direction_y", "direction_z")
    _check_submovements(submovements, need)
    t = np.asarray(times, dtype=float).ravel()
    rows = submovements[submovements["joint"].astype(str) == str(joint)]
    out = np.zeros((t.size, 3))
    for r in rows.itertuples(index=False):
        vec = r.amplitude * np.array([r.direction_x, r.direction_y, r.direction_z])
        out += minimum_jerk_velocity(t, start=r.start, duration=r.duration, amplitude=vec)
    return out


def submovement_bells(submovements: pd.DataFrame, speed: xr.DataArray, /) -> pd.DataFrame:
    """Submovements as a bells table, so that pruning and the figures can take them.

    Parameters
    ----------
    submovements : pandas.DataFrame
        A table from :func:`decompose`.
    speed : xarray.DataArray
        The joints' speed (m/s, dims ``("time", "marker")``) whose frames the indices
        refer to.

    Returns
    -------
    pandas.DataFrame
        The columns of :func:`kinelab.find_bells` — ``middle`` is the peak, ``peak_speed``
        the submovement's own (1.875 · amplitude / duration), ``distance`` its amplitude,
        the ``*_index`` columns the nearest frames, both kinds ``"submovement"`` — then
        ``submovement`` (the row label in ``submovements``), ``confidence``, ``amplitude``,
        ``direction_x/y/z`` and ``group``. Same order as ``submovements``. A table from
        :func:`submovement_segments` gives one row per ``unit`` instead (in order of
        ``unit``, with a ``unit`` column): ``start`` and ``end`` the segment's, the other
        columns those of its largest submovement, except ``distance``, the sum of its
        submovements' amplitudes.

    Raises
    ------
    kinelab.KinelabError
        If the table lacks a column or ``speed`` has no time coordinate.

    Examples
    --------
    >>> import numpy as np, pandas as pd, xarray as xr
    >>> t = np.arange(300) / 100.0
    >>> v = xr.DataArray(np.zeros((300, 1)), dims=("time", "marker"),
    ...                  coords={"time": t, "marker": ["RHand"]})
    >>> subs = pd.DataFrame({"joint": ["RHand"], "group": [0], "start": [1.0],
    ...     "peak": [1.25], "end": [1.5], "duration": [0.5], "amplitude": [0.2],
    ...     "direction_x": [1.0], "direction_y": [0.0], "direction_z": [0.0],
    ...     "peak_speed": [0.75], "confidence": [1.0]})
    >>> submovement_bells(subs, v)[["start_index", "middle_index", "end_index", "distance"]]
       start_index  middle_index  end_index  distance
    0          100           125        150       0.2
    """
    need = ("joint", "start", "peak", "end", "duration", "amplitude", "peak_speed")
    _check_submovements(submovements, need)
    if not isinstance(speed, xr.DataArray) or "time" not in speed.coords:
        raise KinelabError("speed must be an xarray.DataArray with a time coordinate (m/s)")
    times = np.asarray(speed["time"].values, dtype=float)

    def frame(x: pd.Series) -> np.ndarray:
        i = np.searchsorted(times, x.to_numpy(float))
        i = np.clip(i, 1, max(1, times.size - 1))
        before = np.abs(x.to_numpy(float) - times[i - 1]) <= np.abs(times[i] - x.to_numpy(float))
        return np.clip(np.where(before, i - 1, i), 0, times.size - 1).astype(np.int64)

    s = submovements
    distance = s["amplitude"].to_numpy(float)
    if "unit" in s.columns:  # one row per movement segment: its largest submovement's
        _check_submovements(s, SEGMENT_COLUMNS)
        units = s["unit"].to_numpy(np.int64)
        total = pd.Series(distance).groupby(units).transform("sum").to_numpy(float)
        order = np.lexsort((-distance, units))  # per unit, the largest first
        rep = order[np.r_[True, units[order][1:] != units[order][:-1]]] if order.size else order
        distance = total[rep]
        s = s.iloc[rep].assign(
            start=s["segment_start"].to_numpy(float)[rep], end=s["segment_end"].to_numpy(float)[rep]
        )
    out = pd.DataFrame(
        {
            "joint": s["joint"].astype(str).astype(object).to_numpy(),
            "start": s["start"].to_numpy(float),
            "middle": s["peak"].to_numpy(float),
            "end": s["end"].to_numpy(float),
            "peak_speed": s["peak_speed"].to_numpy(float),
            "distance": distance,
            "duration": (s["end"] - s["start"]).to_numpy(float),
            "start_index": frame(s["start"]),
            "middle_index": frame(s["peak"]),
            "end_index": frame(s["end"]),
            "start_kind": "submovement",
            "end_kind": "submovement",
            "submovement": s.index.to_numpy(),
        }
    )
    for c in (
        "confidence",
        "amplitude",
        "direction_x",
        "direction_y",
        "direction_z",
        "group",
        "unit",
    ):
        if c in s.columns:
            out[c] = s[c].to_numpy()
    out["start_kind"] = out["start_kind"].astype(object)
    out["end_kind"] = out["end_kind"].astype(object)
    out.attrs = dict(submovements.attrs)
    return out


def submovement_boundaries(
    submovements: pd.DataFrame, /, *, joints: list[str] | None = None
) -> np.ndarray:
    """Boundary times (s) of submovements: every onset, and every end not overlapped.

    Parameters
    ----------
    submovements : pandas.DataFrame
        A table from :func:`decompose` (``joint``, ``start``, ``end``).
    joints : list of str, optional
        Joints whose submovements count; default all.

    Returns
    -------
    numpy.ndarray
        Sorted unique times: the start of every submovement, and the end of those that no
        other submovement of the same joint overlaps (the next one starts after it ends):
        where two movements overlap, the boundary between them is the second one's onset,
        not the first one's end — as a bell boundary is one time, not two.
        A table from :func:`submovement_segments` gives its segments' boundaries instead:
        every ``segment_start`` and ``segment_end``.

    Examples
    --------
    >>> subs = pd.DataFrame({"joint": ["RHand"] * 3, "start": [1.0, 1.3, 3.0],
    ...                      "end": [1.6, 1.8, 3.5]})
    >>> submovement_boundaries(subs).tolist()
    [1.0, 1.3, 1.8, 3.0, 3.5]
    >>> subs = subs.assign(unit=[0, 0, 1], evidence=["rest", "merged", "rest"],
    ...                    segment_start=[0.9, 0.9, 3.0], segment_end=[1.9, 1.9, 3.5])
    >>> submovement_boundaries(subs).tolist()
    [0.9, 1.9, 3.0, 3.5]
    """
    if not isinstance(submovements, pd.DataFrame) or not {"joint", "start", "end"} <= set(
        submovements.columns
    ):
        raise KinelabError("submovements must be a table with columns joint, start, end")
    rows = submovements
    if joints is not None:
        rows = rows[rows["joint"].astype(str).isin([str(j) for j in joints])]
    if set(SEGMENT_COLUMNS) <= set(rows.columns):
        times = np.concatenate(
            [rows["segment_start"].to_numpy(float), rows["segment_end"].to_numpy(float)]
        )
        return np.unique(times[np.isfinite(times)])
    out = []
    for _, g in rows.groupby(rows["joint"].astype(str), sort=True):
        start = g["start"].to_numpy(float)
        end = g["end"].to_numpy(float)
        later = start[None, :] > start[:, None]
        overlapped = (later & (start[None, :] < end[:, None])).any(axis=1)
        out += [start, end[~overlapped]]
    times = np.concatenate(out) if out else np.zeros(0)
    return np.unique(times[np.isfinite(times)])


def submovement_segments(
    submovements: pd.DataFrame,
    bells: pd.DataFrame,
    speed: xr.DataArray,
    /,
    *,
    hidden: bool | str = DEFAULTS.fit_hidden_onsets,
    min_single_r2: float = DEFAULTS.fit_min_single_r2,
) -> pd.DataFrame:
    """Movement segments of submovements: each one's own, or merged where the speed shows none.

    Parameters
    ----------
    submovements : pandas.DataFrame
        A table from :func:`decompose` (``joint``, ``start``, ``peak``, ``end`` in s; with
        ``hidden="auto"`` also ``group`` and ``r2``).
    bells : pandas.DataFrame
        Bells of the same speed (:func:`kinelab.find_bells`; ``joint``, ``start``, ``end``
        in s and ``start_index``, ``end_index``): where the measured speed rests and dips.
    speed : xarray.DataArray
        The joints' speed (m/s, dims ``("time", "marker")``) the bells were found on.
    hidden : bool or "auto", default "auto"
        Whether a submovement the speed shows no evidence for gets a segment of its own,
        from its fitted onset (True), or joins the previous one's (False); ``"auto"``:
        True for the joints whose movements fit the minimum-jerk model (see Notes).
    min_single_r2 : float, default 0.95
        With ``hidden="auto"``: the median R² of a joint's one-submovement fits at or above
        which its hidden onsets are trusted (dimensionless, 0-1).

    Returns
    -------
    pandas.DataFrame
        A copy of ``submovements`` (same index and order) with the columns
        :data:`SEGMENT_COLUMNS`: ``unit`` (int, numbered over all joints; submovements
        merged into one segment share it), ``evidence`` (``"rest"``, ``"dip"``,
        ``"hidden"``, ``"merged"`` or ``"model"``, see Notes), ``segment_start`` and
        ``segment_end`` (s, the unit's). ``.attrs``: those of ``submovements`` plus
        ``segments_hidden`` (the setting), ``segments_min_single_r2``,
        ``segments_hidden_by_joint`` ({joint: bool}, the decision) and
        ``segments_single_r2`` ({joint: median R², None without one-submovement fits or
        without the ``group`` and ``r2`` columns}).

    Raises
    ------
    kinelab.KinelabError
        If a table lacks a column, ``speed`` has no time coordinate or a setting is out of
        range.

    Notes
    -----
    **Evidence rule.** A fitted submovement is a hypothesis of the minimum-jerk model. It
    starts a movement segment of its own where the measured speed itself shows a new
    movement. Per joint, in order of peak time, each submovement whose peak lies in a run of
    touching ``bells`` (no rest between them) is:

    - ``"rest"``: the first of its run; its segment starts where the run starts (the
      speed's own onset, read by :func:`kinelab.find_extrema` from the flank);
    - ``"dip"``: a bell boundary — a local minimum of the speed that survived the bells'
      merging — lies between its peak and the previous submovement's: the segments meet at
      that minimum (the lowest, if several);
    - ``"hidden"``: no such minimum, and hidden onsets are trusted on this joint: the
      segments meet at its fitted onset;
    - ``"merged"``: no such minimum, hidden onsets not trusted: it joins the previous
      one's segment.

    A run's last segment ends where the run ends. A submovement whose peak lies in no bell
    is ``"model"``: its segment is its own fitted support ``[start, end]``. The fit is not
    changed: ``start`` is still the fitted onset.

    **When a hidden onset is trusted** (``hidden="auto"``). An onset the speed does not
    show is inferred from the minimum-jerk shape alone, so it is believed only on a joint
    whose movements have that shape: the median R² of the joint's one-submovement fits (bell
    groups :func:`decompose` fitted with one submovement, its ``r2``) must reach
    ``min_single_r2``; a joint without such a fit gets no hidden onsets. On the
    hand-labelled vMCI reaches (15 runs) 61 of 67 fitted onsets without a speed minimum
    before them are not labelled (±100 ms), and no feature of the pair itself told them
    from the hidden onsets of :func:`kinelab.overlapping_reaches`, 97 of 101 of which are
    true (seeds 0-19, with and without noise: the direction change between the
    submovements, the turn of the measured velocity, a Novak et al. 2002 shoulder of the
    speed, the confidence, R², the overlap, the amplitude ratio, the path ratio — their
    distributions overlap). The joint's single movements do tell them apart: a real reach
    has a slow start and a long deceleration, and one minimum-jerk profile explains it to
    a median R² of 0.83-0.94 per run (subject 1, right hand, every run), a movement of the
    generator to 0.97-1.00 (seeds 0-19, with and without noise). 0.95 was chosen in that
    gap; held out, subject 2's runs give 0.87-0.90 (all merged, as chosen), and 78 of the
    80 recordings of seeds 100-139 reach 0.95 (0.91 and 0.92 on the other two). The R²
    falls with marker noise: at 2 mm, twice the generator's largest, half its recordings
    fall below 0.95 and their hidden onsets are merged.

    A segment boundary at a speed minimum is put at the minimum rather than at the later
    submovement's fitted onset: the labels mark the minimum, and a minimum-jerk onset of
    a real reach is not where it begins. The onsets stay in ``start``.

    Examples
    --------
    Two reaches overlapping by 80 % (the speed shows one bell), then one alone:

    >>> from kinelab import find_bells, find_extrema, speed
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(1.0, 0.6, (0.2, 0.0, 0.0), ("RHand",)),
    ...                       Reach(1.2, 0.5, (0.0, 0.15, 0.05), ("RHand",)),
    ...                       Reach(2.5, 0.6, (0.1, 0.1, 0.0), ("RHand",))],
    ...                      joints=["RHand"], duration=4.0)
    >>> v = speed(ds)
    >>> bells = find_bells(find_extrema(v), v)
    >>> subs = submovement_segments(decompose(ds), bells, v)
    >>> subs["start"].round(2).tolist()  # the fitted onsets are kept
    [1.0, 1.2, 2.5]
    >>> round(subs.attrs["segments_single_r2"]["RHand"], 3)  # the lone reach: minimum-jerk
    1.0
    >>> subs[["unit", "evidence"]].values.tolist()  # the hidden onset is trusted
    [[0, 'rest'], [1, 'hidden'], [2, 'rest']]
    >>> subs[["segment_start", "segment_end"]].round(2).values.tolist()
    [[0.99, 1.2], [1.2, 1.71], [2.5, 3.1]]
    >>> merged = submovement_segments(decompose(ds), bells, v, hidden=False)
    >>> merged[["unit", "evidence"]].values.tolist()
    [[0, 'rest'], [0, 'merged'], [1, 'rest']]
    """
    if not (isinstance(hidden, bool) or hidden == "auto"):
        raise KinelabError(f'hidden must be True, False or "auto", got {hidden!r}')
    if not (_finite(min_single_r2) and 0.0 <= float(min_single_r2) <= 1.0):
        raise KinelabError(f"min_single_r2 must be a number in [0, 1], got {min_single_r2!r}")
    if hidden == "auto":
        _check_submovements(submovements, ("group", "r2"))
    _check_submovements(submovements, ("joint", "start", "peak", "end"))
    if not isinstance(bells, pd.DataFrame):
        raise KinelabError("bells must be a pandas.DataFrame from kinelab.find_bells")
    missing = [
        c for c in ("joint", "start", "end", "start_index", "end_index") if c not in bells.columns
    ]
    if missing:
        raise KinelabError(f"bells table lacks column(s) {', '.join(missing)}")
    if not isinstance(speed, xr.DataArray) or "time" not in speed.coords:
        raise KinelabError("speed must be an xarray.DataArray with a time coordinate (m/s)")
    n = len(submovements)
    unit = np.full(n, -1, dtype=np.int64)
    seg = np.full((n, 2), np.nan)
    evidence = np.full(n, "model", dtype=object)
    t = np.asarray(speed["time"].values, dtype=float)
    joint_of = submovements["joint"].astype(str).to_numpy()
    bell_joint = bells["joint"].astype(str).to_numpy()
    markers = [str(m) for m in speed["marker"].values] if "marker" in speed.dims else []
    next_unit = 0
    has_r2 = {"group", "r2"} <= set(submovements.columns)
    single = _single_r2(submovements) if has_r2 else {}
    trusted: dict[str, bool] = {}
    for joint in sorted(set(joint_of)):
        r2 = single.get(joint)
        trusted[joint] = (
            bool(hidden) if hidden != "auto" else r2 is not None and r2 >= float(min_single_r2)
        )
        rows = np.flatnonzero(joint_of == joint)
        rows = rows[np.argsort(submovements["peak"].to_numpy(float)[rows], kind="stable")]
        b = bells[bell_joint == joint].sort_values("start", kind="stable")
        b_start, b_end = b["start"].to_numpy(float), b["end"].to_numpy(float)
        touching = np.zeros(len(b), dtype=bool)
        touching[1:] = b["start_index"].to_numpy()[1:] == b["end_index"].to_numpy()[:-1]
        run = np.cumsum(~touching) - 1
        run_start = b_start[~touching]
        run_end = np.append(b_end[np.flatnonzero(~touching)[1:] - 1], b_end[-1:])
        inner = b_start[touching]
        spd = (
            np.nan_to_num(np.asarray(speed.sel(marker=joint).values, dtype=float))
            if joint in markers
            else np.zeros(t.size)
        )
        peak = submovements["peak"].to_numpy(float)[rows]
        fitted = submovements[["start", "end"]].to_numpy(float)[rows]
        j = np.searchsorted(b_start, peak, side="right") - 1
        inside = (j >= 0) & (peak <= b_end[np.clip(j, 0, None)]) if len(b) else j < -1
        where = np.where(inside, run[np.clip(j, 0, None)] if len(b) else -1, -1)
        # the inner bell boundaries between consecutive peaks (inner is sorted)
        lo = np.asarray(np.searchsorted(inner, np.r_[-np.inf, peak[:-1]], side="right"))
        hi = np.asarray(np.searchsorted(inner, peak, side="left"))
        members: list[int] = []  # the submovements of the open segment
        for k, r in enumerate(rows.tolist()):
            if where[k] < 0:  # in no bell: its own fitted support
                unit[r], seg[r] = next_unit, fitted[k]
                next_unit += 1
                members = []
                continue
            first = k == 0 or where[k - 1] != where[k]
            if first:
                evidence[r], boundary = "rest", float(run_start[where[k]])
            elif hi[k] > lo[k]:  # the lowest of the speed minima between the two peaks
                dips = inner[lo[k] : hi[k]]
                evidence[r] = "dip"
                boundary = float(dips[np.argmin(np.interp(dips, t, spd))])
            elif trusted[joint]:
                evidence[r], boundary = "hidden", max(float(fitted[k, 0]), seg[rows[k - 1], 0])
            else:
                evidence[r] = "merged"
                unit[r], seg[r] = unit[rows[k - 1]], seg[rows[k - 1]]
                members.append(r)
                continue
            if not first:  # the previous segment ends where this one starts
                seg[members, 1] = boundary
            unit[r], seg[r] = next_unit, (boundary, run_end[where[k]])
            next_unit += 1
            members = [r]
    out = submovements.copy()
    out["unit"] = unit
    out["evidence"] = evidence
    out["segment_start"] = seg[:, 0]
    out["segment_end"] = seg[:, 1]
    out.attrs = dict(
        submovements.attrs,
        segments_hidden=hidden,
        segments_min_single_r2=float(min_single_r2),
        segments_hidden_by_joint=trusted,
        segments_single_r2={j: single.get(j) for j in sorted(set(joint_of))},
    )
    return out


def _single_r2(submovements: pd.DataFrame) -> dict[str, float]:
    """Per joint, the median R² of the bell groups fitted with one submovement (rounded)."""
    s = submovements
    size = s.groupby(["joint", "group"])["start"].transform("size").to_numpy()
    one = s[size == 1]
    med = one.groupby(one["joint"].astype(str))["r2"].median()
    return {str(j): round(float(x), 6) for j, x in med.items() if np.isfinite(x)}


@dataclass(frozen=True)
class _Settings:
    rate: float
    durations: tuple[float, float]
    max_bells: int
    max_extra: int
    n_starts: int
    penalty: float
    floor: float
    min_amplitude: float
    refits: int
    tau: float
    margin: float
    step: float
    bandwidth: float
    max_path_ratio: float
    max_total_ratio: float


def decompose(
    joints: xr.Dataset,
    /,
    *,
    cutoff: float | None = DEFAULTS.cutoff,
    order: int = DEFAULTS.order,
    max_gap: float = DEFAULTS.max_gap,
    fit_cutoff: float | None = DEFAULTS.fit_cutoff,
    fit_rate: float = DEFAULTS.fit_rate,
    rest_speed: float = float(PAPER_SETTINGS.rest_speed),
    min_distance: float = float(PAPER_SETTINGS.min_distance),
    durations: tuple[float, float] = DEFAULTS.fit_durations,
    max_bells: int = DEFAULTS.fit_max_bells,
    max_extra: int = DEFAULTS.fit_max_extra,
    n_starts: int = DEFAULTS.fit_starts,
    penalty: float = DEFAULTS.fit_penalty,
    floor: float = DEFAULTS.fit_floor,
    min_amplitude: float = DEFAULTS.fit_min_amplitude,
    max_path_ratio: float = DEFAULTS.fit_max_path_ratio,
    max_total_ratio: float = DEFAULTS.fit_max_total_ratio,
    refits: int = DEFAULTS.fit_refits,
    tau: float = DEFAULTS.fit_tau,
    seed: int = 0,
) -> pd.DataFrame:
    """Decompose every joint's 3-D velocity into minimum-jerk submovements.

    Parameters
    ----------
    joints : xarray.Dataset
        A position dataset (joint centres or markers), mm or m.
    cutoff, order, max_gap : optional
        Settings of :func:`kinelab.speed` for the speed on which the extrema and bells that
        initialise the fit are found (Hz, filter order, s).
    fit_cutoff : float or None, default 10.0
        Cut-off (Hz) of the zero-phase Butterworth low-pass applied to the positions whose
        central differences are the velocity that is fitted (``order`` and ``max_gap`` as
        above; ``None``: no filter). Higher than ``cutoff`` because the fitted model is
        itself smooth, and a 6 Hz filter visibly widens a 0.25 s submovement.
    rest_speed, min_distance : float, default 0.05 m/s, 0.02 m
        Settings of :func:`kinelab.find_extrema` for the bells that initialise the fit (the
        pipeline's defaults; lower values make more, noisier groups).
    durations : (float, float), default (0.1, 2.0)
        Bounds of a submovement's duration in s.
    max_bells : int, default 4
        Bells per fit: a longer group (run of bells between rests) is fitted in chunks of
        this many bells, each with one bell of context on each side (bounded work).
    max_extra : int, default 3
        Most submovements added per chunk beyond one per bell (hidden onsets).
    n_starts : int, default 2
        Starts of the first fit of a chunk (durations of the initial guess scaled by 1,
        0.7, 1.4, 0.5, 2, ...); the best is kept (Rohrer & Hogan 2003: local fits of sums
        of submovements have many local minima).
    penalty : float, default 1.5
        Multiplier of the BIC penalty (see Notes); larger keeps fewer submovements.
    floor : float, default 0.02
        Relative model-error floor (see Notes): residual RMS below this fraction of the
        velocity's RMS is not evidence for another submovement.
    min_amplitude : float, default 0.005
        Submovements travelling less than this (m) are dropped.
    max_path_ratio : float, default 1.25
        Most a submovement may move, as a multiple of the path the joint travels during it
        (the integral of the measured speed over its support; see Notes, *Admissible*).
    max_total_ratio : float, default 1.5
        Most the submovements of a fit may move together, as a multiple of the path the
        joint travels over the fit's window.
    refits : int, default 3
        Refits per chunk for the confidence (0: confidence NaN).
    tau : float, default 0.04
        Onset spread (s) at which the confidence is ``exp(-1/2) ≈ 0.61``.
    seed : int, default 0
        Seed of the random perturbations of the refits (results are reproducible).

    Returns
    -------
    pandas.DataFrame
        One row per submovement, sorted by joint then start, columns
        :data:`SUBMOVEMENT_COLUMNS`: ``joint``; ``group`` (int, the bell group it belongs
        to, numbered over all joints); ``start``, ``peak``, ``end``, ``duration`` (s);
        ``amplitude`` (m, length of the displacement vector); ``direction_x/y/z`` (unit
        displacement vector, the axes of the data); ``peak_speed`` (m/s,
        1.875 · amplitude / duration); ``confidence`` in [0, 1]; ``onset_spread`` (s, RMS
        change of the onset over the refits); ``r2`` (the fit's R² of the velocity over its
        chunk). ``.attrs``: every setting, ``rate``, ``source``, ``method``.

    Raises
    ------
    kinelab.ValidationError
        If ``joints`` does not follow the position data model.
    kinelab.KinelabError
        If a setting is out of range.

    Notes
    -----
    **Model.** Over a chunk the velocity is ``v(t) = Σ_k a_k φ((t − t_k) / D_k) / D_k``,
    ``φ(s) = 30 s² (1 − s)²`` on [0, 1] (zero outside): submovement *k* starts at
    ``t_k``, lasts ``D_k`` and moves the joint by the vector ``a_k`` (m). Its parameters
    are its peak time ``t_k + D_k / 2`` (bounded to the chunk's window: the chunk's bells
    ± 0.3 s, at most half-way to the next group), ``D_k`` (bounded by ``durations``) and
    ``a_k`` (free), fitted on all three axes of the velocity at once — so two
    submovements in different directions are told apart even when the speed shows one
    bell — by Levenberg–Marquardt (MINPACK's ``lmder`` through
    :func:`scipy.optimize.leastsq`, analytic Jacobian)
    with variable projection: the ``a_k`` are the linear least-squares solution for given
    peaks and durations, so only 2K parameters are iterated on, and the bounds are kept
    by a sine change of variables. The velocity is sampled at about ``fit_rate`` for the
    fit (the model is continuous in time, so onsets are not quantised to those samples).

    **Admissible.** A fit is kept only if no submovement moves farther than
    ``max_path_ratio`` times the path the joint travels over its support (the integral of
    the measured speed from its onset to its end, both clipped to the chunk's window, against
    the displacement the submovement makes inside the window), and all of them together no
    farther than ``max_total_ratio`` times the path over the window. A sum of free
    minimum-jerk terms can otherwise fit a smooth non-minimum-jerk bell with pairs of large
    submovements in nearly opposite directions that cancel (on hand-labelled reaches:
    pairs of 2 m submovements inside a 0.9 m movement), which no joint makes. A fit that
    breaks a bound loses its worst offender (the largest ratio; for the total, the
    smallest submovement) and is refitted until it keeps both. The defaults sit above the
    truth of :func:`kinelab.overlapping_reaches` (seeds 0-39: largest single ratio 1.20;
    total ratio 1.43 at the 99th percentile over bouts): overlapping submovements in
    different directions do travel less than the sum of their amplitudes, but not much.

    **Starts.** One submovement per bell of :func:`kinelab.find_bells` (at its peak,
    duration from the half-maximum width of its speed, ``FWHM ≈ 0.541 D``), retried with
    the durations scaled (``n_starts``) unless the first fit has R² ≥ 0.995 (the best
    admissible one is kept); then one start with a submovement at every peak of the speed
    or of one axis' ``|v|``, kept if it is better by the criteria below.

    **How many.** Submovements are added one at a time while the criterion
    ``C(K, N) = N log(max(RSS, F) / N) + penalty · 5K · log N`` decreases (BIC on the
    residual sum of squares ``RSS`` of ``K`` submovements with 5 parameters each), where
    ``N`` is the number of independent velocity values and ``F = floor² · Σ|v|²`` a floor
    for model error: a reach fitted to within ``floor`` of its RMS gets no second
    submovement. A submovement must lower the criterion twice: with ``N`` = samples × 3
    axes × the filter's share of the band, ``min(1, 2·fit_cutoff / fit_rate)``, and with
    ``N`` = the effective sample size of the richer fit's residual, ``3m (1 − ρ) / (1 + ρ)``
    (``ρ`` its lag-one autocorrelation, at least 10): when the residual left is still smooth
    the movement is not a sum of minimum-jerk profiles, and a further submovement that
    fits that model error is not evidence of a further movement — real reaches with a long
    deceleration are otherwise split into 3-5 submovements each. The candidates of a round
    are the peak of the residual speed, the peak of each axis of the residual, the speed's
    shoulders — inflections where the acceleration keeps its sign, zero crossings of the
    jerk ``d²|v|/dt²`` (Novak et al. 2002): hidden onsets inside one bell — and the split
    of the largest submovement into two; the one whose linear fit is best is fitted from
    two starts (its durations, and durations read from the speed again) and kept if it is
    admissible (after the repair above) and lowers both criteria. Then, while more
    submovements remain than the bells the chunk started from, the one whose removal costs
    least is removed if that lowers the criterion with ``N`` from the residual of the
    richer fit. Submovements whose peak lies outside the chunk's own bells (context) or
    travelling less than ``min_amplitude`` are dropped.

    **Confidence.** The chunk is refitted ``refits`` times from perturbed starting points
    (peak ± 20 ms, duration × e^{±0.15}) on resampled data: the fitted velocity plus its
    residual circularly shifted by a random lag per axis (a residual bootstrap that keeps
    the residual's autocorrelation). ``onset_spread`` is the RMS of the refitted onsets
    minus the reported one (submovements matched in order of peak time; one that vanished
    counts as a spread of one duration), and ``confidence = exp(−½ (onset_spread / tau)²)``:
    about 1 when the onset stays within a few ms, 0.61 at ``tau``, 0.14 at ``2 tau``.

    Examples
    --------
    >>> from kinelab.synthetic.overlapping import overlapping_reaches
    >>> rec = overlapping_reaches(seed=3, n_bouts=1, per_bout=(2, 2), noise=0.0, rate=100.0)
    >>> rec.truth[["start", "duration", "overlap"]].round(2).values.tolist()
    [[1.04, 0.63, nan], [1.34, 0.73, 0.53]]
    >>> subs = decompose(rec.positions)
    >>> subs[["start", "duration"]].round(2).values.tolist()
    [[1.04, 0.63], [1.34, 0.73]]
    """
    validate_positions(joints)
    rate = float(joints.attrs["rate"])
    lo, hi = _check_durations(durations)
    for name, value in (("max_bells", max_bells), ("n_starts", n_starts)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise KinelabError(f"{name} must be an integer >= 1, got {value!r}")
    for name, value in (("max_extra", max_extra), ("refits", refits)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
            raise KinelabError(f"{name} must be an integer >= 0, got {value!r}")
    for name, number in (
        ("penalty", penalty),
        ("floor", floor),
        ("min_amplitude", min_amplitude),
        ("tau", tau),
    ):
        if not _finite(number) or float(number) < 0 or (name == "tau" and float(number) == 0):
            raise KinelabError(f"{name} must be a finite number >= 0, got {number!r}")
    for name, number in (("max_path_ratio", max_path_ratio), ("max_total_ratio", max_total_ratio)):
        if not (_finite(number) and float(number) >= 1):
            raise KinelabError(f"{name} must be a finite number >= 1, got {number!r}")
    if fit_cutoff is not None and not (_finite(fit_cutoff) and 0 < float(fit_cutoff) < rate / 2):
        raise KinelabError(
            f"fit_cutoff must be between 0 and the Nyquist frequency {rate / 2:g} Hz, "
            f"got {fit_cutoff!r}"
        )
    if not (_finite(fit_rate) and float(fit_rate) > 0):
        raise KinelabError(f"fit_rate must be a number of Hz > 0, got {fit_rate!r}")
    step = max(1.0, rate / float(fit_rate))
    speed = joint_speed(joints, cutoff=cutoff, order=order, max_gap=max_gap)
    # The fitter was designed and tuned on the paper's bells (boundaries at the crossing,
    # Osaki's merge): its initialisation keeps them whatever find_extrema's defaults are.
    extrema = find_extrema(
        speed,
        rest_speed=rest_speed,
        min_distance=min_distance,
        placement=PAPER["placement"],
        merge=PAPER["merge"],
        min_pause=PAPER["min_pause"],
    )
    bells = find_bells(extrema, speed)
    settings = _Settings(
        rate=rate,
        durations=(lo, hi),
        max_bells=int(max_bells),
        max_extra=int(max_extra),
        n_starts=int(n_starts),
        penalty=float(penalty),
        floor=float(floor),
        min_amplitude=float(min_amplitude),
        refits=int(refits),
        tau=float(tau),
        margin=0.3,
        step=step,
        bandwidth=1.0 if fit_cutoff is None else min(1.0, 2.0 * float(fit_cutoff) * step / rate),
        max_path_ratio=float(max_path_ratio),
        max_total_ratio=float(max_total_ratio),
    )
    rng = np.random.default_rng(seed)
    from threadpoolctl import threadpool_limits

    # the fits factor small matrices; BLAS threads only cost time on them
    with threadpool_limits(limits=1, user_api="blas"):
        rows = _decompose_joints(
            joints, bells, speed, settings, rng, fit_cutoff=fit_cutoff, order=order, max_gap=max_gap
        )
    table = pd.DataFrame(rows, columns=list(SUBMOVEMENT_COLUMNS))
    table = table.astype({c: float for c in SUBMOVEMENT_COLUMNS[2:]} | {"group": np.int64})
    table["joint"] = table["joint"].astype(object)
    table = table.sort_values(["joint", "start"], kind="stable", ignore_index=True)
    table.attrs = {}
    return record_params(
        table,
        rate=rate,
        source=str(joints.attrs.get("source", "")),
        cutoff=float(cutoff) if cutoff is not None else "none",
        order=int(order),
        max_gap=float(max_gap),
        fit_cutoff=float(fit_cutoff) if fit_cutoff is not None else "none",
        fit_rate=float(fit_rate),
        rest_speed=float(rest_speed),
        min_distance=float(min_distance),
        durations=[lo, hi],
        max_bells=int(max_bells),
        max_extra=int(max_extra),
        n_starts=int(n_starts),
        penalty=float(penalty),
        floor=float(floor),
        min_amplitude=float(min_amplitude),
        max_path_ratio=float(max_path_ratio),
        max_total_ratio=float(max_total_ratio),
        refits=int(refits),
        tau=float(tau),
        seed=int(seed),
        method=(
            "sum of minimum-jerk velocity profiles fitted to the 3-D velocity per bell "
            "group (Levenberg-Marquardt, bounded by a change of variables); no submovement "
            "moving farther than the path the joint travels meanwhile; number by BIC with an "
            "error floor, also with N the effective sample size of the residual; confidence "
            "from refits on residual-shifted data"
        ),
    )


def _decompose_joints(
    joints: xr.Dataset,
    bells: pd.DataFrame,
    speed: xr.DataArray,
    cfg: _Settings,
    rng: np.random.Generator,
    *,
    fit_cutoff: float | None,
    order: int,
    max_gap: float,
) -> list[dict[str, object]]:
    """Rows of :func:`decompose` for every joint, group by group."""
    factor = UNITS_TO_METRES[joints.attrs["units"]]
    times = np.asarray(joints["time"].values, dtype=float)
    position = joints["position"]
    rows: list[dict[str, object]] = []
    group_id = 0
    margin = int(round(cfg.margin * cfg.rate))
    for j, name in enumerate(str(m) for m in joints["marker"].values):
        mine = bells[bells["joint"] == name]
        if mine.empty:
            continue
        xyz = np.asarray(position.isel(marker=j).values, dtype=float) * factor
        vel = _velocity(xyz, cfg.rate, cutoff=fit_cutoff, order=order, max_gap=max_gap)
        spd = np.asarray(speed.isel(marker=j).values, dtype=float)
        groups = _groups(mine)
        finite = np.isfinite(vel).all(axis=1)
        for group, span in zip(groups, _spans(groups, finite, margin), strict=True):
            rows += _fit_group(name, group_id, group, times, vel, spd, span, cfg, rng)
            group_id += 1
    return rows


# ------------------------------------------------------------------------------ checks
def _finite(value: Any) -> bool:
    try:
        return bool(np.isfinite(float(value)))
    except (TypeError, ValueError):
        return False


def _check_durations(durations: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in durations)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise KinelabError(
            f"durations must be (shortest, longest) s, 0 < shortest < longest, got {durations!r}"
        )
    return lo, hi


# ------------------------------------------------------------------------------ velocity
def _velocity(
    xyz: np.ndarray, rate: float, *, cutoff: float | None, order: int, max_gap: float
) -> np.ndarray:
    """Velocity (n, 3) in m/s: short gaps bridged, zero-phase low-pass per run, gradient."""
    n = xyz.shape[0]
    valid = np.isfinite(xyz).all(axis=1)
    filled = xyz.copy()
    max_missing = int(math.floor(float(max_gap) * rate + 1e-9))
    starts, stops = valid_runs(~valid)
    for a, b in zip(starts, stops, strict=True):
        if a > 0 and b < n and b - a <= max_missing:
            w = (np.arange(a, b) - (a - 1)) / (b - (a - 1))
            filled[a:b] = xyz[a - 1] * (1 - w[:, None]) + xyz[b] * w[:, None]
            valid[a:b] = True
    out = np.full((n, 3), np.nan)
    if cutoff is not None:
        from scipy.signal import butter, sosfiltfilt

        sos = butter(int(order), float(cutoff), btype="low", output="sos", fs=rate)
        padmax = max(3 * (2 * sos.shape[0] + 1), math.ceil(3.0 * rate / float(cutoff)))
        min_run = max(3, math.ceil(0.5 * rate / float(cutoff)))
    else:
        sos, padmax, min_run = None, 0, 3
    for a, b in zip(*valid_runs(valid), strict=True):
        if b - a < min_run:
            continue
        seg = filled[a:b]
        if sos is not None:
            tt = np.arange(b - a) - 0.5 * (b - a - 1)
            line = seg.mean(axis=0) + np.outer(tt, (tt @ seg) / (tt @ tt))
            seg = sosfiltfilt(sos, seg - line, axis=0, padlen=min(padmax, b - a - 1)) + line
        out[a:b] = np.gradient(seg, 1.0 / rate, axis=0)
    return out


# ------------------------------------------------------------------------------ groups
def _groups(bells: pd.DataFrame) -> list[pd.DataFrame]:
    """Runs of bells of one joint that share their boundaries (no rest between them)."""
    b = bells.sort_values("start_index", kind="stable")
    new = np.ones(len(b), dtype=bool)
    new[1:] = b["start_index"].to_numpy()[1:] != b["end_index"].to_numpy()[:-1]
    ids = np.cumsum(new)
    return [g for _, g in b.groupby(ids, sort=True)]


# ------------------------------------------------------------------------------ the model
def _model(t: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, ...]:
    """Velocity (m, 3) of submovements ``p`` (K, 5: peak, duration, ax, ay, az) and parts."""
    tc, dur, amp = p[:, 0], p[:, 1], p[:, 2:5]
    s = (t[:, None] - tc[None, :]) / dur[None, :] + 0.5
    inside = (s > 0.0) & (s < 1.0)
    s = np.where(inside, s, 0.0)
    q = s * (1.0 - s)
    g = 30.0 * q * q
    gp = 60.0 * q * (1.0 - 2.0 * s)
    phi = g / dur
    return phi @ amp, phi, g, gp, s


def _posv(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Cholesky solve of a small SPD system (LAPACK ``dposv``, without numpy's overhead)."""
    from scipy.linalg.lapack import dposv

    return dposv(a, b)


def _potrs(c: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, int]:
    """Solve with the Cholesky factor ``c`` of :func:`_posv` (LAPACK ``dpotrs``)."""
    from scipy.linalg.lapack import dpotrs

    return dpotrs(c, b)


# What _Problem._parts caches for one x: u, the bounded parameters q, 1/duration, s,
# s - s², g, phi, the Gram matrix, its Cholesky factor (None where the solve fell back
# to least squares), the amplitudes and the residual.
_Parts = tuple[
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    "np.ndarray | None",
    np.ndarray,
    np.ndarray,
]


class _Problem:
    """Residual and Jacobian of a sum of submovements on one window, for MINPACK's lmder.

    Variable projection (Golub & Pereyra 1973): for given peak times and durations the
    best displacement vectors are a linear least-squares solution, so only the 2K
    nonlinear parameters are iterated on, with Kaufman's (1975) Jacobian of the projected
    residual. The bounded parameters (peak time in ``[t_lo, t_hi]``, duration in
    ``[d_lo, d_hi]``) are mapped from free ones by ``lo + (hi − lo)(1 + sin u) / 2``, so
    the compiled Levenberg–Marquardt solver (MINPACK, which takes no bounds) can
    be used: every value of ``u`` is a feasible submovement.
    """

    def __init__(self, t: np.ndarray, v: np.ndarray, bounds: tuple[float, float, float, float]):
        self.t, self.v = t[:, None], v
        t_lo, t_hi, d_lo, d_hi = bounds
        self.lo = np.array([t_lo, d_lo])
        self.half = 0.5 * np.array([t_hi - t_lo, d_hi - d_lo])
        self._key: bytes | None = None

    def to_free(self, p: np.ndarray) -> np.ndarray:
        z = np.clip((p[:, :2] - self.lo) / self.half - 1.0, -1.0 + 1e-9, 1.0 - 1e-9)
        return np.arcsin(z).ravel()

    def _parts(self, x: np.ndarray) -> _Parts:
        key = x.tobytes()
        if key != self._key:
            u = x.reshape(-1, 2).copy()  # MINPACK reuses its buffer for the next x
            q = np.sin(u)
            q += 1.0
            q *= self.half
            q += self.lo
            inv = 1.0 / q[:, 1]
            # s clipped to [0, 1]: the profile and its derivatives vanish outside
            s = self.t - q[:, 0]
            s *= inv
            s += 0.5
            np.maximum(s, 0.0, out=s)
            np.minimum(s, 1.0, out=s)
            q1 = s - s * s
            g = q1 * q1
            g *= 30.0
            phi = g * inv
            gram = phi.T @ phi
            gram.flat[:: gram.shape[0] + 1] += 1e-12
            chol: np.ndarray | None
            chol, amp, info = _posv(gram, phi.T @ self.v)
            if info != 0:  # coincident submovements: fall back to least squares
                amp = np.linalg.lstsq(phi, self.v, rcond=None)[0]
                chol = None
            resid = phi @ amp
            resid -= self.v
            self._cache = (u, q, inv, s, q1, g, phi, gram, chol, amp, resid)
            self._key = key
        return self._cache

    def params(self, x: np.ndarray) -> np.ndarray:
        c = self._parts(x)
        return np.column_stack([c[1], c[9]])

    def fun(self, x: np.ndarray) -> np.ndarray:
        return self._parts(x)[10].ravel()

    def jac(self, x: np.ndarray) -> np.ndarray:
        u, q, inv, s, q1, g, phi, gram, chol, amp, _ = self._parts(x)
        k = q.shape[0]
        m = s.shape[0]
        chain = self.half * np.cos(u) * (inv * inv)[:, None]  # d(peak, duration)/d(free) / D²
        gp = 60.0 * q1 * (1.0 - 2.0 * s)
        deriv = np.empty((m, k, 2))
        np.multiply(gp, -chain[:, 0], out=deriv[:, :, 0])
        np.multiply(gp * (s - 0.5) + g, -chain[:, 1], out=deriv[:, :, 1])
        # d(model[i, c]) / d(theta_(k, j)) = deriv[i, k, j] · amp[k, c]
        dm = deriv.reshape(m, 1, 2 * k) * np.repeat(amp.T, 2, axis=1)[None]
        flat = dm.reshape(m, 6 * k)
        rhs = phi.T @ flat
        coef = _potrs(chol, rhs)[0] if chol is not None else np.linalg.lstsq(gram, rhs)[0]
        flat -= phi @ coef  # Kaufman: project out span(phi)
        return flat.reshape(3 * m, 2 * k)


def _amplitudes(t: np.ndarray, v: np.ndarray, tc: np.ndarray, dur: np.ndarray) -> np.ndarray:
    """Least-squares displacement vectors (K, 3) for fixed peaks and durations."""
    p = np.column_stack([tc, dur, np.zeros((tc.size, 3))])
    phi = _model(t, p)[1]
    gram = np.einsum("ik,il->kl", phi, phi) + 1e-12 * np.eye(tc.size)
    return np.linalg.solve(gram, np.einsum("ik,ic->kc", phi, v))


def _fit(
    t: np.ndarray,
    v: np.ndarray,
    tc: np.ndarray,
    dur: np.ndarray,
    bounds: tuple[float, float, float, float],
    *,
    max_nfev: int | None = None,
    tol: float = 1e-5,
) -> tuple[np.ndarray, float]:
    """Least-squares fit from one starting point; returns (params (K, 5), RSS)."""
    from scipy.optimize import leastsq

    problem = _Problem(t, v, bounds)
    t_lo, t_hi, d_lo, d_hi = bounds
    x0 = problem.to_free(np.column_stack([np.clip(tc, t_lo, t_hi), np.clip(dur, d_lo, d_hi)]))
    # MINPACK's lmder through scipy's thin wrapper: the same iterations as least_squares(
    # method="lm", x_scale="jac"), whose bookkeeping cost as much as the residuals here
    x, _, info, _, _ = leastsq(
        problem.fun,
        x0,
        Dfun=problem.jac,
        full_output=True,
        ftol=tol,
        xtol=tol,
        gtol=tol,
        maxfev=max_nfev or 20 * (tc.size + 1),
    )
    fvec = info["fvec"]
    p = problem.params(x)
    p = p[np.argsort(p[:, 0], kind="stable")]
    return p, float(np.dot(fvec, fvec))


# ------------------------------------------------------------------------------ one group
def _half_width_duration(t: np.ndarray, spd: np.ndarray, i: int, lo: float, hi: float) -> float:
    """Duration guess (s) from the half-maximum width of the speed around sample ``i``."""
    half = 0.5 * spd[i]
    left = i
    while left > 0 and spd[left] > half and np.isfinite(spd[left]):
        left -= 1
    right = i
    while right < spd.size - 1 and spd[right] > half and np.isfinite(spd[right]):
        right += 1
    width = 2.0 * min(t[i] - t[left], t[right] - t[i])
    return float(np.clip(width / _FWHM, lo, hi))


def _axis_peaks(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Times of the local maxima of each axis' ``|v|`` above a fifth of the peak speed."""
    a = np.abs(v)
    top = 0.2 * float(np.sqrt((v * v).sum(axis=1)).max())
    d = np.diff(a, axis=0)
    is_max = (d[:-1] > 0) & (d[1:] <= 0) & (a[1:-1] > top)
    idx = np.unique(np.nonzero(is_max)[0] + 1)
    if idx.size < 2:
        return t[idx]
    keep = np.concatenate(([True], np.diff(t[idx]) > 0.05))
    return t[idx[keep]]


def _duration_at(t: np.ndarray, spd: np.ndarray, x: float, lo: float, hi: float) -> float:
    """:func:`_half_width_duration` at the sample nearest to time ``x``."""
    i = int(np.clip(np.searchsorted(t, x), 0, t.size - 1))
    if not np.isfinite(spd[i]):
        return float(np.clip(0.4, lo, hi))
    return _half_width_duration(t, spd, i, lo, hi)


def _residual_duration(t: np.ndarray, r: np.ndarray, i: int, lo: float, hi: float) -> float:
    """Duration guess (s) from the half-maximum width of the residual speed at ``i``."""
    half = 0.5 * r[i]
    below = np.flatnonzero(r < half)
    left = below[below < i]
    right = below[below > i]
    a = t[left[-1]] if left.size else t[0]
    b = t[right[0]] if right.size else t[-1]
    return float(np.clip((b - a) / _FWHM, lo, hi))


def _shoulders(t: np.ndarray, spd: np.ndarray) -> np.ndarray:
    """Times of inflections of speed where acceleration keeps its sign (hidden onsets)."""
    ok = np.isfinite(spd)
    if ok.sum() < 5:
        return np.zeros(0)
    dt = t[1] - t[0]
    acc = np.gradient(np.where(ok, spd, 0.0), dt)
    jerk = np.gradient(acc, dt)
    sj = np.sign(jerk)
    up = (sj[:-1] < 0) & (sj[1:] >= 0) & (acc[1:] > 0)  # a rise slows then speeds up
    down = (sj[:-1] > 0) & (sj[1:] <= 0) & (acc[1:] < 0)  # a fall slows then speeds up
    idx = np.flatnonzero((up | down) & ok[1:] & ok[:-1]) + 1
    # strongest first: the smallest |acceleration| relative to the local speed
    strength = np.abs(acc[idx]) / np.maximum(spd[idx], 1e-9)
    return t[idx[np.argsort(strength, kind="stable")]]


def _criterion(rss: float, k: int, n_eff: float, floor: float, penalty: float) -> float:
    return n_eff * math.log(max(rss, floor) / n_eff) + penalty * 5 * k * math.log(n_eff)


def _fit_group(
    joint: str,
    group_id: int,
    group: pd.DataFrame,
    times: np.ndarray,
    vel: np.ndarray,
    spd: np.ndarray,
    span: tuple[int, int],
    cfg: _Settings,
    rng: np.random.Generator,
) -> list[dict[str, object]]:
    """Submovements of one bell group, fitted in chunks of at most ``max_bells`` bells.

    ``span`` is the range of frames the group's windows may use (its margins, clipped to
    the neighbouring groups and to the run of finite velocity).
    """
    lo_d, hi_d = cfg.durations
    starts = group["start_index"].to_numpy()
    mids = group["middle_index"].to_numpy()
    ends = group["end_index"].to_numpy()
    finite = np.isfinite(vel).all(axis=1)
    out: list[dict[str, object]] = []
    nb = len(group)
    for c0 in range(0, nb, cfg.max_bells):
        c1 = min(nb, c0 + cfg.max_bells)  # core bells c0 .. c1-1
        w0 = span[0] if c0 == 0 else int(starts[c0 - 1])
        w1 = span[1] if c1 == nb else int(ends[c1])
        keep_lo = times[int(starts[c0])]
        keep_hi = times[int(ends[c1 - 1])]
        frames = np.unique(np.round(np.arange(w0, w1 + 0.5, cfg.step)).astype(np.int64))
        frames = frames[finite[frames]]
        if frames.size < 6:
            continue
        t = times[frames]
        v = vel[frames]
        b0, b1 = max(0, c0 - 1), min(nb, c1 + 1)
        peaks = mids[b0:b1]
        tc0 = times[peaks]
        d0 = np.array([_half_width_duration(times, spd, int(i), lo_d, hi_d) for i in peaks])
        sl = slice(w0, w1 + 1)
        p, rss, r2 = _fit_chunk(t, v, tc0, d0, times[sl], spd[sl], cfg)
        last = c1 == nb
        p = p[(p[:, 0] >= keep_lo) & ((p[:, 0] < keep_hi) | (last & (p[:, 0] <= keep_hi)))]
        amp = np.linalg.norm(p[:, 2:5], axis=1)
        p = p[amp >= cfg.min_amplitude]
        if not len(p):
            continue
        spread = _onset_spread(t, v, p, cfg, rng)
        for row, sd in zip(p, spread, strict=True):
            tc, dur = float(row[0]), float(row[1])
            a = float(np.linalg.norm(row[2:5]))
            direction = row[2:5] / a
            out.append(
                {
                    "joint": joint,
                    "group": group_id,
                    "start": tc - 0.5 * dur,
                    "peak": tc,
                    "end": tc + 0.5 * dur,
                    "duration": dur,
                    "amplitude": a,
                    "direction_x": float(direction[0]),
                    "direction_y": float(direction[1]),
                    "direction_z": float(direction[2]),
                    "peak_speed": 1.875 * a / dur,
                    "confidence": float(np.exp(-0.5 * (sd / cfg.tau) ** 2))
                    if np.isfinite(sd)
                    else float("nan"),
                    "onset_spread": sd,
                    "r2": r2,
                }
            )
    return out


def _spans(groups: list[pd.DataFrame], finite: np.ndarray, margin: int) -> list[tuple[int, int]]:
    """Frames each group's fit may use.

    Its bells ± ``margin``, at most half-way to a neighbouring group, never across
    non-finite velocity.
    """
    n = finite.size
    firsts = [int(g["start_index"].iloc[0]) for g in groups]
    lasts = [int(g["end_index"].iloc[-1]) for g in groups]
    bad = np.flatnonzero(~finite)
    out = []
    for k, (a, b) in enumerate(zip(firsts, lasts, strict=True)):
        lo = a - margin
        hi = b + margin
        if k > 0:
            lo = max(lo, (lasts[k - 1] + a + 1) // 2)
        if k + 1 < len(groups):
            hi = min(hi, (b + firsts[k + 1]) // 2)
        before = bad[bad < a]
        after = bad[bad > b]
        lo = max(lo, int(before[-1]) + 1 if before.size else 0, 0)
        hi = min(hi, int(after[0]) - 1 if after.size else n - 1, n - 1)
        out.append((lo, hi))
    return out


def _travelled(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cumulative path length (m) of the joint at the samples ``t``: ∫ |v| dt, trapezoids."""
    spd = np.sqrt(np.einsum("ic,ic->i", v, v))
    return np.concatenate(([0.0], np.cumsum(0.5 * (spd[1:] + spd[:-1]) * np.diff(t))))


def _path_ratio(
    t: np.ndarray, travelled: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each submovement's displacement over the path the joint travels meanwhile, and the former.

    Returns ``(ratio, displacement)``, shape (K,) each, both over the part of its support
    ``[peak − D/2, peak + D/2]`` inside the window ``[t[0], t[-1]]``: the displacement is
    ``|a| (x(s1) − x(s0))`` with the minimum-jerk position ``x(s) = 10 s³ − 15 s⁴ + 6 s⁵``,
    the path the integral of the measured speed.
    """
    dur = p[:, 1]
    start = p[:, 0] - 0.5 * dur
    a = np.clip(start, t[0], t[-1])
    b = np.clip(start + dur, t[0], t[-1])
    s0 = (a - start) / dur
    s1 = (b - start) / dur
    done = s1**3 * (10.0 - 15.0 * s1 + 6.0 * s1 * s1) - s0**3 * (10.0 - 15.0 * s0 + 6.0 * s0 * s0)
    disp = np.linalg.norm(p[:, 2:5], axis=1) * done
    path = np.interp(b, t, travelled) - np.interp(a, t, travelled)
    return disp / np.maximum(path, 1e-12), disp


def _fit_chunk(
    t: np.ndarray,
    v: np.ndarray,
    tc0: np.ndarray,
    d0: np.ndarray,
    t_all: np.ndarray,
    spd: np.ndarray,
    cfg: _Settings,
) -> tuple[np.ndarray, float, float]:
    """Best admissible sum of submovements for one window: (params (K, 5), RSS, R²)."""
    lo_d, hi_d = cfg.durations
    bounds = (float(t[0]), float(t[-1]), lo_d, hi_d)
    total = float(np.sum(v * v))
    n_band = max(3.0 * t.size * cfg.bandwidth, 10.0)
    floor = cfg.floor**2 * total
    travelled = _travelled(t, v)

    def admissible(p: np.ndarray) -> bool:
        ratio, disp = _path_ratio(t, travelled, p)
        return bool(ratio.max() <= cfg.max_path_ratio) and float(
            disp.sum()
        ) <= cfg.max_total_ratio * float(travelled[-1])

    def repaired(p: np.ndarray, rss: float) -> tuple[np.ndarray, float, bool]:
        """Drop the worst offender (else the weakest) and refit until admissible."""
        ok = admissible(p)
        while not ok and len(p) > 1:
            ratio = _path_ratio(t, travelled, p)[0]
            if ratio.max() > cfg.max_path_ratio:
                drop = int(np.argmax(ratio))
            else:
                drop = int(np.argmin(np.linalg.norm(p[:, 2:5], axis=1)))
            rest = np.delete(p, drop, axis=0)
            p, rss = _fit(t, v, rest[:, 0], rest[:, 1], bounds)
            ok = admissible(p)
        return p, rss, ok

    def crit(rss: float, k: int, n: float = n_band) -> float:
        return _criterion(rss, k, n, floor, cfg.penalty)

    def better(p: np.ndarray, rss: float, q: np.ndarray, q_rss: float) -> bool:
        """Whether ``p`` (more submovements) is better than ``q`` by both criteria."""
        if crit(rss, len(p)) >= crit(q_rss, len(q)) - 1e-9:
            return False
        n = _independent_values(t, v, p, n_band)
        return crit(rss, len(p), n) < crit(q_rss, len(q), n)

    scales = [1.0, 0.7, 1.4, 0.5, 2.0, 0.35, 2.8][: cfg.n_starts]
    best_p, best_rss = _fit(t, v, tc0, d0, bounds)
    best_ok = admissible(best_p)
    for sc in scales[1:]:
        if best_ok and best_rss <= (1.0 - _GOOD_R2) * total:
            break  # a first fit this good is not a poor local minimum
        p, rss = _fit(t, v, tc0, d0 * sc, bounds)
        ok = admissible(p)
        if (ok, -rss) > (best_ok, -best_rss):
            best_p, best_rss, best_ok = p, rss, ok
    best_p, best_rss, _ = repaired(best_p, best_rss)
    # another start: a submovement at every peak of the speed or of one axis' |velocity|
    # (overlapping submovements in different directions peak apart on different axes)
    extra = [x for x in _axis_peaks(t, v) if np.all(np.abs(best_p[:, 0] - x) > 0.05)]
    if extra:
        peaks = np.sort(np.concatenate([best_p[:, 0], extra]))
        durs = np.array([_duration_at(t_all, spd, x, lo_d, hi_d) for x in peaks])
        p, rss, ok = repaired(*_fit(t, v, peaks, durs, bounds))
        if ok and better(p, rss, best_p, best_rss):
            best_p, best_rss = p, rss
    tried: list[float] = []
    candidates = list(_shoulders(t_all, spd))
    for _ in range(cfg.max_extra):
        if best_rss <= floor:
            break  # at the error floor no submovement can lower the criterion
        model = _model(t, best_p)[0]
        resid_speed = np.linalg.norm(v - model, axis=1)
        i_peak = int(np.argmax(resid_speed))
        options = [(float(t[i_peak]), _residual_duration(t, resid_speed, i_peak, lo_d, hi_d))]
        # the peak of each axis of the residual: submovements in other directions
        for axis in range(3):
            r = np.abs(v[:, axis] - model[:, axis])
            i = int(np.argmax(r))
            if all(abs(t[i] - o[0]) > 0.02 for o in options):
                options.append((float(t[i]), _residual_duration(t, r, i, lo_d, hi_d)))
        n_res = len(options)
        for c in candidates:
            if len(options) >= n_res + 2:
                break
            if all(abs(c - u) > 0.02 for u in tried) and abs(c - options[0][0]) > 0.02:
                options.append((float(c), float(np.clip(0.4, lo_d, hi_d))))
        starts = [(np.append(best_p[:, 0], c), np.append(best_p[:, 1], dg)) for c, dg in options]
        # or split the largest submovement in two (overlapping ones in the same direction)
        k = int(np.argmax(np.linalg.norm(best_p[:, 2:5], axis=1)))
        tc_k, d_k = best_p[k, 0], best_p[k, 1]
        starts.append(
            (
                np.concatenate([np.delete(best_p[:, 0], k), [tc_k - d_k / 8, tc_k + d_k / 8]]),
                np.concatenate([np.delete(best_p[:, 1], k), [0.8 * d_k, 0.8 * d_k]]),
            )
        )
        # fit only the start whose linear fit (amplitudes only) is best
        problem = _Problem(t, v, bounds)
        linear = [
            float(np.sum(problem.fun(problem.to_free(np.column_stack(st))) ** 2)) for st in starts
        ]
        best_start = int(np.argmin(linear))
        peaks, durs = starts[best_start]
        if best_start < len(options):
            tried.append(options[best_start][0])
        # two starts: that one, and a fresh start at the same peaks with durations read
        # from the speed again (Rohrer & Hogan 2003); the better admissible one counts
        fresh = np.array([_duration_at(t_all, spd, x, lo_d, hi_d) for x in peaks])
        round_best: tuple[np.ndarray, float, tuple[bool, float]] | None = None
        for d_start in (durs, fresh):
            p, rss = _fit(t, v, peaks, d_start, bounds)
            key = (admissible(p), -rss)
            if round_best is None or key > round_best[2]:
                round_best = (p, rss, key)
        assert round_best is not None  # (two starts were fitted)
        p, rss, (ok, _) = round_best
        if not ok:
            p, rss, ok = repaired(p, rss)
            ok = ok and len(p) > len(best_p)
        if not (ok and better(p, rss, best_p, best_rss)):
            break
        best_p, best_rss = p, rss
    # backward: remove the submovement that costs least while the criterion (N from the
    # richer model's residual) prefers fewer; never fewer than the bells it started from
    while len(best_p) > max(1, tc0.size):
        problem = _Problem(t, v, bounds)
        cost = [
            float(np.sum(problem.fun(problem.to_free(np.delete(best_p, k, axis=0))) ** 2))
            for k in range(len(best_p))
        ]
        rest = np.delete(best_p, int(np.argmin(cost)), axis=0)
        p, rss = _fit(t, v, rest[:, 0], rest[:, 1], bounds)
        n = _independent_values(t, v, best_p, n_band)
        if admissible(p) and crit(rss, len(p), n) < crit(best_rss, len(best_p), n):
            best_p, best_rss = p, rss
        else:
            break
    r2 = 1.0 - best_rss / total if total > 0 else float("nan")
    return best_p, best_rss, r2


def _independent_values(t: np.ndarray, v: np.ndarray, p: np.ndarray, n_band: float) -> float:
    """Independent values in the residual of ``p``: ``3m (1 − ρ) / (1 + ρ)`` in [10, n_band].

    ``ρ`` is the lag-one autocorrelation of the residual velocity, pooled over the axes
    (the effective sample size of an AR(1) series): white noise keeps the filter's share of
    all ``3m`` values, a smooth residual — model error, a movement that is not a sum of
    minimum-jerk profiles — only a few.
    """
    r = v - _model(t, p)[0]
    den = float(np.sum(r * r))
    rho = float(np.sum(r[1:] * r[:-1])) / den if den > 0 else 0.0
    rho = min(max(rho, 0.0), 1.0)
    return max(10.0, min(n_band, 3.0 * t.size * (1.0 - rho) / (1.0 + rho)))


def _onset_spread(
    t: np.ndarray, v: np.ndarray, p: np.ndarray, cfg: _Settings, rng: np.random.Generator
) -> np.ndarray:
    """RMS change (s) of each submovement's onset over refits on resampled data."""
    k = len(p)
    if cfg.refits == 0:
        return np.full(k, np.nan)
    model = _model(t, p)[0]
    resid = v - model
    lo_d, hi_d = cfg.durations
    bounds = (float(t[0]), float(t[-1]), lo_d, hi_d)
    onset = p[:, 0] - 0.5 * p[:, 1]
    dev = np.zeros((cfg.refits, k))
    m = t.size
    for r in range(cfg.refits):
        shifted = np.column_stack([np.roll(resid[:, c], int(rng.integers(m))) for c in range(3)])
        data = model + shifted
        tc = p[:, 0] + rng.normal(scale=0.02, size=k)
        du = p[:, 1] * np.exp(rng.normal(scale=0.15, size=k))
        q, _ = _fit(t, data, tc, du, bounds, max_nfev=10 * (k + 1), tol=1e-3)
        q_on = q[:, 0] - 0.5 * q[:, 1]
        alive = np.linalg.norm(q[:, 2:5], axis=1) >= 0.5 * np.linalg.norm(p[:, 2:5], axis=1)
        dev[r] = np.where(alive, q_on - onset, p[:, 1])
    return np.sqrt(np.mean(dev**2, axis=0))

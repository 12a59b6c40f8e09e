"""Step 3 of the method: velocity-based extrema of joint speed (Osaki et al. 2000).

:func:`find_extrema` marks, per joint, the speed maxima, the minima between them, the
arrivals at and departures from rest, and the edges of the recording; consecutive
boundary–maximum–boundary triples are the bell-shaped waveforms of
:func:`kinelab.bells.find_bells`.
"""

from __future__ import annotations

import heapq

import numpy as np
import pandas as pd
import xarray as xr

from kinelab.errors import KinelabError
from kinelab.model.contracts import validate_speed
from kinelab.settings import DEFAULTS
from kinelab.speed import valid_runs

__all__ = ["find_extrema", "EXTREMA_COLUMNS", "KINDS", "START_KINDS", "END_KINDS"]

#: Columns of the table returned by :func:`find_extrema`.
EXTREMA_COLUMNS = ("joint", "index", "time", "kind", "speed")
#: The kinds of extrema.
KINDS = ("min", "max", "rest-start", "rest-end", "edge")
#: Kinds that can start a bell.
START_KINDS = ("min", "rest-end", "edge")
#: Kinds that can end a bell.
END_KINDS = ("min", "rest-start", "edge")

# Differences of speed below this (m/s, relative to the run's peak when above 1 m/s) are
# exact plateaus: floating-point ripple of a constant speed is not a sign change.
_FLAT = 1e-9

# Internal codes.
_MIN, _MAX, _REST_START, _REST_END, _EDGE = range(5)


def find_extrema(
    speed: xr.DataArray,
    /,
    *,
    rest_speed: float = DEFAULTS.rest_speed,
    min_distance: float = DEFAULTS.min_distance,
    edges: bool = DEFAULTS.edges,
) -> pd.DataFrame:
    """Velocity-based segmentation points of every joint's speed.

    Parameters
    ----------
    speed : xarray.DataArray
        Speed on dims ``("time", "marker")`` in m/s, as returned by
        :func:`kinelab.speed.speed`; NaN where unknown.
    rest_speed : float, default 0.05
        Speed in m/s below which a joint counts as at rest ("zero" speed).
    min_distance : float, default 0.02
        Travelled distance in m (∫ speed dt) below which a dip/peak pair, or an isolated
        bell between rests, is an over-detection and is merged away.
    edges : bool, default True
        Report the first and last valid samples of every run as ``"edge"`` boundaries, so
        that movements cut by the start or end of the recording, or by a long gap, still
        form bells.

    Returns
    -------
    pandas.DataFrame
        One row per extremum, columns ``joint`` (str), ``index`` (int, frame in ``speed``),
        ``time`` (s), ``kind`` (one of ``"min"``, ``"max"``, ``"rest-start"``,
        ``"rest-end"``, ``"edge"``), ``speed`` (m/s). Sorted by joint, then time (at the
        same frame: a run's first edge, rest-start, rest-end, a run's last edge).
        ``.attrs`` holds ``rest_speed``, ``min_distance``, ``edges``, ``rate``, ``source``.

    Raises
    ------
    kinelab.ValidationError
        If ``speed`` is not a DataArray on ``("time", "marker")`` with a time coordinate.
    kinelab.KinelabError
        If ``rest_speed`` or ``min_distance`` is negative or not finite.

    Notes
    -----
    Osaki et al. (2000) segment movement at the sign changes of the derivative of speed
    and at the points where speed reaches or leaves zero, then remove over-detected points
    with a spatial criterion. Here, per joint and per *run* (maximal stretch of finite
    speed — nothing is ever found across a NaN), the rules apply in this order:

    1. **Rest.** Samples with ``speed < rest_speed`` are at rest. The first sample of a
       rest stretch is a ``"rest-start"`` (arrival: +→0 or −→0), its last sample a
       ``"rest-end"`` (departure: 0→+). A pause therefore yields two boundaries, not one
       shared minimum. A rest stretch touching a run's start has no rest-start (the
       arrival was not observed), one touching its end has no rest-end.
    2. **Sign changes.** Outside rest, a change of the sign of ``diff(speed)`` from + to −
       is a ``"max"``, from − to + a ``"min"``; plateaus (differences below 1e-9 m/s,
       i.e. floating-point ripple of a constant speed) are skipped and the extremum is
       placed at the plateau's middle sample (rounded down), like
       :func:`scipy.signal.find_peaks`. Extrema inside rest are ignored.
    3. **Edges.** The first and last samples of the run are ``"edge"`` candidates (always
       computed — the merging below uses them — and reported when ``edges=True``).
    4. **Dip merging** (the spatial criterion). A ``"min"`` is a dip between two
       neighbouring candidates, a max on at least one side. If the distance travelled
       between the dip and a neighbouring max is below ``min_distance``, the dip is not a
       real boundary: the dip and the *smaller* of its two flanking peaks are removed (the
       larger survives as the peak of the merged bell). When the other flank is an edge,
       the edge's speed plays the role of that peak (the edge itself is never removed).
       Dips are processed from the shallowest (highest speed) up, on a heap over
       candidates, so the deeper dip survives as the boundary; since a dip's flanking
       peaks only move farther away as merges proceed, one pass in that order reaches the
       stable state of "repeat until no dip/peak pair is below ``min_distance``".
    5. **Isolated bells.** A max whose neighbours are both rest or edge boundaries and
       whose bell (neighbour to neighbour) travels less than ``min_distance`` is removed
       (a noise bump during a pause); when both neighbours are rests, the rest-end and
       rest-start around it go too, so the pause stays one pause.

    Rest and edge boundaries are never removed except by rule 5.

    **NaN.** NaN speed (long gaps, runs too short to filter, a joint never seen) splits the
    signal into runs that are treated independently: each gets its own edges, no rest,
    sign change or merge looks across a NaN, and no row ever points at a NaN sample. A
    run of one sample yields one edge; an all-NaN joint yields no rows. A movement cut by
    a gap therefore ends (or starts) at an edge, and :func:`kinelab.bells.find_bells`
    never forms a bell across the gap. A peak that lies in the gap itself (speed only
    falling away from both of its edges) is not observed and yields no max.

    **Defaults**, measured on the nine hand-labelled pick-and-place runs of
    ``vMCI_segmentation/subject1_run*.tsv`` (Qualisys, 60 Hz; speed of the centroid of the
    three hand markers, 6 Hz filter; 96 labelled boundaries of top-level segments, 33
    pauses between consecutive movements; scored with
    :func:`kinelab.synthetic.reaches.score_boundaries` at ±0.15 s, ``min_distance = 0.01``):

    ==========  ================  =================  ==================  ====  ====  ====
    rest m/s    pauses → 2 rests  arrival − label    departure − label   P     R     F1
    ==========  ================  =================  ==================  ====  ====  ====
    0.01        22 / 33           +0.30 s            −0.22 s             0.38  0.51  0.44
    0.02        31 / 33           +0.28 s            −0.15 s             0.43  0.64  0.51
    0.03        33 / 33           +0.20 s            −0.12 s             0.45  0.68  0.54
    0.05        33 / 33           +0.12 s            −0.03 s             0.56  0.86  0.68
    0.06        32 / 33           +0.08 s            +0.02 s             0.58  0.91  0.71
    ==========  ================  =================  ==================  ====  ====  ====

    (arrival/departure: median signed offset of the nearest rest-start/rest-end from the
    labelled end/start around each pause.) During grasp and release the hand creeps at
    5–50 mm/s and annotators put the boundary on the deceleration "knee", where creeping
    begins: a low threshold turns pauses into a single minimum (10 mm/s) or finds the
    arrival a quarter of a second after the knee (20 mm/s). ``rest_speed = 0.05`` m/s is
    the top of the creeping range: every pause gives an arrival and a departure, close to
    the labels; above it pauses start to be lost (32/33 at 0.06, 30/33 at 0.08) and slow
    movements would vanish. It is also well above the speed noise of a still marker after
    6 Hz filtering (mean 10 mm/s, 95th percentile 19 mm/s for 1 mm white noise at 100 Hz;
    optical systems are usually quieter). With ``rest_speed = 0.05``, ``min_distance`` of
    0, 0.01, 0.02, 0.05 m gives 114, 96, 86, 73 bells (54 labelled movements), F1 0.64,
    0.68, 0.70, 0.74: the dips merged are real but small sub-movements the annotators did
    not split. ``min_distance = 0.02`` m removes the wiggles that survive filtering (a few
    mm) while keeping movements of 2 cm and more — finger, head and trunk movements of
    other joints — which larger values, tuned on 20–50 cm reaches, would erase.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> t = np.arange(300) / 100.0
    >>> bell = np.clip(np.sin(np.pi * (t - 1.0)), 0, None) * (t < 2.0)  # one 1 s bell
    >>> v = xr.DataArray(bell[:, None], dims=("time", "marker"),
    ...                  coords={"time": t, "marker": ["RHand"]})
    >>> find_extrema(v)[["index", "kind"]].to_records(index=False).tolist()
    [(0, 'edge'), (101, 'rest-end'), (150, 'max'), (199, 'rest-start'), (299, 'edge')]
    """
    values, times, joints = validate_speed(speed)
    rest = _non_negative(rest_speed, "rest_speed", "m/s")
    min_dist = _non_negative(min_distance, "min_distance", "m")

    frames: list[pd.DataFrame] = []
    for j in np.argsort(np.asarray(joints, dtype=str), kind="stable"):
        column = np.ascontiguousarray(values[:, j])  # one pass; the rules make many
        idx, kind = _joint_extrema(column, times, rest, min_dist)
        if not edges:
            keep = kind != _EDGE
            idx, kind = idx[keep], kind[keep]
        if idx.size:
            frames.append(
                pd.DataFrame(
                    {
                        "joint": joints[j],
                        "index": idx.astype(np.int64),
                        "time": times[idx],
                        "kind": np.asarray(KINDS, dtype=object)[kind],
                        "speed": column[idx],
                    }
                )
            )
    table = pd.concat(frames, ignore_index=True) if frames else _empty()
    table.attrs = {
        "rest_speed": rest,
        "min_distance": min_dist,
        "edges": bool(edges),
        "rate": float(speed.attrs.get("rate", np.nan)),
        "source": str(speed.attrs.get("source", "")),
    }
    return table


def _empty() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "joint": pd.Series([], dtype=object),
            "index": pd.Series([], dtype=np.int64),
            "time": pd.Series([], dtype=np.float64),
            "kind": pd.Series([], dtype=object),
            "speed": pd.Series([], dtype=np.float64),
        }
    )


def _non_negative(value: float, name: str, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if not (np.isfinite(v) and v >= 0):
        raise KinelabError(f"{name} must be a finite number >= 0 {unit}, got {value!r}")
    return v


def _joint_extrema(
    s: np.ndarray, t: np.ndarray, rest: float, min_dist: float
) -> tuple[np.ndarray, np.ndarray]:
    """Extrema of one joint's speed: (frame indices, kind codes), in order."""
    starts, stops = valid_runs(np.isfinite(s))
    out_idx: list[np.ndarray] = []
    out_kind: list[np.ndarray] = []
    for a, b in zip(starts, stops, strict=True):
        idx, kind = _run_extrema(s[a:b], t[a:b], rest, min_dist)
        out_idx.append(idx + a)
        out_kind.append(kind)
    if not out_idx:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(out_idx), np.concatenate(out_kind)


def _run_extrema(
    s: np.ndarray, t: np.ndarray, rest: float, min_dist: float
) -> tuple[np.ndarray, np.ndarray]:
    """Candidates of one finite run (rules 1-3), then merging (rules 4-5)."""
    n = s.size
    if n == 1:
        return np.array([0]), np.array([_EDGE])
    at_rest = s < rest

    # Rule 1: rest transitions.
    change = np.diff(at_rest.view(np.int8))
    rest_start = np.flatnonzero(change == 1) + 1  # first sample at rest
    rest_end = np.flatnonzero(change == -1)  # last sample at rest

    # Rule 2: sign changes of the derivative, plateaus skipped, outside rest.
    d = np.diff(s)
    nz = np.flatnonzero(np.abs(d) > _FLAT * max(1.0, float(s.max())))
    sg = np.sign(d[nz])
    turn = np.flatnonzero(sg[:-1] != sg[1:])
    where = (nz[turn] + 1 + nz[turn + 1]) // 2  # middle of the plateau
    is_max = sg[turn] > 0
    moving = ~at_rest[where]
    maxima, minima = where[is_max & moving], where[~is_max & moving]

    # Rule 3: edges; assemble in order (ties: first edge, rest-start, rest-end, last edge).
    idx = np.concatenate(([0], rest_start, rest_end, maxima, minima, [n - 1]))
    kind = np.concatenate(
        (
            [_EDGE],
            np.full(rest_start.size, _REST_START),
            np.full(rest_end.size, _REST_END),
            np.full(maxima.size, _MAX),
            np.full(minima.size, _MIN),
            [_EDGE],
        )
    )
    tie = np.select([kind == _REST_START, kind == _REST_END], [1, 2], default=2)
    tie[0], tie[-1] = 0, 3
    order = np.lexsort((tie, idx))
    idx, kind = idx[order].astype(np.int64), kind[order].astype(np.int64)

    if min_dist > 0 and idx.size > 2:
        cum = np.concatenate(([0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(t))))
        alive = _merge(idx, kind, s, cum, min_dist)
        idx, kind = idx[alive], kind[alive]
    return idx, kind


def _merge(
    idx: np.ndarray, kind: np.ndarray, s: np.ndarray, cum: np.ndarray, min_dist: float
) -> np.ndarray:
    """Rules 4 and 5 on one run's candidates; return the mask of survivors."""
    n = idx.size
    alive = np.ones(n, dtype=bool)
    prev = np.arange(-1, n - 1)
    nxt = np.arange(1, n + 1)
    nxt[-1] = -1
    val = s[idx]
    pos = cum[idx]

    def unlink(k: int) -> None:
        alive[k] = False
        p, q = prev[k], nxt[k]
        if p >= 0:
            nxt[p] = q
        if q >= 0:
            prev[q] = p

    # Rule 4: dips from the shallowest up.
    heap = [(-val[k], int(k)) for k in np.flatnonzero(kind == _MIN)]
    heapq.heapify(heap)
    while heap:
        _, k = heapq.heappop(heap)
        a, b = prev[k], nxt[k]
        flanks = [f for f in (a, b) if f >= 0 and kind[f] == _MAX]
        if not flanks or min(abs(pos[k] - pos[f]) for f in flanks) >= min_dist:
            continue  # never violates later: flanking peaks only move away
        if len(flanks) == 2:
            unlink(k)
            unlink(a if val[a] < val[b] else b)
        else:
            peak = flanks[0]
            other = b if peak == a else a
            unlink(k)
            if other >= 0 and kind[other] == _EDGE and val[other] >= val[peak]:
                unlink(peak)

    # Rule 5: isolated small bells between rest/edge boundaries.
    for k in np.flatnonzero(alive & (kind == _MAX)):
        a, b = prev[k], nxt[k]
        if a < 0 or b < 0 or kind[a] == _MIN or kind[b] == _MIN:
            continue
        if pos[b] - pos[a] < min_dist:
            unlink(k)
            if kind[a] == _REST_END and kind[b] == _REST_START:
                unlink(a)
                unlink(b)
    return alive

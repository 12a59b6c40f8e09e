"""Measuring how right a segmentation is: reference boundaries, pooled scores, coverage.

The boundary matcher itself is :func:`kinelab.synthetic.reaches.score_boundaries` (one-to-one
matching within ±tolerance). This module builds what it is compared against and sums the
results:

- :func:`movement_boundaries` — the boundaries a velocity-based method should find in the
  truth table of :func:`kinelab.synthetic.dancer.synthetic_dancer` (overlapping reaches share
  one boundary, at the speed minimum between them);
- :func:`read_labelled_segments` and :func:`labelled_boundaries` — hand-labelled segments
  (the ``*_manually_segmented.json`` files of the vMCI pick-and-place recordings) and the
  boundary times of one labelling level;
- :func:`segment_boundaries` — start and end times of (kept) bells of some joints;
- :func:`speed_minima` — the "simple speed minima" baseline;
- :func:`pooled_scores` — precision, recall and F1 from matches summed over recordings;
- :func:`coverage` — how much of the true movement time (and how many peaks) the kept
  bells cover;
- :func:`evaluate_dancer` and :func:`evaluate_labelled` — all of the above for one
  recording, as used by ``benchmarks/bench_accuracy.py`` and ``tests/test_accuracy.py``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from kinelab.errors import FileReadError, KinelabError
from kinelab.model.contracts import UNITS_TO_METRES, validate_positions
from kinelab.settings import DEFAULTS
from kinelab.speed import valid_runs
from kinelab.synthetic.reaches import score_boundaries, signed_errors

__all__ = [
    "LEVELS",
    "coverage",
    "evaluate_dancer",
    "evaluate_family",
    "interval_iou",
    "signed_errors",
    "evaluate_labelled",
    "independent_joints",
    "labelled_boundaries",
    "movement_boundaries",
    "movement_bounds",
    "pooled_scores",
    "read_labelled_segments",
    "segment_boundaries",
    "speed_minima",
]

#: Labelling levels understood by :func:`labelled_boundaries`.
LEVELS = ("union", "finest", "top")

#: Suffix of the labels of sub-segments in the vMCI annotations.
PART_SUFFIX = "_part"


# ------------------------------------------------------------------------------ synthetic truth
def movement_bounds(
    truth: pd.DataFrame,
    /,
    *,
    joint: str = DEFAULTS.eval_joint,
    joint_centres: xr.Dataset | None = None,
) -> pd.DataFrame:
    """Start and end (s) of one joint's true movements, as a speed-based method sees them.

    Parameters
    ----------
    truth : pandas.DataFrame
        One row per movement, columns ``joint``, ``start``, ``peak``, ``end`` (s), e.g.
        ``synthetic_dancer(...).truth``.
    joint : str, default "RHand"
        The joint whose movements are taken.
    joint_centres : xarray.Dataset, optional
        The true (noiseless) joint-centre positions, in mm or m (``.joint_centres`` of a
        :class:`kinelab.synthetic.dancer.SyntheticRecording`); used to place the boundary
        between two overlapping movements at their speed minimum.

    Returns
    -------
    pandas.DataFrame
        Columns ``start``, ``peak``, ``end`` (s), one row per movement, sorted by start.

    Notes
    -----
    A movement that starts *before* the previous one ends (superposed minimum-jerk reaches,
    Flash & Henis 1991) makes one dip in the speed between two bells, not two boundaries:
    the previous movement's end and the next one's start both become the time of the
    minimum of the true speed (central differences of ``joint_centres``) between the two
    peaks — or, without ``joint_centres``, the middle of the overlap. Only consecutive
    movements are paired. Other movements keep their true start and end (a movement
    chained to the previous one starts at the time the previous one ends).

    Examples
    --------
    >>> truth = pd.DataFrame({"joint": ["RHand"] * 3, "start": [0.5, 1.5, 2.2],
    ...                       "peak": [1.0, 1.9, 2.6], "end": [1.5, 2.3, 3.0]})
    >>> movement_bounds(truth)[["start", "end"]].values.tolist()
    [[0.5, 1.5], [1.5, 2.25], [2.25, 3.0]]
    """
    _need_columns(truth, ("joint", "start", "peak", "end"), "truth table")
    rows = truth[truth["joint"].astype(str) == joint].sort_values("start", kind="mergesort")
    start = rows["start"].to_numpy(dtype=float).copy()
    peak = rows["peak"].to_numpy(dtype=float).copy()
    end = rows["end"].to_numpy(dtype=float).copy()
    k = np.flatnonzero(start[1:] < end[:-1]) if start.size else np.zeros(0, dtype=int)
    dip = 0.5 * (start[k + 1] + end[k])
    if joint_centres is not None and k.size:
        t, v = _true_speed(joint_centres, joint)
        for n, (a, b) in enumerate(zip(peak[k], peak[k + 1], strict=True)):
            i0, i1 = np.searchsorted(t, [a, b])
            window = v[i0 : i1 + 1]
            if window.size and np.isfinite(window).any():
                dip[n] = t[i0 + int(np.nanargmin(window))]
    end[k] = dip
    start[k + 1] = dip
    return pd.DataFrame({"start": start, "peak": peak, "end": end})


def movement_boundaries(
    truth: pd.DataFrame,
    /,
    *,
    joint: str = DEFAULTS.eval_joint,
    joint_centres: xr.Dataset | None = None,
) -> np.ndarray:
    """Sorted unique boundary times (s) of :func:`movement_bounds` (starts and ends).

    Parameters
    ----------
    truth : pandas.DataFrame
        True movements (``joint``, ``start``, ``peak``, ``end`` in s).
    joint : str, default "RHand"
        The joint whose movements are taken.
    joint_centres : xarray.Dataset, optional
        True joint-centre positions (mm or m), see :func:`movement_bounds`.

    Returns
    -------
    numpy.ndarray
        Times in s; a boundary shared by two movements (chained, or overlapping: their speed
        minimum) appears once.

    Examples
    --------
    >>> truth = pd.DataFrame({"joint": ["RHand"] * 3, "start": [0.5, 1.5, 2.2],
    ...                       "peak": [1.0, 1.9, 2.6], "end": [1.5, 2.3, 3.0]})
    >>> movement_boundaries(truth).tolist()  # chained at 1.5, overlapping over 2.2-2.3
    [0.5, 1.5, 2.25, 3.0]
    """
    b = movement_bounds(truth, joint=joint, joint_centres=joint_centres)
    times = np.concatenate([b["start"].to_numpy(float), b["end"].to_numpy(float)])
    return np.unique(np.round(times, 12))


def _true_speed(joint_centres: xr.Dataset, joint: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and central-difference speed (m/s) of one joint, unfiltered."""
    validate_positions(joint_centres)
    names = [str(m) for m in joint_centres["marker"].values]
    if joint not in names:
        raise KinelabError(f"joint {joint!r} is not in the joint-centre dataset ({names})")
    xyz = joint_centres["position"].sel(marker=joint).values.astype(float)
    scale = UNITS_TO_METRES[joint_centres.attrs["units"]] * float(joint_centres.attrs["rate"])
    t = np.asarray(joint_centres["time"].values, dtype=float)
    if len(t) < 2:
        return t, np.zeros(len(t))
    return t, np.linalg.norm(np.gradient(xyz, axis=0), axis=1) * scale


def independent_joints(recording_params: Mapping[str, Any], /) -> tuple[str, ...]:
    """Joints of the synthetic dancer that make movements of their own.

    Parameters
    ----------
    recording_params : dict
        ``SyntheticRecording.params`` (its ``distractors`` entry is read).

    Returns
    -------
    tuple of str
        ``RHand`` and ``RWrist`` (the hand is rigid with the forearm, so the wrist makes the
        same reach), ``Head`` with the ``"head_nod"`` distractor, ``LHand`` and ``LWrist``
        with ``"left_reach"``. Every other joint only moves because these do (or sways).

    Examples
    --------
    >>> independent_joints({"distractors": ["head_nod"]})
    ('RHand', 'RWrist', 'Head')
    """
    distractors = set(recording_params.get("distractors", ()))
    out = ["RHand", "RWrist"]
    if "head_nod" in distractors:
        out.append("Head")
    if "left_reach" in distractors:
        out += ["LHand", "LWrist"]
    return tuple(out)


# ------------------------------------------------------------------------------ labelled data
def read_labelled_segments(path: str | os.PathLike[str], /) -> pd.DataFrame:
    """Read hand-labelled segments: a JSON list of ``{"start index", "end index", "label"}``.

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file (e.g. ``subject1_run1_manually_segmented.json`` of the vMCI
        pick-and-place recordings); opened for reading only. Indices are frame numbers as
        in the recording's ``Frame`` column.

    Returns
    -------
    pandas.DataFrame
        Columns ``start_frame``, ``end_frame`` (int), ``label`` (str), sorted by start then
        longest first.

    Raises
    ------
    kinelab.FileReadError
        If the file is missing, not JSON, or not a list of segments with those keys.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> segs = [{"start index": 160, "end index": 230, "label": "place"},
    ...         {"start index": 101, "end index": 160, "label": "reach"},
    ...         {"start index": 101, "end index": 300, "label": "trial"}]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "run1_manually_segmented.json"
    ...     _ = path.write_text(json.dumps(segs))
    ...     table = read_labelled_segments(path)
    >>> table.values.tolist()  # by start, the longest first
    [[101, 300, 'trial'], [101, 160, 'reach'], [160, 230, 'place']]
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FileReadError(path, f"cannot read the file ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileReadError(path, f"not a JSON file ({exc})") from None
    if not isinstance(data, list):
        raise FileReadError(path, f"expected a JSON list of segments, got {type(data).__name__}")
    rows = []
    for k, item in enumerate(data):
        try:
            s, e, label = item["start index"], item["end index"], item["label"]
            s, e = int(s), int(e)
        except (TypeError, KeyError, ValueError):
            raise FileReadError(
                path, f"segment {k} lacks integer 'start index'/'end index' and a 'label'"
            ) from None
        if e < s:
            raise FileReadError(path, f"segment {k} ends (frame {e}) before it starts ({s})")
        rows.append((s, e, str(label)))
    table = pd.DataFrame(rows, columns=["start_frame", "end_frame", "label"])
    table = table.astype({"start_frame": np.int64, "end_frame": np.int64, "label": object})
    table["_len"] = table["end_frame"] - table["start_frame"]
    table = table.sort_values(["start_frame", "_len"], ascending=[True, False], kind="mergesort")
    return table.drop(columns="_len").reset_index(drop=True)


def labelled_boundaries(
    segments: pd.DataFrame | Iterable[Mapping[str, Any]],
    /,
    *,
    first_frame: int,
    rate: float,
    level: str = DEFAULTS.eval_labelled_level,
) -> np.ndarray:
    """Boundary times (s) of labelled segments at one level of the labelling.

    Parameters
    ----------
    segments : pandas.DataFrame or iterable of dict
        From :func:`read_labelled_segments`, or the raw JSON records
        (``start index``, ``end index``, ``label``).
    first_frame : int
        Frame number of the recording's first sample (``ds.attrs["first_frame"]``).
    rate : float
        Sampling rate in Hz; frame *f* is at ``(f - first_frame) / rate`` s.
    level : {"union", "finest", "top"}, default "union"
        Which segments give boundaries (see Notes).

    Returns
    -------
    numpy.ndarray
        Sorted unique times in s.

    Notes
    -----
    The vMCI annotations nest sub-movements: a segment labelled ``X`` may overlap segments
    labelled ``X_part`` that split it (``approach_forward`` spans two
    ``approach_forward_part``); a part's ends may lie a few frames — occasionally over a
    second — outside its parent's. The levels:

    - ``"union"``: every distinct start and end frame of every segment (the reference of
      the vMCI example script, ``examples/pnp_segmentation.py`` of dfki-ric/vMCI_segmentation);
    - ``"finest"``: the parts, plus every segment that no part of its own label overlaps
      (the parents are dropped);
    - ``"top"``: the segments whose label does not end with ``"_part"``.

    ``idle`` segments (labelled pauses) count like any other.

    Examples
    --------
    >>> segs = [{"start index": 10, "end index": 40, "label": "reach"},
    ...         {"start index": 10, "end index": 25, "label": "reach_part"},
    ...         {"start index": 26, "end index": 40, "label": "reach_part"},
    ...         {"start index": 40, "end index": 70, "label": "move"}]
    >>> labelled_boundaries(segs, first_frame=10, rate=10.0, level="top").tolist()
    [0.0, 3.0, 6.0]
    >>> labelled_boundaries(segs, first_frame=10, rate=10.0, level="finest").tolist()
    [0.0, 1.5, 1.6, 3.0, 6.0]
    """
    if level not in LEVELS:
        raise KinelabError(f"level must be one of {', '.join(LEVELS)}, got {level!r}")
    table = _as_segment_table(segments)
    s = table["start_frame"].to_numpy(dtype=np.int64)
    e = table["end_frame"].to_numpy(dtype=np.int64)
    label = table["label"].astype(str).to_numpy()
    is_part = np.char.endswith(label.astype(str), PART_SUFFIX)
    if level == "union":
        use = np.ones(s.size, dtype=bool)
    elif level == "top":
        use = ~is_part
    else:
        use = is_part.copy()
        for k in np.flatnonzero(~is_part):
            mine = is_part & (label == label[k] + PART_SUFFIX) & (s < e[k]) & (e > s[k])
            use[k] = not mine.any()
    frames = np.unique(np.concatenate([s[use], e[use]]))
    return (frames - int(first_frame)) / float(rate)


def _as_segment_table(segments: Any) -> pd.DataFrame:
    if isinstance(segments, pd.DataFrame):
        _need_columns(segments, ("start_frame", "end_frame", "label"), "segments table")
        return segments
    rows = []
    for k, item in enumerate(segments):
        try:
            rows.append((int(item["start index"]), int(item["end index"]), str(item["label"])))
        except (TypeError, KeyError, ValueError):
            raise KinelabError(
                f"segment {k} lacks integer 'start index'/'end index' and a 'label'"
            ) from None
    return pd.DataFrame(rows, columns=["start_frame", "end_frame", "label"])


# ------------------------------------------------------------------------------ found boundaries
def segment_boundaries(
    bells: pd.DataFrame,
    /,
    *,
    joints: Sequence[str] | None = None,
    kept_only: bool = True,
    join: float = 0.0,
) -> np.ndarray:
    """Sorted unique start and end times (s) of the (kept) bells of some joints.

    Parameters
    ----------
    bells : pandas.DataFrame
        A bells table with columns ``joint``, ``start``, ``end`` (s) and, when
        ``kept_only``, ``kept`` (e.g. ``Segmentation.bells``).
    joints : sequence of str, optional
        Joints whose bells count; default all.
    kept_only : bool, default True
        Only the bells kept by pruning.
    join : float, default 0.0
        Pauses shorter than this (s) are one boundary: when a joint's bell ends less than
        ``join`` before its next bell starts, the two times are replaced by their midpoint,
        where a segmentation that tiles the recording (as human labels do) puts the one
        boundary of a brief stop. 0 keeps every start and end.

    Returns
    -------
    numpy.ndarray
        Times in s. A boundary shared by two consecutive bells of a joint (the end of one is
        the start of the next) appears once; the same time on two joints also appears once.

    Raises
    ------
    kinelab.KinelabError
        If a column is missing or ``join`` is negative or not finite.

    Examples
    --------
    >>> b = pd.DataFrame({"joint": ["RHand", "RHand", "RElbow"], "start": [0.5, 1.2, 0.5],
    ...                   "end": [1.2, 2.0, 1.1], "kept": [True, True, False]})
    >>> segment_boundaries(b, joints=["RHand", "RElbow"]).tolist()
    [0.5, 1.2, 2.0]
    >>> b = pd.DataFrame({"joint": ["RHand", "RHand"], "start": [0.5, 1.4],
    ...                   "end": [1.2, 2.0], "kept": [True, True]})
    >>> segment_boundaries(b, join=0.3).round(3).tolist()  # a 0.2 s stop: one boundary at 1.3 s
    [0.5, 1.3, 2.0]
    """
    cols = ("joint", "start", "end") + (("kept",) if kept_only else ())
    _need_columns(bells, cols, "bells table")
    try:
        join = float(join)
    except (TypeError, ValueError):
        join = float("nan")
    if not (np.isfinite(join) and join >= 0):
        raise KinelabError(f"join must be a finite number of seconds >= 0, got {join!r}")
    mask = np.ones(len(bells), dtype=bool)
    if kept_only:
        mask = mask & bells["kept"].to_numpy(dtype=bool)
    if joints is not None:
        mask = mask & bells["joint"].astype(str).isin([str(j) for j in joints]).to_numpy()
    rows = bells.loc[mask]
    if join > 0 and len(rows):
        rows = rows[np.isfinite(rows["start"].to_numpy(float))]
        rows = rows.sort_values(["joint", "start"], kind="stable")
        start = rows["start"].to_numpy(float).copy()
        end = rows["end"].to_numpy(float).copy()
        joint = rows["joint"].astype(str).to_numpy()
        gap = start[1:] - end[:-1]
        brief = (joint[1:] == joint[:-1]) & (gap >= 0) & (gap < join)
        middle = 0.5 * (end[:-1] + start[1:])
        end[:-1] = np.where(brief, middle, end[:-1])
        start[1:] = np.where(brief, middle, start[1:])
        times = np.concatenate([start, end])
    else:
        times = np.concatenate([rows["start"].to_numpy(float), rows["end"].to_numpy(float)])
    return np.unique(times[np.isfinite(times)])


def speed_minima(speed: xr.DataArray, /, *, joint: str | None = None) -> np.ndarray:
    """Times (s) of every local minimum of a speed signal: the "simple speed minima" baseline.

    Parameters
    ----------
    speed : xarray.DataArray
        Speed in m/s, dims ``("time",)`` or ``("time", "marker")`` (then ``joint`` picks
        the column), e.g. :func:`kinelab.speed.speed` output.
    joint : str, optional
        The marker/joint to use when ``speed`` has a ``marker`` dimension.

    Returns
    -------
    numpy.ndarray
        Sorted times in s of the samples found by :func:`scipy.signal.find_peaks` on
        ``-speed`` (strict local minima; a flat minimum gives its middle sample), within
        each run of finite samples separately (nothing is found next to or across NaN).
        The first and last samples are not minima.

    Examples
    --------
    >>> t = np.arange(7) / 10.0
    >>> v = xr.DataArray([0.0, 0.3, 0.1, 0.4, np.nan, 0.2, 0.5], dims="time", coords={"time": t})
    >>> speed_minima(v).tolist()
    [0.2]
    """
    from scipy.signal import find_peaks

    if not isinstance(speed, xr.DataArray) or "time" not in speed.dims:
        raise KinelabError("speed must be an xarray.DataArray with a 'time' dimension (m/s)")
    if "marker" in speed.dims:
        if joint is None:
            raise KinelabError("speed has a 'marker' dimension: name the joint")
        speed = speed.sel(marker=joint)
    if speed.ndim != 1:
        raise KinelabError(f"expected a 1-D speed signal, got dims {speed.dims}")
    v = np.asarray(speed.values, dtype=float)
    t = np.asarray(speed["time"].values, dtype=float)
    found = []
    for a, b in zip(*valid_runs(np.isfinite(v)), strict=True):
        idx, _ = find_peaks(-v[a:b])
        found.append(idx + a)
    idx = np.concatenate(found) if found else np.zeros(0, dtype=int)
    return t[np.sort(idx)]


# ------------------------------------------------------------------------------ scores
def pooled_scores(scores: Iterable[Mapping[str, Any]], /) -> dict[str, float]:
    """Precision, recall and F1 from matches summed over recordings (micro-average).

    Parameters
    ----------
    scores : iterable of dict
        Results of :func:`kinelab.synthetic.reaches.score_boundaries` (``n_found``, ``n_truth``,
        ``n_matched``; ``mean_abs_error`` in s is pooled by match count when present).

    Returns
    -------
    dict
        ``precision``, ``recall``, ``f1``, ``n_found``, ``n_truth``, ``n_matched``,
        ``mean_abs_error`` (s), with the conventions of ``score_boundaries`` (nothing found
        → precision 1; no truth → recall 1).

    Examples
    --------
    >>> a = {"n_found": 4, "n_truth": 5, "n_matched": 3}
    >>> b = {"n_found": 6, "n_truth": 5, "n_matched": 5}
    >>> s = pooled_scores([a, b])
    >>> s["precision"], s["recall"], round(s["f1"], 3)
    (0.8, 0.8, 0.8)
    """
    n_found = n_truth = n_matched = 0
    err_sum = 0.0
    for s in scores:
        n_found += int(s["n_found"])
        n_truth += int(s["n_truth"])
        m = int(s["n_matched"])
        n_matched += m
        e = s.get("mean_abs_error", float("nan"))
        if m and np.isfinite(e):
            err_sum += m * float(e)
    precision = n_matched / n_found if n_found else 1.0
    recall = n_matched / n_truth if n_truth else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "n_found": n_found,
        "n_truth": n_truth,
        "n_matched": n_matched,
        "mean_abs_error": err_sum / n_matched if n_matched else float("nan"),
    }


def coverage(
    bells: pd.DataFrame,
    truth: pd.DataFrame,
    /,
    *,
    joints: Sequence[str] = DEFAULTS.eval_hand,
    truth_joint: str = DEFAULTS.eval_joint,
    kept_only: bool = True,
) -> dict[str, float]:
    """How much of the true movements the (kept) bells of some joints cover.

    Parameters
    ----------
    bells : pandas.DataFrame
        Bells with ``joint``, ``start``, ``end`` (s) and ``kept``.
    truth : pandas.DataFrame
        True movements: ``joint``, ``start``, ``peak``, ``end`` (s).
    joints : sequence of str, default ("RHand", "RWrist")
        Joints whose bells count.
    truth_joint : str, default "RHand"
        Joint whose true movements are to be covered.
    kept_only : bool, default True
        Only kept bells count.

    Returns
    -------
    dict
        ``time``: fraction of the true movement time (union of the true
        ``[start, end]`` intervals) inside the union of the bells; ``peaks``: fraction of
        true movements whose peak time lies inside at least one bell; ``n_truth``.
        Both 1.0 when there is no true movement.

    Examples
    --------
    >>> truth = pd.DataFrame({"joint": ["RHand"] * 2, "start": [0.0, 2.0],
    ...                       "peak": [0.5, 2.5], "end": [1.0, 3.0]})
    >>> bells = pd.DataFrame({"joint": ["RHand"], "start": [0.2], "end": [1.5], "kept": [True]})
    >>> coverage(bells, truth)
    {'time': 0.4, 'peaks': 0.5, 'n_truth': 2}
    """
    _need_columns(truth, ("joint", "start", "peak", "end"), "truth table")
    cols = ("joint", "start", "end") + (("kept",) if kept_only else ())
    _need_columns(bells, cols, "bells table")
    rows = truth[truth["joint"].astype(str) == truth_joint]
    mask = bells["joint"].astype(str).isin([str(j) for j in joints]).to_numpy()
    if kept_only:
        mask = mask & bells["kept"].to_numpy(dtype=bool)
    b = bells.loc[mask]
    n = len(rows)
    if n == 0:
        return {"time": 1.0, "peaks": 1.0, "n_truth": 0}
    t_int = _merge_intervals(rows["start"].to_numpy(float), rows["end"].to_numpy(float))
    b_int = _merge_intervals(b["start"].to_numpy(float), b["end"].to_numpy(float))
    total = float(np.sum(t_int[:, 1] - t_int[:, 0]))
    inside = _intersection_length(t_int, b_int)
    peaks = rows["peak"].to_numpy(float)
    if len(b_int):
        k = np.searchsorted(b_int[:, 0], peaks, side="right") - 1
        hit = (k >= 0) & (peaks <= b_int[np.clip(k, 0, None), 1])
    else:
        hit = np.zeros(n, dtype=bool)
    return {
        "time": inside / total if total > 0 else 1.0,
        "peaks": float(hit.mean()),
        "n_truth": int(n),
    }


def _merge_intervals(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Union of intervals as sorted, disjoint ``(k, 2)`` array."""
    ok = np.isfinite(start) & np.isfinite(end) & (end >= start)
    start, end = start[ok], end[ok]
    if start.size == 0:
        return np.zeros((0, 2))
    order = np.argsort(start, kind="mergesort")
    start, end = start[order], np.maximum.accumulate(end[order])
    new = np.concatenate(([True], start[1:] > end[:-1]))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:] - 1, [start.size - 1]))
    return np.column_stack([start[first], end[last]])


def _intersection_length(a: np.ndarray, b: np.ndarray) -> float:
    """Total length of the intersection of two unions of disjoint sorted intervals."""
    if len(a) == 0 or len(b) == 0:
        return 0.0
    lo = np.maximum(a[:, None, 0], b[None, :, 0])
    hi = np.minimum(a[:, None, 1], b[None, :, 1])
    return float(np.clip(hi - lo, 0.0, None).sum())


def _need_columns(table: Any, columns: Sequence[str], what: str) -> None:
    if not isinstance(table, pd.DataFrame):
        raise KinelabError(f"{what} must be a pandas.DataFrame, got {type(table).__name__}")
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise KinelabError(f"{what} lacks column(s) {', '.join(missing)}")


# ------------------------------------------------------------------------------ one recording
def evaluate_dancer(
    recording: Any,
    segmentation: Any,
    /,
    *,
    tolerances: Sequence[float] = DEFAULTS.eval_tolerances,
    hand: Sequence[str] = DEFAULTS.eval_hand,
) -> dict[str, Any]:
    """Score a segmentation of a synthetic dancer against its truth.

    Parameters
    ----------
    recording : kinelab.synthetic.dancer.SyntheticRecording
        The recording (``truth``, ``joint_centres``, ``params``).
    segmentation : kinelab.pipeline.Segmentation
        ``segment(recording.positions, ...)``.
    tolerances : sequence of float, default (0.05, 0.1)
        Matching tolerances in s.
    hand : sequence of str, default ("RHand", "RWrist")
        Joints whose kept bells stand for the right-hand reaches.

    Returns
    -------
    dict
        ``scores``: ``{tolerance: score}`` of the kept hand bells' starts against the true
        reach starts plus their ends against the true ends (:func:`movement_bounds`;
        matches, found and true counts summed over the two, see :func:`pooled_scores`);
        ``unique``: the same boundaries as one set of unique times against
        :func:`movement_boundaries` (a shared boundary counts once); ``literal``: unique
        found times against every true start and end, overlapping reaches not merged;
        ``coverage``: :func:`coverage`; ``spurious``: number of kept bells on joints
        outside :func:`independent_joints`; ``spurious_by_joint`` and ``kept_by_joint``
        (dicts); ``distractor_peaks``: for each other independent joint of the truth
        (``Head``, ``LHand``), the fraction of its movements whose peak lies in one of its
        own kept bells (``LHand`` or ``LWrist`` for the left hand), i.e. how many
        independent movements pruning left alone; ``n_reaches``.

    Notes
    -----
    Scoring starts against starts and ends against ends gives each reach two boundaries
    of its own, so two chained reaches (the hand stops for an instant) expect an arrival
    *and* a departure, which is what a rest threshold finds, while two overlapping
    reaches expect the end of one and the start of the other at the same speed minimum.

    Examples
    --------
    >>> import kinelab
    >>> recording = kinelab.synthetic_dancer(duration=4.0)
    >>> scores = evaluate_dancer(recording, kinelab.segment(recording.positions))
    >>> scores["n_reaches"], scores["spurious"], sorted(scores["scores"])
    (3, 0, [0.05, 0.1])
    >>> at_50ms = scores["scores"][0.05]  # kept hand bells' starts and ends, within 50 ms
    >>> at_50ms["n_matched"], at_50ms["n_truth"], round(at_50ms["f1"], 3)
    (6, 6, 1.0)
    """
    truth = recording.truth
    bounds = movement_bounds(truth, joint="RHand", joint_centres=recording.joint_centres)
    bells = segmentation.bells
    mask = bells["kept"].to_numpy(dtype=bool) & bells["joint"].isin(list(hand)).to_numpy()
    hb = bells.loc[mask]
    f_start, f_end = np.unique(hb["start"].to_numpy(float)), np.unique(hb["end"].to_numpy(float))
    found = segment_boundaries(bells, joints=hand)
    reference = movement_boundaries(truth, joint="RHand", joint_centres=recording.joint_centres)
    rows = truth[truth["joint"] == "RHand"]
    literal = np.unique(np.r_[rows["start"].to_numpy(float), rows["end"].to_numpy(float)])
    kept = segmentation.segments
    allowed = independent_joints(recording.params)
    spurious = kept[~kept["joint"].isin(allowed)]
    typed = {
        tol: pooled_scores(
            [
                score_boundaries(f_start, bounds["start"].to_numpy(float), tol),
                score_boundaries(f_end, bounds["end"].to_numpy(float), tol),
            ]
        )
        for tol in tolerances
    }
    others = {"Head": ("Head",), "LHand": ("LHand", "LWrist")}
    distractor_peaks = {
        j: coverage(bells, truth, joints=js, truth_joint=j)["peaks"]
        for j, js in others.items()
        if (truth["joint"] == j).any()
    }
    return {
        "scores": typed,
        "unique": {tol: score_boundaries(found, reference, tol) for tol in tolerances},
        "literal": {tol: score_boundaries(found, literal, tol) for tol in tolerances},
        "coverage": coverage(bells, truth, joints=hand),
        "spurious": int(len(spurious)),
        "spurious_by_joint": {str(k): int(v) for k, v in spurious.groupby("joint").size().items()},
        "kept_by_joint": {str(k): int(v) for k, v in kept.groupby("joint").size().items()},
        "distractor_peaks": distractor_peaks,
        "n_reaches": int(len(rows)),
    }


def evaluate_labelled(
    found: Sequence[float],
    segments: pd.DataFrame,
    /,
    *,
    first_frame: int,
    rate: float,
    tolerances: Sequence[float] = DEFAULTS.eval_labelled_tolerances,
    levels: Sequence[str] = LEVELS,
) -> dict[str, dict[float, dict[str, float]]]:
    """Score found boundary times against labelled segments at several levels.

    Parameters
    ----------
    found : sequence of float
        Found boundary times, s (from the recording's first sample).
    segments : pandas.DataFrame
        :func:`read_labelled_segments` output.
    first_frame : int
        Frame number of the recording's first sample.
    rate : float
        Sampling rate, Hz.
    tolerances : sequence of float, default (0.1, 0.2)
        Matching tolerances in s.
    levels : sequence of str, default all of :data:`LEVELS`
        Labelling levels (see :func:`labelled_boundaries`).

    Returns
    -------
    dict
        ``{level: {tolerance: score_boundaries(...)}}``.

    Examples
    --------
    >>> segs = pd.DataFrame({"start_frame": [101, 101, 160], "end_frame": [300, 160, 230],
    ...                      "label": ["trial", "reach", "place"]})
    >>> scores = evaluate_labelled([0.0, 0.6, 1.3], segs, first_frame=101, rate=100.0,
    ...                            tolerances=(0.05,), levels=("union",))
    >>> union = scores["union"][0.05]  # truth: 0, 0.59, 1.29 and 1.99 s
    >>> union["n_matched"], union["n_truth"], round(union["f1"], 3)
    (3, 4, 0.857)
    """
    out: dict[str, dict[float, dict[str, float]]] = {}
    for level in levels:
        ref = labelled_boundaries(segments, first_frame=first_frame, rate=rate, level=level)
        out[level] = {tol: score_boundaries(found, ref, tol) for tol in tolerances}
    return out


# ------------------------------------------------------------------------------ protocol helpers


def interval_iou(
    found: Sequence[tuple[float, float]], truth: Sequence[tuple[float, float]], /
) -> float:
    """Intersection over union of two sets of time intervals (each merged into a union).

    Parameters
    ----------
    found, truth : sequence of (start, end)
        Intervals in s, e.g. kept hand bells and labelled movement segments.

    Returns
    -------
    float
        ``|found ∩ truth| / |found ∪ truth|`` of the merged intervals; 1.0 when both are
        empty.

    Examples
    --------
    >>> interval_iou([(0.0, 1.0), (2.0, 3.0)], [(0.5, 3.0)])
    0.5
    """
    a = np.asarray(found, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(truth, dtype=np.float64).reshape(-1, 2)
    ua, ub = _merge_intervals(a[:, 0], a[:, 1]), _merge_intervals(b[:, 0], b[:, 1])
    inter = _intersection_length(ua, ub)
    total = float(np.sum(ua[:, 1] - ua[:, 0]) + np.sum(ub[:, 1] - ub[:, 0])) - inter
    return inter / total if total > 0 else 1.0


def evaluate_family(
    recording: Any,
    segmentation: Any,
    /,
    *,
    tolerances: Sequence[float] = DEFAULTS.eval_tolerances,
    hand: Sequence[str] = DEFAULTS.eval_hand,
) -> dict[str, Any]:
    """Flat scores of one synthetic recording: boundaries, timing bias, pruning.

    Parameters
    ----------
    recording : kinelab.SyntheticRecording
        From :func:`kinelab.synthetic_dancer` or
        :func:`kinelab.synthetic.families.random_recording`.
    segmentation : kinelab.Segmentation
        Its segmentation.
    tolerances : sequence of float, default (0.05, 0.1)
        Matching tolerances in s.
    hand : sequence of str, default ("RHand", "RWrist")
        Joints whose kept bells stand for the right-hand reaches.

    Returns
    -------
    dict
        ``f1@<ms>`` for each tolerance (:func:`evaluate_dancer`'s typed scores);
        ``bias_start``, ``bias_end`` (s): median signed error of the kept hand bells'
        starts against the true starts of reaches that leave a still hand (not chained
        to, nor overlapping, the previous reach), and of ends against true ends followed
        by a pause, matched within the largest tolerance; ``false_per_min``: kept bells
        per recorded minute on joints that never move on their own; ``distractors_kept``:
        fraction of head-nod and left-hand movements whose peak lies in a kept bell of
        their own joint (NaN without distractors); ``n_distractors`` (their number, so
        that fractions can be pooled over recordings); ``n_reaches``; ``minutes``.

    Examples
    --------
    >>> import kinelab
    >>> recording = kinelab.synthetic_dancer(duration=4.0)
    >>> flat = evaluate_family(recording, kinelab.segment(recording.positions))
    >>> flat["f1@50"], flat["f1@100"], flat["false_per_min"], flat["n_reaches"]
    (1.0, 1.0, 0.0, 3)
    >>> round(flat["bias_start"], 3), round(flat["minutes"], 4)
    (0.005, 0.0667)
    """
    e = evaluate_dancer(recording, segmentation, tolerances=tolerances, hand=hand)
    bounds = movement_bounds(recording.truth, joint="RHand", joint_centres=recording.joint_centres)
    st, en = bounds["start"].to_numpy(float), bounds["end"].to_numpy(float)
    free_start = np.r_[True, st[1:] > en[:-1] + 1e-9] if st.size else np.zeros(0, bool)
    free_end = np.r_[st[1:] > en[:-1] + 1e-9, True] if st.size else np.zeros(0, bool)
    bells = segmentation.bells
    mask = bells["kept"].to_numpy(dtype=bool) & bells["joint"].isin(list(hand)).to_numpy()
    hb = bells.loc[mask]
    tol = max(tolerances)
    err_s = signed_errors(np.unique(hb["start"].to_numpy(float)), st[free_start], tol)
    err_e = signed_errors(np.unique(hb["end"].to_numpy(float)), en[free_end], tol)
    truth = recording.truth
    n_dis = {j: int((truth["joint"] == j).sum()) for j in e["distractor_peaks"]}
    total = sum(n_dis.values())
    kept = (
        sum(e["distractor_peaks"][j] * n for j, n in n_dis.items()) / total
        if total
        else float("nan")
    )
    t = recording.positions["time"].values
    minutes = (float(t[-1] - t[0]) + 1.0 / float(recording.positions.attrs["rate"])) / 60.0
    out: dict[str, Any] = {f"f1@{round(1000 * tl)}": e["scores"][tl]["f1"] for tl in tolerances}
    out.update(
        bias_start=float(np.median(err_s)) if err_s.size else float("nan"),
        bias_end=float(np.median(err_e)) if err_e.size else float("nan"),
        false_per_min=e["spurious"] / minutes,
        distractors_kept=kept,
        n_distractors=total,
        n_reaches=e["n_reaches"],
        minutes=minutes,
    )
    return out

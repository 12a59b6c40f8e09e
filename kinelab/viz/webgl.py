"""The WebGL attention-point viewer: its data payload and its self-contained HTML page.

One JavaScript module (three.js, bundled by esbuild from the npm packages pinned in
``js/package-lock.json`` into ``kinelab/viz/static/viewer.js`` by ``make``) draws the
joints, the skeleton and the attention points, in two hosts:

- the exported page (:func:`viewer_html`, :func:`write_viewer_html`, used by
  :func:`kinelab.export_animation` for ``.html``): the bundle inlined in a
  ``<script type="module">``, the data as JSON in a ``<script type="application/json">``;
  the page makes no network request;
- the notebook (:class:`kinelab.viz.widgets.AttentionPlayer`): the same module as an anywidget.

:func:`viewer_payload` builds the data: joint positions in the display frame (metres, z up,
:func:`kinelab.viz.scene.display_frame`) quantised to int16 per coordinate channel with an offset
and a step (:data:`POSITION_STEP`, 0.5 mm: the rounding error is at most 0.25 mm), delta
coded along time and deflated (zlib, base64); the browser inflates it with its native
``DecompressionStream``. Speeds (1 mm/s steps), skeleton edges, every bell (kept and
removed), the subject of each joint, props, joint colours and the named views go with it.
With ``predictions=True`` the peak events of the online segmenter (:mod:`kinelab.online`,
run over the joints) go too (:func:`predictions_payload`): the viewer draws each predicted
landing point, with the time left, from the peak's emission until the movement ends.

Size: about 0.4 MB per recorded minute for 39 raw markers at 100 Hz with 0.5 mm noise
(the noise dominates what is left after delta coding), 0.15 MB for 20 joint centres, plus
the bundle (about 0.5 MB, once per page).
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
import zlib
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS

__all__ = [
    "POSITION_STEP",
    "SPEED_STEP",
    "bundle_path",
    "read_bundle",
    "viewer_payload",
    "bells_payload",
    "speed_payload",
    "predictions_payload",
    "display_matrix",
    "decode_channels",
    "viewer_html",
    "write_viewer_html",
]

#: Quantisation step of the positions in m (the largest rounding error is half of it).
POSITION_STEP = 0.0005

#: Quantisation step of the speeds in m/s.
SPEED_STEP = 0.001

#: Stand-in for a missing sample (NaN) in the int16 channels.
MISSING = -32768

_UNITS_TO_METRES = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_SUBJECT_COLOURS = ("#4d4d4d", "#1764ab", "#a63603", "#238b45")
_PROGRESS_LUT_SIZE = 32


def bundle_path() -> Path:
    """Path of the built viewer bundle (``kinelab/viz/static/viewer.js``).

    Returns
    -------
    pathlib.Path
        The ES module built by ``make`` (``npm ci`` and esbuild in ``js/``); it may not
        exist in a source checkout that was never built.

    Examples
    --------
    >>> bundle_path().name
    'viewer.js'
    """
    return Path(__file__).with_name("static") / "viewer.js"


def read_bundle() -> str:
    """The viewer bundle's JavaScript source.

    Returns
    -------
    str
        The ES module text.

    Raises
    ------
    kinelab.KinelabError
        When the bundle has not been built (run ``make`` in the repository).

    Examples
    --------
    >>> source = read_bundle()  # built by ``make``
    >>> isinstance(source, str), "</script" in source
    (True, False)
    """
    path = bundle_path()
    if not path.is_file():
        raise KinelabError(
            f"{str(path)!r}: the WebGL viewer is not built; run `make` in the kinelab "
            "repository (it needs node and npm)"
        )
    return path.read_text(encoding="utf-8")


# ----------------------------------------------------------------------------- encoding
def _encode_channels(values: np.ndarray, step: float) -> dict[str, Any]:
    """(channel, time) floats -> int16 deltas, deflated, base64; NaN -> :data:`MISSING`."""
    values = np.asarray(values, dtype=float)
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(values)
        lo = np.where(finite, values, np.inf).min(axis=1)
        hi = np.where(finite, values, -np.inf).max(axis=1)
    empty = ~np.isfinite(lo)
    lo, hi = np.where(empty, 0.0, lo), np.where(empty, 0.0, hi)
    offset = (lo + hi) / 2.0
    widest = float(np.max(hi - lo)) if values.size else 0.0
    step = max(float(step), widest / 65000.0)  # a 32 m range still fits in int16
    q = np.rint((values - offset[:, None]) / step)
    q = np.where(finite, q, MISSING).astype(np.int16)
    first = np.zeros((q.shape[0], 1), dtype=np.int16)
    with np.errstate(over="ignore"):
        delta = np.diff(q, axis=1, prepend=first)  # int16 arithmetic wraps: exact inverse
    raw = np.ascontiguousarray(delta, dtype="<i2").tobytes()
    return {
        "dtype": "int16",
        "coding": "delta-zlib-base64",
        "shape": [int(q.shape[0]), int(q.shape[1])],
        "offset": [float(v) for v in offset],
        "step": step,
        "missing": MISSING,
        "data": base64.b64encode(zlib.compress(raw, 6)).decode("ascii"),
    }


def decode_channels(block: dict[str, Any], /) -> np.ndarray:
    """Decode a channel block of :func:`viewer_payload` (what the browser does), in Python.

    Parameters
    ----------
    block : dict
        ``payload["positions"]`` or ``payload["speed"]``.

    Returns
    -------
    numpy.ndarray
        Float array of shape ``block["shape"]`` (channel, time); NaN where missing.

    Examples
    --------
    >>> import numpy as np, kinelab
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=2).positions)
    >>> xyz = decode_channels(viewer_payload(seg)["positions"])  # display frame, m
    >>> xyz.shape, bool(np.nanmax(xyz[2::3]) > 1.5)              # z up: the head above 1.5 m
    ((60, 200), True)
    """
    if not isinstance(block, dict) or block.get("coding") != "delta-zlib-base64":
        raise KinelabError("not a kinelab viewer channel block (coding 'delta-zlib-base64')")
    shape = tuple(int(v) for v in block["shape"])
    delta = np.frombuffer(zlib.decompress(base64.b64decode(block["data"])), dtype="<i2")
    delta = delta.reshape(shape).astype(np.int64)
    q = ((np.cumsum(delta, axis=1) + 32768) % 65536 - 32768).astype(np.int16)
    offset = np.asarray(block["offset"], dtype=float)[:, None]
    out = offset + q.astype(float) * float(block["step"])
    out[q == int(block["missing"])] = np.nan
    return out


# ----------------------------------------------------------------------------- payload
def _check(result: Any) -> None:
    for needed in ("joints", "bells", "speed", "skeleton", "params"):
        if not hasattr(result, needed):
            raise KinelabError(
                f"the WebGL viewer needs a kinelab Segmentation (from kinelab.segment), "
                f"got {type(result).__name__}"
            )


def _names(result: Any) -> list[str]:
    return [str(m) for m in result.joints["marker"].values]


def _frames(result: Any, start: float | None, stop: float | None) -> slice:
    times = np.asarray(result.joints["time"].values, dtype=float)
    t0 = float(times[0]) if start is None else float(start)
    t1 = float(times[-1]) if stop is None else float(stop)
    if not (
        math.isfinite(t0) and math.isfinite(t1) and times[0] - 1e-9 <= t0 <= t1 <= times[-1] + 1e-9
    ):
        raise KinelabError(
            f"start/stop must satisfy {times[0]:g} <= start <= stop <= {times[-1]:g} s, "
            f"got start={t0:g}, stop={t1:g}"
        )
    first = int(np.searchsorted(times, t0 - 1e-9))
    last = int(np.searchsorted(times, t1 + 1e-9))
    return slice(first, max(last, first + 1))


def _hex(rgba: Sequence[float]) -> str:
    r, g, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def _subjects(
    names: Sequence[str], attrs: dict[str, Any]
) -> tuple[list[int], list[str], list[bool]]:
    """Subject index of each joint, the subject names, and which joints are props."""
    prefixes = [n.split(":", 1)[0] if ":" in n else "" for n in names]
    if any(prefixes):
        subjects = list(dict.fromkeys(prefixes))
    else:
        subjects = [str(attrs.get("subject", ""))]
        prefixes = [subjects[0]] * len(names)
    index = {s: i for i, s in enumerate(subjects)}
    props = ["prop" in p.lower() for p in prefixes]
    return [index[p] for p in prefixes], subjects, props


def bells_payload(
    result: Any,
    /,
    names: Sequence[str] | None = None,
    start: float | None = None,
    stop: float | None = None,
) -> dict[str, list]:
    """Every bell of a segmentation, column by column, for the viewer.

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation.
    names : sequence of str, optional
        Joint order of the viewer; default: the result's joints.
    start, stop : float, optional
        Only bells overlapping this window (s) are sent; default: all.

    Returns
    -------
    dict
        ``joint`` (index into ``names``), ``start``, ``middle``, ``end`` (s), ``peak``
        (m/s), ``kept`` (bool) and ``dependent_on`` (joint index, -1 when kept or unknown),
        one list each, sorted by start; bells of joints not in ``names`` are left out.

    Examples
    --------
    >>> import kinelab
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=4).positions)
    >>> cols = bells_payload(seg)
    >>> len(cols["start"]) == len(seg.bells), sum(cols["kept"]) == int(seg.bells["kept"].sum())
    (True, True)
    """
    _check(result)
    names = _names(result) if names is None else [str(n) for n in names]
    index = {n: i for i, n in enumerate(names)}
    bells = result.bells
    out: dict[str, list] = {
        k: [] for k in ("joint", "start", "middle", "end", "peak", "kept", "dependent_on")
    }
    if not len(bells):
        return out
    joint = bells["joint"].astype(str).map(index)
    inside = joint.notna().to_numpy().copy()
    if start is not None:
        inside &= bells["end"].to_numpy(dtype=float) >= float(start)
    if stop is not None:
        inside &= bells["start"].to_numpy(dtype=float) <= float(stop)
    chosen = bells.loc[inside].assign(_j=joint[inside].astype(int))
    chosen = chosen.sort_values(["start", "_j"], kind="stable")
    depends = chosen["dependent_on"].astype(str).map(index).fillna(-1).astype(int)
    out["joint"] = chosen["_j"].astype(int).tolist()
    for key, column in (("start", "start"), ("middle", "middle"), ("end", "end")):
        out[key] = [round(float(v), 4) for v in chosen[column]]
    out["peak"] = [round(float(v), 4) for v in chosen["peak_speed"]]
    out["kept"] = [bool(v) for v in chosen["kept"]]
    out["dependent_on"] = depends.tolist()
    return out


def speed_payload(
    result: Any, /, names: Sequence[str] | None = None, frames: slice | None = None
) -> dict[str, Any]:
    """The joints' speed (m/s) as a quantised channel block (one channel per joint).

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation (``result.speed``, m/s).
    names : sequence of str, optional
        Joint order; default: the result's joints.
    frames : slice, optional
        Frames sent; default: all.

    Returns
    -------
    dict
        A block for :func:`decode_channels` (step :data:`SPEED_STEP`).

    Examples
    --------
    >>> import numpy as np, kinelab
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=1.0).positions)
    >>> block = speed_payload(seg, frames=slice(0, 50))
    >>> block["coding"], block["shape"]  # 20 joints x 50 frames
    ('delta-zlib-base64', [20, 50])
    >>> speed = seg.speed.transpose("marker", "time").values[:, :50]
    >>> bool(np.nanmax(np.abs(decode_channels(block) - speed)) <= SPEED_STEP)
    True
    """
    _check(result)
    names = _names(result) if names is None else list(names)
    speed = result.speed.transpose("time", "marker").sel(marker=list(names))
    values = np.asarray(speed.values, dtype=float)[frames if frames is not None else slice(None)]
    return _encode_channels(values.T, SPEED_STEP)


def display_matrix(result: Any, /) -> np.ndarray:
    """The rotation from a result's data axes to the viewer's display frame (z up).

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        ``matrix @ p`` is the data-frame point ``p`` (m) in the display frame of
        :func:`viewer_payload` (:func:`kinelab.viz.scene.display_frame` of its joints).

    Examples
    --------
    >>> import numpy as np, kinelab
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=1.0).positions)
    >>> m = display_matrix(seg)
    >>> m.shape, bool(np.allclose(m @ m.T, np.eye(3)))
    ((3, 3), True)
    """
    from kinelab.viz.scene import display_frame

    _check(result)
    joints = result.joints
    units = str(joints.attrs.get("units", "m"))
    if units not in _UNITS_TO_METRES:
        raise KinelabError(f"joints dataset has unknown units {units!r}")
    pos = np.asarray(joints["position"].transpose("time", "marker", "axis").values, float)
    matrix, _ = display_frame(_names(result), pos * _UNITS_TO_METRES[units])
    return np.asarray(matrix, dtype=float)


def _online_settings(result: Any) -> dict[str, Any]:
    """The segmentation's settings that apply to :class:`kinelab.online.OnlineSegmenter`.

    Numbers of ``result.params`` (cutoff, max gap, fixed thresholds, placement, the
    ``"paper"``/``"none"`` rule and its overlap); the thresholds calibrated per joint
    (``"auto"``) and the other rules take the online defaults
    (:func:`kinelab.online.online_defaults`).
    """
    params = result.params

    def number(key: str) -> float | None:
        value = params.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            return None
        return float(value) if math.isfinite(value) else None

    settings: dict[str, Any] = {
        key: number(key) for key in ("cutoff", "max_gap", "rest_speed", "min_distance")
    }
    placement = dict(params.get("extrema") or {}).get("placement")
    if placement in ("onset", "crossing"):
        settings["placement"] = placement
    if params.get("rule") in ("paper", "none"):
        settings["rule"] = params["rule"]
        overlap = dict(params.get("rule_params") or {}).get("min_overlap")
        if isinstance(overlap, int | float) and not isinstance(overlap, bool):
            settings["min_overlap"] = float(overlap)
    return {k: v for k, v in settings.items() if v is not None}


def predictions_payload(
    result: Any,
    /,
    names: Sequence[str] | None = None,
    matrix: np.ndarray | None = None,
    start: float | None = None,
    stop: float | None = None,
) -> dict[str, Any]:
    """Where and when each movement will end, as predicted live at its peak, for the viewer.

    Runs :func:`kinelab.online.stream_dataset` over the result's joint centres (the joints
    as channels, ``model="markers"``), with the segmentation's settings where they apply
    to the online segmenter (cutoff, max gap, fixed thresholds, placement; thresholds
    calibrated per joint take the online defaults, :func:`kinelab.online.online_defaults`),
    and keeps each ``peak`` event with the ``end`` of the same movement.

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation (not modified).
    names : sequence of str, optional
        Joint order of the viewer; default: the result's joints. Peaks of joints not in
        ``names`` are left out.
    matrix : numpy.ndarray, shape (3, 3), optional
        Rotation from the data axes to the viewer's display frame
        (:func:`kinelab.viz.scene.display_frame`); default: the identity.
    start, stop : float, optional
        Only predictions shown in this window (s) are sent; default: all.

    Returns
    -------
    dict
        One list per key, one item per peak event, sorted by ``emitted_at``: ``joint``
        (index into ``names``), ``time`` (the peak, s), ``emitted_at`` (s, the recording
        time at which the segmenter knew it), ``predicted_end`` (s), ``position`` (the
        predicted end point, [x, y, z] in m in the display frame), ``end`` (the
        movement's end as the online segmenter found it, s, live; None when it never
        ended), ``bell_end`` (the end of the result's bell of that joint holding the peak,
        found offline from the whole recording, s; None when no bell holds it) and
        ``shown_until`` (``end``, else ``predicted_end``: the viewer draws the prediction
        while ``emitted_at <= t < shown_until``, as a live viewer would); plus ``params``,
        the segmenter's settings (:attr:`kinelab.online.OnlineSegmenter.params`).

    Notes
    -----
    Only attention points get a prediction: a peak is sent when the result's bell of that
    joint holding it was kept by the pruning (the bells the viewer shows as attention
    points); a peak in a dependent bell, or in none, is left out. (The online segmenter's
    own pruning is judged once per pushed chunk, too coarse at the replay's 1-s chunks.)

    Examples
    --------
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], noise=0.0005)
    >>> p = predictions_payload(segment(ds))
    >>> p["joint"], round(p["predicted_end"][0], 1), [round(v, 1) + 0.0 for v in p["position"][0]]
    ([0], 1.3, [0.3, 0.0, 1.0])
    >>> p["emitted_at"][0] < p["predicted_end"][0] <= p["shown_until"][0] + 0.05
    True
    """
    from kinelab.online import stream_dataset

    _check(result)
    names = _names(result) if names is None else [str(n) for n in names]
    index = {n: i for i, n in enumerate(names)}
    rotation = np.eye(3) if matrix is None else np.asarray(matrix, dtype=float)
    if rotation.shape != (3, 3):
        raise KinelabError(f"matrix must be a 3 x 3 rotation, got shape {rotation.shape}")
    joints = result.joints
    units = str(joints.attrs.get("units", "m"))
    if units not in _UNITS_TO_METRES:
        raise KinelabError(f"joints dataset has unknown units {units!r}")
    if units not in ("m", "mm"):  # the online segmenter reads m and mm
        joints = joints.assign(position=joints["position"] * _UNITS_TO_METRES[units])
        joints.attrs = {**result.joints.attrs, "units": "m"}
    segmenter, events = stream_dataset(joints, model="markers", **_online_settings(result))
    peaks: list[dict[str, Any]] = []
    waiting: dict[str, list[dict[str, Any]]] = {}  # peaks of each joint without their end yet
    for ev in events:  # one per event, not per sample
        if ev["type"] == "peak":
            peak = dict(ev, end=None)
            peaks.append(peak)
            waiting.setdefault(ev["joint"], []).append(peak)
        elif ev["type"] == "end":
            # the end of the movement the peak is in: the last peak between its start and end
            own = [
                k
                for k, peak in enumerate(waiting.get(ev["joint"], ()))
                if ev["start"] - 1e-9 <= peak["time"] <= ev["time"] + 1e-9
            ]
            if own:
                waiting[ev["joint"]].pop(own[-1])["end"] = float(ev["time"])
    out: dict[str, Any] = {
        k: []
        for k in (
            "joint", "time", "emitted_at", "predicted_end", "position", "end", "bell_end",
            "shown_until",
        )
    }  # fmt: skip
    bells = result.bells
    spans: dict[str, np.ndarray] = {}
    kept: dict[str, np.ndarray] = {}
    if len(bells):
        for joint, group in bells.groupby(bells["joint"].astype(str)):
            spans[str(joint)] = group[["start", "end"]].to_numpy(dtype=float)
            kept[str(joint)] = group["kept"].to_numpy(dtype=bool)
    out["params"] = {
        k: v for k, v in segmenter.params.items() if isinstance(v, int | float | str | bool)
    }
    lo = -math.inf if start is None else float(start)
    hi = math.inf if stop is None else float(stop)
    chosen = [
        p
        for p in peaks
        if p["joint"] in index
        and math.isfinite(p["predicted_end"])
        and np.isfinite(p["predicted_position"]).all()
    ]
    for p in sorted(chosen, key=lambda p: (p["emitted_at"], index[p["joint"]])):
        until = p["end"] if p["end"] is not None else p["predicted_end"]
        if until < lo or p["emitted_at"] > hi or until <= p["emitted_at"]:
            continue
        span = spans.get(p["joint"], np.empty((0, 2)))
        inside = np.flatnonzero((span[:, 0] <= p["time"]) & (p["time"] <= span[:, 1]))
        if not inside.size or not kept[p["joint"]][inside[0]]:
            continue  # not an attention point: dependent, or in no bell of the result
        where = rotation @ np.asarray(p["predicted_position"], dtype=float)
        out["joint"].append(index[p["joint"]])
        for key in ("time", "emitted_at", "predicted_end"):
            out[key].append(round(float(p[key]), 4))
        out["position"].append([round(float(v), 4) for v in where])
        out["end"].append(None if p["end"] is None else round(float(p["end"]), 4))
        out["bell_end"].append(round(float(span[inside[0], 1]), 4))
        out["shown_until"].append(round(float(until), 4))
    return out


def viewer_payload(
    result: Any,
    /,
    *,
    start: float | None = None,
    stop: float | None = None,
    view: str | Sequence[float] = DEFAULTS.view,
    trail: float = DEFAULTS.trail,
    follow: bool | None = None,
    props: Iterable[str] | None = None,
    autoplay: bool = False,
    step: float = POSITION_STEP,
    markers: Any = None,
    predictions: bool = DEFAULTS.viewer_predictions,
) -> dict[str, Any]:
    """Everything the WebGL viewer shows, as one JSON-serialisable dict.

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation to show (not modified).
    start, stop : float, optional
        First and last time sent, in s; default: the whole recording.
    view : {"front", "side", "top", "back", "left"} or (float, float), default "front"
        Initial camera: a named view (the front is inferred from left/right joint pairs as
        in :func:`kinelab.viz.scene.view_angles`) or ``(azimuth, elevation)`` in degrees (kept
        as the view named ``"custom"``).
    trail : float, default 0.3
        Length in s of the path drawn behind each active joint (0 for none).
    follow : bool, optional
        Start with the camera following the body; default: when the body travels more
        than 1 m (e.g. a sprint).
    props : iterable of str, optional
        Joints drawn faint, without bones (objects, not body parts); default: joints whose
        subject prefix (``"Prop:Ball"``) contains "prop".
    autoplay : bool, default False
        Start playing when the page opens.
    step : float, default :data:`POSITION_STEP`
        Quantisation step of the positions, m (larger for ranges over 32 m).
    markers : xarray.Dataset, optional
        The marker positions ``result`` was segmented from. The markers the pipeline left
        out of the joints (``result.params["excluded_markers"]``: props, sync and reference
        markers) are then shown too, as props:
        faint, without bones, bells or speed. It must have the result's frames.
    predictions : bool, default False
        Also send the live predictions of where and when each movement ends (key
        ``predictions``, :func:`predictions_payload`, in the display frame): the viewer
        draws a cross at each predicted landing point in the joint's colour, labelled with
        the time left, from the peak's emission until the movement ends.

    Returns
    -------
    dict
        Keys ``format`` ("kinelab-viewer"), ``version``, ``title``, ``rate`` (Hz), ``t0``
        (s), ``n`` (frames), ``joints``, ``subject`` (index per joint), ``subjects``,
        ``subject_colours``, ``prop`` (bool per joint), ``colours`` (hex per joint),
        ``edges`` (index pairs), ``positions`` (channel 3·j + k = display axis k of joint
        j, m), ``speed`` (one channel per joint, m/s), ``bells`` (:func:`bells_payload`),
        ``views`` ({name: [azimuth, elevation]} in degrees), ``view``, ``axes`` (data axis
        shown along display x, y, z), ``lut`` (bell-progress colours, start → end),
        ``grey``, ``trail`` (s), ``follow``, ``autoplay``; with ``predictions``, also
        ``predictions`` (:func:`predictions_payload`).

    Notes
    -----
    Sizes of a highlighted point follow the bell's weight (0 at its start and end, 1 at
    its middle) and its colour the progress through the bell, as
    :func:`kinelab.viz.scene.bell_state` and :func:`kinelab.viz.style.point_style` do; the
    browser computes them from the bells at each frame. Positions are those of the recording's
    frames (no resampling); the viewer shows the frame nearest the playback time.

    Examples
    --------
    >>> import kinelab
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=2).positions)
    >>> p = viewer_payload(seg)
    >>> p["n"], len(p["joints"]), p["positions"]["shape"]
    (200, 20, [60, 200])
    """
    from kinelab.viz.scene import _quiet_nan, display_frame, view_angles
    from kinelab.viz.style import joint_colours, point_style

    _check(result)
    named = ("front", "side", "top", "back", "left")
    if isinstance(view, str) and view not in named:
        raise KinelabError(f"view must be one of {', '.join(named)} or (azimuth, elevation)")
    trail = float(trail or 0.0)
    if not (math.isfinite(trail) and trail >= 0):
        raise KinelabError(f"trail must be a duration >= 0 in s, got {trail}")
    step = float(step)
    if not (math.isfinite(step) and step > 0):
        raise KinelabError(f"step must be a positive length in m, got {step}")
    names = _names(result)
    joints = result.joints
    units = str(joints.attrs.get("units", "m"))
    if units not in _UNITS_TO_METRES:
        raise KinelabError(f"joints dataset has unknown units {units!r}")
    frames = _frames(result, start, stop)
    pos = np.asarray(joints["position"].transpose("time", "marker", "axis").values, float)
    pos = pos * _UNITS_TO_METRES[units]
    matrix, axes = display_frame(names, pos)  # the front from the body's joints only
    left_out = _left_out(result, markers, pos.shape[0])
    body_names = list(names)
    if left_out:
        names = names + list(left_out)
        pos = np.concatenate([pos, np.stack(list(left_out.values()), axis=1)], axis=1)
    display = (pos @ matrix.T)[frames]
    views = {
        name: [round(float(v), 3) for v in view_angles(name, names, display)] for name in named
    }
    if not isinstance(view, str):
        views["custom"] = [round(float(v), 3) for v in view_angles(view, names, display)]
        view = "custom"
    subject, subjects, prop = _subjects(body_names, dict(joints.attrs))
    index_of = {name: k for k, name in enumerate(subjects)}
    subject += [index_of.get(_prefix(m), -1) for m in left_out]  # -1: of no subject
    prop += [True] * len(left_out)
    if props is not None:
        wanted = {str(p) for p in ([props] if isinstance(props, str) else props)}
        unknown = sorted(wanted - set(names))
        if unknown:
            raise KinelabError(f"props {unknown} are not joints of this result")
        prop = [n in wanted or n in left_out for n in names]
    body = np.asarray([not p for p in prop]) if not all(prop) else np.ones(len(names), bool)
    with np.errstate(invalid="ignore"), _quiet_nan():
        centre = np.nanmean(display[:, body], axis=1)
        travel = np.nanmax(centre, axis=0) - np.nanmin(centre, axis=0)
    travelled = float(np.nanmax(travel[:2])) if np.isfinite(travel[:2]).any() else 0.0
    if follow is None:
        follow = travelled > 1.0
    index = {n: i for i, n in enumerate(names)}
    edges = [
        [index[a], index[b]]
        for a, b in getattr(result.skeleton, "edges", ())
        if a in index and b in index and not (prop[index[a]] or prop[index[b]])
    ]
    colours = joint_colours(names)
    ramp = np.linspace(0.0, 1.0, _PROGRESS_LUT_SIZE)
    _, lut = point_style(np.ones(ramp.size, bool), np.ones(ramp.size), ramp)
    _, grey = point_style(np.zeros(1, bool), np.zeros(1), np.zeros(1))
    times = np.asarray(joints["time"].values, dtype=float)
    rate = float(joints.attrs.get("rate") or result.params.get("rate") or 0.0)
    if not rate > 0:
        rate = 1.0 / float(np.median(np.diff(times))) if times.size > 1 else 1.0
    source = str(result.params.get("source") or joints.attrs.get("source") or "")
    channels = np.transpose(display, (1, 2, 0)).reshape(len(names) * 3, -1)
    speed = speed_payload(result, body_names, frames)
    if left_out:  # no speed for what is not a joint
        speed = _encode_channels(
            np.vstack([decode_channels(speed), np.full((len(left_out), display.shape[0]), np.nan)]),
            SPEED_STEP,
        )
    payload = {
        "format": "kinelab-viewer",
        "version": 1,
        "title": source,
        "rule": str(result.params.get("rule", "")),
        "rate": rate,
        "t0": round(float(times[frames.start]), 6),
        "n": int(display.shape[0]),
        "joints": names,
        "subject": subject,
        "subjects": subjects,
        "subject_colours": [
            _SUBJECT_COLOURS[i % len(_SUBJECT_COLOURS)] for i in range(len(subjects))
        ],
        "prop": prop,
        "colours": [_hex(colours[n]) for n in names],
        "edges": edges,
        "positions": _encode_channels(channels, step),
        "speed": speed,
        "bells": bells_payload(
            result, names, float(times[frames.start]), float(times[frames.stop - 1])
        ),
        "views": views,
        "view": view,
        "axes": list(axes),
        "lut": [_hex(c) for c in lut],
        "grey": _hex(grey[0]),
        "trail": trail,
        "follow": bool(follow),
        "autoplay": bool(autoplay),
    }
    if predictions:
        payload["predictions"] = predictions_payload(
            result,
            names,
            matrix,  # the predicted positions are in m, as the display frame
            float(times[frames.start]),
            float(times[frames.stop - 1]),
        )
    return payload


def _prefix(label: str) -> str:
    return label.split(":", 1)[0].strip() if ":" in label else ""


def _left_out(result: Any, markers: Any, n: int) -> dict[str, np.ndarray]:
    """Positions (time, axis) in m of the markers the pipeline left out of the joints.

    Those of ``params["excluded_markers"]`` (props found by ``find_props``), and with
    subject-prefixed joints (``SUBJECT:JOINT``) the markers of no subject's prefix group,
    which :func:`kinelab.joint_centres` leaves out of every subject's joints.
    """
    if markers is None:
        return {}
    position = getattr(markers, "data_vars", {}).get("position")
    if position is None or "marker" not in position.dims:
        raise KinelabError("markers must be a kinelab position dataset (kinelab.load)")
    source = str(markers.attrs.get("source") or "markers")
    units = str(markers.attrs.get("units", "m"))
    if units not in _UNITS_TO_METRES:
        raise KinelabError(f"{source!r}: unknown units {units!r}")
    if position.sizes.get("time") != n:
        raise KinelabError(
            f"{source!r}: {position.sizes.get('time')} frames, the result has {n}: "
            "pass the positions the result was segmented from"
        )
    labels = [str(m) for m in markers["marker"].values]
    joints = set(_names(result))
    excluded = [str(e).split("=", 1)[0] for e in result.params.get("excluded_markers", ())]
    subjects = {_prefix(j) for j in joints}
    if "" not in subjects:  # several subjects: a marker of no subject's group belongs to no body
        excluded += [m for m in labels if _prefix(m) not in subjects]
    chosen = [m for m in dict.fromkeys(excluded) if m in labels and m not in joints]
    if not chosen:
        return {}
    values = position.transpose("time", "marker", "axis").sel(marker=chosen).values
    values = np.asarray(values, dtype=float) * _UNITS_TO_METRES[units]
    return {m: values[:, k] for k, m in enumerate(chosen)}


# ----------------------------------------------------------------------------- the page
def _json_for_script(data: Any) -> str:
    """JSON safe inside ``<script type="application/json">``: no ``<``, ``>``, ``&``."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    for char, escaped in (
        ("<", "\\u003c"),
        (">", "\\u003e"),
        ("&", "\\u0026"),
        ("\u2028", "\\u2028"),
        ("\u2029", "\\u2029"),
    ):
        text = text.replace(char, escaped)
    return text


_SCRIPT_END = re.compile(r"</script|<!--", re.IGNORECASE)


def viewer_html(payload: dict[str, Any], /, *, title: str | None = None) -> str:
    """The self-contained viewer page for a payload of :func:`viewer_payload`.

    Parameters
    ----------
    payload : dict
        From :func:`viewer_payload`.
    title : str, optional
        Page title (escaped); default: "kinelab attention points — <source>".

    Returns
    -------
    str
        The HTML page: the bundle inlined as a module script and the data as JSON (every
        ``<``, ``>`` and ``&`` escaped, so labels and file names stay data).

    Raises
    ------
    kinelab.KinelabError
        When the bundle is not built, or would end its script element early.

    Examples
    --------
    >>> import kinelab
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=1.0).positions)
    >>> page = viewer_html(viewer_payload(seg), title="<b>take 1</b>")
    >>> page.startswith("<!DOCTYPE html>"), "<title>&lt;b&gt;take 1&lt;/b&gt;</title>" in page
    (True, True)
    """
    bundle = read_bundle()
    if _SCRIPT_END.search(bundle):
        raise KinelabError(f"{str(bundle_path())!r}: the bundle contains '</script' or '<!--'")
    if title is None:
        source = str(payload.get("title") or "")
        title = f"kinelab attention points — {source}" if source else "kinelab attention points"
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        '<meta name="generator" content="kinelab">\n'
        f"<title>{html.escape(title)}</title>\n"
        "<style>html,body{margin:0;background:#fff;font-family:system-ui,sans-serif}"
        "#kinelab-viewer{padding:6px}</style>\n</head>\n<body>\n"
        '<div id="kinelab-viewer"></div>\n'
        '<script type="application/json" id="kinelab-viewer-data">'
        f"{_json_for_script(payload)}</script>\n"
        f'<script type="module">\n{bundle}\n</script>\n</body>\n</html>\n'
    )


def write_viewer_html(result: Any, path: str | Path, /, **kwargs: Any) -> Path:
    """Write the viewer page of ``result`` to ``path`` (atomically).

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation to show.
    path : str or pathlib.Path
        Output ``.html`` file (its folder must exist).
    **kwargs
        Passed to :func:`viewer_payload`.

    Returns
    -------
    pathlib.Path
        The path written.

    Examples
    --------
    >>> import tempfile, kinelab
    >>> from pathlib import Path
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=1.0).positions)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = write_viewer_html(seg, Path(tmp) / "viewer.html", view="side")
    ...     page = out.read_text(encoding="utf-8")
    >>> out.name, page.count('id="kinelab-viewer-data"')
    ('viewer.html', 1)
    """
    from kinelab._atomic import atomic_path

    path = Path(path)
    text = viewer_html(viewer_payload(result, **kwargs))
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8", newline="\n")
    return path

"""Step 6 of the method: attention segments labelled by joint, the whole pipeline in one call.

:func:`segment` chains steps 1-5 (joint centres → speed → extrema → bells → pruning) and
returns a :class:`Segmentation` holding every intermediate result, the parameters used and
helpers to ask "which joints draw attention at time *t*?".
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from kinelab._atomic import atomic_path
from kinelab._params import jsonable as _jsonable
from kinelab.errors import KinelabError, OutputError
from kinelab.model.contracts import is_dask, validate_positions
from kinelab.model.skeleton import Skeleton
from kinelab.pruning import bind_rule_params, prune, resolve_rule
from kinelab.settings import DEFAULTS

__all__ = ["segment", "segment_chunked", "segment_file", "Segmentation", "CSV_COLUMNS"]

#: What :func:`segment` can prune (``level``).
LEVELS = ("bells", "submovement")
#: The keywords of :func:`kinelab.find_extrema` that shape its rules (besides the two
#: thresholds ``rest_speed`` and ``min_distance``): what an ``extrema`` dict may set with
#: those two, and what ``params["extrema"]`` records, in this order.
_EXTREMA_RULES = (
    "placement",
    "merge",
    "min_prominence",
    "min_pause",
    "pause_noise",
    "knee_level",
    "knee_tail",
    "knee_shape",
    "knees_first",
    "moving_edges",
)

#: Columns of :meth:`Segmentation.to_csv`, in this order.
CSV_COLUMNS = (
    "joint",
    "start",
    "middle",
    "end",
    "peak_speed",
    "distance",
    "kept",
    "dependent_on",
    "start_frame",
    "end_frame",
)


@dataclass(frozen=True, repr=False)
class Segmentation:
    """Result of :func:`segment`: every stage's output and the parameters used.

    Attributes
    ----------
    joints : xarray.Dataset
        Joint-centre positions (stage 1; ``marker`` holds joint names).
    skeleton : kinelab.model.skeleton.Skeleton
        Parent → child links between the joints.
    speed : xarray.DataArray
        Joint speed in m/s on ``("time", "marker")`` (stage 2).
    extrema : pandas.DataFrame
        Velocity-based extrema (stage 3).
    bells : pandas.DataFrame
        Every bell found (stage 4) with the pruning verdict: ``kept`` (bool) and
        ``dependent_on`` (str, ``""`` when kept).
    params : dict
        Every parameter used, JSON-serialisable (see :func:`segment`).
    submovements : pandas.DataFrame or None
        With ``level="submovement"``: the :func:`kinelab.decompose` table with its movement
        segments (:func:`kinelab.decompose.submovement_segments`) and the pruning verdict
        (``kept``, ``dependent_on``, a segment's for each of its submovements); then
        :attr:`bells` holds one row per segment (its start and end; ``middle`` the peak of
        its largest submovement, ``distance`` the sum of their amplitudes). None otherwise.
    """

    joints: xr.Dataset
    skeleton: Skeleton
    speed: xr.DataArray
    extrema: pd.DataFrame
    bells: pd.DataFrame
    params: dict[str, Any] = field(default_factory=dict)
    submovements: pd.DataFrame | None = None

    # ------------------------------------------------------------------ views
    @property
    def segments(self) -> pd.DataFrame:
        """The kept bells (a copy; the index is that of :attr:`bells`)."""
        return self.bells.loc[self.bells["kept"].to_numpy(dtype=bool)].copy()

    @property
    def joint_names(self) -> list[str]:
        """Joint names in the order of the joints dataset."""
        return [str(m) for m in self.joints["marker"].values]

    def attention_mask(self, times: Any = None, /) -> xr.DataArray:
        """Which joints hold attention at each time: True inside a kept bell.

        Parameters
        ----------
        times : array_like of float, optional
            Times in s; default: the recording's time coordinate.

        Returns
        -------
        xarray.DataArray
            bool, dims ``("time", "marker")``; ``mask[i, j]`` is True when a kept bell of
            joint *j* spans ``times[i]`` (``start <= t <= end``).

        Notes
        -----
        Per joint, with the kept bells' starts and ends sorted separately, the number of
        bells spanning *t* is ``#(start <= t) - #(end < t)`` — two
        :func:`numpy.searchsorted` calls for all times at once, valid even for overlapping
        bells.
        """
        if times is None:
            t = np.asarray(self.speed["time"].values, dtype=float)
        else:
            t = np.atleast_1d(np.asarray(times, dtype=float))
            if t.ndim != 1:
                raise KinelabError(f"times must be a 1-D array of seconds, got shape {t.shape}")
        names = self.joint_names
        mask = np.zeros((t.size, len(names)), dtype=bool)
        kept = self.segments
        for j, name in enumerate(names):
            rows = kept[kept["joint"] == name]
            if rows.empty:
                continue
            starts = np.sort(rows["start"].to_numpy(dtype=float))
            ends = np.sort(rows["end"].to_numpy(dtype=float))
            inside = np.searchsorted(starts, t, side="right") - np.searchsorted(ends, t, "left")
            mask[:, j] = inside > 0
        return xr.DataArray(
            mask,
            dims=("time", "marker"),
            coords={"time": t, "marker": np.array(names, dtype=object)},
            name="attention",
        )

    def attention_at(self, t: float, /) -> list[str]:
        """Joints whose kept bell spans time ``t``.

        Parameters
        ----------
        t : float
            Time in s.

        Returns
        -------
        list of str
            Joint names, in the order of the joints dataset; empty when nothing moves.
            For many times at once use :meth:`attention_mask`.
        """
        if not isinstance(t, Real) and np.ndim(t) != 0:
            raise KinelabError("attention_at takes one time in s; use attention_mask(times)")
        row = self.attention_mask([float(t)]).values[0]
        return [name for name, on in zip(self.joint_names, row, strict=True) if on]

    # ------------------------------------------------------------------ output
    def to_csv(self, path: str | os.PathLike[str], /) -> Path:
        """Write all bells with their verdict as CSV, atomically.

        Parameters
        ----------
        path : str or os.PathLike
            Output file. Columns, exactly: ``joint,start,middle,end,peak_speed,distance,
            kept,dependent_on,start_frame,end_frame`` (times in s from the first frame, peak
            speed in m/s, distance in m; ``kept`` is ``True``/``False``; ``dependent_on``
            empty for kept bells; ``start_frame``/``end_frame`` the file's own frame numbers
            of ``start``/``end``: ``params["first_frame"] + round(t * rate)``).

        Returns
        -------
        pathlib.Path
            The path written.

        Raises
        ------
        kinelab.OutputError
            If the folder does not exist or ``path`` is the input recording.
        """
        path = Path(path)
        if not path.parent.is_dir():
            raise OutputError(f"{str(path)!r}: folder {str(path.parent)!r} does not exist")
        source = str(self.params.get("source") or "")
        if source and Path(source).exists() and path.exists():
            if Path(source).resolve() == path.resolve():
                raise OutputError(f"{str(path)!r}: refusing to overwrite the input recording")
        table = self.bells.loc[:, list(CSV_COLUMNS[:-2])].copy()
        first = int(self.params.get("first_frame", 0))
        rate = float(self.params.get("rate", 1.0))
        for name, column in (("start_frame", "start"), ("end_frame", "end")):
            seconds = table[column].to_numpy(dtype=float)
            table[name] = first + np.rint(seconds * rate).astype(np.int64)
        with atomic_path(path) as tmp:
            table.to_csv(tmp, index=False, float_format="%.9g", lineterminator="\n")
        return path

    def summary(self) -> str:
        """A short text report: joints, bells found and bells kept per joint."""
        bells = self.bells
        names = self.joint_names
        found = bells.groupby("joint").size() if len(bells) else pd.Series(dtype=int)
        kept = (
            bells.loc[bells["kept"]].groupby("joint").size() if len(bells) else pd.Series(dtype=int)
        )
        rule_params = self.params.get("rule_params") or {}
        settings = ", ".join(f"{k}={v}" for k, v in rule_params.items())
        lines = [
            f"source:  {self.params.get('source') or '(array)'}",
            f"joints:  {len(names)} ({self.params.get('joint_model', '?')} model)",
            f"rule:    {self.params.get('rule', '?')}" + (f" ({settings})" if settings else ""),
            f"bells:   {len(bells)} found, {int(bells['kept'].sum()) if len(bells) else 0} kept",
        ]
        if names:
            width = max(5, *(len(n) for n in names))
            lines.append("")
            lines.append(f"  {'joint':<{width}}  found  kept")
            for name in names:
                n_found = int(found.get(name, 0))
                n_kept = int(kept.get(name, 0))
                lines.append(f"  {name:<{width}}  {n_found:5d}  {n_kept:4d}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        n = len(self.bells)
        k = int(self.bells["kept"].sum()) if n else 0
        return (
            f"<Segmentation {self.params.get('source') or '(array)'}: "
            f"{len(self.joint_names)} joints, {n} bells, {k} kept, "
            f"rule={self.params.get('rule', '?')!r}>"
        )


def segment(
    ds: xr.Dataset,
    /,
    *,
    model: Any = DEFAULTS.model,
    rule: Any = DEFAULTS.rule,
    cutoff: float = DEFAULTS.cutoff,
    max_gap: float = DEFAULTS.max_gap,
    rest_speed: float | None = None,
    min_distance: float | None = None,
    edges: bool = DEFAULTS.edges,
    extrema: str | dict[str, Any] = DEFAULTS.extrema,
    level: str = DEFAULTS.level,
    **rule_params: Any,
) -> Segmentation:
    """Segment a recording into attention points: bells of joint speed, pruned.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset (markers, or joints with ``kind="joints"``), in mm or m.
        Not modified.
    model : str, path or dict, default "auto"
        Joint model for :func:`kinelab.joint_centres.joint_centres`.
    rule : str or callable, default "lineage"
        Pruning rule (see :func:`kinelab.pruning.rules`) or a rule function. ``"lineage"``
        was chosen by ``benchmarks/bench_accuracy.py``: it keeps head nods and the other
        hand, which the paper's rule (``"paper"``, selectable) removes.
    cutoff : float, default 6.0
        Low-pass cut-off of the speed filter in Hz.
    max_gap : float, default 0.1
        Longest gap bridged before differentiation, in s.
    rest_speed : float or "auto", optional
        Speed below which a joint is at rest, in m/s; default: that of ``extrema``
        (``"auto"``: calibrated per joint, :func:`kinelab.extrema.calibrate_rest`).
    min_distance : float or "auto", optional
        Distance below which a sub-movement is merged away, in m; default: that of
        ``extrema``.
    edges : bool, default True
        Let the first/last valid samples bound bells (movements cut by the recording).
    extrema : "auto", "paper" or dict, default "auto"
        Settings of :func:`kinelab.extrema.find_extrema`: ``"auto"`` its defaults
        (self-calibrated thresholds, boundaries at the onset read from the flank, prominence
        merging);
        ``"paper"`` the published method (:data:`kinelab.extrema.PAPER`: 0.05 m/s,
        0.02 m, boundaries at the threshold crossing, Osaki's spatial criterion); a dict
        of its keywords (``placement``, ``merge``, ``min_prominence``, ...). An explicit
        ``rest_speed`` or ``min_distance`` overrides either.
    level : {"bells", "submovement"}, default "bells"
        What is pruned: the paper's bells, or the minimum-jerk submovements of
        :func:`kinelab.decompose` (same ``cutoff``, ``max_gap``, ``rest_speed`` and
        ``min_distance``), grouped into movement segments by
        :func:`kinelab.decompose.submovement_segments`: a submovement starts a segment
        where the speed shows a new movement (a rest or a speed minimum before it), or at
        its fitted onset on a joint whose one-submovement fits reach a median R² of
        ``settings.fit_min_single_r2`` (``settings.fit_hidden_onsets="auto"``); otherwise it
        is merged into the previous one. Each segment is pruned as one bell and its verdict
        holds for its submovements. With ``"submovement"`` the result's ``submovements``
        holds the decomposition (fitted onsets in ``start``, the segments in ``unit``,
        ``evidence``, ``segment_start``, ``segment_end``), ``bells`` one row per segment,
        and ``params`` records ``level``, the ``decompose`` settings and ``segments``.
    **rule_params
        Parameters of the pruning rule, e.g. ``min_overlap`` (fraction) or ``max_links``.

    Returns
    -------
    Segmentation
        With ``params`` = {``kinelab_version``, ``source``, ``rate`` (Hz), ``units``,
        ``model`` (as given), ``joint_model`` (as resolved), ``cutoff`` (Hz), ``max_gap``
        (s), ``rest_speed`` (m/s or ``"auto"``), ``min_distance`` (m or ``"auto"``),
        ``rest_speed_by_joint``, ``min_distance_by_joint`` (values used), ``extrema``
        (the other extrema settings), ``edges``, ``rule`` (name),
        ``rule_params`` (all, defaults included)}, JSON-serialisable.

    Raises
    ------
    kinelab.ValidationError
        If ``ds`` does not follow the position data model.
    kinelab.KinelabError
        For an unknown rule or rule parameter (checked before any computation) and the
        errors of each stage.

    Examples
    --------
    A hand and elbow reaching together (the elbow travels less), then a separate
    left-hand movement:

    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions(
    ...     [Reach(0.5, 1.0, (0.2, 0.0, 0.0), ("RElbow", "RHand")),
    ...      Reach(0.5, 1.0, (0.2, 0.0, 0.1), ("RHand",)),
    ...      Reach(2.0, 0.8, (0.0, 0.25, 0.0), ("LHand",))],
    ...     joints=["RElbow", "RHand", "LHand"])
    >>> seg = segment(ds)
    >>> seg.bells[["joint", "kept", "dependent_on"]].to_records(index=False).tolist()
    [('LHand', True, ''), ('RElbow', False, 'RHand'), ('RHand', True, '')]
    >>> seg.attention_at(1.0), seg.attention_at(2.4), seg.attention_at(1.8)
    (['RHand'], ['LHand'], [])
    >>> seg.params["rule"], seg.params["rule_params"]
    ('lineage', {'min_overlap': 0.5, 'distal_margin': 0.25})

    Notes
    -----
    Stages: :func:`~kinelab.model.contracts.validate_positions`,
    :func:`~kinelab.joint_centres.joint_centres`, :func:`~kinelab.speed.speed`,
    :func:`~kinelab.extrema.find_extrema`, :func:`~kinelab.bells.find_bells`,
    :func:`~kinelab.pruning.prune` (with the joint model's skeleton).

    **Cost.** Every stage is linear in the duration: joint centres are computed in blocks
    of frames, speed a batch of joints at a time, so the working memory beyond the joints and
    speed arrays is a few blocks. On a 60 min × 39 marker × 120 Hz recording
    (``benchmarks/bench_segment.py``) the whole call takes 0.5-0.75 times one
    ``scipy.signal.sosfiltfilt`` pass (4th order) over the 117 marker channels, and its
    peak memory is 0.9 times the position array.

    **Dask-backed input** (``position`` a dask array, e.g. from
    ``xr.open_dataset(..., chunks={"marker": 5})``) goes to
    :func:`kinelab.pipeline.segment_chunked` (4 joints per task, dask's current scheduler): the
    whole marker array is never loaded, the result is equal to that of the same data in
    memory, and its ``joints`` stay dask-backed. ±inf raises the in-memory
    :class:`kinelab.ValidationError`, found as the chunks are computed (see
    :func:`~kinelab.pipeline.segment_chunked`).
    """
    from kinelab.joint_centres import joint_centres_unchecked
    from kinelab.speed import speed_unchecked

    validate_positions(ds)  # for dask data, ±inf is checked as the chunks are computed
    request = _Request.check(
        model,
        rule,
        cutoff,
        max_gap,
        rest_speed,
        min_distance,
        edges,
        rule_params,
        level=level,
        extrema=extrema,
    )
    if is_dask(ds["position"]):
        return _segment_dask(
            ds, request, joints_per_chunk=DEFAULTS.joints_per_chunk, scheduler=None
        )
    joints = joint_centres_unchecked(
        ds, model=model
    )  # ds validated above; joints by make_positions
    return request.finish(ds, joints, speed_unchecked(joints, cutoff=cutoff, max_gap=max_gap))


def segment_chunked(
    ds: xr.Dataset,
    /,
    *,
    model: Any = DEFAULTS.model,
    rule: Any = DEFAULTS.rule,
    cutoff: float = DEFAULTS.cutoff,
    max_gap: float = DEFAULTS.max_gap,
    rest_speed: float | None = None,
    min_distance: float | None = None,
    edges: bool = DEFAULTS.edges,
    joints_per_chunk: int = DEFAULTS.joints_per_chunk,
    scheduler: Any = None,
    **rule_params: Any,
) -> Any:
    """:func:`kinelab.segment` without loading the whole (dask-backed) position array.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset whose ``position`` may be a dask array (chunked along
        ``marker`` and/or ``time``); an in-memory dataset works too. Not modified.
    model, rule, cutoff, max_gap, rest_speed, min_distance, edges, **rule_params
        As for :func:`kinelab.segment` (cut-off in Hz, gaps in s, speeds in m/s,
        distances in m).
    joints_per_chunk : int, default 4
        Joints computed per task: each task loads only the markers those joints need.
    scheduler : str, optional
        Dask scheduler for the joint/speed tasks (``"threads"``, ``"sync"``, ...); default:
        dask's current one. ``"sync"`` holds one task's data at a time (least memory).

    Returns
    -------
    kinelab.Segmentation
        Equal to ``kinelab.segment(ds.compute(), ...)``: same speed, extrema, bells and
        params. Its ``joints`` is dask-backed (one chunk per task, computed on demand).

    Raises
    ------
    kinelab.KinelabError
        As :func:`kinelab.segment`, and for ``joints_per_chunk`` < 1.

    Notes
    -----
    1. The joint model, joint names, skeleton and warnings come from
       :func:`kinelab.joint_centres.joint_centres` on the frames
       :func:`kinelab.joint_centres.props.motion_frames` gives (every frame of a trial of
       up to 2000, else 2000 evenly spaced): the labels, and which markers are empty,
       static or props, decide them, as in memory; its ``joint_markers`` attribute tells
       which markers each joint is computed from. (A marker of a longer trial with samples
       only between those frames counts as empty here.)
    2. Joints are split into groups of ``joints_per_chunk`` (in output order). Per group,
       one task selects the group's markers (over the whole time axis: trial constants
       such as the Plug-in Gait pelvis size and the filters need it), computes their joint
       centres and the group's speed with :func:`kinelab.speed.speed`, and keeps only
       the speed. Both stages work joint by joint, so the values equal those of the
       in-memory pipeline.
    3. Extrema, bells and pruning run on the assembled speed (time × joints, a sixth of
       the marker array for 39 markers and 20 joints).

    4. ±inf, which :func:`kinelab.model.contracts.validate_positions` does not look for in dask
       data (it would have to compute them), is checked on the data as they are computed:
       each task checks its markers, and the markers no joint uses are checked in the same
       ``dask.compute`` call, so the check adds no pass over the data. Any ±inf raises the
       :class:`kinelab.ValidationError` that the same data in memory raise. (A task does not
       raise it itself: the error would not survive a distributed scheduler's pickling.)

    Memory: the speed array plus, per running task, the markers and joints of one group.

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0), ("RElbow", "RHand"))],
    ...                      joints=["RElbow", "RHand", "LHand"])
    >>> lazy = ds.chunk({"marker": 1})
    >>> seg = segment_chunked(lazy, joints_per_chunk=1)
    >>> seg.bells.equals(segment(ds).bells), type(seg.joints.position.data).__name__
    (True, 'Array')
    """
    validate_positions(ds)
    if isinstance(joints_per_chunk, bool) or not isinstance(joints_per_chunk, int):
        raise KinelabError(f"joints_per_chunk must be an integer >= 1, got {joints_per_chunk!r}")
    if joints_per_chunk < 1:
        raise KinelabError(f"joints_per_chunk must be an integer >= 1, got {joints_per_chunk!r}")
    request = _Request.check(
        model, rule, cutoff, max_gap, rest_speed, min_distance, edges, rule_params
    )
    return _segment_dask(ds, request, joints_per_chunk=joints_per_chunk, scheduler=scheduler)


def _segment_dask(
    ds: xr.Dataset, request: _Request, *, joints_per_chunk: int, scheduler: Any
) -> Segmentation:
    """:func:`segment_chunked` of a validated dataset, its settings checked (``request``)."""
    from kinelab.chunked import joints_speed_and_noise

    joints, v, noise = joints_speed_and_noise(
        ds,
        model=request.model,
        cutoff=request.cutoff,
        max_gap=request.max_gap,
        joints_per_chunk=joints_per_chunk,
        scheduler=scheduler,
    )
    return request.finish(ds, joints, v, noise=noise)


@dataclass(frozen=True)
class _Request:
    """The settings of one :func:`segment` call, the pruning rule checked.

    Shared by the in-memory and the chunked (:func:`kinelab.pipeline.segment_chunked`) paths:
    :meth:`finish` runs the stages after speed and records the parameters.
    """

    model: Any
    rule: Any
    cutoff: float
    max_gap: float
    rest_speed: float | None
    min_distance: float | None
    edges: bool
    rule_params: dict[str, Any]
    rule_name: str
    used_rule_params: dict[str, Any]
    extrema_kw: dict[str, Any] = field(default_factory=dict)
    level: str = DEFAULTS.level

    @classmethod
    def check(
        cls,
        model: Any,
        rule: Any,
        cutoff: float,
        max_gap: float,
        rest_speed: float | None,
        min_distance: float | None,
        edges: bool,
        rule_params: dict[str, Any],
        /,
        *,
        extrema: str | dict[str, Any] = DEFAULTS.extrema,
        level: str = DEFAULTS.level,
    ) -> _Request:
        """Check the rule and its parameters (before any computation: fail fast).

        The arguments are :func:`segment`'s settings, in its order.
        """
        from kinelab.extrema import PAPER

        if level not in LEVELS:
            raise KinelabError(f"level must be one of {', '.join(LEVELS)}, got {level!r}")
        rule_func, rule_name = resolve_rule(rule)
        used = bind_rule_params(rule_func, rule_name, rule_params)
        if isinstance(extrema, str) and extrema == "auto":
            extrema_kw: dict[str, Any] = {}
        elif isinstance(extrema, str) and extrema == "paper":
            extrema_kw = dict(PAPER)
        elif isinstance(extrema, dict):
            allowed = {"rest_speed", "min_distance", *_EXTREMA_RULES}
            unknown = sorted(set(map(str, extrema)) - allowed)
            if unknown:
                raise KinelabError(
                    f"extrema has unknown setting(s) {', '.join(unknown)}; "
                    f"known: {', '.join(sorted(allowed))}"
                )
            extrema_kw = dict(extrema)
        else:
            raise KinelabError(f'extrema must be "auto", "paper" or a dict, got {extrema!r}')
        settings = (model, rule, cutoff, max_gap, rest_speed, min_distance, edges)
        return cls(*settings, dict(rule_params), rule_name, used, extrema_kw, level)

    def finish(
        self, ds: xr.Dataset, joints: xr.Dataset, v: xr.DataArray, *, noise: Any = None
    ) -> Segmentation:
        """Extrema, bells and pruning of the joint speed ``v`` (m/s); the parameter record.

        ``noise``: the joints' :class:`kinelab.speed.RestNoise`, when the caller has it.
        """
        from kinelab._version import __version__
        from kinelab.bells import find_bells
        from kinelab.extrema import find_extrema
        from kinelab.joint_centres import skeleton

        sk = skeleton(joints)
        if self.rule_name == "chain" and not sk.edges and joints.sizes["marker"] > 1:
            from kinelab.pruning import NO_SKELETON

            source = str(ds.attrs.get("source") or "")
            raise KinelabError((f"{source!r}: " if source else "") + NO_SKELETON)
        extrema_kw: dict[str, Any] = dict(self.extrema_kw, edges=bool(self.edges))
        if self.rest_speed is not None:
            extrema_kw["rest_speed"] = self.rest_speed
        if self.min_distance is not None:
            extrema_kw["min_distance"] = self.min_distance
        if (
            float(extrema_kw.get("pause_noise", DEFAULTS.pause_noise)) > 0
            or str(extrema_kw.get("rest_speed", DEFAULTS.rest_speed)) == "auto"
        ):
            from kinelab.speed import RestNoise

            # estimated when find_extrema reads it: for the joints with a brief stop, and
            # for those whose slowest phases could be movement (calibrate_rest)
            extrema_kw["noise_speed"] = (
                noise if noise is not None else RestNoise(joints, cutoff=self.cutoff)
            )
        extrema = find_extrema(v, **extrema_kw)
        subs = None
        if self.level == "submovement":
            from kinelab.decompose import decompose, submovement_bells, submovement_segments
            from kinelab.extrema import PAPER

            # decompose takes one number per setting: "auto" falls back to the paper's
            rs, md = extrema.attrs["rest_speed"], extrema.attrs["min_distance"]
            subs = decompose(
                joints,
                cutoff=self.cutoff,
                max_gap=self.max_gap,
                rest_speed=PAPER["rest_speed"] if isinstance(rs, str) else rs,
                min_distance=PAPER["min_distance"] if isinstance(md, str) else md,
            )
            # a submovement the speed does not show (no rest, no minimum) joins its neighbour
            subs = submovement_segments(subs, find_bells(extrema, v), v)
            bells = submovement_bells(subs, v)
        else:
            bells = find_bells(extrema, v)
        pruned = _prune_per_subject(bells, v, joints, self.rule, sk, self.rule_params)

        params: dict[str, Any] = {
            "kinelab_version": str(__version__),
            "source": str(ds.attrs.get("source", "")),
            "rate": float(ds.attrs["rate"]),
            "units": str(ds.attrs["units"]),
            "first_frame": int(ds.attrs.get("first_frame", 0)),
            "model": _jsonable(self.model),
            "joint_model": str(joints.attrs.get("joint_model", "")),
            "cutoff": _jsonable(v.attrs.get("cutoff", self.cutoff)),
            "max_gap": _jsonable(v.attrs.get("max_gap", self.max_gap)),
            "rest_speed": _jsonable(extrema.attrs.get("rest_speed", self.rest_speed)),
            "min_distance": _jsonable(extrema.attrs.get("min_distance", self.min_distance)),
            "rest_speed_by_joint": _jsonable(extrema.attrs.get("rest_speed_by_joint", {})),
            "min_distance_by_joint": _jsonable(extrema.attrs.get("min_distance_by_joint", {})),
            "extrema": {k: _jsonable(extrema.attrs.get(k)) for k in _EXTREMA_RULES},
            "pause_speed_by_joint": _jsonable(extrema.attrs.get("pause_speed_by_joint", {})),
            "edges": bool(self.edges),
            "rule": self.rule_name,
            "rule_params": _jsonable(self.used_rule_params),
        }
        from kinelab.reproduce import rule_record

        params.update(rule_record(self.rule))  # a rule function: its import path and hash
        if _is_mapping_model(self.model):  # the mapping's content, not only its file name
            params["mapping"] = _mapping_content(joints)
        if "excluded_markers" in joints.attrs:  # props left out (joint_centres.props)
            excluded = np.atleast_1d(joints.attrs["excluded_markers"]).tolist()
            params["excluded_markers"] = [str(x) for x in excluded]
        if subs is not None:  # the default (bells) record is unchanged
            params["level"] = self.level
            params["decompose"] = _jsonable(dict(subs.attrs))
            params["segments"] = _jsonable(
                {
                    "hidden": subs.attrs["segments_hidden"],
                    "min_single_r2": subs.attrs["segments_min_single_r2"],
                    "hidden_by_joint": subs.attrs["segments_hidden_by_joint"],
                    "single_r2_by_joint": subs.attrs["segments_single_r2"],
                }
            )
            verdict = pruned.set_index("unit")  # a segment's verdict holds for its members
            subs = subs.assign(
                kept=verdict["kept"].reindex(subs["unit"]).to_numpy(dtype=bool),
                dependent_on=verdict["dependent_on"].reindex(subs["unit"]).to_numpy(),
            )
        json.dumps(params)  # guarantee: raises here rather than in a user's save step
        return Segmentation(
            joints=joints,
            skeleton=sk,
            speed=v,
            extrema=extrema,
            bells=pruned,
            params=params,
            submovements=subs,
        )


def _is_mapping_model(model: Any) -> bool:
    if isinstance(model, dict):
        return True
    if isinstance(model, (str, os.PathLike)):
        return str(model) not in ("auto", "markers", "plug-in-gait")
    return False


def _mapping_content(joints: xr.Dataset) -> dict[str, Any]:
    """The mapping a joints dataset was made with: name, joints (data labels) and edges."""
    out: dict[str, Any] = {"name": str(joints.attrs.get("joint_model", "custom")), "joints": {}}
    for item in np.atleast_1d(joints.attrs.get("joint_markers", [])).tolist():
        joint, _, markers = str(item).partition("=")
        out["joints"][joint] = markers.split("+")
    edges = np.atleast_1d(joints.attrs.get("skeleton_edges", [])).tolist()
    out["edges"] = [str(e).split(">", 1) for e in edges if ">" in str(e)]
    return out


def _prune_per_subject(
    bells: pd.DataFrame,
    v: xr.DataArray,
    joints: xr.Dataset,
    rule: Any,
    sk: Skeleton,
    rule_params: dict[str, Any],
) -> pd.DataFrame:
    """:func:`prune` within each subject's joints (:mod:`kinelab.joint_centres.subjects`)."""
    from kinelab.joint_centres.subjects import joint_groups

    groups = joint_groups(joints)
    if len(groups) < 2:
        return prune(bells, v, rule=rule, skeleton=sk, **rule_params)
    parts = []
    for names in groups:
        mine = bells.loc[bells["joint"].isin(names)]
        parts.append(
            prune(mine, v.sel(marker=names), rule=rule, skeleton=sk.restrict(names), **rule_params)
        )
    out = pd.concat(parts).loc[bells.index]
    out.attrs = dict(parts[0].attrs, skeleton_edges=sk.to_attr())
    return out


def segment_file(path: Path, out: Path, options: dict[str, Any], read_format: str | None = None):
    """Load, segment and write ``segments.csv`` and ``params.json`` into ``out`` (atomically).

    Parameters
    ----------
    path : pathlib.Path
        The recording.
    out : pathlib.Path
        Output folder (created if missing).
    options : dict
        Keyword arguments for :func:`kinelab.segment`.
    read_format : str, optional
        Force a reader.

    Returns
    -------
    kinelab.Segmentation
        The result.

    Examples
    --------
    >>> import tempfile, kinelab
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     take = kinelab.save(kinelab.synthetic_dancer(duration=2.0).positions,
    ...                         Path(tmp) / "take.nc")
    ...     result = segment_file(take, Path(tmp) / "out", {"rule": "paper"})
    ...     written = sorted(p.name for p in (Path(tmp) / "out").iterdir())
    >>> written, len(result.bells), int(result.bells["kept"].sum())
    (['params.json', 'segments.csv'], 4, 1)
    """
    from kinelab.io import load
    from kinelab.outputs import write_result

    ds = load(path, **({"format": read_format} if read_format else {}))
    options = dict(options)
    subject = options.pop("subject", None)
    exclude, include = options.pop("exclude", []), options.pop("include", [])
    if subject is not None:
        from kinelab.joint_centres.subjects import select_subject

        ds = select_subject(ds, subject)
    if exclude:
        from kinelab.joint_centres.props import exclude_markers

        ds = exclude_markers(ds, exclude)
    if include:
        ds = ds.assign_attrs(include=list(include))  # read by the props detection
    result = segment(ds, **options)
    extra: dict[str, Any] = {"subject": subject} if subject is not None else {}
    if exclude or include:
        extra.update(exclude=list(exclude), include=list(include))
    write_result(result, out, input=path, **extra)
    return result

"""The whole pipeline in one call: positions → attention segments labelled by joint.

:func:`segment` chains the stages (joint centres → speed → extrema → bells → pruning) and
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
from kinelab.errors import KinelabError, OutputError
from kinelab.pruning import _bind, _resolve, prune
from kinelab.skeleton import Skeleton
from kinelab.validation import validate_positions

__all__ = ["segment", "Segmentation", "CSV_COLUMNS"]

#: Columns of :meth:`Segmentation.to_csv`, in this order.
CSV_COLUMNS = ("joint", "start", "middle", "end", "peak_speed", "distance", "kept", "dependent_on")


@dataclass(frozen=True, repr=False)
class Segmentation:
    """Result of :func:`segment`: every stage's output and the parameters used.

    Attributes
    ----------
    joints : xarray.Dataset
        Joint-centre positions (stage 1; ``marker`` holds joint names).
    skeleton : kinelab.skeleton.Skeleton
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
    """

    joints: xr.Dataset
    skeleton: Skeleton
    speed: xr.DataArray
    extrema: pd.DataFrame
    bells: pd.DataFrame
    params: dict[str, Any] = field(default_factory=dict)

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
            kept,dependent_on`` (times in s, peak speed in m/s, distance in m; ``kept`` is
            ``True``/``False``; ``dependent_on`` empty for kept bells).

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
        table = self.bells.loc[:, list(CSV_COLUMNS)]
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
    model: Any = "auto",
    rule: Any = "lineage",
    cutoff: float = 6.0,
    max_gap: float = 0.1,
    rest_speed: float | None = None,
    min_distance: float | None = None,
    edges: bool = True,
    extrema: str | dict[str, Any] = "auto",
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
        (self-calibrated thresholds, boundaries at the speed floor, prominence merging);
        ``"paper"`` the published method (:data:`kinelab.extrema.PAPER`: 0.05 m/s,
        0.02 m, boundaries at the threshold crossing, Osaki's spatial criterion); a dict
        of its keywords (``placement``, ``merge``, ``min_prominence``, ...). An explicit
        ``rest_speed`` or ``min_distance`` overrides either.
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

    >>> from kinelab.testing import Reach, reach_positions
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
    ('lineage', {'min_overlap': 0.5})

    Notes
    -----
    Stages: :func:`~kinelab.validation.validate_positions`,
    :func:`~kinelab.joint_centres.joint_centres`, :func:`~kinelab.kinematics.speed`,
    :func:`~kinelab.extrema.find_extrema`, :func:`~kinelab.waveforms.find_bells`,
    :func:`~kinelab.pruning.prune` (with the joint model's skeleton).

    **Cost.** Every stage is linear in the duration: joint centres are computed in blocks
    of frames, speed one joint at a time, so the working memory beyond the joints and
    speed arrays is a few blocks. On a 60 min × 39 marker × 120 Hz recording
    (``benchmarks/bench_segment.py``) the whole call takes 0.5-0.75 times one
    ``scipy.signal.sosfiltfilt`` pass (4th order) over the 117 marker channels, and its
    peak memory is 0.9 times the position array.

    **Dask-backed input** (``position`` a dask array, e.g. from
    ``xr.open_dataset(..., chunks={"marker": 5})``) goes to
    :func:`kinelab.batch.segment_chunked` (4 joints per task, dask's current scheduler): the
    whole marker array is never loaded, the result is equal to that of the same data in
    memory, and its ``joints`` stay dask-backed. ±inf raises the in-memory
    :class:`kinelab.ValidationError`, found as the chunks are computed (see
    :func:`~kinelab.batch.segment_chunked`).
    """
    from kinelab.joint_centres import _joint_centres
    from kinelab.kinematics import _is_dask, _speed

    validate_positions(ds)  # for dask data, ±inf is checked as the chunks are computed
    request = _Request.check(
        model, rule, cutoff, max_gap, rest_speed, min_distance, edges, rule_params, extrema=extrema
    )
    if _is_dask(ds["position"]):
        from kinelab.batch import _segment_chunked

        return _segment_chunked(ds, request, joints_per_chunk=4, scheduler=None)
    joints = _joint_centres(ds, model=model)  # ds validated above; joints by make_positions
    return request.finish(ds, joints, _speed(joints, cutoff=cutoff, max_gap=max_gap))


@dataclass(frozen=True)
class _Request:
    """The settings of one :func:`segment` call, the pruning rule checked.

    Shared by the in-memory and the chunked (:func:`kinelab.batch.segment_chunked`) paths:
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
        extrema: str | dict[str, Any] = "auto",
    ) -> _Request:
        """Check the rule and its parameters (before any computation: fail fast).

        The arguments are :func:`segment`'s settings, in its order.
        """
        from kinelab.extrema import PAPER

        rule_func, rule_name = _resolve(rule)
        used = _bind(rule_func, rule_name, rule_params)
        if isinstance(extrema, str) and extrema == "auto":
            extrema_kw: dict[str, Any] = {}
        elif isinstance(extrema, str) and extrema == "paper":
            extrema_kw = dict(PAPER)
        elif isinstance(extrema, dict):
            allowed = {
                "rest_speed",
                "min_distance",
                "placement",
                "merge",
                "min_prominence",
                "min_pause",
            }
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
        return cls(*settings, dict(rule_params), rule_name, used, extrema_kw)

    def finish(self, ds: xr.Dataset, joints: xr.Dataset, v: xr.DataArray) -> Segmentation:
        """Extrema, bells and pruning of the joint speed ``v`` (m/s); the parameter record."""
        from kinelab import __version__
        from kinelab.extrema import find_extrema
        from kinelab.joint_centres import skeleton
        from kinelab.waveforms import find_bells

        sk = skeleton(joints)
        extrema_kw: dict[str, Any] = dict(self.extrema_kw, edges=bool(self.edges))
        if self.rest_speed is not None:
            extrema_kw["rest_speed"] = self.rest_speed
        if self.min_distance is not None:
            extrema_kw["min_distance"] = self.min_distance
        extrema = find_extrema(v, **extrema_kw)
        bells = find_bells(extrema, v)
        pruned = prune(bells, v, rule=self.rule, skeleton=sk, **self.rule_params)

        params: dict[str, Any] = {
            "kinelab_version": str(__version__),
            "source": str(ds.attrs.get("source", "")),
            "rate": float(ds.attrs["rate"]),
            "units": str(ds.attrs["units"]),
            "model": _jsonable(self.model),
            "joint_model": str(joints.attrs.get("joint_model", "")),
            "cutoff": _jsonable(v.attrs.get("cutoff", self.cutoff)),
            "max_gap": _jsonable(v.attrs.get("max_gap", self.max_gap)),
            "rest_speed": _jsonable(extrema.attrs.get("rest_speed", self.rest_speed)),
            "min_distance": _jsonable(extrema.attrs.get("min_distance", self.min_distance)),
            "rest_speed_by_joint": _jsonable(extrema.attrs.get("rest_speed_by_joint", {})),
            "min_distance_by_joint": _jsonable(extrema.attrs.get("min_distance_by_joint", {})),
            "extrema": {
                k: _jsonable(extrema.attrs.get(k))
                for k in ("placement", "merge", "min_prominence", "min_pause")
            },
            "edges": bool(self.edges),
            "rule": self.rule_name,
            "rule_params": _jsonable(self.used_rule_params),
        }
        json.dumps(params)  # guarantee: raises here rather than in a user's save step
        return Segmentation(
            joints=joints, skeleton=sk, speed=v, extrema=extrema, bells=pruned, params=params
        )


def _jsonable(value: Any) -> Any:
    """A JSON-friendly copy of a parameter value (paths → str, numpy → Python, else repr)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if callable(value):
        return getattr(value, "__name__", repr(value))
    return repr(value)

"""Dask-backed segmentation: joint centres and speed a few joints at a time.

:func:`kinelab.pipeline.segment_chunked` (and :func:`kinelab.segment` given a dataset
whose ``position`` is a dask array, e.g. from ``xr.open_dataset(..., chunks={"marker":
5})``) computes stages 1 and 2 here, :func:`joints_and_speed`, so that the whole marker
array is never held in memory; the later stages run on the (small) speed array.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import KinelabWarning
from kinelab.joint_centres import (
    MARKERS_NAME,
    NoModelWarning,
    choose_model,
    joint_centres,
    label_resolver,
    skipped_joints_unreported,
)
from kinelab.joint_centres.functional import InferredBody, auto_body, trial_body
from kinelab.joint_centres.props import (
    motion_frames,
    report_props,
    verdict_warning,
    without_markers,
)
from kinelab.model.contracts import is_dask, raise_if_inf
from kinelab.settings import DEFAULTS
from kinelab.speed import RestNoise, rest_noise_frames, speed_unchecked

__all__ = ["joints_and_speed", "joints_speed_and_noise"]


def _group_joints(sub: xr.Dataset, model: Any, names: list[str]) -> xr.Dataset:
    """Joint centres ``names`` from the in-memory markers ``sub`` they need."""
    with skipped_joints_unreported():  # the probe reported them, once
        joints = joint_centres(sub, model=model)
    return joints.sel(marker=names)


def _group_speed(
    sub: xr.Dataset, model: Any, names: list[str], speed_kw: dict
) -> tuple[xr.DataArray, np.ndarray] | None:
    """Speed of the joints ``names`` and their positions at :func:`rest_noise_frames`.

    None when the markers ``sub`` hold ±inf. (The caller raises the error: a
    :class:`kinelab.ValidationError` raised in a task would not survive the pickling of a
    distributed scheduler intact.)
    """
    if np.isinf(sub["position"].values).any():
        return None
    joints = _group_joints(sub, model, names)
    position = np.asarray(joints["position"].values)
    frames = rest_noise_frames(position.shape[0])
    return speed_unchecked(joints, **speed_kw), position if frames is None else position[frames]


def _joint_inputs(probe: xr.Dataset, labels: list[str], resolved: Any) -> list[list[str]]:
    """The input markers each joint of ``probe`` is computed from."""
    names = [str(m) for m in probe["marker"].values]
    if isinstance(resolved, str) and resolved == MARKERS_NAME:
        return [[n] for n in names]
    if isinstance(resolved, InferredBody):  # every joint needs every segment's poses
        return [list(labels) for _ in names]
    known = set(labels)
    sources = [str(s) for s in np.atleast_1d(probe.attrs.get("joint_markers", []))]
    out = []
    for i, name in enumerate(names):
        prefix = f"{name}="
        used = sources[i][len(prefix) :].split("+") if i < len(sources) else []
        if i >= len(sources) or not sources[i].startswith(prefix) or not set(used) <= known:
            used = list(labels)  # cannot tell: give this joint every marker (still correct)
        out.append(used)
    return out


def joints_and_speed(
    ds: xr.Dataset,
    /,
    *,
    model: Any = DEFAULTS.model,
    cutoff: float = DEFAULTS.cutoff,
    max_gap: float = DEFAULTS.max_gap,
    joints_per_chunk: int = DEFAULTS.joints_per_chunk,
    scheduler: Any = None,
) -> tuple[xr.Dataset, xr.DataArray]:
    """Joint centres (dask-backed) and joint speed of a validated, dask-backed dataset.

    Stages 1 and 2 of :func:`kinelab.segment` for :func:`kinelab.pipeline.segment_chunked`,
    a few joints per task (see its Notes): only the markers of one group of
    ``joints_per_chunk`` joints are loaded at a time. A body inferred from the motion
    (``model="inferred"``, or ``"auto"`` when it uses one) is fitted on the frames
    :func:`kinelab.joint_centres.functional.trial_body` reads, as in memory, and its joints,
    which all need every segment's poses, are one task, which reads each marker once.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset that passed :func:`kinelab.validate_positions`; its
        ``position`` may be a dask array (an in-memory one works too). Not modified.
    model : str, path or dict, default "auto"
        Joint model, as for :func:`kinelab.joint_centres`.
    cutoff : float, default 6.0
        Low-pass cut-off, Hz.
    max_gap : float, default 0.1
        Longest gap bridged, s.
    joints_per_chunk : int, default 4
        Joints per task (an integer >= 1; not checked here).
    scheduler : str, optional
        Dask scheduler of the tasks; default: dask's current one.

    Returns
    -------
    tuple of (xarray.Dataset, xarray.DataArray)
        The joint centres (``position`` dask-backed, one chunk per task) and their speed
        (m/s, in memory), equal to those of the same data in memory.

    Raises
    ------
    kinelab.ValidationError
        When the markers hold ±inf (found as the chunks are computed).

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0), ("RElbow", "RHand"))],
    ...                      joints=["RElbow", "RHand"])
    >>> joints, v = joints_and_speed(ds.chunk({"marker": 1}), joints_per_chunk=1)
    >>> type(joints.position.data).__name__, v.sizes["marker"]
    ('Array', 2)
    """
    joints, v, _ = joints_speed_and_noise(
        ds,
        model=model,
        cutoff=cutoff,
        max_gap=max_gap,
        joints_per_chunk=joints_per_chunk,
        scheduler=scheduler,
    )
    return joints, v


def joints_speed_and_noise(
    ds: xr.Dataset,
    /,
    *,
    model: Any = DEFAULTS.model,
    cutoff: float = DEFAULTS.cutoff,
    max_gap: float = DEFAULTS.max_gap,
    joints_per_chunk: int = DEFAULTS.joints_per_chunk,
    scheduler: Any = None,
) -> tuple[xr.Dataset, xr.DataArray, RestNoise]:
    """:func:`joints_and_speed` and the joints' position noise, in the same tasks.

    Parameters
    ----------
    ds, model, cutoff, max_gap, joints_per_chunk, scheduler
        As for :func:`joints_and_speed` (cut-off in Hz, gaps in s).

    Returns
    -------
    tuple of (xarray.Dataset, xarray.DataArray, kinelab.speed.RestNoise)
        The joint centres and speed of :func:`joints_and_speed`, and
        ``RestNoise(joints, cutoff=cutoff)`` (m/s at rest per joint) from the joints'
        positions at :func:`kinelab.speed.rest_noise_frames`, which each task keeps
        beside its speed: reading them from the dask-backed joints would compute the
        joint centres a second time.

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0), ("RElbow", "RHand"))],
    ...                      joints=["RElbow", "RHand"], noise=0.001, duration=20.0)
    >>> joints, v, noise = joints_speed_and_noise(ds.chunk({"marker": 1}), joints_per_chunk=1)
    >>> from kinelab.speed import RestNoise
    >>> round(1000 * noise["RHand"], 1), noise["RHand"] == RestNoise(joints.compute())["RHand"]
    (10.5, True)
    """
    import dask
    import dask.array as da

    first = ds.isel(time=slice(0, 1)).compute()  # the labels' verdict: a rule fits or not
    props = None  # the props left out before a body is inferred, to report
    if isinstance(model, str) and model == "inferred":
        # the body of the trial's motion (not of the probe's one frame): the frames
        # auto_body reads, the props and the body of the same trial in memory
        model, props = trial_body(ds)
        ds, first = without_markers(ds, props), without_markers(first, props)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        probe = joint_centres(first, model=model)
    if any(issubclass(w.category, NoModelWarning) for w in caught):
        # no rule fits the labels: decide on the motion, as in memory (the same frames)
        inferred = auto_body(ds)
        ds, props = without_markers(ds, inferred.props), inferred.props
        model = inferred.body if inferred.accepted else MARKERS_NAME
        first = without_markers(first, inferred.props)
        caught = [verdict_warning(ds, inferred)]
        probe = joint_centres(first, model=model)
    elif ds.sizes["time"] > 1:
        # a rule fits: the joints from the frames find_props reads for its motion tests
        # (all of a trial of up to 2000 frames), so that the probe leaves out the same
        # empty, static and moving-alone markers as the trial in memory, and so computes
        # the same joints (on an evenly spaced clock: it gives names and attributes only)
        first = ds.isel(time=motion_frames(ds.sizes["time"])).compute()
        first = first.assign_coords(time=ds["time"].values[: first.sizes["time"]])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            probe = joint_centres(first, model=model)
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if props is not None:
        report_props(ds, probe, props)
    labels = [str(m) for m in ds["marker"].values]
    if probe.attrs.get("joint_subjects") is not None:  # several people: .subjects, in memory
        whole = joint_centres(ds.compute(), model=model)
        v = speed_unchecked(whole, cutoff=cutoff, max_gap=max_gap)
        return whole, v, RestNoise(whole, cutoff=cutoff)
    resolved = model
    if isinstance(model, str) and model == "auto":  # (a rule fits: the labels decide)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KinelabWarning)  # the probe has warned already
            resolved = choose_model(first, label_resolver(labels))  # it sees the empties
    names = [str(m) for m in probe["marker"].values]
    needs = _joint_inputs(probe, labels, resolved)
    index = {label: i for i, label in enumerate(labels)}
    speed_kw = {"cutoff": cutoff, "max_gap": max_gap}

    if isinstance(resolved, InferredBody):
        # every joint needs every segment's poses: one task, which reads each marker once
        # (groups of joints would each read all of them)
        joints_per_chunk = max(1, len(names))
    groups = [
        (names[b : b + joints_per_chunk], needs[b : b + joints_per_chunk])
        for b in range(0, len(names), joints_per_chunk)
    ]
    speed_tasks, joint_chunks, group_markers = [], [], []
    n_time = ds.sizes["time"]
    for group, group_needs in groups:
        markers = sorted({index[m] for ms in group_needs for m in ms})
        group_markers.append(markers)
        sub = ds.isel(marker=markers)
        speed_tasks.append(dask.delayed(_group_speed)(sub, resolved, group, speed_kw))
        positions = dask.delayed(_group_joints)(sub, resolved, group)["position"].data
        joint_chunks.append(
            da.from_delayed(positions, shape=(n_time, len(group), 3), dtype=np.float64)
        )
    used = {i for markers in group_markers for i in markers}
    unused = [i for i in range(len(labels)) if i not in used]
    checks = []
    if unused and is_dask(ds["position"]):  # in memory, validate_positions looked already
        checks.append(da.isinf(ds["position"].data[:, unused, :]).any())
    results = dask.compute(*speed_tasks, *checks, scheduler=scheduler)
    parts = results[: len(speed_tasks)]
    bad = [markers for markers, part in zip(group_markers, parts, strict=True) if part is None]
    if checks and bool(results[-1]):
        bad.append(unused)
    for markers in bad:  # raise the in-memory error (the values are read again)
        raise_if_inf(ds, np.asarray(ds["position"].data[:, markers, :]), marker=markers)
    done = [part for part in parts if part is not None]  # all of them: a None raised above
    v = xr.concat([part[0] for part in done], dim="marker", combine_attrs="override")

    joints = probe.drop_vars("position").assign_coords(time=ds["time"].copy(deep=True))
    joints["position"] = (("time", "marker", "axis"), da.concatenate(joint_chunks, axis=1))
    joints["position"].attrs = dict(probe["position"].attrs)
    at_frames = np.concatenate([part[1] for part in done], axis=1)
    return joints, v, RestNoise(joints, cutoff=cutoff, at_frames=at_frames)

"""Step 1 frame by frame: a joint model compiled once into a plan over plain arrays.

:func:`kinelab.joint_centres` works on a whole recording (an xarray dataset): it chooses the
model from the labels, measures the trial constants and builds a dataset around the result.
A live stream needs the same joint centres for a few frames at a time, many times a
second. :func:`joint_plan` does the choice once, from the labels, and returns a
:class:`JointPlan`: a callable that maps an ``(n_frames, n_markers, 3)`` array to the
``(n_frames, n_joints, 3)`` joint centres with numpy alone (no dataset, no validation, no
model lookup per call) — the same rules and the same numbers as :func:`kinelab.joint_centres`
(``tests/joint_centres/test_plan.py`` checks it on a real and a synthetic recording).

Trial constants
---------------
Plug-in Gait has constants measured over the whole trial (the pelvis width and depth, their
medians; the elbow flexion axes in the upper-arm frames, a weighted mean; see
:func:`kinelab.joint_centres`, Notes). A plan measures them from the frames given to
:meth:`JointPlan.calibrate`: all of a recording's frames give the offline constants
exactly; a live stream gives its frames as they come, so the constants are those of the
frames seen so far (running median and running weighted mean, causal) until
``calibration`` frames with a finite value have been seen for each constant, and stay fixed
from then on (bounded memory). Before the first calibrated frame the hips (and what hangs
on them) are NaN and the elbows use the per-frame axis, as offline without the upper-arm
marker. ``benchmarks/bench_online.py`` measures the difference from the offline constants:
with the online segmenter's 10 s (1-s chunks), the pelvis size comes within 1 mm of its
trial median (hips, knees, ankles within 1 mm), while the elbow axis, a weighted mean
over the flexed frames, moves by a few degrees when the later frames flex the elbow
differently: elbow centres up to 25 mm apart on the real tennis serve (p99 of all joints
17 mm), 4.7 mm on a 10-minute synthetic dancer. Every other joint is unchanged.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from kinelab.errors import KinelabError, MissingMarkersError
from kinelab.joint_centres import (
    _PIG_REQUIRES,
    MARKERS_NAME,
    PIG_NAME,
    NoModelWarning,
    _dot,
    _elbow_frame,
    _getter,
    _load_mapping,
    _missing,
    _norm,
    _pig_measurements,
    _PigRules,
    choose_model,
    label_resolver,
)
from kinelab.model.contracts import UNITS_TO_METRES
from kinelab.settings import DEFAULTS

__all__ = ["JointPlan", "joint_plan"]


class _Median:
    """Running median of the finite values given, over the first ``limit`` of them."""

    def __init__(self, limit: int | None) -> None:
        self.limit = limit
        self.parts: list[np.ndarray] = []
        self.count = 0
        self.value = float("nan")

    @property
    def full(self) -> bool:
        return self.limit is not None and self.count >= self.limit

    def add(self, values: np.ndarray) -> None:
        if self.full:
            return
        finite = values[np.isfinite(values)]
        if self.limit is not None:
            finite = finite[: self.limit - self.count]
        if not finite.size:
            return
        self.parts.append(finite)
        self.count += finite.size
        self.parts = [np.concatenate(self.parts)]
        self.value = float(np.median(self.parts[0]))


class _AxisMean:
    """Unit weighted sum of per-frame axes, over the first ``limit`` good frames."""

    def __init__(self, limit: int | None) -> None:
        self.limit = limit
        self.total = np.zeros(3)
        self.count = 0
        self.value: np.ndarray | None = None

    @property
    def full(self) -> bool:
        return self.limit is not None and self.count >= self.limit

    def add(self, local: np.ndarray, weight: np.ndarray) -> None:
        if self.full:
            return
        good = np.isfinite(weight) & np.isfinite(local).all(axis=-1)
        index = np.flatnonzero(good)
        if self.limit is not None:
            index = index[: self.limit - self.count]
        if not index.size:
            return
        self.total = self.total + np.sum(local[index] * weight[index, None], axis=0)
        self.count += index.size
        size = float(np.linalg.norm(self.total))
        self.value = self.total / size if size > 0 else None


class _Markers:
    """The ``"markers"`` model: the channels are the joints."""

    calibrating = False

    def __init__(self, columns: Sequence[int]) -> None:
        self.columns = np.asarray(columns, dtype=np.intp)
        self.identity = bool(np.array_equal(self.columns, np.arange(self.columns.size)))

    def calibrate(self, block: np.ndarray) -> None:
        return

    def __call__(self, block: np.ndarray) -> np.ndarray:
        return block.copy() if self.identity else block[:, self.columns, :]

    def constants(self) -> dict[str, Any]:
        return {}


class _Means:
    """Mapping models (and recognised sets' mean rules): joint = mean of its markers."""

    calibrating = False

    def __init__(self, groups: Sequence[Sequence[int]]) -> None:
        self.n_joints = len(groups)
        by_size: dict[int, list[int]] = {}
        for j, group in enumerate(groups):
            by_size.setdefault(len(group), []).append(j)
        self.parts = [
            (np.asarray(js, dtype=np.intp), np.asarray([groups[j] for j in js], dtype=np.intp))
            for js in by_size.values()
        ]

    def calibrate(self, block: np.ndarray) -> None:
        return

    def __call__(self, block: np.ndarray) -> np.ndarray:
        out = np.empty((block.shape[0], self.n_joints, 3))
        for joints, index in self.parts:  # index (joints, markers): one gather per size
            out[:, joints, :] = block[:, index, :].mean(axis=2)
        return out

    def constants(self) -> dict[str, Any]:
        return {}


class _Inferred:
    """A body inferred from a recording's motion, applied to frames of the same markers."""

    calibrating = False

    def __init__(self, labels: Sequence[str], body: Any, *, units: str) -> None:
        from kinelab.joint_centres.functional import body_joint_names, body_joint_positions

        self.body, self.labels = body, list(labels)
        self.scale = float(UNITS_TO_METRES[units])
        self._positions = body_joint_positions
        self.names = body_joint_names(body)
        body_joint_positions(body, np.zeros((1, len(labels), 3)), self.labels, scale=1.0)

    def calibrate(self, block: np.ndarray) -> None:
        return

    def __call__(self, block: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return self._positions(self.body, block, self.labels, scale=self.scale)[1]

    def constants(self) -> dict[str, Any]:
        return {}


class _PlugInGait:
    """The Plug-in Gait rules of :mod:`kinelab.joint_centres` on blocks, constants apart."""

    def __init__(
        self,
        labels: Sequence[str],
        *,
        units: str,
        measurements: Mapping[str, float] | None,
        limit: int | None,
    ) -> None:
        params = _pig_measurements(measurements)  # checked as offline
        self.resolve = label_resolver(list(labels))
        ok = {j: not _missing(req, self.resolve) for j, req in _PIG_REQUIRES.items()}
        self.names = [j for j in _PIG_REQUIRES if ok[j]]
        if not self.names:
            missing = sorted(
                {m for req in _PIG_REQUIRES.values() for m in _missing(req, self.resolve)}
            )
            raise MissingMarkersError(
                missing, needed_for=f"any joint of the {PIG_NAME!r} joint model"
            )
        self.rules = _PigRules(self.resolve, ok, params, mm=1e-3 / UNITS_TO_METRES[units])
        self.sides = [s for s in "RL" if self.rules._upper_arm_marker(s)]
        self.pelvis = ok["Pelvis"]
        self.width, self.depth = _Median(limit), _Median(limit)
        self.axes = {s: _AxisMean(limit) for s in self.sides}
        if self.pelvis:
            self.rules.pelvis_size = (float("nan"), float("nan"))

    @property
    def calibrating(self) -> bool:
        accumulators = [*self.axes.values()] + ([self.width, self.depth] if self.pelvis else [])
        return any(not a.full for a in accumulators)

    def calibrate(self, block: np.ndarray) -> None:
        """Add the frames of ``block`` to the trial constants (as ``_PigRules.calibrate``)."""
        if not self.calibrating:
            return
        rules, m = self.rules, _getter(block, self.resolve)
        with np.errstate(invalid="ignore", divide="ignore"):
            if self.pelvis:
                lasi, rasi, back, origin = rules._pelvis_points(m)
                self.width.add(_norm(lasi - rasi) / rules.mm)
                self.depth.add(_norm(origin - back) / rules.mm)
                rules.pelvis_size = (self.width.value, self.depth.value)
            if self.sides:
                origin, tx = rules._thorax_frame(m)
            for s in self.sides:
                if self.axes[s].full:
                    continue
                side = 1.0 if s == "R" else -1.0
                sjc = rules._shoulder(m, s, side, origin, tx)
                wri = (m(f"{s}WRA") + m(f"{s}WRB")) / 2.0
                raw, normal, frame = _elbow_frame(sjc, m(f"{s}ELB"), wri, m(f"{s}UPA"))
                assert frame is not None
                local = np.stack([_dot(normal, e) for e in frame], axis=-1)
                self.axes[s].add(local, _dot(raw, raw))
                rules.elbow_axis[s] = self.axes[s].value

    def __call__(self, block: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            joints = self.rules.joints(_getter(block, self.resolve), slice(None))
        out = np.empty((block.shape[0], len(self.names), 3))
        for j, name in enumerate(self.names):
            out[:, j, :] = joints[name].T
        return out

    def constants(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.pelvis and self.rules.pelvis_size is not None:  # (set when there is a pelvis)
            out["pelvis_width_mm"], out["pelvis_depth_mm"] = self.rules.pelvis_size
        for s in self.sides:
            axis = self.rules.elbow_axis.get(s)
            out[f"{s}_elbow_axis"] = None if axis is None else [float(v) for v in axis]
        return out


class _Recognised:
    """A recognised marker set: virtual Plug-in Gait markers, then its rules."""

    def __init__(self, labels: Sequence[str], recognition: Any, *, units: str, limit: int | None):
        from kinelab.joint_centres.markersets import _virtual_point

        self._virtual_point = _virtual_point
        index = {label: i for i, label in enumerate(labels)}
        self.virtual = {
            name: ([index[g] for g in group], list(group))
            for name, group in recognition.virtual_markers().items()
            if all(g in index for g in group)
        }
        vnames = list(self.virtual)
        vindex = {name: k for k, name in enumerate(vnames)}
        canonical = {label: name for name, (_, group) in self.virtual.items() for label in group}
        pig_names = [j for j, r in recognition.rules.items() if r == "plug-in-gait"]
        self.pig: _PlugInGait | None = None
        if pig_names:
            try:
                self.pig = _PlugInGait(vnames, units=units, measurements=None, limit=limit)
            except MissingMarkersError:
                self.pig = None
        sources: dict[str, tuple[str, Any]] = {}
        if self.pig is not None:
            for k, name in enumerate(self.pig.names):
                if name in pig_names:
                    sources[name] = ("pig", k)
        for joint, rule in recognition.rules.items():
            if rule != "plug-in-gait" and all(g in canonical for g in recognition.joints[joint]):
                used = list(dict.fromkeys(canonical[g] for g in recognition.joints[joint]))
                sources[joint] = ("mean", [vindex[v] for v in used])
        self.names = [j for j in recognition.joints if j in sources]
        if not self.names:
            raise MissingMarkersError(
                sorted({g for gs in recognition.joints.values() for g in gs} - set(index)),
                needed_for=f"any joint of the {recognition.model!r} marker set",
            )
        self.sources = [sources[j] for j in self.names]

    @property
    def calibrating(self) -> bool:
        return self.pig is not None and self.pig.calibrating

    def _points(self, block: np.ndarray) -> np.ndarray:
        out = np.empty((block.shape[0], len(self.virtual), 3))
        for k, (columns, group) in enumerate(self.virtual.values()):
            out[:, k, :] = self._virtual_point(block, columns, group)
        return out

    def calibrate(self, block: np.ndarray) -> None:
        if self.pig is not None:
            self.pig.calibrate(self._points(block))

    def __call__(self, block: np.ndarray) -> np.ndarray:
        points = self._points(block)
        pig = self.pig(points) if self.pig is not None else None
        out = np.empty((block.shape[0], len(self.names), 3))
        for j, (kind, what) in enumerate(self.sources):
            if kind == "pig":
                assert pig is not None
                out[:, j, :] = pig[:, what, :]
            else:
                out[:, j, :] = np.mean([points[:, v, :] for v in what], axis=0)
        return out

    def constants(self) -> dict[str, Any]:
        return self.pig.constants() if self.pig is not None else {}


class _Subjects:
    """Several subjects: each subject's plan on its own columns, joints ``SUBJECT:JOINT``."""

    def __init__(self, parts: Sequence[tuple[str, Sequence[int], JointPlan]]) -> None:
        self.parts = [(name, np.asarray(cols, dtype=np.intp), plan) for name, cols, plan in parts]
        self.names = [f"{name}:{j}" for name, _, plan in self.parts for j in plan.joints]

    @property
    def calibrating(self) -> bool:
        return any(plan.calibrating for _, _, plan in self.parts)

    def calibrate(self, block: np.ndarray) -> None:
        for _, cols, plan in self.parts:
            plan.calibrate(block[:, cols, :])

    def __call__(self, block: np.ndarray) -> np.ndarray:
        return np.concatenate([plan(block[:, cols, :]) for _, cols, plan in self.parts], axis=1)

    def constants(self) -> dict[str, Any]:
        return {
            f"{name}:{k}": v for name, _, plan in self.parts for k, v in plan.constants().items()
        }


class JointPlan:
    """A joint model compiled for a fixed list of marker labels (see :func:`joint_plan`).

    Call it on an ``(n_frames, n_markers, 3)`` array of positions (the labels' order, the
    plan's units, NaN for a missing sample) to get the ``(n_frames, n_joints, 3)`` joint
    centres in the same units (float64; NaN where a joint cannot be computed).

    Attributes
    ----------
    markers : list of str
        The labels the plan was compiled for, in the order of the arrays' second axis.
    joints : list of str
        The joints it computes, in the order of the output's second axis (the order of
        :func:`kinelab.joint_centres`).
    joint_model : str
        The model's name (as ``attrs["joint_model"]`` of :func:`kinelab.joint_centres`).
    """

    def __init__(self, markers: Sequence[str], joint_model: str, node: Any) -> None:
        self.markers = [str(m) for m in markers]
        self.joint_model = joint_model
        self._node = node
        self.joints = list(node.names) if hasattr(node, "names") else list(self.markers)

    @property
    def calibrating(self) -> bool:
        """True while a trial constant still takes new frames (:meth:`calibrate`)."""
        return bool(self._node.calibrating)

    def calibrate(self, block: np.ndarray, /) -> None:
        """Add frames to the trial constants (Plug-in Gait; nothing for other models).

        Parameters
        ----------
        block : numpy.ndarray, shape (n_frames, n_markers, 3)
            Positions in the plan's units. Frames are taken in order; once a constant has
            its ``calibration`` finite frames it takes no more.
        """
        self._node.calibrate(self._check(block))

    def constants(self) -> dict[str, Any]:
        """The trial constants measured so far (Plug-in Gait: pelvis size in mm, elbow axes).

        Returns
        -------
        dict
            Empty for models without trial constants.
        """
        return self._node.constants()

    def __call__(self, block: np.ndarray, /) -> np.ndarray:
        """Joint centres of ``block`` (n_frames, n_markers, 3) → (n_frames, n_joints, 3)."""
        out = self._node(self._check(block))
        bad = ~np.isfinite(out)
        if bad.any():
            out[bad] = np.nan
        return out

    def _check(self, block: np.ndarray) -> np.ndarray:
        x = np.asarray(block, dtype=np.float64)
        if x.ndim != 3 or x.shape[1:] != (len(self.markers), 3):
            raise KinelabError(
                f"frames of shape {np.shape(block)} do not match the plan's "
                f"{len(self.markers)} markers: expected (n_frames, {len(self.markers)}, 3)"
            )
        return x


def joint_plan(
    markers: Sequence[str],
    /,
    *,
    model: str | os.PathLike[str] | Mapping[str, Any] = DEFAULTS.model,
    units: str = "mm",
    measurements: Mapping[str, float] | None = None,
    attrs: Mapping[str, Any] | None = None,
    absent: Sequence[str] = (),
    calibration: int | None = None,
) -> JointPlan:
    """Compile a joint model for a list of marker labels, once, into a :class:`JointPlan`.

    Parameters
    ----------
    markers : sequence of str
        The marker labels, in the order of the frames' second axis.
    model : str, path, dict or InferredBody, default "auto"
        As for :func:`kinelab.joint_centres`, or a body inferred from a recording of the
        same markers (:func:`kinelab.joint_centres.functional.infer_body` or the ``body``
        of :func:`~kinelab.joint_centres.functional.auto_body`): its joints, frame by frame,
        as :func:`kinelab.joint_centres` gives them for that body; ``"auto"`` chooses from
        the labels alone
        (no rule fits: the markers, with a warning saying that the body a recording's
        motion could give, :func:`kinelab.joint_centres.functional.auto_body`, is not
        looked for; several ``SUBJECT:`` prefixes: one plan per subject; props, which need the whole
        trial's motion, are not looked for).
    units : {"mm", "m"}, default "mm"
        Length unit of the frames (Plug-in Gait's measurements are in mm).
    measurements : dict, optional
        Plug-in Gait subject measurements in mm (:data:`kinelab.joint_centres.PIG_MEASUREMENTS`).
    attrs : dict, optional
        The recording's attrs, for what ``model="auto"`` reads besides the labels:
        ``kind`` (``"joints"``: the channels already are joints), ``format`` (``"bvh"``)
        and ``joint_model``.
    absent : sequence of str, optional
        Labels known to hold no sample (a file's empty columns): ``model="auto"`` leaves
        them out of the choice of a recognised marker set, as :func:`kinelab.joint_centres`
        does for a recording (a live stream cannot know; its joints from them are NaN).
    calibration : int, optional
        Frames with a finite value after which each trial constant stops taking frames
        (see the module notes); None: every frame given to :meth:`JointPlan.calibrate`.

    Returns
    -------
    JointPlan

    Raises
    ------
    kinelab.MissingMarkersError
        If the model gives no joint from these labels.
    kinelab.KinelabError
        For an unknown model, units or measurement.

    Examples
    --------
    >>> import numpy as np
    >>> plan = joint_plan(["a", "b", "c", "d"], model={"RElbow": ["a", "b"], "RWrist": ["c", "d"]})
    >>> plan.joints, plan.joint_model
    (['RElbow', 'RWrist'], 'custom')
    >>> plan(np.arange(12.0).reshape(1, 4, 3))[0].tolist()
    [[1.5, 2.5, 3.5], [7.5, 8.5, 9.5]]

    On a Plug-in Gait recording, calibrated on all its frames, the plan gives the numbers
    of :func:`kinelab.joint_centres`:

    >>> from kinelab import joint_centres
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> ds = synthetic_dancer(duration=2.0, rate=50.0, seed=0).positions
    >>> plan = joint_plan(list(ds["marker"].values), units=ds.attrs["units"])
    >>> x = ds["position"].values
    >>> plan.calibrate(x)
    >>> bool(np.allclose(plan(x), joint_centres(ds)["position"].values, equal_nan=True))
    True
    """
    labels = [str(m) for m in markers]
    if units not in UNITS_TO_METRES:
        raise KinelabError(f"units must be one of {', '.join(UNITS_TO_METRES)}, got {units!r}")
    if calibration is not None and (isinstance(calibration, bool) or calibration < 1):
        raise KinelabError(f"calibration must be a number of frames >= 1, got {calibration!r}")
    limit = None if calibration is None else int(calibration)
    keep = ("kind", "format", "joint_model")
    kept = {k: attrs[k] for k in keep if attrs is not None and k in attrs}
    kept["_absent"] = [str(m) for m in absent]
    name, node = _compile(labels, model, units, measurements, kept, limit)
    return JointPlan(labels, name, node)


def _probe(labels: Sequence[str], units: str, attrs: dict[str, Any]) -> Any:
    """One frame with these labels (NaN for the absent ones) for the model choice."""
    from kinelab.model.positions import make_positions

    absent = set(attrs.get("_absent", ()))
    frame = np.zeros((1, len(labels), 3))
    frame[:, [i for i, m in enumerate(labels) if m in absent], :] = np.nan
    attrs = {k: v for k, v in attrs.items() if k != "_absent"}
    return make_positions(frame, list(labels), 100.0, units=units, attrs=attrs)


def _compile(
    labels: list[str],
    model: Any,
    units: str,
    measurements: Mapping[str, float] | None,
    attrs: dict[str, Any],
    limit: int | None,
) -> tuple[str, Any]:
    """(model name, node): the dispatch of ``joint_centres`` (``_joint_centres_of``)."""
    resolve = label_resolver(labels)
    if isinstance(model, str) and model == "auto":
        if measurements is None and attrs.get("kind") != "joints":
            subjects = _subject_plans(labels, units, limit)
            if subjects is not None:
                return subjects
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            model = choose_model(_probe(labels, units, attrs), resolve)
        for w in caught:
            text = str(w.message)
            if issubclass(w.category, NoModelWarning):  # offline, auto would look further
                text += (
                    "; a plan (the live segmenter) chooses from the labels alone, so it "
                    "cannot infer a body from the motion as kinelab.segment does on a "
                    "recording no rule fits: its joints differ from a recording's (pass "
                    "model=auto_body(recording).body, kinelab.joint_centres.functional, to "
                    "use a body fitted on a recording of these markers)"
                )
            warnings.warn(text, w.category, stacklevel=4)
    if hasattr(model, "virtual_markers"):  # a recognised marker set
        return str(model.model), _Recognised(labels, model, units=units, limit=limit)
    from kinelab.joint_centres.functional import INFERRED_NAME, InferredBody

    if isinstance(model, InferredBody):  # fitted on a recording of the same markers
        if measurements is not None:
            raise KinelabError("measurements are only used by the 'plug-in-gait' joint model")
        return INFERRED_NAME, _Inferred(labels, model, units=units)
    if isinstance(model, str) and model == PIG_NAME:
        return PIG_NAME, _PlugInGait(labels, units=units, measurements=measurements, limit=limit)
    if measurements is not None:
        raise KinelabError("measurements are only used by the 'plug-in-gait' joint model")
    if isinstance(model, str) and model == MARKERS_NAME:
        return MARKERS_NAME, _Markers(range(len(labels)))
    mapping = _load_mapping(model)
    names: list[str] = []
    groups: list[list[int]] = []
    absent: list[str] = []
    for joint, group in mapping["joints"].items():
        index = [resolve(m) for m in group]
        found = [i for i in index if i is not None]
        if len(found) < len(index):
            absent += [m for m, i in zip(group, index, strict=True) if i is None]
            continue
        names.append(joint)
        groups.append(found)
    if not names:
        raise MissingMarkersError(
            sorted(set(absent)), needed_for=f"any joint of the {mapping['name']!r} joint model"
        )
    node = _Means(groups)
    node.names = names  # type: ignore[attr-defined]
    return str(mapping["name"]), node


def _subject_plans(labels: list[str], units: str, limit: int | None) -> tuple[str, Any] | None:
    """One plan per body subject (``per_subject_joint_centres``), or None for one subject."""
    from kinelab.joint_centres.markersets import recognise
    from kinelab.joint_centres.subjects import _groups

    groups = _groups(labels)
    named = [s for s in groups if s]
    if len(named) < 2:
        return None
    bodies = []
    for name in named:
        stripped = [labels[i].split(":", 1)[1].strip() for i in groups[name]]
        if recognise(stripped).model != MARKERS_NAME:
            bodies.append((name, groups[name], stripped))
    if len(bodies) < 2:
        return None
    parts = []
    for name, cols, stripped in bodies:
        sub_name, node = _compile(stripped, "auto", units, None, {}, limit)
        parts.append((name, cols, JointPlan(stripped, sub_name, node)))
    node = _Subjects(parts)
    return ",".join(f"{name}:{plan.joint_model}" for name, _, plan in parts), node

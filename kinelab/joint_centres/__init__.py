"""Step 1 of the method: joint centres from marker positions.

The study puts attention points on joint centres only (and on the head centre), so markers
are first turned into joints. Three kinds of joint model exist:

``"plug-in-gait"``
    The Vicon Plug-in Gait (PiG) full-body marker set; the rules are documented in
    :func:`joint_centres` (Notes). The default when the input carries PiG labels.
Mapping models
    ``{"joint": ["marker", ...]}``: each joint is the mean of the listed markers, as in the
    MoCap Toolbox's ``mcm2j``, so any marker set works. Mappings shipped with kinelab (see
    :func:`joint_models`) live in ``kinelab/joint_centres/models/*.json``; a mapping can also
    be a JSON file of the same schema or a plain ``dict``.
``"markers"``
    The markers as they are (BVH joints, datasets that are already joint centres).

Mapping JSON schema
-------------------
A JSON object with the keys

- ``"name"`` (str, required): the model name stored in ``attrs["joint_model"]``;
- ``"description"`` (str), ``"source"`` (str): free text (marker set, recording, reference);
- ``"joints"`` (object, required): joint name → list of marker labels, in output order. A
  marker listed twice counts twice (a weighted mean, as the MoCap Toolbox allows);
- ``"edges"`` (list of ``[parent, child]`` joint-name pairs, optional): the skeleton.

The short form ``{"joint": ["marker", ...], ...}`` (no ``"joints"`` key) is accepted too; its
model is named after the file.

Labels are matched exactly; a label written ``"Subject:Marker"`` also answers to
``"Marker"`` when that is unambiguous (Vicon subject prefixes).
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextvars import ContextVar
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import (
    FileReadError,
    KinelabError,
    KinelabWarning,
    MissingMarkersError,
    ValidationError,
)
from kinelab.model.contracts import UNITS_TO_METRES, is_dask, raise_if_inf, validate_positions
from kinelab.model.positions import derived_positions
from kinelab.model.skeleton import Skeleton, bridge_edges
from kinelab.settings import DEFAULTS

__all__ = [
    "joint_centres",
    "joint_centres_unchecked",
    "skeleton",
    "joint_models",
    "choose_model",
    "label_resolver",
    "PIG_MEASUREMENTS",
    "PIG_EDGES",
    "MARKERS_NAME",
    "PIG_NAME",
    "skipped_joints_unreported",
    "NoModelWarning",
]


class NoModelWarning(KinelabWarning):
    """No joint model matches a recording's labels: ``model="auto"`` uses the markers.

    Issued by :func:`choose_model` (the labels alone); :func:`joint_centres` then tries
    the body inferred from the motion and replaces it by a warning saying which it uses.
    """


#: True inside :func:`skipped_joints_unreported`; a context variable, so it holds for the
#: thread (or dask task) that set it only, unlike a warnings filter, which is process-wide.
_SKIPPED_UNREPORTED: ContextVar[bool] = ContextVar("kinelab_skipped_unreported", default=False)


@contextlib.contextmanager
def skipped_joints_unreported() -> Iterator[None]:
    """Do not warn about joints skipped for missing markers, in this thread only.

    The chunked path computes joint centres group by group in dask's worker threads, each
    group from the few markers it needs, so every group "skips" the others' joints; the
    skipped joints (and an inferred body's poorly determined joints) are reported once, by
    the probe. ``warnings.catch_warnings`` cannot do
    this: it changes the process-wide filters, and threads leaving it restore each other's.

    Examples
    --------
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> ds = synthetic_dancer(duration=1.0).positions
    >>> few = ds.sel(marker=["RSHO", "RELB", "RWRA", "RWRB", "C7", "CLAV", "STRN", "T10"])
    >>> with skipped_joints_unreported():
    ...     joints = joint_centres(few, model="plug-in-gait")
    >>> "RElbow" in joints["marker"].values
    True
    """
    token = _SKIPPED_UNREPORTED.set(True)
    try:
        yield
    finally:
        _SKIPPED_UNREPORTED.reset(token)


#: Default Plug-in Gait subject measurements in mm (typical adult values). Override any of
#: them with ``joint_centres(ds, model="plug-in-gait", measurements={...})``.
PIG_MEASUREMENTS: dict[str, float] = {
    "marker_diameter": 14.0,  # PiG default marker size
    "shoulder_offset": 40.0,  # GH centre below the acromion marker (Vicon "ShoulderOffset")
    "elbow_width": 70.0,  # epicondyle to epicondyle
    "hand_thickness": 30.0,  # dorsal to palmar surface at the metacarpal heads
    "knee_width": 100.0,  # femoral epicondyle to epicondyle
    "ankle_width": 70.0,  # malleolus to malleolus
}

#: Skeleton of the kinelab joint-naming convention (parent, child).
PIG_EDGES: tuple[tuple[str, str], ...] = (
    ("Pelvis", "Thorax"),
    ("Thorax", "Neck"),
    ("Neck", "Head"),
    ("Neck", "RShoulder"),
    ("RShoulder", "RElbow"),
    ("RElbow", "RWrist"),
    ("RWrist", "RHand"),
    ("Neck", "LShoulder"),
    ("LShoulder", "LElbow"),
    ("LElbow", "LWrist"),
    ("LWrist", "LHand"),
    ("Pelvis", "RHip"),
    ("RHip", "RKnee"),
    ("RKnee", "RAnkle"),
    ("RAnkle", "RToe"),
    ("Pelvis", "LHip"),
    ("LHip", "LKnee"),
    ("LKnee", "LAnkle"),
    ("LAnkle", "LToe"),
)

PIG_NAME = "plug-in-gait"
MARKERS_NAME = "markers"

# Marker requirements of each PiG joint, dependencies included. "A+B|C" means "A and B, or C".
_HEAD = ("LFHD", "RFHD", "LBHD", "RBHD")
_THORAX = ("C7", "CLAV", "STRN", "T10")
_PELVIS = ("LASI", "RASI", "LPSI+RPSI|SACR")


def _pig_requirements() -> dict[str, tuple[str, ...]]:
    req: dict[str, tuple[str, ...]] = {
        "Head": _HEAD,
        "Neck": ("C7", "CLAV"),
        "Thorax": _THORAX,
        "Pelvis": _PELVIS,
    }
    for s in "RL":
        req[f"{s}Shoulder"] = (*_THORAX, f"{s}SHO")
        req[f"{s}Elbow"] = (*_THORAX, f"{s}SHO", f"{s}ELB", f"{s}WRA", f"{s}WRB")
        req[f"{s}Wrist"] = (f"{s}WRA", f"{s}WRB")
        req[f"{s}Hand"] = (f"{s}ELB", f"{s}WRA", f"{s}WRB", f"{s}FIN")
        req[f"{s}Hip"] = _PELVIS
        req[f"{s}Knee"] = (*_PELVIS, f"{s}THI", f"{s}KNE")
        req[f"{s}Ankle"] = (*_PELVIS, f"{s}THI", f"{s}KNE", f"{s}TIB", f"{s}ANK")
        req[f"{s}Toe"] = (f"{s}TOE",)
    order = [j for edge in PIG_EDGES for j in edge]
    order = ["Head", "Neck", "Thorax", "Pelvis", *order]
    return {j: req[j] for j in dict.fromkeys(order)}


_PIG_REQUIRES = _pig_requirements()


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------


def joint_centres(
    ds: xr.Dataset,
    /,
    *,
    model: str | os.PathLike[str] | Mapping[str, Any] = DEFAULTS.model,
    measurements: Mapping[str, float] | None = None,
) -> xr.Dataset:
    """Compute joint centres (and the head centre) from marker positions.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset (markers in ``attrs["units"]``, ``"mm"`` or ``"m"``).
    model : str, path or dict, default "auto"
        ``"auto"``: ``"markers"`` when ``ds`` already holds joints (``attrs["kind"] ==
        "joints"`` or a BVH file), else Plug-in Gait when all its markers are present, else
        a shipped mapping whose markers are all present, else a marker set recognised from
        its labels, else Plug-in Gait when it yields at least 3 joints; when no rule fits
        the labels, the body inferred from the motion if it passes the checks of
        :func:`kinelab.joint_centres.functional.auto_body` (``"inferred"``), else
        ``"markers"``; either way with a :class:`kinelab.KinelabWarning` saying which and
        why. ``"plug-in-gait"``, ``"markers"``, ``"inferred"`` (segments, joint centres and
        skeleton inferred from the motion: :mod:`kinelab.joint_centres.functional`;
        experimental, used whatever its checks say; props by label and static markers are
        left out first and reported as with ``"auto"``), the name of a shipped mapping
        (:func:`joint_models`), a path to a JSON mapping, a dict
        ``{"joint": ["marker", ...]}`` (or a dict with the JSON schema's keys), or an
        :class:`~kinelab.joint_centres.functional.InferredBody` (a body inferred already).
    measurements : dict, optional
        Plug-in Gait subject measurements in **mm**, overriding :data:`PIG_MEASUREMENTS`
        (keys ``marker_diameter``, ``shoulder_offset``, ``elbow_width``,
        ``hand_thickness``, ``knee_width``, ``ankle_width``). Only used by Plug-in Gait.

    Returns
    -------
    xarray.Dataset
        A position dataset in the input's units and times whose ``marker`` coordinate holds
        joint names (``Head, Neck, Thorax, Pelvis, RShoulder, ...``; BVH and ``"markers"``
        keep their names). attrs: those of ``ds`` plus ``kind="joints"``,
        ``joint_model`` (model name), ``skeleton_edges`` (``["parent>child", ...]``, see
        :func:`skeleton`) and ``joint_markers`` (``["Joint=M1+M2", ...]``: the markers each
        joint came from). Plug-in Gait also records ``joint_measurements``
        (``["name=value mm", ...]``).

    Raises
    ------
    kinelab.MissingMarkersError
        If no joint at all can be computed with the chosen model.
    kinelab.ValidationError
        If ``ds`` is not a valid position dataset or a dict mapping is malformed.
    kinelab.FileReadError
        If a JSON mapping file cannot be read or does not follow the schema.
    kinelab.KinelabError
        For an unknown model name or measurement.

    Warns
    -----
    kinelab.KinelabWarning
        When some joints are skipped because markers they need are absent (the message
        names each joint and its missing markers), and when ``"auto"`` finds no rule for
        the labels: the body inferred from the motion is used (a ``KinelabWarning``), or
        refused, and the markers used, with the reasons (a :class:`NoModelWarning`).

    Notes
    -----
    **Missing data.** A label that is absent skips the joints needing it (with a warning);
    a NaN sample gives NaN joints in that frame (nothing is filled or interpolated).
    Everything is vectorised over frames, in blocks of 4096 frames written into the output
    (cost linear in the duration, working memory a few blocks; the trial constants below
    are measured first, over all frames). A dask-backed ``position`` is computed one time
    chunk at a time (twice over for Plug-in Gait, whose trial constants come first); ±inf
    in it raises the same :class:`kinelab.ValidationError` as in memory. The result is in
    memory; :func:`kinelab.segment` keeps dask input lazy.

    **Mapping models** (MoCap Toolbox ``mcm2j``): joint = arithmetic mean of its markers,
    frame by frame; NaN if any of them is NaN.

    **Plug-in Gait rules** (Vicon, *Plug-in Gait Reference Guide*; distances in mm from
    ``measurements``, *r* = marker radius = ``marker_diameter / 2``). The "chord function"
    ``chord(P, J, M, d)`` returns the point *C* at distance *d* from marker *M* such that
    *J*–*C* is perpendicular to *C*–*M*, in the plane of *P*, *J*, *M*, on the side opposite
    *P* (Thales circle on *J*–*M*; closed form
    ``C = M + d (cos θ u + sin θ v)``, ``cos θ = d / |J - M|``, *u* towards *J*, *v* the unit
    vector perpendicular to *u* away from *P*).

    - Head: mean of LFHD, RFHD, LBHD, RBHD (head centre).
    - Neck: midpoint of C7 and CLAV (PiG thorax "upper" point; ISB: mid IJ–C7).
    - Thorax: centroid of C7, CLAV, STRN and T10 (thorax segment centre).
    - Shoulders: PiG chord rule. Thorax frame: *z* from mid(STRN, T10) to mid(CLAV, C7),
      *x* from mid(C7, T10) to mid(CLAV, STRN) made perpendicular to *z*; origin CLAV − r·x.
      A virtual wand at origin + (SHO − origin) × x (sign per side: upwards) gives
      ``SJC = chord(wand, origin, SHO, shoulder_offset + r)``: below the acromion marker.
    - Elbows: PiG chord rule in the arm plane. With WRI = mid(WRA, WRB) and *n* the normal
      of the plane (SJC, ELB, WRI) (the flexion axis),
      ``EJC = chord(ELB ∓ n, SJC, ELB, elbow_width / 2 + r)``: medial of ELB, at right
      angles to the upper arm. PiG's per-frame normal is undefined for a straight arm
      (in the real tennis serve's rest pose it pointed 75-83° away from medial), so when
      the upper-arm marker UPA is present *n* is made a constant of the upper-arm frame
      (SJC, ELB, UPA): its trial average weighted by sin² of the elbow angle (a dynamic
      calibration of the flexion axis; kinelab's variant, not Vicon's). A frame then needs
      SJC, ELB and UPA only; frames without UPA, and recordings without it, use the
      per-frame normal, as in PiG.
    - Wrists: WJC = WRI = mid(WRA, WRB), markers on the radial and ulnar styloids. (PiG
      proper, for markers on a dorsal wrist bar, moves WJC towards the palm by half the
      wrist thickness plus *r*; kinelab does not.)
    - Hands: PiG chord rule ``HJC = chord(P, WJC, FIN, hand_thickness / 2 + r)``: palmar
      of FIN, at right angles to the wrist–hand line, in the plane that holds WJC, FIN and
      the palmar direction (perpendicular to WRA − WRB and to the forearm ELB − WRI);
      *P* is a point dorsal of WJC (PiG uses WRI, dorsal of its WJC).
    - Hips: Harrington et al. (2007) regression from the pelvic width PW (LASI–RASI) and
      depth PD (mid-ASIS to mid-PSIS, or to SACR), their medians over the trial, in the
      pelvis frame (origin mid-ASIS, *x* anterior, *y* superior, *z* lateral):
      ``x = -0.24 PD - 9.9``, ``y = -0.30 PW - 10.9``, ``z = ±(0.33 PW + 7.3)`` mm (no leg
      length needed). Reference: Harrington, Zavatsky, Lawson, Yuan & Theologis, J. Biomech.
      40 (2007) 595–602.
    - Pelvis: midpoint of the two hip joint centres (PiG hip-axis centre).
    - Knees: PiG chord rule ``KJC = chord(THI, HJC, KNE, knee_width / 2 + r)``.
    - Ankles: PiG chord rule ``AJC = chord(TIB, KJC, ANK, ankle_width / 2 + r)``.
    - Toes: the TOE marker (2nd metatarsal head; PiG foot origin).

    Side conventions (which way is medial, palmar, up) assume right-handed lab axes, as in
    C3D, TRC and Qualisys files; the vertical may be any axis. Segment frames are built
    per frame; PW, PD and the elbow axis are trial constants
    (subject measurements), so they depend on the whole trial's markers.

    **Accuracy.** On :func:`kinelab.synthetic.dancer.synthetic_dancer` (0.5 mm marker noise),
    whose markers follow these rules' geometry, head, neck, thorax, pelvis, hips, knees,
    ankles, wrists and hands come out within the noise (mean 0.4-1.3 mm); the shoulder
    chord lies ~1 cm medial of the dancer's shoulder (mean 8 mm), the elbows follow it
    (6-12 mm) and the toes are 12 mm below the TOE marker.

    **"markers" model.** The joints are the markers, unchanged; the skeleton comes from
    ``attrs["skeleton_edges"]`` (or the BVH reader's parent/child lists). For input that
    already holds joints (``kind="joints"``), ``joint_model``, ``joint_markers`` and
    ``joint_measurements`` are kept, so a saved and reloaded joint dataset passes through
    identical.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.model.positions import make_positions
    >>> ds = make_positions(np.arange(12.0).reshape(1, 4, 3), ["a", "b", "c", "d"], 100.0)
    >>> joints = joint_centres(ds, model={"RElbow": ["a", "b"], "RWrist": ["c", "d"]})
    >>> list(joints.marker.values), joints.position.values[0, 0].tolist()
    (['RElbow', 'RWrist'], [1.5, 2.5, 3.5])
    >>> joints.attrs["kind"], joints.attrs["joint_model"]
    ('joints', 'custom')
    """
    validate_positions(ds)
    return joint_centres_unchecked(ds, model=model, measurements=measurements)


def joint_centres_unchecked(
    ds: xr.Dataset,
    *,
    model: str | os.PathLike[str] | Mapping[str, Any] = DEFAULTS.model,
    measurements: Mapping[str, float] | None = None,
) -> xr.Dataset:
    """:func:`joint_centres` of a dataset already validated (no second validation pass).

    Same parameters, result and errors as :func:`joint_centres` (its warnings name the
    caller's caller), for callers that ran :func:`kinelab.validate_positions` already.

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.2, 0.5, (0.1, 0.0, 0.0))], joints=["RHand"])
    >>> joint_centres_unchecked(ds).attrs["joint_model"]
    'markers'
    """
    if isinstance(model, str) and model == "auto" and measurements is None:
        from kinelab.joint_centres.props import auto_without_props  # props never become joints

        return auto_without_props(ds, lambda d, m: _joint_centres_of(d, model=m))
    if isinstance(model, str) and model == "inferred" and measurements is None:
        from kinelab.joint_centres.props import inferred_without_props  # nor of a body

        return inferred_without_props(ds, lambda d: _joint_centres_of(d, model=model))
    return _joint_centres_of(ds, model=model, measurements=measurements)


def _joint_centres_of(
    ds: xr.Dataset,
    *,
    model: Any = DEFAULTS.model,
    measurements: Mapping[str, float] | None = None,
) -> xr.Dataset:
    """:func:`joint_centres_unchecked` without the props detection."""
    labels = [str(m) for m in ds["marker"].values]
    resolve = label_resolver(labels)
    if isinstance(model, str) and model == "auto":
        from kinelab.joint_centres.subjects import per_subject_joint_centres

        several = per_subject_joint_centres(ds)  # 2+ subjects: each on its own markers
        if several is not None:
            return several
        model = choose_model(ds, resolve)
    if hasattr(model, "virtual_markers"):  # a recognised marker set: .markersets
        from kinelab.joint_centres.markersets import recognised_joint_centres

        return recognised_joint_centres(ds, model)
    if isinstance(model, str) and model == PIG_NAME:
        return _plug_in_gait(ds, resolve, measurements)
    if measurements is not None:
        raise KinelabError("measurements are only used by the 'plug-in-gait' joint model")
    if isinstance(model, str) and model == MARKERS_NAME:
        return _markers_model(ds)
    from kinelab.joint_centres.functional import InferredBody, inferred_joint_centres

    if isinstance(model, str) and model == "inferred":
        return inferred_joint_centres(ds)
    if isinstance(model, InferredBody):  # a body inferred already (the chunked path's)
        return inferred_joint_centres(ds, model)
    mapping = _load_mapping(model)
    return _apply_mapping(ds, resolve, mapping)


def skeleton(joints: xr.Dataset, /) -> Skeleton:
    """The skeleton (parent → child links) stored with a joint-centre dataset.

    Parameters
    ----------
    joints : xarray.Dataset
        Output of :func:`joint_centres` (or any dataset with ``attrs["skeleton_edges"]``,
        or the BVH reader's ``skeleton_parents`` / ``skeleton_children`` lists).

    Returns
    -------
    kinelab.model.skeleton.Skeleton
        Built from ``attrs["skeleton_edges"]``; empty when no skeleton is recorded.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.model.positions import make_positions
    >>> ds = make_positions(np.zeros((2, 2, 3)), ["RElbow", "RWrist"], 50.0,
    ...                     attrs={"skeleton_edges": ["RElbow>RWrist"]})
    >>> skeleton(ds).edges
    (('RElbow', 'RWrist'),)
    """
    attrs = joints.attrs
    if "skeleton_edges" in attrs:
        return Skeleton.from_attr(_str_list(attrs["skeleton_edges"]))
    if "skeleton_parents" in attrs and "skeleton_children" in attrs:  # BVH reader
        parents = _str_list(attrs["skeleton_parents"])
        children = _str_list(attrs["skeleton_children"])
        return Skeleton(zip(parents, children, strict=False))
    return Skeleton()


def _str_list(value: Any) -> list[str]:
    if isinstance(value, str):
        return [value]
    return [str(v) for v in np.asarray(value, dtype=object).ravel()]


def joint_models() -> list[str]:
    """Names of the built-in joint models.

    Returns
    -------
    list of str
        ``"markers"``, ``"plug-in-gait"`` and the shipped mappings
        (``kinelab/joint_centres/models/*.json``), each usable as ``joint_centres(ds, model=name)``.

    Examples
    --------
    >>> names = joint_models()
    >>> "plug-in-gait" in names and "mocaptoolbox-28" in names
    True
    """
    return [MARKERS_NAME, PIG_NAME, *sorted(_shipped_mappings())]


# --------------------------------------------------------------------------------------
# Marker lookup and model choice
# --------------------------------------------------------------------------------------

_Resolver = Callable[[str], "int | None"]


def label_resolver(labels: Sequence[str]) -> _Resolver:
    """Label → index; ``"Subject:Marker"`` also answers to an unambiguous ``"Marker"``.

    Parameters
    ----------
    labels : sequence of str
        The marker labels of a dataset, in order.

    Returns
    -------
    callable
        ``resolve(name) -> int | None``: the index of the marker ``name``, or None.

    Examples
    --------
    >>> resolve = label_resolver(["Ann:LSHO", "Ann:RSHO", "Bob:LSHO"])
    >>> resolve("Ann:LSHO"), resolve("RSHO"), resolve("LSHO")
    (0, 1, None)

    Notes
    -----
    The same labels give the same resolver (made once: what is derived from a resolver,
    such as the Plug-in Gait joints its labels allow, is then worked out once too).
    """
    return _label_resolver(tuple(labels))


@functools.lru_cache(maxsize=64)
def _label_resolver(labels: tuple[str, ...]) -> _Resolver:
    exact = {label: i for i, label in enumerate(labels)}
    short: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        if ":" in label:
            short.setdefault(label.rsplit(":", 1)[1], []).append(i)

    def resolve(name: str) -> int | None:
        if name in exact:
            return exact[name]
        hits = short.get(name, [])
        return hits[0] if len(hits) == 1 else None

    return resolve


def _missing(tokens: Sequence[str], resolve: _Resolver) -> list[str]:
    """Describe the unmet requirement tokens ("A", or "A+B|C" = A and B, or C)."""
    out = []
    for token in tokens:
        alternatives = [alt.split("+") for alt in token.split("|")]
        if any(all(resolve(m) is not None for m in alt) for alt in alternatives):
            continue
        first = ", ".join(m for m in alternatives[0] if resolve(m) is None)
        others = " or ".join("+".join(alt) for alt in alternatives[1:])
        out.append(f"{first} (or {others})" if others else first)
    return out


@functools.lru_cache(maxsize=64)
def _pig_missing(resolve: _Resolver) -> dict[str, list[str]]:
    """Plug-in Gait joint → :func:`_missing` of its requirements (empty: computable).

    Cached per resolver (one per label list, :func:`label_resolver`); read it, never change it.
    """
    return {j: _missing(req, resolve) for j, req in _PIG_REQUIRES.items()}


def _used(tokens: Sequence[str], resolve: _Resolver, labels: Sequence[str]) -> list[str]:
    """The data labels a satisfied requirement list uses (first complete alternative)."""
    out: list[str] = []
    for token in tokens:
        for alt in token.split("|"):
            index = [resolve(m) for m in alt.split("+")]
            if all(i is not None for i in index):
                out.extend(labels[i] for i in index if i is not None)
                break
    return list(dict.fromkeys(out))


def choose_model(ds: xr.Dataset, resolve: _Resolver, /) -> Any:
    """The joint model ``model="auto"`` picks for a dataset (may warn: markers as joints).

    Joints (``kind="joints"``) or BVH data: ``"markers"``; every Plug-in Gait joint
    possible: ``"plug-in-gait"``; else the shipped mapping using the most markers, all
    present; else a marker set recognised from the alias table
    (:func:`kinelab.joint_centres.markersets.recognise`); else Plug-in Gait when three of
    its joints are possible; else ``"markers"``, with a :class:`NoModelWarning` (from the
    labels alone: :func:`joint_centres` then tries the body inferred from the motion).
    BVH joint names are recognised first.

    Parameters
    ----------
    ds : xarray.Dataset
        A validated position dataset.
    resolve : callable
        Its :func:`label_resolver`.

    Returns
    -------
    str, dict or kinelab.Recognition
        A model name, a shipped mapping (dict) or a recognised marker set.

    Examples
    --------
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> ds = synthetic_dancer(duration=1.0, rate=50.0, seed=0).positions
    >>> choose_model(ds, label_resolver([str(m) for m in ds["marker"].values]))
    'plug-in-gait'
    """
    from kinelab.joint_centres.markersets import recognise  # alias table: models/aliases.json

    if str(ds.attrs.get("format", "")).lower() == "bvh" and "joint_model" not in ds.attrs:
        recognised = recognise(ds)  # BVH joint names: the canonical joints, as they are
        return recognised if recognised.model != MARKERS_NAME else MARKERS_NAME
    if ds.attrs.get("kind") == "joints" or str(ds.attrs.get("format", "")).lower() == "bvh":
        return MARKERS_NAME
    pig_ok = [j for j, missing in _pig_missing(resolve).items() if not missing]
    if len(pig_ok) == len(_PIG_REQUIRES):
        return PIG_NAME
    candidates = []
    for mapping in _shipped_mappings().values():
        markers = {m for ms in mapping["joints"].values() for m in ms}
        if all(resolve(m) is not None for m in markers):
            candidates.append((len(markers), mapping["name"], mapping))
    if candidates:
        return max(candidates, key=lambda c: (c[0], c[1]))[2]
    recognised = recognise(ds)
    if recognised.model not in (MARKERS_NAME, PIG_NAME):
        return recognised
    if len(pig_ok) >= 3:
        return PIG_NAME
    labels = [str(m) for m in ds["marker"].values]
    shown = ", ".join(labels[:6]) + (", ..." if len(labels) > 6 else "")
    warnings.warn(
        f"{_where(ds)}no joint model matches these markers ({shown}); "
        "using the markers as joints (pass model= to choose; `kinelab info FILE` "
        "says why each model does not fit)",
        NoModelWarning,
        stacklevel=4,
    )
    return MARKERS_NAME


def _where(ds: xr.Dataset) -> str:
    source = ds.attrs.get("source") or ""
    return f"{source!r}: " if source else ""


# --------------------------------------------------------------------------------------
# Mapping models
# --------------------------------------------------------------------------------------


def _shipped_mappings() -> dict[str, dict[str, Any]]:
    return dict(_read_shipped_mappings())


@functools.lru_cache(maxsize=1)
def _read_shipped_mappings() -> dict[str, dict[str, Any]]:
    found: dict[str, dict[str, Any]] = {}
    folder = resources.files("kinelab.joint_centres") / "models"
    for entry in sorted(folder.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".json") and entry.name != "aliases.json":  # markersets
            mapping = _parse_mapping_json(entry.read_text(encoding="utf-8"), entry.name)
            found[mapping["name"]] = mapping
    return found


def _load_mapping(model: Any) -> dict[str, Any]:
    if isinstance(model, Mapping):
        if "joints" in model and isinstance(model["joints"], Mapping):
            spec = dict(model)
        else:
            spec = {"joints": dict(model)}
        spec.setdefault("name", "custom")
        problems = _mapping_problems(spec)
        if problems:
            raise ValidationError(problems, what="joint mapping")
        return _normalise_mapping(spec)
    if isinstance(model, str):
        shipped = _shipped_mappings()
        if model in shipped:
            return shipped[model]
        if not model.lower().endswith(".json") and not Path(model).is_file():
            raise KinelabError(
                f"unknown joint model {model!r}; choose 'auto', one of "
                f"{', '.join(joint_models())}, a path to a JSON mapping or a dict"
            )
    if isinstance(model, (str, os.PathLike)):
        path = Path(model)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError as exc:
            raise FileReadError(path, "no such joint mapping file") from exc
        except (OSError, UnicodeDecodeError) as exc:
            raise FileReadError(path, f"cannot read joint mapping: {exc}") from exc
        return _parse_mapping_json(text, path)
    raise KinelabError(f"joint model must be a name, a path or a dict, got {type(model).__name__}")


def _parse_mapping_json(text: str, path: str | os.PathLike[str]) -> dict[str, Any]:
    try:
        spec = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileReadError(path, f"not valid JSON ({exc.msg} at line {exc.lineno})") from exc
    if not isinstance(spec, dict):
        raise FileReadError(path, "a joint mapping must be a JSON object")
    if "joints" not in spec and spec and all(isinstance(v, (list, str)) for v in spec.values()):
        # the short form {"joint": [markers]}, named after the file
        spec = {"name": Path(os.fspath(path)).stem or "custom", "joints": spec}
    problems = _mapping_problems(spec, need_name=True)
    if problems:
        raise FileReadError(path, "invalid joint mapping: " + "; ".join(problems))
    return _normalise_mapping(spec)


def _mapping_problems(spec: Mapping[str, Any], need_name: bool = False) -> list[str]:
    problems = []
    name = spec.get("name")
    if (need_name or name is not None) and (not isinstance(name, str) or not name.strip()):
        problems.append("'name' must be a non-empty string")
    for key in ("description", "source"):
        if key in spec and not isinstance(spec[key], str):
            problems.append(f"'{key}' must be a string")
    joints = spec.get("joints")
    if not isinstance(joints, Mapping) or not joints:
        problems.append("'joints' must be a non-empty object {joint: [marker, ...]}")
        joints = {}
    for joint, markers in joints.items():
        if not isinstance(joint, str) or not joint.strip():
            problems.append(f"joint name {joint!r} must be a non-empty string")
        if isinstance(markers, str):
            markers = [markers]
        if (
            not isinstance(markers, (list, tuple))
            or not markers
            or not all(isinstance(m, str) and m for m in markers)
        ):
            problems.append(f"joint {joint!r}: expected a non-empty list of marker labels")
    edges = spec.get("edges", [])
    if not isinstance(edges, (list, tuple)):
        problems.append("'edges' must be a list of [parent, child] pairs")
        edges = []
    for edge in edges:
        if (
            not isinstance(edge, (list, tuple))
            or len(edge) != 2
            or not all(isinstance(j, str) for j in edge)
        ):
            problems.append(f"edge {edge!r} must be a [parent, child] pair of joint names")
        elif any(j not in joints for j in edge):
            unknown = [j for j in edge if j not in joints]
            problems.append(f"edge {list(edge)!r} names unknown joint(s) {', '.join(unknown)}")
    return problems


def _normalise_mapping(spec: Mapping[str, Any]) -> dict[str, Any]:
    joints = {
        str(j): [ms] if isinstance(ms, str) else [str(m) for m in ms]
        for j, ms in spec["joints"].items()
    }
    return {
        "name": str(spec.get("name", "custom")),
        "description": str(spec.get("description", "")),
        "source": str(spec.get("source", "")),
        "joints": joints,
        "edges": [(str(p), str(c)) for p, c in spec.get("edges", [])],
    }


def _apply_mapping(ds: xr.Dataset, resolve: _Resolver, mapping: dict[str, Any]) -> xr.Dataset:
    labels = [str(x) for x in ds["marker"].values]
    names: list[str] = []
    indices: list[list[int]] = []
    sources: list[str] = []
    skipped: list[tuple[str, list[str]]] = []
    for joint, markers in mapping["joints"].items():
        absent = list(dict.fromkeys(m for m in markers if resolve(m) is None))
        if absent:
            skipped.append((joint, absent))
            continue
        index = [i for i in map(resolve, markers) if i is not None]  # every one (none absent)
        names.append(joint)
        indices.append(index)
        sources.append(f"{joint}={'+'.join(labels[i] for i in index)}")
    _report(ds, mapping["name"], skipped, computed=names)
    data = np.empty((ds.sizes["time"], len(names), 3))
    for frames, block in _frame_blocks(ds):
        for j, index in enumerate(indices):
            data[frames, j, :] = block[:, index, :].mean(axis=1)
        _nan_for_non_finite(data[frames])
    edges = bridge_edges(mapping["edges"], set(names))
    return _result(ds, names, data, mapping["name"], edges, {"joint_markers": sources})


# --------------------------------------------------------------------------------------
# "markers" model
# --------------------------------------------------------------------------------------


def _markers_model(ds: xr.Dataset) -> xr.Dataset:
    names = [str(m) for m in ds["marker"].values]
    data = np.empty((ds.sizes["time"], len(names), 3))
    for frames, block in _frame_blocks(ds):
        data[frames] = block
        _nan_for_non_finite(data[frames])
    edges = bridge_edges(skeleton(ds).edges, set(names))
    name = MARKERS_NAME
    extra: dict[str, Any] = {"joint_markers": [f"{n}={n}" for n in names]}
    if ds.attrs.get("kind") == "joints" and "joint_model" in ds.attrs:
        # Joints computed earlier (e.g. saved and loaded again): keep their provenance.
        name = str(ds.attrs["joint_model"])
        for key in ("joint_markers", "joint_measurements"):
            if key in ds.attrs:
                extra[key] = _str_list(ds.attrs[key])
    return _result(ds, names, data, name, edges, extra)


# --------------------------------------------------------------------------------------
# Plug-in Gait
# --------------------------------------------------------------------------------------

# Vectors below are (3, n) arrays: one contiguous row per axis, n frames. Sums over the axes
# are written out left to right, which is exactly numpy's order for a length-3 reduction, so
# the values equal those of the (n, 3) formulation (np.sum(..., axis=-1), np.cross).
_Getter = Callable[[str], np.ndarray]


def _pig_measurements(measurements: Mapping[str, float] | None) -> dict[str, float]:
    """:data:`PIG_MEASUREMENTS` with ``measurements`` (mm) checked and applied on top."""
    params = dict(PIG_MEASUREMENTS)
    if measurements is not None:
        unknown = sorted(set(measurements) - set(PIG_MEASUREMENTS))
        if unknown:
            raise KinelabError(
                f"unknown Plug-in Gait measurement(s) {', '.join(unknown)}; "
                f"known: {', '.join(PIG_MEASUREMENTS)}"
            )
        for key, value in measurements.items():
            try:
                value_f = float(value)
            except (TypeError, ValueError):
                value_f = float("nan")
            if not np.isfinite(value_f) or value_f < 0:
                raise KinelabError(f"measurement {key!r} must be a number >= 0 mm, got {value!r}")
            params[key] = value_f
    return params


def _plug_in_gait(
    ds: xr.Dataset, resolve: _Resolver, measurements: Mapping[str, float] | None
) -> xr.Dataset:
    params = _pig_measurements(measurements)
    missing = _pig_missing(resolve)
    ok = {j: not missing[j] for j in _PIG_REQUIRES}
    skipped = [(j, list(missing[j])) for j in _PIG_REQUIRES if not ok[j]]
    _report(ds, PIG_NAME, skipped, computed=[j for j in ok if ok[j]])

    rules = _PigRules(resolve, ok, params, mm=1e-3 / UNITS_TO_METRES[ds.attrs["units"]])
    rules.calibrate(ds)
    names: list[str] = []
    data = np.empty(0)
    for frames, block in _frame_blocks(ds):
        with np.errstate(invalid="ignore", divide="ignore"):
            joints = rules.joints(_getter(block, resolve), frames)
        if not names:
            names = [j for j in _PIG_REQUIRES if j in joints]
            data = np.empty((ds.sizes["time"], len(names), 3))
        for j, name in enumerate(names):
            for a, row in enumerate(joints[name]):  # one axis at a time: a faster copy
                data[frames, j, a] = row
        _nan_for_non_finite(data[frames])

    labels = tuple(str(x) for x in ds["marker"].values)
    sources = list(_pig_sources(resolve, labels, tuple(names)))
    edges = bridge_edges(PIG_EDGES, set(names))
    extra = {
        "joint_markers": sources,
        "joint_measurements": [f"{k}={v:g} mm" for k, v in params.items()],
    }
    return _result(ds, names, data, PIG_NAME, edges, extra)


@functools.lru_cache(maxsize=64)
def _pig_sources(
    resolve: _Resolver, labels: tuple[str, ...], names: tuple[str, ...]
) -> tuple[str, ...]:
    """``"Joint=M1+M2"``: the data labels each Plug-in Gait joint of ``names`` came from."""
    used = {j: _used(_PIG_REQUIRES[j], resolve, labels) for j in names}
    for s in "RL":  # the optional upper-arm marker steadies the elbow axis
        upa = resolve(f"{s}UPA")
        if f"{s}Elbow" in used and upa is not None:
            used[f"{s}Elbow"].append(labels[upa])
    return tuple(f"{j}={'+'.join(used[j])}" for j in names)


class _PigRules:
    """The Plug-in Gait rules, applied to one block of frames at a time.

    The trial constants (pelvis width and depth, elbow axes) are measured first by
    :meth:`calibrate`, a pass over all frames; :meth:`joints` then needs only the frames of
    its block, so no full-length temporary array is ever made.
    """

    def __init__(
        self, resolve: _Resolver, ok: dict[str, bool], params: dict[str, float], mm: float
    ) -> None:
        self.resolve = resolve
        self.ok = ok
        self.params = params
        self.mm = mm  # one mm in the data's units
        self.radius = params["marker_diameter"] / 2.0
        self.pelvis_size: tuple[float, float] | None = None  # (PW, PD) in mm
        self.elbow_axis: dict[str, np.ndarray | None] = {}  # in the upper-arm frame
        self.shoulders: dict[str, np.ndarray] = {}  # (3, time) centres met by calibrate()
        # (normal, e1, e2, e3) of every frame, met by calibrate() (short recordings only)
        self.elbow_frames: dict[str, tuple[np.ndarray, ...]] = {}

    def _upper_arm_marker(self, s: str) -> bool:
        return self.ok[f"{s}Elbow"] and self.resolve(f"{s}UPA") is not None

    def calibrate(self, ds: xr.Dataset) -> None:
        """Measure the trial constants over all frames of ``ds`` (see :func:`joint_centres`)."""
        sides = [s for s in "RL" if self._upper_arm_marker(s)]
        if not (self.ok["Pelvis"] or sides):
            return
        n = ds.sizes["time"]
        dtype = ds["position"].dtype
        width, depth = np.empty(n, dtype), np.empty(n, dtype)
        local = {s: np.empty((n, 3), dtype) for s in sides}
        weight = {s: np.empty(n, dtype) for s in sides}
        self.shoulders = {s: np.empty((3, n), dtype) for s in sides}
        if 3 * n <= _KEPT_ELBOW_VALUES:  # joints() then reads them instead of recomputing
            self.elbow_frames = {s: tuple(np.empty((3, n), dtype) for _ in range(4)) for s in sides}
        for frames, block in _frame_blocks(ds):
            m = _getter(block, self.resolve)
            with np.errstate(invalid="ignore", divide="ignore"):
                if self.ok["Pelvis"]:
                    lasi, rasi, back, origin = self._pelvis_points(m)
                    width[frames] = _norm(lasi - rasi)
                    depth[frames] = _norm(origin - back)
                if sides:
                    origin, tx = self._thorax_frame(m)
                for s in sides:
                    side = 1.0 if s == "R" else -1.0
                    sjc = self._shoulder(m, s, side, origin, tx)
                    self.shoulders[s][:, frames] = sjc  # kept for joints()
                    wri = (m(f"{s}WRA") + m(f"{s}WRB")) / 2.0
                    raw, normal, frame = _elbow_frame(sjc, m(f"{s}ELB"), wri, m(f"{s}UPA"))
                    assert frame is not None
                    local[s][frames] = np.stack([_dot(normal, e) for e in frame], axis=-1)
                    if s in self.elbow_frames:
                        for kept, value in zip(self.elbow_frames[s], (normal, *frame), strict=True):
                            kept[:, frames] = value
                    weight[s][frames] = _dot(raw, raw)
        if self.ok["Pelvis"]:
            self.pelvis_size = (_trial_median(width) / self.mm, _trial_median(depth) / self.mm)
        for s in sides:
            self.elbow_axis[s] = _mean_axis(local[s], weight[s])

    def _thorax_frame(self, m: _Getter) -> tuple[np.ndarray, np.ndarray]:
        """PiG thorax: origin (CLAV moved back by r) and forward axis *x*."""
        upper = (m("CLAV") + m("C7")) / 2.0
        lower = (m("STRN") + m("T10")) / 2.0
        tz = _unit(upper - lower)
        tx = _unit(_reject((m("CLAV") + m("STRN")) / 2.0 - (m("C7") + m("T10")) / 2.0, tz))
        return m("CLAV") - self.radius * self.mm * tx, tx

    def _shoulder(
        self, m: _Getter, s: str, side: float, origin: np.ndarray, tx: np.ndarray
    ) -> np.ndarray:
        sho = m(f"{s}SHO")
        wand = side * _unit(_cross(_unit(sho - origin), tx))
        delta = (self.params["shoulder_offset"] + self.radius) * self.mm
        return _chord3(origin + wand, origin, sho, delta)

    def _pelvis_points(self, m: _Getter) -> tuple[np.ndarray, ...]:
        lasi, rasi = m("LASI"), m("RASI")
        if self.resolve("LPSI") is not None and self.resolve("RPSI") is not None:
            back = (m("LPSI") + m("RPSI")) / 2.0
        else:
            back = m("SACR")
        return lasi, rasi, back, (lasi + rasi) / 2.0

    def _hips(self, m: _Getter) -> dict[str, np.ndarray]:
        """Harrington et al. (2007) hip centres, from the trial's pelvis width and depth."""
        assert self.pelvis_size is not None  # measured by calibrate()
        lasi, rasi, back, origin = self._pelvis_points(m)
        left = _unit(lasi - rasi)
        forward = _unit(_reject(origin - back, left))
        up = _cross(forward, left)
        pw, pd = self.pelvis_size
        mm = self.mm
        x = (-0.24 * pd - 9.9) * mm
        y = (-0.30 * pw - 10.9) * mm
        z = (0.33 * pw + 7.3) * mm
        base = origin + x * forward + y * up
        return {"R": base - z * left, "L": base + z * left}

    def joints(self, m: _Getter, frames: slice) -> dict[str, np.ndarray]:
        """Every computable joint of the block ``frames``, as (3, n) arrays in data units."""
        ok, params, radius, mm = self.ok, self.params, self.radius, self.mm
        out: dict[str, np.ndarray] = {}
        if ok["Head"]:
            out["Head"] = (m("LFHD") + m("RFHD") + m("LBHD") + m("RBHD")) / 4.0
        if ok["Neck"]:
            out["Neck"] = (m("C7") + m("CLAV")) / 2.0
        if ok["Thorax"]:
            out["Thorax"] = (m("C7") + m("CLAV") + m("STRN") + m("T10")) / 4.0
        if any(ok[f"{s}Shoulder"] and s not in self.shoulders for s in "RL"):
            origin, tx = self._thorax_frame(m)

        for s, side in (("R", 1.0), ("L", -1.0)):
            sjc = None
            if s in self.shoulders:
                sjc = self.shoulders[s][:, frames]
            elif ok[f"{s}Shoulder"]:
                sjc = self._shoulder(m, s, side, origin, tx)
            if sjc is not None:
                out[f"{s}Shoulder"] = sjc
            if ok[f"{s}Wrist"]:
                wri = (m(f"{s}WRA") + m(f"{s}WRB")) / 2.0
                out[f"{s}Wrist"] = wri
            if ok[f"{s}Hand"] or ok[f"{s}Elbow"]:
                elb = m(f"{s}ELB")
            if ok[f"{s}Elbow"] and sjc is not None:
                axis = self.elbow_axis.get(s)
                normal: np.ndarray | None = None
                if s in self.elbow_frames:  # the same values, met by calibrate()
                    normal, *axes = (v[:, frames] for v in self.elbow_frames[s])
                    frame = (axes[0], axes[1], axes[2]) if axis is not None else None
                elif axis is not None:  # the per-frame normal only where it is needed
                    frame = _upper_arm_frame(_unit(sjc - elb), elb, m(f"{s}UPA"))
                else:
                    frame = None
                if axis is not None and frame is not None:
                    e1, e2, e3 = frame
                    calibrated = axis[0] * e1 + axis[1] * e2 + axis[2] * e3
                    finite = np.isfinite(calibrated)
                    if finite.all():
                        normal = calibrated
                    else:  # frames where only UPA is missing keep the per-frame normal
                        if normal is None:
                            normal = _elbow_frame(sjc, elb, wri, None)[1]
                        normal = np.where(finite, calibrated, normal)
                elif normal is None:
                    normal = _elbow_frame(sjc, elb, wri, None)[1]
                delta = (params["elbow_width"] / 2.0 + radius) * mm
                out[f"{s}Elbow"] = _chord3(elb - side * normal, sjc, elb, delta)
            if ok[f"{s}Hand"]:
                # palmar: perpendicular to the wrist bar and to the forearm; the chord plane
                # holds WJC, FIN and a point dorsal of WJC
                palmar = side * _unit(_cross(elb - wri, m(f"{s}WRA") - m(f"{s}WRB")))
                delta = (params["hand_thickness"] / 2.0 + radius) * mm
                out[f"{s}Hand"] = _chord3(wri - palmar, wri, m(f"{s}FIN"), delta)
            if ok[f"{s}Toe"]:
                out[f"{s}Toe"] = m(f"{s}TOE")

        if ok["Pelvis"]:
            hips = self._hips(m)
            out["Pelvis"] = (hips["R"] + hips["L"]) / 2.0
            for s in "RL":
                out[f"{s}Hip"] = hips[s]
                if ok[f"{s}Knee"]:
                    delta = (params["knee_width"] / 2.0 + radius) * mm
                    kjc = _chord3(m(f"{s}THI"), hips[s], m(f"{s}KNE"), delta)
                    out[f"{s}Knee"] = kjc
                    if ok[f"{s}Ankle"]:
                        delta = (params["ankle_width"] / 2.0 + radius) * mm
                        out[f"{s}Ankle"] = _chord3(m(f"{s}TIB"), kjc, m(f"{s}ANK"), delta)
        return out


def _elbow_frame(
    sjc: np.ndarray, elb: np.ndarray, wri: np.ndarray, upa: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """The arm plane's normal (raw and unit) and, with UPA, the upper-arm frame (e1, e2, e3).

    The normal of the plane (SJC, ELB, WRI) is the elbow flexion axis, frame by frame;
    ``|raw|`` is the sine of the elbow angle. With the upper-arm marker UPA,
    :meth:`_PigRules.calibrate` averages the unit normal in the upper-arm frame
    (SJC, ELB, UPA) over the trial, each frame weighted by sin² of its elbow angle
    (:func:`_mean_axis`), and :meth:`_PigRules.joints` carries that axis back to every
    frame: nearly straight arms, whose plane is undefined, borrow the axis of the flexed
    frames. Frames where UPA alone is missing keep their own normal.
    """
    e1 = _unit(sjc - elb)
    raw = _cross(e1, _unit(wri - elb))  # |raw| = sin(elbow angle)
    normal = _unit(raw)
    if upa is None:
        return raw, normal, None
    return raw, normal, _upper_arm_frame(e1, elb, upa)


def _upper_arm_frame(
    e1: np.ndarray, elb: np.ndarray, upa: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The upper-arm frame (e1, e2, e3) of :func:`_elbow_frame`, from ``e1`` (ELB to SJC, unit)."""
    e2 = _unit(_reject(upa - elb, e1))
    return e1, e2, _cross(e1, e2)


def _mean_axis(local: np.ndarray, weight: np.ndarray) -> np.ndarray | None:
    """Unit weighted sum of the per-frame axes ``local`` (frames, 3); None when undefined."""
    good = np.isfinite(weight) & np.isfinite(local).all(axis=-1)
    axis = np.sum(local[good] * weight[good, None], axis=0)
    size = float(np.linalg.norm(axis))
    if not size > 0:
        return None
    return axis / size


def _trial_median(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else float("nan")


def _getter(block: np.ndarray, resolve: _Resolver) -> _Getter:
    """Marker name → its (3, n) positions in ``block`` (frames, markers, 3), copied once."""
    cache: dict[int, np.ndarray] = {}

    def m(name: str) -> np.ndarray:
        index = resolve(name)
        assert index is not None  # guarded by the requirement check
        if index not in cache:
            cache[index] = np.ascontiguousarray(block[:, index, :].T)
        return cache[index]

    return m


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Frame-wise dot product of (3, n) vectors: ``(a0 b0 + a1 b1) + a2 b2``.

    The three products in one call, then summed in that order (the values of
    ``a[0] * b[0] + a[1] * b[1] + a[2] * b[2]``, in 3 numpy calls instead of 5).
    """
    products = a * b
    out = products[0] + products[1]
    out += products[2]
    return out


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(v, v))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / _norm(v)


def _reject(v: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """Component of ``v`` perpendicular to the unit vector ``unit`` (frame by frame)."""
    return v - _dot(v, unit) * unit


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Frame-wise cross product of (3, n) vectors of one shape (the operations of ``np.cross``)."""
    assert a.shape == b.shape
    out = np.empty(a.shape, dtype=np.result_type(a, b))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):  # out_i = a_j b_k - a_k b_j
        np.multiply(a[j], b[k], out=out[i])
        out[i] -= a[k] * b[j]
    return out


def _chord3(plane: np.ndarray, joint: np.ndarray, marker: np.ndarray, delta: float) -> np.ndarray:
    """:func:`_chord` on (3, n) vectors.

    ``marker + delta (cos u + sin v)`` with ``v = -unit(reject(plane - marker, u))``,
    computed in place in two arrays (the same operations, in the same order, so the same
    values: ``x + s (-w) = x - s w`` exactly).
    """
    u = joint - marker
    length = _norm(u)
    u /= length
    w = plane - marker
    w -= _dot(w, u) * u
    w /= _norm(w)  # the unit vector towards plane: v = -w
    cos = delta / length
    sin = cos * cos
    np.subtract(1.0, sin, out=sin)
    np.sqrt(sin, out=sin)  # NaN when cos > 1
    u *= cos
    w *= sin
    u -= w
    u *= delta
    u += marker
    return u


def _chord(plane: np.ndarray, joint: np.ndarray, marker: np.ndarray, delta: float) -> np.ndarray:
    """PiG chord function: the point at ``delta`` from ``marker``, seeing ``joint`` at 90°.

    In the plane of ``plane``, ``joint`` and ``marker``, on the side of the line
    ``joint``–``marker`` opposite ``plane``. Frames where the geometry is impossible
    (``delta`` longer than ``|joint - marker|``) or degenerate give NaN. Arguments are
    (frames, 3) arrays.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        return _chord3(plane.T, joint.T, marker.T, delta).T


# --------------------------------------------------------------------------------------
# Shared helpers
# --------------------------------------------------------------------------------------

#: Frames computed at once: no temporary as long as the recording is made, and few enough
#: numpy calls that their fixed cost is small: on the 10-min dancer (cpu time) 8192 took
#: 0.13 s, 4096 0.14 s, 2048 0.16-0.17 s (the calls), 256 0.42 s, and one block of all
#: frames 0.21 s (its arrays leave the cache). A block holds its markers and joints
#: (about 170 values a frame): 8192 took segment's peak on a 2-min recording to 1.5x the
#: positions (tests/test_pipeline.py asks < 1.5x), 4096 to 1.3x, 2048 1.0x.
_BLOCK_FRAMES = 4096

#: Recordings of at most this many values per (3, n) array (4.6 min at 120 Hz) keep the
#: elbow frames that the Plug-in Gait calibration computes for every frame (4 such arrays
#: per arm), so that the joints pass reads them instead of computing them again; longer
#: ones compute them twice (at 10 min keeping them saved nothing: writing and reading
#: them back cost what computing them does), their working memory staying a few blocks.
_KEPT_ELBOW_VALUES = 100_000


def _frame_blocks(ds: xr.Dataset) -> Iterator[tuple[slice, np.ndarray]]:
    """``(frames, positions[frames])`` in memory, in blocks of at most ``_BLOCK_FRAMES``.

    A dask-backed ``position`` is computed one time chunk at a time, and each chunk is
    checked for ±inf (which :func:`validate_positions` cannot see without computing it).
    """
    position = ds["position"]
    chunks = (position.sizes["time"],)
    if is_dask(position):
        chunks = position.data.chunks[0]
    start = 0
    for size in chunks:
        if is_dask(position):
            values = np.asarray(position.data[start : start + size])
            raise_if_inf(ds, values, time=slice(start, start + size))
        else:
            values = np.asarray(position.data)[start : start + size]
        for t0 in range(0, size, _BLOCK_FRAMES):
            t1 = min(size, t0 + _BLOCK_FRAMES)
            yield slice(start + t0, start + t1), values[t0:t1]
        start += size


def _nan_for_non_finite(block: np.ndarray) -> None:
    """Set the non-finite values of ``block`` (a slice of the output) to NaN, in place."""
    bad = ~np.isfinite(block)
    if bad.any():
        block[bad] = np.nan


def _report(
    ds: xr.Dataset, model: str, skipped: list[tuple[str, list[str]]], computed: list[str]
) -> None:
    if not computed:
        missing = sorted({mk for _, ms in skipped for mk in ms})
        raise MissingMarkersError(
            missing,
            needed_for=f"any joint of the {model!r} joint model",
            source=str(ds.attrs.get("source") or ""),
        )
    if skipped and not _SKIPPED_UNREPORTED.get():
        listed = "; ".join(f"{joint} (missing {', '.join(ms)})" for joint, ms in skipped)
        warnings.warn(
            f"{_where(ds)}{model}: skipped {len(skipped)} joint(s): {listed}",
            KinelabWarning,
            stacklevel=5,
        )


def _result(
    ds: xr.Dataset,
    names: list[str],
    data: np.ndarray,
    model_name: str,
    edges: Sequence[tuple[str, str]],
    extra: dict[str, Any],
) -> xr.Dataset:
    """The joints dataset around ``data`` (time, joint, 3), float64, NaN for non-finite."""
    attrs = {k: v for k, v in ds.attrs.items() if k not in ("joint_markers", "joint_measurements")}
    attrs.update(
        kind="joints",
        joint_model=model_name,
        skeleton_edges=Skeleton(edges).to_attr(),
        **extra,
    )
    return derived_positions(ds, data, names, attrs=attrs)

"""Marker-set recognition: which body landmark each label names, and the joints they give.

Real recordings use many marker sets: Plug-in Gait, the CMU/Vicon 41-marker set, the MoCap
Toolbox dance set, descriptive names (``Elbow-L``, ``LeftElbow``, ``l_elbow``), ISB/CAST
anatomical landmarks (``FLE``, ``TAM``, ``RSP``...), clusters (``RSHO1..4``) and BVH joint
names. :func:`recognise` reads the labels alone, with the alias table shipped in
``kinelab/joint_centres/models/aliases.json`` (data, not code: add a set there), and returns a
:class:`Recognition` saying which landmark each label is, which joints they give (by which
rule) and why the other joint models do not fit. ``kinelab.joint_centres(ds, model="auto")``
uses it when neither Plug-in Gait nor a shipped mapping matches the labels exactly.

How a label is read
-------------------
1. A ``Subject:`` prefix is dropped; so is a prefix common to the labels (a one-letter or a
   ``group_`` prefix) when the label is recognised only without it.
2. Trailing digits mark a cluster marker (``RSHO1`` .. ``RSHO4``): the cluster's centroid
   stands for its landmark.
3. The side is a prefix or a suffix, with or without a separator (``LKNE``, ``Knee_L``,
   ``Elbow-R``, ``LeftElbow``, ``l_elbow``, ``R.Elbow``, ``ArmL``, French ``ELD``/``ELG``).
4. The rest, lower-cased without separators, is looked up in the alias table; the
   canonical landmark names are Plug-in Gait's (``LKNE``, ``RWRA``, ``CLAV``...).

The joints
----------
The landmarks become virtual Plug-in Gait markers (a cluster's centroid for a cluster).
Every joint the Plug-in Gait rules can compute from them is computed by those rules
(:func:`kinelab.joint_centres`, ``model="plug-in-gait"``: so the CMU 41-marker set, whose
``LFWT``/``LBWT``/``LSHN`` are Plug-in Gait's ``LASI``/``LPSI``/``LTIB``, gets hips, knees and
ankles); each other joint is the mean of the first complete alternative of its rule in the
table's ``"joints"`` (e.g. the elbow: mid-epicondyles ``HLE``+``HME``, else the lateral
marker). A joint whose markers are exactly those of an earlier joint is left out. The
skeleton is Plug-in Gait's, bridged over absent joints. BVH joints are taken as they are
(the table's ``"bvh"`` names; no rule moves them).
"""

from __future__ import annotations

import functools
import json
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import KinelabError, KinelabWarning, MissingMarkersError
from kinelab.joint_centres import (
    _SKIPPED_UNREPORTED,
    PIG_EDGES,
    joint_centres,
    joint_models,
    skipped_joints_unreported,
)
from kinelab.model.positions import derived_positions, make_positions
from kinelab.model.skeleton import bridge_edges

__all__ = ["recognise", "Recognition", "LabelMatch", "aliases", "describe_recognition"]

#: Joints in output order (Plug-in Gait's order).
JOINT_ORDER: tuple[str, ...] = tuple(
    dict.fromkeys(["Head", "Neck", "Thorax", "Pelvis", *(j for edge in PIG_EDGES for j in edge)])
)

#: Fewest joints for a recognised marker set to be used by ``model="auto"``.
MIN_JOINTS = 3

_SEPARATORS = " _-.:"

#: Joints whose lateral and medial markers (epicondyles, malleoli) give a better centre,
#: their midpoint, than the Plug-in Gait chord from the lateral marker alone.
_PAIRED = ("Elbow", "Knee", "Ankle")


def _norm(text: str) -> str:
    """Lower case, letters and digits only (``"Head_F"`` → ``"headf"``)."""
    return re.sub(r"[^0-9a-z]", "", text.lower())


@dataclass(frozen=True)
class _Table:
    central: dict[str, tuple[str, str]]  # normalised name → (landmark, set)
    sided: dict[str, tuple[str, str]]  # normalised base → (landmark, set)
    prefixes: tuple[tuple[str, str], ...]  # (normalised side word, "L"/"R"), longest first
    suffixes: tuple[tuple[str, str], ...]
    joints: tuple[tuple[str, tuple[tuple[str, ...], ...]], ...]  # template → alternatives
    bvh: tuple[tuple[str, tuple[str, ...]], ...]  # template → normalised names
    non_body: tuple[str, ...]
    extends: dict[str, str]


@functools.lru_cache(maxsize=1)
def _table() -> _Table:
    text = (resources.files("kinelab.joint_centres") / "models" / "aliases.json").read_text("utf-8")
    spec = json.loads(text)
    central: dict[str, tuple[str, str]] = {}
    sided: dict[str, tuple[str, str]] = {}
    for landmark, entry in spec["landmarks"].items():
        target = sided if entry["sided"] else central
        for set_name, names in entry["names"].items():
            for name in [landmark, *names]:
                target.setdefault(_norm(name), (landmark, set_name))
    prefixes = sorted(
        ((_norm(w), s) for s, e in spec["sides"].items() for w in e["prefixes"]),
        key=lambda p: -len(p[0]),
    )
    suffixes = sorted(
        ((_norm(w), s) for s, e in spec["sides"].items() for w in e["suffixes"]),
        key=lambda p: -len(p[0]),
    )
    joints = tuple((j, tuple(tuple(a) for a in alts)) for j, alts in spec["joints"].items())
    bvh = tuple((j, tuple(_norm(n) for n in names)) for j, names in spec["bvh"]["joints"].items())
    words = tuple(_norm(w) for w in spec["non_body"]["words"])
    extends = {"cmu-41": "plug-in-gait"}
    return _Table(central, sided, tuple(prefixes), tuple(suffixes), joints, bvh, words, extends)


def aliases() -> dict[str, Any]:
    """The shipped alias table (a copy of ``kinelab/joint_centres/models/aliases.json``).

    Returns
    -------
    dict
        ``"sides"``, ``"landmarks"`` (canonical landmark → ``{"sided", "names": {set:
        [alias, ...]}}``), ``"joints"`` (joint → alternatives), ``"bvh"`` and ``"non_body"``.

    Examples
    --------
    >>> table = aliases()
    >>> "FLE" in table["landmarks"]["KNE"]["names"]["isb-cast"]
    True
    """
    text = (resources.files("kinelab.joint_centres") / "models" / "aliases.json").read_text("utf-8")
    return json.loads(text)


def _splits(text: str) -> list[tuple[str | None, str]]:
    """Every reading of ``text`` as (side, normalised rest): none, a side prefix, a suffix."""
    table = _table()
    out: list[tuple[str | None, str]] = [(None, _norm(text))]
    lowered = text.lower()
    for word, side in table.prefixes:
        if lowered.startswith(word) and len(text) > len(word):
            out.append((side, _norm(text[len(word) :])))
    for word, side in table.suffixes:
        if lowered.endswith(word) and len(text) > len(word):
            out.append((side, _norm(text[: len(text) - len(word)])))
    return [(s, r) for s, r in out if r]


@dataclass(frozen=True)
class LabelMatch:
    """One recognised label.

    Attributes
    ----------
    label : str
        The label as in the data.
    side : str or None
        ``"L"``, ``"R"`` or None for a central landmark.
    landmark : str
        Canonical landmark (Plug-in Gait base name, e.g. ``"KNE"``, ``"CLAV"``).
    marker_set : str
        The set whose alias matched (``"plug-in-gait"``, ``"isb-cast"``, ...).
    cluster : bool
        True when the label is a numbered cluster marker (``RSHO2``).
    """

    label: str
    side: str | None
    landmark: str
    marker_set: str
    cluster: bool = False

    @property
    def canonical(self) -> str:
        """The virtual Plug-in Gait marker name (``"LKNE"``, ``"CLAV"``)."""
        return f"{self.side or ''}{self.landmark}"


def _read(text: str) -> tuple[str | None, str, str, bool] | None:
    """(side, landmark, set, cluster) of one label without prefix, or None."""
    table = _table()
    candidates = [(text, False)]
    stem = text.rstrip("0123456789").rstrip(_SEPARATORS)
    if stem and stem != text:
        candidates.append((stem, True))
    for candidate, cluster in candidates:
        for side, rest in _splits(candidate):
            if side is None and rest in table.central:
                return (None, *table.central[rest], cluster)
            if side is not None and rest in table.sided:
                return (side, *table.sided[rest], cluster)
    return None


def _strip_subject(label: str) -> str:
    return label.rsplit(":", 1)[1] if ":" in label else label


def _prefixes(texts: Sequence[str]) -> list[str]:
    """Prefixes worth trying: the labels' common prefix (and its heads) and group prefixes."""
    found: dict[str, None] = {}
    if len(texts) > 1:
        common = texts[0]
        for t in texts[1:]:
            while not t.startswith(common):
                common = common[:-1]
        for k in range(len(common), 0, -1):
            found.setdefault(common[:k], None)
    counts: dict[str, int] = {}
    for t in texts:
        for i, ch in enumerate(t[:4]):  # short group prefixes only ("p_", "S1_")
            if ch in _SEPARATORS and 0 < i < len(t) - 1:
                counts[t[: i + 1]] = counts.get(t[: i + 1], 0) + 1
                break
    for prefix, n in sorted(counts.items(), key=lambda kv: (-len(kv[0]), kv[0])):
        if n >= 2:
            found.setdefault(prefix, None)
    firsts: dict[str, int] = {}
    for t in texts:  # a one-letter prefix most labels share, though not all (props added)
        if len(t) > 2:
            firsts[t[0]] = firsts.get(t[0], 0) + 1
    for first, n in firsts.items():
        if n >= 3 and n >= 0.3 * len(texts):
            found.setdefault(first, None)
    return sorted(found, key=len)  # shortest first: "X" before "XR_" keeps the side


@dataclass(frozen=True)
class Recognition:
    """What :func:`recognise` found in a set of labels.

    Attributes
    ----------
    model : str
        The joint model ``"auto"`` uses: ``"plug-in-gait"``, a shipped mapping's name, a
        recognised marker set (``"cmu-41"``, ``"isb-cast"``, ``"descriptive"``,
        ``"clusters"``, ``"mocaptoolbox-28"``, ``"bvh"``...), or ``"markers"``.
    marker_set : str
        The marker set most labels come from (``""`` when none).
    joints : dict
        Joint → the data labels it is computed from (empty for the ``"markers"`` model).
    rules : dict
        Joint → ``"plug-in-gait"`` (the Plug-in Gait rule) or ``"mean"``.
    matches : tuple of LabelMatch
        Every recognised label.
    unknown : tuple of str
        Labels no alias matches.
    empty : tuple of str
        Labels without a single sample (left out).
    stripped : dict
        Label → the prefix stripped to recognise it.
    reasons : dict
        Other model → why it was not chosen (one line each).
    """

    model: str
    marker_set: str
    joints: dict[str, list[str]]
    rules: dict[str, str]
    matches: tuple[LabelMatch, ...]
    unknown: tuple[str, ...]
    empty: tuple[str, ...] = ()
    stripped: dict[str, str] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)

    @property
    def unused(self) -> list[str]:
        """Recognised labels that no joint uses."""
        used = {label for labels in self.joints.values() for label in labels}
        return [m.label for m in self.matches if m.label not in used]

    def virtual_markers(self) -> dict[str, list[str]]:
        """Virtual Plug-in Gait marker → the data labels averaged into it."""
        out: dict[str, list[str]] = {}
        for m in self.matches:
            out.setdefault(m.canonical, []).append(m.label)
        return out


def recognise(ds_or_labels: xr.Dataset | Sequence[str], /) -> Recognition:
    """Recognise the marker set of a recording from its labels.

    Parameters
    ----------
    ds_or_labels : xarray.Dataset or sequence of str
        A position dataset (labels without any sample are left out; BVH and joint
        datasets are matched against BVH joint names) or the labels alone.

    Returns
    -------
    Recognition
        The model ``joint_centres(ds, model="auto")`` uses, the joints with their
        markers, the labels recognised and unknown, and why other models do not fit.

    Examples
    --------
    >>> rec = recognise(["LFWT", "RFWT", "LBWT", "RBWT", "LKNE", "LTHI", "LSHN", "LANK"])
    >>> rec.model, rec.joints["LKnee"]
    ('cmu-41', ['LFWT', 'RFWT', 'LBWT', 'RBWT', 'LTHI', 'LKNE'])
    >>> isb = recognise(["pR_FLE", "pR_FME", "pR_FAL", "pR_TAM", "pR_HLE", "pR_HME"])
    >>> isb.model, isb.joints["RKnee"], isb.stripped["pR_FLE"]
    ('isb-cast', ['pR_FLE', 'pR_FME'], 'p')
    >>> recognise(["Elbow-R", "Wrist-R", "Shoulder-R"]).rules["RElbow"]
    'mean'
    """
    if isinstance(ds_or_labels, xr.Dataset):
        ds = ds_or_labels
        labels = [str(m) for m in ds["marker"].values]
        empty = _empty_labels(ds)
        joints_data = _is_joint_data(ds)
    else:
        labels = [str(m) for m in ds_or_labels]
        empty, joints_data = [], False
    # a pure function of the labels (and of whether skipped joints are reported, which
    # words the reasons): computed once per label set, each caller given its own copy
    found = _recognise_labels(tuple(labels), tuple(empty), joints_data, _SKIPPED_UNREPORTED.get())
    return replace(
        found,
        joints={joint: list(names) for joint, names in found.joints.items()},
        rules=dict(found.rules),
        stripped=dict(found.stripped),
        reasons=dict(found.reasons),
    )


@functools.lru_cache(maxsize=64)
def _recognise_labels(
    labels: tuple[str, ...], empty: tuple[str, ...], joints_data: bool, unreported: bool
) -> Recognition:
    """:func:`recognise` of labels (``unreported``: only part of the cache key)."""
    present = [label for label in labels if label not in set(empty)]
    if joints_data:
        return _recognise_bvh(present, list(empty))
    matches, unknown, stripped = _match(present)
    return _choose(list(labels), present, matches, unknown, stripped, list(empty))


def _is_joint_data(ds: xr.Dataset) -> bool:
    return ds.attrs.get("kind") == "joints" or str(ds.attrs.get("format", "")).lower() == "bvh"


def _empty_labels(ds: xr.Dataset) -> list[str]:
    position = ds["position"]
    if not isinstance(position.data, np.ndarray):  # dask: never computed just to look
        return []
    has_data = np.isfinite(position.values).any(axis=(0, 2))
    return [str(m) for m, ok in zip(ds["marker"].values, has_data, strict=True) if not ok]


def _match(labels: Sequence[str]) -> tuple[list[LabelMatch], list[str], dict[str, str]]:
    texts = [_strip_subject(label) for label in labels]
    prefixes = _prefixes(texts)
    matches, unknown, stripped = [], [], {}
    for label, text in zip(labels, texts, strict=True):
        found = _read(text)
        used = ""
        if found is None:
            for prefix in prefixes:
                if text.startswith(prefix) and len(text) > len(prefix):
                    found = _read(text[len(prefix) :])
                    if found is not None:
                        used = prefix
                        break
        if found is None:
            unknown.append(label)
            continue
        side, landmark, set_name, cluster = found
        matches.append(LabelMatch(label, side, landmark, set_name, cluster))
        if used or text != label:
            stripped[label] = label[: len(label) - len(text)] + used
    return matches, unknown, stripped


def _marker_set(matches: Sequence[LabelMatch]) -> str:
    table = _table()
    hits: dict[str, int] = {}
    for m in matches:
        name = "clusters" if m.cluster and m.marker_set == "plug-in-gait" else m.marker_set
        hits[name] = hits.get(name, 0) + 1
    if not hits:
        return ""
    score = dict(hits)
    for child, parent in table.extends.items():
        if child in score:
            score[child] += hits.get(parent, 0)
    return max(score, key=lambda s: (score[s], -list(hits).index(s)))


def _choose(
    labels: Sequence[str],
    present: Sequence[str],
    matches: list[LabelMatch],
    unknown: list[str],
    stripped: dict[str, str],
    empty: Sequence[str],
) -> Recognition:
    reasons: dict[str, str] = {}
    probe = _probe(present)
    pig = _try_model(probe, "plug-in-gait")
    if pig[0] is not None and not pig[1]:
        joints = _joint_sources(pig[0])
        rules = {j: "plug-in-gait" for j in joints}
        return Recognition(
            "plug-in-gait", "plug-in-gait", joints, rules, tuple(matches), tuple(unknown),
            tuple(empty), stripped, _other_reasons(probe, "plug-in-gait"),
        )  # fmt: skip
    reasons["plug-in-gait"] = pig[1] or "no joint"
    shipped = []
    for name in joint_models():
        if name in ("markers", "plug-in-gait"):
            continue
        out, why = _try_model(probe, name)
        if out is not None and not why:
            shipped.append((out.sizes["marker"], name, out))
        else:
            reasons[name] = why
    if shipped:
        n, name, out = max(shipped, key=lambda c: (c[0], c[1]))
        joints = _joint_sources(out)
        return Recognition(
            name, name, joints, {j: "mean" for j in joints}, tuple(matches), tuple(unknown),
            tuple(empty), stripped, {k: v for k, v in reasons.items() if k != name},
        )  # fmt: skip
    set_name = _marker_set(matches)
    joints, rules = _landmark_joints(matches)
    if len(joints) >= MIN_JOINTS:
        return Recognition(
            set_name, set_name, joints, rules, tuple(matches), tuple(unknown),
            tuple(empty), stripped, reasons,
        )  # fmt: skip
    if set_name:
        reasons[set_name] = f"only {len(joints)} joint(s) from the recognised landmarks"
    else:
        reasons["recognised landmarks"] = "no label names a body landmark"
    return Recognition(
        "markers", set_name, {}, {}, tuple(matches), tuple(unknown), tuple(empty), stripped,
        reasons,
    )  # fmt: skip


def _probe(labels: Sequence[str]) -> xr.Dataset:
    """Two frames of zeros under ``labels``: models are tried on the labels alone."""
    return make_positions(np.zeros((2, len(labels), 3)), list(labels), 100.0)


def _try_model(probe: xr.Dataset, name: str) -> tuple[xr.Dataset | None, str]:
    """(joints or None, why not complete: "" when every joint was computed)."""
    if probe.sizes["marker"] == 0:
        return None, "no markers"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = joint_centres(probe, model=name)
        except MissingMarkersError as exc:
            return None, str(exc)
        except KinelabError as exc:  # pragma: no cover - shipped models always load
            return None, str(exc)
    why = "; ".join(str(w.message) for w in caught if issubclass(w.category, KinelabWarning))
    return out, why


def _other_reasons(probe: xr.Dataset, chosen: str) -> dict[str, str]:
    out = {}
    for name in joint_models():
        if name in ("markers", chosen):
            continue
        result, why = _try_model(probe, name)
        out[name] = why or "matches too (fewer joints)"
    return out


def _joint_sources(joints: xr.Dataset) -> dict[str, list[str]]:
    out = {}
    for item in np.atleast_1d(joints.attrs.get("joint_markers", [])):
        name, _, markers = str(item).partition("=")
        out[name] = [m for m in markers.split("+") if m]
    return out


def _landmark_joints(
    matches: Sequence[LabelMatch],
) -> tuple[dict[str, list[str]], dict[str, str]]:
    """Joint → labels and joint → rule, for the recognised landmarks (labels only)."""
    virtual: dict[str, list[str]] = {}
    for m in matches:
        virtual.setdefault(m.canonical, []).append(m.label)
    pig_joints: dict[str, list[str]] = {}
    if virtual:
        out, _ = _try_model(_probe(list(virtual)), "plug-in-gait")
        if out is not None:
            pig_joints = _joint_sources(out)
    joints: dict[str, list[str]] = {}
    rules: dict[str, str] = {}
    seen: list[set[str]] = []
    for joint, alternatives in _expanded_rules():
        best = alternatives[0] if alternatives else ()
        both_sides = len(best) == 2 and joint[1:] in _PAIRED and all(v in virtual for v in best)
        if joint in pig_joints and not both_sides:
            names = pig_joints[joint]
            rule = "plug-in-gait"
        else:
            names = next((list(a) for a in alternatives if all(v in virtual for v in a)), [])
            rule = "mean"
            if not names or set(names) in seen:
                continue
        seen.append(set(names))
        joints[joint] = [label for v in names for label in virtual[v]]
        rules[joint] = rule
    order = {j: i for i, j in enumerate(JOINT_ORDER)}
    ordered = sorted(joints, key=lambda j: order.get(j, len(order)))
    return {j: joints[j] for j in ordered}, {j: rules[j] for j in ordered}


def _expanded_rules() -> list[tuple[str, tuple[tuple[str, ...], ...]]]:
    out = []
    for template, alternatives in _table().joints:
        sides = "RL" if "{s}" in template else ""
        for side in sides or [""]:
            alts = tuple(tuple(v.replace("{s}", side) for v in a) for a in alternatives)
            out.append((template.replace("{s}", side), alts))
    order = {j: i for i, j in enumerate(JOINT_ORDER)}
    return sorted(out, key=lambda item: order.get(item[0], len(order)))


def _recognise_bvh(labels: Sequence[str], empty: Sequence[str]) -> Recognition:
    readings = {label: _splits(_strip_subject(label)) for label in labels}
    joints: dict[str, list[str]] = {}
    taken: set[str] = set()
    for template, names in _table().bvh:
        for side in "RL" if "{s}" in template else [None]:
            joint = template.replace("{s}", side or "")
            for name in names:
                hit = next(
                    (
                        label
                        for label in labels
                        if label not in taken and (side, name) in readings[label]
                    ),
                    None,
                )
                if hit is not None:
                    joints[joint] = [hit]
                    taken.add(hit)
                    break
    order = {j: i for i, j in enumerate(JOINT_ORDER)}
    joints = {j: joints[j] for j in sorted(joints, key=lambda j: order[j])}
    matches = tuple(LabelMatch(ls[0], None, j, "bvh") for j, ls in joints.items())
    unknown = tuple(label for label in labels if label not in taken)
    if len(joints) >= MIN_JOINTS:
        return Recognition("bvh", "bvh", joints, {j: "as is" for j in joints}, matches, unknown,
                           tuple(empty))  # fmt: skip
    reasons = {"bvh": f"only {len(joints)} BVH joint name(s) recognised"}
    return Recognition("markers", "", {}, {}, matches, unknown, tuple(empty), {}, reasons)


# --------------------------------------------------------------------------------------
# Computing the joints of a recognition
# --------------------------------------------------------------------------------------


def recognised_joint_centres(ds: xr.Dataset, recognition: Recognition, /) -> xr.Dataset:
    """The joint centres of ``ds`` under a recognised marker set (see the module notes).

    Parameters
    ----------
    ds : xarray.Dataset
        The position dataset ``recognition`` was made from.
    recognition : Recognition
        The output of :func:`recognise` (``model`` a recognised set or ``"bvh"``).

    Returns
    -------
    xarray.Dataset
        As :func:`kinelab.joint_centres`: joints in Plug-in Gait's order, ``attrs``
        ``joint_model`` (the marker set's name), ``skeleton_edges`` (Plug-in Gait's,
        bridged), ``joint_markers`` (the data labels) and ``joint_rules``.
    """
    if not recognition.joints:
        raise KinelabError(f"no joints recognised in {ds.attrs.get('source') or 'the data'}")
    labels = [str(m) for m in ds["marker"].values]
    index = {label: i for i, label in enumerate(labels)}
    values = np.asarray(ds["position"].values)
    # a dataset holding some of the markers (a chunk of joints) gives the joints they make
    virtual = {
        name: group
        for name, group in recognition.virtual_markers().items()
        if all(g in index for g in group)
    }
    canonical = {label: name for name, group in virtual.items() for label in group}
    points = {name: _virtual_point(values, [index[g] for g in group], group)
              for name, group in virtual.items()}  # fmt: skip
    parts: dict[str, np.ndarray] = {}
    measurements: list[str] = []
    pig_names = [j for j, r in recognition.rules.items() if r == "plug-in-gait"]
    if pig_names:
        names = list(points)
        data = np.stack([points[n] for n in names], axis=1)
        vds = make_positions(data, names, float(ds.attrs["rate"]), units=str(ds.attrs["units"]))
        with skipped_joints_unreported():  # thread-safe, unlike catch_warnings
            try:
                pig = joint_centres(vds, model="plug-in-gait")
            except MissingMarkersError:  # a chunk of joints without a Plug-in Gait one
                pig = None
        if pig is not None:
            measurements = [str(x) for x in np.atleast_1d(pig.attrs["joint_measurements"])]
            for j, name in enumerate(str(m) for m in pig["marker"].values):
                if name in pig_names:
                    parts[name] = pig["position"].values[:, j, :]
    for joint, rule in recognition.rules.items():
        if rule != "plug-in-gait" and all(g in canonical for g in recognition.joints[joint]):
            used = list(dict.fromkeys(canonical[label] for label in recognition.joints[joint]))
            parts[joint] = np.mean([points[v] for v in used], axis=0)
    if not parts:
        raise MissingMarkersError(
            sorted({g for gs in recognition.joints.values() for g in gs} - set(index)),
            needed_for=f"any joint of the {recognition.model!r} marker set",
            source=str(ds.attrs.get("source") or ""),
        )
    names = [j for j in recognition.joints if j in parts]
    data = np.stack([parts[j] for j in names], axis=1).astype(float)
    data[~np.isfinite(data)] = np.nan
    attrs = {k: v for k, v in ds.attrs.items() if k not in ("joint_markers", "joint_measurements")}
    attrs.update(
        kind="joints",
        joint_model=recognition.model,
        skeleton_edges=[f"{p}>{c}" for p, c in bridge_edges(PIG_EDGES, set(names))],
        joint_markers=[f"{j}={'+'.join(recognition.joints[j])}" for j in names],
        joint_rules=[f"{j}={recognition.rules[j]}" for j in names],
    )
    if measurements:
        attrs["joint_measurements"] = measurements
    return derived_positions(ds, data, names, attrs=attrs)


def _virtual_point(values: np.ndarray, columns: list[int], labels: list[str]) -> np.ndarray:
    """One landmark's (time, 3) track from its labels.

    One label: itself. Pieces of one marker that the reader renamed (``TEMPG``,
    ``TEMPG_2`` ...): the samples present, averaged. A cluster (``RSHO1`` .. ``RSHO4``): its
    centroid, NaN in a frame where one of them is missing (a partial centroid would jump).
    """
    if len(columns) == 1:
        return values[:, columns[0], :]
    block = values[:, columns, :]
    if len({re.sub(r"_\d+$", "", label) for label in labels}) == 1:
        present = np.isfinite(block)
        total = np.where(present, block, 0.0).sum(axis=1)
        count = present.sum(axis=1)
        out = np.full(total.shape, np.nan)
        np.divide(total, count, out=out, where=count > 0)  # frames with no piece: NaN
        return out
    return block.mean(axis=1)


# --------------------------------------------------------------------------------------
# The report of `kinelab info`
# --------------------------------------------------------------------------------------


def describe_recognition(ds: xr.Dataset, /) -> str:
    """What ``kinelab info`` prints about the joint model: which matched, how, why not others.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset.

    Returns
    -------
    str
        Several lines: the model, each joint with its markers and rule, the labels
        recognised but unused, unknown and empty, and one line per other model.

    Examples
    --------
    >>> import numpy as np, kinelab
    >>> labels = ["LFWT", "RFWT", "LBWT", "RBWT", "LKNE", "LTHI", "Clap"]
    >>> ds = kinelab.make_positions(np.ones((3, 7, 3)), labels, rate=100.0)
    >>> lines = describe_recognition(ds).splitlines()
    >>> for line in lines[:6]:
    ...     print(line)
    joint model: cmu-41 (4 joints)
      Pelvis  LFWT+RFWT+LBWT+RBWT  (plug-in-gait)
      RHip    LFWT+RFWT+LBWT+RBWT  (plug-in-gait)
      LHip    LFWT+RFWT+LBWT+RBWT  (plug-in-gait)
      LKnee   LFWT+RFWT+LBWT+RBWT+LTHI+LKNE  (plug-in-gait)
    not body landmarks (unknown labels): Clap
    """
    rec = recognise(ds)
    lines = [f"joint model: {rec.model}" + (f" ({len(rec.joints)} joints)" if rec.joints else "")]
    if rec.joints:
        width = max(len(j) for j in rec.joints)
        for joint, labels in rec.joints.items():
            lines.append(f"  {joint:<{width}}  {'+'.join(labels)}  ({rec.rules.get(joint, '')})")
    if rec.stripped:
        prefixes = sorted(set(rec.stripped.values()))
        lines.append(f"prefix stripped: {', '.join(repr(p) for p in prefixes)}")
    if rec.unused:
        lines.append(f"recognised, no joint needs them: {', '.join(rec.unused)}")
    if rec.unknown:
        lines.append(f"not body landmarks (unknown labels): {', '.join(rec.unknown)}")
    if rec.empty:
        lines.append(f"empty (no sample, left out): {', '.join(rec.empty)}")
    if rec.reasons:
        lines.append("other models:")
        for name, why in rec.reasons.items():
            lines.append(f"  {name}: {' '.join(why.split())}")
    return "\n".join(lines)

"""Props and other non-body markers: found from their labels and from their motion.

Attention points live on the body's joints only, as in the paper. A recording often holds
markers that are not the body: sticks, batons, a ball, a racket, a wheelchair, a box on a
table, a probe, synchronisation and reference markers. :func:`find_props` names them, each
with its reason:

- **label**: a word of the label (``Stick1``, ``WheelchairRearR``, ``boite:avant``,
  ``Sync``) is one of the non-body words of ``kinelab/joint_centres/models/aliases.json``;
- **static**: the marker never moves more than :data:`STATIC_RANGE_MM` (a reference or a
  sync marker, an object on a table);
- **moves alone**: with body markers given, its distance to every one of them varies by more
  than :data:`RIGID_STD_MM` (standard deviation over the trial): it moves rigidly with no
  body segment.

A label that names a body landmark (:mod:`kinelab.joint_centres.markersets`) is never a prop.
``kinelab.joint_centres(ds, model="auto")`` leaves the props out of the joints, says so in
one warning and records them in ``attrs["excluded_markers"]`` (``params.json``).
``include`` patterns (``--include``) keep markers the detection would leave out;
:func:`exclude_markers` (``--exclude``) drops markers by pattern before anything else.
"""

from __future__ import annotations

import fnmatch
import re
import warnings
from collections.abc import Iterable, Sequence

import numpy as np
import xarray as xr

from kinelab.errors import KinelabError, KinelabWarning
from kinelab.model.contracts import UNITS_TO_METRES, validate_positions
from kinelab.settings import DEFAULTS

__all__ = [
    "NonBodyWarning",
    "find_props",
    "drop_props",
    "exclude_markers",
    "matches_any",
    "STATIC_RANGE_MM",
    "RIGID_STD_MM",
    "motion_frames",
    "report_props",
    "verdict_warning",
    "without_markers",
]


class NonBodyWarning(KinelabWarning):
    """Markers that are not the body (props, sync, reference) were left out of the joints."""


#: A marker whose position spans less than this on every axis over the trial is static, mm
#: (:attr:`kinelab.settings.Settings.prop_static_range`).
STATIC_RANGE_MM = DEFAULTS.prop_static_range
#: A marker is rigid with a body marker when their distance varies less than this (SD), mm.
RIGID_STD_MM = DEFAULTS.prop_rigid_std
#: Frames looked at for the motion tests (evenly spaced), at most.
_MAX_FRAMES = 2000


def motion_frames(n: int, /) -> np.ndarray:
    """The frames :func:`find_props` reads for its motion tests, of a trial of ``n`` frames.

    Evenly spaced, at most 2000; all of them for shorter trials. A subsample of a trial at
    these frames gives the same props as the trial (its own frames are all read), which is
    how the chunked path finds them without loading the trial
    (:func:`kinelab.joint_centres.functional.auto_body`).

    Parameters
    ----------
    n : int
        Frames of the trial.

    Returns
    -------
    numpy.ndarray
        Increasing frame indices.

    Examples
    --------
    >>> motion_frames(5).tolist(), len(motion_frames(100_000))
    ([0, 1, 2, 3, 4], 2000)
    """
    return np.unique(np.linspace(0, n - 1, min(n, _MAX_FRAMES)).astype(int))


def _words(label: str) -> list[str]:
    """Lower-case words of a label: separators, camelCase and digits split it."""
    spaced = re.sub(r"([a-z])([A-Z])", r"\1 \2", label)
    return [w for w in re.split(r"[^A-Za-z]+", spaced.lower()) if w]


def _non_body_word(label: str) -> str | None:
    from kinelab.joint_centres.markersets import aliases

    words = aliases()["non_body"]["words"]
    for token in _words(label):
        for word in words:
            if token == word or (len(word) >= 4 and token.startswith(word)):
                return word
    return None


def matches_any(label: str, patterns: Sequence[str], /) -> bool:
    """Whether ``label`` matches one of the shell-style ``patterns`` (case-insensitive).

    Parameters
    ----------
    label : str
        A marker label.
    patterns : sequence of str
        ``fnmatch`` patterns such as ``"Stick*"`` or ``"*:Probe?"``.

    Returns
    -------
    bool

    Examples
    --------
    >>> matches_any("Stick1", ["stick*"]), matches_any("LSHO", ["stick*"])
    (True, False)
    """
    return any(fnmatch.fnmatchcase(label.lower(), p.lower()) for p in patterns)


def exclude_markers(ds: xr.Dataset, patterns: Sequence[str], /) -> xr.Dataset:
    """Drop the markers whose labels match any of ``patterns`` (``--exclude``).

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset.
    patterns : sequence of str
        Shell-style patterns, case-insensitive (``"Stick*"``, ``"Wheelchair*"``).

    Returns
    -------
    xarray.Dataset
        ``ds`` without those markers; ``attrs["exclude"]`` records the patterns.

    Raises
    ------
    kinelab.KinelabError
        If every marker would be dropped.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> ds = make_positions(np.zeros((2, 3, 3)), ["LSHO", "Stick1", "Stick2"], 100.0)
    >>> list(exclude_markers(ds, ["stick*"])["marker"].values)
    ['LSHO']
    """
    validate_positions(ds)
    patterns = [str(p) for p in patterns]
    if not patterns:
        return ds
    labels = [str(m) for m in ds["marker"].values]
    keep = [i for i, label in enumerate(labels) if not matches_any(label, patterns)]
    if not keep:
        where = f"{ds.attrs.get('source')!r}: " if ds.attrs.get("source") else ""
        raise KinelabError(f"{where}--exclude {' '.join(patterns)} leaves no marker")
    out = ds.isel(marker=keep)
    out.attrs = dict(ds.attrs, exclude=patterns)
    return out


def find_props(
    ds: xr.Dataset,
    /,
    *,
    candidates: Sequence[str] | None = None,
    body: Sequence[str] = (),
    include: Sequence[str] = (),
    static_range: float = DEFAULTS.prop_static_range,
    rigid_std: float = DEFAULTS.prop_rigid_std,
) -> dict[str, str]:
    """The markers that are not the body, each with the reason.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset.
    candidates : sequence of str, optional
        Labels to test (default: all); a label that names a body landmark is never a prop.
    body : sequence of str, optional
        Labels known to be on the body; with them a marker that moves rigidly with none of
        them (distance SD above :data:`RIGID_STD_MM`) is a prop.
    include : sequence of str, optional
        Patterns of labels never called props (``--include``).
    static_range : float, default 5
        A marker spanning less than this on every axis is ``"static"``, mm.
    rigid_std : float, default 15
        With ``body``: a marker whose distance to every body marker has a larger standard
        deviation ``"moves alone"``, mm.

    Returns
    -------
    dict
        Label → ``"label 'WORD'"``, ``"static"`` or ``"moves alone"``, in label order.
        Dask-backed data and single frames are judged by their labels only.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> t = np.linspace(0, 2, 200)[:, None]
    >>> hand = np.c_[300 * np.sin(t), 0 * t, 1000 + 0 * t]
    >>> data = np.stack([hand, hand + [0, 50, 0], [900, 0, 0] + 0 * hand,
    ...                  np.c_[0 * t, 400 * np.cos(3 * t), 500 + 0 * t]], axis=1)
    >>> ds = make_positions(data, ["RFIN", "M2", "M3", "Stick_tip"], 100.0)
    >>> find_props(ds, body=["RFIN"])
    {'M3': 'static', 'Stick_tip': "label 'stick'"}
    """
    validate_positions(ds)
    return _find_props(
        ds,
        candidates=candidates,
        body=body,
        include=include,
        static_range=static_range,
        rigid_std=rigid_std,
    )


def _find_props(
    ds: xr.Dataset,
    *,
    candidates: Sequence[str] | None = None,
    body: Sequence[str] = (),
    include: Sequence[str] = (),
    static_range: float = DEFAULTS.prop_static_range,
    rigid_std: float = DEFAULTS.prop_rigid_std,
) -> dict[str, str]:
    """:func:`find_props` of a dataset already validated (by the caller of the joints)."""
    from kinelab.joint_centres.markersets import recognise

    for name, value in (("static_range", static_range), ("rigid_std", rigid_std)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise KinelabError(f"{name} must be a positive number of mm, got {value!r}")
    labels = [str(m) for m in ds["marker"].values]
    known = {m.label for m in recognise(list(labels)).matches}  # body landmarks: never props
    if candidates is None:
        candidates = labels
    candidates = [
        c for c in candidates if c in set(labels) and c not in known and not matches_any(c, include)
    ]
    if not candidates:
        return {}
    out: dict[str, str] = {}
    for label in candidates:
        word = _non_body_word(label)
        if word is not None:
            out[label] = f"label {word!r}"
    rest = [c for c in candidates if c not in out]
    # motion needs data: dask-backed positions (and the one-frame probe of the chunked
    # pipeline, kinelab.chunked) are judged by their labels alone
    if not rest or not isinstance(ds["position"].data, np.ndarray) or ds.sizes["time"] < 2:
        return {label: out[label] for label in labels if label in out}
    n = ds.sizes["time"]
    frames = motion_frames(n)
    mm = UNITS_TO_METRES[str(ds.attrs["units"])] * 1e3  # one data unit in mm
    index = {label: i for i, label in enumerate(labels)}
    values = np.asarray(ds["position"].values)[frames] * mm
    moving = values[:, [index[r] for r in rest], :]
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an empty marker
        span = np.nanmax(moving, axis=0) - np.nanmin(moving, axis=0) if len(frames) else None
    body_cols = [index[b] for b in body if b in index]
    if body_cols:
        ref = values[:, body_cols, :]
        dist = np.linalg.norm(moving[:, :, None, :] - ref[:, None, :, :], axis=-1)
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a pair never seen together
            spread = np.nanstd(dist, axis=0)  # (rest, body)
            closest = np.nanmin(np.where(np.isfinite(spread), spread, np.inf), axis=1)
    for k, label in enumerate(rest):
        if span is not None and np.isfinite(span[k]).all() and (span[k] < static_range).all():
            out[label] = "static"
        elif body_cols and np.isfinite(closest[k]) and closest[k] > rigid_std:
            out[label] = "moves alone"
    return {label: out[label] for label in labels if label in out}


def auto_without_props(ds: xr.Dataset, compute, /) -> xr.Dataset:
    """``compute(ds, "auto")`` with the props left out of the joints and reported.

    ``compute(ds, model)`` is the joint-centre computation. When the model chosen is
    ``"markers"``, the props (by label, or static) are dropped from ``ds`` first; otherwise
    the markers no joint uses are tested (label, static, moving with no body marker). Either
    way they are named in one :class:`NonBodyWarning` and in
    ``attrs["excluded_markers"]`` (``["label=reason", ...]``). ``attrs["include"]`` of
    ``ds`` (patterns) keeps markers out of the detection. ``ds`` must have been validated
    (:func:`kinelab.validate_positions`; its callers, the ``*_unchecked`` joint centres, are
    given validated data): it is not validated again.
    """
    include = _include(ds)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        joints = compute(ds, "auto")
    labels = [str(m) for m in ds["marker"].values]
    props: dict[str, str] = {}
    if joints.attrs.get("joint_subjects") is not None or ds.attrs.get("kind") == "joints":
        pass  # several subjects: the markers of no body were reported already; joints in
    elif joints.attrs.get("joint_model") == "markers":
        from kinelab.joint_centres import NoModelWarning

        fallback = [w for w in caught if issubclass(w.category, NoModelWarning)]
        if fallback:  # no rule fits the labels: the body inferred from the motion, if good
            from kinelab.joint_centres.functional import auto_body, inferred_joint_centres

            verdict = auto_body(ds)
            caught = [w for w in caught if w not in fallback]
            ds, props = without_markers(ds, verdict.props), verdict.props
            if verdict.accepted:
                assert verdict.body is not None
                joints = inferred_joint_centres(ds, verdict.body)
            elif props:
                joints = compute(ds, "markers")
            message = verdict_warning(ds, verdict)
            message.filename, message.lineno = fallback[0].filename, fallback[0].lineno
            caught.append(message)
        else:
            ds, props = drop_props(ds)
            if props:
                joints = compute(ds, "markers")
    else:
        used = set()
        for item in np.atleast_1d(joints.attrs.get("joint_markers", [])).tolist():
            used.update(str(item).partition("=")[2].split("+"))
        unused = [m for m in labels if m not in used]
        props = _find_props(ds, candidates=unused, body=sorted(used & set(labels)), include=include)
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    _report(ds, joints, props, stacklevel=5)
    return joints


def inferred_without_props(ds: xr.Dataset, compute, /) -> xr.Dataset:
    """``compute(ds)``, the inferred body's joint centres, with the props left out first.

    The inferred body (:mod:`kinelab.joint_centres.functional`) groups markers by their
    motion alone: a stick held in the hand joins the hand's segment (its tip becomes the
    hand's end point) and a box carried joins the body. The markers :func:`find_props`
    calls props by label or as static (``attrs["include"]`` keeps markers) are dropped
    first, then named in one :class:`NonBodyWarning` and in ``attrs["excluded_markers"]``,
    as by :func:`auto_without_props`.
    """
    ds, props = drop_props(ds)
    joints = compute(ds)
    _report(ds, joints, props, stacklevel=5)
    return joints


def without_markers(ds: xr.Dataset, labels: Iterable[str], /) -> xr.Dataset:
    """``ds`` without the markers ``labels`` (props found already); ``ds`` when none.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset.
    labels : sequence of str
        Labels to leave out.

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> ds = make_positions(np.zeros((2, 2, 3)), ["RFIN", "Sync"], 100.0)
    >>> list(without_markers(ds, ["Sync"])["marker"].values)
    ['RFIN']
    """
    gone = set(labels)
    if not gone:
        return ds
    return ds.isel(marker=[i for i, m in enumerate(ds["marker"].values) if str(m) not in gone])


def verdict_warning(ds: xr.Dataset, verdict, /) -> warnings.WarningMessage:
    """The warning ``model="auto"`` gives when no rule fits: the inferred body or markers.

    Parameters
    ----------
    ds : xarray.Dataset
        The recording (its labels and ``attrs["source"]`` are named).
    verdict : kinelab.joint_centres.functional.BodyVerdict
        From :func:`kinelab.joint_centres.functional.auto_body`.

    Returns
    -------
    warnings.WarningMessage
        Not issued yet (``warnings.warn_explicit`` issues it): a
        :class:`kinelab.KinelabWarning` when the body is used, a
        :class:`kinelab.joint_centres.NoModelWarning` saying why it is refused otherwise.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> from kinelab.joint_centres.functional import BodyVerdict
    >>> ds = make_positions(np.zeros((2, 2, 3)), ["q1", "q2"], 100.0)
    >>> message = verdict_warning(ds, BodyVerdict(None, {}, ("no body inferred",), 2))
    >>> message.category.__name__, str(message.message)[:60]
    ('NoModelWarning', 'no joint model matches these markers (q1, q2) and the body i')
    """
    from kinelab.joint_centres import NoModelWarning

    labels = [str(m) for m in ds["marker"].values]
    shown = ", ".join(labels[:6]) + (", ..." if len(labels) > 6 else "")
    source = ds.attrs.get("source") or ""
    where = f"{source!r}: " if source else ""
    if verdict.accepted:
        text = (
            f"{where}no joint model matches these markers ({shown}); using the body "
            f"inferred from the motion (experimental), {verdict.summary()[len('used: ') :]} "
            "(`kinelab info FILE` gives each joint's quality; pass model= to choose)"
        )
        category: type[Warning] = KinelabWarning
    else:
        text = (
            f"{where}no joint model matches these markers ({shown}) and the body inferred "
            f"from the motion is refused ({'; '.join(verdict.reasons)}); using the markers "
            "as joints (pass model= to choose; `kinelab info FILE` says why each model "
            "does not fit)"
        )
        category = NoModelWarning
    return warnings.WarningMessage(text, category, __file__, 0)


def report_props(ds: xr.Dataset, joints: xr.Dataset, props: dict[str, str], /) -> None:
    """Name the props left out in one :class:`NonBodyWarning` and in ``joints.attrs``.

    As ``model="auto"`` does (``attrs["excluded_markers"]``, ``["label=reason", ...]``);
    for the chunked path, which finds them apart (:mod:`kinelab.chunked`).

    Parameters
    ----------
    ds : xarray.Dataset
        The recording (its ``attrs["source"]`` is named).
    joints : xarray.Dataset
        The joint centres, whose attrs are completed in place.
    props : dict
        Label → reason (:func:`find_props`); nothing happens when empty.

    Examples
    --------
    >>> import warnings
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> ds = make_positions(np.zeros((2, 2, 3)), ["RFIN", "Sync"], 100.0)
    >>> joints = ds.sel(marker=["RFIN"])
    >>> with warnings.catch_warnings(record=True):
    ...     warnings.simplefilter("always")
    ...     report_props(ds, joints, {"Sync": "label 'sync'"})
    >>> joints.attrs["excluded_markers"]
    ["Sync=label 'sync'"]
    """
    _report(ds, joints, props, stacklevel=4)


def _include(ds: xr.Dataset) -> list[str]:
    """The ``--include`` patterns recorded in ``ds.attrs["include"]``."""
    return [str(p) for p in np.atleast_1d(ds.attrs.get("include", [])).tolist()]


def drop_props(ds: xr.Dataset, /) -> tuple[xr.Dataset, dict[str, str]]:
    """``ds`` without the markers :func:`find_props` calls props by label or as static.

    What ``model="inferred"`` (and ``"auto"`` where it falls back on the markers) leaves
    out before anything else, motion alone not telling a prop from the body.
    ``attrs["include"]`` (``--include`` patterns) keeps markers.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset.

    Returns
    -------
    tuple of (xarray.Dataset, dict)
        ``ds`` without the props, and the props (label → reason, as :func:`find_props`);
        ``ds`` itself and no props when none is found or when every marker would go.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> t = np.linspace(0, 2, 200)[:, None]
    >>> hand = np.c_[300 * np.sin(t), 0 * t, 1000 + 0 * t]
    >>> ds = make_positions(np.stack([hand, hand + 50, hand - 50], axis=1),
    ...                     ["RFIN", "RWRA", "Stick_tip"], 100.0)
    >>> body, props = drop_props(ds)
    >>> list(body["marker"].values), props
    (['RFIN', 'RWRA'], {'Stick_tip': "label 'stick'"})
    """
    labels = [str(m) for m in ds["marker"].values]
    props = find_props(ds, candidates=labels, include=_include(ds))
    if not props or len(props) >= len(labels):
        return ds, {}
    return ds.isel(marker=[i for i, m in enumerate(labels) if m not in props]), props


def _report(ds: xr.Dataset, joints: xr.Dataset, props: dict[str, str], *, stacklevel: int) -> None:
    """Name the props left out in one :class:`NonBodyWarning` and in ``joints.attrs``."""
    if props:
        shown = ", ".join(f"{k} ({v})" for k, v in list(props.items())[:12])
        more = f" and {len(props) - 12} more" if len(props) > 12 else ""
        source = ds.attrs.get("source") or ""
        warnings.warn(
            (f"{source!r}: " if source else "")
            + f"{len(props)} marker(s) are not the body (or never move) and are left out of "
            + "the joints: "
            + shown
            + more
            + " (--include PATTERN keeps them)",
            NonBodyWarning,
            stacklevel=stacklevel,
        )
        joints.attrs["excluded_markers"] = [f"{k}={v}" for k, v in props.items()]

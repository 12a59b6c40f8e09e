"""Several people in one recording: markers grouped by subject, never mixed.

Vicon, OptiTrack and Qualisys write each subject's labels under its own prefix
(``Derrick:LSHO``, ``Anna:LSHO``). With ``model="auto"``, :func:`kinelab.joint_centres`
computes each subject's joints from that subject's markers alone, with that subject's own
model, and names them ``SUBJECT:JOINT``; :func:`kinelab.segment` then prunes each subject's
bells only against the same subject's (a bell of one person never "depends on" another
person). A prefix group that is not a body (no joint model recognises it: a box, a
wheelchair, a ball) is left out with a warning. :func:`select_subject` keeps one subject.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import KinelabError, KinelabWarning
from kinelab.model.contracts import validate_positions
from kinelab.model.positions import derived_positions

__all__ = ["subject_names", "select_subject", "subject_of"]


def subject_of(label: str, /) -> str:
    """The subject prefix of a label (``"Derrick:LSHO"`` → ``"Derrick"``; ``""`` if none).

    Parameters
    ----------
    label : str
        A marker or joint label.

    Returns
    -------
    str
        The text before the first ``":"``, stripped; ``""`` without a prefix.

    Examples
    --------
    >>> subject_of("Derrick:LSHO"), subject_of("LSHO")
    ('Derrick', '')
    """
    return label.split(":", 1)[0].strip() if ":" in label else ""


def _groups(labels: list[str]) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        out.setdefault(subject_of(label), []).append(i)
    return out


def subject_names(ds: xr.Dataset, /) -> list[str]:
    """The subject prefixes of a recording's labels, in first-seen order.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset.

    Returns
    -------
    list of str
        Prefixes (``"Derrick"``...) of the labels written ``SUBJECT:MARKER``; a single
        subject whose prefix the reader stripped is in ``attrs["subjects"]`` instead.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> ds = make_positions(np.zeros((1, 3, 3)), ["A:LSHO", "B:LSHO", "sync"], 100.0)
    >>> subject_names(ds)
    ['A', 'B']
    """
    validate_positions(ds)
    return [s for s in _groups([str(m) for m in ds["marker"].values]) if s]


def select_subject(ds: xr.Dataset, name: str, /) -> xr.Dataset:
    """The markers of one subject, its prefix removed.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset with ``SUBJECT:MARKER`` labels.
    name : str
        The subject (see :func:`subject_names`).

    Returns
    -------
    xarray.Dataset
        That subject's markers, labels without the prefix, ``attrs["subjects"] = [name]``.

    Raises
    ------
    kinelab.KinelabError
        If no label carries that subject (the error lists the subjects there are).

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> ds = make_positions(np.zeros((1, 3, 3)), ["A:LSHO", "B:LSHO", "B:RSHO"], 100.0)
    >>> list(select_subject(ds, "B")["marker"].values)
    ['LSHO', 'RSHO']
    """
    validate_positions(ds)
    labels = [str(m) for m in ds["marker"].values]
    groups = _groups(labels)
    if name not in groups or not name:
        known = [s for s in groups if s] or list(np.atleast_1d(ds.attrs.get("subjects", [])))
        if name in [str(k) for k in known]:  # the reader stripped the only prefix
            return ds
        listed = ", ".join(str(k) for k in known) or "none (labels carry no subject prefix)"
        where = f"{ds.attrs.get('source')!r}: " if ds.attrs.get("source") else ""
        raise KinelabError(f"{where}no subject {name!r}; subjects: {listed}")
    index = groups[name]
    out = ds.isel(marker=index)
    out = out.assign_coords(
        marker=np.array([labels[i].split(":", 1)[1].strip() for i in index], dtype=object)
    )
    out.attrs = dict(ds.attrs, subjects=[name])
    return out


def per_subject_joint_centres(ds: xr.Dataset, /) -> xr.Dataset | None:
    """Joints of each subject named ``SUBJECT:JOINT``; None unless 2+ subjects are bodies.

    A prefix group no model recognises as a body is left out (warning); so are labels
    without a prefix. Each subject gets ``joint_centres(..., model="auto")`` on its own
    markers. attrs: ``joint_model`` ``"A:plug-in-gait,B:plug-in-gait"``,
    ``joint_subjects`` (the subjects kept), and the per-subject ``skeleton_edges``,
    ``joint_markers``, ``joint_rules`` and ``joint_measurements``, all prefixed.
    """
    from kinelab.joint_centres import joint_centres
    from kinelab.joint_centres.markersets import recognise

    labels = [str(m) for m in ds["marker"].values]
    groups = _groups(labels)
    named = [s for s in groups if s]
    if len(named) < 2:
        return None
    bodies, others = [], []
    for name in named:
        part = select_subject(ds, name)
        if recognise(part).model == "markers":
            others.append(name)
        else:
            bodies.append((name, part))
    if len(bodies) < 2:
        return None
    left_out = [labels[i] for s in others for i in groups[s]] + [
        labels[i] for i in groups.get("", [])
    ]
    if left_out:
        shown = ", ".join(left_out[:8]) + (" ..." if len(left_out) > 8 else "")
        warnings.warn(
            f"{_where(ds)}{len(left_out)} marker(s) belong to no body and are left out of the "
            f"joints: {shown} (subjects: {', '.join(s for s, _ in bodies)})",
            KinelabWarning,
            stacklevel=4,
        )
    parts = []
    for name, part in bodies:
        joints = joint_centres(part, model="auto")
        parts.append((name, joints))
    return _combine(ds, parts)


def _prefixed(name: str, items: Any) -> list[str]:
    return [f"{name}:{item}" for item in np.atleast_1d(items).tolist()] if items is not None else []


def _combine(ds: xr.Dataset, parts: list[tuple[str, xr.Dataset]]) -> xr.Dataset:
    names, blocks, edges, markers, rules, measurements, models = [], [], [], [], [], [], []
    for name, joints in parts:
        names += [f"{name}:{j}" for j in joints["marker"].values]
        blocks.append(np.asarray(joints["position"].values))
        for edge in np.atleast_1d(joints.attrs.get("skeleton_edges", [])).tolist():
            parent, _, child = str(edge).partition(">")
            edges.append(f"{name}:{parent}>{name}:{child}")
        for item in np.atleast_1d(joints.attrs.get("joint_markers", [])).tolist():
            joint, _, used = str(item).partition("=")
            markers.append(f"{name}:{joint}=" + "+".join(f"{name}:{m}" for m in used.split("+")))
        rules += _prefixed(name, joints.attrs.get("joint_rules"))
        measurements += _prefixed(name, joints.attrs.get("joint_measurements"))
        models.append(f"{name}:{joints.attrs.get('joint_model', '')}")
    keep = ("joint_markers", "joint_measurements", "joint_rules")
    attrs = {k: v for k, v in ds.attrs.items() if k not in keep}
    attrs.update(
        kind="joints",
        joint_model=",".join(models),
        joint_subjects=[name for name, _ in parts],
        skeleton_edges=edges,
        joint_markers=markers,
    )
    if rules:
        attrs["joint_rules"] = rules
    if measurements:
        attrs["joint_measurements"] = measurements
    return derived_positions(ds, np.concatenate(blocks, axis=1), names, attrs=attrs)


def joint_groups(joints: xr.Dataset, /) -> list[list[str]]:
    """The joints of each subject (one group for a one-person recording).

    Parameters
    ----------
    joints : xarray.Dataset
        A joint-centre dataset.

    Returns
    -------
    list of list of str
        One list per subject in ``attrs["joint_subjects"]`` (joints ``SUBJECT:...``), or
        one list of every joint.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab import make_positions
    >>> j = make_positions(np.zeros((1, 3, 3)), ["A:Head", "B:Head", "B:Neck"], 100.0,
    ...                    attrs={"joint_subjects": ["A", "B"]})
    >>> joint_groups(j)
    [['A:Head'], ['B:Head', 'B:Neck']]
    """
    names = [str(m) for m in joints["marker"].values]
    groups = [str(s) for s in np.atleast_1d(joints.attrs.get("joint_subjects", [])).tolist()]
    if len(groups) < 2:
        return [names]
    return [[n for n in names if subject_of(n) == s] for s in groups]


def _where(ds: xr.Dataset) -> str:
    source = ds.attrs.get("source") or ""
    return f"{source!r}: " if source else ""

r"""Step 1 without a marker-set rule: infer the body (segments, joints, skeleton) from motion.

When no rule knows a recording's labels, the motion still tells the body apart: markers on
one segment keep their distances to each other, and two neighbouring segments share a point
that does not move relative to either, their joint centre. :func:`infer_body` finds both:

1. **Rigid segments.** For every pair of markers, the spread of their distance over the
   trial (5th to 95th percentile, m). Complete-linkage clustering of that spread, cut at
   ``rigid_tolerance``, groups markers whose every pair stays within it: a segment.
2. **Joint centres.** For a segment *A* of three or more markers and any other segment *B*,
   *B*'s markers are expressed in *A*'s frame (Kabsch's least-squares pose of *A*'s
   markers in every frame) and a common centre of the spheres they move on is fitted by
   linear least squares (the algebraic sphere fit of Gamage & Lasenby 2002, *J. Biomech.*
   35, 87-93, a functional joint centre like Ehrig et al.'s SCoRE, 2006, *J. Biomech.* 39,
   2798-2809) with Halvorsen's bias compensation (2003, *J. Biomech.* 36, 999-1008): the
   noise of each marker in *A*'s frame (its covariance, from second differences within
   runs of three consecutive frames, which is how the frames are sampled) is taken off the
   normal equations. Without it, noise along a hinge's axis pulls the centre to the
   markers' own plane. Two segments that both have frames are fitted in the one whose
   pose is the better determined (the larger spread of its markers). The fit's quality is
   its residual (rms of each marker's distance to the centre about its mean) beyond the
   residual's white (frame-to-frame) noise, divided by the rms movement of *B* in *A*'s
   frame: 0 for a ball or hinge joint at any noise level, about 0.1-0.4 for segments that
   are not neighbours.
3. **Carried centres.** A joint can move in its frame segment: a shoulder moves with the
   shoulder girdle. A marker alone in its segment and nearer to the fitted centre than any
   marker of either segment (an acromion marker, ``SHO`` in Plug-in Gait, whose rule also
   offsets the shoulder from it in the thorax's frame) is tried as the centre's carrier:
   *B* is fitted relative to it, and the carried fit is kept when it halves the residual.
4. **Skeleton.** Links whose quality is below ``max_residual``, whose relative movement
   exceeds ``min_motion`` and whose centre lies within ``max_reach`` of both segments form
   a minimum spanning forest (Kruskal, best fits first). Each link is moved to the pair of
   segments of the two trees it joins that lie nearest its centre (a joint joins the two
   segments it sits between), by their fit if it is good, else by a *placed* joint (see
   below). Trees still apart from the root's (the segment with most markers) hang from it
   where their markers keep their distance best (the smallest distance spread of a marker
   pair across the two trees: across a joint, points near it do; a hand resting by the
   thigh does not once it reaches): by that pair's fit when it is good, else by a placed
   joint, the distal segment's marker of that pair, fixed in the proximal segment's frame,
   if it lies within ``max_reach`` of the other segment (a limb that hardly moves about
   its proximal joint fits none: the dancer's left shoulder). A lone segment of one or
   two markers is not attached that way, and a segment no link reaches is left out
   (:attr:`InferredBody.unattached`; a carrier is not).
5. **Place along the weakest direction.** Where the compensated eigenvalue of the weakest
   direction lies within the noise (three times the relative error of the noise estimate,
   sqrt(2 / runs)), the data say nothing there: a hinge's axis. The centre's coordinate
   along that direction is then the posterior mean of the data and a prior (standard
   deviation ``axis_prior``), or the prior alone where the movement along it is within
   three times the fit's residual beyond noise (a segment not quite rigid, such as an
   upper-arm marker with a girdle marker, moves along a hinge's axis for other reasons);
   the prior is the plane of the joint the parent segment hangs from (an
   elbow in its shoulder's plane: a long bone's two joint centres lie on its axis,
   perpendicular to a hinge at its end), or the root's centroid.

6. **Refit of weak girdle joints.** A joint on the root segment (a shoulder) placed at a
   marker, turning less than ``min_rotation`` degrees, or whose distal segment has no frame
   is refitted in the root's frame carried by its distal segment's marker that moves least
   there (a shoulder marker rigid with a rarely moving upper arm, yet moving with the
   girdle), kept when it passes a link's checks and, for a joint that was not weak, lies
   nearer its segment's markers; then it and the joint below (the elbow) are refitted in
   turn, up to three passes, the elbow's centre a point of the upper arm and the shoulder
   the elbow's prior, while the relative residual falls. The pairs a limb is hung by (step
   4) are searched among markers within ``max_reach`` of each other: a still left arm keeps
   its distance to a leg marker as well as to its shoulder.

The joints of the result are each tree's root centroid (``"root"`` for the body's), one
centre per link (named after the frame segment's marker nearest to it, e.g. ``"RELB_jc"``)
and, for each segment at the end of a chain, its marker farthest from the joint it hangs
from (named as that marker: the hand's or the head's end point, where the movement is seen).
``joint_centres(ds, model="inferred")`` first leaves out the props by label and the static
markers (:func:`kinelab.joint_centres.props.drop_props`: motion alone would take a stick held
in the hand for the hand's end point); :func:`infer_body` and :func:`inferred_joint_centres`
take the markers they are given.

Accuracy (``python benchmarks/inferred_body_accuracy.py``, 2026-12-22, 24 synthetic
dancers in four sets of six, 60-200 Hz, 0.5-2 mm noise, 0-10 gaps per minute, head nods and
left-hand reaches; each dancer's median distance to the true centre, worst over all 24):
right elbow 16 mm, right shoulder 3.2 mm, the head's nod pivot 6.0 mm, left elbow 12 mm,
left shoulder 18 mm; in the six dancers run once after the method was final
(``--unseen``) 13, 3.1, 6.0, 6.2 and 18 mm. With the ``chain`` rule the head's end point
keeps every true head nod in every dancer (Plug-in Gait's ``Head``: 0.95-1.0). On the
shared ``ezc3d-testFiles/Vicon.c3d`` (ISB upper-limb landmarks, 5.8 s) the inferred joints
nearest the rule-based centres are 16 mm from the right shoulder, 39 mm from the elbow and
28 mm from the wrist. Limits:
segments that do not move relative to each other during a trial are one segment (the
dancer's still legs are part of the trunk; a hand rigid with its forearm is one segment); a
real recording whose markers slide on the skin by more than ``rigid_tolerance`` gives no
segments (a tennis serve in Plug-in Gait: trunk pairs 18-45 mm), and then
:func:`infer_body` raises a one-line error; a carried centre is exact on the synthetic
dancer (its RSHO is a fixed offset from the shoulder in the trunk's axes) and only
approximate on a real scapula. Functional methods need the joints to move.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from kinelab.errors import KinelabError, KinelabWarning
from kinelab.model.contracts import UNITS_TO_METRES, validate_positions
from kinelab.model.positions import derived_positions
from kinelab.model.skeleton import Skeleton
from kinelab.settings import DEFAULTS

__all__ = [
    "BodyVerdict",
    "InferredBody",
    "auto_body",
    "trial_body",
    "body_joint_names",
    "body_joint_positions",
    "INFERRED_NAME",
    "describe_inferred",
    "describe_joint",
    "infer_body",
    "inferred_joint_centres",
]

#: ``attrs["joint_model"]`` of joints from an inferred body.
INFERRED_NAME = "inferred"

#: Frames used to fit (evenly spaced); more add time, not accuracy.
_FIT_FRAMES = 3000

#: Refits of a girdle-carried joint and the joint below it, which place each other.
_COUPLED_PASSES = 3


@dataclass(frozen=True)
class InferredBody:
    """A body inferred from motion by :func:`infer_body`.

    Attributes
    ----------
    segments : tuple of tuple of str
        Marker labels of each rigid segment, largest first.
    roots : tuple of int
        The segment each tree of the skeleton hangs from (its largest); the first is the
        body's root (the largest segment of all that any link reaches).
    joints : tuple of dict
        One per link: ``name``, ``parent`` and ``child`` (segment indices), ``frame``
        (the segment whose markers carry the centre), ``local`` (the centre's mean position
        in that segment's frame, m), ``quality`` (relative residual, see the module notes;
        NaN for a placed joint), ``hinge`` (True where the weakest direction was free and
        placed by the prior), ``placed`` (True for a joint placed at a marker, not fitted),
        ``carrier`` (the label of the marker whose movement in the frame the centre
        follows, or None) and ``carrier_mean`` (that marker's mean position in the frame).
    ends : tuple of (str, int, str)
        ``(name, segment, marker)`` of each chain's end point.
    unattached : tuple of str
        Markers of segments no link reaches (left out; a joint's carrier is not).
    references : dict
        Segment index → reference marker coordinates (m) of its frame, centred.
    """

    segments: tuple[tuple[str, ...], ...]
    roots: tuple[int, ...]
    joints: tuple[dict[str, Any], ...]
    ends: tuple[tuple[str, int, str], ...]
    unattached: tuple[str, ...]
    references: dict[int, np.ndarray] = field(repr=False)

    def root_name(self, segment: int) -> str:
        """Name of the joint at a root segment's centroid (``"root"`` for the first).

        Parameters
        ----------
        segment : int
            One of :attr:`roots`.

        Returns
        -------
        str
            ``"root"``, or ``"<first marker>_root"`` for the other trees.

        Examples
        --------
        >>> import kinelab
        >>> from kinelab.joint_centres.functional import infer_body
        >>> body = infer_body(kinelab.synthetic_dancer(duration=20.0).positions)
        >>> body.root_name(body.roots[0])
        'root'
        """
        if segment == self.roots[0]:
            return "root"
        return f"{self.segments[segment][0]}_root"

    def skeleton(self) -> Skeleton:
        """Parent → child links between the joint names.

        Returns
        -------
        kinelab.Skeleton
            Each root's centroid → the joints of its segment → ... → the end points.

        Examples
        --------
        >>> import kinelab
        >>> from kinelab.joint_centres.functional import infer_body
        >>> rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
        >>> sk = infer_body(rec.positions).skeleton()
        >>> [child for parent, child in sk.edges if parent == "root"]  # shoulder, head pivot
        ['RBAK_jc', 'C7_jc']
        """
        parent_joint = {k: self.root_name(k) for k in self.roots}
        edges = []
        pending = list(self.joints)
        while pending:  # a tree: each pass attaches the joints whose parent is placed
            placed = [j for j in pending if j["parent"] in parent_joint]
            if not placed:
                break
            for j in placed:
                edges.append((parent_joint[j["parent"]], j["name"]))
                parent_joint[j["child"]] = j["name"]
                pending.remove(j)
        for name, segment, _ in self.ends:
            if segment in parent_joint and parent_joint[segment] != name:
                edges.append((parent_joint[segment], name))
        return Skeleton(edges)


def _metres(ds: xr.Dataset) -> float:
    units = str(ds.attrs.get("units", "mm"))
    if units not in UNITS_TO_METRES:
        raise KinelabError(f"{_where(ds)}: units {units!r} are not one of mm, m")
    return float(UNITS_TO_METRES[units])


def _where(ds: xr.Dataset) -> str:
    return repr(str(ds.attrs.get("source", "positions")))


def _rotations(h: np.ndarray) -> np.ndarray:
    """Kabsch's proper rotations (T, 3, 3) from cross-covariances ``h`` (T, 3, 3)."""
    u, _, vt = np.linalg.svd(h)
    v, ut = np.swapaxes(vt, 1, 2), np.swapaxes(u, 1, 2)
    d = np.sign(np.linalg.det(v @ ut))
    fix = np.broadcast_to(np.eye(3), (len(d), 3, 3)).copy()
    fix[:, 2, 2] = d
    return v @ fix @ ut


def _kabsch(ref: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses (R, o) with ``x ≈ R @ ref + o`` per frame; ``ref`` (m, 3) centred, ``x`` (T, m, 3)."""
    o = x.mean(axis=1)
    h = np.einsum("mi,tmj->tij", ref, x - o[:, None, :])
    return _rotations(h), o


def _reference(x: np.ndarray) -> np.ndarray | None:
    """Mean shape (m, 3) of a segment's markers, centred; None without a full frame."""
    full = x[np.isfinite(x).all(axis=(1, 2))]
    if len(full) == 0:
        return None
    ref = full[0] - full[0].mean(axis=0)
    for _ in range(2):  # align every frame to the current shape, average, repeat
        r, o = _kabsch(ref, full)
        ref = np.einsum("tji,tmj->tmi", r, full - o[:, None, :]).mean(axis=0)
        ref -= ref.mean(axis=0)
    return ref


def _poses(x: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame poses ``(R, o)`` of a segment, ``world = R @ local + o``.

    From the markers seen in each frame (three at least; NaN otherwise): weighted Kabsch.
    """
    w = np.isfinite(x).all(axis=-1).astype(float)  # (T, m)
    n = w.sum(axis=1)
    ok = n >= 3
    r = np.full((len(x), 3, 3), np.nan)
    o = np.full((len(x), 3), np.nan)
    if not ok.any():
        return r, o
    x, w, n = np.nan_to_num(x[ok]), w[ok], n[ok]
    xc = np.einsum("tm,tmi->ti", w, x) / n[:, None]
    rc = (w @ ref) / n[:, None]  # the seen markers' centroid in the segment's frame
    h = np.einsum("tm,tmi,tmj->tij", w, ref[None] - rc[:, None], x - xc[:, None])
    rot = _rotations(h)
    r[ok] = rot
    o[ok] = xc - np.einsum("tij,tj->ti", rot, rc)
    return r, o


def _spread(p: np.ndarray) -> np.ndarray:
    """Spread (95th - 5th percentile) of every marker pair's distance, m; inf if unseen."""
    m = p.shape[1]
    out = np.zeros((m, m))
    for i in range(m):  # one marker against all: (T, M) at a time, not (T, M, M)
        d = np.linalg.norm(p - p[:, i : i + 1, :], axis=-1)
        seen = np.isfinite(d).sum(axis=0) >= 10
        lo, hi = np.full(m, np.inf), np.full(m, np.inf)
        if seen.any():
            lo[seen], hi[seen] = np.nanpercentile(d[:, seen], [5, 95], axis=0)
        out[i] = np.where(seen, hi - lo, np.inf)
    out = np.maximum(out, out.T)
    np.fill_diagonal(out, 0.0)
    return out


def _sliding(spread: np.ndarray, tolerance: float) -> str:
    """Why markers form no segments: how well each keeps its distance to two others.

    A segment of three markers needs each to keep its distance to two others within
    ``tolerance`` (m). Returns ``"; a marker's second steadiest partner changes its
    distance by 16 mm (median; 2-47 mm) against a 12 mm tolerance: markers slide on the
    skin"`` when that median exceeds the tolerance, else ``""``.
    """
    if len(spread) < 3:
        return ""
    off = np.where(np.eye(len(spread), dtype=bool), np.inf, spread)
    second = np.sort(off, axis=1)[:, 1]
    second = second[np.isfinite(second)]
    if second.size == 0 or not np.median(second) > tolerance:
        return ""
    lo, mid, hi = (float(v) * 1000 for v in np.percentile(second, [0, 50, 100]))
    return (
        f"; a marker's second steadiest partner changes its distance by {mid:.0f} mm "
        f"(median; {lo:.0f}-{hi:.0f} mm) against a {tolerance * 1000:g} mm tolerance: "
        "markers slide on the skin"
    )


def _segments(spread: np.ndarray, tolerance: float) -> list[list[int]]:
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform

    m = spread.shape[0]
    if m == 1:
        return [[0]]
    finite = np.where(np.isfinite(spread), spread, 1e6)
    labels = fcluster(linkage(squareform(finite, checks=False), "complete"), tolerance, "distance")
    groups = [np.flatnonzero(labels == k).tolist() for k in np.unique(labels)]
    return sorted(groups, key=lambda g: (-len(g), g[0]))


def _fit_frames(n: int) -> np.ndarray:
    """Frames to fit: runs of three consecutive frames, evenly spaced, ``_FIT_FRAMES`` at most.

    Within a run, the second difference of a smooth signal is (almost) zero, so the runs
    measure the white noise of a fit's residual (:func:`_white_noise`).
    """
    runs = max(1, min(n // 3, _FIT_FRAMES // 3))
    starts = np.linspace(0, n - 3, runs).round().astype(int) if n >= 3 else np.zeros(0, int)
    return (starts[:, None] + np.arange(3)).ravel()


def _white_noise(r: np.ndarray) -> float:
    """Rms of the frame-to-frame (white) part of ``r`` (T, k), T in runs of 3 frames, m.

    The second difference of white noise of variance σ² has variance 6σ²; a smooth
    residual (two segments that are not neighbours) has almost none within 2 frames.
    The median of its square (0.455 σ² for a normal distribution) resists fast moves.
    """
    d2 = (r[0::3] - 2.0 * r[1::3] + r[2::3]) ** 2
    d2 = d2[np.isfinite(d2)]
    if d2.size < 10:
        return 0.0
    return float(np.sqrt(np.median(d2) / 0.455 / 6.0))


def _noise_covariance(x: np.ndarray) -> np.ndarray:
    """Covariance (k, 3, 3) of each marker's white noise in ``x`` (T, k, 3, runs of 3), m².

    From the second differences within runs (variance 6σ² for white noise): the pose
    noise of a frame is anisotropic (a forearm's frame turns most about its long axis),
    so it is estimated per marker and direction. Motion adds to it only in the directions
    the marker accelerates in, which the data fix anyway.
    """
    d2 = x[0::3] - 2.0 * x[1::3] + x[2::3]  # (R, k, 3)
    seen = np.isfinite(d2).all(axis=-1)
    d2 = np.where(seen[..., None], d2, 0.0)
    n = np.maximum(seen.sum(axis=0), 1)
    return np.einsum("rki,rkj->kij", d2, d2) / (6.0 * n[:, None, None])


def _fit_centre(x: np.ndarray, regularisation: float) -> dict[str, Any] | None:
    """Common sphere centre of ``x`` (T, k, 3, in a segment's frame; T in runs of 3 frames).

    The algebraic sphere fit with Halvorsen's (2003) bias compensation: a marker's
    noise of covariance Σ (:func:`_noise_covariance`) adds ``4 N Σ`` to ``AᵀA`` and
    ``4 N Σ x̄`` to ``Aᵀy`` (N rows, mean position x̄); both are taken off. Returns
    ``centre`` (regularised towards the frame's origin, m), ``quality`` (the residual
    beyond its white noise, relative to the motion), ``motion`` (m), ``hinge`` (square
    root of the ratio of the smallest to the largest compensated eigenvalue: small for a
    hinge), ``axis`` (the weakest direction: a hinge's axis), and what
    :func:`_place_on_axis` needs to place the centre along it: ``m_min`` (its compensated
    eigenvalue, m²), ``b_min`` (the data's projection on it, m³) and ``sigma`` (rms
    residual of the linear system, m²).
    """
    noise = _noise_covariance(x)  # (k, 3, 3)
    mean = np.nanmean(x, axis=0)
    a = 2.0 * (x - mean[None])
    sq = np.sum(x * x, axis=-1)
    y = sq - np.nanmean(sq, axis=0)[None]
    ok = np.isfinite(a).all(axis=-1) & np.isfinite(y)
    if ok.sum() < 20:
        return None
    count = ok.sum(axis=0)  # rows of each marker
    a, y = a[ok], y[ok]
    ata = a.T @ a - 4.0 * np.einsum("k,kij->ij", count, noise)
    aty = a.T @ y - 4.0 * np.einsum("k,kij,kj->i", count, noise, np.nan_to_num(mean))
    m, w = np.linalg.eigh(ata)  # ascending: the weakest direction first
    if m[-1] <= 0:
        return None
    b = w.T @ aty
    # Movement along the weakest direction beyond the noise? The noise's share of that
    # eigenvalue (``floor``) is known to a relative error of about sqrt(2 / runs) (its
    # estimate from ``runs`` second differences); within three times that, the direction
    # carries no information (a hinge's axis): its data are dropped, the prior decides.
    floor = 4.0 * float(np.einsum("k,i,kij,j->", count, w[:, 0], noise, w[:, 0]))
    runs = max(len(x) // 3, 1)
    free = bool(m[0] <= 3.0 * np.sqrt(2.0 / runs) * floor)
    m = np.maximum(m, 0.0)
    if free:
        m[0], b[0] = 0.0, 0.0
    lam2 = regularisation**2 * m[-1]
    centre = w @ (b / (m + lam2))  # towards 0: the frame's centroid
    sigma = float(np.sqrt(np.mean((y - a @ centre) ** 2)))
    dist = np.linalg.norm(x - centre, axis=-1)
    resid = dist - np.nanmean(dist, axis=0)
    residual = float(np.sqrt(np.nanmean(resid**2)))
    motion = float(np.sqrt(np.nanmean(np.sum((x - mean[None]) ** 2, axis=-1))))
    excess = float(np.sqrt(max(residual**2 - _white_noise(resid) ** 2, 0.0)))
    # How well the data fix the centre along each direction: the standard error of the
    # least-squares centre, sigma / sqrt(eigenvalue), the three rows of a run counted as
    # one observation (they are consecutive frames); infinite where the data say nothing.
    with np.errstate(divide="ignore", invalid="ignore"):
        se = np.where(m > 0, sigma * np.sqrt(3.0 / np.where(m > 0, m, 1.0)), np.inf)
    return {
        "rotation": _rotation_range(x, centre),
        "data": x,
        "directions": w,
        "se": se,
        "centre": centre,
        "quality": excess / motion if motion > 0 else np.inf,
        "excess": excess,
        "axial": float(np.sqrt(m[0] / (4.0 * len(a)))),
        "motion": motion,
        "hinge": free,
        "axis": w[:, 0],
        "m_min": float(m[0]),
        "b_min": float(b[0]),
        "sigma": sigma,
    }


def _rotation_range(x: np.ndarray, centre: np.ndarray) -> float:
    """Range of rotation of ``x`` (T, k, 3) about ``centre`` (3,), degrees.

    Twice the 95th percentile of the angle between a marker's direction from the centre
    and its mean direction, the largest over the markers: how far the segment turns in
    the frame (a hinge turning 0-90 degrees about its mean gives about 90).
    """
    d = x - centre
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = d / norm
        mean = np.nanmean(unit, axis=0)
        mean /= np.linalg.norm(mean, axis=-1, keepdims=True)
    cos = np.clip(np.einsum("tki,ki->tk", unit, mean), -1.0, 1.0)
    seen = np.isfinite(cos).sum(axis=0) >= 10
    if not seen.any():
        return 0.0
    angle = np.degrees(np.arccos(cos[:, seen]))
    return float(2.0 * np.max(np.nanpercentile(angle, 95, axis=0)))


def _carried_fit(
    local: np.ndarray,
    groups: list[list[int]],
    a: int,
    b: int,
    fit: dict[str, Any],
    seen: np.ndarray,
    ref: np.ndarray,
    regularisation: float,
) -> dict[str, Any] | None:
    """The fit of (a, b) with its centre carried by a lone marker at the joint, if better.

    A joint can move in the frame segment: a shoulder moves with the shoulder girdle,
    which carries one marker (the acromion's, ``SHO`` in Plug-in Gait, whose shoulder
    centre is an offset from it in the thorax's frame). A marker alone in its segment and
    nearer to the fitted centre than any marker of either segment is tried as the centre's
    carrier: ``b``'s markers are fitted relative to it (``local`` minus its position).
    The carried fit is kept when its quality is less than half the fixed one's.
    """
    centre = fit["centre"]
    nearest = min(
        float(np.min(np.linalg.norm(ref - centre, axis=-1))),
        float(np.nanmin(np.linalg.norm(seen[groups[b]] - centre, axis=-1))),
    )
    lone = [g[0] for k, g in enumerate(groups) if len(g) == 1 and k not in (a, b)]
    near = [i for i in lone if np.linalg.norm(seen[i] - centre) < nearest]
    if not near:
        return None
    i = min(near, key=lambda i: float(np.linalg.norm(seen[i] - centre)))
    relative = local[:, groups[b]] - local[:, i : i + 1]
    carried = _fit_centre(relative, regularisation)
    if carried is None or not carried["quality"] < fit["quality"] / 2:
        return None
    return {
        **carried,
        "centre": carried["centre"] + seen[i],  # the mean position in the frame
        "b_min": carried["b_min"] + carried["m_min"] * float(seen[i] @ carried["axis"]),
        "carrier": i,
        "carrier_mean": seen[i].copy(),
    }


def infer_body(
    ds: xr.Dataset,
    /,
    *,
    rigid_tolerance: float = DEFAULTS.body_rigid_tolerance,
    max_residual: float = DEFAULTS.body_max_residual,
    min_motion: float = DEFAULTS.body_min_motion,
    max_reach: float = DEFAULTS.body_max_reach,
    regularisation: float = DEFAULTS.body_regularisation,
    axis_prior: float = DEFAULTS.body_axis_prior,
    min_rotation: float = DEFAULTS.body_min_rotation,
    max_split: float = DEFAULTS.body_max_split,
) -> InferredBody:
    """Infer rigid segments, their joint centres and the skeleton from marker motion.

    Parameters
    ----------
    ds : xarray.Dataset
        Marker positions (``"mm"`` or ``"m"``); props and static markers should be left
        out first (``model="auto"`` does, :mod:`kinelab.joint_centres.props`).
    rigid_tolerance : float, default 0.012
        Largest spread (5th-95th percentile) of a marker pair's distance for the pair to be
        on one segment, m (marker noise and skin movement must stay below it).
    max_residual : float, default 0.05
        Largest relative residual of a joint fit for it to link two segments (fraction).
    min_motion : float, default 0.01
        Smallest rms movement of one segment in the other's frame for a joint to be fitted,
        m (segments that do not move relative to each other give no joint).
    max_reach : float, default 0.3
        Largest distance from a joint centre to the nearest marker of either segment, m.
    regularisation : float, default 0.02
        Tikhonov weight of the fit (times the largest singular value): where a hinge's
        axis leaves the centre free, it goes where the axis passes nearest the frame
        segment's centroid.
    axis_prior : float, default 0.02
        Standard deviation of the prior that places a joint centre along its fit's weakest
        direction (a hinge's axis) in the plane of the joint its parent segment hangs from
        (the shoulder for an elbow, where a long bone's two joints lie), m.
    min_rotation : float, default 20
        Smallest range of rotation of a segment about its joint for the centre to count
        as determined (``joint["determined"]``), degrees; weaker girdle joints are refitted.
    max_split : float, default 6
        Largest distance between a joint's centres fitted on the trial's two halves, in
        standard errors of that difference, for the centre to count as determined: a
        centre that moves between the halves (skin sliding, a joint not where the model
        puts it) beyond its noise. Chosen on the default and held-out synthetic dancers,
        whose joints all lie within 18 mm of the truth and differ by at most 4.7 standard
        errors.

    Returns
    -------
    InferredBody
        Segments, joints (centres in their segment's frame), end points and skeleton.

    Raises
    ------
    kinelab.KinelabError
        When no segment has three markers (no frame to fit in) or no link is found.

    Examples
    --------
    >>> import kinelab
    >>> rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    >>> body = infer_body(rec.positions)
    >>> body.segments[body.roots[0]][:4]  # trunk, pelvis and legs: rigid in this trial
    ('C7', 'T10', 'CLAV', 'STRN')
    >>> for j in body.joints:
    ...     print(j["name"], "carries", " ".join(body.segments[j["child"]]))
    RBAK_jc carries RUPA RELB
    C7_jc carries LFHD RFHD LBHD RBHD
    RFRM_jc carries RFRM RWRA RWRB RFIN
    >>> body.joints[0]["carrier"]  # the shoulder moves with the girdle's marker
    'RSHO'
    """
    validate_positions(ds)
    scale = _metres(ds)
    labels = [str(m) for m in ds["marker"].values]
    p = np.asarray(ds["position"].values[_fit_frames(ds.sizes["time"])], dtype=float) * scale
    p = np.where(np.isfinite(p), p, np.nan)
    spread = _spread(p)
    groups = _segments(spread, rigid_tolerance)
    refs = {}
    for k, g in enumerate(groups):
        if len(g) >= 3:
            ref = _reference(p[:, g])
            if ref is not None and np.linalg.svd(ref, compute_uv=False)[1] > 0.01:
                refs[k] = ref  # three markers that are not on one line: a frame
    if not refs:
        raise KinelabError(
            f"{_where(ds)}: no rigid segment of 3 markers was found"
            f"{_sliding(spread, rigid_tolerance)}, so no body can be inferred; name a joint "
            "model (--joints) or a mapping"
        )
    poses = {k: _poses(p[:, groups[k]], refs[k]) for k in refs}
    column = {m: i for i, m in enumerate(labels)}
    fits: dict[tuple[int, int], dict[str, Any]] = {}
    seen_in: dict[int, np.ndarray] = {}  # frame segment -> mean local position of each marker
    for a, (r, o) in poses.items():
        local = np.einsum("tji,tmj->tmi", r, p - o[:, None, :])
        seen_in[a] = np.nanmean(local, axis=0)
        for b, g in enumerate(groups):
            if b == a:
                continue
            fit = _fit_centre(local[:, g], regularisation)
            if fit is None:
                continue
            centre = fit["centre"]
            reach_a = float(np.min(np.linalg.norm(refs[a] - centre, axis=-1)))
            reach_b = float(np.nanmin(np.linalg.norm(seen_in[a][g] - centre, axis=-1)))
            if fit["motion"] > min_motion and max(reach_a, reach_b) < max_reach:
                fits[(a, b)] = {**fit, "reach": max(reach_a, reach_b), "carrier": None}
                carried = _carried_fit(
                    local, groups, a, b, fit, seen_in[a], refs[a], regularisation
                )
                if (
                    carried is not None
                    and _reach(carried["centre"], refs[a], seen_in[a][g]) < max_reach
                ):
                    fits[(a, b)].update(carried)  # a carried centre is near both segments too

    # Two segments that both carry a frame are fitted both ways: keep the fit in the frame
    # whose pose is the better determined (the larger spread of its markers, sum of their
    # squared distances to its centroid): the other's pose noise, times the lever arm to
    # the far segment's markers, would be most of the fit's error (a head's four markers
    # carrying a trunk and legs).
    def spread_of(k: int) -> float:
        return float(np.sum(refs[k] ** 2))

    fits = {
        (a, b): fit
        for (a, b), fit in fits.items()
        if (b, a) not in fits or (spread_of(a), -a) > (spread_of(b), -b)
    }
    # Kruskal's minimum spanning forest over the good links, best fits first.
    owner = list(range(len(groups)))

    def find(i: int) -> int:
        while owner[i] != i:
            owner[i] = owner[owner[i]]
            i = owner[i]
        return i

    def component(k: int) -> list[int]:
        return [i for i in range(len(groups)) if find(i) == find(k)]

    def retarget(a: int, b: int, limit: float) -> tuple[int, int]:
        """The fit between the segments of a's and b's trees nearest the centre of (a, b).

        A joint joins the two segments it sits between: when two trees are joined by a
        fit between other segments of theirs (a shoulder fitted on forearm markers), the
        joint is moved to the pair nearest the fitted centre, if their fit is good enough
        for this stage (``limit``): else a head near a shoulder could carry an arm.
        """
        centre = fits[(a, b)]["centre"]

        def gap(k: int) -> float:
            return float(np.nanmin(np.linalg.norm(seen_in[a][groups[k]] - centre, axis=-1)))

        na, nb = min(component(a), key=gap), min(component(b), key=gap)
        pairs = [
            pair for pair in ((na, nb), (nb, na)) if pair in fits and fits[pair]["quality"] < limit
        ]
        if pairs:
            return min(pairs, key=lambda pair: fits[pair]["quality"])
        if {na, nb} != {a, b}:  # the segments the joint sits between fit no joint: place it
            link = place(na, nb)
            if link is not None:
                return link
        return a, b

    def nearest(i: int, j: int) -> tuple[float, int, int]:
        """The markers of segments i and j that keep their distance best, and its spread.

        Across a joint, points near it keep their distance (a shoulder marker and the
        trunk's); a hand resting by the thigh does not, once it reaches.
        """
        sub = spread[np.ix_(groups[i], groups[j])]
        # only pairs near each other (a still limb keeps its distance to a far leg marker
        # as well): within max_reach, where any pair is
        apart = np.nanmedian(
            np.linalg.norm(p[:, groups[i]][:, :, None] - p[:, groups[j]][:, None, :], axis=-1),
            axis=0,
        )
        near = apart < max_reach
        if near.any():
            sub = np.where(near, sub, np.inf)
        mi, mj = np.unravel_index(int(np.argmin(sub)), sub.shape)
        return float(sub[mi, mj]), groups[i][mi], groups[j][mj]

    def place(i: int, j: int) -> tuple[int, int] | None:
        """A joint placed (not fitted) between segments i and j, in a frame of theirs.

        At the marker, of the two that keep their distance best (:func:`nearest`), on the
        segment with fewer markers (a limb's proximal marker, not the trunk's), fixed in
        the frame of the other segment where it has one.
        """
        _, mi, mj = nearest(i, j)
        marker, other = (mi, j) if len(groups[i]) < len(groups[j]) else (mj, i)
        mine = i if other == j else j
        frame = other if other in refs else mine if mine in refs else None
        apart = float(np.nanmedian(np.linalg.norm(p[:, mi] - p[:, mj], axis=-1)))
        if frame is None or not apart < max_reach:  # a joint is near both segments
            return None
        r, o = poses[frame]
        local = np.einsum("tji,tj->ti", r, p[:, marker] - o)
        link = (frame, mine if frame == other else other)
        placed[link] = {"centre": np.nanmean(local, axis=0), "placed": True}
        return link

    placed: dict[tuple[int, int], dict[str, Any]] = {}  # links without a fit
    links: list[tuple[int, int]] = []  # (frame segment, other segment)
    for (a, b), fit in sorted(fits.items(), key=lambda kv: kv[1]["quality"]):
        if fit["quality"] >= max_residual:
            break
        if find(a) != find(b):
            link = retarget(a, b, max_residual)
            owner[find(link[0])] = find(link[1])
            links.append(link)
    root = max(refs, key=lambda k: (len(groups[k]), -k))

    # Trees that no good link joins to the root's (a shoulder that moves with its girdle
    # fits no better than two segments that are not neighbours; a limb that hardly moves
    # about its proximal joint fits it not at all) hang from the root's tree where they are
    # nearest to it: at the pair of segments, one of each tree, whose nearest markers are
    # nearest (median distance over the trial), a joint joining the segments it sits
    # between. Their fit is used when it is loose but acceptable (relative residual below 3
    # max_residual); else the joint is the distal segment's marker nearest the proximal
    # one, fixed in a frame (no functional centre: "placed", not fitted). A lone segment
    # of one or two markers is not attached that way (a marker moving with the shoulder
    # girdle has no joint of its own).
    def substantial(k: int) -> bool:
        tree = component(k)
        return len(tree) > 1 or len(groups[k]) >= 3

    while True:
        options = sorted(
            (nearest(i, j)[0], i, j)
            for i in range(len(groups))
            for j in range(len(groups))
            if find(i) == find(root)
            and find(j) != find(root)
            and substantial(j)
            and (i in refs or j in refs)
        )
        chosen: tuple[int, int] | None = None
        for _, i, j in options:
            good = [
                pair
                for pair in ((i, j), (j, i))
                if pair in fits and fits[pair]["quality"] < max_residual
            ]
            chosen = min(good, key=lambda pair: fits[pair]["quality"]) if good else place(i, j)
            if chosen is not None:
                break
        if chosen is None:
            break
        owner[find(chosen[0])] = find(chosen[1])
        links.append(chosen)
    # Orient each tree of the forest from its root (the root's, then the largest segment).
    adjacent: dict[int, list[tuple[int, tuple[int, int]]]] = {}
    for link in links:
        adjacent.setdefault(link[0], []).append((link[1], link))
        adjacent.setdefault(link[1], []).append((link[0], link))
    component_roots: list[int] = []
    joints: list[dict[str, Any]] = []
    seen: set[int] = set()
    names: set[str] = set()
    starts = sorted(adjacent, key=lambda k: (k != root, -len(groups[k]), k))
    for start in starts:
        if start in seen:
            continue
        component_roots.append(start)
        seen.add(start)
        queue = [start]
        while queue:
            seg = queue.pop(0)
            for other, (a, b) in adjacent[seg]:
                if other in seen:
                    continue
                seen.add(other)
                queue.append(other)
                fit = placed[(a, b)] if (a, b) in placed else fits[(a, b)]
                joints.append(
                    {
                        "name": _joint_name(fit["centre"], groups[a], refs[a], labels, names),
                        "parent": seg,
                        "child": other,
                        "frame": a,
                        "local": np.asarray(fit["centre"], dtype=float),
                        "quality": float(fit.get("quality", np.nan)),
                        "hinge": fit.get("hinge", False),
                        "placed": fit.get("placed", False),
                        "carrier": None if fit.get("carrier") is None else labels[fit["carrier"]],
                        "carrier_mean": fit.get("carrier_mean"),
                        "rotation": float(fit.get("rotation", np.nan)),
                        "residual": float(fit.get("excess", np.nan)),
                        "se": np.asarray(fit.get("se", np.full(3, np.inf)), dtype=float),
                        "axis": fit.get("axis"),
                        "data": fit.get("data"),
                    }
                )
                if not fit.get("placed"):
                    _place_on_axis(joints, fit, axis_prior, p, poses, column)
    if not joints:
        held = sum(len(groups[k]) for k in refs)
        why = _sliding(spread, rigid_tolerance)
        raise KinelabError(
            f"{_where(ds)}: no two segments move about a common joint ({len(refs)} rigid "
            f"segments of 3+ markers within {rigid_tolerance * 1000:g} mm hold "
            f"{held} of {len(labels)} markers{why}), so no body can "
            "be inferred; name a joint model (--joints) or a mapping"
        )
    _refine(
        joints,
        groups,
        labels,
        p,
        poses,
        column,
        names,
        regularisation=regularisation,
        max_residual=max_residual,
        min_motion=min_motion,
        min_rotation=min_rotation,
        axis_prior=axis_prior,
        root=component_roots[0],
    )
    for joint in joints:
        joint.update(
            _assess(
                joint,
                min_rotation=min_rotation,
                max_residual=max_residual,
                prior=axis_prior,
                regularisation=regularisation,
                max_split=max_split,
            )
        )
    ends = _end_points(joints, groups, labels, refs, p, poses)
    carriers = {j["carrier"] for j in joints}
    unattached = tuple(
        labels[i]
        for k, g in enumerate(groups)
        if k not in seen
        for i in g
        if labels[i] not in carriers
    )
    return InferredBody(
        segments=tuple(tuple(labels[i] for i in g) for g in groups),
        roots=tuple(component_roots),
        joints=tuple(joints),
        ends=ends,
        unattached=unattached,
        references=refs,
    )


def _place_on_axis(
    joints: list[dict[str, Any]],
    fit: dict[str, Any],
    axis_prior: float,
    p: np.ndarray,
    poses: dict[int, tuple[np.ndarray, np.ndarray]],
    column: dict[str, int],
    index: int = -1,
) -> None:
    """Place the last joint along its fit's weakest direction, given its parent's joint.

    A long bone's two joint centres lie on its axis, perpendicular to a hinge at its end
    (the shoulder in the plane of the elbow's flexion): the parent segment's own joint
    (the one it hangs from), or its centroid for a root, seen in this joint's frame, gives
    a prior for the centre's coordinate along the fit's smallest singular direction (a
    hinge's axis). The coordinate is the posterior mean of that prior (standard deviation
    ``axis_prior``, m) and the data (its least-squares estimate, of variance
    ``sigma² / s_min²``): a hinge's free axial place comes from the prior, a ball joint's
    well-fitted one from the data.
    """
    joint = joints[index]
    above = [j for j in joints if j is not joint and j["child"] == joint["parent"]]
    r, o = poses[joint["frame"]]
    axis = fit["axis"]
    if joint.get("carrier") is not None and joint.get("carrier_mean") is not None:
        # a joint carried by a marker at it (a shoulder by its acromion marker): that
        # marker, not a joint above, is nearest the centre along any direction
        target = float(np.asarray(joint["carrier_mean"]) @ axis)
    else:
        if above:
            world = _world(above[0], p, poses, column)
        elif joint["parent"] in poses:
            world = poses[joint["parent"]][1]  # a root's frame origin: its centroid
        else:
            return
        local = np.einsum("tji,tj->ti", r, world - o)
        target = float(np.nanmean(local @ axis))
    if not np.isfinite(target):
        return
    mu2 = (fit["sigma"] / axis_prior) ** 2
    along = (fit["b_min"] + mu2 * target) / (fit["m_min"] + mu2)  # the target for a hinge
    weight = mu2 / (fit["m_min"] + mu2)
    if fit["axial"] < 3.0 * fit["excess"]:
        # the movement along the axis (rms) is within three times the fit's own error
        # beyond noise: a segment not quite rigid (an upper-arm marker with a girdle
        # marker) moves a little along a hinge's axis for other reasons; the prior decides
        along, weight = target, 1.0
    centre = joint["local"]
    joint["local"] = centre + (along - float(centre @ axis)) * axis
    joint["prior_weight"] = float(weight)


def _reach(centre: np.ndarray, frame_markers: np.ndarray, other_markers: np.ndarray) -> float:
    """Distance from a centre to the nearer of each segment's nearest marker, the larger, m."""
    return max(
        float(np.min(np.linalg.norm(frame_markers - centre, axis=-1))),
        float(np.nanmin(np.linalg.norm(other_markers - centre, axis=-1))),
    )


def _local(p: np.ndarray, pose: tuple[np.ndarray, np.ndarray], columns: list[int]) -> np.ndarray:
    """Markers ``columns`` of ``p`` (T, M, 3) in a segment's frame ``pose``, (T, k, 3) m."""
    r, o = pose
    return np.einsum("tji,tmj->tmi", r, p[:, columns] - o[:, None, :])


def _inner_carried_fit(
    x: np.ndarray, regularisation: float, extra: np.ndarray | None = None
) -> dict[str, Any] | None:
    """A joint carried by one of its own distal segment's markers, in the parent's frame.

    ``x`` (T, k, 3), k >= 2: the distal segment's markers in the parent's frame. A
    shoulder marker (``LSHO``) can stay rigid with its upper arm within the rigid
    tolerance when the arm hardly moves, and yet move with the shoulder girdle: the
    joint then moves with it. The marker that moves least in the parent's frame is taken
    as the carrier (index ``"carrier"`` into ``x``'s markers) and the others are fitted
    relative to it (:func:`_fit_centre`). ``extra`` (T, j, 3): further points of the
    segment fitted with them, such as its distal joint's centre (an elbow 300 mm from the
    shoulder turns on a sphere about it that a nearby upper-arm marker, nearly at a
    constant distance from the shoulder marker, leaves loose).
    """
    motion = np.sqrt(np.nanmean(np.sum((x - np.nanmean(x, axis=0)) ** 2, axis=-1), axis=0))
    if x.shape[1] < 2 or not np.isfinite(motion).all():
        return None
    c = int(np.argmin(motion))
    rel = np.delete(x, c, axis=1) - x[:, c : c + 1]
    if extra is not None:
        rel = np.concatenate([rel, extra - x[:, c : c + 1]], axis=1)
    fit = _fit_centre(rel, regularisation)
    if fit is None:
        return None
    # A rigid segment's markers all lie on spheres about any one of them: a centre at the
    # carrier is that trivial solution, not a joint. Keep the centre only where it lies
    # beyond two standard errors (along the offset) from the carrier.
    offset = float(np.linalg.norm(fit["centre"]))
    se = np.where(np.isfinite(fit["se"]), fit["se"], 0.0)
    if offset == 0.0:
        return None
    along = np.asarray(fit["directions"]).T @ (np.asarray(fit["centre"]) / offset)
    if not offset > 2.0 * float(np.sqrt(np.sum((along * se) ** 2))):
        return None
    mean = np.nanmean(x[:, c], axis=0)
    return {
        **fit,
        "centre": fit["centre"] + mean,
        "b_min": fit["b_min"] + fit["m_min"] * float(mean @ fit["axis"]),
        "carrier": c,
        "carrier_mean": mean,
    }


def _refine(
    joints: list[dict[str, Any]],
    groups: list[list[int]],
    labels: list[str],
    p: np.ndarray,
    poses: dict[int, tuple[np.ndarray, np.ndarray]],
    column: dict[str, int],
    names: set[str],
    *,
    regularisation: float,
    max_residual: float,
    min_motion: float,
    min_rotation: float,
    axis_prior: float,
    root: int,
) -> None:
    """Refit the joints that the data determine poorly, parents first (in place).

    A joint on the body's ``root`` segment (a girdle's: shoulder, hip) placed at a marker
    (no fit), whose distal segment turns less than ``min_rotation`` degrees about it, or
    whose distal segment has no frame, is refitted in the root's frame, carried
    by the distal segment's marker that moves least there (:func:`_inner_carried_fit`);
    the refit is kept when it passes the same checks as a link (relative residual below
    ``max_residual``, movement above ``min_motion``, rotation above ``min_rotation``).
    That marker moves with the joint, not with its segment, so the segment's other joints
    are then refitted without it.
    """
    girdle: dict[int, int] = {}  # segment -> its marker that carries the joint it hangs from
    for index, joint in enumerate(joints):
        parent, child = joint["parent"], joint["child"]
        weak = joint["placed"] or not joint["rotation"] >= min_rotation
        girdle_joint = parent == root and parent in poses and len(groups[child]) >= 2
        if girdle_joint and (weak or child not in poses):
            x = _local(p, poses[parent], groups[child])
            fit = _inner_carried_fit(x, regularisation)
            if (
                fit is not None
                and fit["quality"] < max_residual
                and fit["motion"] > min_motion
                and fit["rotation"] >= min_rotation / 2.0  # the distal joint may add more
                and (weak or _nearer(fit, joint, x, poses, p, column))
            ):
                carrier = groups[child][fit["carrier"]]
                girdle[child] = carrier
                _use_fit(joint, fit, parent, labels[carrier])
                _place_on_axis(joints, fit, axis_prior, p, poses, column, index)
                continue
        frame = joint["frame"]
        other = child if frame == parent else parent
        if joint["placed"] or not {frame, other} & set(girdle):
            continue
        if frame in girdle:  # the frame's own markers include one that is not rigid with it
            frame, other = other, frame
            if frame not in poses or frame in girdle:
                continue
        members = [i for i in groups[other] if i != girdle.get(other)]
        fit = _fit_centre(_local(p, poses[frame], members), regularisation)
        if fit is None or not (fit["quality"] < max_residual and fit["motion"] > min_motion):
            continue
        _use_fit(joint, fit, frame, None)
        _place_on_axis(joints, fit, axis_prior, p, poses, column, index)
        if parent not in girdle:
            continue
        # The joint above, carried by the girdle marker, is refitted with this joint's
        # centre as a point of its segment; then this one is placed again from it. The
        # two depend on each other (the elbow's place along its axis comes from the
        # shoulder), so this is repeated a few times.
        (up,) = [k for k, j in enumerate(joints[:index]) if j["child"] == parent]
        above = joints[up]
        r, o = poses[above["frame"]]
        # The first pass is kept (the elbow, 300 mm from the shoulder, fixes it better
        # than a nearby marker); each further one while it lowers the relative residual.
        best = (dict(above, quality=np.inf), dict(joint))
        for _ in range(_COUPLED_PASSES):
            centre = np.einsum("tji,tj->ti", r, _world(joint, p, poses, column) - o)
            again = _inner_carried_fit(
                _local(p, poses[above["frame"]], groups[parent]), regularisation, centre[:, None]
            )
            if (
                again is None
                or groups[parent][again["carrier"]] != girdle[parent]
                or not again["quality"] < min(max_residual, best[0]["quality"])
                or not again["rotation"] >= min_rotation / 2.0
            ):
                break
            _use_fit(above, again, above["frame"], labels[girdle[parent]])
            _place_on_axis(joints, again, axis_prior, p, poses, column, up)
            _use_fit(joint, fit, frame, None)
            _place_on_axis(joints, fit, axis_prior, p, poses, column, index)
            best = (dict(above), dict(joint))
        above.update(best[0])
        joint.update(best[1])


def _nearer(
    fit: dict[str, Any],
    joint: dict[str, Any],
    x: np.ndarray,
    poses: dict[int, tuple[np.ndarray, np.ndarray]],
    p: np.ndarray,
    column: dict[str, int],
) -> bool:
    """Whether a carried refit's centre lies nearer its segment's markers than the joint's.

    ``x``: the distal segment's markers in the parent's frame. A segment of two markers
    moving little fits a far centre as well as a near one (a large sphere through a short
    arc): a joint sits at its segment, so the nearer of two acceptable centres is kept.
    """
    seen = np.nanmean(x, axis=0)
    r, o = poses[joint["parent"]]
    now = np.nanmean(np.einsum("tji,tj->ti", r, _world(joint, p, poses, column) - o), axis=0)
    mine = float(np.min(np.linalg.norm(seen - fit["centre"], axis=-1)))
    return bool(mine < float(np.min(np.linalg.norm(seen - now, axis=-1))))


def _split_half(
    x: np.ndarray, regularisation: float, free: np.ndarray | None
) -> tuple[float, float]:
    """Distance between the centres fitted on the first and the second half of ``x``.

    ``x`` (T, k, 3) in runs of three frames; the component along ``free`` (a direction
    the prior placed) is left out. Returns the distance (m) and the same in standard
    errors of the difference along it (each half's standard errors in the directions its
    data fix, a direction they do not fix counting 0). Both infinite when a half gives no
    fit.
    """
    half = 3 * (len(x) // 6)
    first, second = _fit_centre(x[:half], regularisation), _fit_centre(x[half:], regularisation)
    if first is None or second is None:
        return float("inf"), float("inf")
    d = np.asarray(first["centre"]) - np.asarray(second["centre"])
    if free is not None:
        d = d - float(d @ free) * free
    distance = float(np.linalg.norm(d))
    if distance == 0.0:
        return 0.0, 0.0
    variance = 0.0
    for fit in (first, second):
        se = np.where(np.isfinite(fit["se"]), fit["se"], 0.0)
        along = np.asarray(fit["directions"]).T @ (d / distance)
        variance += float(np.sum((along * se) ** 2))
    return distance, distance / np.sqrt(variance) if variance > 0 else float("inf")


def _assess(
    joint: dict[str, Any],
    *,
    min_rotation: float,
    max_residual: float,
    prior: float,
    regularisation: float,
    max_split: float,
) -> dict[str, Any]:
    """How a joint's centre was estimated and how well the data determine it.

    Returns ``estimate`` (``"fitted"``; ``"fitted, axis from prior"`` where the prior
    gave at least half of the coordinate along the weakest direction; ``"placed at
    marker"`` without a fit), ``uncertainty`` (m: the largest standard error of the
    directions the data fix, runs of three frames counted as independent, so a lower
    bound where the residual is smooth; NaN for a placed joint), ``axis_uncertainty``
    (the prior's standard deviation ``prior`` where it placed the weakest direction, m,
    else NaN), ``split`` (distance between the centres fitted on the two halves of the
    trial, m, :func:`_split_half`), ``split_z`` (that distance in standard errors) and
    ``determined`` (fitted, rotation of at least ``min_rotation`` degrees, relative
    residual below ``max_residual``, halves within ``max_split`` standard errors).
    """
    if joint["placed"]:
        nan = float("nan")
        joint.pop("data", None)
        return {
            "estimate": "placed at marker",
            "uncertainty": nan,
            "axis_uncertainty": nan,
            "split": nan,
            "split_z": nan,
            "determined": False,
        }
    se = np.asarray(joint["se"], dtype=float)
    from_prior = joint.get("prior_weight", 0.0) >= 0.5 or not np.isfinite(se[0])
    data = se[1:] if from_prior else se
    uncertainty = float(np.max(data[np.isfinite(data)], initial=0.0))
    x = joint.pop("data", None)
    free = np.asarray(joint["axis"], dtype=float) if from_prior else None
    split, split_z = (float("nan"),) * 2 if x is None else _split_half(x, regularisation, free)
    determined = bool(
        joint["rotation"] >= min_rotation
        and joint["quality"] < max_residual
        and not split_z > max_split
    )
    return {
        "estimate": "fitted, axis from prior" if from_prior else "fitted",
        "uncertainty": uncertainty,
        "axis_uncertainty": prior if from_prior else float("nan"),
        "split": split,
        "split_z": split_z,
        "determined": determined,
    }


def describe_joint(joint: dict[str, Any]) -> str:
    """One line on how an inferred joint's centre was estimated and how well.

    Parameters
    ----------
    joint : dict
        One of :attr:`InferredBody.joints`.

    Returns
    -------
    str
        ``NAME: estimate[, carried by MARKER]; rotation X deg, residual Y mm, ±Z mm,
        halves D mm (S SE) apart`` (the centres fitted on the trial's two halves),
        ending ``POORLY DETERMINED`` when the data do not fix the centre.

    Examples
    --------
    >>> import kinelab
    >>> from kinelab.joint_centres.functional import infer_body
    >>> body = infer_body(kinelab.synthetic_dancer(duration=20.0).positions)
    >>> describe_joint(body.joints[0])
    ... # doctest: +NORMALIZE_WHITESPACE
    'RBAK_jc: fitted, carried by RSHO; rotation 62 deg, residual 0.2 mm, ±0.4 mm,
    halves 2 mm (1.1 SE) apart'
    """
    text = f"{joint['name']}: {joint['estimate']}"
    if joint.get("carrier") is not None:
        text += f", carried by {joint['carrier']}"
    if not joint["placed"]:
        text += (
            f"; rotation {joint['rotation']:.0f} deg, residual {joint['residual'] * 1000:.1f} mm,"
            f" ±{joint['uncertainty'] * 1000:.1f} mm, halves {joint['split'] * 1000:.0f} mm"
            f" ({joint['split_z']:.1f} SE) apart"
        )
        if np.isfinite(joint["axis_uncertainty"]):
            text += f" (±{joint['axis_uncertainty'] * 1000:.0f} mm along the axis: prior)"
    if not joint["determined"]:
        text += "; POORLY DETERMINED"
    return text


def describe_inferred(ds: xr.Dataset, /, verdict: BodyVerdict | None = None) -> str:
    """What ``kinelab info`` prints about the body inferred from a recording's motion.

    Parameters
    ----------
    ds : xarray.Dataset
        Marker positions.
    verdict : BodyVerdict, optional
        :func:`auto_body` of ``ds``, if computed already.

    Returns
    -------
    str
        A heading, then one line per joint (:func:`describe_joint`), the markers left
        out (props by label or static, as ``--joints inferred`` leaves them out, and
        segments no joint reaches) and what ``--joints auto`` makes of it when no rule
        fits the labels (:func:`auto_body`); or one line saying why no body can be
        inferred.

    Examples
    --------
    >>> import kinelab
    >>> print(describe_inferred(kinelab.synthetic_dancer(duration=20.0).positions))
    ... # doctest: +ELLIPSIS
    inferred body (experimental, --joints inferred): 5 segments, 3 joints
      RBAK_jc: fitted, carried by RSHO; rotation 62 deg, ...
    --joints auto, when no rule fits the labels: uses this body: 6 joints ...
    """
    if verdict is None:
        verdict = auto_body(ds)
    body, props = verdict.body, verdict.props
    if body is None:
        return (
            f"inferred body (experimental, --joints inferred): none: {verdict.reasons[0]}\n"
            "--joints auto, when no rule fits the labels: the markers as joints (no body)"
        )
    lines = [
        f"inferred body (experimental, --joints inferred): {len(body.segments)} segments, "
        f"{len(body.joints)} joints"
    ]
    lines += [f"  {describe_joint(j)}" for j in body.joints]
    if props:
        shown = ", ".join(f"{k} ({v})" for k, v in props.items())
        lines.append(f"  left out (not the body): {shown}")
    if body.unattached:
        lines.append(f"  left out (no joint reaches them): {', '.join(body.unattached)}")
    if verdict.accepted:
        choice = "uses this body: " + verdict.summary()[len("used: ") :]
    else:
        choice = "the markers as joints; this body is " + verdict.summary()
    lines.append(f"--joints auto, when no rule fits the labels: {choice}")
    return "\n".join(lines)


@dataclass(frozen=True)
class BodyVerdict:
    """What ``model="auto"`` makes of the body inferred from a recording (:func:`auto_body`).

    Attributes
    ----------
    body : InferredBody or None
        The body inferred from the markers left after the props (None: none can be).
    props : dict
        The markers left out first (label → reason, as
        :func:`kinelab.joint_centres.props.drop_props`).
    reasons : tuple of str
        Why ``auto`` refuses the body, one per failed check; empty when it is used.
    frames : int
        Frames of the trial read to decide.
    """

    body: InferredBody | None
    props: dict[str, str]
    reasons: tuple[str, ...]
    frames: int

    @property
    def accepted(self) -> bool:
        """Whether ``model="auto"`` uses the body (one was inferred and passed every check)."""
        return self.body is not None and not self.reasons

    def summary(self) -> str:
        """One line: ``used: N joints ...`` or ``refused: REASON; REASON``.

        Returns
        -------
        str

        Examples
        --------
        >>> BodyVerdict(None, {}, ("no body: too few markers",), 10).summary()
        'refused: no body: too few markers'
        """
        if not self.accepted:
            return "refused: " + "; ".join(self.reasons)
        assert self.body is not None
        body = self.body
        count = len(body.roots) + len(body.joints) + len(body.ends)
        return (
            f"used: {count} joints ({len(body.joints)} fitted centres, "
            f"{len(body.ends)} end points), one skeleton, every joint determined, every "
            "moving marker on a segment of it"
        )


def auto_body(
    ds: xr.Dataset,
    /,
    *,
    min_joints: int = DEFAULTS.body_min_joints,
    max_bone: float = DEFAULTS.body_max_bone,
    **kwargs: Any,
) -> BodyVerdict:
    """The body ``model="auto"`` infers from the motion when no rule fits, and its verdict.

    Parameters
    ----------
    ds : xarray.Dataset
        Marker positions, in memory or dask-backed.
    min_joints : int, default 3
        Fewest joints (roots, fitted centres and end points) for the body to be used.
    **kwargs
        Keywords of :func:`infer_body`.

    Returns
    -------
    BodyVerdict
        The props left out, the body (or None) and the reasons to refuse it (none: used).

    Notes
    -----
    **Frames read.** Only the frames the props' motion tests read
    (:func:`kinelab.joint_centres.props.motion_frames`, at most 2000) and those
    :func:`infer_body` fits (at most 3000, runs of three): a subsample of at most 5000
    frames, loaded once, so a dask-backed trial (the chunked path) is never loaded whole
    and gets exactly the props and the body of the same trial in memory.

    **The checks**, in this order, each adding a reason when it fails:

    1. a body is inferred at all (three rigid markers and two segments sharing a joint);
    2. it has at least ``min_joints`` joints;
    3. its skeleton is one tree (a body in pieces has no chain between them);
    4. no joint is poorly determined (``joint["determined"]``: rotation, residual, the
       centres fitted on the trial's halves; a joint placed at a marker is not
       determined);
    5. coverage: every moving marker left after the props belongs to a segment of the
       skeleton or carries one of its joints (a moving cluster no segment explains is a
       limb the body lacks);
    6. no joint hangs from a segment of one marker. Such a segment has no orientation of
       its own, so the limb beyond its marker has no segment either: on vMCI
       ``subject2_run1`` the arm between the shoulder and the hand carries a single
       ``Elbow`` marker, the body goes shoulder → that marker's segment → the hand, and
       the elbow, where the arm bends, is no joint of it (195 mm from every inferred
       joint).

    What the checks cannot see: a joint found in the right pair of segments but at the
    wrong place within what its fit's standard errors and the halves allow, and a limb
    whose segments never move relative to each other (one segment, no joint: the
    synthetic dancer's still legs belong to the trunk).

    Examples
    --------
    >>> import kinelab
    >>> rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    >>> verdict = auto_body(rec.positions)
    >>> verdict.accepted, len(verdict.body.joints)
    (True, 3)
    >>> auto_body(rec.positions.isel(time=slice(0, 5))).summary()[:27]
    'refused: no body inferred: '
    """
    validate_positions(ds)
    n = ds.sizes["time"]
    props, fit, read = _body_sample(ds)
    if fit.sizes["time"] < 3:
        why = f"no body inferred: {n} frame(s), too few to see the motion"
        return BodyVerdict(None, props, (why,), read)
    try:
        with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)  # empty markers' NaN means
            body = infer_body(fit, **kwargs)
            bones = _bones(body, fit)
    except KinelabError as error:
        why = str(error).split(": ", 1)[-1]
        return BodyVerdict(None, props, (f"no body inferred: {why}",), read)
    seen = np.isfinite(np.asarray(fit["position"].values)).any(axis=(0, 2))
    empty = {str(m) for m, any_seen in zip(fit["marker"].values, seen, strict=True) if not any_seen}
    reasons = _refusals(body, min_joints, bones, max_bone, empty)
    return BodyVerdict(body, props, tuple(reasons), read)


def _body_sample(ds: xr.Dataset) -> tuple[dict[str, str], xr.Dataset, int]:
    """The props of ``ds``, the frames a body is fitted on without them, and frames read.

    The one subsample of :func:`auto_body` and :func:`trial_body` (see the former's Notes):
    the frames of the props' motion tests and those :func:`infer_body` fits, loaded once
    (a dask-backed ``ds`` is computed at these frames only). The props are
    :func:`kinelab.joint_centres.props.drop_props` of the whole trial, and
    ``infer_body(fit)`` is ``infer_body`` of the whole trial without them (its fit reads
    these frames only), bit for bit. ``fit`` has times ``1 / rate`` apart; ``ds`` must
    have been validated.
    """
    from kinelab.joint_centres.props import drop_props, motion_frames

    n = ds.sizes["time"]
    looked, fitted = motion_frames(n), _fit_frames(n)
    frames = np.union1d(looked, fitted).astype(int)
    sub = ds.isel(time=frames)
    if not isinstance(sub["position"].data, np.ndarray):
        sub = sub.compute()
    _, props = drop_props(_regular(sub.isel(time=np.searchsorted(frames, looked))))
    labels = [str(m) for m in ds["marker"].values]
    keep = [i for i, m in enumerate(labels) if m not in props]
    fit = _regular(sub.isel(time=np.searchsorted(frames, fitted), marker=keep))
    return props, fit, len(frames)


def trial_body(ds: xr.Dataset, /, **kwargs: Any) -> tuple[InferredBody, dict[str, str]]:
    """The body ``model="inferred"`` uses, and the props it leaves out first.

    What ``joint_centres(ds, model="inferred")`` infers (the props by label or static,
    :func:`kinelab.joint_centres.props.drop_props`, then :func:`infer_body` of the other
    markers), read from the subsample of frames of :func:`auto_body` only, without
    :func:`auto_body`'s checks: ``"inferred"`` uses the body whatever they say. This is how
    the chunked path (:mod:`kinelab.chunked`) gets, without loading a dask-backed trial,
    the body and props of the same trial in memory.

    Parameters
    ----------
    ds : xarray.Dataset
        Marker positions, in memory or dask-backed.
    **kwargs
        Keywords of :func:`infer_body`.

    Returns
    -------
    tuple of (InferredBody, dict)
        The body, and the props (label → reason, as
        :func:`kinelab.joint_centres.props.find_props`).

    Raises
    ------
    kinelab.KinelabError
        As :func:`infer_body` of the trial, when no body can be inferred.

    Examples
    --------
    >>> import kinelab
    >>> rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    >>> body, props = trial_body(rec.positions.chunk({"marker": 5}))
    >>> body_joint_names(body), props
    (['root', 'RBAK_jc', 'C7_jc', 'RFRM_jc', 'RFHD', 'RFIN'], {})
    """
    from kinelab.joint_centres.props import without_markers

    validate_positions(ds)
    props, fit, _ = _body_sample(ds)
    if fit.sizes["time"] < 3:  # (too short to subsample: the trial itself, as in memory)
        fit = without_markers(ds, props).compute()
    return infer_body(fit, **kwargs), props


def _bones(body: InferredBody, ds: xr.Dataset) -> list[tuple[str, str, float]]:
    """How much each segment's length changes: ``(joint, point, spread m)`` per pair.

    For each joint, the segment hanging from it (its child) and the points of that
    segment: its markers and the centres of the joints hanging from it. Each point's
    distance to the joint's centre should stay constant (a bone's length); its spread is
    the 95th minus the 5th percentile over the frames of ``ds``, m.
    """
    scale = _metres(ds)
    labels = [str(m) for m in ds["marker"].values]
    index = {m: i for i, m in enumerate(labels)}
    p = np.asarray(ds["position"].values, dtype=float) * scale
    p = np.where(np.isfinite(p), p, np.nan)
    frames = {j["frame"] for j in body.joints}
    poses = {
        k: _poses(p[:, [index[m] for m in body.segments[k]]], body.references[k]) for k in frames
    }
    world = {j["name"]: _world(j, p, poses, index) for j in body.joints}
    out = []
    for joint in body.joints:
        points = {m: p[:, index[m]] for m in body.segments[joint["child"]]}
        below = [j["name"] for j in body.joints if j["parent"] == joint["child"]]
        points.update({name: world[name] for name in below})
        for name, x in points.items():
            d = np.linalg.norm(x - world[joint["name"]], axis=-1)
            d = d[np.isfinite(d)]
            if d.size >= 10:
                lo, hi = np.percentile(d, [5, 95])
                out.append((joint["name"], name, float(hi - lo)))
    return out


def _regular(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` (a subsample of frames) with times 1 / rate apart, as a recording's are."""
    rate = float(ds.attrs["rate"])
    return ds.assign_coords(time=np.arange(ds.sizes["time"]) / rate)


def _refusals(
    body: InferredBody,
    min_joints: int,
    bones: list[tuple[str, str, float]],
    max_bone: float,
    empty: set[str],
) -> list[str]:
    """The checks of :func:`auto_body` (2-6) that ``body`` fails, one sentence each.

    ``bones``: :func:`_bones`; ``empty``: labels without a sample in the frames fitted.
    """
    reasons = []
    count = len(body.roots) + len(body.joints) + len(body.ends)
    if count < min_joints:
        reasons.append(f"{count} joint(s), fewer than {min_joints}")
    if len(body.roots) > 1:
        reasons.append(f"its skeleton is in {len(body.roots)} pieces")
    poor = [j["name"] for j in body.joints if not j["determined"]]
    if poor:
        reasons.append(
            f"{len(poor)} of {len(body.joints)} joints poorly determined ({_listed(poor)})"
        )
    loose = [m for m in body.unattached if m not in empty]  # (an empty marker is no limb)
    if loose:
        reasons.append(
            f"{len(loose)} moving marker(s) on no segment of its skeleton "
            f"({_listed(loose)}): a limb it lacks"
        )
    worst: dict[str, tuple[str, float]] = {}
    for joint, other, size in bones:
        if size > max_bone and size > worst.get(joint, ("", 0.0))[1]:
            worst[joint] = (other, size)
    if worst:
        bent = [f"{j} to {o} by {size * 1000:.0f} mm" for j, (o, size) in worst.items()]
        reasons.append(
            f"a segment's length changes (the distance from {_listed(bent, 3)}, more than "
            f"{max_bone * 1000:g} mm): it bends, a joint is missing in it"
        )
    return reasons


def _listed(names: list[str], most: int = 6) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def _use_fit(joint: dict[str, Any], fit: dict[str, Any], frame: int, carrier: str | None) -> None:
    """Replace a joint's estimate by ``fit`` in segment ``frame`` (in place)."""
    joint.update(
        frame=frame,
        local=np.asarray(fit["centre"], dtype=float),
        quality=float(fit["quality"]),
        hinge=fit["hinge"],
        placed=False,
        carrier=carrier,
        carrier_mean=fit.get("carrier_mean") if carrier is not None else None,
        rotation=float(fit["rotation"]),
        residual=float(fit["excess"]),
        se=np.asarray(fit["se"], dtype=float),
        axis=fit["axis"],
        data=fit.get("data"),
        prior_weight=0.0,
        refitted=True,
    )


def _joint_name(
    centre: np.ndarray, group: list[int], ref: np.ndarray, labels: list[str], taken: set[str]
) -> str:
    """``<nearest marker of the frame segment>_jc``, unique among ``taken`` (added to it)."""
    nearest = labels[group[int(np.argmin(np.linalg.norm(ref - centre, axis=-1)))]]
    name = f"{nearest}_jc"
    n = 2
    while name in taken:
        name, n = f"{nearest}_jc{n}", n + 1
    taken.add(name)
    return name


def _end_points(joints, groups, labels, refs, p, poses) -> tuple[tuple[str, int, str], ...]:
    """The marker of each leaf segment farthest from the joint it hangs from."""
    column = {m: i for i, m in enumerate(labels)}
    parents = {j["parent"] for j in joints}
    out = []
    for j in joints:
        leaf = j["child"]
        if leaf in parents:
            continue
        world = _world(j, p, poses, column)
        d = np.nanmedian(np.linalg.norm(p[:, groups[leaf]] - world[:, None, :], axis=-1), axis=0)
        if not np.isfinite(d).any():
            continue
        marker = labels[groups[leaf][int(np.nanargmax(d))]]
        out.append((marker, leaf, marker))
    return tuple(out)


def _world(joint: dict[str, Any], p: np.ndarray, poses: dict, column: dict[str, int]) -> np.ndarray:
    """A joint centre's trajectory (T, 3), m: fixed in its frame, or moved by its carrier.

    A carried centre (:func:`_carried_fit`) follows its carrier marker's deviation from
    its mean position in the frame (none where the carrier is not seen).
    """
    r, o = poses[joint["frame"]]
    local = np.broadcast_to(joint["local"], o.shape)
    if joint.get("carrier") is not None:
        seen = np.einsum("tji,tj->ti", r, p[:, column[joint["carrier"]]] - o)
        move = seen - joint["carrier_mean"]
        local = local + np.where(np.isfinite(move), move, 0.0)
    return np.einsum("tij,tj->ti", r, local) + o


def _sources(body: InferredBody) -> list[str]:
    """``attrs["joint_markers"]`` of an inferred body's joints: what each comes from."""
    sources = [f"{body.root_name(k)}={'+'.join(body.segments[k])}" for k in body.roots]
    for j in body.joints:
        carrier = "" if j.get("carrier") is None else f"; moved by {j['carrier']}"
        sources.append(f"{j['name']}=centre({'+'.join(body.segments[j['frame']])}{carrier})")
    sources += [f"{name}={marker}" for name, _, marker in body.ends]
    return sources


def body_joint_names(body: InferredBody, /) -> list[str]:
    """The joints of an inferred body, in output order: roots, fitted centres, end points.

    Parameters
    ----------
    body : InferredBody

    Returns
    -------
    list of str

    Examples
    --------
    >>> import kinelab
    >>> body = infer_body(kinelab.synthetic_dancer(duration=20.0).positions)
    >>> body_joint_names(body)
    ['root', 'RBAK_jc', 'C7_jc', 'RFRM_jc', 'RFHD', 'RFIN']
    """
    names = [body.root_name(k) for k in body.roots]
    return names + [j["name"] for j in body.joints] + [name for name, _, _ in body.ends]


def body_joint_positions(
    body: InferredBody, positions: np.ndarray, labels: list[str], /, *, scale: float
) -> tuple[list[str], np.ndarray]:
    """An inferred body's joint centres from marker positions, frame by frame (numpy).

    What :func:`inferred_joint_centres` computes, on plain arrays: the frames need not be
    those the body was inferred from (a body fitted on a recording, applied to a live
    stream of the same markers: :func:`kinelab.joint_centres.plan.joint_plan`).

    Parameters
    ----------
    body : InferredBody
        From :func:`infer_body` or :func:`auto_body`.
    positions : numpy.ndarray, shape (n_frames, n_markers, 3)
        Marker positions in the data's units (NaN for a missing sample).
    labels : list of str
        The markers' labels, in the order of the second axis.
    scale : float
        Metres per data unit (0.001 for mm).

    Returns
    -------
    tuple of (list of str, numpy.ndarray)
        The joint names (:func:`body_joint_names`) and their positions (n_frames,
        n_joints, 3), in the data's units.

    Raises
    ------
    kinelab.KinelabError
        If a marker the body needs is not among ``labels``.

    Examples
    --------
    >>> import kinelab
    >>> ds = kinelab.synthetic_dancer(duration=20.0).positions
    >>> body = infer_body(ds)
    >>> labels = [str(m) for m in ds["marker"].values]
    >>> names, x = body_joint_positions(body, ds["position"].values[:5], labels, scale=1e-3)
    >>> x.shape
    (5, 6, 3)
    """
    index = {m: i for i, m in enumerate(labels)}
    needed = [m for g in body.segments for m in g] + [
        j["carrier"] for j in body.joints if j.get("carrier") is not None
    ]
    missing = [m for m in needed if m not in index]
    if missing:
        raise KinelabError(f"the inferred body needs markers {missing[:5]}")
    p = np.asarray(positions, dtype=float) * scale
    p = np.where(np.isfinite(p), p, np.nan)
    frames = {j["frame"] for j in body.joints} | set(body.roots)
    poses = {
        k: _poses(p[:, [index[m] for m in body.segments[k]]], body.references[k]) for k in frames
    }
    data = [poses[k][1] for k in body.roots]  # each tree's root: its segment's centroid
    data += [_world(j, p, poses, index) for j in body.joints]
    data += [p[:, index[marker]] for _, _, marker in body.ends]
    return body_joint_names(body), np.stack(data, axis=1) / scale


def inferred_joint_centres(
    ds: xr.Dataset, /, body: InferredBody | None = None, **kwargs: Any
) -> xr.Dataset:
    """Joint centres of an inferred body (:func:`infer_body`), in ``ds``'s units.

    Parameters
    ----------
    ds : xarray.Dataset
        Marker positions.
    body : InferredBody, optional
        From :func:`infer_body` (of this or another trial of the same markers); default:
        inferred from ``ds`` with ``kwargs``.
    **kwargs
        Keywords of :func:`infer_body`.

    Returns
    -------
    xarray.Dataset
        Joints ``"root"``, one per link and the end points, with ``attrs["joint_model"]
        == "inferred"``, ``skeleton_edges`` and ``joint_markers`` (each joint's segment).

    Examples
    --------
    >>> import kinelab
    >>> rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    >>> joints = inferred_joint_centres(rec.positions)
    >>> list(joints.marker.values)
    ['root', 'RBAK_jc', 'C7_jc', 'RFRM_jc', 'RFHD', 'RFIN']
    >>> joints.attrs["joint_model"], joints.attrs["skeleton_edges"][:3]
    ('inferred', ['root>RBAK_jc', 'root>C7_jc', 'RBAK_jc>RFRM_jc'])
    """
    validate_positions(ds)
    if body is None:
        body = infer_body(ds, **kwargs)
    scale = _metres(ds)
    labels = [str(m) for m in ds["marker"].values]
    try:
        names, out = body_joint_positions(body, ds["position"].values, labels, scale=scale)
    except KinelabError as error:
        raise KinelabError(f"{_where(ds)}: {error}") from None
    sources = _sources(body)
    attrs = {k: v for k, v in ds.attrs.items() if k not in ("joint_markers", "joint_measurements")}
    attrs.update(
        kind="joints",
        joint_model=INFERRED_NAME,
        skeleton_edges=body.skeleton().to_attr(),
        joint_markers=sources,
        joint_quality=[describe_joint(j) for j in body.joints],
    )
    from kinelab.joint_centres import _SKIPPED_UNREPORTED  # (the chunked path's tasks)

    poor = [j["name"] for j in body.joints if not j["determined"]]
    if poor and not _SKIPPED_UNREPORTED.get():  # else its probe has said it, once
        warnings.warn(
            f"{_where(ds)}: inferred joint centres poorly determined by the motion (too "
            f"little rotation, a loose fit, the trial's halves disagreeing, or placed at a "
            f"marker): {', '.join(poor)}; "
            "see attrs['joint_quality'] or `kinelab info`",
            KinelabWarning,
            stacklevel=2,
        )
    return derived_positions(ds, out, names, attrs=attrs)

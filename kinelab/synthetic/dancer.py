r"""The synthetic dancer: realistic marker recordings with known truth.

:func:`synthetic_dancer` simulates a standing person wearing the Vicon Plug-in Gait (PiG)
full-body marker set (39 markers) who makes random goal-directed reaches with the right hand
while the head nods (and, optionally, the left hand reaches) now and then. It returns the
markers (with noise and occlusion gaps), the **true** joint-centre trajectories and a table of
every independent movement, so each stage of the pipeline can be checked against numbers
that are known exactly.

Coordinate system and body
--------------------------
Lab frame, millimetres, **z up**; the subject faces **+y**, so **+x is the subject's right**.
The origin is on the floor midway between the ankles. Stature is 1.70 m (top of the head at
z = 1700 mm). Every constant below lives in :data:`GEOMETRY` (a :class:`BodyGeometry`); the
numbers quoted are its defaults. "Lateral" means +x on the right side and -x on the left;
``r`` = 7 mm is the marker radius (14 mm markers, as in PiG).

Neutral pose (body frame, before sway), joint centres:

===========  ==========================================================================
Joint        Position / definition
===========  ==========================================================================
RHip, LHip   ``HJC = mid-ASIS + R_pelvis @ (±(0.33 PW + 7.3), -(0.24 PD + 9.9),
             -(0.30 PW + 10.9))`` — Harrington et al. (2007) regression, pelvis frame
             axes (lateral right, anterior, superior), PW = |RASI - LASI| = 240 mm,
             PD = |mid-ASIS - mid-PSIS| = 170 mm, giving (±86.5, -50.7, -82.9) mm.
             The pelvis is tilted anteriorly by 12° (PSIS 35 mm above ASIS). HJC sits at
             (±86.5, 0, 885). (The Davis/PiG formula with leg length ASIS-to-malleolus
             ≈ 880 mm, ASIS-trochanter 0.1288 LL - 48.56 and marker radius 7 gives a
             centre ≈ 15 mm from this one.)
Pelvis       midpoint of RHip and LHip: (0, 0, 885).
RKnee, LKnee straight below the hip: (±86.5, 0, 485) (thigh 400 mm).
RAnkle,      straight below the knee: (±86.5, 0, 75) (shank 410 mm).
LAnkle
RToe, LToe   ankle + (0, 135, -55): (±86.5, 135, 20) (second metatarsal head).
Thorax       centroid of C7, T10, CLAV, STRN: (0, 15, 1320).
Neck         midpoint of C7 and CLAV: (0, 12.5, 1415).
Head         centroid of LFHD, RFHD, LBHD, RBHD: (0, 25, 1600). (PiG's head *origin* is
             the midpoint of the two front markers, 65 mm anterior to this point.)
RShoulder,   (±175, 0, 1360) at rest. The right shoulder moves with the arm (girdle
LShoulder    motion): ``S = S0 + G * (H - H_ref)``, G = (0.04, 0.08, 0.10) per axis,
             H = hand position, H_ref = centre of the reach region (left: the rest hand).
RElbow,      2-link analytic inverse kinematics from the shoulder to the hand
LElbow       (upper arm 300 mm, elbow-to-hand 350 mm), elbow on the circle of solutions
             at swivel angle φ from its lowest point, φ = 20° + 30°/m * (H_z - S0_z)
             + slow drift of at most 3° (right); positive φ swings the elbow outwards.
RWrist,      on the elbow-hand line, 270 mm from the elbow (forearm 270 mm); the
LWrist       hand is rigid with the forearm.
RHand, LHand 80 mm beyond the wrist on the same line (hand length 80 mm).
===========  ==========================================================================

Markers, relative to the joint centres (all exact in the noiseless data):

======================  ===================================================================
Marker                  Relation
======================  ===================================================================
LFHD RFHD LBHD RBHD     head frame (rigid with the head, nodding with it) offsets from Head:
                        RFHD (75, 65, 20), LFHD (-75, 65, 20), RBHD (70, -65, -20),
                        LBHD (-70, -65, -20); their centroid is Head.
C7 T10 CLAV STRN        Thorax + (0, -85, 125), (0, -120, -85), (0, 80, 65), (0, 125, -105).
RBAK                    Thorax + (80, -125, -10) (right scapula, asymmetric).
RSHO LSHO               45 mm above the shoulder centre along the trunk's up axis
                        (shoulder offset 38 mm + r); moves with the girdle.
RASI LASI               pelvis frame (origin mid-ASIS, lateral, anterior, superior):
                        (±PW/2, 0, 0) = (±120, 0, 0).
RPSI LPSI               pelvis frame (±45, -PD, 0) = (±45, -170, 0).
RTHI LTHI               HJC + 0.6 (KJC - HJC) + 75 mm lateral (coronal plane of the thigh,
                        so the hip-thigh-knee plane holds the knee axis, as PiG assumes).
RKNE LKNE               KJC + 57 mm lateral: (knee width 100 + 2 r) / 2.
RTIB LTIB               KJC + 0.6 (AJC - KJC) + 55 mm lateral.
RANK LANK               AJC + 42 mm lateral: (ankle width 70 + 2 r) / 2.
RHEE LHEE               AJC + (0, -65, -43) (z = 32 mm, same height as TOE: foot flat).
RTOE LTOE               Toe joint + (0, 0, 12): on top of the second metatarsal head.
RELB LELB               EJC + 42 mm along the elbow flexion axis, laterally:
                        (elbow width 70 + 2 r) / 2. The flexion axis is the normal of the
                        shoulder-elbow-wrist plane, ``±normalize((W-E) x (S-E))`` (+ right).
RWRA LWRA / RWRB LWRB   WJC ± 37 mm along the radial direction (wrist width 60 / 2 + r):
                        WRA on the thumb side, WRB on the little-finger side; WJC is their
                        midpoint exactly.
RFIN LFIN               Hand + 22 mm along the dorsal direction of the hand
                        (hand thickness 30 + 2 r) / 2.
RUPA LUPA               SJC + 0.5 (EJC - SJC) + 40 mm along the elbow flexion axis.
RFRM LFRM               EJC + 0.6 (WJC - EJC) + 35 mm along the dorsal direction.
======================  ===================================================================

Forearm directions: with ``a`` the unit forearm axis (elbow → wrist), ``n`` the lateral
elbow flexion axis and ``s`` = +1 (right) / -1 (left), the thumb-up direction is
``r0 = s (n x a)``; the radial direction is ``r = cos(p) r0 - sin(p) n`` with pronation
p = 60° (right, semi-pronated) or 45° (left); dorsal is ``d = s (a x r)``.

Motion
------
- **Sway**: the whole body rotates rigidly about the mid-ankle point (0, 0, 75) by small
  anterior-posterior and medio-lateral angles, each a sum of three sinusoids of random
  phase, 0.05-0.3 Hz, scaled so the Pelvis moves at most ``sway`` mm along y and
  ``0.6 * sway`` mm along x (default 5 mm and 3 mm); its speed stays below ~2 cm/s.
- **Right-hand reaches** between random targets in a box in front of the right shoulder
  (x -300..+200, y 250..480, z -420..+250 mm from S0, within 560 mm of it), 120-450 mm
  apart. Each reach is a minimum-jerk displacement ``Δ s(τ)``, ``s = 10τ³ - 15τ⁴ + 6τ⁵``,
  τ = (t - start) / duration, duration from the peak speed (uniform 0.4-1.6 m/s, the
  minimum-jerk peak is 1.875 Δ / duration) clipped to ``reach_duration``. After a reach:
  with probability ``p_overlap`` the next starts at 70-90 % of it (displacements superpose,
  as in Flash & Henis 1991), with probability ``p_chain`` it starts right at its end, else
  after a pause drawn from ``pause``. An overlap that would merge two speed bells (or give
  a peak outside 0.3-2 m/s) is turned into a chained reach, so the hand speed has exactly
  one bell (a local maximum of prominence ≥ 0.05 m/s) per reach.
- **Head nod** (distractor ``"head_nod"``): flexion of the head about a lateral axis
  through (0, 0, 1480) (mid-neck, 120 mm below Head), 15-30°, minimum-jerk in angle,
  0.35-0.7 s down, a hold of 0.1-0.8 s, then 0.35-0.7 s back up; 2-9 s between nods. Each
  half is one movement (Head peak speed ≈ 0.09-0.35 m/s).
- **Left reach** (distractor ``"left_reach"``): the left hand leaves its rest position
  beside the left thigh for a target in front of the left shoulder and comes back
  (0.5-1.2 s each way, a hold of 0.3-1.5 s, 4-14 s between reaches).

Truth table
-----------
``truth`` has one row per independent movement, columns ``joint, start, peak, end``
(seconds), sorted by start: ``RHand`` for right reaches, ``Head`` for nod halves, ``LHand``
for left reaches. ``start``/``end`` bound the minimum-jerk profile; ``peak`` is the time of
the maximum of that joint's noiseless speed (central differences of ``joint_centres``,
refined by a parabola through the top three frames), searched between the movement's start
and the earlier of its end and the next movement's start (superposed bells peak before the
next one starts).

Randomness
----------
One :class:`numpy.random.SeedSequence` per recording, split into independent streams for
sway, reaches, swivel drift, nods, left reaches, noise and gaps: the motion does not depend
on ``noise``, ``gaps`` or ``distractors``, and a longer ``duration`` extends a recording
(same movements at the start). Movement times are continuous, so the motion is (almost) the
same at any ``rate``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from kinelab.errors import KinelabError
from kinelab.model.positions import make_positions
from kinelab.model.skeleton import Skeleton
from kinelab.synthetic.reaches import minimum_jerk_profile

__all__ = [
    "BodyGeometry",
    "GEOMETRY",
    "JOINTS",
    "MARKERS",
    "SKELETON",
    "SyntheticRecording",
    "synthetic_dancer",
]

#: The 39 Plug-in Gait full-body markers, in the order of ``positions.marker``.
MARKERS: tuple[str, ...] = (
    "LFHD", "RFHD", "LBHD", "RBHD", "C7", "T10", "CLAV", "STRN", "RBAK",
    "LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN",
    "RSHO", "RUPA", "RELB", "RFRM", "RWRA", "RWRB", "RFIN",
    "LASI", "RASI", "LPSI", "RPSI",
    "LTHI", "LKNE", "LTIB", "LANK", "LHEE", "LTOE",
    "RTHI", "RKNE", "RTIB", "RANK", "RHEE", "RTOE",
)  # fmt: skip

#: The joints of ``joint_centres``, in its order (kinelab's joint naming).
JOINTS: tuple[str, ...] = (
    "Head", "Neck", "Thorax", "Pelvis",
    "RShoulder", "RElbow", "RWrist", "RHand", "LShoulder", "LElbow", "LWrist", "LHand",
    "RHip", "RKnee", "RAnkle", "RToe", "LHip", "LKnee", "LAnkle", "LToe",
)  # fmt: skip

#: Parent → child links between :data:`JOINTS` (stored in ``joint_centres.attrs``).
SKELETON = Skeleton(
    [
        ("Pelvis", "Thorax"), ("Thorax", "Neck"), ("Neck", "Head"),
        ("Neck", "RShoulder"), ("RShoulder", "RElbow"), ("RElbow", "RWrist"),
        ("RWrist", "RHand"),
        ("Neck", "LShoulder"), ("LShoulder", "LElbow"), ("LElbow", "LWrist"),
        ("LWrist", "LHand"),
        ("Pelvis", "RHip"), ("RHip", "RKnee"), ("RKnee", "RAnkle"), ("RAnkle", "RToe"),
        ("Pelvis", "LHip"), ("LHip", "LKnee"), ("LKnee", "LAnkle"), ("LAnkle", "LToe"),
    ]
)  # fmt: skip

_DISTRACTORS = ("head_nod", "left_reach")

# Bell detection used to keep overlapping reaches distinct (m/s, as in the tests).
_PROMINENCE = 0.05
_PEAK_RANGE = (0.3, 2.0)


@dataclass(frozen=True)
class BodyGeometry:
    """Every dimension of the synthetic body (mm, degrees), described in the module docstring.

    Positions are in the body frame of the neutral pose (x right, y forward, z up, origin
    on the floor between the ankles).
    """

    marker_radius: float = 7.0
    # Lower body.
    ankle_height: float = 75.0
    shank: float = 410.0
    thigh: float = 400.0
    pelvis_width: float = 240.0  # |RASI - LASI|
    pelvis_depth: float = 170.0  # |mid-ASIS - mid-PSIS|
    psis_separation: float = 90.0
    pelvis_tilt: float = 12.0  # anterior tilt, degrees
    knee_width: float = 100.0
    ankle_width: float = 70.0
    thigh_marker: tuple[float, float] = (0.6, 75.0)  # fraction hip→knee, lateral offset
    tibia_marker: tuple[float, float] = (0.6, 55.0)  # fraction knee→ankle, lateral offset
    heel: tuple[float, float, float] = (0.0, -65.0, -43.0)  # HEE from the ankle centre
    toe_joint: tuple[float, float, float] = (0.0, 135.0, -55.0)  # toe joint from the ankle
    toe_marker_height: float = 12.0  # TOE above the toe joint
    # Trunk and head.
    thorax: tuple[float, float, float] = (0.0, 15.0, 1320.0)
    c7: tuple[float, float, float] = (0.0, -85.0, 125.0)  # from Thorax
    t10: tuple[float, float, float] = (0.0, -120.0, -85.0)
    clav: tuple[float, float, float] = (0.0, 80.0, 65.0)
    strn: tuple[float, float, float] = (0.0, 125.0, -105.0)
    rbak: tuple[float, float, float] = (80.0, -125.0, -10.0)
    head: tuple[float, float, float] = (0.0, 25.0, 1600.0)
    nod_pivot: tuple[float, float, float] = (0.0, 0.0, 1480.0)
    front_head: tuple[float, float, float] = (75.0, 65.0, 20.0)  # RFHD from Head (L: -x)
    back_head: tuple[float, float, float] = (70.0, -65.0, -20.0)  # RBHD from Head (L: -x)
    # Arms.
    shoulder: tuple[float, float, float] = (175.0, 0.0, 1360.0)  # right; left mirrored
    shoulder_offset: float = 45.0  # SHO above the shoulder centre (38 + marker radius)
    upper_arm: float = 300.0
    forearm: float = 270.0
    hand: float = 80.0
    elbow_width: float = 70.0
    wrist_width: float = 60.0
    hand_thickness: float = 30.0
    upper_arm_marker: tuple[float, float] = (0.5, 40.0)  # fraction S→E, offset on the axis
    forearm_marker: tuple[float, float] = (0.6, 35.0)  # fraction E→W, dorsal offset
    pronation: tuple[float, float] = (60.0, 45.0)  # right, left (degrees)
    girdle: tuple[float, float, float] = (0.04, 0.08, 0.10)  # shoulder gain per axis
    swivel: tuple[float, float] = (20.0, 30.0)  # degrees, degrees per metre of hand height
    left_rest: tuple[float, float, float] = (15.0, 120.0, -600.0)  # left hand from LShoulder

    # Derived distances (mm) used to place markers.
    @property
    def knee_offset(self) -> float:
        """KNE to knee centre: (knee width + marker diameter) / 2."""
        return (self.knee_width + 2 * self.marker_radius) / 2

    @property
    def ankle_offset(self) -> float:
        """ANK to ankle centre: (ankle width + marker diameter) / 2."""
        return (self.ankle_width + 2 * self.marker_radius) / 2

    @property
    def elbow_offset(self) -> float:
        """ELB to elbow centre: (elbow width + marker diameter) / 2."""
        return (self.elbow_width + 2 * self.marker_radius) / 2

    @property
    def wrist_offset(self) -> float:
        """WRA (and WRB) to wrist centre: wrist width / 2 + marker radius."""
        return self.wrist_width / 2 + self.marker_radius

    @property
    def hand_offset(self) -> float:
        """FIN to hand centre: (hand thickness + marker diameter) / 2."""
        return (self.hand_thickness + 2 * self.marker_radius) / 2

    @property
    def hip_centre(self) -> tuple[float, float, float]:
        """Right hip centre in the pelvis frame (lateral, anterior, superior), Harrington."""
        pw, pd = self.pelvis_width, self.pelvis_depth
        return (0.33 * pw + 7.3, -(0.24 * pd + 9.9), -(0.30 * pw + 10.9))


#: The default body (the one :func:`synthetic_dancer` uses).
GEOMETRY = BodyGeometry()


@dataclass(frozen=True)
class SyntheticRecording:
    """A synthetic recording and its truth.

    Attributes
    ----------
    positions : xarray.Dataset
        The 39 markers (mm), with noise and gaps (NaN); ``attrs["format"] == "synthetic"``.
    truth : pandas.DataFrame
        One row per independent movement: ``joint, start, peak, end`` (s), sorted by start.
    joint_centres : xarray.Dataset
        The true, noiseless joint centres (mm), ``marker`` = :data:`JOINTS`,
        ``attrs["kind"] == "joints"`` and ``attrs["skeleton_edges"]``.
    gaps : pandas.DataFrame
        The occlusions: ``marker``, ``start`` (s, first missing frame), ``end`` (s, first
        frame after the gap), ``frames`` (int); sorted by start.
    params : dict
        The arguments that made the recording (JSON-serialisable).
    """

    positions: xr.Dataset
    truth: pd.DataFrame
    joint_centres: xr.Dataset
    gaps: pd.DataFrame
    params: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------------------
# Small vector helpers (arrays of shape (..., 3)).


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1, keepdims=True)


def _as_range(value: Any, name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise KinelabError(f"{name} must be a (low, high) pair of numbers, got {value!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
        raise KinelabError(f"{name} must satisfy 0 <= low <= high, got {value!r}")
    return lo, hi


def _number(value: Any, name: str, *, positive: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise KinelabError(f"{name} must be a number, got {value!r}")
    x = float(value)
    if not np.isfinite(x) or (x <= 0 if positive else x < 0):
        bound = "> 0" if positive else ">= 0"
        raise KinelabError(f"{name} must be a finite number {bound}, got {value!r}")
    return x


# --------------------------------------------------------------------------------------
# Movement planning (loops over movements only).


@dataclass
class _Plan:
    """Minimum-jerk displacements of one point: start (s), duration (s), displacement."""

    start: np.ndarray
    duration: np.ndarray
    delta: np.ndarray  # (k, d)
    origin: np.ndarray  # (d,)

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """Position at times ``t`` (vectorised over samples; loops over movements)."""
        n, dim = len(t), len(self.origin)
        steps = np.zeros((n + 1, dim))
        out = np.zeros((n, dim))
        for t0, dur, d in zip(self.start, self.duration, self.delta, strict=True):
            i0, i1 = np.searchsorted(t, [t0, t0 + dur])
            if i0 < i1:
                s, _ = minimum_jerk_profile((t[i0:i1] - t0) / dur)
                out[i0:i1] += s[:, None] * d
            steps[i1] += d
        return self.origin + out + np.cumsum(steps[:n], axis=0)


def _sample_in_region(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, radius: float):
    while True:
        p = rng.uniform(lo, hi)
        if np.linalg.norm(p) <= radius:
            return p


def _plan_right_reaches(
    rng: np.random.Generator,
    duration: float,
    reach_duration: tuple[float, float],
    pause: tuple[float, float],
    p_chain: float,
    p_overlap: float,
    reach_distance: tuple[float, float] = (120.0, 450.0),
) -> _Plan:
    """Reach schedule of the right hand, in shoulder-relative body coordinates (mm)."""
    lo, hi, radius = np.array([-300.0, 250.0, -420.0]), np.array([200.0, 480.0, 250.0]), 560.0
    pos = _sample_in_region(rng, lo, hi, radius)
    origin = pos.copy()
    starts, durs, deltas = [], [], []
    t = rng.uniform(0.3, 1.0)
    while True:
        for _ in range(10_000):
            target = _sample_in_region(rng, lo, hi, radius)
            dist = float(np.linalg.norm(target - pos))
            if reach_distance[0] <= dist <= reach_distance[1]:
                break
        v_peak = rng.uniform(400.0, 1600.0)  # mm/s
        dur = float(np.clip(1.875 * dist / v_peak, *reach_duration))
        kind = rng.random()
        frac = rng.uniform(0.7, 0.9)
        gap = rng.uniform(*pause)
        if t + dur > duration - 0.1:
            break
        starts.append(t)
        durs.append(dur)
        deltas.append(target - pos)
        pos = target
        if kind < p_overlap:  # the next reach starts before this one ends
            t = t + frac * dur
        elif kind < p_overlap + p_chain:  # ... right when it ends
            t = t + dur
        else:  # ... after a pause
            t = t + dur + gap
    return _Plan(
        np.array(starts, dtype=np.float64),
        np.array(durs, dtype=np.float64),
        np.array(deltas, dtype=np.float64).reshape(-1, 3),
        origin,
    )


def _plan_nods(rng: np.random.Generator, duration: float) -> _Plan:
    """Head flexion angle (degrees): down, hold, up; each half one movement."""
    starts, durs, deltas = [], [], []
    t = rng.uniform(1.0, 5.0)
    while True:
        down, hold, up = rng.uniform(0.35, 0.7), rng.uniform(0.1, 0.8), rng.uniform(0.35, 0.7)
        amplitude = rng.uniform(15.0, 30.0)
        wait = rng.uniform(2.0, 9.0)
        if t + down + hold + up > duration - 0.1:
            break
        starts += [t, t + down + hold]
        durs += [down, up]
        deltas += [[amplitude], [-amplitude]]
        t += down + hold + up + wait
    return _Plan(
        np.array(starts, dtype=np.float64),
        np.array(durs, dtype=np.float64),
        np.array(deltas, dtype=np.float64).reshape(-1, 1),
        np.zeros(1),
    )


def _plan_left_reaches(rng: np.random.Generator, duration: float, rest: np.ndarray) -> _Plan:
    """Left hand (shoulder-relative body coordinates, mm): out, hold, back."""
    lo, hi, radius = np.array([-150.0, 280.0, -350.0]), np.array([150.0, 450.0, 0.0]), 560.0
    starts, durs, deltas = [], [], []
    t = rng.uniform(2.0, 8.0)
    while True:
        target = _sample_in_region(rng, lo, hi, radius)
        dist = float(np.linalg.norm(target - rest))
        out = float(np.clip(1.875 * dist / rng.uniform(400.0, 1200.0), 0.5, 1.2))
        back = float(np.clip(1.875 * dist / rng.uniform(400.0, 1200.0), 0.5, 1.2))
        hold, wait = rng.uniform(0.3, 1.5), rng.uniform(4.0, 14.0)
        if t + out + hold + back > duration - 0.1:
            break
        starts += [t, t + out + hold]
        durs += [out, back]
        deltas += [target - rest, rest - target]
        t += out + hold + back + wait
    return _Plan(
        np.array(starts, dtype=np.float64),
        np.array(durs, dtype=np.float64),
        np.array(deltas, dtype=np.float64).reshape(-1, 3),
        rest.copy(),
    )


# --------------------------------------------------------------------------------------
# Body model.


class _Sway:
    """Rigid rotation of the whole body about the mid-ankle point."""

    def __init__(self, rng: np.random.Generator, t: np.ndarray, amplitude: float, geom):
        height = geom.shank + geom.thigh  # pelvis (hip centres) above the ankle pivot
        angles = []
        for scale in (amplitude, 0.6 * amplitude):
            freqs = rng.uniform(0.05, 0.3, size=3)
            phases = rng.uniform(0.0, 2 * np.pi, size=3)
            weights = rng.uniform(0.3, 1.0, size=3)
            weights /= weights.sum()
            wave = np.zeros_like(t)
            for f, ph, w in zip(freqs, phases, weights, strict=True):
                wave += w * np.sin(2 * np.pi * f * t + ph)
            angles.append(np.arcsin(np.clip(scale / height * wave, -1, 1)))
        a, b = angles  # a: about x (AP), b: about y (ML)
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        rot = np.empty((len(t), 3, 3))
        rot[:, 0, 0], rot[:, 0, 1], rot[:, 0, 2] = cb, sb * sa, sb * ca
        rot[:, 1, 0], rot[:, 1, 1], rot[:, 1, 2] = 0.0, ca, -sa
        rot[:, 2, 0], rot[:, 2, 1], rot[:, 2, 2] = -sb, cb * sa, cb * ca
        self.rot = rot
        self.pivot = np.array([0.0, 0.0, geom.ankle_height])

    def apply(self, p: np.ndarray) -> np.ndarray:
        """World positions (n, 3) of body-frame points p, shape (3,) or (n, 3)."""
        q = np.asarray(p, dtype=np.float64) - self.pivot
        if q.ndim == 1:
            return self.rot @ q + self.pivot
        return np.einsum("nij,nj->ni", self.rot, q) + self.pivot


def _pelvis(geom: BodyGeometry) -> dict[str, np.ndarray]:
    """Pelvis markers, hip centres and the pelvis frame in the neutral body frame."""
    g = math.radians(geom.pelvis_tilt)
    # Columns: pelvis lateral (x), anterior, superior axes; tilted anteriorly about x.
    # frame[:, 1] = anterior axis (0, cos g, -sin g): the PSIS (behind) are higher than ASIS.
    c, s = math.cos(g), math.sin(g)
    frame = np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
    hx, hy, hz = geom.hip_centre
    hip_height = geom.ankle_height + geom.shank + geom.thigh
    local_hip = frame @ np.array([hx, hy, hz])
    origin = np.array([0.0, -local_hip[1], hip_height - local_hip[2]])  # mid-ASIS
    pw, pd, ps = geom.pelvis_width, geom.pelvis_depth, geom.psis_separation
    out = {"_origin": origin, "_frame": frame}
    for side, s in (("R", 1.0), ("L", -1.0)):
        out[f"{side}ASI"] = origin + frame @ np.array([s * pw / 2, 0.0, 0.0])
        out[f"{side}PSI"] = origin + frame @ np.array([s * ps / 2, -pd, 0.0])
        out[f"{side}Hip"] = origin + frame @ np.array([s * hx, hy, hz])
    return out


def _legs(geom: BodyGeometry, pelvis: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    out = {}
    for side, s in (("R", 1.0), ("L", -1.0)):
        hip = pelvis[f"{side}Hip"]
        lat = np.array([s, 0.0, 0.0])
        knee = hip - np.array([0.0, 0.0, geom.thigh])
        ankle = knee - np.array([0.0, 0.0, geom.shank])
        toe = ankle + np.array(geom.toe_joint) * np.array([s, 1.0, 1.0])
        out[f"{side}Knee"], out[f"{side}Ankle"], out[f"{side}Toe"] = knee, ankle, toe
        f, off = geom.thigh_marker
        out[f"{side}THI"] = hip + f * (knee - hip) + off * lat
        out[f"{side}KNE"] = knee + geom.knee_offset * lat
        f, off = geom.tibia_marker
        out[f"{side}TIB"] = knee + f * (ankle - knee) + off * lat
        out[f"{side}ANK"] = ankle + geom.ankle_offset * lat
        out[f"{side}HEE"] = ankle + np.array(geom.heel) * np.array([s, 1.0, 1.0])
        out[f"{side}TOE"] = toe + np.array([0.0, 0.0, geom.toe_marker_height])
    return out


def _trunk(geom: BodyGeometry) -> dict[str, np.ndarray]:
    th = np.array(geom.thorax)
    out = {"Thorax": th}
    for name, off in (("C7", geom.c7), ("T10", geom.t10), ("CLAV", geom.clav), ("STRN", geom.strn)):
        out[name] = th + np.array(off)
    out["RBAK"] = th + np.array(geom.rbak)
    out["Neck"] = (out["C7"] + out["CLAV"]) / 2
    return out


def _head(geom: BodyGeometry, angle_deg: np.ndarray) -> dict[str, np.ndarray]:
    """Head centre and markers, flexed by ``angle_deg`` (n,) about the nod pivot."""
    th = np.radians(angle_deg)[:, None]
    c, s = np.cos(th), np.sin(th)
    pivot = np.array(geom.nod_pivot)
    head = np.array(geom.head)

    def place(p: np.ndarray) -> np.ndarray:
        q = p - pivot
        y = q[1] * c + q[2] * s
        z = -q[1] * s + q[2] * c
        return np.concatenate([np.broadcast_to(q[0], y.shape), y, z], axis=1) + pivot

    fx, fy, fz = geom.front_head
    bx, by, bz = geom.back_head
    return {
        "Head": place(head),
        "RFHD": place(head + np.array([fx, fy, fz])),
        "LFHD": place(head + np.array([-fx, fy, fz])),
        "RBHD": place(head + np.array([bx, by, bz])),
        "LBHD": place(head + np.array([-bx, by, bz])),
    }


def _arm(
    side: str,
    geom: BodyGeometry,
    shoulder: np.ndarray,
    hand: np.ndarray,
    swivel_deg: np.ndarray,
) -> dict[str, np.ndarray]:
    """Joint centres and markers of one arm from shoulder and hand paths (n, 3), body frame."""
    s = 1.0 if side == "R" else -1.0
    l1, l2 = geom.upper_arm, geom.forearm + geom.hand
    sh = hand - shoulder
    d = np.linalg.norm(sh, axis=1, keepdims=True)
    u = sh / d
    cos_a = (l1**2 + d**2 - l2**2) / (2 * l1 * d)
    if np.any(np.abs(cos_a) > 1 - 1e-6):  # pragma: no cover - guarded by the reach region
        raise RuntimeError("synthetic arm out of reach (inverse kinematics has no solution)")
    sin_a = np.sqrt(1 - cos_a**2)
    centre = shoulder + l1 * cos_a * u
    down = np.array([0.0, 0.0, -1.0])
    e1 = _unit(down - _dot(down, u) * u)
    e2 = s * np.cross(e1, u)
    phi = np.radians(swivel_deg)[:, None]
    elbow = centre + l1 * sin_a * (np.cos(phi) * e1 + np.sin(phi) * e2)
    wrist = elbow + (geom.forearm / l2) * (hand - elbow)

    axis = _unit(wrist - elbow)  # forearm axis a
    flex = s * _unit(np.cross(wrist - elbow, shoulder - elbow))  # lateral flexion axis n
    p = math.radians(geom.pronation[0 if side == "R" else 1])
    thumb_up = s * np.cross(flex, axis)
    radial = math.cos(p) * thumb_up - math.sin(p) * flex
    dorsal = s * np.cross(axis, radial)
    up = np.array([0.0, 0.0, 1.0])
    fu, ou = geom.upper_arm_marker
    ff, of = geom.forearm_marker
    return {
        f"{side}Shoulder": shoulder,
        f"{side}Elbow": elbow,
        f"{side}Wrist": wrist,
        f"{side}Hand": hand,
        f"{side}SHO": shoulder + geom.shoulder_offset * up,
        f"{side}UPA": shoulder + fu * (elbow - shoulder) + ou * flex,
        f"{side}ELB": elbow + geom.elbow_offset * flex,
        f"{side}FRM": elbow + ff * (wrist - elbow) + of * dorsal,
        f"{side}WRA": wrist + geom.wrist_offset * radial,
        f"{side}WRB": wrist - geom.wrist_offset * radial,
        f"{side}FIN": hand + geom.hand_offset * dorsal,
    }


def _speed(p: np.ndarray, rate: float) -> np.ndarray:
    """Speed (mm/s) by central differences of positions (n, 3)."""
    if len(p) < 2:
        return np.zeros(len(p))
    return np.linalg.norm(np.gradient(p, axis=0), axis=1) * rate


def _window_peaks(speed: np.ndarray, t: np.ndarray, starts, ends) -> np.ndarray:
    """Frame index of the speed maximum within each [start, end] window (-1 if empty)."""
    out = np.full(len(starts), -1, dtype=np.int64)
    for k, (a, b) in enumerate(zip(starts, ends, strict=True)):
        i0, i1 = np.searchsorted(t, [a, b], side="left")
        i1 = min(i1 + 1, len(t))
        if i1 > i0:
            out[k] = i0 + int(np.argmax(speed[i0:i1]))
    return out


def _refine(speed: np.ndarray, index: np.ndarray, rate: float) -> np.ndarray:
    """Sub-frame peak times (s) by a parabola through the top three frames."""
    out = index.astype(np.float64)
    inner = (index > 0) & (index < len(speed) - 1)
    i = index[inner]
    y0, y1, y2 = speed[i - 1], speed[i], speed[i + 1]
    den = y0 - 2 * y1 + y2
    shift = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1.0), 0.0)
    out[inner] = i + np.clip(shift, -0.5, 0.5)
    return out / rate


def _reach_windows(plan: _Plan) -> tuple[np.ndarray, np.ndarray]:
    ends = plan.start + plan.duration
    nxt = np.append(plan.start[1:], np.inf)
    return plan.start, np.minimum(ends, nxt)


def _separate_reaches(plan: _Plan, hand_world, t: np.ndarray, rate: float, duration: float):
    """Turn overlaps that merge speed bells into chained reaches (iterative, local)."""
    for _ in range(50):
        world = hand_world(plan)
        speed = _speed(world, rate) / 1000.0
        a, b = _reach_windows(plan)
        idx = _window_peaks(speed, t, a, b)
        from scipy.signal import find_peaks  # slow to import; only needed here

        peaks, _ = find_peaks(speed, prominence=_PROMINENCE)
        ends = plan.start + plan.duration
        k = len(plan.start)
        bad = np.zeros(k, dtype=bool)
        for j in range(k):
            i = idx[j]
            if i < 0 or not np.any(np.abs(peaks - i) <= 1):
                bad[j] = True
            elif not (_PEAK_RANGE[0] <= speed[i] <= _PEAK_RANGE[1]):
                bad[j] = True
        matched = np.zeros(len(peaks), dtype=bool)
        for i in idx[idx >= 0]:
            matched |= np.abs(peaks - i) <= 1
        for p in peaks[~matched]:
            j = int(np.searchsorted(plan.start, t[p], side="right")) - 1
            if j >= 0:
                bad[j] = True
        if not bad.any():
            return plan
        shift = np.zeros(k)
        for j in np.flatnonzero(bad).tolist():
            if j > 0 and plan.start[j] < ends[j - 1]:
                shift[j] = max(shift[j], ends[j - 1] - plan.start[j])
            if j + 1 < k and plan.start[j + 1] < ends[j]:
                shift[j + 1] = max(shift[j + 1], ends[j] - plan.start[j + 1])
        if not shift.any():
            return plan  # nothing left to separate (cannot happen for non-overlapping reaches)
        start = plan.start + np.cumsum(shift)
        keep = start + plan.duration <= duration - 0.1
        plan = _Plan(start[keep], plan.duration[keep], plan.delta[keep], plan.origin)
    return plan  # pragma: no cover


def _make_gaps(
    rng: np.random.Generator, count: int, n_frames: int, rate: float
) -> list[tuple[int, int, int]]:
    """Disjoint gaps (marker index, first frame, length) of 0.05-0.5 s on random markers."""
    taken: dict[int, list[tuple[int, int]]] = {}
    out = []
    for _ in range(count):
        for _attempt in range(1000):
            j = int(rng.integers(len(MARKERS)))
            length = int(min(max(1, round(rng.uniform(0.05, 0.5) * rate)), n_frames))
            i0 = int(rng.integers(0, n_frames - length + 1))
            # Keep at least one valid frame between two gaps on the same marker.
            if all(i0 > b or i0 + length < a for a, b in taken.get(j, [])):
                taken.setdefault(j, []).append((i0, i0 + length))
                out.append((j, i0, length))
                break
        else:
            raise KinelabError(
                f"cannot place {count} disjoint gaps in a recording of {n_frames} frames; "
                "ask for fewer gaps or a longer duration"
            )
    return out


def synthetic_dancer(
    *,
    duration: float = 30.0,
    rate: float = 100.0,
    seed: int = 0,
    noise: float = 0.5,
    gaps: int | float = 0,
    distractors: Sequence[str] = ("head_nod",),
    sway: float = 5.0,
    reach_duration: tuple[float, float] = (0.4, 1.5),
    pause: tuple[float, float] = (0.0, 1.5),
    p_chain: float = 0.2,
    p_overlap: float = 0.2,
    reach_distance: tuple[float, float] = (120.0, 450.0),
) -> SyntheticRecording:
    """Simulate a standing Plug-in Gait subject reaching with the right hand.

    The geometry, the motion and the truth are described in :mod:`kinelab.synthetic.dancer`.

    Parameters
    ----------
    duration : float, default 30.0
        Length of the recording in seconds; frame *i* is at ``i / rate`` s and there are
        ``round(duration * rate)`` frames.
    rate : float, default 100.0
        Sampling rate in Hz.
    seed : int, default 0
        Seed of the random generator: the same seed and arguments give identical arrays.
    noise : float, default 0.5
        Standard deviation, in mm, of the Gaussian noise added to each marker coordinate
        of each frame (independently). 0 gives noiseless markers.
    gaps : int or float, default 0
        Occlusions (NaN) on random markers, 0.05-0.5 s long, disjoint on each marker. An
        ``int`` is the number of gaps in the recording; a ``float`` is a rate in gaps per
        minute (across all markers), giving ``round(gaps * duration / 60)`` gaps.
    distractors : sequence of str, default ("head_nod",)
        Independent movements besides the right-hand reaches: ``"head_nod"`` (joint Head)
        and/or ``"left_reach"`` (joint LHand).
    sway : float, default 5.0
        Postural sway: largest displacement of the Pelvis in mm along y (0.6 times along
        x). 0 disables sway.
    reach_duration : (float, float), default (0.4, 1.5)
        Shortest and longest right-hand reach, in seconds.
    pause : (float, float), default (0.0, 1.5)
        Range of pauses between reaches (s), when a reach neither chains nor overlaps.
    p_chain : float, default 0.2
        Probability that a reach starts exactly when the previous one ends.
    p_overlap : float, default 0.2
        Probability that a reach starts at 70-90 % of the previous one (superposition).
    reach_distance : (float, float), default (120.0, 450.0)
        Shortest and longest right-hand reach, in mm (straight-line distance; targets lie
        in a 50 x 23 x 67 cm region in front of the shoulder).

    Returns
    -------
    SyntheticRecording
        ``positions`` (39 markers, mm), ``truth``, ``joint_centres`` (mm), ``gaps``,
        ``params``.

    Raises
    ------
    kinelab.KinelabError
        For arguments out of range (one line naming the argument).

    Notes
    -----
    Each movement follows a minimum-jerk profile ``s(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` (Flash &
    Hogan 1985); overlapping reaches superpose their displacements (Flash & Henis 1991).
    The elbow and shoulder follow the hand (inverse kinematics and girdle gain), so their
    speed bells depend on the hand's; head nods and left reaches are independent of it.
    The work is vectorised over frames (loops run over movements and markers only).

    Examples
    --------
    >>> rec = synthetic_dancer(duration=5.0, rate=50.0, seed=1, gaps=3)
    >>> rec.positions.sizes["time"], rec.positions.sizes["marker"], rec.positions.attrs["units"]
    (250, 39, 'mm')
    >>> list(rec.truth.columns)
    ['joint', 'start', 'peak', 'end']
    >>> sorted(set(rec.truth.joint))
    ['Head', 'RHand']
    >>> int(rec.positions.position.isnull().any(axis=2).sum()) == int(rec.gaps.frames.sum())
    True
    """
    duration = _number(duration, "duration", positive=True)
    rate = _number(rate, "rate", positive=True)
    noise = _number(noise, "noise", positive=False)
    sway = _number(sway, "sway", positive=False)
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise KinelabError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(gaps, bool) or not isinstance(gaps, numbers.Real):
        raise KinelabError(f"gaps must be an int (count) or a float (per minute), got {gaps!r}")
    if isinstance(gaps, numbers.Integral):
        n_gaps = int(gaps)
    else:
        n_gaps = int(round(_number(gaps, "gaps", positive=False) * duration / 60.0))
    if n_gaps < 0:
        raise KinelabError(f"gaps must be >= 0, got {gaps!r}")
    if isinstance(distractors, str):
        distractors = (distractors,)
    distractors = tuple(str(d) for d in distractors)
    unknown = [d for d in distractors if d not in _DISTRACTORS]
    if unknown:
        raise KinelabError(f"unknown distractor(s) {unknown}; choose from {list(_DISTRACTORS)}")
    reach_duration = _as_range(reach_duration, "reach_duration")
    if reach_duration[0] <= 0:
        raise KinelabError(f"reach_duration must be > 0 s, got {reach_duration!r}")
    pause = _as_range(pause, "pause")
    reach_distance = _as_range(reach_distance, "reach_distance")
    if not (0 < reach_distance[0] and reach_distance[1] <= 800.0):
        raise KinelabError(f"reach_distance must lie in (0, 800] mm, got {reach_distance!r}")
    p_chain = _number(p_chain, "p_chain", positive=False)
    p_overlap = _number(p_overlap, "p_overlap", positive=False)
    if p_chain + p_overlap > 1:
        raise KinelabError(f"p_chain + p_overlap must be <= 1, got {p_chain + p_overlap}")
    n = int(round(duration * rate))
    if n < 2:
        raise KinelabError(f"duration * rate gives {n} frame(s); at least 2 are needed")

    geom = GEOMETRY
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(7)]
    rng_sway, rng_reach, rng_drift, rng_nod, rng_left, rng_noise, rng_gaps = streams
    t = np.arange(n, dtype=np.float64) / rate
    sway_tf = _Sway(rng_sway, t, sway, geom)

    # --- right arm -------------------------------------------------------------------
    s0_r = np.array(geom.shoulder)
    region_centre = s0_r + np.array([-50.0, 365.0, -85.0])
    gain = np.array(geom.girdle)
    drift_f, drift_ph = rng_drift.uniform(0.02, 0.05), rng_drift.uniform(0, 2 * np.pi)
    drift = 3.0 * np.sin(2 * np.pi * drift_f * t + drift_ph)

    def right_arm(plan: _Plan) -> dict[str, np.ndarray]:
        hand = s0_r + plan.evaluate(t)
        shoulder = s0_r + gain * (hand - region_centre)
        swivel = geom.swivel[0] + geom.swivel[1] * (hand[:, 2] - s0_r[2]) / 1000.0 + drift
        return _arm("R", geom, shoulder, hand, swivel)

    plan_r = _plan_right_reaches(
        rng_reach, duration, reach_duration, pause, p_chain, p_overlap, reach_distance
    )
    plan_r = _separate_reaches(
        plan_r, lambda p: sway_tf.apply(s0_r + p.evaluate(t)), t, rate, duration
    )
    body = right_arm(plan_r)

    # --- left arm --------------------------------------------------------------------
    s0_l = np.array(geom.shoulder) * np.array([-1.0, 1.0, 1.0])
    rest_l = np.array(geom.left_rest)
    plan_l = _plan_left_reaches(rng_left, duration, rest_l)
    if "left_reach" not in distractors:
        plan_l = _Plan(np.zeros(0), np.zeros(0), np.zeros((0, 3)), rest_l.copy())
    hand_l = s0_l + plan_l.evaluate(t)
    shoulder_l = s0_l + gain * (hand_l - (s0_l + rest_l))
    swivel_l = geom.swivel[0] + geom.swivel[1] * (hand_l[:, 2] - s0_l[2]) / 1000.0
    body.update(_arm("L", geom, shoulder_l, hand_l, swivel_l))

    # --- head, trunk, pelvis, legs ---------------------------------------------------
    plan_nod = _plan_nods(rng_nod, duration)
    if "head_nod" not in distractors:
        plan_nod = _Plan(np.zeros(0), np.zeros(0), np.zeros((0, 1)), np.zeros(1))
    body.update(_head(geom, plan_nod.evaluate(t)[:, 0]))
    body.update(_trunk(geom))
    pelvis = _pelvis(geom)
    body.update({k: v for k, v in pelvis.items() if not k.startswith("_")})
    body.update(_legs(geom, pelvis))
    body["Pelvis"] = (body["RHip"] + body["LHip"]) / 2

    # --- to the lab frame, noise, gaps -----------------------------------------------
    joints = np.empty((n, len(JOINTS), 3))
    for j, name in enumerate(JOINTS):
        joints[:, j] = sway_tf.apply(body[name])
    markers = np.empty((n, len(MARKERS), 3))
    for j, name in enumerate(MARKERS):
        markers[:, j] = sway_tf.apply(body[name])
        if noise > 0:
            markers[:, j] += noise * rng_noise.standard_normal((n, 3))
    gap_list = _make_gaps(rng_gaps, n_gaps, n, rate)
    for j, i0, length in gap_list:
        markers[i0 : i0 + length, j] = np.nan

    del body  # free the body-frame copies before the datasets are built

    # --- truth -----------------------------------------------------------------------
    rows = []
    for joint, plan, windows in (
        ("RHand", plan_r, _reach_windows(plan_r)),
        ("Head", plan_nod, (plan_nod.start, plan_nod.start + plan_nod.duration)),
        ("LHand", plan_l, (plan_l.start, plan_l.start + plan_l.duration)),
    ):
        if len(plan.start) == 0:
            continue
        speed = _speed(joints[:, JOINTS.index(joint)], rate)
        peak = _refine(speed, _window_peaks(speed, t, *windows), rate)
        for a, p, b in zip(plan.start, peak, plan.start + plan.duration, strict=True):
            rows.append((joint, float(a), float(p), float(b)))
    truth = pd.DataFrame(rows, columns=["joint", "start", "peak", "end"])
    truth = truth.astype({"joint": object, "start": float, "peak": float, "end": float})
    truth = truth.sort_values(["start", "joint"], kind="mergesort").reset_index(drop=True)

    gap_table = pd.DataFrame(
        [(MARKERS[j], i0 / rate, (i0 + length) / rate, length) for j, i0, length in gap_list],
        columns=["marker", "start", "end", "frames"],
    )
    gap_table = gap_table.astype({"marker": object, "start": float, "end": float, "frames": int})
    gap_table = gap_table.sort_values(["start", "marker"], kind="mergesort").reset_index(drop=True)

    params: dict[str, Any] = {
        "duration": duration,
        "rate": rate,
        "seed": int(seed),
        "noise": noise,
        "gaps": n_gaps,
        "distractors": list(distractors),
        "sway": sway,
        "reach_duration": list(reach_duration),
        "pause": list(pause),
        "p_chain": p_chain,
        "p_overlap": p_overlap,
        "reach_distance": list(reach_distance),
    }
    attrs = {
        "synthetic_seed": int(seed),
        "synthetic_noise_mm": noise,
        "synthetic_distractors": ",".join(distractors),
        "subject_height_mm": 1700.0,
    }
    source = f"synthetic_dancer(seed={int(seed)})"
    positions = make_positions(
        markers, MARKERS, rate, units="mm", source=source, format="synthetic", attrs=attrs
    )
    joint_centres = make_positions(
        joints,
        JOINTS,
        rate,
        units="mm",
        source=source,
        format="synthetic",
        attrs=dict(
            attrs,
            kind="joints",
            joint_model="synthetic-truth",
            skeleton_edges=SKELETON.to_attr(),
        ),
    )
    return SyntheticRecording(positions, truth, joint_centres, gap_table, params)

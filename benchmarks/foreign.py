"""An independent ("foreign") synthetic dancer, for evaluation only.

kinelab's own generator (:mod:`kinelab.synthetic`) shares its author's assumptions:
minimum-jerk bells on straight lines, white marker noise, the Plug-in Gait marker set. This
module is written from scratch, calls none of kinelab's movement code and is never used to
choose a default (``benchmarks/bench_foreign.py`` scores kinelab on it). Its models:

Right hand (the movements to find)
    Reaches between a rest spot on the table and targets in front of the body, 2-55 cm.
    Speed profiles that are *not* minimum jerk: Plamondon's lognormal (delta-lognormal
    limb, Plamondon 1995; shifted down by 1 % of its peak so that it has a compact
    support) and beta bells ``tau**(a-1) * (1-tau)**(b-1)`` of either skew (``a != b``;
    ``a = b = 3`` would be minimum jerk). Paths curve through a via point (quadratic
    Bezier, bulge 0-35 % of the distance). Depending on the family: reaches that overlap
    their neighbours (superposed, Flash & Henis 1991), chained reaches (no pause), and
    corrective submovements (a primary that lands 4-12 % short or long and a small
    correction that starts while the primary is still moving).
Passive body
    Trunk sway (below 0.03-0.3 Hz, 2-6 mm RMS), each shoulder carried forward by far reaches
    (protraction, 0-4 cm), the elbow placed by two-link inverse kinematics from the
    shoulder and the hand (so it moves whenever the hand does, never on its own), the
    wrist on the forearm, legs still but for a fraction of the sway.
Distractors (independent, with known truth)
    Head nods (pitch about the neck, 8-18 degrees, down and up: two movements), and
    left-hand reaches (10-30 cm); both happen regardless of the right hand.
Measurement
    Physiological tremor (narrow-band 8-12 Hz, 0.02-0.15 mm RMS on the hands, half on the
    wrists; ``noisy``: up to 0.3 mm), low-frequency marker drift (soft tissue, < 0.1 Hz,
    0.5-3 mm), coloured 1/f ("pink") noise and white noise per marker, occlusion gaps in
    bursts (2-5 gaps of 30-350 ms within a few seconds, half of the bursts on the right
    hand), rates 50-240 Hz, mm or m.
Marker sets
    ``mocaptoolbox-28`` (the 28 labels of the MoCap Toolbox dance recordings: kinelab maps
    them with its shipped mapping) or ``descriptive`` (32 labels such as
    ``LateralElbow_R``, ``RadialStyloid_R``, ``Knuckle_R``, ``FrontWaist_L``: no shipped
    mapping fits, kinelab must recognise them from its alias table).

Truth
    Each movement's *intended* trajectory (without tremor, drift, sway or noise) has
    exactly zero speed outside ``[start, end]`` and positive speed inside: the true start
    is the last instant the intended speed is zero (the hand leaves its rest level, which
    is then only tremor, drift and noise), the true end the first instant it is zero again.
    A corrective submovement that starts before its primary ends belongs to the same
    reach (the reach ends when the correction ends; the dip between them is kept shallow,
    >= half the correction's peak speed, so it is not a boundary). Two *reaches* that
    overlap (``overlap`` family) are two movements; the boundary a velocity-based method
    should find between them is the minimum of their summed speed
    (:func:`kinelab.evaluation.movement_bounds` with ``joint_centres``, which are the
    intended noiseless joint centres); their dip is kept below 60 % of the smaller peak.
    ``truth`` has one row per movement (``joint`` RHand / Head / LHand, ``start``,
    ``peak``, ``end`` in s, ``kind``).

Families (each seed draws the rest: rate, units, marker set, noise levels, gaps):

==============  =====================================================================
``plamondon``   lognormal speed profiles, straight paths, still pauses
``skewed``      beta bells of either skew, curved via-point paths
``overlap``     40 % of reaches overlap the previous one, 20 % chained to it
``corrective``  every reach a primary plus an overlapping corrective submovement
``noisy``       1/f noise 0.4-1.2 mm, white 0.5-1.5 mm, tremor to 0.3 mm, more bursts
``scales``      2-6 cm reaches mixed with 35-55 cm ones in the same recording
==============  =====================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from scipy.special import betainc

FAMILIES = ("plamondon", "skewed", "overlap", "corrective", "noisy", "scales")
MARKER_SETS = ("mocaptoolbox-28", "descriptive")
#: Joints that move on their own (the rest only move because these do, or sway).
INDEPENDENT = ("RHand", "RWrist", "Head", "LHand", "LWrist")

_GRID = 801  # samples of a normalised profile
_EPS_LOGNORMAL = 0.01  # the lognormal is shifted down by this fraction of its peak


@dataclass
class ForeignRecording:
    """A foreign synthetic recording and its truth (duck-types kinelab's SyntheticRecording).

    Attributes
    ----------
    positions : xarray.Dataset
        Markers in ``params["units"]`` with noise and gaps (NaN).
    truth : pandas.DataFrame
        ``joint, start, peak, end`` (s) and ``kind``, one row per independent movement.
    joint_centres : xarray.Dataset
        Intended (noiseless, no tremor/drift/sway) joint centres in m, ``kind="joints"``.
    intended_speed : dict of str to numpy.ndarray
        Speed (m/s) of the intended RHand, Head and LHand movements alone (no sway).
    gaps : pandas.DataFrame
        ``marker, start, end`` (s) of every occlusion.
    params : dict
        Every drawn value; ``distractors`` as kinelab's dancer names them.
    """

    positions: xr.Dataset
    truth: pd.DataFrame
    joint_centres: xr.Dataset
    intended_speed: dict[str, np.ndarray]
    gaps: pd.DataFrame
    params: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------ profiles
def _beta_shape(a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    tau = np.linspace(0.0, 1.0, _GRID)
    return tau, betainc(a, b, tau)


def _lognormal_shape(sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Normalised time and displacement of a lognormal speed shifted down by 1 % of its peak."""
    mu = 0.0
    x = np.exp(np.linspace(mu - 5 * sigma, mu + 5 * sigma, 20001))
    v = np.exp(-((np.log(x) - mu) ** 2) / (2 * sigma**2)) / x
    v = v / v.max() - _EPS_LOGNORMAL
    inside = np.flatnonzero(v > 0)
    lo, hi = inside[0] - 1, inside[-1] + 1
    xs, vs = x[lo : hi + 1], np.clip(v[lo : hi + 1], 0.0, None)
    cum = np.r_[0.0, np.cumsum(0.5 * (vs[1:] + vs[:-1]) * np.diff(xs))]
    tau = (xs - xs[0]) / (xs[-1] - xs[0])
    grid = np.linspace(0.0, 1.0, _GRID)
    return grid, np.interp(grid, tau, cum / cum[-1])


@dataclass
class _Move:
    start: float
    duration: float
    origin: np.ndarray  # m
    target: np.ndarray  # m
    bulge: np.ndarray  # m, via-point offset from the midpoint
    shape: tuple[np.ndarray, np.ndarray]
    reach: int  # index of the reach (truth row) it belongs to
    label: str = ""  # the speed profile drawn

    @property
    def end(self) -> float:
        return self.start + self.duration

    def displacement(self, t: np.ndarray) -> np.ndarray:
        """Displacement from ``origin`` (m) at times t (held at the target after the end)."""
        tau = np.clip((t - self.start) / self.duration, 0.0, 1.0)
        s = np.interp(tau, *self.shape)[:, None]
        c = 0.5 * (self.origin + self.target) + self.bulge
        p = (1 - s) ** 2 * self.origin + 2 * s * (1 - s) * c + s**2 * self.target
        return p - self.origin


def _draw_shape(rng: np.random.Generator, kind: str) -> tuple[tuple[np.ndarray, np.ndarray], str]:
    if kind == "lognormal" or (kind == "mix" and rng.random() < 0.5):
        sigma = rng.uniform(0.2, 0.45)
        return _lognormal_shape(sigma), f"lognormal(sigma={sigma:.2f})"
    a, b = rng.uniform(2.0, 5.0, size=2)
    while abs(np.log(a / b)) < 0.25:  # a visible skew, either way
        a, b = rng.uniform(2.0, 5.0, size=2)
    return _beta_shape(a, b), f"beta({a:.2f},{b:.2f})"


def _duration(distance: float, rng: np.random.Generator) -> float:
    """Fitts-like: longer reaches last longer (0.3-1.1 s)."""
    return float(np.clip(0.32 + 1.1 * distance + rng.normal(0, 0.05), 0.25, 1.2))


# ------------------------------------------------------------------------------ planning
_SHOULDER = {"R": np.array([0.0, -0.19, 1.42]), "L": np.array([0.0, 0.19, 1.42])}
_REST = {"R": np.array([0.20, -0.24, 1.02]), "L": np.array([0.20, 0.24, 1.02])}


def _target(rng: np.random.Generator, side: str, current: np.ndarray, dist: tuple) -> np.ndarray:
    """A reachable point at a distance in ``dist`` (m) from ``current``."""
    sh = _SHOULDER[side]
    sign = -1.0 if side == "R" else 1.0
    for _ in range(2000):
        d = rng.uniform(*dist)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        p = current + d * u
        r = np.linalg.norm(p - sh)
        lateral = sign * (p[1] - sh[1])
        if 0.3 < r < 0.58 and p[0] > 0.08 and 0.95 < p[2] < 1.6 and -0.15 < lateral < 0.35:
            return p
    return _REST[side].copy()


def _plan_hand(
    rng: np.random.Generator, side: str, duration: float, family: str, *, distractor: bool
) -> list[_Move]:
    moves: list[_Move] = []
    pos = _REST[side].copy()
    t = rng.uniform(0.5, 1.5) if not distractor else rng.uniform(1.0, 6.0)
    kind = {"plamondon": "lognormal", "skewed": "beta"}.get(family, "mix")
    reach = 0
    while True:
        if family == "scales" and not distractor:
            dist = (0.02, 0.06) if rng.random() < 0.5 else (0.35, 0.55)
        elif distractor:
            dist = (0.10, 0.30)
        else:
            dist = (0.08, 0.50)
        # go back to the rest spot now and then (only if far enough for the family)
        home = _REST[side]
        back = np.linalg.norm(pos - home)
        target = home.copy() if rng.random() < 0.3 and dist[0] <= back <= dist[1] else None
        if target is None:
            target = _target(rng, side, pos, dist)
        d = float(np.linalg.norm(target - pos))
        if d < 0.01:
            t += 0.5
            continue
        T = _duration(d, rng)
        if t + T > duration - 0.8:
            break
        shape, label = _draw_shape(rng, kind)
        curved = family in ("skewed", "overlap", "corrective", "scales", "noisy") or distractor
        bulge = np.zeros(3)
        if curved:
            perp = np.cross(target - pos, rng.normal(size=3))
            perp /= np.linalg.norm(perp)
            bulge = perp * d * rng.uniform(0.0, 0.35)
        if family == "corrective" and not distractor:
            err = rng.uniform(0.04, 0.12) * (1 if rng.random() < 0.5 else -1)
            landing = pos + (target - pos) * (1 + err) + rng.normal(0, 0.004, 3)
            moves.append(_Move(t, T, pos, landing, bulge, shape, reach, label))
            dc = float(np.linalg.norm(target - landing))
            Tc = float(np.clip(0.16 + 2.0 * dc, 0.16, 0.35))
            c_shape = _beta_shape(*rng.uniform(2.2, 3.5, size=2))
            onset = t + T * rng.uniform(0.55, 0.8)
            primary = moves[-1]
            corr = _Move(onset, Tc, landing, target, np.zeros(3), c_shape, reach, "beta")
            while corr.start > t + 0.3 * T and not _shallow(primary, corr):
                corr.start -= 0.03 * T  # earlier, until the dip is shallow
            moves.append(corr)
            onset = corr.start
            end = max(t + T, onset + Tc)
        else:
            moves.append(_Move(t, T, pos, target, bulge, shape, reach, label))
            end = t + T
        pos = target
        reach += 1
        u = rng.random()
        if distractor:
            t = end + rng.uniform(4.0, 10.0)
        elif family == "overlap" and u < 0.4:
            t = end - T * rng.uniform(0.12, 0.3)  # the next reach starts before this ends
        elif family == "overlap" and u < 0.6:
            t = end + rng.uniform(0.0, 0.04)  # chained: no pause
        else:
            t = end + rng.uniform(0.35, 1.8)
    return moves


def _hand_track(moves: list[_Move], side: str, t: np.ndarray) -> np.ndarray:
    p = np.repeat(_REST[side][None, :], t.size, axis=0)
    for m in moves:
        p = p + m.displacement(t)
    return p


def _speed(p: np.ndarray, rate: float) -> np.ndarray:
    return np.linalg.norm(np.gradient(p, axis=0), axis=1) * rate


def _pair_speeds(a: _Move, b: _Move) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speeds (m/s, on a 2 kHz grid from a's start to b's end) of a, b and their sum."""
    t = np.arange(a.start, max(a.end, b.end), 1.0 / 2000.0)
    da, db = a.displacement(t), b.displacement(t)
    return _speed(da, 2000.0), _speed(db, 2000.0), _speed(da + db, 2000.0)


def _shallow(primary: _Move, corr: _Move) -> bool:
    """The summed speed never falls below half the correction's peak between the peaks."""
    va, vb, both = _pair_speeds(primary, corr)
    ia, ib = int(np.argmax(va)), int(np.argmax(vb))
    return ib <= ia or bool(both[ia : ib + 1].min() >= 0.5 * vb.max())


def _separate_overlaps(moves: list[_Move], side: str, rate: float, duration: float) -> list[_Move]:
    """Delay an overlapping reach until its dip is below 60 % of the smaller peak."""
    for k in range(1, len(moves)):
        a, b = moves[k - 1], moves[k]
        if a.reach == b.reach:
            continue
        for _ in range(40):
            if b.start >= a.end:
                break
            va, vb, both = _pair_speeds(a, b)
            ia, ib = int(np.argmax(va)), int(np.argmax(vb))
            dip = both[ia : ib + 1].min() if ib > ia else 0.0
            if ib > ia and dip < 0.6 * min(va.max(), vb.max()):
                break
            shift = 0.04 * b.duration
            for m in moves[k:]:
                m.start += shift
    return [m for m in moves if m.end < duration - 0.3]


def _plan_nods(rng: np.random.Generator, duration: float) -> list[tuple[float, float, float]]:
    """(start, duration, amplitude rad) of each half-nod (down, then up)."""
    out = []
    t = rng.uniform(1.0, 4.0)
    while True:
        amp = np.deg2rad(rng.uniform(8.0, 18.0))
        d1, hold, d2 = rng.uniform(0.3, 0.5), rng.uniform(0.05, 0.3), rng.uniform(0.3, 0.55)
        if t + d1 + hold + d2 > duration - 0.5:
            break
        out.append((t, d1, amp))
        out.append((t + d1 + hold, d2, -amp))
        t += d1 + hold + d2 + rng.uniform(3.0, 8.0)
    return out


# ------------------------------------------------------------------------------ body
def _smooth_noise(
    rng: np.random.Generator, n: int, rate: float, fmax: float, shape=()
) -> np.ndarray:
    """Gaussian noise low-passed below ``fmax`` Hz (FFT mask), unit RMS, shape (n, *shape)."""
    w = rng.normal(size=(n, *shape))
    f = np.fft.rfftfreq(n, 1.0 / rate)
    spec = np.fft.rfft(w, axis=0)
    spec[f > fmax] = 0.0
    spec[0] = 0.0
    out = np.fft.irfft(spec, n=n, axis=0)
    return out / max(float(out.std()), 1e-12)


def _band_noise(rng: np.random.Generator, n: int, rate: float, f0: float, shape=()) -> np.ndarray:
    w = rng.normal(size=(n, *shape))
    f = np.fft.rfftfreq(n, 1.0 / rate)
    spec = np.fft.rfft(w, axis=0)
    spec[np.abs(f - f0) > 1.0] = 0.0
    out = np.fft.irfft(spec, n=n, axis=0)
    return out / max(float(out.std()), 1e-12)


def _pink(rng: np.random.Generator, n: int, rate: float, shape=()) -> np.ndarray:
    """1/f noise (power ~ 1/f above 0.05 Hz), unit RMS."""
    w = rng.normal(size=(n, *shape))
    f = np.fft.rfftfreq(n, 1.0 / rate)
    spec = np.fft.rfft(w, axis=0)
    spec = spec / np.sqrt(np.maximum(f, 0.05)).reshape(-1, *([1] * len(shape)))
    spec[0] = 0.0
    out = np.fft.irfft(spec, n=n, axis=0)
    return out / max(float(out.std()), 1e-12)


def _two_link_elbow(sh: np.ndarray, hand: np.ndarray, side: str) -> np.ndarray:
    """Elbow from shoulder and hand (upper arm 0.30 m, elbow-to-hand 0.36 m), out to the side."""
    l1, l2 = 0.30, 0.36
    d_vec = hand - sh
    d = np.clip(np.linalg.norm(d_vec, axis=1, keepdims=True), 0.08, l1 + l2 - 1e-3)
    n = d_vec / d
    a = (l1**2 - l2**2 + d**2) / (2 * d)
    r = np.sqrt(np.clip(l1**2 - a**2, 0.0, None))
    sign = -1.0 if side == "R" else 1.0
    g = np.array([-0.45, 0.75 * sign, -0.5])  # elbow out, back and down: far from the arm
    g = g - np.sum(g * n, axis=1, keepdims=True) * n
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    return sh + a * n + r * g


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def _body(
    rng: np.random.Generator,
    t: np.ndarray,
    rate: float,
    hands: dict[str, np.ndarray],
    pitch: np.ndarray,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, Any]]:
    """Joint centres (intended, with sway) and the frames the markers need."""
    n = t.size
    sway_amp = rng.uniform(0.002, 0.006)
    sway = _smooth_noise(rng, n, rate, rng.uniform(0.03, 0.3), (3,)) * sway_amp
    sway[:, 2] *= 0.2
    J: dict[str, np.ndarray] = {}
    pelvis0 = np.array([0.0, 0.0, 1.0])
    J["Pelvis"] = pelvis0 + 0.3 * sway
    J["Thorax"] = np.array([0.0, 0.0, 1.25]) + 0.7 * sway
    J["Neck"] = np.array([0.0, 0.0, 1.45]) + sway
    protraction = {}
    for side in ("R", "L"):
        sh0 = _SHOULDER[side] + sway
        ext = np.clip(np.linalg.norm(hands[side] - sh0, axis=1) - 0.42, 0.0, None)
        gain = rng.uniform(0.1, 0.25)
        protraction[side] = gain
        sh = sh0 + np.c_[gain * ext, np.zeros(n), 0.3 * gain * ext]
        J[f"{side}Shoulder"] = sh
        J[f"{side}Elbow"] = _two_link_elbow(sh, hands[side], side)
        u = _unit(hands[side] - J[f"{side}Elbow"])
        J[f"{side}Wrist"] = hands[side] - 0.085 * u
        J[f"{side}Hand"] = hands[side]
        sign = -1.0 if side == "R" else 1.0
        J[f"{side}Hip"] = np.array([0.0, 0.1 * sign, 0.95]) + 0.3 * sway
        J[f"{side}Knee"] = np.array([0.03, 0.11 * sign, 0.52]) + 0.1 * sway
        J[f"{side}Ankle"] = np.array([0.0, 0.12 * sign, 0.08]) + 0.0 * sway
        J[f"{side}Toe"] = np.array([0.14, 0.13 * sign, 0.02]) + 0.0 * sway
    # the head pitches about the neck
    c, s = np.cos(pitch), np.sin(pitch)
    arm = np.array([0.03, 0.0, 0.13])
    head = np.c_[c * arm[0] + s * arm[2], np.zeros(n), -s * arm[0] + c * arm[2]]
    J["Head"] = J["Neck"] + head
    frames = {"pitch": pitch}
    return J, frames, {"sway_mm": 1000 * sway_amp, "protraction_gain": protraction}


def _rot_pitch(v: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    c, s = np.cos(pitch)[:, None], np.sin(pitch)[:, None]
    return np.c_[
        c[:, 0] * v[0] + s[:, 0] * v[2], np.full(pitch.size, v[1]), -s[:, 0] * v[0] + c[:, 0] * v[2]
    ]


def _markers(J: dict[str, np.ndarray], pitch: np.ndarray, marker_set: str) -> dict[str, np.ndarray]:
    """Marker positions (m) of a marker set from the joint centres (means = joint centres)."""
    M: dict[str, np.ndarray] = {}
    head_corners = {
        "FL": (0.08, 0.075, 0.02),
        "FR": (0.08, -0.075, 0.02),
        "BL": (-0.08, 0.075, 0.02),
        "BR": (-0.08, -0.075, 0.02),
    }
    lat = {}
    for side in ("R", "L"):
        u = _unit(J[f"{side}Hand"] - J[f"{side}Elbow"])
        l_vec = _unit(np.cross(u, np.array([0.0, 0.0, 1.0])))
        lat[side] = l_vec
    if marker_set == "mocaptoolbox-28":
        for k, off in head_corners.items():
            M[f"Head_{k}"] = J["Head"] + _rot_pitch(np.array(off), pitch)
        for side, suf in (("L", "L"), ("R", "R")):
            M[f"Shoulder_{suf}"] = J[f"{side}Shoulder"]
            M[f"Elbow_{suf}"] = J[f"{side}Elbow"]
            M[f"Radius_{suf}"] = J[f"{side}Wrist"] + 0.025 * lat[side]
            M[f"Ulna_{suf}"] = J[f"{side}Wrist"] - 0.025 * lat[side]
            M[f"Finger_{suf}"] = J[f"{side}Hand"]
            M[f"Knee_{suf}"] = J[f"{side}Knee"]
            M[f"Ankle_{suf}"] = J[f"{side}Ankle"]
            M[f"BigToe_{suf}"] = J[f"{side}Toe"] + np.array([0.0, 0.03, 0.0])
            M[f"Pinkie_{suf}"] = J[f"{side}Toe"] - np.array([0.0, 0.03, 0.0])
        M["Spine"] = J["Thorax"] - np.array([0.1, 0.0, 0.0])
        M["Sternum"] = J["Thorax"] + np.array([0.1, 0.0, 0.0])
        for k, (dx, dy) in {
            "FL": (0.1, 0.12),
            "FR": (0.1, -0.12),
            "BL": (-0.1, 0.1),
            "BR": (-0.1, -0.1),
        }.items():
            M[f"Hip_{k}"] = J["Pelvis"] + np.array([dx, dy, 0.0])
        return M
    if marker_set != "descriptive":
        raise ValueError(f"unknown marker set {marker_set!r}")
    for k, off in head_corners.items():
        name = {"FL": "HeadFront_L", "FR": "HeadFront_R", "BL": "HeadBack_L", "BR": "HeadBack_R"}[k]
        M[name] = J["Head"] + _rot_pitch(np.array(off), pitch)
    M["BackNeck"] = J["Neck"] - np.array([0.06, 0.0, 0.0])
    M["Jugular"] = J["Neck"] + np.array([0.06, 0.0, 0.0])
    M["MidBack"] = J["Thorax"] - np.array([0.1, 0.0, 0.0])
    M["Xiphoid"] = J["Thorax"] + np.array([0.1, 0.0, 0.0])
    for side in ("R", "L"):
        sign = -1.0 if side == "R" else 1.0
        M[f"Shoulder_{side}"] = J[f"{side}Shoulder"]
        M[f"LateralElbow_{side}"] = J[f"{side}Elbow"] + 0.035 * lat[side] * -sign
        M[f"MedialElbow_{side}"] = J[f"{side}Elbow"] - 0.035 * lat[side] * -sign
        M[f"RadialStyloid_{side}"] = J[f"{side}Wrist"] + 0.025 * lat[side]
        M[f"UlnarStyloid_{side}"] = J[f"{side}Wrist"] - 0.025 * lat[side]
        M[f"Knuckle_{side}"] = J[f"{side}Hand"] + 0.03 * lat[side]
        M[f"MC5_{side}"] = J[f"{side}Hand"] - 0.03 * lat[side]
        M[f"FrontWaist_{side}"] = J["Pelvis"] + np.array([0.1, 0.12 * -sign, 0.0])
        M[f"BackWaist_{side}"] = J["Pelvis"] + np.array([-0.1, 0.08 * -sign, 0.0])
        M[f"Knee_{side}"] = J[f"{side}Knee"]
        M[f"Ankle_{side}"] = J[f"{side}Ankle"]
        M[f"Toe_{side}"] = J[f"{side}Toe"]
    return M


def _hand_markers(marker_set: str, side: str) -> tuple[list[str], list[str]]:
    """(hand-segment markers, wrist markers) of one side."""
    if marker_set == "mocaptoolbox-28":
        return [f"Finger_{side}"], [f"Radius_{side}", f"Ulna_{side}"]
    return [f"Knuckle_{side}", f"MC5_{side}"], [f"RadialStyloid_{side}", f"UlnarStyloid_{side}"]


# ------------------------------------------------------------------------------ truth
def _reach_truth(moves: list[_Move], joint: str, t: np.ndarray, rate: float) -> list[dict]:
    """One truth row per reach; its peak is that of its own speed (its parts summed)."""
    rows = []
    for r in sorted({m.reach for m in moves}):
        ms = [m for m in moves if m.reach == r]
        start, end = min(m.start for m in ms), max(m.end for m in ms)
        i0, i1 = np.searchsorted(t, [start, end])
        own = _speed(sum(m.displacement(t[i0 : i1 + 1]) for m in ms), rate)
        peak = t[i0 + int(np.argmax(own))] if i1 > i0 + 1 else 0.5 * (start + end)
        kind = "reach+correction" if len(ms) > 1 else "reach"
        rows.append({"joint": joint, "start": start, "peak": float(peak), "end": end, "kind": kind})
    return rows


# ------------------------------------------------------------------------------ public
def foreign_recording(family: str, seed: int, /, *, duration: float = 60.0) -> ForeignRecording:
    """One recording of a foreign family (see the module documentation).

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    seed : int
        Seed: the same family and seed give the same recording.
    duration : float, default 60.0
        Length in s.

    Returns
    -------
    ForeignRecording

    Examples
    --------
    >>> rec = foreign_recording("skewed", 1, duration=8.0)
    >>> rec.params["family"], 50 <= rec.positions.attrs["rate"] <= 240
    ('skewed', True)
    """
    from kinelab.model.positions import make_positions

    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; expected one of {', '.join(FAMILIES)}")
    rng = np.random.default_rng([0xF0E1, FAMILIES.index(family), int(seed)])
    rate = float(rng.choice([50.0, 60.0, 100.0, 120.0, 150.0, 200.0, 240.0]))
    units = str(rng.choice(["mm", "m"]))
    marker_set = str(rng.choice(MARKER_SETS))
    noisy = family == "noisy"
    p: dict[str, Any] = {
        "family": family,
        "family_seed": int(seed),
        "seed": int(seed),
        "rate": rate,
        "units": units,
        "marker_set": marker_set,
        "duration": float(duration),
        "white_mm": float(rng.uniform(0.5, 1.5) if noisy else rng.uniform(0.0, 0.8)),
        "pink_mm": float(rng.uniform(0.4, 1.2) if noisy else rng.uniform(0.05, 0.4)),
        "drift_mm": float(rng.uniform(0.5, 3.0)),
        "tremor_mm": float(rng.uniform(0.1, 0.3) if noisy else rng.uniform(0.02, 0.15)),
        "tremor_hz": float(rng.uniform(8.0, 12.0)),
        "bursts_per_min": float(rng.uniform(3.0, 6.0) if noisy else rng.uniform(0.0, 3.0)),
        "distractors": ["head_nod", "left_reach"],
    }
    n = int(round(duration * rate))
    t = np.arange(n) / rate

    right = _plan_hand(rng, "R", duration, family, distractor=False)
    right = _separate_overlaps(right, "R", rate, duration)
    left = _plan_hand(rng, "L", duration, "mix", distractor=True)
    nods = _plan_nods(rng, duration)
    hands = {"R": _hand_track(right, "R", t), "L": _hand_track(left, "L", t)}
    pitch = np.zeros(n)
    nod_shape = _beta_shape(2.5, 3.2)
    for s0, d, amp in nods:
        tau = np.clip((t - s0) / d, 0.0, 1.0)
        pitch = pitch + amp * np.interp(tau, *nod_shape)
    J, _, body_params = _body(rng, t, rate, hands, pitch)
    p.update(body_params)

    # truth
    v_r, v_l = _speed(hands["R"], rate), _speed(hands["L"], rate)
    head_still = J["Neck"][0] + (J["Head"] - J["Neck"])  # the nod alone, without sway
    v_h = _speed(head_still, rate)
    rows = _reach_truth(right, "RHand", t, rate) + _reach_truth(left, "LHand", t, rate)
    for s0, d, amp in nods:
        i0, i1 = np.searchsorted(t, [s0, s0 + d])
        peak = t[i0 + int(np.argmax(v_h[i0 : i1 + 1]))] if i1 > i0 else s0 + d / 2
        rows.append(
            {
                "joint": "Head",
                "start": s0,
                "peak": float(peak),
                "end": s0 + d,
                "kind": "nod down" if amp > 0 else "nod up",
            }
        )
    truth = (
        pd.DataFrame(rows).sort_values(["start", "joint"], kind="mergesort").reset_index(drop=True)
    )
    p["profiles"] = [m.label for m in right]
    p["n_reaches"] = int((truth["joint"] == "RHand").sum())

    # markers and measurement
    M = _markers(J, pitch, marker_set)
    names = list(M)
    xyz = np.stack([M[k] for k in names], axis=1)  # (n, m, 3), m
    nm = len(names)
    xyz = xyz + 1e-3 * p["white_mm"] / np.sqrt(3) * rng.normal(size=xyz.shape)
    xyz = xyz + 1e-3 * p["pink_mm"] / np.sqrt(3) * _pink(rng, n, rate, (nm, 3))
    xyz = xyz + 1e-3 * p["drift_mm"] / np.sqrt(3) * _smooth_noise(rng, n, rate, 0.1, (nm, 3))
    for side in ("R", "L"):
        hand_m, wrist_m = _hand_markers(marker_set, side)
        trem = 1e-3 * p["tremor_mm"] / np.sqrt(3) * _band_noise(rng, n, rate, p["tremor_hz"], (3,))
        for k in hand_m:
            xyz[:, names.index(k)] += trem
        for k in wrist_m:
            xyz[:, names.index(k)] += 0.5 * trem
    gaps = []
    n_bursts = rng.poisson(p["bursts_per_min"] * duration / 60.0)
    for _ in range(n_bursts):
        if rng.random() < 0.5:
            group = _hand_markers(marker_set, "R")[0]
            k = names.index(str(rng.choice(group)))
        else:
            k = int(rng.integers(nm))
        g0 = rng.uniform(0.0, duration - 3.0)
        for _ in range(int(rng.integers(2, 6))):
            length = rng.uniform(0.03, 0.35)
            i0, i1 = int(g0 * rate), min(n, int((g0 + length) * rate) + 1)
            xyz[i0:i1, k] = np.nan
            gaps.append({"marker": names[k], "start": i0 / rate, "end": i1 / rate})
            g0 += length + rng.uniform(0.05, 0.5)
    p["n_gaps"] = len(gaps)
    scale = 1000.0 if units == "mm" else 1.0
    positions = make_positions(
        xyz * scale, names, rate, units=units, source=f"foreign:{family}:{seed}", format="synthetic"
    )
    joints = list(J)
    jc = make_positions(
        np.stack([J[k] for k in joints], axis=1), joints, rate, units="m", attrs={"kind": "joints"}
    )
    jc["position"].loc[{"marker": "RHand"}] = hands["R"]
    return ForeignRecording(
        positions=positions,
        truth=truth,
        joint_centres=jc,
        intended_speed={"RHand": v_r, "LHand": v_l, "Head": v_h},
        gaps=pd.DataFrame(gaps, columns=["marker", "start", "end"]),
        params=p,
    )

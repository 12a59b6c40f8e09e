"""Randomised overlapping minimum-jerk movements of one joint, with their truth.

The test bed of :func:`kinelab.decompose`: bouts of goal-directed point-to-point movements
whose submovements overlap in time (the next one starts before the previous one ends),
separated by pauses, sampled at a random rate with white marker noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from kinelab.errors import KinelabError
from kinelab.model.positions import make_positions

__all__ = ["OverlappingReaches", "evaluate_decomposition", "overlapping_reaches", "true_velocity"]


@dataclass(frozen=True)
class OverlappingReaches:
    """A synthetic recording of overlapping submovements and its truth.

    Attributes
    ----------
    positions : xarray.Dataset
        One marker (``joint``), mm, with noise; ``attrs["format"] == "synthetic"``.
    clean : xarray.Dataset
        The same without noise.
    truth : pandas.DataFrame
        One row per submovement, sorted by start: ``joint``, ``start``, ``peak``, ``end``,
        ``duration`` (s), ``amplitude`` (m), ``direction_x/y/z`` (unit vector), ``bout``
        (int: submovements of one bout overlap or follow each other), ``overlap`` (fraction
        of the shorter of it and the previous submovement of its bout spent together;
        NaN for a bout's first).
    params : dict
        The arguments and the drawn rate (Hz) and noise (mm).
    """

    positions: xr.Dataset
    clean: xr.Dataset
    truth: pd.DataFrame
    params: dict[str, Any] = field(default_factory=dict)


def overlapping_reaches(
    *,
    seed: int = 0,
    n_bouts: int = 6,
    per_bout: tuple[int, int] = (1, 4),
    overlap: tuple[float, float] = (0.0, 0.9),
    durations: tuple[float, float] = (0.25, 0.9),
    amplitudes: tuple[float, float] = (0.03, 0.30),
    rate: float | tuple[float, float] = (60.0, 120.0),
    noise: float | tuple[float, float] = (0.3, 1.0),
    pause: tuple[float, float] = (0.4, 1.2),
    joint: str = "RHand",
) -> OverlappingReaches:
    """Random bouts of overlapping minimum-jerk submovements of one joint in 3-D.

    Parameters
    ----------
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`; the same seed gives the same recording.
    n_bouts : int, default 6
        Number of bouts (runs of submovements between pauses).
    per_bout : (int, int), default (1, 4)
        Smallest and largest number of submovements in a bout (uniform).
    overlap : (float, float), default (0.0, 0.9)
        Range of the overlap of consecutive submovements of a bout, as a fraction of the
        shorter one's duration (uniform): 0 is back to back, 0.9 nearly simultaneous.
    durations : (float, float), default (0.25, 0.9)
        Range of submovement durations in s (uniform).
    amplitudes : (float, float), default (0.03, 0.30)
        Range of submovement amplitudes (distance travelled) in m (uniform).
    rate : float or (float, float), default (60.0, 120.0)
        Sampling rate in Hz, or the range it is drawn from (uniform).
    noise : float or (float, float), default (0.3, 1.0)
        Standard deviation of white marker noise per axis in mm, or its range (uniform);
        0 for none.
    pause : (float, float), default (0.4, 1.2)
        Range of the rest between bouts (and before the first, after the last) in s.
    joint : str, default "RHand"
        Marker name.

    Returns
    -------
    OverlappingReaches
        The noisy and clean positions and the truth table. The movements depend on
        ``seed`` and the ranges only: fixing ``rate`` or ``noise`` (e.g. ``noise=0``)
        gives the same movements as drawing them.

    Notes
    -----
    Each submovement moves the joint by ``amplitude · direction`` along the minimum-jerk
    profile ``x(s) = 10s³ − 15s⁴ + 6s⁵``, ``s = (t − start) / duration`` (Flash & Hogan
    1985); its speed is ``amplitude / duration · 30 s² (1 − s)²``, peaking at the
    middle. Directions are uniform on the sphere. The position is the sum of the
    submovements' displacements (superposition, Flash & Henis 1991), so during an overlap
    the velocities add as vectors.

    Examples
    --------
    >>> rec = overlapping_reaches(seed=1, n_bouts=2)
    >>> rec.positions.position.dims, rec.positions.attrs["units"]
    (('time', 'marker', 'axis'), 'mm')
    >>> bool((rec.truth.end > rec.truth.start).all())
    True
    """
    rng = np.random.default_rng(seed)

    def draw(value: float | tuple[float, float]) -> float:
        # always one draw, so a fixed rate or noise leaves the movements as they are
        u = float(rng.uniform())
        if isinstance(value, tuple):
            return float(value[0] + u * (value[1] - value[0]))
        return float(value)

    if n_bouts < 1 or per_bout[0] < 1 or per_bout[1] < per_bout[0]:
        raise KinelabError(f"need n_bouts >= 1 and 1 <= per_bout[0] <= per_bout[1], got {n_bouts}")
    fs = draw(rate)
    sigma = draw(noise)
    rows = []
    t = draw(pause)
    for bout in range(n_bouts):
        prev: tuple[float, float] | None = None  # (start, duration) of the bout's last reach
        for _ in range(int(rng.integers(per_bout[0], per_bout[1] + 1))):
            dur = draw(durations)
            amp = draw(amplitudes)
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            if prev is None:
                start, ov = t, float("nan")
            else:
                prev_start, prev_dur = prev
                ov = draw(overlap)
                start = prev_start + prev_dur - ov * min(dur, prev_dur)
            rows.append((bout, start, dur, amp, *direction, ov))
            prev = (start, dur)
            t = max(t, start + dur)
        t += draw(pause)
    truth = pd.DataFrame(
        rows,
        columns=[
            "bout",
            "start",
            "duration",
            "amplitude",
            "direction_x",
            "direction_y",
            "direction_z",
            "overlap",
        ],
    )
    truth["end"] = truth["start"] + truth["duration"]
    truth["peak"] = truth["start"] + 0.5 * truth["duration"]
    truth["joint"] = joint
    truth = truth.sort_values("start", kind="stable", ignore_index=True)
    truth = truth[
        [
            "joint",
            "start",
            "peak",
            "end",
            "duration",
            "amplitude",
            "direction_x",
            "direction_y",
            "direction_z",
            "bout",
            "overlap",
        ]
    ]

    n = int(np.ceil(t * fs)) + 1
    time = np.arange(n) / fs
    xyz = np.zeros((n, 3))
    for row in truth.itertuples():
        s = np.clip((time - row.start) / row.duration, 0.0, 1.0)
        profile = s**3 * (10.0 + s * (-15.0 + 6.0 * s))
        d = np.array([row.direction_x, row.direction_y, row.direction_z])
        xyz += profile[:, None] * (1000.0 * row.amplitude * d)[None, :]
    xyz += np.array([300.0, 200.0, 1000.0])
    noisy = xyz + rng.normal(scale=sigma, size=xyz.shape) if sigma > 0 else xyz.copy()
    params = {
        "seed": int(seed),
        "n_bouts": int(n_bouts),
        "per_bout": list(per_bout),
        "overlap": list(overlap),
        "durations": list(durations),
        "amplitudes": list(amplitudes),
        "rate": fs,
        "noise": sigma,
        "pause": list(pause),
    }
    attrs = {"generator": "kinelab.overlapping_reaches", "seed": int(seed)}
    positions = make_positions(
        noisy[:, None, :], [joint], fs, units="mm", format="synthetic", attrs=attrs
    )
    clean = make_positions(
        xyz[:, None, :], [joint], fs, units="mm", format="synthetic", attrs=attrs
    )
    return OverlappingReaches(positions=positions, clean=clean, truth=truth, params=params)


def true_velocity(recording: OverlappingReaches, /) -> np.ndarray:
    """The noiseless 3-D velocity (n, 3) of a recording, m/s, from its truth table.

    Parameters
    ----------
    recording : OverlappingReaches
        From :func:`overlapping_reaches`.

    Returns
    -------
    numpy.ndarray
        The sum of the true submovements' minimum-jerk velocities at the recording's times.

    Examples
    --------
    >>> rec = overlapping_reaches(seed=0, n_bouts=1, per_bout=(1, 1))
    >>> v = true_velocity(rec)
    >>> v.shape[1], bool(abs(np.linalg.norm(v, axis=1).max() - rec.truth.amplitude[0]
    ...                          * 1.875 / rec.truth.duration[0]) < 0.01)
    (3, True)
    """
    t = np.asarray(recording.positions["time"].values, dtype=float)
    out = np.zeros((t.size, 3))
    for row in recording.truth.itertuples(index=False):
        s = np.clip((t - row.start) / row.duration, 0.0, 1.0)
        d = np.array([row.direction_x, row.direction_y, row.direction_z])
        out += (30.0 * s**2 * (1 - s) ** 2 / row.duration)[:, None] * (row.amplitude * d)[None]
    return out


def evaluate_decomposition(
    recording: OverlappingReaches,
    submovements: pd.DataFrame,
    /,
    *,
    tolerance: float = 0.083,
    samples: int = 5,
) -> dict[str, Any]:
    """Score a decomposition of a recording of :func:`overlapping_reaches` against its truth.

    Parameters
    ----------
    recording : OverlappingReaches
        The recording (truth, positions).
    submovements : pandas.DataFrame
        ``kinelab.decompose(recording.positions)``.
    tolerance : float, default 0.083
        Onset matching tolerance in s (±83 ms: 5 samples at 60 Hz).
    samples : int, default 5
        The second tolerance, in samples of the recording (as SSSUMO scores onsets).

    Returns
    -------
    dict
        ``onset`` and ``onset_samples``: :func:`kinelab.synthetic.reaches.score_boundaries` of the
        submovement starts against the true starts at the two tolerances;
        ``bells_onset`` and ``bells_onset_samples``: the same for the starts of the bells
        of kinelab's default pipeline (``speed`` → ``find_extrema`` → ``find_bells``) on
        the same positions; ``r2``: R² of the reconstructed velocity
        (:func:`kinelab.decompose.reconstruct`) against the true, noiseless velocity,
        ``1 − Σ|v − v̂|² / Σ|v − mean v|²`` over all samples; ``sse`` and ``sst`` (its
        sums, m²/s², to pool over recordings); ``rate`` (Hz), ``noise`` (mm);
        ``confidence_near`` and ``confidence_far``: the confidences of the submovements
        whose onset lies within ``tolerance`` of some true onset, and of the others.

    Examples
    --------
    >>> from kinelab.decompose import decompose
    >>> rec = overlapping_reaches(seed=0, n_bouts=1, per_bout=(1, 1), noise=0.0)
    >>> e = evaluate_decomposition(rec, decompose(rec.positions))
    >>> e["onset"]["f1"], e["r2"] > 0.99
    (1.0, True)
    """
    from kinelab.bells import find_bells
    from kinelab.decompose import reconstruct
    from kinelab.extrema import find_extrema
    from kinelab.speed import speed
    from kinelab.synthetic.reaches import score_boundaries

    rate = float(recording.positions.attrs["rate"])
    truth = recording.truth["start"].to_numpy(float)
    joint = str(recording.truth["joint"].iloc[0])
    mine = submovements[submovements["joint"].astype(str) == joint]
    found = mine["start"].to_numpy(float)
    gap = (
        np.abs(found[:, None] - truth[None, :]).min(axis=1)
        if truth.size
        else np.full(found.size, np.inf)
    )
    conf = (
        mine["confidence"].to_numpy(float) if "confidence" in mine else np.full(found.size, np.nan)
    )
    v = speed(recording.positions)
    bells = find_bells(find_extrema(v), v)
    bell_starts = bells["start"].to_numpy(float)
    t = np.asarray(recording.positions["time"].values, dtype=float)
    true_v = true_velocity(recording)
    model = reconstruct(submovements, t, joint=joint)
    sse = float(np.sum((true_v - model) ** 2))
    sst = float(np.sum((true_v - true_v.mean(axis=0)) ** 2))
    tol_samples = samples / rate
    return {
        "onset": score_boundaries(found, truth, tolerance),
        "onset_samples": score_boundaries(found, truth, tol_samples),
        "bells_onset": score_boundaries(bell_starts, truth, tolerance),
        "bells_onset_samples": score_boundaries(bell_starts, truth, tol_samples),
        "r2": 1.0 - sse / sst if sst > 0 else float("nan"),
        "sse": sse,
        "sst": sst,
        "rate": rate,
        "noise": float(recording.params["noise"]),
        "confidence_near": conf[gap <= tolerance].tolist(),
        "confidence_far": conf[gap > tolerance].tolist(),
    }

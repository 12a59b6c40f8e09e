"""Signals with known answers, and scoring of segmentation boundaries.

Used by the tests, the benchmarks and the notebooks: minimum-jerk reaches (Flash & Hogan
1985) give positions whose speed is an exactly known bell, so the start, peak and end of
every movement are known; :func:`score_boundaries` compares found boundaries with truth.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike

from kinelab.errors import KinelabError
from kinelab.model.contracts import UNITS_TO_METRES, validate_positions
from kinelab.model.positions import make_positions

__all__ = [
    "Reach",
    "minimum_jerk",
    "minimum_jerk_profile",
    "minimum_jerk_speed",
    "reach_positions",
    "reach_speed",
    "with_gaps",
    "never_resting",
    "boundary_times",
    "score_boundaries",
    "signed_errors",
]


@dataclass(frozen=True)
class Reach:
    """One minimum-jerk point-to-point movement of one or several joints.

    Parameters
    ----------
    t0 : float
        Start time, s.
    duration : float
        Duration, s (speed is zero outside ``[t0, t0 + duration]``).
    displacement : tuple of 3 float
        Displacement vector, m.
    joints : tuple of str, optional
        Joints that make the movement (a rigid translation shared by all of them, e.g. a
        parent and a child moving together); ``None`` means every joint of the dataset.
    """

    t0: float
    duration: float
    displacement: tuple[float, float, float] = (0.3, 0.0, 0.0)
    joints: tuple[str, ...] | None = None

    @property
    def peak_time(self) -> float:
        """Time of peak speed, s (the middle of the movement)."""
        return self.t0 + 0.5 * self.duration

    @property
    def end(self) -> float:
        """End time, s."""
        return self.t0 + self.duration

    @property
    def distance(self) -> float:
        """Length of the straight path, m."""
        return float(np.linalg.norm(self.displacement))

    @property
    def peak_speed(self) -> float:
        """Peak speed of the movement alone, m/s (1.875 · distance / duration)."""
        return 1.875 * self.distance / self.duration

    def moves(self, joint: str) -> bool:
        """Whether ``joint`` takes part in this movement."""
        return self.joints is None or joint in self.joints


def _profile(t: np.ndarray, t0: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Normalised minimum-jerk position and its time derivative (1/s)."""
    if not duration > 0:
        raise KinelabError(f"duration must be > 0 s, got {duration!r}")
    tau = np.clip((np.asarray(t, dtype=np.float64) - t0) / duration, 0.0, 1.0)
    shape = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
    return shape, rate


def minimum_jerk(
    t: np.ndarray, t0: float, duration: float, start: Sequence[float], end: Sequence[float]
) -> np.ndarray:
    """Minimum-jerk positions from ``start`` to ``end`` (Flash & Hogan 1985).

    ``x(t) = start + (end − start) · (10 τ³ − 15 τ⁴ + 6 τ⁵)`` with
    ``τ = clip((t − t0) / duration, 0, 1)``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times, s.
    t0 : float
        Movement onset, s.
    duration : float
        Movement duration, s (> 0).
    start, end : array_like, shape (d,)
        Start and end positions (any length unit; the result has the same unit).

    Returns
    -------
    numpy.ndarray, shape (n, d)
        Positions; constant before ``t0`` and after ``t0 + duration``.

    Examples
    --------
    >>> import numpy as np
    >>> minimum_jerk(np.array([0.0, 0.5, 1.0]), 0.0, 1.0, [0.0, 0.0, 0.0], [0.2, 0.0, 0.0])
    array([[0. , 0. , 0. ],
           [0.1, 0. , 0. ],
           [0.2, 0. , 0. ]])
    """
    shape, _ = _profile(t, t0, duration)
    a = np.atleast_1d(np.asarray(start, dtype=np.float64))
    b = np.atleast_1d(np.asarray(end, dtype=np.float64))
    return a + (b - a) * shape[:, None]


def minimum_jerk_profile(tau: Any, /) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk position profile and its derivative on normalised time.

    The dimensionless form of :func:`minimum_jerk` (which scales it to positions and
    times); :mod:`kinelab.synthetic.dancer` builds its movements from it.

    Parameters
    ----------
    tau : array_like
        Normalised time ``(t - start) / duration`` (dimensionless); clipped to [0, 1].

    Returns
    -------
    s, ds : numpy.ndarray
        ``s = 10τ³ - 15τ⁴ + 6τ⁵`` (0 → 1) and ``ds/dτ = 30τ²(1 - τ)²`` (peak 1.875 at 0.5).

    Notes
    -----
    The trajectory that minimises the integrated squared jerk between two rest positions
    (Flash & Hogan 1985); its speed is a symmetric bell.

    Examples
    --------
    >>> s, ds = minimum_jerk_profile([0.0, 0.5, 1.0, 2.0])
    >>> s.tolist(), ds.tolist()
    ([0.0, 0.5, 1.0, 1.0], [0.0, 1.875, 0.0, 0.0])
    """
    x = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    x2 = x * x
    s = x2 * x * (10.0 + x * (-15.0 + 6.0 * x))
    ds = 30.0 * x2 * (1.0 - x) ** 2
    return s, ds


def minimum_jerk_speed(t: np.ndarray, t0: float, duration: float, distance: float) -> np.ndarray:
    """Exact speed of a minimum-jerk movement, ``30 τ² (1 − τ)² · distance / duration``.

    Parameters
    ----------
    t : array_like
        Times, s.
    t0, duration : float
        Onset and duration, s.
    distance : float
        Path length (unit *u*); the result is in *u*/s.

    Returns
    -------
    numpy.ndarray
        Speed at ``t``; its maximum, at ``t0 + duration / 2``, is ``1.875 · distance / duration``.

    Examples
    --------
    >>> float(minimum_jerk_speed(0.5, 0.0, 1.0, 0.2)[()])
    0.375
    """
    _, rate = _profile(t, t0, duration)
    return rate * float(distance)


def _as_reaches(reaches: Iterable[Reach | tuple]) -> list[Reach]:
    return [r if isinstance(r, Reach) else Reach(*r) for r in reaches]


def reach_positions(
    reaches: Iterable[Reach | tuple],
    /,
    *,
    rate: float = 100.0,
    duration: float | None = None,
    joints: Sequence[str] = ("RHand",),
    origin: dict[str, Sequence[float]] | None = None,
    units: str = "m",
    noise: float = 0.0,
    seed: int = 0,
) -> xr.Dataset:
    """Position dataset of joints making a sequence of minimum-jerk reaches.

    Each joint starts at its origin and accumulates the displacements of the reaches it
    takes part in (reaches may overlap in time: their velocities add).

    Parameters
    ----------
    reaches : iterable of Reach or (t0, duration, displacement[, joints]) tuples
        The movements (times in s, displacements in m).
    rate : float, default 100.0
        Sampling rate, Hz.
    duration : float, optional
        Length of the recording, s; default: 0.5 s after the last movement ends.
    joints : sequence of str, default ("RHand",)
        Joint names (the ``marker`` coordinate).
    origin : dict, optional
        Start position of each joint, m; default: joint *k* at ``(0, 0.1 k, 1.0)``.
    units : {"m", "mm"}, default "m"
        Length unit of the returned dataset.
    noise : float, default 0.0
        Standard deviation of white Gaussian noise added to every coordinate, m.
    seed : int, default 0
        Seed of the noise generator.

    Returns
    -------
    xarray.Dataset
        A valid position dataset (``source="synthetic"``, ``format="array"``,
        ``attrs["kind"]="joints"``).

    Examples
    --------
    >>> ds = reach_positions([Reach(0.5, 1.0, (0.3, 0.0, 0.0))], rate=100.0)
    >>> ds.sizes["time"], float(ds.position[-1, 0, 0] - ds.position[0, 0, 0])
    (200, 0.3)
    """
    plan = _as_reaches(reaches)
    names = [str(j) for j in joints]
    if duration is None:
        duration = max((r.end for r in plan), default=0.0) + 0.5
    n = max(1, int(round(float(duration) * float(rate))))
    t = np.arange(n) / float(rate)
    xyz = np.zeros((n, len(names), 3))
    for k, name in enumerate(names):
        xyz[:, k, :] = (origin or {}).get(name, (0.0, 0.1 * k, 1.0))
        for r in plan:
            if r.moves(name):
                xyz[:, k, :] += minimum_jerk(t, r.t0, r.duration, (0, 0, 0), r.displacement)
    if noise:
        xyz = xyz + np.random.default_rng(seed).normal(0.0, float(noise), xyz.shape)
    scale = 1.0 / UNITS_TO_METRES[units] if units in UNITS_TO_METRES else 1.0
    return make_positions(
        xyz * scale, names, rate, units=units, source="synthetic", attrs={"kind": "joints"}
    )


def reach_speed(reaches: Iterable[Reach | tuple], t: np.ndarray, joint: str) -> np.ndarray:
    """Exact speed (m/s) of ``joint`` at times ``t`` (s) for a list of reaches.

    Examples
    --------
    >>> float(reach_speed([Reach(0.0, 1.0, (0.2, 0.0, 0.0))], [0.5], "RHand")[0])
    0.375
    """
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    vel = np.zeros((t.size, 3))
    for r in _as_reaches(reaches):
        if r.moves(joint):
            _, rate = _profile(t, r.t0, r.duration)
            vel += rate[:, None] * np.asarray(r.displacement, dtype=np.float64)
    return np.linalg.norm(vel, axis=1)


def with_gaps(ds: xr.Dataset, gaps: Iterable[tuple[str, float, float]], /) -> xr.Dataset:
    """Copy of a position dataset with NaN over ``[t_start, t_stop)`` s for each joint.

    Parameters
    ----------
    ds : xarray.Dataset
        Position dataset (not modified).
    gaps : iterable of (joint, t_start, t_stop)
        Gaps to punch, times in s.

    Returns
    -------
    xarray.Dataset
        A new dataset, same attrs.

    Examples
    --------
    >>> ds = reach_positions([Reach(0.5, 1.0)], rate=100.0)
    >>> gappy = with_gaps(ds, [("RHand", 1.0, 1.05)])
    >>> int(gappy.position.isnull().any("axis").sum())
    5
    """
    validate_positions(ds)
    xyz = ds["position"].values.copy()
    t = ds["time"].values
    markers = [str(m) for m in ds["marker"].values]
    for joint, a, b in gaps:
        rows = (t >= a - 1e-9) & (t < b - 1e-9)
        xyz[rows, markers.index(joint), :] = np.nan
    extra = {k: v for k, v in ds.attrs.items() if k not in ("rate", "units", "source", "format")}
    return make_positions(
        xyz,
        markers,
        ds.attrs["rate"],
        units=ds.attrs["units"],
        source=ds.attrs.get("source", ""),
        format=ds.attrs.get("format", "array"),
        attrs=extra,
    )


def never_resting(
    seed: int = 0,
    /,
    *,
    duration: float = 26.0,
    rate: float = 100.0,
    noise: float = 0.0005,
    overlap: tuple[float, float] = (0.2, 0.45),
    units: str = "m",
) -> tuple[xr.Dataset, np.ndarray]:
    """A hand that never rests (a dancer's), and the speed minima that bound its movements.

    Parameters
    ----------
    seed : int, default 0
        Seed of the movements and of the noise.
    duration : float, default 26.0
        Length of the recording, s.
    rate : float, default 100.0
        Sampling rate, Hz.
    noise : float, default 0.0005
        Standard deviation of white noise on every coordinate, m.
    overlap : (float, float), default (0.2, 0.45)
        Range of the fraction of each reach's duration that the next one overlaps: the
        hand never stops, and the speed between two reaches dips to a median 45 % of the
        lower peak (10 % of the dips are shallower than 80 % of it).
    units : {"m", "mm"}, default "m"
        Length unit of the returned dataset.

    Returns
    -------
    positions : xarray.Dataset
        One joint, ``RHand``, making minimum-jerk reaches of 0.5-0.9 s and 15-40 cm in
        random 3-D directions, each starting before the previous one ends (its speed
        only touches a few cm/s for an instant, where a reach reverses the previous
        one); the recording starts and ends 1 s into that sequence, in movements.
    boundaries : numpy.ndarray
        The true boundaries, s: for every two consecutive reaches, the time of the
        minimum of the noiseless speed (central differences) between their peaks, at
        least 0.3 s from either end of the recording.

    Examples
    --------
    >>> ds, boundaries = never_resting(0, duration=10.0)
    >>> ds.sizes["time"], boundaries.size
    (1000, 20)
    >>> v = np.linalg.norm(np.gradient(ds["position"].values[:, 0], 0.01, axis=0), axis=1)
    >>> round(float(np.mean(v < 0.05)), 3)  # never at rest
    0.0
    """
    rng = np.random.default_rng(int(seed))
    lo, hi = (float(x) for x in overlap)
    if not 0.0 <= lo <= hi < 1.0:
        raise KinelabError(f"overlap must be 0 <= low <= high < 1, got {overlap!r}")
    t0, reaches = 0.0, []
    while t0 < duration + 2.0:
        d = float(rng.uniform(0.5, 0.9))
        u = rng.normal(size=3)
        step = float(rng.uniform(0.15, 0.4)) * u / np.linalg.norm(u)
        reaches.append(Reach(t0, d, (float(step[0]), float(step[1]), float(step[2]))))
        t0 += d * (1.0 - float(rng.uniform(lo, hi)))
    span = duration + 2.0 + 1.0 / rate
    ds = reach_positions(reaches, rate=rate, noise=noise, seed=int(seed), duration=span)
    clean = reach_positions(reaches, rate=rate, duration=span)
    t = clean["time"].values
    v = np.linalg.norm(np.gradient(clean["position"].values[:, 0], 1.0 / rate, axis=0), axis=1)
    peaks = np.array([r.peak_time for r in reaches])
    i0, i1 = np.searchsorted(t, peaks[:-1]), np.searchsorted(t, peaks[1:])
    dips = np.array([t[a + int(np.argmin(v[a : b + 1]))] for a, b in zip(i0, i1, strict=True)])
    first = int(round(rate))
    cut = ds.isel(time=slice(first, first + int(round(duration * rate))))
    cut = cut.assign_coords(time=cut["time"].values - t[first])
    if units != "m":
        cut["position"] = cut["position"] / UNITS_TO_METRES[units]
        cut.attrs["units"] = units
    dips = dips - t[first]
    keep = (dips >= 0.3) & (dips <= duration - 0.3)
    return cut, dips[keep]


def boundary_times(bells: pd.DataFrame, /, joint: str | None = None) -> np.ndarray:
    """Sorted unique start and end times (s) of a bell table, optionally for one joint.

    Examples
    --------
    >>> b = pd.DataFrame({"joint": ["A", "A"], "start": [0.0, 1.0], "end": [1.0, 2.0]})
    >>> boundary_times(b)
    array([0., 1., 2.])
    """
    rows = bells if joint is None else bells[bells["joint"] == joint]
    return np.unique(np.concatenate([rows["start"].to_numpy(float), rows["end"].to_numpy(float)]))


def signed_errors(found: ArrayLike, truth: ArrayLike, tolerance: float) -> np.ndarray:
    """Signed errors ``found - truth`` (s) of the one-to-one matches within ±tolerance.

    Parameters
    ----------
    found, truth : array_like of float
        Boundary times, s.
    tolerance : float
        Largest ``|found - truth|`` for a match, s.

    Returns
    -------
    numpy.ndarray
        One signed error per match (the matching of :func:`score_boundaries`), in the
        order of the true times; positive = found late.

    Examples
    --------
    >>> signed_errors([0.98, 2.0, 3.5], [1.0, 2.05, 3.0, 4.0], 0.1).round(2).tolist()
    [-0.02, -0.05]
    """
    f = np.sort(np.asarray(found, dtype=np.float64).ravel())
    g = np.sort(np.asarray(truth, dtype=np.float64).ravel())
    f, g = f[np.isfinite(f)], g[np.isfinite(g)]
    tol = float(tolerance)
    i = j = 0
    out: list[float] = []
    while i < f.size and j < g.size:
        if f[i] < g[j] - tol:
            i += 1
        elif g[j] < f[i] - tol:
            j += 1
        else:
            out.append(f[i] - g[j])
            i += 1
            j += 1
    return np.asarray(out, dtype=np.float64)


def score_boundaries(found: ArrayLike, truth: ArrayLike, tolerance: float) -> dict[str, float]:
    """Match found boundary times to true ones one-to-one within ±tolerance; score them.

    Parameters
    ----------
    found, truth : array_like of float
        Boundary times, s (any order; NaN ignored).
    tolerance : float
        Largest ``|found − truth|`` for a match, s.

    Returns
    -------
    dict
        ``precision`` (matched / found), ``recall`` (matched / truth), ``f1`` (their
        harmonic mean), ``n_found``, ``n_truth``, ``n_matched`` and ``mean_abs_error``
        (mean ``|found − truth|`` over matches, s; NaN without matches). With nothing found
        precision is 1.0 (nothing wrong was reported); with no truth recall is 1.0; f1 is 0.0
        when both precision and recall are 0.

    Notes
    -----
    Greedy matching on the sorted times (two pointers): the earliest unmatched found time
    and truth time are matched when within tolerance, otherwise the earlier of the two is
    dropped. On a line with one tolerance window this greedy choice yields a maximum
    number of matches (an exchange argument: matching the two earliest compatible times
    never prevents another match), so it is optimal in count, though not necessarily in
    total error. Cost O(n log n) for the sorts, O(n) for the scan.

    Examples
    --------
    >>> s = score_boundaries([0.98, 2.0, 3.5], [1.0, 2.05, 3.0, 4.0], tolerance=0.1)
    >>> s["n_matched"], s["precision"], s["recall"]
    (2, 0.6666666666666666, 0.5)
    """
    f = np.asarray(found, dtype=np.float64).ravel()
    g = np.asarray(truth, dtype=np.float64).ravel()
    f, g = f[np.isfinite(f)], g[np.isfinite(g)]
    errors = np.abs(signed_errors(f, g, tolerance))
    m = int(errors.size)
    precision = m / f.size if f.size else 1.0
    recall = m / g.size if g.size else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "n_found": int(f.size),
        "n_truth": int(g.size),
        "n_matched": m,
        "mean_abs_error": float(np.mean(errors)) if m else float("nan"),
    }

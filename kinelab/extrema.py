"""Step 3 of the method: velocity-based extrema of joint speed (Osaki et al. 2000).

:func:`find_extrema` marks, per joint, the speed maxima, the minima between them, the
arrivals at and departures from rest, and the edges of the recording; consecutive
boundary–maximum–boundary triples are the bell-shaped waveforms of
:func:`kinelab.bells.find_bells`.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Mapping

import numpy as np
import pandas as pd
import xarray as xr

from kinelab._checks import non_negative
from kinelab._params import record_params
from kinelab.errors import KinelabError
from kinelab.model.contracts import validate_speed
from kinelab.settings import DEFAULTS
from kinelab.settings import PAPER as PAPER_SETTINGS
from kinelab.speed import valid_runs

__all__ = [
    "find_extrema",
    "calibrate_rest",
    "place_at_floor",
    "EXTREMA_COLUMNS",
    "KINDS",
    "START_KINDS",
    "END_KINDS",
    "PAPER",
    "PLACEMENTS",
    "MERGES",
]

#: Columns of the table returned by :func:`find_extrema`.
EXTREMA_COLUMNS = ("joint", "index", "time", "kind", "speed")
#: The kinds of extrema.
KINDS = ("min", "max", "rest-start", "rest-end", "edge")
#: Kinds that can start a bell.
START_KINDS = ("min", "rest-end", "edge")
#: Kinds that can end a bell.
END_KINDS = ("min", "rest-start", "edge")

#: Where a rest boundary is placed (see :func:`find_extrema`).
PLACEMENTS = ("onset", "floor", "crossing", "settle")
# Each placement as the ``floor`` argument of the per-joint detector.
_FLOOR_OF: dict[str, bool | str] = {
    "onset": "onset",
    "floor": True,
    "crossing": False,
    "settle": "settle",
}
#: Over-detection criteria of the dip merging (see :func:`find_extrema`).
MERGES = ("prominence", "osaki")
#: ``placement="onset"``: the flank is read where it crosses these fractions of its rise.
ONSET_LEVELS = (0.2, 0.5)
#: ``placement="settle"``: an onset whose speed is above this many times its stop's median
#: speed (the noise factor of :func:`calibrate_rest`) ...
SETTLE_LEVEL = 3.0
#: ... and above the local floor by more than this fraction of the flank's rise has not
#: reached rest: the boundary goes to the floor (see :func:`find_extrema`, rule 6).
SETTLE_RISE = 0.01
#: ``min_distance="auto"``: the distance covered at the rest speed in this time, s.
MIN_DISTANCE_TIME = 0.4
#: The settings of the paper's method (Osaki et al. 2000 with fixed thresholds), for
#: ``find_extrema(speed, **PAPER)`` (from :data:`kinelab.settings.PAPER`).
PAPER = PAPER_SETTINGS.extrema_settings()

# calibrate_rest: noise factor, movement fraction, lowest rest speed (m/s), window (samples).
_NOISE_FACTOR = 3.0
_MOVE_FRACTION = 0.05
_REST_FLOOR = 0.02
_SAMPLE_CAP = 6_000
# calibrate_rest of a joint that never rests: its slowest phases (the floor) faster than
# this (m/s, the paper's fixed rest speed) and than _NOISE_FACTOR times its noise speed;
# its rest speed then at most this fraction of its movement scale.
_NEVER_REST_SPEED = 0.05
_REST_CAP = 0.10
# min_distance="auto": the smallest movement that can be an attention point, m.
_DISTANCE_FLOOR = 0.01

# Differences of speed below this (m/s, relative to the run's peak when above 1 m/s) are
# exact plateaus: floating-point ripple of a constant speed is not a sign change.
_FLAT = 1e-9

#: Joints whose extrema are found together (:func:`_batch_extrema`) hold at most this many
#: samples in all: their runs are one array and each rule one pass over it, so the work per
#: joint is a few array operations; the working memory, a few arrays of that size.
_BATCH_SAMPLES = 1 << 16

# Internal codes.
_MIN, _MAX, _REST_START, _REST_END, _EDGE = range(5)


def find_extrema(
    speed: xr.DataArray,
    /,
    *,
    rest_speed: float | str = DEFAULTS.rest_speed,
    min_distance: float | str = DEFAULTS.min_distance,
    edges: bool = DEFAULTS.edges,
    placement: str = DEFAULTS.placement,
    merge: str = DEFAULTS.merge,
    min_prominence: float = DEFAULTS.min_prominence,
    min_pause: float = DEFAULTS.min_pause,
    pause_noise: float = DEFAULTS.pause_noise,
    noise_speed: Mapping[str, float] | None = None,
    knee_level: float = DEFAULTS.knee_level,
    knee_tail: float = DEFAULTS.knee_tail,
    knee_shape: float = DEFAULTS.knee_shape,
    knees_first: bool = DEFAULTS.knees_first,
    moving_edges: bool = DEFAULTS.moving_edges,
) -> pd.DataFrame:
    """Velocity-based segmentation points of every joint's speed.

    Parameters
    ----------
    speed : xarray.DataArray
        Speed on dims ``("time", "marker")`` in m/s, as returned by
        :func:`kinelab.speed.speed`; NaN where unknown.
    rest_speed : float or "auto", default "auto"
        Speed in m/s below which a joint counts as at rest ("zero" speed). ``"auto"``:
        calibrated per joint from the recording itself (:func:`calibrate_rest`); a number
        is used for every joint (the paper's fixed threshold, e.g. 0.05).
    min_distance : float or "auto", default "auto"
        Travelled distance in m (∫ speed dt) below which a dip/peak pair (``merge="osaki"``
        or ``"prominence"``), or an isolated bell between rests, is an over-detection and
        is merged away. ``"auto"``: per joint, the distance covered in
        :data:`MIN_DISTANCE_TIME` (0.4 s) at the joint's rest speed.
    edges : bool, default True
        Report the first and last valid samples of every run as ``"edge"`` boundaries, so
        that movements cut by the start or end of the recording, or by a long gap, still
        form bells.
    placement : {"settle", "onset", "floor", "crossing"}, default "settle"
        Where a rest boundary goes. ``"crossing"`` (the paper): at the sample where speed
        crosses ``rest_speed`` -- late for departures, early for arrivals, by the time a
        movement takes to rise through the threshold. ``"onset"`` and ``"floor"``: the
        threshold only *detects* the rest; the departure is moved back from the crossing,
        and the arrival forward, to the movement's onset read from its flank
        (``"onset"``, see Notes) or to the local speed floor (``"floor"``,
        :func:`place_at_floor`). ``"settle"`` (the default): as ``"onset"``, but a
        boundary whose flank is still moving at the onset read from it goes to the floor
        (rule 6, see Notes).
    merge : {"prominence", "osaki"}, default "prominence"
        The over-detection criterion of rule 4 (see Notes). ``"osaki"``: the spatial
        criterion of Osaki et al. (a dip/peak pair travelling less than ``min_distance``).
        ``"prominence"``: that, *or* a dip whose depth below the lower of its two
        neighbouring peaks is less than ``min_prominence`` times that peak.
    min_prominence : float, default 0.15
        Relative depth (0-1) a dip needs to stay a boundary with ``merge="prominence"``.
    min_pause : float, default 0.2
        Shortest stop, in s, that keeps two boundaries (an arrival and a departure); a
        shorter one -- a brief stop between two movements -- gives one boundary at its
        middle, as a dip does. Measured between the placed boundaries (with
        ``knees_first``, after rule 7 has moved a creeping stop's to its knees); 0 keeps
        every pause (the paper; ``placement="crossing"`` with 0 applies no such rule).
    pause_noise : float, default 4.75
        A brief stop (shorter than ``min_pause``) keeps its two boundaries when its mean
        speed between the placed arrival and departure is below ``pause_noise`` times
        ``noise_speed[joint]``, the speed the joint's position noise alone gives at rest:
        the joint truly rests. A hand that creeps through a grasp (the labelled reaches:
        15-52 mm/s, 4.9-45 times its noise speed) gives one boundary, as its labellers
        mark one; a true 0.1-0.2 s rest averages 1.0-4.7 times it (the synthetic TRAIN
        recordings). 0: every brief stop gives one boundary (kinelab's rule before this setting).
    noise_speed : mapping of str to float, optional
        Each joint's speed at rest from its position noise alone, m/s
        (``kinelab.speed.rest_noise(joints)["speed"]``, which :func:`kinelab.segment`
        passes, as a :class:`kinelab.speed.RestNoise` that estimates a joint's noise only
        when one of its brief stops needs it). A speed does not show its noise: without it
        (or for a joint missing or NaN in it) the limit is 0 and every brief stop gives one
        boundary. With ``rest_speed="auto"`` it also tells a joint that never rests from a
        noisy one (:func:`calibrate_rest`, read only where the slowest phases reach 0.05 m/s).
    knee_level : float, default 2.0
        With ``placement="onset"``: a stop the joint creeps through (its mean speed at or
        above the ``pause_noise`` limit, as for a brief stop) that keeps two boundaries
        has its arrival moved back, and its departure forward, to the *knee*, where the
        flank meets ``knee_level`` times the stop's own level (its median speed while below
        ``rest_speed``), when the flank reaches that level at least ``knee_tail`` from the
        onset read from it (a slow tail, which belongs to the stop). 0: off (every boundary
        at the onset, kinelab's rule before this setting). See Notes, rule 7.
    knee_tail : float, default 0.15
        Shortest tail, s, that moves a creeping stop's boundary to the knee: a minimum-jerk
        flank reaches twice its stop's level a few tens of ms before its onset.
    knee_shape : float, default 0.0
        When positive, a creeping stop's boundary also moves to the knee (by any amount)
        when its flank is not minimum-jerk-like: the time from 50 % to 20 % of its rise
        (above the stop's slowest speed) is at least ``knee_shape`` times the time from its
        peak to 50 %, a ratio (0.374 for a minimum-jerk flank, 0.6 for one braking at a
        constant rate; 0.5 lies between them). 0: off (the tail test alone; the protocol
        of ``benchmarks/bench_accuracy.py`` did not choose it, see the README).
    knees_first : bool, default True
        With ``placement="onset"`` or ``"settle"`` and ``knee_level > 0``: rule 7 (knees)
        places a creeping stop's boundaries *before* ``min_pause`` decides whether the stop
        is brief, so a stop is measured between where the movement reaches it and leaves it
        as finally placed. False: the brief-stop rule first, on the onsets, and rule 7 only on the
        stops it kept (kinelab's order before this setting). See Notes, rules 6-7.
    moving_edges : bool, default True
        With ``placement="onset"`` or ``"settle"``: a run that starts with the joint already
        moving -- its speed rising from the run's first sample to the rest crossing, with no
        speed floor between them, and at the first sample at or above the ``pause_noise`` limit (the
        limit of a joint that creeps rather than rests) -- starts its first bell at that
        sample, the run's edge, instead of at the onset read from the flank: the movement
        began before the run, so its onset was not observed. The same for a run that ends
        while the joint is still slowing down. False: the onset (kinelab's rule before this
        setting). See Notes, rule 6.

    Returns
    -------
    pandas.DataFrame
        One row per extremum, columns ``joint`` (str), ``index`` (int, frame in ``speed``),
        ``time`` (s), ``kind`` (one of ``"min"``, ``"max"``, ``"rest-start"``,
        ``"rest-end"``, ``"edge"``), ``speed`` (m/s). Sorted by joint, then time (at the
        same frame: a run's first edge, rest-start, rest-end, a run's last edge).
        ``.attrs`` holds ``rest_speed``, ``min_distance`` (the settings as given:
        numbers or ``"auto"``), ``rest_speed_by_joint``, ``min_distance_by_joint``
        (``{joint: value used}``, m/s and m), ``edges``, ``placement``, ``merge``,
        ``min_prominence``, ``min_pause``, ``pause_noise``, ``knee_level``, ``knee_tail``,
        ``knee_shape``, ``knees_first``, ``moving_edges``, ``pause_speed_by_joint`` (the
        brief-stop speed limit used, m/s; None for a joint with no brief stop whose noise
        ``noise_speed`` did not estimate),
        ``rate``, ``source``.

    Raises
    ------
    kinelab.ValidationError
        If ``speed`` is not a DataArray on ``("time", "marker")`` with a time coordinate.
    kinelab.KinelabError
        If ``rest_speed`` or ``min_distance`` is negative, not finite and not ``"auto"``,
        or ``placement``, ``merge`` or ``min_prominence`` is not one of the choices.

    Notes
    -----
    Osaki et al. (2000) segment movement at the sign changes of the derivative of speed
    and at the points where speed reaches or leaves zero, then remove over-detected points
    with a spatial criterion. Here, per joint and per *run* (maximal stretch of finite
    speed — nothing is ever found across a NaN), the rules apply in this order:

    1. **Rest.** Samples with ``speed < rest_speed`` are at rest. The first sample of a
       rest stretch is a ``"rest-start"`` (arrival: +→0 or −→0), its last sample a
       ``"rest-end"`` (departure: 0→+). A pause therefore yields two boundaries, not one
       shared minimum. A rest stretch touching a run's start has no rest-start (the
       arrival was not observed), one touching its end has no rest-end.
    2. **Sign changes.** Outside rest, a change of the sign of ``diff(speed)`` from + to −
       is a ``"max"``, from − to + a ``"min"``; plateaus (differences below 1e-9 m/s,
       i.e. floating-point ripple of a constant speed) are skipped and the extremum is
       placed at the plateau's middle sample (rounded down), like
       :func:`scipy.signal.find_peaks`. Extrema inside rest are ignored.
    3. **Edges.** The first and last samples of the run are ``"edge"`` candidates (always
       computed — the merging below uses them — and reported when ``edges=True``).
    4. **Dip merging** (the spatial criterion). A ``"min"`` is a dip between two
       neighbouring candidates, a max on at least one side. If the distance travelled
       between the dip and a neighbouring max is below ``min_distance`` -- or, with
       ``merge="prominence"``, if the dip's depth below the lower of its two flanking
       peaks (the peak's prominence over the dip, as :func:`scipy.signal.find_peaks`
       measures prominence) is less than ``min_prominence`` times that peak's speed, so
       that one reach with a wobble stays one bell -- the dip is not a
       real boundary: the dip and the *smaller* of its two flanking peaks are removed (the
       larger survives as the peak of the merged bell). When the other flank is an edge,
       the edge's speed plays the role of that peak (the edge itself is never removed).
       Dips are processed from the shallowest (highest speed) up, on a heap over
       candidates, so the deeper dip survives as the boundary; since a dip's flanking
       peaks only move farther away as merges proceed, one pass in that order reaches the
       stable state of "repeat until no dip/peak pair is below ``min_distance``".
    5. **Isolated bells.** A max whose neighbours are both rest or edge boundaries and
       whose bell (neighbour to neighbour) travels less than ``min_distance`` is removed
       (a noise bump during a pause); when both neighbours are rests, the rest-end and
       rest-start around it go too, so the pause stays one pause.

    6. **Placement.** Each surviving rest boundary is moved from the threshold crossing
       to the estimated onset (``"onset"``, see below) or to the local speed floor
       (``"floor"``: a departure back, an arrival forward, along the monotonic flank, to
       the nearest local minimum of speed, never past the other end of its rest). Then a
       stop whose arrival and departure end up less than ``min_pause`` apart (a brief
       stop between two movements) gives one boundary, at its middle (a human labeller
       marks such a stop once, as a dip); a longer pause keeps two, where the movement
       reaches and leaves it. With ``"settle"``, before that, a boundary whose flank has
       not come down to rest at the onset read from it -- its speed there above
       :data:`SETTLE_LEVEL` (3, the noise factor of :func:`calibrate_rest`) times its
       stop's median speed and above the local floor by more than :data:`SETTLE_RISE`
       (1 %) of the flank's rise -- goes to the floor instead: the flank is not
       minimum-jerk (a lognormal or skewed bell's long, slow tail, which the onset read
       from its 20 % and 50 % points cuts off). Only where the stop is still (that level
       below ``rest_speed``; a stop the joint creeps through is rule 7's) and not brief.
       With ``knees_first`` (the default) rule 7 comes before this
       brief-stop test, which then measures a creeping stop between its knees. With
       ``moving_edges`` (the default) a rest that touches the run's start, whose flank
       rises from the run's first sample with no floor before the crossing and whose
       first sample is at or above the ``pause_noise`` limit, is not a rest the joint was
       seen in: the movement was under way when the run began, and its bell starts at the
       edge (the same for a run's end). An onset read from such a flank is read from a
       floor that is the run's edge, not the joint's rest: on recordings trimmed to start
       at a labelled movement (the vMCI reaches of subject 2 start at 28-50 mm/s, 12-24
       times their noise speed, rising) it lands 50-200 ms into the movement.
    7. **Knees** (``knee_level > 0``, ``placement="onset"`` or ``"settle"``). A stop (with
       ``knees_first=False``: one that rule 6 left with two boundaries) that the joint
       creeps through (mean speed between them at or above
       the ``pause_noise`` limit) has a level of its own, *c*: the median speed while
       below ``rest_speed``. Its arrival goes back to the last sample before the stop's
       slowest one where speed is above ``knee_level * c`` (never past the previous
       extremum), and its departure forward to the first after it, when that moves it by
       at least ``knee_tail``, or by any amount when the flank's shape says it is not
       minimum-jerk (``knee_shape``: its time from 50 % to 20 % over its time from the
       peak to 50 %, 0.374 minimum-jerk, 0.6 constant braking); otherwise the onset stays.
       The onset is exact for a minimum-jerk flank, which meets ``2 c`` a few tens of ms
       from it; a flank that brakes steadily (a straight line from the peak) overshoots:
       the minimum-jerk profile through its 20 % and 50 % points reaches zero 18 % of the
       flank's duration past its knee, deep in the stop. Hands homing in on an object and
       creeping through the grasp do that, and their labellers mark the end of the
       movement at the knee, where creeping begins (``benchmarks/placement_errors.py``).

    Rest and edge boundaries are never removed except by rule 5.

    **NaN.** NaN speed (long gaps, runs too short to filter, a joint never seen) splits the
    signal into runs that are treated independently: each gets its own edges, no rest,
    sign change or merge looks across a NaN, and no row ever points at a NaN sample. A
    run of one sample yields one edge; an all-NaN joint yields no rows. A movement cut by
    a gap therefore ends (or starts) at an edge, and :func:`kinelab.bells.find_bells`
    never forms a bell across the gap. A peak that lies in the gap itself (speed only
    falling away from both of its edges) is not observed and yields no max.

    **Why a crossing is late.** A movement that starts from rest accelerates smoothly:
    a minimum-jerk reach of duration *T* and peak speed *V* has speed
    ``16 V (t/T)^2 (1 - t/T)^2``, so it takes ``T * sqrt(rest_speed / 16 V)`` to climb
    to the threshold -- about 60 ms for a 0.8 s, 0.6 m/s reach at 0.05 m/s, and longer
    for slow or small movements. The threshold crossing is where the movement is
    *detected*, not where it began. ``placement="onset"`` keeps the
    detection and estimates the onset from the flank: it reads the times where the flank
    crosses 20 % and 50 % of its rise above the local speed floor and extrapolates the
    minimum-jerk profile through them back to zero speed -- exact for a minimum-jerk
    movement (Flash & Hogan 1985) and read where the flank stands well above the noise;
    never past the local floor. A flank of another shape (a lognormal speed profile,
    Plamondon 1995, decelerates over a long slow tail) is still moving at that onset:
    there ``placement="settle"`` (the default) takes the local floor (rule 6). On the
    lognormal reaches of ``benchmarks/foreign.py`` the onset alone ends them a median 83 ms
    early (F1 at +-50 ms 0.50), settled +7 ms (0.95); on kinelab's own TRAIN families the
    two give the same scores; on the labelled reaches of subject 1 settling moves two
    boundaries away from the labels (a departure after a slow creep and an arrival whose
    labellers end the braking before the stop: both stops crept through), subject 2's are
    the same. The accuracy protocol, whose synthetic gate includes the foreign generator's
    training seeds, chooses it (``benchmarks/bench_accuracy.py``, candidate ``"settle"``).
    ``placement="floor"`` moves every rest boundary to the floor itself (about 10 ms
    early: the zero-phase filter's spread). The median timing error
    on held-out synthetic families is within a frame (``benchmarks/bench_accuracy.py``).

    **The paper's fixed defaults** (``rest_speed=0.05, min_distance=0.02,
    placement="crossing", merge="osaki"``; kept selectable as :data:`PAPER`), measured
    on the nine hand-labelled pick-and-place runs of
    ``vMCI_segmentation/subject1_run*.tsv`` (Qualisys, 60 Hz; speed of the centroid of the
    three hand markers, 6 Hz filter; 96 labelled boundaries of top-level segments, 33
    pauses between consecutive movements; scored with
    :func:`kinelab.synthetic.reaches.score_boundaries` at ±0.15 s, ``min_distance = 0.01``):

    ==========  ================  =================  ==================  ====  ====  ====
    rest m/s    pauses → 2 rests  arrival − label    departure − label   P     R     F1
    ==========  ================  =================  ==================  ====  ====  ====
    0.01        22 / 33           +0.30 s            −0.22 s             0.38  0.51  0.44
    0.02        31 / 33           +0.28 s            −0.15 s             0.43  0.64  0.51
    0.03        33 / 33           +0.20 s            −0.12 s             0.45  0.68  0.54
    0.05        33 / 33           +0.12 s            −0.03 s             0.56  0.86  0.68
    0.06        32 / 33           +0.08 s            +0.02 s             0.58  0.91  0.71
    ==========  ================  =================  ==================  ====  ====  ====

    (arrival/departure: median signed offset of the nearest rest-start/rest-end from the
    labelled end/start around each pause.) During grasp and release the hand creeps at
    5–50 mm/s and annotators put the boundary on the deceleration "knee", where creeping
    begins: a low threshold turns pauses into a single minimum (10 mm/s) or finds the
    arrival a quarter of a second after the knee (20 mm/s). ``rest_speed = 0.05`` m/s is
    the top of the creeping range: every pause gives an arrival and a departure, close to
    the labels; above it pauses start to be lost (32/33 at 0.06, 30/33 at 0.08) and slow
    movements would vanish. It is also well above the speed noise of a still marker after
    6 Hz filtering (mean 10 mm/s, 95th percentile 19 mm/s for 1 mm white noise at 100 Hz;
    optical systems are usually quieter). With ``rest_speed = 0.05``, ``min_distance`` of
    0, 0.01, 0.02, 0.05 m gives 114, 96, 86, 73 bells (54 labelled movements), F1 0.64,
    0.68, 0.70, 0.74: the dips merged are real but small sub-movements the annotators did
    not split. ``min_distance = 0.02`` m removes the wiggles that survive filtering (a few
    mm) while keeping movements of 2 cm and more — finger, head and trunk movements of
    other joints — which larger values, tuned on 20–50 cm reaches, would erase. Those
    numbers were chosen and scored on the same runs (in-sample); the self-calibrating
    defaults replace them, chosen by the protocol of ``benchmarks/bench_accuracy.py``.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> t = np.arange(300) / 100.0
    >>> bell = np.clip(np.sin(np.pi * (t - 1.0)), 0, None) * (t < 2.0)  # one 1 s bell
    >>> v = xr.DataArray(bell[:, None], dims=("time", "marker"),
    ...                  coords={"time": t, "marker": ["RHand"]})
    >>> find_extrema(v)[["index", "kind"]].to_records(index=False).tolist()  # true onset/end
    [(0, 'edge'), (100, 'rest-end'), (150, 'max'), (200, 'rest-start'), (299, 'edge')]
    >>> find_extrema(v, **PAPER)[["index", "kind"]].to_records(index=False).tolist()
    [(0, 'edge'), (101, 'rest-end'), (150, 'max'), (199, 'rest-start'), (299, 'edge')]
    """
    values, times, joints = validate_speed(speed)
    rest_auto = _is_auto(rest_speed)
    dist_auto = _is_auto(min_distance)
    rest = None if rest_auto else non_negative(rest_speed, "rest_speed", "m/s")  # None: "auto"
    min_dist = None if dist_auto else non_negative(min_distance, "min_distance", "m")
    _choice(placement, "placement", PLACEMENTS)
    _choice(merge, "merge", MERGES)
    prominence = non_negative(min_prominence, "min_prominence", "(a fraction)")
    pause = non_negative(min_pause, "min_pause", "s")
    noise_k = non_negative(pause_noise, "pause_noise", "(a multiple of the noise speed)")
    knee = non_negative(knee_level, "knee_level", "(a multiple of the stop's speed)")
    tail_s = non_negative(knee_tail, "knee_tail", "s")
    shape_k = non_negative(knee_shape, "knee_shape", "(a ratio of flank times)")
    if prominence > 1:
        raise KinelabError(
            f"min_prominence must be a fraction between 0 and 1, got {min_prominence!r}"
        )
    if merge == "osaki":
        prominence = 0.0
    where = _FLOOR_OF[placement]

    order = np.argsort(np.asarray(joints, dtype=str), kind="stable")

    def noise_of(j: int) -> float | None:
        """Joint ``j``'s noise speed (m/s), read the first time; None: not known."""
        name = joints[j]
        if noise_speed is None or name not in noise_speed:
            return None
        return float(noise_speed[name])

    rests = _rest_speeds(values, noise_of) if rest is None else np.full(len(joints), rest)
    used_rest: dict[str, float] = {}
    used_pause: dict[str, float | None] = {}

    def pause_limit(name: str) -> float:
        """The brief-stop speed limit of a joint (m/s), its noise read the first time."""
        if name not in used_pause:
            n_j = np.nan
            if noise_speed is not None and noise_k > 0:
                n_j = float(noise_speed.get(name, np.nan))
            used_pause[name] = float(noise_k * n_j) if np.isfinite(n_j) else 0.0
        value = used_pause[name]
        return 0.0 if value is None else value

    used_dist: dict[str, float] = {}
    dists = np.empty(len(joints))
    for j in order.tolist():
        r = rests[j]
        d = max(MIN_DISTANCE_TIME * r, _DISTANCE_FLOOR) if min_dist is None else min_dist
        used_rest[joints[j]], used_dist[joints[j]] = float(r), float(d)
        dists[j] = d
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    per = max(1, _BATCH_SAMPLES // max(times.size, 1))  # joints found together
    for g in range(0, order.size, per):
        cols = order[g : g + per]
        names = [joints[j] for j in cols.tolist()]

        def limit(j: int, names: list[str] = names) -> float:
            return pause_limit(names[j])  # read where a brief stop needs it

        idx, kind, pos = _batch_extrema(
            values,
            cols,
            times,
            rests[cols],
            dists[cols],
            prominence,
            where,
            pause,
            limit,
            (knee, tail_s, shape_k),
            bool(knees_first),
            bool(moving_edges),
        )
        if not edges:
            keep = kind != _EDGE
            idx, kind, pos = idx[keep], kind[keep], pos[keep]
        parts.append((idx, kind, cols[pos]))
    # the limits read so far in the order of the joints (as if found one joint at a time)
    rank = {joints[j]: r for r, j in enumerate(order.tolist())}
    read_first = sorted(used_pause, key=rank.__getitem__)
    ordered = {name: used_pause[name] for name in read_first}
    used_pause.clear()
    used_pause.update(ordered)
    # the limits of joints without a brief stop: where the noise is known without estimating
    # it (a plain mapping; a kinelab.speed.RestNoise only for the joints it estimated)
    known = getattr(noise_speed, "known", noise_speed)
    for name in joints:
        if name not in used_pause:
            if noise_speed is None or noise_k == 0 or name in (known or {}):
                pause_limit(name)
            elif name not in noise_speed:
                used_pause[name] = 0.0
            else:
                used_pause[name] = None  # not estimated: the joint has no brief stop
    idx = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, dtype=np.int64)
    if idx.size:  # the table is built once, from every joint's arrays
        cols = np.concatenate([p[2] for p in parts])
        table = pd.DataFrame(
            {
                "joint": np.asarray(joints, dtype=object)[cols],
                "index": idx,
                "time": times[idx],
                "kind": np.asarray(KINDS, dtype=object)[np.concatenate([p[1] for p in parts])],
                "speed": values[idx, cols],
            }
        )
    else:
        table = _empty()
    table.attrs = {}
    return record_params(
        table,
        rest_speed="auto" if rest_auto else rest,
        min_distance="auto" if dist_auto else min_dist,
        rest_speed_by_joint=used_rest,
        min_distance_by_joint=used_dist,
        edges=bool(edges),
        placement=str(placement),
        merge=str(merge),
        min_prominence=float(min_prominence),
        min_pause=float(pause),
        pause_noise=float(noise_k),
        knee_level=float(knee),
        knee_tail=float(tail_s),
        knee_shape=float(shape_k),
        knees_first=bool(knees_first),
        moving_edges=bool(moving_edges),
        pause_speed_by_joint=used_pause,
        rate=float(speed.attrs.get("rate", np.nan)),
        source=str(speed.attrs.get("source", "")),
    )


def _rest_speeds(
    values: np.ndarray, noise: Callable[[int], float | None] = lambda j: None
) -> np.ndarray:
    """:func:`calibrate_rest` of every column of ``values`` (time, joint), m/s.

    The columns without NaN (most) are calibrated together, with the same operations on
    the same samples as :func:`calibrate_rest` (so the same values, bit for bit); the
    others one at a time. ``noise(j)``: column ``j``'s ``noise_speed``, asked only of
    the joints whose floor could be movement (:func:`_never_rests`).
    """
    n, k = values.shape
    out = np.empty(k)
    whole = np.isfinite(values).all(axis=0)
    for j in np.flatnonzero(~whole):
        column = values[:, j]
        out[j] = calibrate_rest(column, noise_speed=math.inf)  # never capped
        if out[j] > _NEVER_REST_SPEED:  # a floor that could be movement: ask the noise
            out[j] = calibrate_rest(column, noise_speed=noise(int(j)))
    cols = np.flatnonzero(whole)
    if not cols.size:
        return out
    if n == 0:
        out[cols] = _REST_FLOOR
        return out
    step = int(np.ceil(n / _SAMPLE_CAP)) if n > _SAMPLE_CAP else 1
    # (joint, sample): one row per joint, as calibrate_rest; the samples picked first (the
    # whole columns copied, then thinned, cost a tenth of a filter pass at 10 min)
    v = np.ascontiguousarray(values.T[cols, ::step])
    m, width = v.shape[1], 8
    if m >= width:
        blocks = v[:, : (m // width) * width].reshape(cols.size, -1, width)
    else:
        blocks = v[:, None]
    floor = np.percentile(_median_last(blocks), 5, axis=-1)
    scale = np.percentile(v, 95, axis=-1)
    level = _NOISE_FACTOR * floor
    for i in np.flatnonzero((floor >= _NEVER_REST_SPEED) & (level > _REST_CAP * scale)):
        if _never_rests(float(floor[i]), _NOISE_FACTOR, noise(int(cols[i]))):
            level[i] = _REST_CAP * scale[i]
    out[cols] = np.maximum(np.maximum(level, _MOVE_FRACTION * scale), _REST_FLOOR)
    return out


def _median_last(a: np.ndarray) -> np.ndarray:
    """``numpy.median(a, axis=-1)`` of finite values, by sorting: the same values.

    The mean of the two middle values (the middle one of an odd count), as numpy.median
    computes it; for the blocks of 8 samples of :func:`calibrate_rest` a sort of each
    block is several times faster than numpy's partition-based median.
    """
    s = np.sort(a, axis=-1)
    h = a.shape[-1] // 2
    return s[..., h] if a.shape[-1] % 2 else (s[..., h - 1] + s[..., h]) / 2.0


def _median(a: np.ndarray) -> float:
    """``float(numpy.median(a))`` of a 1-D array of finite values, by partition: the same value.

    The middle value, or the mean of the two middle ones, as numpy.median computes it,
    without its checks and dispatch (ten times its cost on the short stops of rule 7).
    """
    h = a.size // 2
    if a.size % 2:
        return float(np.partition(a, h)[h])
    part = np.partition(a, (h - 1, h))
    return float((part[h - 1] + part[h]) / 2.0)


def calibrate_rest(
    speed: np.ndarray,
    /,
    *,
    rate: float | None = None,
    noise_factor: float = _NOISE_FACTOR,
    move_fraction: float = _MOVE_FRACTION,
    noise_speed: float | None = None,
) -> float:
    """The rest speed of one joint, from its own speed signal (``rest_speed="auto"``).

    Parameters
    ----------
    speed : array_like of float
        One joint's speed in m/s over the recording; NaN ignored.
    rate : float, optional
        Sampling rate in Hz; unused (the estimator works on sample counts only, so that it
        is the same at 50 and 240 Hz); accepted for symmetry with the other stages.
    noise_factor : float, default 3.0
        Multiple of the noise floor below which a sample is at rest.
    move_fraction : float, default 0.05
        Fraction of the movement scale below which a sample is at rest.
    noise_speed : float, optional
        The speed the joint's position noise alone gives at rest, m/s
        (``kinelab.speed.rest_noise(joints)["speed"]``); tells a joint that never rests
        from a noisy one (see Notes). Without it the floor alone decides; ``math.inf``:
        never capped (the rest speed before the cap).

    Returns
    -------
    float
        ``max(noise_factor * floor, move_fraction * scale, 0.02)`` in m/s, where
        *floor* is the noise floor and *scale* the movement scale (see Notes); 0.02 m/s
        is the lowest rest speed: postural sway (a few mm/s) is not an attention point,
        and since boundaries are placed from the flank (``placement="onset"``), a
        threshold above the noise only detects the rest, it does not delay the
        boundary. For a joint that never rests, ``noise_factor * floor`` is capped at
        10 % of the scale (see Notes). NaN-only input gives 0.02.

    Notes
    -----
    **Noise floor.** The finite samples are cut into blocks of 8 consecutive samples; the
    floor is the 5th percentile of the block medians. A still marker's filtered speed is
    a chi-3 variable whose median is 1.54 times its scale, and whose 99.9th percentile
    is 2.6 times its median, so
    ``3 x`` the median of a still stretch bounds all but one in a thousand noise
    samples. The 5th percentile of block medians is the median speed of the stillest
    twentieth of the recording: a joint still at least 5 % of the time gives its noise
    floor; a joint that never stops gives the speed of its slowest phases, which is
    then the level it is "at rest" relative to.

    **Movement scale.** The 95th percentile of the finite samples: the speed of the
    joint's fast movements, unlike the maximum not set by one outlier. 5 % of it is the
    threshold of a fixed-fraction onset detector (the ``3 %``-``5 %`` of peak speed used in
    reaching studies), so a 60 cm reach and a 2 cm finger movement each get a threshold
    in proportion, and the two never mix across joints.

    **A joint that never rests.** A dancer's hand, a wheelchair racer's or a walker's
    arm moves all the time: its slowest twentieth is movement (0.13 m/s on the
    MoCap Toolbox dancer's hand, 1.8 m/s on a racer's glove), and three times it would put
    the joint "at rest" most of the time (60 % and 94 % of those recordings), its speed
    minima between movements unseen and its spatial criterion (0.4 s at that speed)
    larger than its strokes. So when the floor is at least 0.05 m/s (the paper's fixed
    rest speed: the joint's slowest phases are faster than what the paper calls rest)
    and, when ``noise_speed`` is known, at least ``noise_factor`` times it (the floor is
    not noise), ``noise_factor * floor`` is capped at 10 % of the scale, the upper end
    of the fixed-fraction onset thresholds of reaching studies (3-10 % of peak speed);
    the movements are then bounded by the speed minima between them. A still, noisy
    joint's floor is its noise (0.5-0.9 times its noise speed on the synthetic families
    with 1-2 mm of noise) and a reaching hand's a few cm/s, so neither is capped.

    Both are computed on at most 6,000 evenly spaced samples, so the cost per joint is
    bounded on long recordings.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> still = np.abs(rng.normal(0, 0.003, 3000))               # 3 mm/s noise
    >>> round(calibrate_rest(np.r_[still, np.full(600, 1.6)]), 3)  # 5 % of 1.6 m/s
    0.08
    >>> calibrate_rest(still)                                     # never below 0.02 m/s
    0.02
    >>> t = np.arange(0, 20, 0.01)                                # a hand that never rests:
    >>> cyclic = 2.0 + 1.5 * np.sin(2 * np.pi * t)                # 0.5-3.5 m/s, 1 Hz strokes
    >>> round(calibrate_rest(cyclic, noise_speed=0.005), 3)       # 10 % of its 95th pct
    0.347
    """
    v = np.asarray(speed, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return _REST_FLOOR
    if v.size > _SAMPLE_CAP:
        v = v[:: int(np.ceil(v.size / _SAMPLE_CAP))]
    width = 8
    blocks = v[: (v.size // width) * width].reshape(-1, width) if v.size >= width else v[None]
    medians = np.median(blocks, axis=1)
    floor = float(np.percentile(medians, 5))
    scale = float(np.percentile(v, 95))
    level = noise_factor * floor
    if _never_rests(floor, noise_factor, noise_speed):
        level = min(level, _REST_CAP * scale)
    return float(max(level, move_fraction * scale, _REST_FLOOR))


def _never_rests(floor: float, noise_factor: float, noise_speed: float | None) -> bool:
    """Whether a joint's slowest phases (``floor``, m/s) are movement (calibrate_rest)."""
    if not floor >= _NEVER_REST_SPEED:
        return False
    return noise_speed is None or floor >= noise_factor * noise_speed  # NaN: not capped


def place_at_floor(speed: np.ndarray, index: np.ndarray, kind: np.ndarray, /) -> np.ndarray:
    """Move rest boundaries from the threshold crossing to the local speed floor.

    Parameters
    ----------
    speed : array_like of float
        One finite run of a joint's speed, m/s.
    index : array_like of int
        Frame indices (into ``speed``) of the run's extrema, in order.
    kind : array_like of str or int
        Their kinds (``"rest-start"``, ``"rest-end"``, ... as in :data:`KINDS`, or the
        codes ``KINDS.index(kind)``).

    Returns
    -------
    numpy.ndarray
        New indices: each ``"rest-end"`` (departure) moved back, each ``"rest-start"``
        (arrival) moved forward, while speed keeps falling, i.e. to the nearest local
        minimum on that side; never past the neighbouring extremum. Other kinds unchanged.

    Examples
    --------
    >>> v = np.array([0.5, 0.2, 0.04, 0.01, 0.005, 0.006, 0.003, 0.002, 0.03, 0.3])
    >>> place_at_floor(v, np.array([2, 7]), np.array(["rest-start", "rest-end"])).tolist()
    [4, 7]
    """
    s = np.asarray(speed, dtype=np.float64)
    idx = np.asarray(index, dtype=np.int64)
    k = np.asarray(kind)
    if k.dtype.kind in "US" or k.dtype == object:
        k = np.array([KINDS.index(str(x)) for x in k], dtype=np.int64)
    return _floor_indices(s, idx, k)


def _floor_indices(s: np.ndarray, idx: np.ndarray, kind: np.ndarray) -> np.ndarray:
    """Vectorised :func:`place_at_floor` on codes."""
    n = s.size
    if n < 2 or idx.size == 0:
        return idx
    out = idx.copy()
    arrive = kind == _REST_START
    depart = kind == _REST_END
    if not (arrive.any() or depart.any()):
        return out
    d = np.diff(s)
    # first k >= i with s[k+1] >= s[k] (speed stops falling going forward; n-1 at the end)
    stop_fwd = np.concatenate((np.flatnonzero(d >= 0), [n - 1]))
    # last k <= i with s[k-1] >= s[k] (speed stops falling going back; 0 at the start)
    stop_back = np.concatenate(([0], np.flatnonzero(d <= 0) + 1))
    lo = np.concatenate(([0], idx[:-1]))
    hi = np.concatenate((idx[1:], [n - 1]))
    fwd = stop_fwd[np.searchsorted(stop_fwd, idx[arrive], side="left")]
    back = stop_back[np.searchsorted(stop_back, idx[depart], side="right") - 1]
    out[arrive] = np.minimum(fwd, hi[arrive])
    out[depart] = np.maximum(back, lo[depart])
    return out


def _onset_indices(
    s: np.ndarray,
    idx: np.ndarray,
    kind: np.ndarray,
    levels: tuple[float, float] | None = None,
    min_pause: float = 0.0,
    floor: np.ndarray | None = None,
) -> np.ndarray:
    """Rest boundaries at the onset extrapolated from the flank (see :func:`place_at_onset`).

    ``floor``: :func:`_floor_indices` of the same candidates, when the caller has it.
    """
    f1, f2 = ONSET_LEVELS if levels is None else levels
    tau1, tau2 = _mj_phase(f1), _mj_phase(f2)
    n = s.size
    out = idx.copy()
    if n < 3 or idx.size == 0:
        return out
    if floor is None:
        floor = _floor_indices(s, idx, kind)
    ks = np.flatnonzero((kind == _REST_START) | (kind == _REST_END))
    if ks.size == 0:
        return out
    depart = kind[ks] == _REST_END
    nxt = np.concatenate((idx[1:], [n - 1]))[ks]
    prv = np.concatenate(([0], idx[:-1]))[ks]
    fl = floor[ks]
    far = np.where(depart, nxt, prv)
    step = np.where(depart, 1, -1)
    length = np.abs(far - fl) + 1
    # every flank's samples, from its floor towards its peak, one after the other
    first = np.concatenate(([0], np.cumsum(length)[:-1]))
    seg = np.repeat(np.arange(ks.size), length)
    local = np.arange(int(length.sum())) - first[seg]
    vals = s[fl[seg] + step[seg] * local]
    base = vals[first]
    rise = np.maximum.reduceat(vals, first) - base
    ok = (length >= 3) & (rise > 0)
    # per-flank running maximum, made globally non-decreasing by an offset per flank,
    # so one searchsorted finds every flank's first sample at or above its level
    big = 2.0 * (float(np.max(vals)) + 1.0)
    envelope = np.maximum.accumulate(vals + seg * big)

    def crossing(fraction: float) -> np.ndarray:
        level = base + fraction * rise
        i = np.searchsorted(envelope, level + np.arange(ks.size) * big, side="left")
        i = np.clip(i, first + 1, first + length - 1)
        lo, hi = vals[i - 1], vals[i]
        frac = np.where(hi > lo, (level - lo) / np.where(hi > lo, hi - lo, 1.0), 1.0)
        return (i - first) - 1 + np.clip(frac, 0.0, 1.0)

    t1, t2 = crossing(f1), crossing(f2)
    duration = (t2 - t1) / (tau2 - tau1)
    onset = np.maximum(t1 - tau1 * duration, 0.0)  # samples from the floor along the flank
    placed = fl + step * np.floor(onset + 0.5).astype(np.int64)
    out[ks[ok]] = placed[ok]
    return _collapse_brief(s, idx, out, kind, min_pause)


def _settle_indices(
    s: np.ndarray,
    crossing: np.ndarray,
    placed: np.ndarray,
    kind: np.ndarray,
    min_pause: float | np.ndarray = 0.0,
    rest: float | np.ndarray = np.inf,
    floor: np.ndarray | None = None,
) -> np.ndarray:
    """Rest boundaries whose flank has not come down to rest at the onset: to the floor.

    ``crossing``: the indices before placement, ``placed`` after :func:`_onset_indices`.
    A rest boundary is moved to its local speed floor (:func:`_floor_indices`) when, at the
    placed sample, speed is above :data:`SETTLE_LEVEL` times the median speed of its stop
    (between its two threshold crossings, or to the run's end) *and* above the floor by
    more than :data:`SETTLE_RISE` of the flank's rise (floor to the neighbouring extremum).
    A stop whose placed boundaries are less than ``min_pause`` samples apart (a brief
    stop, which has no rest level of its own: :func:`_collapse_brief` gives it one
    boundary) is left alone, and so is a stop the joint creeps through: its level (the
    same multiple of its median speed) at or above ``rest``, the rest speed (m/s; rule 7
    places the boundaries of such a stop). ``min_pause`` and ``rest`` may be given per
    candidate (arrays like ``kind``): runs of several joints at once, each run bounded by
    its edges. ``floor``: :func:`_floor_indices` of ``crossing``, when the caller has it.
    """
    out = placed.copy()
    pause = np.broadcast_to(np.asarray(min_pause, dtype=np.float64), kind.shape)
    rests = np.broadcast_to(np.asarray(rest, dtype=np.float64), kind.shape)
    ks = np.flatnonzero((kind == _REST_START) | (kind == _REST_END))
    if ks.size == 0 or s.size < 3:
        return out
    n = s.size
    if floor is None:
        floor = _floor_indices(s, crossing, kind)
    arrive = kind[ks] == _REST_START
    o, fl = out[ks], floor[ks]
    beyond = np.where(arrive, fl > o, fl < o)  # the floor lies further into the stop
    far = np.where(arrive, np.maximum(ks - 1, 0), np.minimum(ks + 1, kind.size - 1))
    rise = s[crossing[far]] - s[fl]
    high = beyond & (s[o] - s[fl] > SETTLE_RISE * rise)
    for m in np.flatnonzero(high).tolist():
        k = int(ks[m])
        if arrive[m]:
            hi = int(crossing[k + 1]) if k + 1 < crossing.size else n - 1
            stop = s[int(crossing[k]) : hi + 1]
        else:
            lo = int(crossing[k - 1]) if k > 0 else 0
            stop = s[lo : int(crossing[k]) + 1]
        other = int(placed[k + 1] if arrive[m] and k + 1 < kind.size else placed[max(k - 1, 0)])
        if abs(other - int(o[m])) < pause[k]:
            continue  # a brief stop (placed), collapsed to one boundary later
        level = SETTLE_LEVEL * _median(stop)
        if level < s[o[m]] and level < rests[k]:  # (a stop crept through: rule 7's)
            out[k] = fl[m]
    return out


def _knee_indices(
    s: np.ndarray,
    crossing: np.ndarray,
    placed: np.ndarray,
    kind: np.ndarray,
    level: float,
    tail: float | np.ndarray,
    rest_limit: float | Callable[[int], float] = 0.0,
    rest: float | np.ndarray = np.inf,
    shape: float = 0.0,
) -> np.ndarray:
    """Creeping stops' boundaries at the knee of a flank with a slow tail (rule 7).

    ``crossing``: the indices before placement (threshold crossings and the other
    extrema), ``placed`` after it; ``tail`` in samples. A stop (a rest-start followed by a
    rest-end, placed apart) has the level *c*, the median of ``s`` between its two
    crossings (at most ``rest``, the rest speed, m/s); its arrival moves back to the last
    sample before the stop's slowest one above ``level * c`` (never past the previous
    extremum), its departure forward to the first after it, each only when that moves it
    by at least ``tail`` samples, and only when the stop's mean speed between its placed
    boundaries is at least ``rest_limit`` (m/s, read as in :func:`_collapse_brief`, and
    only for a stop with a tail). ``tail`` and ``rest``: one number, or one per candidate.
    """
    out = placed.copy()
    n = s.size
    pairs = np.flatnonzero(
        (kind[:-1] == _REST_START) & (kind[1:] == _REST_END) & (placed[1:] > placed[:-1])
    )
    if level <= 0 or pairs.size == 0:
        return out
    tails = np.broadcast_to(np.asarray(tail, dtype=np.float64), out.shape)
    rests = np.broadcast_to(np.asarray(rest, dtype=np.float64), out.shape)
    if level >= 1:
        # a boundary moves by >= tail (by the shape test: >= 1 sample) only if the sample
        # that far before the arrival (after the departure) is at most the knee level,
        # itself at most level * rest: one test for every pair, so the loop below sees only
        # the stops that may have a tail (a sample read past the end of a run, in another
        # run, is never that far from a boundary that can move, so it changes nothing)
        t = np.ceil(tails[pairs]).astype(np.int64)
        if shape > 0:
            t = np.minimum(t, 1)
        cap = level * rests[pairs]
        before = s[np.clip(placed[pairs] - t, 0, n - 1)]
        after = s[np.clip(placed[pairs + 1] + t, 0, n - 1)]
        pairs = pairs[~np.isfinite(cap) | (before <= cap) | (after <= cap)]
    limit = rest_limit if callable(rest_limit) else _constant(rest_limit)
    for k in pairs.tolist():
        ca, cb = int(crossing[k]), int(crossing[k + 1])
        if cb < ca:
            continue
        stop = s[ca : cb + 1]
        tail_k = float(tails[k])
        knee = level * min(_median(stop), float(rests[k]))
        bottom = ca + int(np.argmin(stop))
        lo = int(crossing[k - 1]) if k > 0 else 0
        hi = int(crossing[k + 2]) if k + 2 < crossing.size else n - 1
        above = np.flatnonzero(s[lo:bottom] > knee)
        arrive = lo + int(above[-1]) + 1 if above.size else lo
        above = np.flatnonzero(s[bottom + 1 : hi + 1] > knee)
        depart = bottom + int(above[0]) if above.size else hi
        a, b = int(placed[k]), int(placed[k + 1])
        move_a, move_b = a - arrive >= tail_k, depart - b >= tail_k
        if shape > 0:
            move_a = move_a or (a > arrive and _flank_shape(s[lo : bottom + 1][::-1]) >= shape)
            move_b = move_b or (depart > b and _flank_shape(s[bottom : hi + 1]) >= shape)
        if not (move_a or move_b):
            continue
        if np.trapezoid(s[a : b + 1]) / (b - a) < float(limit(k)):
            continue  # the joint truly rests: its onsets stay
        if move_a:
            out[k] = arrive
        if move_b:
            out[k + 1] = depart
    return out


def _constant(value: float) -> Callable[[int], float]:
    """A ``rest_limit`` callable that returns ``value`` (m/s) for every stop."""
    return lambda k: float(value)


def _moving_edges(
    s: np.ndarray,
    crossing: np.ndarray,
    placed: np.ndarray,
    kind: np.ndarray,
    first: np.ndarray,
    last: np.ndarray,
    rest_limit: float | Callable[[int], float] = 0.0,
) -> np.ndarray:
    """Runs' first departures (last arrivals) at their edges where the joint moves there.

    ``crossing``: the candidates' indices before placement, ``placed`` after it;
    ``first``, ``last``: the first and last sample of each candidate's run. A rest-end
    that follows its run's first edge (a rest touching the run's start) goes to the
    run's first sample when speed rises at every sample from there to its crossing (no
    floor before it: the flank's floor is the edge itself) and the first sample's speed
    is at least ``rest_limit`` (m/s; a callable is called with the candidate's index,
    only for such a flank); a rest-start before its run's last edge, to the last sample,
    likewise.
    """
    out = placed.copy()
    limit = rest_limit if callable(rest_limit) else _constant(rest_limit)
    m = kind.size
    if m < 3:
        return out
    same = first[1:] == first[:-1]  # candidates k and k + 1 in one run
    starts = np.flatnonzero(
        same & (kind[:-1] == _EDGE) & (crossing[:-1] == first[:-1]) & (kind[1:] == _REST_END)
    )
    for k in (starts + 1).tolist():
        a, c = int(first[k]), int(crossing[k])
        if c > a and bool(np.all(s[a + 1 : c + 1] > s[a:c])) and s[a] >= float(limit(k)):
            out[k] = a
    ends = np.flatnonzero(
        same & (kind[1:] == _EDGE) & (crossing[1:] == last[1:]) & (kind[:-1] == _REST_START)
    )
    for k in ends.tolist():
        c, e = int(crossing[k]), int(last[k])
        if e > c and bool(np.all(s[c + 1 : e + 1] < s[c:e])) and s[e] >= float(limit(k)):
            out[k] = e
    return out


def _flank_shape(flank: np.ndarray) -> float:
    """How slowly a flank's low part falls, next to its high part (rule 7's shape test).

    ``flank`` runs from a stop's slowest sample out to (past) the peak. Returns the time
    from 50 % to 20 % of the flank's rise (above the stop's slowest speed) over the time
    from the peak to 50 %: 0.374 for a minimum-jerk flank, 0.6 for one that brakes at a
    constant rate, more when the low part trails on (0 for a flank too short to read).
    """
    if flank.size < 3:
        return 0.0
    p = int(np.argmax(flank))
    base = float(flank[0])
    rise = float(flank[p]) - base
    if rise <= 0 or p < 2:
        return 0.0
    down = -flank[p::-1]  # from the peak towards the stop, rising
    t50 = _crossing(down, -(base + 0.5 * rise))
    t20 = _crossing(down, -(base + 0.2 * rise))
    return (t20 - t50) / t50 if t50 > 0 else 0.0


def _collapse_brief(
    s: np.ndarray,
    crossing: np.ndarray,
    placed: np.ndarray,
    kind: np.ndarray,
    min_pause: float | np.ndarray,
    rest_limit: float | Callable[[int], float] = 0.0,
) -> np.ndarray:
    """Collapse brief stops into one boundary at their middle.

    A stop whose placed arrival and departure are less than ``min_pause`` samples apart
    becomes one boundary, halfway between them (rounded down to a sample): whatever the
    stop's true arrival and departure within it, the middle is at most half the stop
    from each, where the lowest speed of a flat, noisy stop may lie anywhere in it. When
    placement crossed the two (departure before arrival) the boundary is the lowest speed
    between the two threshold crossings. A stop whose mean speed between the placed
    arrival and departure is below ``rest_limit`` (m/s; a callable is called with the
    index of the stop's arrival in ``placed``, only for a brief stop that needs it) keeps
    both (a true rest). ``min_pause`` (samples): one number, or one per candidate.
    """
    out = placed.copy()
    limit = rest_limit if callable(rest_limit) else _constant(rest_limit)
    pause = np.broadcast_to(np.asarray(min_pause, dtype=np.float64), out.shape)
    pairs = np.flatnonzero(
        (kind[:-1] == _REST_START) & (kind[1:] == _REST_END) & (out[1:] - out[:-1] < pause[:-1])
    )
    for k in pairs.tolist():
        if out[k + 1] - out[k] < pause[k]:  # (a collapse never moves a later pair)
            if out[k + 1] >= out[k]:
                a, b = int(out[k]), int(out[k + 1])
                if b > a:
                    if np.trapezoid(s[a : b + 1]) / (b - a) < float(limit(k)):
                        continue  # a true rest: its arrival and departure stay
                out[k] = out[k + 1] = (int(out[k]) + int(out[k + 1])) // 2
            else:
                lo, hi = int(crossing[k]), int(crossing[k + 1])
                out[k] = out[k + 1] = lo + int(np.argmin(s[lo : hi + 1]))
    return out


def _mj_phase(fraction: float) -> float:
    """Phase t/T at which a minimum-jerk speed profile reaches ``fraction`` of its peak."""
    return 0.5 * (1.0 - np.sqrt(1.0 - np.sqrt(fraction)))


def _crossing(flank: np.ndarray, level: float) -> float:
    """Fractional sample (from the flank's start) where it first reaches ``level``."""
    i = int(np.argmax(flank >= level))  # flank[0] < level <= flank[i]
    lo, hi = flank[i - 1], flank[i]
    return i - 1 + (level - lo) / (hi - lo) if hi > lo else float(i)


def _is_auto(value: object) -> bool:
    return isinstance(value, str) and value == "auto"


def _choice(value: object, name: str, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in choices:
        raise KinelabError(f"{name} must be one of {', '.join(choices)}, got {value!r}")


def _empty() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "joint": pd.Series([], dtype=object),
            "index": pd.Series([], dtype=np.int64),
            "time": pd.Series([], dtype=np.float64),
            "kind": pd.Series([], dtype=object),
            "speed": pd.Series([], dtype=np.float64),
        }
    )


def _batch_extrema(
    values: np.ndarray,
    cols: np.ndarray,
    times: np.ndarray,
    rest: np.ndarray,
    min_dist: np.ndarray,
    prominence: float = 0.0,
    floor: bool | str = False,
    min_pause: float = 0.0,
    rest_limit: Callable[[int], float] | None = None,
    knee: tuple[float, float, float] = (0.0, 0.0, 0.0),
    knees_first: bool = False,
    moving_edges: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Extrema of the joints ``cols`` of ``values`` (time, joint), all their runs at once.

    ``rest``, ``min_dist``: per joint of ``cols`` (m/s, m); ``rest_limit(j)``: the
    brief-stop speed limit of joint ``cols[j]``; ``knee``: (``knee_level``, ``knee_tail``
    in s, ``knee_shape``) of rule 7; ``knees_first``: rule 7 before the brief-stop rule;
    ``moving_edges``: see :func:`_moving_edges`. Every finite run of every joint is one stretch of a
    single array, and each rule is applied to all of them in one pass: no rule looks across
    the end of a run, and every run's first and last candidates are edges that no rule
    removes or moves, so each run's extrema are those it has on its own. Returns (frame
    indices, kind codes, position in ``cols``), by joint then frame.
    """
    n = times.size
    c = cols.size
    x = np.ascontiguousarray(values.T[cols])  # (joint, time), one copy (rows of speed())
    s = x.reshape(-1)  # sample i: joint i // n, frame i % n; NaN between the runs
    # one pass, no temporary: a finite sum (speeds are >= 0, never inf) means no NaN
    whole = bool(np.isfinite(x.sum()))
    if whole:  # one run per joint (most recordings)
        rs = np.arange(c, dtype=np.int64) * n
        re = rs + n
    else:
        finite = np.isfinite(x)
        padded = np.zeros((c, n + 1), dtype=bool)
        padded[:, :n] = finite
        a, b = valid_runs(padded.reshape(-1))
        row, frame0 = np.divmod(a, n + 1)
        rs, re = row * n + frame0, row * n + frame0 + (b - a)
    if rs.size == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    rlen = re - rs
    at_rest = x < rest[:, None]  # False at NaN
    flat_rest = at_rest.reshape(-1)

    # Rule 1: rest transitions (those with a sample outside the run dropped).
    change = np.diff(flat_rest.view(np.int8))
    moves = np.flatnonzero(change)
    up = change[moves] == 1
    rest_start = moves[up] + 1  # first sample at rest
    rest_end = moves[~up]  # last sample at rest
    if whole:
        rest_start = rest_start[rest_start % n != 0]
        rest_end = rest_end[rest_end % n != n - 1]
    else:
        fin = finite.reshape(-1)
        rest_start = rest_start[(rest_start % n != 0) & fin[rest_start - 1]]
        rest_end = rest_end[(rest_end % n != n - 1) & fin[np.minimum(rest_end + 1, s.size - 1)]]

    # Rule 2: sign changes of the derivative, plateaus skipped, outside rest.
    d = np.empty(s.size)
    np.subtract(s[1:], s[:-1], out=d[:-1])
    d[-1] = 0.0
    d2 = d.reshape(c, n)
    d2[:, -1] = 0.0  # across joints
    if whole:
        flat = _FLAT * np.maximum(1.0, x.max(axis=1))
        nz = np.flatnonzero(np.abs(d2) > flat[:, None])
    else:  # each run's own threshold (NaN differences: never above it)
        top = np.maximum.reduceat(np.where(fin, s, -np.inf), rs)  # a run and the gap after
        floor_of = np.full(s.size, np.inf)
        flats = (_FLAT * np.maximum(1.0, top)).tolist()
        for a, b, value in zip(rs.tolist(), re.tolist(), flats, strict=True):
            floor_of[a:b] = value
        nz = np.flatnonzero(np.abs(d) > floor_of)
    sg = np.sign(d[nz])
    turn = np.flatnonzero(sg[:-1] != sg[1:])
    first_nz = np.zeros(nz.size + 1, dtype=bool)  # the first difference of each run
    first_nz[np.searchsorted(nz, rs)] = True
    turn = turn[~first_nz[turn + 1]]
    where = (nz[turn] + 1 + nz[turn + 1]) // 2  # middle of the plateau
    is_max = sg[turn] > 0
    moving = ~flat_rest[where]
    maxima, minima = where[is_max & moving], where[~is_max & moving]

    # Rule 3: edges; assemble in order (ties: first edge, rest-start, rest-end, last edge).
    last = (re - 1)[rlen > 1]
    idx = np.concatenate((rs, rest_start, rest_end, maxima, minima, last))
    kind = np.concatenate(
        (
            np.full(rs.size, _EDGE),
            np.full(rest_start.size, _REST_START),
            np.full(rest_end.size, _REST_END),
            np.full(maxima.size, _MAX),
            np.full(minima.size, _MIN),
            np.full(last.size, _EDGE),
        )
    )
    tie = np.concatenate(
        (
            np.zeros(rs.size, dtype=np.int64),
            np.ones(rest_start.size, dtype=np.int64),
            np.full(rest_end.size + maxima.size + minima.size, 2),
            np.full(last.size, 3),
        )
    )
    order = np.lexsort((tie, idx))
    idx, kind = idx[order].astype(np.int64), kind[order].astype(np.int64)
    run = np.searchsorted(rs, idx, side="right") - 1  # of each candidate
    rcol = rs // n

    # Rules 4 and 5 (a no-op where both thresholds are 0).
    dist = min_dist[rcol[run]]
    if n > 1 and (prominence > 0 or (dist > 0).any()):
        steps = np.diff(times)
        cum = np.zeros((c, n))
        if whole:  # row by row, as one run's cumsum
            np.cumsum(0.5 * (x[:, 1:] + x[:, :-1]) * steps, axis=1, out=cum[:, 1:])
        else:
            flat_cum = cum.reshape(-1)
            for a, b in zip(rs.tolist(), re.tolist(), strict=True):  # one cumsum per run
                f = a % n
                inc = 0.5 * (s[a + 1 : b] + s[a : b - 1]) * steps[f : f + b - a - 1]
                np.cumsum(inc, out=flat_cum[a + 1 : b])
        alive = _merge(idx, kind, s, cum.reshape(-1), dist, prominence)
        idx, kind, run = idx[alive], kind[alive], run[alive]

    # Rules 6 and 7: placement, in samples of each run's own step.
    dt = np.ones(rs.size)
    long = rlen > 1
    dt[long] = times[rs[long] % n + 1] - times[rs[long] % n]
    if floor in ("onset", "settle"):  # (a flank of a run of 1 or 2 samples is too short)
        floors = _floor_indices(s, idx, kind)  # each flank's floor, found once for both
        placed = _onset_indices(s, idx, kind, floor=floors)
        if floor == "settle":
            pause, rest_k = (min_pause / dt)[run], rest[rcol[run]]
            placed = _settle_indices(s, idx, placed, kind, pause, rest_k, floor=floors)
    elif floor:
        placed = _floor_indices(s, idx, kind)
    else:
        placed = idx
    limits: dict[int, float] = {}  # of each joint of cols, read where a stop needs it

    def limit(k: int) -> float:
        j = int(rcol[run[k]])
        if j not in limits:
            limits[j] = 0.0 if rest_limit is None else float(rest_limit(j))
        return limits[j]

    if floor in ("onset", "settle") and moving_edges:
        placed = _moving_edges(s, idx, placed, kind, rs[run], re[run] - 1, limit)
    knees = knee[0] > 0 and floor in ("onset", "settle")
    if knees and knees_first:
        placed = _knee_indices(
            s, idx, placed, kind, knee[0], (knee[1] / dt)[run], limit, rest[rcol[run]], knee[2]
        )
    if min_pause > 0 or floor:
        placed = _collapse_brief(s, idx, placed, kind, (min_pause / dt)[run], limit)
    if knees and not knees_first:
        placed = _knee_indices(
            s, idx, placed, kind, knee[0], (knee[1] / dt)[run], limit, rest[rcol[run]], knee[2]
        )
    return placed % n, kind, rcol[run]


def _merge(
    idx: np.ndarray,
    kind: np.ndarray,
    s: np.ndarray,
    cum: np.ndarray,
    min_dist: np.ndarray,
    prominence: float = 0.0,
) -> np.ndarray:
    """Rules 4 and 5 on the candidates of one or more runs; return the mask of survivors.

    ``min_dist``: per candidate, m. Every run starts and ends with an edge, which is never
    removed, so no candidate's neighbours are in another run. A loop over candidates, on
    Python lists (scalar access to a list is several times faster than to an array; the
    floats and the comparisons are the same).
    """
    n = idx.size
    alive = [True] * n
    prev = list(range(-1, n - 1))
    nxt = list(range(1, n + 1))
    nxt[-1] = -1
    val = s[idx].tolist()
    pos = cum[idx].tolist()
    kinds = kind.tolist()
    dist = min_dist.tolist()

    def unlink(k: int) -> None:
        alive[k] = False
        p, q = prev[k], nxt[k]
        if p >= 0:
            nxt[p] = q
        if q >= 0:
            prev[q] = p

    # Rule 4: dips from the shallowest up.
    heap = [(-val[k], k) for k in np.flatnonzero(kind == _MIN).tolist()]
    heapq.heapify(heap)
    while heap:
        _, k = heapq.heappop(heap)
        a, b = prev[k], nxt[k]
        flanks = [f for f in (a, b) if f >= 0 and kinds[f] == _MAX]
        if not flanks:
            continue
        near = min(abs(pos[k] - pos[f]) for f in flanks) < dist[k]
        if not near and prominence > 0:
            sides = [val[f] for f in (a, b) if f >= 0 and kinds[f] in (_MAX, _EDGE)]
            lower = min(sides)
            near = len(sides) == 2 and lower - val[k] < prominence * lower
        if not near:
            continue  # never violates later: flanking peaks only move away and grow
        if len(flanks) == 2:
            unlink(k)
            unlink(a if val[a] < val[b] else b)
        else:
            peak = flanks[0]
            other = b if peak == a else a
            unlink(k)
            if other >= 0 and kinds[other] == _EDGE and val[other] >= val[peak]:
                unlink(peak)

    # Rule 5: isolated small bells between rest/edge boundaries.
    for top in [k for k in range(n) if alive[k] and kinds[k] == _MAX]:
        a, b = prev[top], nxt[top]
        if a < 0 or b < 0 or kinds[a] == _MIN or kinds[b] == _MIN:
            continue
        if pos[b] - pos[a] < dist[top]:
            unlink(top)
            if kinds[a] == _REST_END and kinds[b] == _REST_START:
                unlink(a)
                unlink(b)
    return np.array(alive, dtype=bool)

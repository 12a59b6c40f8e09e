"""Online segmentation: attention points while the recording is still being made.

:class:`OnlineSegmenter` is fed frames in chunks of any size (one frame upward) and emits
events as soon as the frames seen so far show them:

``start``
    a joint left rest (or a new bell began at a speed minimum);
``peak``
    the bell's peak speed has passed; the event carries the predicted end time and the
    predicted position of the joint at the end, from a minimum-jerk fit of the rising half
    extended by the bell shape learnt from the joint's completed bells;
``end``
    the bell ended (rest reached, a speed minimum before the next bell, or a gap / the end
    of the stream);
``attention``
    the set of joints holding attention changed (online dependency pruning).

Events are plain dicts (JSON-serialisable; see :class:`OnlineSegmenter` for the keys), so a
viewer, a widget or a network bridge (:mod:`kinelab.lsl`) can use them as they come.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinelab._checks import non_negative, positive
from kinelab.errors import KinelabError
from kinelab.extrema import ONSET_LEVELS
from kinelab.settings import DEFAULTS, PAPER
from kinelab.speed import valid_runs

__all__ = [
    "EVENT_TYPES",
    "OnlineSegmenter",
    "butter2",
    "event_json",
    "fit_minimum_jerk",
    "online_defaults",
    "read_landing",
    "stream_dataset",
    "write_landing",
]

#: The ``type`` of the events :class:`OnlineSegmenter` emits.
EVENT_TYPES = ("start", "peak", "end", "attention")

_METRES = {"m": 1.0, "mm": 1e-3}
# A peak is passed when the speed has fallen this far below its running maximum (m/s and
# fraction of the maximum). A rise this far above a minimum after a peak opens a candidate
# bell (larger: the causal speed keeps ripple of marker noise that a zero-phase filter
# removes, and near a peak 2 cm are travelled in a few frames).
_DROP_ABS, _DROP_REL = 0.0, 0.0
_RISE_ABS, _RISE_REL = 0.01, 0.05
_SHORT = 16  # blocks up to this many samples are filtered by the recurrence, not sosfilt
_LEAD = 0.3  # s: how far before the rest crossing the fit looks for the onset
#: The learnt shape's observations are clipped to these ratios (deceleration over
#: acceleration time; end distance over the distance to the peak): a bell cut short by the
#: next one, or a peak found on a wobble, gives one extreme ratio, not a lasting bias.
_TIME_RATIOS, _DISTANCE_RATIOS = (0.25, 4.0), (1.0, 8.0)
#: The minimum-jerk shape: the peak at half the time and half the distance.
_MJ_TIME, _MJ_DISTANCE = 1.0, 2.0
#: A minimum-jerk movement's peak speed is 15/8 of its mean speed: its second half (the
#: way from the peak, ``A / 2``) lasts ``15/8 * (A / 2) / v_peak``.
_MJ_PEAK_FACTOR = 15.0 / 8.0
_PREDICTIONS = ("adaptive", "minimum-jerk")
_DIRECTIONS = ("onset", "heading")
_LANDINGS = ("kinematic", "sites", "auto")
#: ``landing="auto"``: a site is trusted when it was nearer the end than the kinematic
#: landing point in most of the joint's last this many bells that had both.
_TRUST_MEMORY = 10
#: ``landing="sites"``: the ends whose positions become landing sites (at rest; a speed
#: minimum between two movements of a path is not where a movement aims).
_SITE_ENDS = ("rest",)
#: The kinematic distance still to go is at least this, m (the site's scale test divides
#: by it).
_MIN_REMAINING = 0.005
#: ``direction="heading"``: the joint's heading is the least-squares direction of its
#: positions over this long before the peak event, s (chosen on synthetic reaches and
#: subject 1 of the labelled vMCI reaches, scored on subject 2, and the reverse: README).
_HEADING = 0.083
_PLACEMENTS = ("onset", "crossing", "flank")
#: An end at rest is placed at most this long after the compensated rest crossing, s.
_END_REACH = 0.25
#: Phases (t / D) at which a minimum-jerk speed profile reaches the onset levels.
_TAU = tuple(0.5 * (1.0 - math.sqrt(1.0 - math.sqrt(f))) for f in ONSET_LEVELS)
_FRAMEWISE = "markers"


def online_defaults() -> dict[str, Any]:
    """The offline pipeline's defaults (:data:`kinelab.settings.DEFAULTS`), as used live.

    The online segmenter uses the settings of :func:`kinelab.segment`,
    :func:`kinelab.find_extrema` and the ``"paper"`` pruning rule, so that a change of an
    offline default is a change of the online one. The offline thresholds calibrate
    themselves from the whole recording (``"auto"``), which a live stream does not have
    yet: online, the paper's fixed numbers (:data:`kinelab.settings.PAPER`) stand in.

    Returns
    -------
    dict
        ``cutoff`` (Hz), ``max_gap`` (s), ``rest_speed`` (m/s), ``min_distance`` (m),
        ``min_overlap`` (fraction).

    Examples
    --------
    >>> sorted(online_defaults())
    ['cutoff', 'max_gap', 'min_distance', 'min_overlap', 'rest_speed']
    >>> online_defaults()["rest_speed"]
    0.05
    """
    from kinelab.pruning import rule_parameters

    def fixed(name: str) -> float:
        value = getattr(DEFAULTS, name)
        return float(getattr(PAPER, name) if isinstance(value, str) else value)

    return {
        "cutoff": float(DEFAULTS.cutoff),
        "max_gap": float(DEFAULTS.max_gap),
        "rest_speed": fixed("rest_speed"),
        "min_distance": fixed("min_distance"),
        "min_overlap": float(rule_parameters(PAPER.rule).get("min_overlap", DEFAULTS.min_overlap)),
    }


# ----------------------------------------------------------------------------- the fit
def fit_minimum_jerk(
    times: np.ndarray,
    speed: np.ndarray,
    /,
    *,
    rate: float,
    sos: np.ndarray | None,
    onset_range: tuple[float, float],
    duration_range: tuple[float, float] = (0.1, 4.0),
    refine: bool = True,
) -> tuple[float, float, float, float]:
    """Least-squares fit of a (causally filtered) minimum-jerk speed bell to samples.

    Parameters
    ----------
    times : numpy.ndarray, shape (n,)
        Sample times, s, uniformly spaced at ``1 / rate``.
    speed : numpy.ndarray, shape (n,)
        Observed speed, m/s (NaN-free): typically the rising flank of a bell, up to and a
        little past its peak.
    rate : float
        Sampling rate, Hz.
    sos : numpy.ndarray or None
        The causal low-pass filter (second-order sections) the observed speed went
        through, or None for unfiltered speed.
    onset_range : (float, float)
        Earliest and latest possible onset, s; ``times[0]`` must not be after the earliest.
    duration_range : (float, float), default (0.1, 4.0)
        Shortest and longest duration, s.
    refine : bool, default True
        Refine the first grid's best cell (False: the onset to a sample, the duration to
        a step of the first grid — about half the cost).

    Returns
    -------
    t0, duration, amplitude, rms : float
        Onset (s), duration (s), travelled distance (m) of the best bell, and the rms
        residual (m/s).

    Notes
    -----
    The model is the speed of a straight minimum-jerk movement (Flash & Hogan 1985),
    ``x(t) = A (10 τ³ − 15 τ⁴ + 6 τ⁵)``, ``τ = clip((t − t0) / D, 0, 1)``, passed through the
    same causal filter and backward difference as the online speed (so the filter's lag and
    smoothing are part of the model, not an error). Its peak comes at ``t0 + D / 2`` with
    ``v_peak = 15 A / (8 D)``, half the distance covered. For each (t0, D) on a grid the
    amplitude is linear, ``A = <m, s> / <m, m>``. The profiles are tabled once: onsets
    at a quarter of a sample after a sample, durations on a log grid of ratio 1.02 over
    ``duration_range``. As the filter is causal and time-invariant and a profile is zero
    before its onset, the profile of an onset ``i`` samples later is the tabled one delayed
    by ``i``, so a fit is a few matrix products. The first stage takes every sample of
    ``onset_range`` as the onset and 24 durations spread over the range; the second,
    around the best cell, quarter-sample onsets two samples either way (the onset and the
    duration trade off along a diagonal valley) and every tabled duration between the
    first stage's neighbours. :class:`OnlineSegmenter` builds its table once per stream
    (~0.15 ms per fit of 100 samples); this function builds one per call.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.synthetic.reaches import minimum_jerk_speed
    >>> t = np.arange(0.0, 1.0, 0.01)
    >>> s = minimum_jerk_speed(t, 0.2, 0.8, 0.3)
    >>> t0, d, a, rms = fit_minimum_jerk(t[:65], s[:65], rate=100.0, sos=None,
    ...                                  onset_range=(0.0, 0.3))
    >>> round(t0, 1), round(d, 1), round(a, 2)
    (0.2, 0.8, 0.3)
    """
    t = np.asarray(times, dtype=np.float64)
    s = np.asarray(speed, dtype=np.float64)
    table = _Profiles(rate, sos, t.size, duration_range)
    return table.fit(t, s, onset_range, duration_range, refine=refine)


#: Profiles per factor of duration of the fine grid (ratio 1.02) and onsets per sample.
_RATIO, _PHASES = 1.02, 4
#: Durations of the first stage (evenly spread over the fine grid in the duration range).
_COARSE = 24


def _quintic(u: np.ndarray) -> np.ndarray:
    """``10 u³ − 15 u⁴ + 6 u⁵`` of the clipped phase ``u``, in place."""
    np.maximum(u, 0.0, out=u)
    np.minimum(u, 1.0, out=u)
    x = 6.0 * u
    x -= 15.0
    x *= u
    x += 10.0
    x *= u
    x *= u
    x *= u
    return x


def butter2(cutoff: float, rate: float, /) -> np.ndarray:
    """The 2nd-order Butterworth low-pass as one second-order section, without scipy.signal.

    ``scipy.signal.butter(2, cutoff, output="sos", fs=rate)`` (bilinear transform with a
    prewarped cut-off), in closed form: importing ``scipy.signal`` costs about a second,
    more than a whole replay of a minute-long recording.

    Parameters
    ----------
    cutoff : float
        Cut-off frequency, Hz (below ``rate / 2``).
    rate : float
        Sampling rate, Hz.

    Returns
    -------
    numpy.ndarray, shape (1, 6)
        ``[[b0, b1, b2, 1, a1, a2]]``.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.signal import butter
    >>> bool(np.allclose(butter2(6.0, 100.0), butter(2, 6.0, output="sos", fs=100.0)))
    True
    """
    k = math.tan(math.pi * float(cutoff) / float(rate))
    norm = 1.0 / (1.0 + math.sqrt(2.0) * k + k * k)
    b0 = k * k * norm
    a1 = 2.0 * (k * k - 1.0) * norm
    a2 = (1.0 - math.sqrt(2.0) * k + k * k) * norm
    return np.array([[b0, 2.0 * b0, b0, 1.0, a1, a2]])


def _group_delay(sos: np.ndarray, frequency: float, rate: float) -> float:
    """Group delay of the cascade ``sos`` at ``frequency`` (Hz), samples."""
    w = 2.0 * math.pi * frequency / rate
    z = np.exp(-1j * w * np.arange(3))
    k = np.arange(3)
    delay = 0.0
    for row in np.asarray(sos, dtype=np.float64):
        b, a = row[:3], row[3:]
        delay += float(np.real((k * b) @ z / (b @ z)) - np.real((k * a) @ z / (a @ z)))
    return delay


def _steady_state(sos: np.ndarray) -> np.ndarray:
    """Transposed direct form II states (sections, 2) of a unit step in steady state.

    ``scipy.signal.sosfilt_zi``: each section's states for its steady input (the gain of
    the sections before it).
    """
    out = np.empty((len(sos), 2))
    gain_in = 1.0
    for q, (b0, b1, b2, _, a1, a2) in enumerate(np.asarray(sos, dtype=np.float64)):
        gain = gain_in * (b0 + b1 + b2) / (1.0 + a1 + a2)
        out[q, 1] = b2 * gain_in - a2 * gain
        out[q, 0] = b1 * gain_in - a1 * gain + out[q, 1]
        gain_in = gain
    return out


def _sosfilt_rows(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfilt(sos, x, axis=-1)`` from zero states.

    The recurrence sample by sample, vectorised over the rows (the profile table: a few
    hundred samples, once per stream).
    """
    y = np.array(x, dtype=np.float64, copy=True)
    for b0, b1, b2, _, a1, a2 in np.asarray(sos, dtype=np.float64):
        z1 = np.zeros(y.shape[:-1])
        z2 = np.zeros(y.shape[:-1])
        for i in range(y.shape[-1]):
            v = y[..., i].copy()
            out = b0 * v + z1
            z1 = b1 * v - a1 * out + z2
            z2 = b2 * v - a2 * out
            y[..., i] = out
    return y


class _BlockFilter:
    """One second-order section over blocks of ``n`` samples, from a state, without a loop.

    The section is linear and time-invariant: a block's outputs are the convolution of its
    inputs with the impulse response (computed with numpy's FFT) plus the responses to the
    initial states, and its final states a fixed linear map of inputs and initial states.
    The responses are found once per block length by running the recurrence on an impulse
    and on unit states (the numbers of ``scipy.signal.sosfilt`` up to rounding). A matrix
    product of the whole map would be simpler, but large enough for the BLAS library to
    start threads, which on a busy machine cost more than the filter.
    """

    def __init__(self, sos: np.ndarray) -> None:
        if len(sos) != 1:
            raise KinelabError("the online filter is one second-order section (order 2)")
        self.sos = np.asarray(sos, dtype=np.float64)
        self._maps: dict[int, tuple[Any, ...]] = {}

    def _map(self, n: int) -> tuple[Any, ...]:
        maps = self._maps.get(n)
        if maps is None:
            b0, b1, b2, _, a1, a2 = self.sos[0]
            # columns: a unit impulse at sample 0, a unit initial z1, a unit initial z2
            x = np.zeros((n, 3))
            x[0, 0] = 1.0
            z1, z2 = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
            y = np.empty((n, 3))
            states = np.empty((2, n))  # the impulse's states after samples 0 .. n - 1
            for i in range(n):
                out = b0 * x[i] + z1
                z1 = b1 * x[i] - a1 * out + z2
                z2 = b2 * x[i] - a2 * out
                y[i] = out
                states[:, i] = z1[0], z2[0]
            size = 1 << (2 * n - 1).bit_length()  # no wrap-around in the FFT product
            impulse = np.fft.rfft(y[:, 0], size)
            from_input = np.ascontiguousarray(states[:, ::-1])  # final states per input
            from_states = np.stack((z1[1:], z2[1:]))  # final states per initial state
            if len(self._maps) >= 8:  # bounded: a stream uses a few block lengths
                self._maps.clear()
            maps = self._maps[n] = (size, impulse, y[:, 1:].copy(), from_input, from_states)
        return maps

    def __call__(self, x: np.ndarray, zi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Filter ``x`` (n, ...) along its first axis from states ``zi`` (2, ...)."""
        n = x.shape[0]
        size, impulse, y_states, from_input, from_states = self._map(n)
        flat, z = x.reshape(n, -1), zi.reshape(2, -1)
        y = np.fft.irfft(impulse[:, None] * np.fft.rfft(flat, size, axis=0), size, axis=0)
        y = y[:n] + y_states @ z
        zf = from_input @ flat + from_states @ z
        return y.reshape(x.shape), zf.reshape(zi.shape)


class _Profiles:
    """Filtered minimum-jerk speed profiles of unit amplitude, tabled once.

    Row ``(phase, duration)`` is the model's speed (filtered, backward-differenced, as the
    online speed) for an onset ``phase / _PHASES`` samples after sample 0, over ``length``
    samples. The filter is causal and time-invariant and a profile is zero before its
    onset, so the profile for an onset ``i + phase`` samples into a window is the row
    delayed by ``i`` samples, and a shorter window sees a prefix of it: one table serves
    every fit (with ``length`` samples at most) of a stream.
    """

    def __init__(
        self, rate: float, sos: np.ndarray | None, length: int, durations: tuple[float, float]
    ) -> None:
        dlo, dhi = float(min(durations)), float(max(durations))
        count = max(2, math.ceil(math.log(dhi / dlo) / math.log(_RATIO)) + 1)
        self.rate = float(rate)
        self.ds = dlo * (dhi / dlo) ** (np.arange(count) / (count - 1))
        length = max(int(length), 2)
        k = np.arange(length, dtype=np.float64)
        phase = np.arange(_PHASES)[:, None, None] / _PHASES
        u = (k[None, None, :] - phase) / (self.rate * self.ds[None, :, None])
        x = _quintic(u.reshape(_PHASES * count, length))
        if sos is not None:
            x = _sosfilt_rows(sos, x)
        m = np.empty_like(x)
        m[:, 0] = 0.0
        np.subtract(x[:, 1:], x[:, :-1], out=m[:, 1:])
        m *= self.rate
        np.abs(m, out=m)
        self.m = m.reshape(_PHASES, count, length)
        self.mm = np.cumsum(self.m * self.m, axis=2)  # energy of each prefix
        self._coarse: dict[tuple[int, int], np.ndarray] = {}

    def _grid(
        self, s: np.ndarray, phases: np.ndarray | int, rows: np.ndarray, first: int, count: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """<m, s> and <m, m> of every (phase, duration row, onset sample) of the grid.

        Onsets at the samples ``first .. first + count - 1`` (``phases`` an int: one phase,
        the result without its axis).
        """
        n = s.size
        length = n - first
        padded = np.zeros(n + length)
        padded[:n] = s
        step = padded.itemsize  # row i: s[first + i:], zero-padded to ``length`` samples
        windows = np.ndarray(
            (count, length), buffer=padded, offset=first * step, strides=(step, step)
        )
        ends = n - 1 - np.arange(first, first + count)  # the prefix each onset sees
        if isinstance(phases, int):
            ms = self.m[phases, rows, :length] @ windows.T  # (rows, onsets)
            mm = self.mm[phases, rows[:, None], ends[None, :]]
        else:
            ms = self.m[phases[:, None], rows[None, :], :length] @ windows.T
            mm = self.mm[phases[:, None, None], rows[None, :, None], ends[None, None, :]]
        return ms, mm

    def _rows(self, a: int, b: int) -> np.ndarray:
        """_COARSE duration rows spread over ``a .. b - 1`` (cached)."""
        rows = self._coarse.get((a, b))
        if rows is None:
            rows = np.unique(np.linspace(a, b - 1, _COARSE).round().astype(np.intp))
            if len(self._coarse) >= 4096:  # bounded: a stream sees a few hundred ranges
                self._coarse.clear()
            self._coarse[(a, b)] = rows
        return rows

    def fit(
        self,
        t: np.ndarray,
        s: np.ndarray,
        onset_range: tuple[float, float],
        duration_range: tuple[float, float],
        refine: bool = True,
    ) -> tuple[float, float, float, float]:
        """:func:`fit_minimum_jerk` on the table's grid (``s.size`` <= its length)."""
        n, rate, dt = s.size, self.rate, 1.0 / self.rate
        lo, hi = sorted((float(onset_range[0]), float(onset_range[1])))
        i_lo = min(max(math.ceil((lo - t[0]) * rate - 1e-9), 0), n - 1)
        i_hi = min(max(math.floor((hi - t[0]) * rate + 1e-9), i_lo), n - 1)
        a = int(np.searchsorted(self.ds, min(duration_range) * (1 - 1e-9)))
        b = int(np.searchsorted(self.ds, max(duration_range) * (1 + 1e-9), side="right"))
        a, b = min(a, self.ds.size - 1), max(b, a + 1)
        rows = self._rows(a, b)
        ss = float(s @ s)
        # stage 1: every sample of the onset range, _COARSE durations
        ms, mm = self._grid(s, 0, rows, i_lo, i_hi - i_lo + 1)
        r, i = np.unravel_index(_best(ms, mm), ms.shape)
        i0 = i_lo + int(i)
        best = (float(t[i0]), int(rows[r]), float(ms[r, i] / mm[r, i]) if ms[r, i] > 0 else 0.0)
        gain = _gain(ms[r, i], mm[r, i])
        if refine:
            # stage 2: quarter-sample onsets two samples either way (onset and duration
            # trade off along a diagonal valley), the fine durations between the coarse
            # neighbours
            gap = max(1, (b - a) // (_COARSE - 1))
            fine = np.arange(max(a, best[1] - gap), min(b - 1, best[1] + gap) + 1)
            near0, near1 = max(i0 - 2, 0), min(i0 + 2, n - 1)
            ms, mm = self._grid(s, _PHASE_INDEX, fine, near0, near1 - near0 + 1)
            onset = t[near0 : near1 + 1][None, :] + _PHASE_OFFSET[:, None] * dt
            allowed = (onset >= lo - 1e-9) & (onset <= t[near1])  # (phases, onsets)
            k = _best(ms, mm, allowed[:, None, :])
            p, r, i = np.unravel_index(k, ms.shape)
            if _gain(ms[p, r, i], mm[p, r, i]) > gain and allowed[p, i]:
                gain = _gain(ms[p, r, i], mm[p, r, i])
                best = (float(onset[p, i]), int(fine[r]), float(ms[p, r, i] / mm[p, r, i]))
        t0, row, amp = best
        return t0, float(self.ds[row]), amp, math.sqrt(max(ss - gain, 0.0) / max(1, n))


_PHASE_INDEX = np.arange(_PHASES)
_PHASE_OFFSET = _PHASE_INDEX / _PHASES


def _gain(ms: float, mm: float) -> float:
    """How much a profile's least-squares fit (amplitude >= 0) lowers the sse, m²/s²."""
    return float(ms) ** 2 / float(mm) if ms > 0 and mm > 0 else 0.0


def _best(ms: np.ndarray, mm: np.ndarray, allowed: np.ndarray | None = None) -> int:
    """Flat index of the cell whose fit lowers the sse most (an ``allowed`` mask applied).

    With the amplitude ``max(<m,s>/<m,m>, 0)`` the sse falls by ``<m,s>² / <m,m>`` for a
    positive ``<m,s>``, by nothing otherwise.
    """
    gain = np.maximum(ms, 0.0)
    gain *= gain
    gain /= np.maximum(mm, 1e-300)  # a zero profile has <m,s> = 0 too: no gain
    if allowed is not None:
        gain *= allowed
    return int(np.argmax(gain))


# ----------------------------------------------------------------------------- state
_REST, _RISE, _FALL = 0, 1, 2


@dataclass
class _Bell:
    """One open bell of one joint (a handful exist at any time)."""

    start_n: int  # sample count of the bell's first sample (rest-end, minimum or edge)
    start_t: float  # its raw time, s
    start_kind: str
    cum0: float  # cumulative distance at the start, m
    phase: int = _RISE
    started: bool = False  # start event emitted
    confirmed: bool = False  # travelled min_distance, start held for the peak ("flank")
    start_time: float = math.nan  # the start event's time (compensated), s
    max_s: float = 0.0
    max_n: int = 0
    max_t: float = 0.0
    peaked: bool = False  # peak event emitted (or pending)
    peak_event: dict[str, Any] | None = None
    fit_end: float = math.nan  # end of the symmetric fit, t0 + D, s (end placement)
    fit_duration: float = math.nan
    predicted_end: float = math.nan  # the peak event's predicted end, s (pruning)
    fit_t0: float = math.nan  # the fit's onset, s
    fit_amp: float = math.nan  # the fit's distance, m
    p0: Any = None  # the joint's position at the fitted onset (3,), m
    min_s: float = math.inf
    min_n: int = 0
    min_t: float = 0.0
    min_cum: float = 0.0
    max_cum: float = 0.0
    child: _Bell | None = None  # a bell tentatively started at the current minimum
    retry_t: float = -math.inf  # no peak check before this time (s)
    extra: dict[str, Any] = field(default_factory=dict)


class OnlineSegmenter:
    """Causal, chunk-by-chunk segmentation of a live stream into bells and attention points.

    Parameters
    ----------
    markers : sequence of str
        The stream's channel labels (markers, or joint centres when ``model="markers"``),
        in the order of the frames' second axis.
    rate : float
        Frame rate, Hz.
    units : {"mm", "m"}, default "mm"
        Length unit of the frames.
    model : str, path, dict or InferredBody, default "auto"
        Joint model, as for :func:`kinelab.joint_centres` (``"markers"``: the channels are
        the joints). Resolved once, from the labels: where no rule fits them, ``"auto"``
        gives the markers with a warning, since a stream's motion is not seen whole as a
        recording's is; pass a body fitted on a recording of the same markers
        (``kinelab.joint_centres.functional.auto_body(recording).body``) to get its joints.
    cutoff, max_gap, rest_speed, min_distance : float, optional
        As for :func:`kinelab.segment` (Hz, s, m/s, m); default: the offline defaults
        (:func:`online_defaults`).
    rule : {"paper", "none"}, default "paper"
        Online pruning: the paper's rule applied causally among open bells, or none.
    min_overlap : float, optional
        The ``"paper"`` rule's overlap guard (fraction); default: the offline default.
    placement : {"onset", "crossing", "flank"}, default "onset"
        Where a bell's start and end (at rest) are placed: at the movement's onset and end
        (from the minimum-jerk fit, see Notes), where the speed crosses ``rest_speed``
        (compensated by :attr:`delay`; the offline ``placement="crossing"``), or by the
        offline ``placement="onset"`` rule read off the causal speed's flanks (see Notes:
        a start at rest is then emitted at the peak, an end at the speed floor).
    history : float, default 4.0
        Length of the ring buffers, s: the longest rising flank the fit sees.
    t0 : float, default 0.0
        Time of the first frame, s.
    kind : str, optional
        ``"joints"`` when the channels already are joints (a dataset's ``attrs["kind"]``).
    attrs : dict, optional
        The recording's attrs, for what ``model="auto"`` reads besides the labels:
        ``kind``, ``format`` (``"bvh"``: BVH joint names recognised) and ``joint_model``.
    absent : sequence of str, optional
        Channels known to hold no sample (a file's empty columns): left out of the choice
        of the model, as :func:`kinelab.joint_centres` leaves them out.
    calibration : float, default :attr:`kinelab.settings.Settings.online_calibration`
        Plug-in Gait's trial constants (pelvis width and depth, elbow axes) are measured
        from the frames seen so far until each has this many seconds of valid frames, then
        fixed, s (see Notes).
    prediction : {"minimum-jerk", "adaptive"}, default "minimum-jerk"
        How the rising half is extended to the end at the peak (see Notes): symmetric, or
        with the bell shape learnt per joint from the bells the stream has completed.
    direction : {"heading", "onset"}, default "heading"
        Along which direction the predicted landing point lies (see Notes): the joint's
        heading at the peak event, or the line from its onset position through its
        position then (:attr:`kinelab.settings.Settings.online_prediction_direction`).
    shape_prior : float, default :attr:`kinelab.settings.Settings.online_shape_prior`
        Weight of the minimum-jerk shape in the learnt one, bells.
    shape_memory : int, default :attr:`kinelab.settings.Settings.online_shape_memory`
        The shape is learnt from this many last completed bells per joint.
    landing : {"auto", "sites", "kinematic"}, default "auto"
        Where the predicted landing point comes from (see Notes): a *site* (the joint's
        position at one of its earlier ends at rest) that lies near the kinematic
        prediction, once sites have predicted the joint's ends better than the
        kinematics (``"auto"``), whenever one does (``"sites"``), or never.
    landing_angle : float, default :attr:`kinelab.settings.Settings.online_landing_angle`
        A site lies at most this far from the kinematic direction of travel, degrees.
    landing_ratio : float, default :attr:`kinelab.settings.Settings.online_landing_ratio`
        A site's distance is within this factor (either way) of the kinematic distance
        still to go.
    landing_memory : int, default :attr:`kinelab.settings.Settings.online_landing_memory`
        The sites are the joint's last this many ends at rest.
    sites : dict, optional
        Sites to start from, ``{joint: (n, 3) positions in m}`` (e.g. :attr:`sites` of a
        segmenter that streamed an earlier trial of the task; :func:`read_landing`).
    site_wins : dict, optional
        ``landing="auto"``'s record to start from, ``{joint: [bool, ...]}`` oldest first
        (:attr:`site_wins`): whether the site on offer lay nearer the end than the
        kinematic point.

    Attributes
    ----------
    joints : list of str
        The joints followed.
    delay : float
        Low-frequency lag of the causal speed (filter group delay plus half a sample for
        the backward difference), s; event times are compensated by it.
    params : dict
        The settings used (JSON-serialisable).
    last_joints : numpy.ndarray, shape (n, len(joints), 3)
        The joint positions of the frames of the last :meth:`push`, m (NaN where a joint
        cannot be computed; what the segmenter read, for a live view to draw); empty
        before the first push.

    Notes
    -----
    **Joint centres.** The joint model is compiled once, from the labels, into a
    :class:`kinelab.joint_centres.plan.JointPlan` (the rules and numbers of
    :func:`kinelab.joint_centres`, in numpy, on each chunk). Offline, Plug-in Gait measures
    its trial constants over the whole recording; online they are the running median /
    weighted mean of the frames seen so far, chunk included, until ``calibration`` seconds
    of valid frames, then fixed — causal, bounded, and equal to the offline constants when
    the recording is no longer than ``calibration``. Until the first valid pelvis frame the
    hips are unknown (NaN); until the first flexed-elbow frame the elbows use the per-frame
    axis.

    **Causal speed.** Per joint, the positions (metres) go through a Butterworth low-pass
    of the offline order (2) and cut-off, run forwards only (the recurrence of
    ``scipy.signal.sosfilt``, as a linear map per block, :func:`butter2`; its state carried
    from chunk to chunk, started in steady state at a run's first
    position), then a backward difference and the norm. Its magnitude response is the
    square root of the offline zero-phase filter's, and it lags: the group delay at low
    frequency is ``√2 / (2π f_c)`` (37.5 ms at 6 Hz) plus half a sample — :attr:`delay`.
    Reported times (``time``) are the frames' times minus :attr:`delay` for events read off
    the speed (rest crossings, peaks, minima); ``emitted_at`` is the time of the last
    frame seen when the event was emitted, so ``emitted_at >= time`` always.

    **Gaps** (NaN in any coordinate of a joint) follow the offline rules: a gap of at most
    ``max_gap`` is bridged linearly once the joint is seen again (its frames are then fed,
    so events during a short gap wait for its end); a longer gap ends the joint's run (an
    open bell ends with ``kind="edge"`` at the last valid frame) and the filter restarts
    on the next valid frame; nothing from before it is read again (fits, onsets, the
    position at an onset), except the bell shape learnt (``prediction="adaptive"``). The
    first ``ceil(0.5 · rate / cutoff)`` samples of a run (the offline ``min_run``) are a
    warm-up with unknown speed.

    **Detection** (per joint; the rules of :func:`kinelab.find_extrema`, applied as the
    samples arrive). A bell opens when the speed rises to ``rest_speed``; its ``start``
    is emitted once it has travelled ``min_distance`` (a smaller bump between rests is
    dropped, as offline), at the onset found by fitting a minimum-jerk bell to the flank
    seen so far (:func:`fit_minimum_jerk`; bounded between 0.3 s before and the
    compensated rest crossing). The ``peak`` is emitted when the speed has fallen below
    its running maximum by ``max(0.005 m/s, 1 %)`` of it. A speed minimum becomes a
    boundary (``end`` of one bell, ``start`` of the next, ``kind="min"``) when the peak
    before it and the rise after it are each at least ``min_distance`` away (offline rule
    4, with the next peak not yet seen); otherwise the two bells merge. The ``end`` at
    rest is placed at the fitted end ``t0 + D`` of the bell, bounded to the 0.25 s after
    the compensated rest crossing, and emitted once a frame at or past it arrives.

    **Flank placement** (``placement="flank"``): the rule of the offline default
    ``placement="onset"`` (:func:`kinelab.find_extrema`), applied to the causal speed as
    soon as the samples it reads exist. A start at rest is read off the rising flank
    from its speed floor to the peak (the times where it rises through 20 % and 50 % of
    its rise, extrapolated back along a minimum-jerk rise), so it is emitted with the
    peak event (:meth:`_rising_onset`), on synthetic reaches ~0.45 s after it happened
    instead of ~0.2 s; an end at rest is read off the falling flank from the peak to the
    speed floor after the rest crossing (:meth:`_falling_end`), emitted at the floor.
    It agrees with offline onset placement (same thresholds) far better than the fitted
    onsets (see ``benchmarks/bench_online.py``), but on synthetic reaches its starts are
    ~10 ms late and ends ~10 ms early (the causal speed's ripple stops the floor search
    early), so its worst start F1 at ±83 ms is 0.92 where the fit's is 1.0: not the
    default.

    **Prediction at the peak.** A minimum-jerk bell reaches its peak at half its duration
    and half its distance. The fit of the samples from before the onset to the peak event
    gives ``t0``, ``D`` and the distance ``A``, i.e. the rising half: from ``t0`` to the
    peak ``t0 + D / 2``, ``A / 2`` travelled. The prediction extends it by two ratios,
    ``r_t`` (time from the peak to the end over ``D / 2``) and ``r_d`` (straight distance
    from the onset to the end over ``A / 2``): ``predicted_end = t0 + (1 + r_t) D / 2``
    and, with ``direction="onset"``, ``predicted_position = p(t0) + r_d (A / 2) u``, with
    ``p(t0)`` the joint's position at the onset and ``u`` the unit vector from there to its
    position now ``p(t)`` (the straight path). With ``direction="heading"`` (the default)
    the rest of that distance is laid along the joint's heading instead:
    ``predicted_position = p(t) + max(r_d A / 2 - |p(t) - p(t0)|, 0) h``, ``h`` the unit
    least-squares direction of the joint's raw positions over the last 83 ms (its mean
    velocity there). On a straight reach ``h = u`` and the two agree (separate synthetic
    minimum-jerk reaches: median end-point error 1.6 % vs 1.5 % of the amplitude); on a
    curved or overlapping path the heading has turned with it (circular-arc reaches of
    30-120°: 17.2 % vs 30.2 %; overlapping submovements: 26.4 % vs 32.0 %), and on the
    labelled vMCI reaches it lowers the median error from 36.4 to 34.0 % (subject 1) and
    40.0 to 33.9 % (subject 2), the window chosen on one subject and scored on the other
    (``benchmarks/online_direction.py``).
    ``prediction="minimum-jerk"``: ``r_t = 1``, ``r_d = 2`` (the
    symmetric bell, the default). ``prediction="adaptive"`` learns them per joint, causally:
    when a bell of the joint ends (at rest or at a speed minimum; not at an edge), its
    observed ratios (its end — at rest, read off the falling flank by the offline onset
    rule, :meth:`_falling_end`; at a minimum, the minimum — and the joint's position
    then, against the fit made at its peak), clipped to 0.25-4 and 1-8, join the last
    ``shape_memory`` of the joint; the next peak uses the weighted median of those and
    of the minimum-jerk values counted ``shape_prior`` times (shrinkage: with fewer bells
    than that, the minimum-jerk values hold; the time ratios weighted by ``D / 2``, as
    the error they make is proportional to it). The median, as the ratios of real
    bells are skewed and the prediction's error counts linearly. The ratios used are
    in the event (``deceleration_ratio``, ``distance_ratio``) and the current ones in
    :attr:`shape`. Real reaches decelerate longer than they accelerate (on the labelled
    vMCI reaches the time ratio's median is 1.6-1.7, the distance ratio's 2.1-2.5), but
    their spread from bell to bell is larger than that bias: on those reaches the learnt
    shape predicts no better than the symmetric one, even over a session of 6-9 runs
    streamed one after another (see the README), hence not the default; on synthetic
    reaches that decelerate 1.6 times longer than they accelerate it does.

    **Landing sites** (``landing``). A task repeats its targets (the object, the shelf,
    the rest position of a pick-and-place trial): on the labelled vMCI reaches 79-83 % of
    the movements end within 10 % of their amplitude of where an earlier one ended. So each
    joint keeps its positions at its last ``landing_memory`` ends at rest (the last frame at
    or before the end), and at a peak event the site ``s`` nearest the kinematic prediction
    is found: with ``d = s - p(t)``, ``a`` the angle between ``d`` and the direction the
    kinematic landing point lies in (the heading), and ``R`` the kinematic distance still
    to go, the site of least ``(a / landing_angle)^2 + (ln(|d| / R) / ln(landing_ratio))^2``,
    if that is at most 1. ``landing="sites"`` then lands there. But a site is only as good
    as the task is repetitive: on minimum-jerk reaches the kinematics are exact and a site
    (scattered, or where another movement ended) is worse. ``landing="auto"`` (the default)
    therefore scores both at every end that had a site on offer at its peak (which of the
    two lay nearer the joint's position at the end) and lands on the site only while the
    site won most of the joint's last 10 such ends: on synthetic reaches it keeps the
    kinematic points, on the labelled reaches streamed as a session it lowers the median
    end-point error from 34 % of the amplitude to 20 % (subject 1) and 8 % (subject 2), the
    limits chosen on the other subject (``benchmarks/online_landing.py``, README). The
    event says which was used (``landing``: ``"site"`` or ``"kinematic"``); :attr:`sites`
    holds what was learnt, ``sites=`` starts from it. On a site the end time follows from
    the way still to go: a minimum-jerk movement's second half lasts ``15/8`` of its
    length over its peak speed, so ``predicted_end = t_peak + (15/8) |s - p(t_peak)| /
    v_peak`` (no later than the event's emission); the kinematic time
    ``t0 + (1 + r_t) D / 2`` is the same rule applied to the kinematic way, ``A / 2``.
    ``predicted_distance`` is then ``|s - p(t0)|``.

    **Online pruning** (``rule="paper"``). Among the open bells whose start was emitted,
    a bell is dependent when another joint's bell overlaps it by at least
    ``min_overlap`` of the shorter one's (predicted, else elapsed) duration and has
    travelled further since the later of the two starts. After each :meth:`push`, an
    ``attention`` event lists the joints holding attention and the dependent ones whenever
    either changed.

    **Cost.** Filtering, speed and buffers are vectorised over joints; the detection
    loops over the joints that move in the chunk and, within each, over the state changes
    (a handful), never over samples.

    **Events** (dicts): ``type``, ``joint``, ``time`` (s), ``emitted_at`` (s), ``kind``
    (``start``/``end``: ``"rest"``, ``"min"`` or ``"edge"``); ``peak`` also has
    ``peak_speed`` (m/s), ``predicted_end`` (s), ``predicted_position`` ([x, y, z] in m),
    ``predicted_distance`` (m), ``predicted_duration`` (s), ``deceleration_ratio`` and
    ``distance_ratio`` (the shape used, see above) and ``landing`` (``"site"`` or
    ``"kinematic"``); ``end`` has ``start``
    (s, the bell's start time). ``attention``: ``time``, ``emitted_at``, ``joints`` (list
    of str, sorted) and ``dependent`` ({joint: joint it depends on}).

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], rate=100.0, noise=0.0005)
    >>> seg = OnlineSegmenter.for_dataset(ds)
    >>> frames = ds["position"].values
    >>> events = []
    >>> for k in range(0, len(frames), 7):          # any chunk size
    ...     events += seg.push(frames[k:k + 7])
    >>> events += seg.close()
    >>> [e["type"] for e in events if e["type"] != "attention"]
    ['start', 'peak', 'end']
    >>> peak = events[[e["type"] for e in events].index("peak")]
    >>> round(peak["predicted_end"], 1), [round(x, 2) + 0.0 for x in peak["predicted_position"]]
    (1.3, [0.31, 0.0, 1.0])
    """

    def __init__(
        self,
        markers: Sequence[str],
        /,
        *,
        rate: float,
        units: str = "mm",
        model: Any = DEFAULTS.model,
        cutoff: float | None = None,
        max_gap: float | None = None,
        rest_speed: float | None = None,
        min_distance: float | None = None,
        rule: str = PAPER.rule,
        min_overlap: float | None = None,
        placement: str = DEFAULTS.online_placement,
        history: float = DEFAULTS.online_history,
        t0: float = 0.0,
        kind: str | None = None,
        calibration: float = DEFAULTS.online_calibration,
        prediction: str = DEFAULTS.online_prediction,
        direction: str = DEFAULTS.online_prediction_direction,
        shape_prior: float = DEFAULTS.online_shape_prior,
        shape_memory: float = DEFAULTS.online_shape_memory,
        landing: str = DEFAULTS.online_landing,
        landing_angle: float = DEFAULTS.online_landing_angle,
        landing_ratio: float = DEFAULTS.online_landing_ratio,
        landing_memory: int = DEFAULTS.online_landing_memory,
        sites: Mapping[str, Any] | None = None,
        site_wins: Mapping[str, Sequence[bool]] | None = None,
        attrs: dict[str, Any] | None = None,
        absent: Sequence[str] = (),
    ) -> None:
        defaults = online_defaults()
        self.markers = [str(m) for m in markers]
        if not self.markers or len(set(self.markers)) != len(self.markers):
            raise KinelabError("the stream needs at least one channel label, all different")
        self.rate = positive(rate, "rate", "Hz")
        if units not in _METRES:
            raise KinelabError(f"units must be 'mm' or 'm', got {units!r}")
        self.units = units
        self._factor = _METRES[units]
        self.cutoff = positive(defaults["cutoff"] if cutoff is None else cutoff, "cutoff", "Hz")
        if not self.cutoff < self.rate / 2:
            raise KinelabError(
                f"cutoff must be below the Nyquist frequency {self.rate / 2:g} Hz, "
                f"got {self.cutoff!r}"
            )
        self.max_gap = non_negative(defaults["max_gap"] if max_gap is None else max_gap, "max_gap")
        self.rest_speed = non_negative(
            defaults["rest_speed"] if rest_speed is None else rest_speed, "rest_speed"
        )
        self.min_distance = non_negative(
            defaults["min_distance"] if min_distance is None else min_distance, "min_distance"
        )
        if rule not in ("paper", "none"):
            raise KinelabError(f"online pruning supports rule 'paper' or 'none', got {rule!r}")
        self.rule = rule
        self.min_overlap = non_negative(
            defaults["min_overlap"] if min_overlap is None else min_overlap, "min_overlap"
        )

        if placement not in _PLACEMENTS:
            raise KinelabError(
                f"placement must be one of {', '.join(_PLACEMENTS)}, got {placement!r}"
            )
        self.placement = placement
        self.calibration = positive(calibration, "calibration", "s")
        if prediction not in _PREDICTIONS:
            raise KinelabError(
                f"prediction must be one of {', '.join(_PREDICTIONS)}, got {prediction!r}"
            )
        self.prediction = prediction
        if direction not in _DIRECTIONS:
            raise KinelabError(
                f"direction must be one of {', '.join(_DIRECTIONS)}, got {direction!r}"
            )
        self.direction = direction
        self.shape_prior = positive(shape_prior, "shape_prior", "bells")
        if (
            isinstance(shape_memory, bool)
            or not isinstance(shape_memory, int | np.integer)
            or shape_memory < 1
        ):
            raise KinelabError(f"shape_memory must be an integer >= 1 bell, got {shape_memory!r}")
        self.shape_memory = int(shape_memory)
        if landing not in _LANDINGS:
            raise KinelabError(f"landing must be one of {', '.join(_LANDINGS)}, got {landing!r}")
        self.landing = landing
        self.landing_angle = positive(landing_angle, "landing_angle", "degrees")
        if not self.landing_angle < 180.0:
            raise KinelabError(f"landing_angle must be below 180 degrees, got {landing_angle!r}")
        self.landing_ratio = positive(landing_ratio, "landing_ratio", "")
        if not self.landing_ratio > 1.0:
            raise KinelabError(f"landing_ratio must be above 1, got {landing_ratio!r}")
        if (
            isinstance(landing_memory, bool)
            or not isinstance(landing_memory, int | np.integer)
            or landing_memory < 1
        ):
            raise KinelabError(
                f"landing_memory must be an integer >= 1 end, got {landing_memory!r}"
            )
        self.landing_memory = int(landing_memory)
        attrs = {k: v for k, v in (attrs or {}).items() if k in ("kind", "format", "joint_model")}
        if kind is not None:
            attrs["kind"] = kind
        self._model, self.joints, self.joint_model = self._resolve_model(
            model, attrs, [str(m) for m in absent]
        )
        self._sos = butter2(self.cutoff, self.rate)  # scipy.signal's, without its import
        gd = _group_delay(self._sos, min(0.5, self.cutoff / 10), self.rate)
        self.delay = float((gd + 0.5) / self.rate)
        self._sos_rows = [tuple(float(v) for v in row) for row in self._sos]
        self._zi0 = _steady_state(self._sos)  # (sections, 2): steady state for a unit input
        self._block_filter = _BlockFilter(self._sos)
        self._warm = max(3, math.ceil(0.5 * self.rate / self.cutoff))
        self._max_missing = int(math.floor(self.max_gap * self.rate + 1e-9))
        self._dt = 1.0 / self.rate
        self._t_first = float(t0)

        J = len(self.joints)
        self._H = max(16, int(round(float(history) * self.rate)))
        H = self._H
        self._frame = 0  # frames pushed
        self._zi = np.zeros((self._sos.shape[0], 2, J, 3))
        self._last_y = np.full((J, 3), np.nan)  # last filtered position
        self._last_raw = np.full((J, 3), np.nan)  # last valid raw position (bridging)
        self._gap = np.zeros(J, dtype=np.int64)  # missing frames pending
        self._gap_t = np.zeros(J)  # time of the first pending missing frame
        self._run = np.zeros(J, dtype=np.int64)  # samples in the current run (0: none)
        # the sample count at which the current run began: the buffers' samples before it
        # (a run ended by a long gap) are never read again
        self._run_n0 = np.zeros(J, dtype=np.int64)
        self._n = np.zeros(J, dtype=np.int64)  # samples fed (ring position)
        self._cum = np.zeros(J)
        self._last_s = np.full(J, np.nan)
        self._last_t = np.full(J, np.nan)
        self._hist_t = np.full((H, J), np.nan)
        self._hist_s = np.full((H, J), np.nan)
        self._hist_c = np.full((H, J), np.nan)
        self._hist_p = np.full((H, J, 3), np.nan)
        self._bells: dict[int, _Bell] = {}
        # placement="flank": bells at rest whose end waits for the speed floor after the
        # rest crossing (joint -> (bell, crossing time s, last speed m/s))
        self._tails: dict[int, tuple[_Bell, float, float]] = {}
        self._table: _Profiles | None = None
        self._pending: list[dict[str, Any]] = []  # end events waiting for their time
        self._last_end = np.full(J, -np.inf)
        # the learnt shape per joint: the last ``shape_memory`` completed bells' ratios
        # (deceleration / acceleration time, end / peak distance) and acceleration times
        # (s, the time ratio's weight); NaN: no bell yet in that slot
        self._shape = np.full((J, self.shape_memory, 3), np.nan)
        self._shape_n = np.zeros(J, dtype=np.int64)
        # the landing sites per joint: its positions at the last ``landing_memory`` ends
        # (m; NaN: no end yet in that slot), learnt from the stream or given as ``sites``
        self._sites = np.full((J, self.landing_memory, 3), np.nan)
        self._sites_n = np.zeros(J, dtype=np.int64)
        # landing="auto": whether the site beat the kinematic point, last bells that had both
        self._trust = np.zeros((J, _TRUST_MEMORY), dtype=bool)
        self._trust_n = np.zeros(J, dtype=np.int64)
        if sites is not None:
            self._seed_sites(sites)
        if site_wins is not None:
            self._seed_wins(site_wins)
        self._attention: tuple[str, ...] = ()
        self._attention_state: tuple[Any, ...] = ((), ())
        self._now = self._t_first - self._dt
        self.last_joints = np.empty((0, J, 3))
        self.params = {
            "rate": self.rate,
            "units": self.units,
            "joint_model": self.joint_model,
            "cutoff": self.cutoff,
            "max_gap": self.max_gap,
            "rest_speed": self.rest_speed,
            "min_distance": self.min_distance,
            "rule": self.rule,
            "rule_params": {"min_overlap": self.min_overlap} if rule == "paper" else {},
            "placement": self.placement,
            "calibration": self.calibration,
            "prediction": self.prediction,
            "direction": self.direction,
            "heading_window": _HEADING,
            "shape_prior": self.shape_prior,
            "shape_memory": self.shape_memory,
            "landing": self.landing,
            "landing_angle": self.landing_angle,
            "landing_ratio": self.landing_ratio,
            "landing_memory": self.landing_memory,
            "delay": self.delay,
            "filter": "causal Butterworth order 2 (sosfilt), backward difference",
        }

    # ------------------------------------------------------------------ construction
    @classmethod
    def for_dataset(cls, ds: Any, /, **settings: Any) -> OnlineSegmenter:
        """A segmenter for frames like those of a position dataset (labels, rate, units).

        Parameters
        ----------
        ds : xarray.Dataset
            A position dataset: its labels, rate, units and attrs, and (in memory) which
            channels hold no sample at all (``absent``), so that ``model="auto"`` chooses
            the joints :func:`kinelab.joint_centres` would. No frame is pushed.
        **settings
            Keyword arguments of :class:`OnlineSegmenter`.

        Returns
        -------
        OnlineSegmenter
        """
        from kinelab.model.contracts import validate_positions

        validate_positions(ds)
        settings.setdefault("units", str(ds.attrs["units"]))
        settings.setdefault("attrs", dict(ds.attrs))
        position = ds["position"]
        if isinstance(position.data, np.ndarray):  # the file's empty channels (as offline)
            empty = ~np.isfinite(position.values).any(axis=(0, 2))
            labels = [str(m) for m in ds["marker"].values]
            settings.setdefault("absent", [m for m, e in zip(labels, empty, strict=True) if e])
        settings.setdefault("t0", float(ds["time"].values[0]) if ds.sizes["time"] else 0.0)
        return cls([str(m) for m in ds["marker"].values], rate=float(ds.attrs["rate"]), **settings)

    def _resolve_model(
        self, model: Any, attrs: dict[str, Any], absent: Sequence[str]
    ) -> tuple[Any, list[str], str]:
        """The joint model compiled once for the stream's labels (:func:`joint_plan`)."""
        if isinstance(model, str) and model == _FRAMEWISE:
            return None, list(self.markers), _FRAMEWISE
        from kinelab.joint_centres.plan import joint_plan

        limit = max(1, int(round(self.calibration * self.rate)))
        plan = joint_plan(
            self.markers,
            model=model,
            units=self.units,
            attrs=attrs,
            absent=absent,
            calibration=limit,
        )
        if plan.joint_model == _FRAMEWISE:
            return None, list(plan.joints), _FRAMEWISE
        return plan, list(plan.joints), plan.joint_model

    def _joint_frames(self, frames: np.ndarray) -> np.ndarray:
        """Joint positions in metres (n, J, 3) from marker frames in the stream's units."""
        plan = self._model
        if plan is None:
            return frames * self._factor
        if plan.calibrating:  # the trial constants from the frames seen so far (causal)
            plan.calibrate(frames)
        out = plan(frames)
        out *= self._factor
        return out

    # ------------------------------------------------------------------ public
    @property
    def attention(self) -> list[str]:
        """Joints holding attention now (after online pruning), sorted."""
        return list(self._attention)

    @property
    def time(self) -> float:
        """Time of the last frame pushed, s (``t0 - 1 / rate`` before the first)."""
        return self._now

    def push(self, frames: Any, /) -> list[dict[str, Any]]:
        """Feed consecutive frames; return the events they make known.

        Parameters
        ----------
        frames : array_like, shape (n, n_markers, 3) or (n_markers, 3)
            Positions in the stream's units, the channels in the order of ``markers``;
            NaN for a missing marker. A dropped frame is a frame of NaN.

        Returns
        -------
        list of dict
            The events, in the order emitted (see the class Notes for their keys).

        Raises
        ------
        kinelab.KinelabError
            If the frames do not match the stream's channels (shape) or hold ±inf.
        """
        x = np.asarray(frames, dtype=np.float64)
        if x.ndim == 2:
            x = x[None]
        if x.ndim != 3 or x.shape[1:] != (len(self.markers), 3):
            raise KinelabError(
                f"frames of shape {np.shape(frames)} do not match the stream's "
                f"{len(self.markers)} channels: expected (n_frames, {len(self.markers)}, 3)"
            )
        if np.isinf(x).any():
            raise KinelabError("frames hold ±inf values (use NaN for a missing marker)")
        if not x.shape[0]:
            return []
        self.last_joints = self._joint_frames(x)
        return self._feed(self.last_joints)

    def _feed(self, p: np.ndarray) -> list[dict[str, Any]]:
        """Push joint positions (n, J, 3 metres); the events they make known."""
        events: list[dict[str, Any]] = []
        step = max(1, self._H // 4)  # the ring must still hold a block's past when it is read
        for k in range(0, p.shape[0], step):
            self._push(p[k : k + step], events)
        self._update_attention(events)
        return events

    def _recording_joints(self, x: np.ndarray, chunk: int) -> np.ndarray:
        """The joint positions :meth:`push` would compute for ``x`` pushed ``chunk`` at a time.

        While the trial constants are measured they depend on the chunks (each chunk
        calibrates, then is computed); once they are fixed, every frame's joints depend on
        that frame alone, so the rest is computed in a few large blocks.
        """
        plan = self._model
        if plan is None:
            return x * self._factor
        out = np.empty((x.shape[0], len(self.joints), 3))
        k = 0
        while k < x.shape[0] and plan.calibrating:
            out[k : k + chunk] = self._joint_frames(x[k : k + chunk])
            k += chunk
        for b in range(k, x.shape[0], 4096):
            out[b : b + 4096] = self._joint_frames(x[b : b + 4096])
        return out

    def _push(self, p: np.ndarray, events: list[dict[str, Any]]) -> None:
        n = p.shape[0]
        times = self._t_first + (self._frame + np.arange(n)) * self._dt
        self._frame += n
        valid = np.isfinite(p).all(axis=2)  # (n, J)
        regular = valid.all(axis=0) & (self._gap == 0)
        cols = np.flatnonzero(regular)
        if cols.size:
            self._advance(cols, p[:, cols, :], times, events)
        for j in np.flatnonzero(~regular):
            self._advance_gappy(int(j), p[:, j, :], valid[:, j], times, events)
        self._now = float(times[-1])
        self._release(events)
        events.sort(key=lambda e: e["emitted_at"])  # stable: same frame, order of discovery

    def close(self) -> list[dict[str, Any]]:
        """End of the stream: end every open bell at its joint's last sample; return events.

        Returns
        -------
        list of dict
            The remaining events (pending ends, ``kind="edge"`` ends).
        """
        events: list[dict[str, Any]] = []
        for j in sorted(set(self._bells) | set(self._tails)):
            self._end_run(j, events)
        for ev in self._pending:
            ev["time"] = min(ev["time"], self._now)
            ev["emitted_at"] = max(self._now, ev["time"])
            events.append(ev)
        self._pending = []
        self._update_attention(events)
        return events

    # ------------------------------------------------------------------ gaps
    def _advance_gappy(
        self,
        j: int,
        p: np.ndarray,
        valid: np.ndarray,
        times: np.ndarray,
        events: list[dict[str, Any]],
    ) -> None:
        """One joint whose chunk has missing frames (or that is inside a gap)."""
        starts, stops = valid_runs(valid)
        i = 0
        for a, b in zip(starts.tolist(), stops.tolist(), strict=True):
            missing = self._gap[j] + (a - i)  # frames missing before this run
            if missing:
                bridged = self._run[j] > 0 and missing <= self._max_missing
                if bridged:
                    prev = self._last_raw[j]
                    w = np.arange(1, missing + 1) / (missing + 1)
                    fill = prev[None, :] * (1 - w[:, None]) + p[a][None, :] * w[:, None]
                    t_fill = times[a] - (missing - np.arange(missing)) * self._dt
                    self._advance(np.array([j]), fill[:, None, :], t_fill, events)
                else:
                    self._end_run(j, events)
            self._gap[j] = 0
            self._advance(np.array([j]), p[a:b, None, :], times[a:b], events)
            i = b
        tail = p.shape[0] - i
        if tail:
            self._gap[j] += tail
            if self._gap[j] > self._max_missing and self._run[j] > 0:
                self._end_run(j, events)

    def _end_run(self, j: int, events: list[dict[str, Any]]) -> None:
        """A run of joint ``j`` ends (long gap or end of stream): close its bell at an edge."""
        if j in self._tails:  # the floor is the run's last sample
            self._finish_tail(j, int(self._n[j]) - 1, float(self._last_t[j]), events)
        bell = self._bells.pop(j, None)
        t_last = float(self._last_t[j])
        if bell is not None and (bell.started or bell.confirmed):
            if not bell.peaked and bell.max_n > bell.start_n:
                self._peak(j, bell, events, int(self._n[j]) - 1, t_last)
            if not bell.started:  # no peak to read the flank to
                self._start(j, bell, int(self._n[j]) - 1, t_last, events)
            self._emit_end(j, bell, t_last, t_last, "edge", events)
        self._run[j] = 0
        self._last_s[j] = np.nan

    # ------------------------------------------------------------------ the core
    def _advance(
        self, cols: np.ndarray, pos: np.ndarray, times: np.ndarray, events: list[dict[str, Any]]
    ) -> None:
        """Feed ``pos`` (n, k, 3 metres, NaN-free) of joints ``cols`` at ``times``."""
        n = pos.shape[0]
        fresh = self._run[cols] == 0
        if fresh.any():
            f = cols[fresh]
            self._zi[:, :, f] = self._zi0[:, :, None, None] * pos[0, fresh][None, None]
            self._run_n0[f] = self._n[f]
            self._last_y[f] = pos[0, fresh]
            self._last_s[f] = np.nan
        if n <= _SHORT:
            y = self._biquads(pos, cols)
        else:
            zi = self._zi[0]  # (2, J, 3), a view of the one section's states
            y, zf = self._block_filter(pos, zi[:, cols])
            zi[:, cols] = zf
        prev = self._last_y[cols]
        vel = np.empty_like(y)
        vel[0] = y[0] - prev
        vel[1:] = y[1:] - y[:-1]
        s = np.sqrt(np.einsum("nka,nka->nk", vel, vel)) * self.rate
        run_index = self._run[cols][None, :] + np.arange(n)[:, None]
        s[run_index < self._warm] = np.nan
        self._last_y[cols] = y[-1]
        self._last_raw[cols] = pos[-1]
        self._run[cols] += n

        s_prev = np.concatenate((self._last_s[cols][None, :], s[:-1]), axis=0)
        step = 0.5 * (s_prev + s) * self._dt
        step[~np.isfinite(step)] = 0.0
        cum = self._cum[cols][None, :] + np.cumsum(step, axis=0)
        self._cum[cols] = cum[-1]
        self._last_s[cols] = s[-1]
        self._last_t[cols] = times[-1]

        base = self._n[cols]
        ring = (base[None, :] + np.arange(n)[:, None]) % self._H
        cc = np.broadcast_to(cols[None, :], ring.shape)
        self._hist_t[ring, cc] = times[:, None]
        self._hist_s[ring, cc] = s
        self._hist_c[ring, cc] = cum
        self._hist_p[ring, cc] = pos
        self._n[cols] += n

        moving = (s >= self.rest_speed).any(axis=0)
        todo = set(np.flatnonzero(moving).tolist())
        if self._bells or self._tails:
            pos_of = {j: k for k, j in enumerate(cols.tolist())}
            todo.update(pos_of[j] for j in self._bells if j in pos_of)
            todo.update(pos_of[j] for j in self._tails if j in pos_of)
        for k in sorted(todo):
            j = int(cols[k])
            if n == 1 and self._scan1(j, float(s[0, k]), float(cum[0, k])):
                continue
            self._scan(j, int(base[k]), times, s[:, k], cum[:, k], events)

    def _biquads(self, pos: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """The causal filter over a short block, sample by sample, vectorised over joints.

        The recurrence of ``scipy.signal.sosfilt`` (transposed direct form II); cheaper
        than its call for a few samples.
        """
        zi = self._zi[:, :, cols]  # (sections, 2, k, 3), a copy
        y = np.empty_like(pos)
        for i in range(pos.shape[0]):
            v = pos[i]
            for q, (b0, b1, b2, _, a1, a2) in enumerate(self._sos_rows):
                out = b0 * v + zi[q, 0]
                zi[q, 0] = b1 * v - a1 * out + zi[q, 1]
                zi[q, 1] = b2 * v - a2 * out
                v = out
            y[i] = v
        self._zi[:, :, cols] = zi
        return y

    def _tail(
        self, j: int, n0: int, i: int, t: np.ndarray, s: np.ndarray, events: list[dict[str, Any]]
    ) -> int:
        """Follow an end at rest to its speed floor (placement="flank"); the next index.

        The floor is the last sample before the speed stops falling (or is unknown) after
        the rest crossing, as :func:`kinelab.extrema.place_at_floor` finds it offline; the
        end is then read off the falling flank above it (:meth:`_falling_end`) and emitted.
        """
        bell, crossing, last = self._tails[j]
        prev = np.concatenate(([last], s[i:-1])) if s.size > i else np.empty(0)
        stop = _first(~(s[i:] < prev))  # stops falling (or NaN)
        if stop < 0:
            self._tails[j] = (bell, crossing, float(s[-1]))
            return s.size
        k = i + stop - 1  # the floor's index in the block (-1: the block before)
        self._finish_tail(j, n0 + k, float(t[i + stop]), events)
        return i + stop

    def _finish_tail(self, j: int, n_floor: int, now: float, events: list[dict[str, Any]]) -> None:
        """Emit the end of joint ``j``'s bell at rest, its speed floor at sample ``n_floor``."""
        bell, crossing, _ = self._tails.pop(j)
        (t_floor, v_floor) = (w[0] for w in self._window(j, n_floor, n_floor, "ts"))
        floor_time = float(t_floor) - self.delay
        base = float(v_floor) if np.isfinite(v_floor) else 0.0
        flank = self._falling_end(j, bell, n_floor, base=base)
        end = min(max(flank, crossing), floor_time) if np.isfinite(flank) else crossing
        self._emit_end(j, bell, end, now, "rest", events)

    def _scan1(self, j: int, v: float, c: float) -> bool:
        """One sample of joint ``j`` when nothing changes state; False to take the full path."""
        bell = self._bells.get(j)
        if bell is None or v != v:  # a new bell, or warm-up (NaN)
            return bell is not None
        if v < self.rest_speed:
            return False
        if not (bell.started or bell.confirmed) and c - bell.cum0 >= self.min_distance:
            return False
        if bell.phase == _RISE:
            if v < bell.max_s - self._h(bell.max_s):
                return False
            if v > bell.max_s:
                n = int(self._n[j]) - 1
                bell.max_s, bell.max_n, bell.max_t, bell.max_cum = v, n, float(self._last_t[j]), c
            return True
        ch = bell.child
        if ch is None:
            if v > bell.min_s + self._rise(bell.max_s):
                return False
            if v < bell.min_s:
                n = int(self._n[j]) - 1
                bell.min_s, bell.min_n, bell.min_t, bell.min_cum = v, n, float(self._last_t[j]), c
            return True
        if v < ch.max_s - self._h(ch.max_s) or c - ch.cum0 >= self.min_distance:
            return False
        if v > ch.max_s:
            n = int(self._n[j]) - 1
            ch.max_s, ch.max_n, ch.max_t, ch.max_cum = v, n, float(self._last_t[j]), c
        return True

    def _h(self, peak: float) -> float:
        return max(_DROP_ABS, _DROP_REL * peak)

    def _rise(self, peak: float) -> float:
        return max(_RISE_ABS, _RISE_REL * peak)

    def _scan(
        self,
        j: int,
        n0: int,
        t: np.ndarray,
        s: np.ndarray,
        c: np.ndarray,
        events: list[dict[str, Any]],
    ) -> None:
        """The state machine of joint ``j`` over one block (a loop over state changes)."""
        rest, md = self.rest_speed, self.min_distance
        n = s.size
        i = 0
        is_rest = s < rest  # NaN (warm-up): neither rest nor moving
        is_move = s >= rest
        guard = 0
        while i < n:
            guard += 1
            if guard > 8 * n + 16:  # pragma: no cover - the loop advances at every turn
                raise RuntimeError("online state machine did not advance")
            if j in self._tails:  # an end at rest waiting for the speed floor
                i = self._tail(j, n0, i, t, s, events)
                if i >= n:
                    return
            bell = self._bells.get(j)
            if bell is None:
                k = _first(is_move[i:])
                if k < 0:
                    return
                u = i + k
                before = s[u - 1] if u > 0 else self._hist_s[(n0 - 1) % self._H, j]
                if n0 + u - 1 < 0 or not np.isfinite(before):
                    kind, sn, st, c0 = "edge", n0 + u, t[u], c[u]
                else:
                    kind, sn, st = "rest", n0 + u - 1, (t[u - 1] if u > 0 else t[u] - self._dt)
                    c0 = c[u - 1] if u > 0 else self._hist_c[(n0 - 1) % self._H, j]
                bell = _Bell(sn, float(st), kind, float(c0))
                bell.max_s, bell.max_n, bell.max_t, bell.max_cum = float(s[u]), n0 + u, t[u], c[u]
                self._bells[j] = bell
                i = u + 1
                continue

            seg = s[i:]
            down = _first(is_rest[i:])
            conf = -1 if bell.started or bell.confirmed else _first(c[i:] - bell.cum0 >= md)
            if bell.phase == _RISE:
                runmax = np.maximum.accumulate(np.concatenate(([bell.max_s], seg)))[:-1]
                drop = _first(seg < runmax - np.maximum(_DROP_ABS, _DROP_REL * runmax))
                cand = [(x, tag) for x, tag in ((down, "down"), (conf, "conf"), (drop, "drop"))]
            else:
                runmin = np.minimum.accumulate(np.concatenate(([bell.min_s], seg)))[:-1]
                child = bell.child
                if child is None:
                    rise = _first(seg > runmin + self._rise(bell.max_s))
                    cand = [(down, "down"), (conf, "conf"), (rise, "rise")]
                else:
                    cmax = np.maximum.accumulate(np.concatenate(([child.max_s], seg)))[:-1]
                    cdrop = _first(seg < cmax - np.maximum(_DROP_ABS, _DROP_REL * cmax))
                    cconf = _first(c[i:] - child.cum0 >= md)
                    cand = [(down, "down"), (conf, "conf"), (cdrop, "cdrop"), (cconf, "cconf")]
            cand = [(x, tag) for x, tag in cand if x >= 0]
            if not cand:
                self._track(bell, n0, i, n, t, s, c)
                return
            k, tag = min(cand, key=lambda e: e[0])
            e = i + k
            self._track(bell, n0, i, e, t, s, c)
            now = float(t[e])
            if tag == "down":
                self._bells.pop(j)
                if bell.started or bell.confirmed:
                    if not bell.peaked:
                        self._peak(j, bell, events, n0 + e, now)
                    crossing = now - self.delay
                    end = crossing
                    if self.placement == "onset" and np.isfinite(bell.fit_end):
                        end = min(max(bell.fit_end, crossing), crossing + _END_REACH)
                    # the shape is learnt from the end read off the falling flank, not from
                    # the placed end (which the symmetric fit places)
                    flank = self._falling_end(j, bell, n0 + e)
                    seen = min(max(flank, crossing), crossing + _END_REACH)
                    if self.placement == "flank":  # the end waits for the speed floor
                        self._tails[j] = (bell, crossing, float(s[e - 1]) if e else math.inf)
                    else:
                        self._emit_end(j, bell, end, now, "rest", events, observed=seen)
                i = e
            elif tag == "conf":
                if self.placement == "flank" and bell.start_kind == "rest" and not bell.peaked:
                    bell.confirmed = True  # the start is read off the flank at the peak
                else:
                    self._start(j, bell, n0 + e, now, events)
                i = e + 1
            elif tag == "drop":
                if now < bell.retry_t:  # the last fit put the peak later: not yet
                    bell.max_s, bell.max_n, bell.max_t = float(s[e]), n0 + e, now
                    bell.max_cum = float(c[e])
                    i = e + 1
                    continue
                if not self._peak(j, bell, events, n0 + e, now, check=True):
                    # the fit puts the peak still ahead: a wobble on the flank; look again
                    bell.max_s, bell.max_n, bell.max_t = float(s[e]), n0 + e, now
                    bell.max_cum = float(c[e])
                    i = e + 1
                    continue
                bell.phase = _FALL
                bell.min_s, bell.min_n, bell.min_t, bell.min_cum = (
                    float(s[e]),
                    n0 + e,
                    float(t[e]),
                    float(c[e]),
                )
                i = e + 1
            elif tag == "rise":
                # a candidate bell from the current minimum
                ch = _Bell(bell.min_n, bell.min_t, "min", bell.min_cum)
                ch.max_s, ch.max_n, ch.max_t, ch.max_cum = float(s[e]), n0 + e, now, float(c[e])
                bell.child = ch
                i = e + 1
            elif tag == "cconf":
                child = bell.child
                assert child is not None
                if bell.min_cum - bell.max_cum >= md and bell.started:
                    # the minimum is a boundary: end this bell, start the next one there
                    self._bells[j] = child
                    t_min = bell.min_t - self.delay
                    self._emit_end(j, bell, t_min, now, "min", events)
                    self._start(j, child, n0 + e, now, events, at=t_min)
                else:  # too close to the peak before: one bell (dip merged)
                    bell.child = None
                    bell.min_s = math.inf
                i = e + 1
            elif tag == "cdrop":  # next peak seen within min_distance of the dip: merged
                bell.child = None
                bell.min_s = math.inf
                i = e + 1

    def _track(
        self, bell: _Bell, n0: int, a: int, b: int, t: np.ndarray, s: np.ndarray, c: np.ndarray
    ) -> None:
        """Update the running maximum / minimum of an open bell with samples ``a..b``."""
        if b < a:
            return
        seg = s[a : b + 1]
        finite = np.isfinite(seg)
        if not finite.all():  # warm-up samples (NaN): never a maximum or a minimum
            if not finite.any():
                return
            high, low = np.where(finite, seg, -np.inf), np.where(finite, seg, np.inf)
        else:
            high = low = seg
        if bell.phase == _RISE:
            k = int(np.argmax(high))
            if seg[k] > bell.max_s:
                bell.max_s, bell.max_n, bell.max_t = float(seg[k]), n0 + a + k, float(t[a + k])
                bell.max_cum = float(c[a + k])
        else:
            k = int(np.argmin(low))
            if seg[k] < bell.min_s and bell.child is None:
                bell.min_s, bell.min_n, bell.min_t = float(seg[k]), n0 + a + k, float(t[a + k])
                bell.min_cum = float(c[a + k])
            if bell.child is not None:
                ch = bell.child
                k = int(np.argmax(high))
                if seg[k] > ch.max_s:
                    ch.max_s, ch.max_n, ch.max_t = float(seg[k]), n0 + a + k, float(t[a + k])
                    ch.max_cum = float(c[a + k])

    # ------------------------------------------------------------------ history & fits
    def _window(self, j: int, first: int, last: int, which: str = "tscp") -> tuple[np.ndarray, ...]:
        """History of joint ``j`` between sample counts ``first..last``, clipped.

        Clipped to the ring and to the current run: nothing from before a long gap.

        ``which``: the arrays returned, in this order, among ``t`` (times), ``s`` (speed),
        ``c`` (cumulative distance), ``p`` (positions); views when the range does not wrap.
        """
        first = max(first, last - self._H + 1, int(self._run_n0[j]), 0)
        a, b = first % self._H, last % self._H
        index: slice | np.ndarray = slice(a, b + 1)
        if b < a:  # wraps round the ring
            index = np.arange(first, last + 1) % self._H
        rings = {"t": self._hist_t, "s": self._hist_s, "c": self._hist_c, "p": self._hist_p}
        return tuple(rings[w][index, j] for w in which)

    def _falling_end(self, j: int, bell: _Bell, n_rest: int, base: float = 0.0) -> float:
        """The end of ``bell`` read from its falling flank, as offline (s; NaN if none).

        The rule of ``placement="onset"`` of :func:`kinelab.find_extrema`, mirrored and on
        the causal speed: from the peak to the first rest sample ``n_rest``, the times
        where the flank falls through 50 % and 20 % of the peak speed give the duration of
        a minimum-jerk descent, extrapolated to zero speed, minus :attr:`delay`. Offline
        the levels are fractions of the fall to the local speed floor, which is found after
        the crossing; here the floor is taken as zero (on synthetic reaches, a floor at the
        crossing's speed put ends 4-8 % of the descent early). Known at the rest crossing;
        the end the bell's shape is learnt from (:meth:`_learn`).
        """
        t, v = self._window(j, bell.max_n, n_rest, "ts")
        if t.size < 3 or not np.isfinite(v).all() or not v[0] > base:
            return math.nan
        below = np.minimum.accumulate(v)  # the flank made monotonic (noise on the way down)
        found = []
        for level in ONSET_LEVELS:
            target = base + level * (float(v[0]) - base)
            i = int(np.argmax(below <= target))  # below[0] > target >= below[i]
            hi, lo = below[i - 1], below[i]
            frac = (hi - target) / (hi - lo) if hi > lo else 1.0
            found.append(float(t[i - 1]) + frac * self._dt)
        (t1, t2), (tau1, tau2) = found, _TAU
        duration = (t1 - t2) / (tau2 - tau1)
        return t1 + tau1 * duration - self.delay

    def _rising_onset(self, j: int, bell: _Bell) -> float:
        """The onset of ``bell`` read from its rising flank, as offline (s).

        The rule of ``placement="onset"`` of :func:`kinelab.find_extrema` on the causal
        speed, once the peak is known: the floor is the lowest sample going back from the
        last rest sample while the speed keeps falling (not before the joint's last end);
        the times where the flank from the floor to the peak rises through 20 % and 50 %
        of its rise give the duration of a minimum-jerk rise, extrapolated back to zero
        speed (never before the floor), minus :attr:`delay`.
        """
        crossing = bell.start_t - self.delay
        lead = int(round(_LEAD * self.rate))
        t, v = self._window(j, bell.start_n - lead, bell.max_n, "ts")
        k = t.size - 1 - (bell.max_n - bell.start_n)  # the last rest sample in the window
        if k < 0 or t.size - k < 3:
            return crossing
        ok = np.isfinite(v) & (t > self._last_end[j] + self.delay)
        stop = _first(~ok[k::-1])
        low = 0 if stop < 0 else k - stop + 1  # the earliest usable sample
        back = v[low : k + 1][::-1]  # from the crossing back
        rising = np.flatnonzero(np.diff(back) >= 0)  # going back, the speed stops falling
        floor = k - (int(rising[0]) if rising.size else k - low)
        flank = np.maximum.accumulate(v[floor:])
        base = float(flank[0])
        rise = float(flank[-1]) - base
        if not rise > 0 or not np.isfinite(rise):
            return crossing
        found = []
        for level in ONSET_LEVELS:
            target = base + level * rise
            i = max(int(np.argmax(flank >= target)), 1)
            lo, hi = flank[i - 1], flank[i]
            frac = (target - lo) / (hi - lo) if hi > lo else 1.0
            found.append(float(t[floor + i - 1]) + min(max(frac, 0.0), 1.0) * self._dt)
        (t1, t2), (tau1, tau2) = found, _TAU
        onset = t1 - tau1 * (t2 - t1) / (tau2 - tau1)
        return max(onset, float(t[floor])) - self.delay

    def _fit_inputs(
        self, j: int, bell: _Bell, n_now: int
    ) -> tuple[np.ndarray, np.ndarray, tuple[float, float], tuple[float, float]] | None:
        """The samples, onset range and duration range the fit of ``bell`` sees now."""
        lead = int(round(_LEAD * self.rate))
        t, s = self._window(j, bell.start_n - lead, n_now, "ts")
        ok = np.isfinite(s)
        if ok.sum() < 4:
            return None
        first = int(np.argmax(ok))
        t, s = t[first:], np.where(np.isfinite(s[first:]), s[first:], 0.0)
        t_latest = min(bell.start_t + self._dt, float(bell.max_t))
        lo = max(float(t[0]), bell.start_t - _LEAD, float(self._last_end[j]))
        if lo > t_latest:
            lo = t_latest
        span = max(float(bell.max_t) - lo, 4 * self._dt)
        return t, s, (lo, t_latest), (max(2 * self._dt, 0.5 * span), max(4.0 * span, 0.2))

    def _fit(
        self,
        j: int,
        bell: _Bell,
        n_now: int,
        refine: bool = True,
    ) -> tuple[float, float, float, float] | None:
        """The minimum-jerk fit of ``bell`` now (:func:`fit_minimum_jerk`)."""
        inputs = self._fit_inputs(j, bell, n_now)
        if inputs is None:
            return None
        t, s, onsets, durations = inputs
        if self._table is None:  # every fit of the stream reads one table of profiles
            span = self._H * self._dt  # the longest flank a window holds
            self._table = _Profiles(self.rate, self._sos, self._H, (2 * self._dt, 4 * span))
        return self._table.fit(t, s, onsets, durations, refine=refine)

    # ------------------------------------------------------------------ emitting
    def _start(
        self,
        j: int,
        bell: _Bell,
        n_now: int,
        now: float,
        events: list[dict[str, Any]],
        at: float | None = None,
    ) -> None:
        bell.started = True
        if at is not None:
            time = at
        elif bell.start_kind == "edge":
            time = bell.start_t
        elif self.placement == "flank":
            time = self._rising_onset(j, bell)
        else:
            crossing = bell.start_t - self.delay
            time = crossing
            # the onset to a sample is enough here: the coarse stage of the fit
            fit = self._fit(j, bell, n_now, refine=False) if self.placement == "onset" else None
            if fit is not None and np.isfinite(fit[0]):
                time = min(crossing, max(fit[0], crossing - _LEAD))
        time = max(time, float(self._last_end[j]))
        time = min(time, now)
        bell.start_time = time
        events.append(
            {
                "type": "start",
                "joint": self.joints[j],
                "time": float(time),
                "emitted_at": float(now),
                "kind": bell.start_kind,
            }
        )
        if bell.peak_event is not None:
            bell.peak_event["emitted_at"] = float(now)
            events.append(bell.peak_event)
            bell.peak_event = None

    def _peak(
        self,
        j: int,
        bell: _Bell,
        events: list[dict[str, Any]],
        n_now: int,
        now: float,
        check: bool = False,
    ) -> bool:
        t_peak = min(max(bell.max_t - self.delay, bell.start_t), now)
        fit = self._fit(j, bell, n_now)
        if check and fit is not None and fit[0] + 0.5 * fit[1] > now - self.delay:
            # look again a quarter of the way to the fitted peak
            bell.retry_t = now + 0.25 * (fit[0] + 0.5 * fit[1] + self.delay - now)
            return False
        bell.peaked = True
        (p,) = self._window(j, n_now, n_now, "p")
        p_now = p[0]
        r_time, r_dist = self._ratios(j)
        if fit is not None:
            t0, dur, amp, _ = fit
            tw, pw = self._window(j, bell.start_n - int(round(_LEAD * self.rate)), n_now, "tp")
            k = int(np.argmin(np.abs(tw - t0)))
            p0 = pw[k]
            bell.fit_t0, bell.fit_amp, bell.p0 = float(t0), float(amp), p0.copy()
            bell.fit_end = t0 + dur  # the symmetric end: where an end at rest is placed
            # the rising half (t0 .. t0 + D/2, A/2), extended by the learnt shape
            duration = 0.5 * dur * (1.0 + r_time)
            distance = 0.5 * amp * r_dist
            end = t0 + duration
            chord = p_now - p0
            norm = float(np.linalg.norm(chord))
            where = p0 + distance * chord / norm if norm > 0 else p_now
            heading = self._heading(j, n_now) if self.direction == "heading" else None
            if heading is not None:
                where = p_now + max(distance - norm, 0.0) * heading
            landing = "kinematic"
            if self.landing != "kinematic" and self._sites_n[j]:
                ahead = heading if heading is not None else (where - p_now)
                site = self._site(j, p_now, ahead, max(distance - norm, _MIN_REMAINING))
                if site is not None:
                    bell.extra["landing"] = (where.copy(), site)  # compared at the end
                    if self.landing == "sites" or self._trust_sites(j):
                        where, landing = site, "site"
                        # a minimum-jerk deceleration over the way from the peak to it
                        at_peak = self._position_at(j, t_peak, now)
                        rest = float(np.linalg.norm(site - (p_now if at_peak is None else at_peak)))
                        end = max(t_peak + _MJ_PEAK_FACTOR * rest / max(bell.max_s, 1e-9), now)
                        duration = end - t0
                        distance = float(np.linalg.norm(site - p0))
        else:  # pragma: no cover - too few samples for a fit
            end, dur, duration, distance, where = now, math.nan, math.nan, math.nan, p_now
            bell.fit_end = end
            landing = "kinematic"
        bell.fit_duration = dur
        bell.predicted_end = end
        ev = {
            "type": "peak",
            "joint": self.joints[j],
            "time": float(t_peak),
            "emitted_at": float(now),
            "peak_speed": float(bell.max_s),
            "predicted_end": float(max(end, t_peak)),
            "predicted_position": [float(v) for v in where],
            "predicted_distance": float(distance),
            "predicted_duration": float(duration),
            "deceleration_ratio": float(r_time),
            "distance_ratio": float(r_dist),
            "landing": landing,
        }
        if bell.started:
            events.append(ev)
        else:
            bell.peak_event = ev
            if bell.confirmed:  # placement="flank": the flank is known now
                self._start(j, bell, n_now, now, events)
        return True

    def _heading(self, j: int, n_now: int) -> np.ndarray | None:
        """Joint ``j``'s heading now: a unit vector, or None when undefined.

        The least-squares slope of the joint's (raw) positions over the last ``_HEADING``
        s (at least three samples, within the current run), i.e. the direction of its mean
        velocity there.
        """
        back = max(2, int(round(_HEADING * self.rate)))
        (pw,) = self._window(j, n_now - back, n_now, "p")
        if len(pw) < 3 or not np.isfinite(pw).all():
            return None
        w = np.arange(len(pw)) - 0.5 * (len(pw) - 1)
        heading = w @ (pw - pw.mean(axis=0))
        norm = float(np.linalg.norm(heading))
        if not norm > 0:
            return None
        return np.asarray(heading / norm)

    def _site(
        self, j: int, p_now: np.ndarray, ahead: np.ndarray, remaining: float
    ) -> np.ndarray | None:
        """The learnt landing site of joint ``j`` the movement now heads for, if any.

        Among the joint's sites (its positions at its last ``landing_memory`` ends), the
        one ``d = site - p_now`` that lies closest to the kinematic prediction in angle
        and in log distance: ``(a / landing_angle)^2 + (ln(|d| / remaining) /
        ln(landing_ratio))^2`` smallest, ``a`` the angle between ``d`` and ``ahead`` (the
        direction the kinematic landing point lies in), and at most 1 (inside both
        limits); None when no site is.
        """
        norm = float(np.linalg.norm(ahead))
        if not norm > 0 or not remaining > 0:
            return None
        count = min(int(self._sites_n[j]), self.landing_memory)
        d = self._sites[j, :count] - p_now
        r = np.linalg.norm(d, axis=1)
        ok = r > 0
        if not ok.any():
            return None
        d, r = d[ok], r[ok]
        cos = np.clip((d @ ahead) / (r * norm), -1.0, 1.0)
        angle = np.degrees(np.arccos(cos)) / self.landing_angle
        scale = np.log(r / remaining) / math.log(self.landing_ratio)
        cost = angle**2 + scale**2
        k = int(np.argmin(cost))
        if not cost[k] <= 1.0:
            return None
        return np.asarray(self._sites[j, :count][ok][k])

    def _position_at(self, j: int, time: float, now: float) -> np.ndarray | None:
        """Joint ``j``'s raw position at the last frame at or before ``min(time, now)``."""
        last = int(self._n[j]) - 1  # the ring may hold samples past ``now`` (the block)
        tw, pw = self._window(j, last - self._H + 1, last, "tp")
        k = int(np.searchsorted(tw, min(time, now) + 1e-9)) - 1
        if k < 0 or not np.isfinite(pw[k]).all():
            return None
        return np.asarray(pw[k])

    def _learn_site(self, j: int, bell: _Bell, kind: str, here: np.ndarray) -> None:
        """Score a bell's two landing points at its (non-edge) end; keep the end as a site.

        Which of the kinematic point and the site on offer at the peak lay nearer joint
        ``j``'s position at the end (``landing="auto"``'s trust); the position becomes a
        site when the end is at rest. ``here``: that position (m).
        """
        pair = bell.extra.get("landing")
        if pair is not None:  # a site was on offer at the peak: which was nearer?
            kin, site = pair
            won = float(np.linalg.norm(site - here)) < float(np.linalg.norm(kin - here))
            self._trust[j, self._trust_n[j] % _TRUST_MEMORY] = won
            self._trust_n[j] += 1
        if kind in _SITE_ENDS:
            self._sites[j, self._sites_n[j] % self.landing_memory] = here
            self._sites_n[j] += 1

    def _trust_sites(self, j: int) -> bool:
        """Whether ``landing="auto"`` lands joint ``j`` on a site now.

        True when the site was nearer the end in most of the joint's last
        ``_TRUST_MEMORY`` bells that had both (none yet: not trusted).
        """
        n = min(int(self._trust_n[j]), _TRUST_MEMORY)
        return bool(n) and 2 * int(self._trust[j, :n].sum()) > n

    def _seed_sites(self, sites: Mapping[str, Any]) -> None:
        """Start the landing sites from ``sites`` ({joint: (n, 3) positions, m})."""
        for name, points in sites.items():
            j = self._joint_index(name, "sites")
            x = np.asarray(points, dtype=float)
            if x.size and (x.ndim != 2 or x.shape[1] != 3):
                raise KinelabError(
                    f"sites: {name!r} needs (n, 3) positions in m, got shape {x.shape}"
                )
            x = x.reshape(-1, 3)
            x = x[np.isfinite(x).all(axis=1)][-self.landing_memory :]
            self._sites[j, : len(x)] = x
            self._sites_n[j] = len(x)

    def _joint_index(self, name: str, what: str) -> int:
        if name not in self.joints:
            raise KinelabError(
                f"{what}: {name!r} is not a joint of the stream ({', '.join(self.joints)})"
            )
        return self.joints.index(name)

    def _seed_wins(self, wins: Mapping[str, Sequence[bool]]) -> None:
        """Start ``landing="auto"``'s record from ``wins`` ({joint: [bool, ...]})."""
        for name, record in wins.items():
            j = self._joint_index(name, "site_wins")
            flags = [bool(w) for w in record][-_TRUST_MEMORY:]
            self._trust[j, : len(flags)] = flags
            self._trust_n[j] = len(flags)

    @property
    def site_wins(self) -> dict[str, list[bool]]:
        """``landing="auto"``'s record: ``{joint: [bool, ...]}``, oldest first.

        For each of the joint's last (at most 10) ends whose peak had a site on offer:
        whether the site lay nearer the joint's position at the end than the kinematic
        landing point. The site is used while most are True.
        """
        out = {}
        for j, name in enumerate(self.joints):
            n = int(self._trust_n[j])
            if n:
                order = np.arange(max(n - _TRUST_MEMORY, 0), n) % _TRUST_MEMORY
                out[name] = [bool(w) for w in self._trust[j, order]]
        return out

    @property
    def sites(self) -> dict[str, np.ndarray]:
        """The landing sites learnt so far: ``{joint: (n, 3) positions, m}``, oldest first.

        Pass them as ``sites=`` to a new segmenter to start it from what this one learnt
        (a later trial of the same task).
        """
        out = {}
        for j, name in enumerate(self.joints):
            n = int(self._sites_n[j])
            if n:
                order = np.arange(max(n - self.landing_memory, 0), n) % self.landing_memory
                out[name] = self._sites[j, order].copy()
        return out

    def _emit_end(
        self,
        j: int,
        bell: _Bell,
        time: float,
        now: float,
        kind: str,
        events: list[dict[str, Any]],
        observed: float | None = None,
    ) -> None:
        time = max(float(time), bell.start_time)
        self._last_end[j] = time
        if kind != "edge":  # an edge is not the movement's end: nothing learnt
            seen = time if observed is None or not np.isfinite(observed) else observed
            seen = max(seen, bell.start_time)
            here = self._position_at(j, seen, now)  # the joint's position at the end
            if here is not None:
                self._learn(j, bell, seen, here)
                if self.landing != "kinematic":
                    self._learn_site(j, bell, kind, here)
        ev = {
            "type": "end",
            "joint": self.joints[j],
            "time": float(time),
            "emitted_at": float(now),
            "kind": kind,
            "start": float(bell.start_time),
        }
        if time > now:
            self._pending.append(ev)
        else:
            events.append(ev)

    def _ratios(self, j: int) -> tuple[float, float]:
        """The shape joint ``j``'s next prediction uses (see the class Notes).

        (deceleration / acceleration time, end / peak distance): the minimum-jerk (1, 2)
        shrunk toward the bells learnt.
        """
        if self.prediction != "adaptive" or not self._shape_n[j]:
            return _MJ_TIME, _MJ_DISTANCE
        seen = self._shape[j, : min(int(self._shape_n[j]), self.shape_memory)]
        half = seen[:, 2] / seen[:, 2].mean()  # each bell's weight: its time, relative
        ones = np.ones(len(seen))
        return (
            _shrunk_median(seen[:, 0], half, _MJ_TIME, self.shape_prior),
            _shrunk_median(seen[:, 1], ones, _MJ_DISTANCE, self.shape_prior),
        )

    def _learn(self, j: int, bell: _Bell, time: float, here: np.ndarray) -> None:
        """Learn joint ``j``'s shape from a completed bell (ended at ``time``, s, at ``here``).

        The bell's fitted onset ``t0``, duration ``D`` and distance ``A`` (the rising half:
        ``t0 .. t0 + D / 2`` and ``A / 2``) against its end: the ratio of the time from the
        peak to the end to ``D / 2``, and of the straight distance from the onset position
        to the position at the end (the last frame at or before it) to ``A / 2``.
        """
        if bell.p0 is None or not (bell.fit_duration > 0 and bell.fit_amp > 0):
            return
        half = 0.5 * bell.fit_duration
        t_peak = bell.fit_t0 + half
        r_time = (time - t_peak) / half
        r_dist = float(np.linalg.norm(here - bell.p0)) / (0.5 * bell.fit_amp)
        if not (np.isfinite(r_time) and np.isfinite(r_dist)):
            return
        r_time = min(max(r_time, _TIME_RATIOS[0]), _TIME_RATIOS[1])
        r_dist = min(max(r_dist, _DISTANCE_RATIOS[0]), _DISTANCE_RATIOS[1])
        self._shape[j, self._shape_n[j] % self.shape_memory] = (r_time, r_dist, half)
        self._shape_n[j] += 1

    @property
    def shape(self) -> dict[str, dict[str, float]]:
        """The bell shape each joint's next prediction uses (see the class Notes).

        Returns
        -------
        dict
            ``{joint: {"deceleration_ratio": ..., "distance_ratio": ..., "bells": ...}}``:
            time from the peak to the end over time from the onset to the peak, distance
            from the onset to the end over distance to the peak, and the (forgetting)
            number of completed bells learnt from (at most ``shape_memory``).

        Examples
        --------
        >>> from kinelab.synthetic.reaches import Reach, reach_positions
        >>> ds = reach_positions([Reach(0.5, 0.6, (0.2, 0.0, 0.0))], rate=100.0)
        >>> seg, _ = stream_dataset(ds, chunk=25)
        >>> {k: round(v, 2) for k, v in seg.shape["RHand"].items()}
        {'deceleration_ratio': 1.0, 'distance_ratio': 2.0, 'bells': 1.0}
        """
        out = {}
        for j, name in enumerate(self.joints):
            r_time, r_dist = self._ratios(j)
            out[name] = {
                "deceleration_ratio": r_time,
                "distance_ratio": r_dist,
                "bells": float(min(int(self._shape_n[j]), self.shape_memory)),
            }
        return out

    def _release(self, events: list[dict[str, Any]]) -> None:
        if not self._pending:
            return
        keep = []
        for ev in self._pending:
            if ev["time"] <= self._now:
                # known at the first frame at or after its time
                k = math.ceil((ev["time"] - self._t_first) * self.rate - 1e-9)
                ev["emitted_at"] = float(min(self._now, self._t_first + k * self._dt))
                events.append(ev)
            else:
                keep.append(ev)
        self._pending = keep

    def _update_attention(self, events: list[dict[str, Any]]) -> None:
        open_bells = {j: b for j, b in self._bells.items() if b.started}
        dependent: dict[str, str] = {}
        if self.rule == "paper" and len(open_bells) > 1:
            now = self._now
            items = list(open_bells.items())
            travelled: dict[tuple[int, int], float] = {}
            since: dict[tuple[int, float], float] = {}  # each (joint, time) once per frame

            def travel(j: int, t: float) -> float:
                if (j, t) not in since:
                    since[j, t] = self._since(j, t)
                return since[j, t]

            for a in range(len(items)):
                for b in range(a + 1, len(items)):
                    (ja, ba), (jb, bb) = items[a], items[b]
                    t_ov = max(ba.start_time, bb.start_time)
                    ea = ba.predicted_end if np.isfinite(ba.predicted_end) else now
                    eb = bb.predicted_end if np.isfinite(bb.predicted_end) else now
                    overlap = min(ea, eb) - t_ov
                    shorter = min(ea - ba.start_time, eb - bb.start_time)
                    if overlap <= 0 or overlap < self.min_overlap * shorter:
                        continue
                    da = travel(ja, t_ov)
                    db = travel(jb, t_ov)
                    travelled[(ja, jb)] = da - db
            lost: dict[int, tuple[float, int]] = {}
            for (ja, jb), diff in travelled.items():
                if diff == 0:
                    continue
                loser, winner = (jb, ja) if diff > 0 else (ja, jb)
                if loser not in lost or abs(diff) > lost[loser][0]:
                    lost[loser] = (abs(diff), winner)
            dependent = {self.joints[k]: self.joints[w] for k, (_, w) in lost.items()}
        attended = tuple(
            sorted(self.joints[j] for j in open_bells if self.joints[j] not in dependent)
        )
        state = (attended, tuple(sorted(dependent.items())))
        if state != self._attention_state:
            self._attention_state = state
            self._attention = attended
            events.append(
                {
                    "type": "attention",
                    "joint": "",
                    "time": float(self._now - self.delay),
                    "emitted_at": float(self._now),
                    "joints": list(attended),
                    "dependent": dict(sorted(dependent.items())),
                }
            )

    def _since(self, j: int, t: float) -> float:
        """Distance joint ``j`` travelled since time ``t`` (s), m (from its history).

        The ring holds the joint's last ``H - 1`` samples in time order from position
        ``first % H`` on, wrapping once: two binary searches on views of its column find
        ``t`` without copying the history (this runs for every pair of open bells, every
        frame).
        """
        n, H = int(self._n[j]), self._H
        first = max(n - H + 1, 0)
        size = n - first
        if size <= 0:
            return float(self._cum[j])
        target = t + self.delay
        times = self._hist_t[:, j]
        a = first % H
        head = min(size, H - a)
        k = int(times[a : a + head].searchsorted(target))
        if k == head and size > head:
            k += int(times[: size - head].searchsorted(target))
        k = min(max(k, 0), size - 1)
        c0 = self._hist_c[(first + k) % H, j]
        return float(self._cum[j] - (c0 if np.isfinite(c0) else 0.0))


def _shrunk_median(values: np.ndarray, weights: np.ndarray, prior: float, k: float) -> float:
    """Weighted median of ``values`` with ``prior`` as one more value of weight ``k``.

    The median (not the mean) because a bell's ratio is skewed (a bell cut short by the
    next one, a long creep to rest) and the prediction's errors count linearly; the
    prior's weight shrinks the estimate toward it while few bells are known.

    Examples
    --------
    >>> _shrunk_median(np.array([1.5, 1.6, 1.7]), np.ones(3), 1.0, 2.0)
    1.5
    >>> _shrunk_median(np.array([1.5]), np.ones(1), 1.0, 2.0)
    1.0
    """
    v = np.append(values, prior)
    w = np.append(weights, k)
    order = np.argsort(v, kind="stable")
    cum = np.cumsum(w[order])
    return float(v[order][int(np.searchsorted(cum, 0.5 * cum[-1]))])


def _first(mask: np.ndarray) -> int:
    """Index of the first True of a 1-D boolean array, -1 when none."""
    if not mask.size:
        return -1
    k = int(mask.argmax())
    return k if mask[k] else -1


def stream_dataset(
    ds: Any, /, *, chunk: int | None = None, **settings: Any
) -> tuple[OnlineSegmenter, list[dict[str, Any]]]:
    r"""Replay a whole recording through an :class:`OnlineSegmenter`, as fast as it can.

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset (in memory).
    chunk : int, optional
        Frames pushed at a time; default :attr:`kinelab.settings.Settings.replay_chunk`
        seconds of frames (1 s: the per-push costs are paid once a second). Event
        ``time``\\ s do not depend on it; ``emitted_at`` is the time of the last frame of
        the chunk that made the event known (1 frame: as live).
    **settings
        Keyword arguments of :class:`OnlineSegmenter`.

    Returns
    -------
    segmenter, events : OnlineSegmenter, list of dict
        The segmenter (closed) and every event, in the order emitted.

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 0.6, (0.2, 0.0, 0.0))], rate=100.0)
    >>> seg, events = stream_dataset(ds, chunk=25)
    >>> [e["type"] for e in events]
    ['start', 'attention', 'peak', 'end', 'attention']
    >>> all(e["emitted_at"] >= e["time"] for e in events)
    True
    """
    if chunk is not None and (
        isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1
    ):
        raise KinelabError(f"chunk must be an integer >= 1 frame, got {chunk!r}")
    seg = OnlineSegmenter.for_dataset(ds, **settings)
    if chunk is None:
        chunk = max(1, int(round(DEFAULTS.replay_chunk * seg.rate)))
    chunk = int(chunk)
    joints = seg._recording_joints(np.asarray(ds["position"].values, dtype=np.float64), chunk)
    events: list[dict[str, Any]] = []
    for k in range(0, joints.shape[0], chunk):  # as seg.push(frames[k : k + chunk])
        events += seg._feed(joints[k : k + chunk])
    events += seg.close()
    return seg, events


#: ``format`` of the files :func:`write_landing` writes.
LANDING_FORMAT = "kinelab-landing-sites"


def write_landing(segmenter: OnlineSegmenter, path: Any, /) -> None:
    """Save what a segmenter learnt about where its joints land, for a later stream.

    A JSON file: ``{"format": "kinelab-landing-sites", "version": 1, "units": "m",
    "joints": {joint: {"sites": [[x, y, z], ...], "site_wins": [bool, ...]}}}``, written
    atomically (an existing file is replaced only by a complete new one).
    :func:`read_landing` reads it back as keyword arguments of :class:`OnlineSegmenter`.

    Parameters
    ----------
    segmenter : OnlineSegmenter
        Its :attr:`~OnlineSegmenter.sites` and :attr:`~OnlineSegmenter.site_wins`.
    path : str or os.PathLike
        The file to write.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 0.6, (0.2, 0.0, 0.0))], rate=100.0)
    >>> seg, _ = stream_dataset(ds, chunk=25)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "sites.json"
    >>> write_landing(seg, path)
    >>> state = read_landing(path)
    >>> [round(float(v), 2) + 0.0 for v in state["sites"]["RHand"][0]]
    [0.2, 0.0, 1.0]
    >>> later = OnlineSegmenter.for_dataset(ds, **state)  # starts from what was learnt
    >>> len(later.sites["RHand"])
    1
    """
    import json

    from kinelab._atomic import atomic_path

    sites, wins = segmenter.sites, segmenter.site_wins
    joints = {
        name: {
            "sites": [[float(v) for v in p] for p in sites.get(name, ())],
            "site_wins": list(wins.get(name, [])),
        }
        for name in segmenter.joints
        if name in sites or name in wins
    }
    text = json.dumps(
        {"format": LANDING_FORMAT, "version": 1, "units": "m", "joints": joints}, indent=1
    )
    with atomic_path(path) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")


def read_landing(path: Any, /) -> dict[str, Any]:
    """Read a file of :func:`write_landing`: ``{"sites": {...}, "site_wins": {...}}``.

    The two are keyword arguments of :class:`OnlineSegmenter` (a joint the stream lacks
    is refused there, by name).

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    dict

    Raises
    ------
    kinelab.KinelabError
        One line naming the file and what is wrong with it (unreadable, not JSON, not a
        landing-sites file, a joint's sites not (n, 3) finite numbers in m).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "sites.json"
    >>> import json, pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "sites.json"
    >>> hand = {"sites": [[0.2, 0.0, 1.0]], "site_wins": [True]}
    >>> content = {"format": LANDING_FORMAT, "version": 1, "units": "m", "joints": {"RHand": hand}}
    >>> _ = path.write_text(json.dumps(content))
    >>> state = read_landing(path)
    >>> state["sites"]["RHand"].shape, state["site_wins"]
    ((1, 3), {'RHand': [True]})
    >>> _ = path.write_text("{}")
    >>> try:
    ...     read_landing(path)
    ... except KinelabError as exc:
    ...     print(str(exc).split(": ", 1)[1])
    not a landing-sites file (no format 'kinelab-landing-sites')
    """
    import json
    from pathlib import Path

    where = repr(str(path))
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise KinelabError(f"{where}: cannot read landing sites: {exc.strerror or exc}") from exc
    except (ValueError, UnicodeDecodeError) as exc:
        raise KinelabError(f"{where}: not a JSON file of landing sites ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != LANDING_FORMAT:
        raise KinelabError(f"{where}: not a landing-sites file (no format {LANDING_FORMAT!r})")
    if data.get("units") != "m" or not isinstance(data.get("joints"), dict):
        raise KinelabError(f"{where}: a landing-sites file needs units 'm' and a joints object")
    sites: dict[str, Any] = {}
    wins: dict[str, list[bool]] = {}
    for name, entry in data["joints"].items():
        if not isinstance(entry, dict):
            raise KinelabError(f"{where}: joint {name!r} is not an object")
        try:
            x = np.asarray(entry.get("sites", []), dtype=float).reshape(-1, 3)
        except (TypeError, ValueError) as exc:
            raise KinelabError(f"{where}: joint {name!r}: sites must be [x, y, z] lists") from exc
        if not np.isfinite(x).all():
            raise KinelabError(f"{where}: joint {name!r}: sites must be finite numbers")
        record = entry.get("site_wins", [])
        if not isinstance(record, list) or not all(isinstance(w, bool) for w in record):
            raise KinelabError(f"{where}: joint {name!r}: site_wins must be a list of booleans")
        sites[str(name)], wins[str(name)] = x, record
    return {"sites": sites, "site_wins": wins}


def event_json(event: dict[str, Any], /) -> str:
    """One event as a line of JSON (no newline; ``NaN`` written as ``null``).

    Examples
    --------
    >>> event_json({"type": "start", "joint": "RHand", "time": 0.5, "emitted_at": 0.75})
    '{"type": "start", "joint": "RHand", "time": 0.5, "emitted_at": 0.75}'
    """
    import json

    def clean(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, list):
            return [clean(x) for x in v]
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        return v

    return json.dumps(clean(event), allow_nan=False)

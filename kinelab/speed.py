"""Step 2 of the method: joint speed (gap bridging, zero-phase low-pass, differentiation).

:func:`speed` is step 2 of the pipeline: positions → tangential speed in m/s, the signal
on which velocity-based segmentation (:mod:`kinelab.extrema`) works.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Mapping

import numpy as np
import pandas as pd
import xarray as xr

from kinelab._params import record_params
from kinelab.errors import KinelabError
from kinelab.model.contracts import UNITS_TO_METRES, is_dask, raise_if_inf, validate_positions
from kinelab.settings import DEFAULTS

__all__ = [
    "RestNoise",
    "rest_noise",
    "rest_noise_frames",
    "rest_noise_unchecked",
    "speed",
    "speed_unchecked",
    "valid_runs",
]

# Upper bound on the number of values of a dask-backed input computed at once (joints are
# processed one at a time; numpy input is read in place).
_BLOCK_VALUES = 6_000_000


def speed(
    joints: xr.Dataset,
    /,
    *,
    cutoff: float | None = DEFAULTS.cutoff,
    order: int = DEFAULTS.order,
    max_gap: float = DEFAULTS.max_gap,
) -> xr.DataArray:
    """Tangential speed of every joint (or marker), in m/s, from a position dataset.

    Per joint: short gaps are bridged, the position is low-pass filtered with a zero-phase
    Butterworth filter within each contiguous run of valid samples, differentiated by
    central differences, and the norm of the 3-D velocity is taken.

    Parameters
    ----------
    joints : xarray.Dataset
        A position dataset (markers or joint centres), in mm or m.
    cutoff : float or None, default 6.0
        Cut-off frequency of the low-pass filter in Hz (the −3 dB point of one pass; after
        the forward-backward pass the gain there is −6 dB). Must be below the Nyquist
        frequency ``rate / 2``. ``None`` skips filtering (not recommended, see Notes).
    order : int, default 2
        Order of the Butterworth filter (one pass); the zero-phase result has twice this
        order in magnitude.
    max_gap : float, default 0.1
        Longest gap bridged by linear interpolation, in s. A gap of *k* missing frames lasts
        ``k / rate`` s; gaps longer than this stay NaN and split the signal into runs.

    Returns
    -------
    xarray.DataArray
        ``name="speed"``, dims ``("time", "marker")``, float64, m/s, ≥ 0. NaN where the speed
        is unknown: in gaps longer than ``max_gap``, before the first and after the last
        valid sample of a joint, and over runs too short to filter (see Notes).
        ``attrs``: ``units="m/s"``, ``rate`` (Hz), ``cutoff`` (Hz, or ``"none"``), ``order``,
        ``max_gap`` (s), ``min_run`` (samples), ``source``, ``method``.

    Raises
    ------
    kinelab.ValidationError
        If ``joints`` does not follow the position data model.
    kinelab.KinelabError
        If ``cutoff``, ``order`` or ``max_gap`` is out of range.

    Notes
    -----
    **Why a filter is essential.** Differentiation amplifies high-frequency noise: with
    white position noise of standard deviation σ per axis sampled at rate *f*, the central
    difference ``(x[i+1] − x[i−1]) · f / 2`` has noise ``σ f / √2`` per axis, and the norm of
    three such axes about ``√3`` times that: 1 mm of noise at 100 Hz gives ≈ 0.07 m/s per axis
    and ≈ 0.1 m/s of speed noise — as large as the speed of a slow reach and five times the
    rest threshold of :func:`kinelab.extrema.find_extrema`. Every sign change of that noise
    would become a spurious extremum.

    **Why 6 Hz.** Voluntary arm and body movements carry almost all their power below
    5–6 Hz (a 0.5 s reach is a speed bell whose fundamental is ≈ 1–2 Hz), while marker
    noise is broadband. Residual analysis of marker data (Winter, *Biomechanics and Motor
    Control of Human Movement*, ch. 3) typically gives optimal cut-offs of 4–7 Hz for such
    movements; 6 Hz keeps the shape and peak of reach bells (peak speed of a 0.5 s
    minimum-jerk reach changes by < 1 %) and removes most of the noise. Raise it for fast
    movements (ballistic throws, tennis serves: 10–15 Hz).

    **Steps**, per joint:

    1. A frame is missing when any of its three coordinates is NaN.
    2. Interior gaps of at most ``max_gap`` s are filled by linear interpolation between the
       valid frames on each side (all three axes). Linear interpolation does not amplify
       noise the way a spline through noisy end points would; the filter then rounds the
       corners. The price is a constant velocity across the gap: bridging 0.1 s at the
       steepest acceleration of a 0.3 m, 1 s minimum-jerk reach changes the speed by up to
       0.03 m/s (5 % of its peak), at the peak by 0.002 m/s. Gaps at the start or end of
       the recording are never extrapolated.
    3. The remaining valid samples form *runs* (maximal stretches without NaN). Each run is
       filtered with ``scipy.signal.sosfiltfilt`` (second-order sections, odd extension) on
       its own, so the filter never reaches across a long gap. The run's least-squares
       line is removed before filtering and added back after, so constant velocity passes
       exactly (no start-up transient at the run's ends). The pad length is
       ``max(3 · (2 · n_sections + 1), ceil(3 · rate / cutoff))`` samples — three periods of
       the cut-off, so the start-up transient has died out before the data begin (scipy's
       default, 9 samples for order 2, is less than one period at 100 Hz) — and at most
       ``n − 1`` for a run of *n* samples (shorter runs have larger end effects).
    4. Runs shorter than ``min_run = max(3, ceil(0.5 · rate / cutoff))`` samples (half a
       cut-off period, 83 ms at 6 Hz; 3 samples without filter) are left NaN: their
       filtered value would be decided by the padding, not the data.
    5. Velocity by ``numpy.gradient`` within each run (central differences; one-sided at
       the run's two ends), then speed = Euclidean norm of the 3-D velocity.

    Runs are per joint. Joints are copied to metres a batch at a time (at least two
    joints, more while the batch holds at most 50,000 values: recordings shorter than
    70 s at 120 Hz), in blocks of frames that stay in the cache; the joints of a batch
    that are one run over the whole recording (the usual case) are filtered and
    differentiated together, in one ``sosfiltfilt`` call, the others run by run. The
    values are those of one joint at a time, bit for bit. The cost is linear in the size
    of the recording and the working memory a few copies of one batch (of two joints,
    ≈ 40 MB, for 60 min at 120 Hz), whatever the number of joints. The result is stored
    one contiguous row per joint (its ``values`` are the transpose of a C-ordered
    (marker, time) array), the order in which :func:`kinelab.find_extrema` reads it.

    **Dask-backed input** is computed a few joints at a time (at most 6 M values), within
    the marker chunks; ±inf in it raises the same :class:`kinelab.ValidationError` as in
    memory. The result is in memory.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.model.positions import make_positions
    >>> t = np.arange(200) / 100.0
    >>> xyz = np.zeros((200, 1, 3))
    >>> xyz[:, 0, 0] = 250.0 * t  # 250 mm/s along x
    >>> v = speed(make_positions(xyz, ["RHand"], rate=100.0, units="mm"))
    >>> v.dims, v.attrs["units"]
    (('time', 'marker'), 'm/s')
    >>> round(float(v.sel(marker="RHand").median()), 6)
    0.25
    """
    validate_positions(joints)
    return speed_unchecked(joints, cutoff=cutoff, order=order, max_gap=max_gap)


def speed_unchecked(
    joints: xr.Dataset,
    *,
    cutoff: float | None = DEFAULTS.cutoff,
    order: int = DEFAULTS.order,
    max_gap: float = DEFAULTS.max_gap,
) -> xr.DataArray:
    """:func:`speed` of a dataset already validated (no second validation pass).

    For callers that ran :func:`kinelab.validate_positions` on ``joints`` (or built it
    with :func:`kinelab.make_positions`); same parameters, result and errors otherwise.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.model.positions import make_positions
    >>> xyz = np.zeros((100, 1, 3))
    >>> xyz[:, 0, 0] = 2.5 * np.arange(100)  # 250 mm/s at 100 Hz
    >>> v = speed_unchecked(make_positions(xyz, ["RHand"], rate=100.0, units="mm"))
    >>> round(float(v.median()), 6)
    0.25
    """
    rate = float(joints.attrs["rate"])
    factor = UNITS_TO_METRES[joints.attrs["units"]]
    source = str(joints.attrs.get("source", ""))
    filt, padmax, min_run = _filter_design(rate, cutoff, order)
    try:
        max_gap_f = float(max_gap)
    except (TypeError, ValueError):
        max_gap_f = float("nan")
    if not (np.isfinite(max_gap_f) and max_gap_f >= 0):
        raise KinelabError(f"max_gap must be a finite number of seconds >= 0, got {max_gap!r}")
    max_missing = int(math.floor(max_gap_f * rate + 1e-9))

    position = joints["position"]
    n_time, n_marker, _ = position.shape
    # (marker, time): each joint's speed is one contiguous row, written in one pass and
    # read so by find_extrema / find_bells; the result is its (time, marker) transpose.
    # Rows are set to NaN only where runs leave gaps (most rows are one run, written once).
    out = np.empty((n_marker, n_time))
    dt = 1.0 / rate
    per_batch = max(_GROUP_JOINTS, _BATCH_VALUES // max(1, 3 * n_time))
    for first, block in _marker_blocks(joints):
        for b0 in range(0, block.shape[1], per_batch):
            k = min(per_batch, block.shape[1] - b0)
            group = np.empty((k, 3, n_time), dtype=np.result_type(block.dtype, factor))
            _copy_in_metres(block[:, b0 : b0 + k, :], factor, out=group)
            whole = []  # joints that are one run over the whole recording: filtered together
            for g in range(k):
                chans = group[g]  # this joint, in metres, one contiguous row per axis
                valid = np.isfinite(chans).all(axis=0)
                fill = _bridgeable(valid, max_missing)
                runs = [
                    (s, e)
                    for s, e in zip(*valid_runs(valid | fill), strict=True)
                    if e - s >= min_run
                ]
                dest = out[first + b0 + g]
                if runs != [(0, n_time)]:
                    dest.fill(np.nan)
                if not runs:
                    continue
                if not valid.all():
                    chans[:, ~valid] = np.nan
                    _interpolate_short_gaps(chans, valid, fill)
                if runs == [(0, n_time)]:
                    whole.append(g)
                    continue
                for s, e in runs:
                    seg = chans[:, s:e]
                    if filt is not None:
                        seg = _filter_detrended(filt, seg, padlen=min(padmax, e - s - 1))
                    _norm_of_gradient(seg, dt, out=dest[s:e])
            if not whole:
                continue
            if filt is not None and len(whole) > 1 and 3 * n_time * len(whole) > _BATCH_VALUES:
                # A long recording: one joint per call. Filtering the batch together only
                # pays where the call's fixed cost matters; here its temporaries (twice as
                # large) cost more in fresh pages than the calls saved (60 min: +22 %).
                for g in whole:
                    seg = _filter_detrended(filt, group[g], padlen=min(padmax, n_time - 1))
                    _norm_of_gradient(seg, dt, out=out[first + b0 + g])
                continue
            seg = group if len(whole) == k else group[whole]
            if filt is not None:
                flat = seg.reshape(len(whole) * 3, n_time)
                seg = _filter_detrended(filt, flat, padlen=min(padmax, n_time - 1))
                seg = seg.reshape(len(whole), 3, n_time)
            rows = first + b0 + np.asarray(whole)
            if len(whole) == k:
                _norm_of_gradient(seg, dt, out=out[rows[0] : rows[0] + k])
            else:
                speeds = np.empty((len(whole), n_time))
                _norm_of_gradient(seg, dt, out=speeds)
                out[rows] = speeds

    v = xr.DataArray(
        out.T,
        dims=("time", "marker"),
        coords={"time": position["time"].copy(), "marker": position["marker"].copy()},
        name="speed",
    )
    return record_params(
        v,
        units="m/s",
        rate=rate,
        cutoff=float(cutoff) if cutoff is not None else "none",
        order=int(order),
        max_gap=max_gap_f,
        min_run=int(min_run),
        source=source,
        method=(
            "linear bridging of short gaps; zero-phase Butterworth low-pass "
            "(sosfiltfilt) per run; central differences; Euclidean norm"
        ),
    )


#: rest_noise: at most this many frame triplets per joint (evenly spaced).
_NOISE_TRIPLETS = 6_000
#: Normal consistency of the median absolute deviation (1 / Phi^-1(3/4)).
_MAD_TO_SD = 1.482602218505602


def rest_noise(
    joints: xr.Dataset,
    /,
    *,
    cutoff: float | None = DEFAULTS.cutoff,
    order: int = DEFAULTS.order,
) -> pd.DataFrame:
    """Position noise of every joint, and the speed that noise alone gives at rest.

    Parameters
    ----------
    joints : xarray.Dataset
        A position dataset (markers or joint centres), in mm or m.
    cutoff : float or None, default 6.0
        Low-pass cut-off of :func:`speed`, Hz (``None``: no filter).
    order : int, default 2
        Butterworth order of :func:`speed` (one pass).

    Returns
    -------
    pandas.DataFrame
        Indexed by joint (``marker``), columns ``sigma`` (the standard deviation of the
        white position noise on each axis, m) and ``speed`` (the mean speed, m/s, that
        :func:`speed` gives for a joint at rest carrying only that noise). NaN for a joint
        with fewer than three consecutive valid frames.

    Notes
    -----
    **Noise.** The second difference ``x[t+1] - 2 x[t] + x[t-1]`` of white noise of
    standard deviation sigma has standard deviation ``sqrt(6) sigma``, and that of a smooth
    movement ``a dt^2`` is small beside it at motion-capture rates, so
    ``sigma = 1.4826 MAD / sqrt(6)`` per axis (the median absolute deviation from the
    median: robust to the fast phases and to marker swaps), the median of the three axes.
    On recordings longer than 6,002 frames, 6,000 evenly spaced frame triplets are used per
    joint. On the synthetic
    families' TRAIN recordings (still and dense, seeds 0-3: 120-240 Hz, 0.14-0.95 mm) it
    gives each recording's marker noise within 1 % on the markers and 2-5 % above it on
    the RHand joint centre (built from several markers).

    **Speed at rest.** The filtered velocity of white noise is Gaussian on each axis with
    variance ``sigma^2 (1/pi) int_0^pi |H(w)|^4 sin(w)^2 / dt^2 dw``: ``|H|^2`` the
    Butterworth magnitude applied forwards and backwards, ``sin(w) / dt`` the central
    difference; the norm of three such axes is a chi-3 variable of mean
    ``sqrt(8/pi)`` times their standard deviation. For the default 6 Hz filter: 14.0,
    13.1, 9.8 and 7.0 (m/s per m of noise) at 50, 60, 120 and 240 Hz.

    Examples
    --------
    >>> import numpy as np
    >>> from kinelab.model.positions import make_positions
    >>> rng = np.random.default_rng(0)
    >>> xyz = rng.normal(0.0, 1.0, (20_000, 1, 3))  # still, 1 mm noise
    >>> ds = make_positions(xyz, ["RHand"], rate=100.0, units="mm")
    >>> noise = rest_noise(ds)
    >>> round(1000 * float(noise.loc["RHand", "sigma"]), 1)  # mm
    1.0
    >>> est, seen = float(noise.loc["RHand", "speed"]), float(speed(ds).mean())
    >>> abs(est / seen - 1) < 0.02
    True
    """
    return rest_noise_unchecked(
        validate_positions(joints, what="joints"), cutoff=cutoff, order=order
    )


def rest_noise_unchecked(
    joints: xr.Dataset,
    /,
    *,
    cutoff: float | None = DEFAULTS.cutoff,
    order: int = DEFAULTS.order,
) -> pd.DataFrame:
    """:func:`rest_noise` of a dataset already validated (no second validation pass).

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 1.0, (0.3, 0.0, 0.0))], noise=0.001, duration=20.0)
    >>> round(1000 * float(rest_noise_unchecked(ds).loc["RHand", "sigma"]), 1)  # mm
    1.0
    """
    rate = float(joints.attrs["rate"])
    factor = UNITS_TO_METRES[joints.attrs["units"]]
    names = [str(m) for m in joints["marker"].values]
    data, frames = _noise_frames(joints)
    sigma = np.full(len(names), np.nan)
    for j in range(len(names) if data.shape[0] >= 3 else 0):  # one joint at a time
        sigma[j] = _noise_sigma(data, frames, j, factor)
    return pd.DataFrame(
        {"sigma": sigma, "speed": sigma * _noise_speed_gain(rate, cutoff, order)},
        index=pd.Index(names, name="marker"),
    )


def rest_noise_frames(n_time: int, /) -> np.ndarray | None:
    """The frames :func:`rest_noise` reads of a recording of ``n_time`` frames.

    Parameters
    ----------
    n_time : int
        Number of frames of the recording.

    Returns
    -------
    numpy.ndarray of int or None
        None (every frame) up to 6,002 frames; beyond, 6,000 evenly spaced triplets of
        consecutive frames: the first frames of all triplets, then their middle frames,
        then their last frames (18,000 indices).

    Examples
    --------
    >>> rest_noise_frames(100) is None
    True
    >>> frames = rest_noise_frames(72_000)
    >>> frames.size, frames[[0, 6000, 12000]].tolist()
    (18000, [0, 1, 2])
    """
    if n_time <= _NOISE_TRIPLETS + 2:
        return None
    mid = np.linspace(1, n_time - 2, _NOISE_TRIPLETS).astype(np.int64)
    return np.stack([mid - 1, mid, mid + 1]).ravel()


def _noise_frames(joints: xr.Dataset) -> tuple[np.ndarray, np.ndarray | None]:
    """The positions :func:`rest_noise` reads, and its frame triplets (None: every frame).

    A numpy array is returned as it is (the triplets index it); a dask array is computed
    once, for the frames used only (at most 18,006 per joint).
    """
    frames = rest_noise_frames(joints.sizes["time"])
    position = joints["position"]
    if not is_dask(position):
        return np.asarray(position.data), frames
    data = np.asarray((position if frames is None else position.isel(time=frames)).values)
    return data, None if frames is None else np.arange(data.shape[0])


def _noise_sigma(data: np.ndarray, frames: np.ndarray | None, j: int, factor: float) -> float:
    """Position noise SD (m) of joint ``j`` of ``data`` (time, joint, axis): see rest_noise."""
    if data.shape[0] < 3:
        return math.nan
    # one contiguous row per axis (axis, frame): the differences and the medians'
    # partitions read rows, not strided columns (half the time; the same values)
    if frames is None:
        x = np.ascontiguousarray(data[:, j].T, dtype=np.float64)
    else:  # gathered straight into rows (a third of the time of data[frames, j].T)
        x = np.take(data[:, j].T, frames, axis=1).astype(np.float64, copy=False)
    if frames is None:
        d = x[:, 2:] - 2.0 * x[:, 1:-1] + x[:, :-2]
    else:
        x = x.reshape(3, 3, -1)
        d = x[:, 2] - 2.0 * x[:, 1] + x[:, 0]
    ok = np.isfinite(d).all(axis=0)
    if not ok.any():
        return math.nan
    rows = (d if ok.all() else d[:, ok]) * factor
    mad = _median_rows(np.abs(rows - _median_rows(rows)[:, None]))
    return float(_median_rows(mad)) * _MAD_TO_SD / math.sqrt(6.0)


def _median_rows(a: np.ndarray) -> np.ndarray:
    """``numpy.median(a, axis=-1)`` of finite values, without its NaN check and wrappers.

    The same middle values and the same mean of the two (the middle one of an odd
    count), so the same values. One partition: after it, the lower middle value is the
    largest of the values before the upper one (a partition at both middle positions took
    three to five times as long on rest_noise's rows).
    """
    h = a.shape[-1] // 2
    p = np.partition(a, h, axis=-1)
    if a.shape[-1] % 2:
        return p[..., h]
    return (p[..., :h].max(axis=-1) + p[..., h]) / 2.0


class RestNoise(Mapping[str, float]):
    """Each joint's speed at rest from its position noise alone, estimated when asked for.

    A read-only mapping joint name -> ``rest_noise(joints)["speed"]`` (m/s) that estimates
    a joint's noise the first time its value is read (the frames it reads are taken once;
    dask-backed data is computed once, for those frames): :func:`kinelab.segment` passes it to
    :func:`kinelab.extrema.find_extrema`, which reads a joint's noise only where the joint
    has a brief stop (most joints of a recording have none), so the estimate costs
    nothing for the others.

    Parameters
    ----------
    joints : xarray.Dataset
        A validated position dataset (markers or joint centres), in mm or m.
    cutoff : float or None, default 6.0
        Low-pass cut-off of :func:`speed`, Hz.
    order : int, default 2
        Butterworth order of :func:`speed`.
    at_frames : numpy.ndarray, optional
        ``joints``' positions (frame, joint, axis; in its units) at the frames
        :func:`rest_noise_frames` names, already in memory: then ``joints``' positions are
        never read (:func:`kinelab.pipeline.segment_chunked` takes them in the tasks that
        compute the joint centres, which would otherwise be computed a second time).

    Attributes
    ----------
    known : dict of str to float
        The values estimated so far (m/s).

    Examples
    --------
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 1.0, (0.3, 0.0, 0.0))], noise=0.001, duration=20.0)
    >>> noise = RestNoise(ds)
    >>> noise.known, list(noise)
    ({}, ['RHand'])
    >>> round(1000 * noise["RHand"], 1), list(noise.known)  # mm/s
    (10.4, ['RHand'])
    """

    def __init__(
        self,
        joints: xr.Dataset,
        /,
        *,
        cutoff: float | None = DEFAULTS.cutoff,
        order: int = DEFAULTS.order,
        at_frames: np.ndarray | None = None,
    ) -> None:
        self._gain = _noise_speed_gain(float(joints.attrs["rate"]), cutoff, order)  # checks
        self._factor = UNITS_TO_METRES[joints.attrs["units"]]
        self._joints = joints
        self._names = [str(m) for m in joints["marker"].values]
        self._index = {name: i for i, name in enumerate(self._names)}
        self._data: tuple[np.ndarray, np.ndarray | None] | None = None  # read when first asked
        if at_frames is not None:  # as _noise_frames reads a dask array: the frames in order
            data = np.asarray(at_frames)
            read = rest_noise_frames(joints.sizes["time"])
            shape = (joints.sizes["time"] if read is None else read.size, len(self._names), 3)
            if data.shape != shape:
                raise KinelabError(
                    f"at_frames must hold the positions at rest_noise_frames, shape {shape}, "
                    f"got {data.shape}"
                )
            self._data = (data, None if read is None else np.arange(shape[0]))
        self.known: dict[str, float] = {}

    def __getitem__(self, name: str) -> float:
        if name not in self.known:
            i = self._index[name]  # KeyError for a joint the dataset lacks
            if self._data is None:
                self._data = _noise_frames(self._joints)
            data, frames = self._data
            self.known[name] = _noise_sigma(data, frames, i, self._factor) * self._gain
        return self.known[name]

    def __contains__(self, name: object) -> bool:  # without estimating anything
        return name in self._index

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


@functools.lru_cache(maxsize=32)
def _noise_speed_gain(rate: float, cutoff: float | None, order: int) -> float:
    """Mean speed at rest (m/s) per metre of white position noise (see :func:`rest_noise`)."""
    filt, _, _ = _filter_design(rate, cutoff, order)
    w = np.linspace(0.0, np.pi, 4097)
    power = (np.sin(w) * rate) ** 2
    if filt is not None:
        from scipy.signal import sosfreqz

        _, h = sosfreqz(filt[0], worN=w)
        power = power * np.abs(h) ** 4
    sd = math.sqrt(float(np.trapezoid(power, w)) / np.pi)
    return sd * math.sqrt(8.0 / np.pi)


#: Joints copied to (joint, axis, time) rows at once by :func:`speed`, in blocks of
#: ``_COPY_FRAMES`` frames: the frames of a block stay in the cache while their values are
#: moved to the rows (one joint at a time would read the whole array once per joint).
#: At least ``_GROUP_JOINTS``, more while they hold at most ``_BATCH_VALUES`` values; the
#: joints of a batch that are one run over the whole recording are filtered in one
#: ``sosfiltfilt`` call (its fixed cost paid once, not per joint). The working memory is a
#: few copies of one batch, whatever the number of joints. Larger batches were slower
#: inside ``segment`` (1-min recording): their temporaries are fresh pages each call, and
#: on a virtual machine a page fault costs more than the calls saved.
_GROUP_JOINTS = 2
_BATCH_VALUES = 50_000
_COPY_FRAMES = 4096


def _copy_in_metres(block: np.ndarray, factor: float, *, out: np.ndarray) -> None:
    """``out[j, a, t] = block[t, j, a] * factor`` for the ``block.shape[1]`` joints given."""
    k = block.shape[1]
    for t0 in range(0, block.shape[0], _COPY_FRAMES):
        t1 = t0 + _COPY_FRAMES
        np.multiply(block[t0:t1].transpose(1, 2, 0), factor, out=out[:k, :, t0:t1])


def valid_runs(valid: np.ndarray, /) -> tuple[np.ndarray, np.ndarray]:
    """Start and stop indices of the runs of True in a 1-D boolean array.

    Parameters
    ----------
    valid : numpy.ndarray of bool, shape (n,)
        True where a sample is valid.

    Returns
    -------
    starts, stops : numpy.ndarray of int
        Run *k* covers ``valid[starts[k]:stops[k]]`` (stop exclusive).

    Examples
    --------
    >>> import numpy as np
    >>> valid_runs(np.array([False, True, True, False, True]))
    (array([1, 4]), array([3, 5]))
    """
    v = np.asarray(valid, dtype=bool).ravel()
    edges = np.diff(np.concatenate(([0], v.view(np.int8), [0])))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def _filter_design(
    rate: float, cutoff: float | None, order: int
) -> tuple[tuple[np.ndarray, np.ndarray] | None, int, int]:
    """Return ((sos, its sosfilt_zi) or None, maximum pad length, minimum run length)."""
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
        raise KinelabError(f"order must be an integer >= 1, got {order!r}")
    if cutoff is None:
        return None, 0, 3
    try:
        fc = float(cutoff)
    except (TypeError, ValueError):
        fc = float("nan")
    nyquist = rate / 2.0
    if not (np.isfinite(fc) and 0 < fc < nyquist):
        raise KinelabError(
            f"cutoff must be between 0 and the Nyquist frequency {nyquist:g} Hz "
            f"(rate {rate:g} Hz), got {cutoff!r}"
        )
    sos, zi = _butter_low(int(order), fc, float(rate))
    sos = sos.copy()  # scipy's sosfilt wants its sections writable
    padmax = max(3 * (2 * sos.shape[0] + 1), math.ceil(3.0 * rate / fc))
    min_run = max(3, math.ceil(0.5 * rate / fc))
    return (sos, zi), padmax, min_run


@functools.lru_cache(maxsize=32)
def _butter_low(order: int, cutoff: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Butterworth low-pass sections and their ``sosfilt_zi``, designed once per setting.

    ``scipy.signal.butter(order, cutoff, btype="low", output="sos", fs=rate)`` and
    ``scipy.signal.sosfilt_zi`` of it, both read-only (callers take a copy of the sections):
    the two cost about 1.3 ms, which :func:`scipy.signal.sosfiltfilt` pays on every call.
    """
    from scipy.signal import butter, sosfilt_zi  # here: scipy.signal takes ~1 s to import

    sos = butter(order, cutoff, btype="low", output="sos", fs=rate)
    zi = sosfilt_zi(sos)
    sos.flags.writeable = False
    zi.flags.writeable = False
    return sos, zi


def _zero_phase(sos: np.ndarray, zi: np.ndarray, x: np.ndarray, *, padlen: int) -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, x, axis=-1, padlen=padlen)``, bit for bit.

    The same operations as scipy's (odd extension, ``sosfilt`` forward from the steady
    state of the first sample, backward from that of the last, the padding cut), with
    ``zi = scipy.signal.sosfilt_zi(sos)`` given, designed once (:func:`_butter_low`), rather
    than per call. ``x`` is (..., n) with ``0 <= padlen < n``; it is not modified.
    """
    n = x.shape[-1]
    ext = np.empty((*x.shape[:-1], n + 2 * padlen), dtype=np.float64)
    ext[..., padlen : padlen + n] = x
    return _zero_phase_extended(sos, zi, ext, padlen=padlen)


def _zero_phase_extended(
    sos: np.ndarray, zi: np.ndarray, ext: np.ndarray, *, padlen: int
) -> np.ndarray:
    """:func:`_zero_phase` of the signal ``ext[..., padlen:-padlen]`` (C-contiguous float64).

    ``ext`` holds the signal with room for ``padlen`` samples on each side; the odd
    extension is written there and the forward pass filters ``ext`` in place (it is
    overwritten), the backward pass a reversed copy: scipy's ``sosfilt`` copies its input
    on every call, twice the copies. Returns the filtered signal (a view).
    """
    n = padlen
    if n > 0:  # scipy.signal._arraytools.odd_ext, written into the margins
        x = ext[..., n:-n]
        np.subtract(2 * x[..., 0:1], x[..., n:0:-1], out=ext[..., :n])
        np.subtract(2 * x[..., -1:], x[..., -2 : -(n + 2) : -1], out=ext[..., -n:])
    flat = ext.reshape(-1, ext.shape[-1])  # a view: ext is C-contiguous
    _sosfilt_rows(sos, zi, flat)
    back = flat[:, ::-1].copy()
    _sosfilt_rows(sos, zi, back)
    y = back[:, ::-1].reshape(ext.shape)
    return y[..., n:-n] if n > 0 else y


def _sosfilt_rows(sos: np.ndarray, zi: np.ndarray, rows: np.ndarray) -> None:
    """``rows[:] = sosfilt(sos, rows, axis=-1, zi=zi * rows[:, :1])[0]``, in place.

    ``rows`` is a C-contiguous float64 (m, n) array. scipy's compiled kernel is called on it
    directly where scipy has it (the same kernel ``sosfilt`` calls, on the same values);
    otherwise ``sosfilt`` itself.
    """
    state = zi[None, :, :] * rows[:, None, 0:1]  # (m, sections, 2), zi * the first sample
    try:
        from scipy.signal._sosfilt import _sosfilt
    except ImportError:  # a scipy without the private kernel
        from scipy.signal import sosfilt

        rows[...] = sosfilt(sos, rows, axis=-1, zi=state.transpose(1, 0, 2))[0]
        return
    _sosfilt(sos, rows, state)


def _filter_detrended(
    filt: tuple[np.ndarray, np.ndarray], seg: np.ndarray, *, padlen: int
) -> np.ndarray:
    """Zero-phase filter along the last axis, the least-squares line removed and restored.

    A linear filter maps a line onto itself except for start-up transients at the ends;
    filtering only the residual keeps constant-velocity stretches exact. ``filt`` is
    ``(sos, sosfilt_zi(sos))``; ``seg`` is not modified.
    """
    n = seg.shape[-1]
    tt = np.arange(n, dtype=np.float64) - 0.5 * (n - 1)
    mean = seg.mean(axis=-1, keepdims=True)
    # einsum, not matmul: BLAS would start its threads for this one dot product per axis,
    # which costs more than the product itself on a busy machine
    slope = np.einsum("...t,t->...", seg, tt)[..., None] / float(np.einsum("t,t->", tt, tt))
    line = slope * tt
    line += mean
    # the residual written straight into the filter's padded buffer
    ext = np.empty((*seg.shape[:-1], n + 2 * padlen), dtype=np.float64)
    np.subtract(seg, line, out=ext[..., padlen : padlen + n])
    filtered = _zero_phase_extended(*filt, ext, padlen=padlen)
    filtered += line
    return filtered


def _norm_of_gradient(seg: np.ndarray, dt: float, *, out: np.ndarray) -> None:
    """``out = |numpy.gradient(seg, dt, axis=-1)|`` over the 3 rows of ``seg`` (..., 3, n >= 2).

    The same operations as :func:`numpy.gradient` (central differences, one-sided at the
    two ends) and as the sum of squares ``v_x² + v_y² + v_z²``, in fewer passes; leading
    dimensions (several joints) are computed at once, ``out`` of shape (..., n).
    """
    vel = np.empty(seg.shape, dtype=np.result_type(seg.dtype, dt))
    inner = vel[..., 1:-1]
    np.subtract(seg[..., 2:], seg[..., :-2], out=inner)
    inner /= 2.0 * dt
    vel[..., 0] = (seg[..., 1] - seg[..., 0]) / dt
    vel[..., -1] = (seg[..., -1] - seg[..., -2]) / dt
    np.multiply(vel, vel, out=vel)
    total = vel[..., 0, :]
    total += vel[..., 1, :]
    total += vel[..., 2, :]
    np.sqrt(total, out=out)


def _gap_neighbours(valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the previous and next valid sample along axis 0 (-1 / n when none)."""
    n = valid.shape[0]
    shape = (n,) + (1,) * (valid.ndim - 1)
    idx = np.arange(n).reshape(shape)
    prev = np.maximum.accumulate(np.where(valid, idx, -1), axis=0)
    nxt = np.minimum.accumulate(np.where(valid, idx, n)[::-1], axis=0)[::-1]
    return prev, nxt


def _bridgeable(valid: np.ndarray, max_missing: int) -> np.ndarray:
    """True at missing samples inside an interior gap of at most ``max_missing`` frames."""
    if max_missing <= 0 or valid.all():
        return np.zeros(valid.shape, dtype=bool)
    prev, nxt = _gap_neighbours(valid)
    n = valid.shape[0]
    return ~valid & (prev >= 0) & (nxt < n) & (nxt - prev - 1 <= max_missing)


def _interpolate_short_gaps(chans: np.ndarray, valid: np.ndarray, fill: np.ndarray) -> None:
    """Fill the samples ``fill`` of ``chans`` (3, time) in place, linearly between neighbours."""
    if not fill.any():
        return
    prev, nxt = _gap_neighbours(valid)
    ti = np.flatnonzero(fill)
    p = prev[ti]
    q = nxt[ti]
    w = (ti - p) / (q - p)
    chans[:, ti] = chans[:, p] * (1.0 - w) + chans[:, q] * w


# --------------------------------------------------------------------------------------
# Dask-backed input
# --------------------------------------------------------------------------------------


def _marker_blocks(ds: xr.Dataset) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(first, positions[:, first:first + k])`` in memory, k markers at a time.

    numpy data: all markers at once, in place. Dask data: at most ``_BLOCK_VALUES`` values
    at a time, within marker chunks, each block checked for ±inf.
    """
    position = ds["position"]
    if not is_dask(position):
        yield 0, np.asarray(position.data)
        return
    data = position.data
    per_block = max(1, _BLOCK_VALUES // max(1, 3 * data.shape[0]))
    start = 0
    for size in data.chunks[1]:
        for a in range(start, start + size, per_block):
            b = min(start + size, a + per_block)
            values = np.asarray(data[:, a:b])
            raise_if_inf(ds, values, marker=slice(a, b))
            yield a, values
        start += size

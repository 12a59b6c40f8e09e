"""Lab Streaming Layer: live marker streams in, online events out (``pylsl``, optional).

Stream layout read and written by kinelab (the layout of the QTM, Vicon and OptiTrack LSL
bridges): one stream of type ``"MoCap"``, 3 float channels per marker, in the order x, y,
z, the channel labels in the stream's description (``<channels><channel><label>``) as
``MARKER_X``, ``MARKER_Y``, ``MARKER_Z`` (also accepted: ``MARKER:X``, ``MARKER.x``,
``MARKER X``), the unit in ``<channel><unit>`` (``m``/``metres`` or ``mm``/``millimetres``;
metres when absent). Events go out as an irregular-rate string stream of type
``"Markers"`` named ``NAME-events``, one JSON object per sample (the dicts of
:class:`kinelab.OnlineSegmenter`).

**Network.** liblsl discovers streams by UDP multicast and broadcast on the local network
unless told otherwise. :func:`import_pylsl` sets ``LSLAPICFG`` to the shipped
``lsl_loopback.cfg`` (unless it is already set) *before* importing pylsl: discovery only on
127.0.0.1 (``ResolveScope = machine``, ``AddressesOverride = {127.0.0.1}``,
``KnownPeers = {127.0.0.1}``, IPv6 off). liblsl (1.16-1.17, read in its ``tcp_server.cpp``
and ``stream_outlet_impl.cpp``) nevertheless binds each outlet's TCP data server and UDP
time server to the wildcard address ``0.0.0.0``, with no setting to change it: a stream
published on this machine can be reached from the network. kinelab's live tests therefore run
liblsl with ``tools/loopback_bind.c`` preloaded, which moves those binds to 127.0.0.1, and
check every socket (see ``tests/test_lsl.py``); in a lab, run it behind a firewall or in a
network namespace with loopback only.

In a notebook, :class:`LiveStream` shows a stream live (the viewer of
:meth:`kinelab.viz.widgets.LiveAttention.for_stream`: the last frame, the attention points and
their predicted landing points), fed for a bounded time by :meth:`LiveStream.pull`.
"""

from __future__ import annotations

import os
import re
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS

__all__ = [
    "LOOPBACK_CONFIG",
    "LiveStream",
    "channel_markers",
    "frames_from_samples",
    "import_pylsl",
    "publish_recording",
    "segment_stream",
]

#: The liblsl configuration shipped with kinelab (discovery on 127.0.0.1 only).
LOOPBACK_CONFIG = Path(__file__).with_name("lsl_loopback.cfg")

_AXIS = re.compile(r"^(?P<marker>.+?)[ _:.\-]?(?P<axis>[xyzXYZ])$")
_UNITS = {"m": "m", "meter": "m", "meters": "m", "metre": "m", "metres": "m", "mm": "mm"}
_UNITS.update({"millimeter": "mm", "millimeters": "mm", "millimetre": "mm", "millimetres": "mm"})


def import_pylsl() -> Any:
    """Import pylsl with ``LSLAPICFG`` pointing at :data:`LOOPBACK_CONFIG` unless already set.

    Returns
    -------
    module
        ``pylsl``.

    Raises
    ------
    kinelab.KinelabError
        If pylsl is not installed (``pip install "kinelab[lsl]"``).

    Examples
    --------
    >>> pylsl = import_pylsl()  # loads liblsl; no stream is opened, no socket
    >>> pylsl.__name__, callable(pylsl.StreamInfo)
    ('pylsl', True)
    """
    os.environ.setdefault("LSLAPICFG", str(LOOPBACK_CONFIG))
    try:
        import pylsl
    except ImportError:  # pragma: no cover - depends on the environment
        raise KinelabError('Lab Streaming Layer needs pylsl: pip install "kinelab[lsl]"') from None
    return pylsl


def channel_markers(labels: Sequence[str], /) -> list[str]:
    """Marker names from a stream's channel labels, three per marker in x, y, z order.

    Parameters
    ----------
    labels : sequence of str
        Channel labels, e.g. ``["RHand_X", "RHand_Y", "RHand_Z", ...]``.

    Returns
    -------
    list of str
        One name per marker.

    Raises
    ------
    kinelab.KinelabError
        If the number of channels is not a multiple of 3 or a triple is not x, y, z of
        one marker.

    Examples
    --------
    >>> channel_markers(["RHand_X", "RHand_Y", "RHand_Z", "Head:x", "Head:y", "Head:z"])
    ['RHand', 'Head']
    """
    labels = [str(x).strip() for x in labels]
    if not labels or len(labels) % 3:
        raise KinelabError(
            f"a marker stream has 3 channels per marker (x, y, z); got {len(labels)} channels"
        )
    markers = []
    for k in range(0, len(labels), 3):
        parts = [_AXIS.match(x) for x in labels[k : k + 3]]
        names = {p.group("marker") for p in parts if p}
        axes = [p.group("axis").lower() if p else "?" for p in parts]
        if len(names) != 1 or axes != ["x", "y", "z"]:
            raise KinelabError(
                f"channels {k + 1}-{k + 3} ({', '.join(map(repr, labels[k : k + 3]))}) "
                "are not the x, y, z of one marker (e.g. 'RHand_X', 'RHand_Y', 'RHand_Z')"
            )
        markers.append(names.pop())
    if len(set(markers)) != len(markers):
        raise KinelabError("the stream names a marker twice")
    return markers


def frames_from_samples(
    samples: Any, timestamps: Any, /, *, rate: float, previous: float | None
) -> tuple[np.ndarray, int]:
    """Frames for :meth:`OnlineSegmenter.push` from pulled samples, dropped samples as NaN.

    Parameters
    ----------
    samples : array_like, shape (n, 3 · n_markers)
        Samples as pulled from the inlet.
    timestamps : array_like, shape (n,)
        Their time stamps, s.
    rate : float
        The stream's nominal rate, Hz.
    previous : float or None
        Time stamp of the last sample of the previous chunk (None for the first).

    Returns
    -------
    frames : numpy.ndarray, shape (n + dropped, n_markers, 3)
        The samples, with a NaN frame for each missing sample (a gap of ``k`` periods
        between two time stamps holds ``k - 1`` missing samples; at most 10 s are filled).
    dropped : int
        The number of NaN frames inserted.

    Examples
    --------
    >>> x = np.arange(12.0).reshape(4, 3)
    >>> frames, dropped = frames_from_samples(x, [0.0, 0.01, 0.04, 0.05], rate=100.0,
    ...                                       previous=None)
    >>> frames.shape, dropped, bool(np.isnan(frames[2:4]).all())
    ((6, 1, 3), 2, True)
    """
    x = np.asarray(samples, dtype=np.float64)
    ts = np.asarray(timestamps, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] % 3 or ts.shape != (x.shape[0],):
        raise KinelabError(f"samples of shape {x.shape} with {ts.size} time stamps")
    n = x.shape[0]
    frames = x.reshape(n, x.shape[1] // 3, 3)
    if n == 0:
        return frames, 0
    stamps = ts if previous is None else np.concatenate(([previous], ts))
    steps = np.rint(np.diff(stamps) * rate).astype(np.int64)
    missing = np.clip(steps - 1, 0, int(10 * rate))
    if previous is None:
        missing = np.concatenate(([0], missing))
    if not missing.any():
        return frames, 0
    # each sample k lands after the missing samples before it
    where = np.arange(n) + np.cumsum(missing)
    out = np.full((int(where[-1]) + 1, frames.shape[1], 3), np.nan)
    out[where] = frames
    return out, int(missing.sum())


def _unit_of(info: Any) -> str:
    ch = info.desc().child("channels").child("channel")
    unit = str(ch.child_value("unit") or "m").strip().lower()
    if unit not in _UNITS:
        raise KinelabError(f"stream unit {unit!r} is not one of m, mm (metres, millimetres)")
    return _UNITS[unit]


def _labels_of(info: Any) -> list[str]:
    labels = []
    ch = info.desc().child("channels").child("channel")
    while not ch.empty():
        labels.append(ch.child_value("label"))
        ch = ch.next_sibling()
    if len(labels) != info.channel_count():
        raise KinelabError(
            f"stream {info.name()!r}: its description labels {len(labels)} of "
            f"{info.channel_count()} channels"
        )
    return labels


def publish_recording(
    ds: Any,
    name: str,
    /,
    *,
    speed: float = DEFAULTS.publish_speed,
    loop: bool = False,
    out: Any = None,
) -> int:
    """Publish a recording as a live LSL marker stream (``kinelab replay``).

    Parameters
    ----------
    ds : xarray.Dataset
        A position dataset (any units; published in metres).
    name : str
        Name of the stream.
    speed : float, default 1.0
        Playback speed (2: twice as fast as recorded).
    loop : bool, default False
        Start again at the end (until interrupted).
    out : file, optional
        Where progress lines go (default: stderr).

    Returns
    -------
    int
        0 (the exit status).

    Examples
    --------
    The dataset is checked before any stream is opened:

    >>> import xarray as xr, kinelab
    >>> try:
    ...     publish_recording(xr.Dataset(), "demo")
    ... except kinelab.KinelabError as exc:
    ...     print(exc)
    invalid position dataset: 1 problem: no variable 'position' (variables: none)
    """
    from kinelab.model.contracts import validate_positions

    validate_positions(ds)
    pylsl = import_pylsl()
    out = out or sys.stderr
    rate = float(ds.attrs["rate"])
    factor = 1e-3 if ds.attrs["units"] == "mm" else 1.0
    markers = [str(m) for m in ds["marker"].values]
    info = pylsl.StreamInfo(name, "MoCap", 3 * len(markers), rate, "float32", f"kinelab-{name}")
    channels = info.desc().append_child("channels")
    for m in markers:
        for axis in "XYZ":
            c = channels.append_child("channel")
            c.append_child_value("label", f"{m}_{axis}")
            c.append_child_value("unit", "metres")
            c.append_child_value("type", "Position")
    outlet = pylsl.StreamOutlet(info, chunk_size=max(1, int(rate / 20)))
    x = (np.asarray(ds["position"].values, dtype=np.float64) * factor).reshape(len(ds["time"]), -1)
    x = np.where(np.isfinite(x), x, np.nan).astype(np.float32)
    step = max(1, int(round(rate / 50)))  # ~20 ms of frames per push
    print(f"publishing {name!r}: {len(markers)} markers at {rate:g} Hz x {speed:g}", file=out)
    # each chunk stamped with its frames' time (its last frame's; liblsl dates the others
    # one period apart), not the time it left: a late wake-up would otherwise look like
    # dropped samples to the reader
    clock0, sent = pylsl.local_clock(), 0
    while True:
        started = time.perf_counter()
        for k in range(0, x.shape[0], step):
            due = started + k / (rate * speed)
            pause = due - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
            chunk = x[k : k + step]
            sent += len(chunk)
            outlet.push_chunk(chunk.tolist(), clock0 + (sent - 1) / (rate * speed))
        if not loop:
            break
    print(f"published {x.shape[0]} frames", file=out)
    return 0


def segment_stream(
    name: str,
    /,
    *,
    settings: dict[str, Any] | None = None,
    duration: float | None = None,
    timeout: float = DEFAULTS.stream_timeout,
    out: Any = None,
    sites: Any = None,
) -> int:
    """Segment a live LSL marker stream; publish and print the events (``kinelab stream``).

    Parameters
    ----------
    name : str
        Name of the marker stream to read.
    settings : dict, optional
        Keyword arguments of :class:`kinelab.OnlineSegmenter` (all but ``rate`` and
        ``units``, which the stream gives).
    duration : float, optional
        Stop after this many seconds (default: when the stream stops).
    timeout : float, default 10.0
        Seconds to wait for the stream to appear, and without data before it counts as
        stopped.
    out : file, optional
        Where the JSON lines go (default: stdout); notes go to stderr.
    sites : str or os.PathLike, optional
        A landing-sites file (:func:`kinelab.online.write_landing`): read at the start
        when it exists, written at the end with what the stream learnt (kept across a
        restart of the stream).

    Returns
    -------
    int
        0 (the exit status).

    Notes
    -----
    Samples missing between two time stamps (a dropped chunk) become NaN frames, bridged
    or ending the joints' runs like any gap; a restart of the stream (time stamps jumping
    back, or a pause longer than ``timeout``) closes the open bells and starts a new
    segmenter. Each is reported on stderr.

    Examples
    --------
    The arguments are checked before pylsl is imported or any stream is looked for (so
    these open no socket):

    >>> import kinelab
    >>> try:
    ...     segment_stream("mocap", timeout=0)
    ... except kinelab.KinelabError as exc:
    ...     print(exc)
    timeout must be a finite number > 0 s, got 0
    >>> try:
    ...     segment_stream("mocap", settings={"cutof": 4.0})
    ... except kinelab.KinelabError as exc:
    ...     print(exc)
    unknown setting(s) of kinelab.OnlineSegmenter: cutof (the stream gives rate and units)
    """
    import inspect

    from kinelab._checks import positive
    from kinelab.online import OnlineSegmenter, event_json

    if not isinstance(name, str) or not name.strip():
        raise KinelabError(f"the stream name must be a non-empty string, got {name!r}")
    positive(timeout, "timeout", "s")
    if duration is not None:
        positive(duration, "duration", "s")
    accepted = set(inspect.signature(OnlineSegmenter).parameters) - {"markers", "rate", "units"}
    unknown = sorted(set(settings or {}) - accepted)
    if unknown:
        raise KinelabError(
            f"unknown setting(s) of kinelab.OnlineSegmenter: {', '.join(map(str, unknown))} "
            "(the stream gives rate and units)"
        )

    from kinelab.online import read_landing, write_landing

    landing: dict[str, Any] = {}
    if sites is not None and Path(sites).exists():
        landing = read_landing(sites)

    pylsl = import_pylsl()
    out = out or sys.stdout
    found = pylsl.resolve_byprop("name", name, 1, float(timeout))
    if not found:
        raise KinelabError(f"no LSL stream named {name!r} found within {timeout:g} s")
    info_in = found[0]
    inlet = pylsl.StreamInlet(info_in, max_buflen=10, recover=True)
    full = inlet.info(timeout=float(timeout))
    rate = float(full.nominal_srate())
    if not rate > 0:
        raise KinelabError(f"stream {name!r} has no nominal rate; kinelab needs a regular one")
    markers = channel_markers(_labels_of(full))
    units = _unit_of(full)
    events_info = pylsl.StreamInfo(
        f"{name}-events", "Markers", 1, pylsl.IRREGULAR_RATE, "string", f"kinelab-{name}-ev"
    )
    outlet = pylsl.StreamOutlet(events_info)

    def new_segmenter(before: OnlineSegmenter | None = None) -> OnlineSegmenter:
        learnt = landing if before is None else {
            "sites": before.sites, "site_wins": before.site_wins
        }  # fmt: skip
        return OnlineSegmenter(markers, rate=rate, units=units, **{**(settings or {}), **learnt})

    seg = new_segmenter()
    print(f"segmenting {name!r}: {len(markers)} markers, {rate:g} Hz, {units}", file=sys.stderr)
    previous: float | None = None
    started = time.monotonic()
    last_data = started
    dropped_total = 0

    def emit(events: list[dict[str, Any]]) -> None:
        for e in events:
            line = event_json(e)
            print(line, file=out, flush=True)
            outlet.push_sample([line])

    while duration is None or time.monotonic() - started < duration:
        samples, stamps = inlet.pull_chunk(timeout=0.2, max_samples=int(rate))
        now = time.monotonic()
        if not samples:
            if now - last_data > timeout:
                print(f"stream {name!r}: no data for {timeout:g} s; stopping", file=sys.stderr)
                break
            continue
        last_data = now
        stamps = np.asarray(stamps, dtype=np.float64)
        if previous is not None and (stamps[0] <= previous or stamps[0] - previous > timeout):
            print(f"stream {name!r} restarted; starting again", file=sys.stderr)
            emit(seg.close())
            seg, previous = new_segmenter(seg), None
        frames, dropped = frames_from_samples(samples, stamps, rate=rate, previous=previous)
        if dropped:
            dropped_total += dropped
            print(f"stream {name!r}: {dropped} samples dropped (as gaps)", file=sys.stderr)
        previous = float(stamps[-1])
        emit(seg.push(frames))
    emit(seg.close())
    if sites is not None:
        write_landing(seg, sites)
        print(f"landing sites saved to {sites}", file=sys.stderr)
    print(f"stopped; {dropped_total} samples dropped in all", file=sys.stderr)
    return 0


class LiveStream:
    """A live LSL marker stream shown in a notebook (:meth:`LiveAttention.for_stream`).

    Opening it finds the stream, reads its channel labels, rate and unit, and makes an
    :class:`kinelab.OnlineSegmenter` and a live widget from them alone (no recording);
    :meth:`pull` then feeds what arrives, for a bounded time. Display the object (or
    :attr:`live`'s ``viewer``) first, then pull: the viewer draws the last frame, the
    attention points and the crosses at their predicted landing points as the frames come.

    Parameters
    ----------
    name : str
        Name of the marker stream (the layout of this module's docstring).
    timeout : float, default 10.0
        Seconds to wait for the stream to appear.
    settings : dict, optional
        Keyword arguments of :class:`kinelab.OnlineSegmenter` (all but ``rate`` and
        ``units``, which the stream gives).
    **view
        Keyword arguments of :meth:`kinelab.viz.widgets.LiveAttention.for_stream`
        (``view``, ``trail``, ``rate``, ``skeleton``, ``title``; the title defaults to the
        stream's name).

    Attributes
    ----------
    live : kinelab.viz.widgets.LiveAttention
        The live view (its ``segmenter`` the stream's).
    markers : list of str
        The stream's markers.
    rate : float
        Its nominal rate, Hz.
    units : str
        Its unit (``"m"`` or ``"mm"``).
    dropped : int
        Samples missing between time stamps so far (pushed as NaN frames: gaps).
    restarts : int
        How many times the stream started again (time stamps going back).

    Examples
    --------
    The arguments are checked before pylsl is imported or any stream is looked for (so
    this opens no socket):

    >>> import kinelab
    >>> try:
    ...     LiveStream("mocap", timeout=-1)
    ... except kinelab.KinelabError as exc:
    ...     print(exc)
    timeout must be a finite number > 0 s, got -1
    """

    def __init__(
        self,
        name: str,
        /,
        *,
        timeout: float = DEFAULTS.stream_timeout,
        settings: dict[str, Any] | None = None,
        **view: Any,
    ) -> None:
        import inspect

        from kinelab._checks import positive
        from kinelab.online import OnlineSegmenter
        from kinelab.viz.widgets import LiveAttention

        if not isinstance(name, str) or not name.strip():
            raise KinelabError(f"the stream name must be a non-empty string, got {name!r}")
        positive(timeout, "timeout", "s")
        accepted = set(inspect.signature(OnlineSegmenter).parameters) - {"markers", "rate", "units"}
        unknown = sorted(set(settings or {}) - accepted)
        if unknown:
            raise KinelabError(
                f"unknown setting(s) of kinelab.OnlineSegmenter: {', '.join(map(str, unknown))} "
                "(the stream gives rate and units)"
            )
        pylsl = import_pylsl()
        found = pylsl.resolve_byprop("name", name, 1, float(timeout))
        if not found:
            raise KinelabError(f"no LSL stream named {name!r} found within {timeout:g} s")
        self.name = name
        self._inlet = pylsl.StreamInlet(found[0], max_buflen=10, recover=True)
        full = self._inlet.info(timeout=float(timeout))
        self.rate = float(full.nominal_srate())
        if not self.rate > 0:
            raise KinelabError(f"stream {name!r} has no nominal rate; kinelab needs a regular one")
        self.markers = channel_markers(_labels_of(full))
        self.units = _unit_of(full)
        self._settings = dict(settings or {})
        self._timeout = float(timeout)
        self.live = LiveAttention.for_stream(self._segmenter(), **{"title": name, **view})
        self._previous: float | None = None
        self.dropped = 0
        self.restarts = 0

    def _segmenter(self) -> Any:
        from kinelab.online import OnlineSegmenter

        return OnlineSegmenter(self.markers, rate=self.rate, units=self.units, **self._settings)

    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        return self.live.viewer._repr_mimebundle_(**kwargs)

    def pull(self, duration: float, /, *, idle: float | None = None) -> list[dict[str, Any]]:
        """Feed the stream's frames to the live view for ``duration`` seconds at most.

        Parameters
        ----------
        duration : float
            Return after this many seconds (wall clock), s.
        idle : float, optional
            Return earlier when no sample came for this long, s; default: the ``timeout``.

        Returns
        -------
        list of dict
            The events of the frames pulled (:meth:`kinelab.OnlineSegmenter.push`), in order.

        Notes
        -----
        Chunks of at most one second of samples are pulled (waiting at most 0.2 s for
        each); samples missing between two time stamps (a dropped chunk) become NaN
        frames; time stamps going back (the stream started again) close the open bells
        and start a new segmenter (:meth:`kinelab.viz.widgets.LiveAttention.restart`).
        The pending state is sent before returning (:meth:`LiveAttention.flush`).
        """
        from kinelab._checks import positive

        positive(duration, "duration", "s")
        idle = self._timeout if idle is None else positive(idle, "idle", "s")
        live = self.live
        events: list[dict[str, Any]] = []
        started = last_data = time.monotonic()
        while (now := time.monotonic()) - started < duration and now - last_data < idle:
            wait = max(0.0, min(0.2, duration - (now - started)))
            samples, stamps = self._inlet.pull_chunk(timeout=wait, max_samples=int(self.rate))
            if not samples:
                continue
            last_data = time.monotonic()
            ts = np.asarray(stamps, dtype=np.float64)
            previous = self._previous
            if previous is not None and (ts[0] <= previous or ts[0] - previous > self._timeout):
                events += live.close()
                live.restart(self._segmenter())
                self.restarts += 1
                previous = None
            frames, dropped = frames_from_samples(samples, ts, rate=self.rate, previous=previous)
            self.dropped += dropped
            self._previous = float(ts[-1])
            events += live.push(frames)
        live.flush()
        return events

    def close(self) -> list[dict[str, Any]]:
        """Close the inlet and end the stream's open bells; the events of that end."""
        events = self.live.close()
        self._inlet.close_stream()
        return events

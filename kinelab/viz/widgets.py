"""The interactive attention-point player for Jupyter notebooks (anywidget + ipywidgets).

:class:`AttentionPlayer` shows the WebGL viewer (:mod:`kinelab.viz.webgl`, the same
JavaScript module as the exported HTML page) as an `anywidget <https://anywidget.dev>`_,
with research controls around it:

- **the viewer** (in the browser): drag to rotate, wheel to zoom, front/side/top views,
  a camera that follows the body, Play/pause (Space), ←/→ steps, a time slider in seconds,
  playback speed 0.1–4×, loop, the timeline of kept bells (click one to jump) and a speed
  panel. Playback runs in the browser: no kernel call per frame.
- **research** (ipywidgets): a pruning-rule dropdown fed by :func:`kinelab.pruning.rules`
  and sliders for the speed filter's cut-off, the rest speed and the minimum distance;
  the two thresholds have an *auto* box (calibrated per joint, the pipeline's default):
  while it is ticked the slider is greyed and shows the median calibrated value.
  Changing one re-runs :func:`kinelab.segmentation.segment` on the result's joints, with
  every other setting of the result (extrema settings, level, gaps, edges, rule
  parameters), and sends only what changed to the browser: the new bells (the ``bells``
  trait), plus the new speeds when the cut-off changed; the positions (``payload``) are
  sent once.

:class:`LiveAttention` shows the live state of a :class:`kinelab.OnlineSegmenter` on a
player, as frames arrive in chunks: the viewer's time follows the last frame pushed, and the
predicted landing point and time of each active attention point is drawn from its ``peak``
event until its ``end`` event. :meth:`LiveAttention.for_stream` does the same for a stream
with no recording behind it: the viewer then draws the frames pushed (a ring buffer of the
last ones, sent as binary data at a bounded rate).

Headless (e.g. under ``nbval``) the widgets display as text and can be driven from code.
ipywidgets and anywidget are imported here only: ``import kinelab`` does not import them.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS, PAPER

__all__ = ["AttentionPlayer", "LiveAttention", "viewer_widget_class"]


@functools.cache
def viewer_widget_class() -> type:
    """The anywidget class of the WebGL viewer (made on first use).

    Returns
    -------
    type
        A subclass of :class:`anywidget.AnyWidget` whose ``_esm`` is the viewer bundle,
        with synchronised traits ``payload`` (positions, skeleton, colours, views: sent
        once), ``bells`` (:func:`kinelab.viz.webgl.bells_payload`), ``speed``
        (:func:`kinelab.viz.webgl.speed_payload`), ``predictions``
        (:func:`kinelab.viz.webgl.predictions_payload`, empty when not shown), ``view``
        (a named view), ``time`` (s: set from Python to seek; set by the browser when
        playback pauses or the user seeks, never per frame) and ``playing``; for a live
        stream with no recording (:meth:`LiveAttention.for_stream`) ``live`` (the state:
        time, views, the open bells, the predictions) and ``frames`` (the recent frames'
        positions as binary float32 data, see :meth:`LiveAttention.for_stream`).

    Raises
    ------
    kinelab.KinelabError
        When the viewer bundle is not built (run ``make``).
    """
    import anywidget
    import traitlets

    from kinelab.viz.webgl import read_bundle

    class AttentionViewer(anywidget.AnyWidget):
        _esm = read_bundle()
        payload = traitlets.Dict().tag(sync=True)
        bells = traitlets.Dict().tag(sync=True)
        speed = traitlets.Dict().tag(sync=True)
        predictions = traitlets.Dict().tag(sync=True)
        view = traitlets.Unicode("front").tag(sync=True)
        time = traitlets.Float(0.0).tag(sync=True)
        playing = traitlets.Bool(False).tag(sync=True)
        live = traitlets.Dict().tag(sync=True)
        frames = traitlets.Bytes(b"").tag(sync=True)

    return AttentionViewer


class AttentionPlayer:
    """Play a segmentation's attention points in 3-D, and re-segment it with other settings.

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation to show (not modified). Re-segmentation starts from its joint
        centres (``result.joints``), so the joint model is kept.
    view : str or (float, float), default "front"
        Initial view: "front", "side", "top", "back", "left" or ``(azimuth, elevation)``
        in degrees.
    trail : float, default 0.3
        Length in s of the path drawn behind each active joint (0 for none).
    start, stop : float, optional
        First and last time shown, in s; default: the whole recording.
    follow : bool, optional
        Camera follows the body; default: when the body travels more than 1 m.
    predictions : bool, default False
        Also show where and when each movement is predicted to end, from its peak until it
        ends (:func:`kinelab.viz.webgl.predictions_payload`; recomputed with the new
        settings when a research control re-segments).

    Attributes
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation shown now (replaced when a research control changes).
    viewer : anywidget.AnyWidget
        The WebGL viewer (:func:`viewer_widget_class`), kept for the player's lifetime.
    rule, cutoff, rest_speed, min_distance : ipywidgets widgets
        Research controls (rule name; Hz; m/s; m). Setting ``rest_speed.value`` or
        ``min_distance.value`` fixes that threshold (its *auto* box is unticked).
    rest_speed_auto, min_distance_auto : ipywidgets.Checkbox
        Ticked: the threshold is ``"auto"`` (calibrated per joint,
        :func:`kinelab.extrema.calibrate_rest`); the slider then shows the median of the
        calibrated values and is disabled.
    status : ipywidgets.HTML
        Bells found/kept, or the one-line error of a failed re-segmentation.
    widget : ipywidgets.VBox
        Everything, laid out; displaying the player displays it.
    sent : dict
        How many times each synchronised trait was replaced after the first display
        (``{"payload": 0, "bells": n, "speed": m, "predictions": k}``): a rule change
        sends bells only (and the predictions when they are shown).

    Notes
    -----
    Re-segmentation calls ``segment(result.joints, rule=..., cutoff=..., max_gap=...,
    rest_speed=..., min_distance=..., edges=..., extrema=..., level=..., **rule_params)``
    with the result's own ``max_gap``, ``edges``, ``level`` and extrema settings
    (``params["extrema"]``: placement, merge, prominence, pause), so a result of
    ``extrema="paper"`` stays one; the rule parameters kept are those of the previous rule
    that the new rule accepts (e.g. ``min_overlap``), the others take the new rule's
    defaults. A failed re-segmentation (e.g. a user rule raising) leaves the current result
    in place and reports the error in :attr:`status`.

    Examples
    --------
    >>> import kinelab
    >>> from kinelab.viz.widgets import AttentionPlayer
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=3.0).positions)
    >>> player = AttentionPlayer(seg)
    >>> player.viewer.time = 1.6                 # seek (the browser follows)
    >>> player.highlighted == seg.attention_at(1.6)
    True
    >>> player.rule.value = "none"               # keep every bell: re-segments
    >>> player.result.params["rule"], player.sent
    ('none', {'payload': 0, 'bells': 1, 'speed': 0, 'predictions': 0})
    >>> player.rest_speed_auto.value, player.rest_speed.disabled  # the default: "auto"
    (True, True)
    >>> player.rest_speed.value = 0.05           # a fixed threshold: re-segments
    >>> player.result.params["rest_speed"], player.rest_speed_auto.value
    (0.05, False)
    """

    def __init__(
        self,
        result: Any,
        /,
        *,
        view: str | Sequence[float] = DEFAULTS.view,
        trail: float = DEFAULTS.trail,
        start: float | None = None,
        stop: float | None = None,
        follow: bool | None = None,
        predictions: bool = DEFAULTS.viewer_predictions,
    ) -> None:
        import ipywidgets as widgets

        from kinelab.pruning import rules
        from kinelab.viz.webgl import display_matrix, viewer_payload

        for needed in ("joints", "bells", "speed", "skeleton", "params"):
            if not hasattr(result, needed):
                raise KinelabError(
                    f"AttentionPlayer needs a kinelab Segmentation (from kinelab.segment), "
                    f"got {type(result).__name__}"
                )
        self.result = result
        self._busy = False  # True while controls are set programmatically
        payload = viewer_payload(
            result, view=view, trail=trail, start=start, stop=stop, follow=follow,
            predictions=predictions,
        )  # fmt: skip
        bells, speed = payload.pop("bells"), payload.pop("speed")
        self._predictions = bool(predictions)
        shown = payload.pop("predictions", {})
        # the display frame of the payload, for predictions recomputed after a re-segmentation
        self._matrix = display_matrix(result) if predictions else None
        self._names = list(payload["joints"])
        times = np.asarray(result.joints["time"].values, dtype=float)
        first = int(np.searchsorted(times, payload["t0"] - 1e-9))
        self._frames = slice(first, first + int(payload["n"]))
        self._window = (float(payload["t0"]), float(times[self._frames.stop - 1]))
        self.viewer = viewer_widget_class()(
            payload=payload,
            bells=bells,
            speed=speed,
            predictions=shown,
            view=payload["view"],
            time=float(payload["t0"]),
        )
        self.viewer.layout.width = "100%"
        self.sent = {"payload": 0, "bells": 0, "speed": 0, "predictions": 0}
        for trait in self.sent:
            self.viewer.observe(self._count, names=trait)

        style = {"description_width": "initial"}
        params = result.params
        rate = float(params.get("rate") or result.joints.attrs.get("rate", 100.0))
        names = sorted(rules())
        current_rule = str(params.get("rule", PAPER.rule))
        if current_rule not in names:
            names.insert(0, current_rule)
        self.rule = widgets.Dropdown(
            options=names, value=current_rule, description="pruning rule", style=style,
            layout=widgets.Layout(width="260px"),
        )  # fmt: skip
        self._settings: dict[str, Any] = {
            "rule": current_rule,
            "cutoff": _number(params.get("cutoff")),
            "rest_speed": _threshold(params.get("rest_speed")),
            "min_distance": _threshold(params.get("min_distance")),
        }
        top_cutoff = max(1.0, math.floor(0.45 * rate * 2) / 2)
        self.cutoff = _slider(
            widgets, "cutoff (Hz)", self._settings["cutoff"], DEFAULTS.cutoff, 1.0,
            min(20.0, top_cutoff), 0.5, ".1f", style,
        )  # fmt: skip
        # the thresholds: a slider (m/s, m) and an "auto" box; "auto" shows the median of the
        # values calibrated per joint, greyed
        paper_rest, paper_dist = float(PAPER.rest_speed), float(PAPER.min_distance)
        self.rest_speed = _slider(
            widgets, "rest speed (m/s)", _shown(self._settings["rest_speed"], params,
            "rest_speed", paper_rest), paper_rest, 0.0, 0.2, 0.005, ".3f", style,
        )  # fmt: skip
        self.min_distance = _slider(
            widgets, "min distance (m)", _shown(self._settings["min_distance"], params,
            "min_distance", paper_dist), paper_dist, 0.0, 0.1, 0.005, ".3f", style,
        )  # fmt: skip
        self.rest_speed_auto = _auto_box(widgets, "rest speed")
        self.min_distance_auto = _auto_box(widgets, "min distance")
        self._sync_controls(self._settings)
        self.status = widgets.HTML()
        for control in (
            self.rule, self.cutoff, self.rest_speed, self.min_distance,
            self.rest_speed_auto, self.min_distance_auto,
        ):  # fmt: skip
            control.observe(self._on_setting, names="value")
        research = widgets.HBox(
            [
                self.rule, self.cutoff,
                widgets.HBox([self.rest_speed, self.rest_speed_auto]),
                widgets.HBox([self.min_distance, self.min_distance_auto]),
            ],
            layout=widgets.Layout(flex_flow="row wrap"),
        )  # fmt: skip
        self.widget = widgets.VBox([self.viewer, research, self.status])
        self._report()

    # ------------------------------------------------------------------ display
    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        return self.widget._repr_mimebundle_(**kwargs)

    def __repr__(self) -> str:
        return (
            f"<AttentionPlayer: {len(self._names)} joints, {self._window[0]:g}-"
            f"{self._window[1]:g} s, t = {self.time:g} s, rule={self.result.params.get('rule')!r}>"
        )

    # ------------------------------------------------------------------ queries
    @property
    def time(self) -> float:
        """Time in s shown by the viewer (as last reported by the browser or set here)."""
        return float(self.viewer.time)

    @property
    def highlighted(self) -> list[str]:
        """Joints holding attention at :attr:`time` (dataset order)."""
        return self.result.attention_at(self.time)

    def timeline_bars(self) -> dict[str, list[tuple[float, float]]]:
        """Kept bells as sent to the timeline: ``{joint: [(start, end), ...]}`` in s, sorted."""
        bells = self.viewer.bells
        out: dict[str, list[tuple[float, float]]] = {}
        for j, s, e, kept in zip(
            bells["joint"], bells["start"], bells["end"], bells["kept"], strict=True
        ):
            if kept:
                out.setdefault(self._names[j], []).append((float(s), float(e)))
        return {k: sorted(v) for k, v in out.items()}

    # ------------------------------------------------------------------ actions
    def show_time(self, t: float, /) -> None:
        """Seek the viewer to time ``t`` (s), clamped to the window shown."""
        self.viewer.time = float(min(max(float(t), self._window[0]), self._window[1]))

    def recompute(
        self,
        *,
        rule: str | None = None,
        cutoff: float | None = None,
        rest_speed: float | None = None,
        min_distance: float | None = None,
    ) -> Any:
        """Re-segment with new settings (None keeps the current one); return the result.

        Parameters
        ----------
        rule : str, optional
            A registered pruning rule (:func:`kinelab.pruning.rules`).
        cutoff : float, optional
            Cut-off of the speed filter, Hz.
        rest_speed : float or "auto", optional
            Rest speed, m/s (``"auto"``: calibrated per joint).
        min_distance : float or "auto", optional
            Minimum distance of a sub-movement, m (``"auto"``: calibrated per joint).

        Returns
        -------
        kinelab.segmentation.Segmentation
            The new :attr:`result` (the old one when the segmentation failed; the error is
            then shown in :attr:`status`).
        """
        changes = {
            "rule": rule,
            "cutoff": cutoff,
            "rest_speed": rest_speed,
            "min_distance": min_distance,
        }
        settings = dict(self._settings)
        settings.update({k: v for k, v in changes.items() if v is not None})
        self._sync_controls(settings)
        return self._resegment(settings)

    # ------------------------------------------------------------------ internals
    def _count(self, change: dict[str, Any]) -> None:
        self.sent[change["name"]] += 1

    def _report(self, error: str | None = None) -> None:
        bells = self.result.bells
        kept = int(bells["kept"].sum()) if len(bells) else 0
        params = self.result.params
        text = (
            f"rule <b>{_escape(str(params.get('rule')))}</b>: {len(bells)} bells found, "
            f"{kept} kept (cutoff {params.get('cutoff')} Hz, rest speed "
            f"{_threshold_text(params, 'rest_speed', 'm/s')}, min distance "
            f"{_threshold_text(params, 'min_distance', 'm')})"
        )
        if error:
            text = f"<span style='color:#b00'>not re-segmented: {_escape(error)}</span><br>{text}"
        self.status.value = text

    def _sync_controls(self, settings: dict[str, Any]) -> None:
        """Show ``settings`` on the controls without triggering a re-segmentation."""
        self._busy = True
        try:
            if settings["rule"] in self.rule.options:
                self.rule.value = settings["rule"]
            for key in ("cutoff", "rest_speed", "min_distance"):
                control = getattr(self, key)
                value = settings[key]
                auto = getattr(self, f"{key}_auto", None)
                if auto is not None:
                    auto.value = value == "auto"
                    control.disabled = value == "auto"
                    if value == "auto":
                        value = _shown("auto", self.result.params, key, control.value)
                if value is not None:
                    control.max = max(control.max, value)
                    control.min = min(control.min, value)
                    control.value = value
        finally:
            self._busy = False

    def _resegment(self, settings: dict[str, Any]) -> Any:
        from kinelab.pipeline import segment
        from kinelab.pruning import rule_parameters
        from kinelab.viz.webgl import bells_payload, predictions_payload, speed_payload

        old = self.result
        params = old.params
        previous = dict(params.get("rule_params") or {})
        try:
            accepted = rule_parameters(settings["rule"])
            rule_params = {k: v for k, v in previous.items() if k in accepted}
            extrema = {k: v for k, v in dict(params.get("extrema") or {}).items() if v is not None}
            new = segment(
                old.joints, rule=settings["rule"], cutoff=settings["cutoff"],
                max_gap=params.get("max_gap", 0.1), rest_speed=settings["rest_speed"],
                min_distance=settings["min_distance"], edges=bool(params.get("edges", True)),
                extrema=extrema, level=str(params.get("level", "bells")), **rule_params,
            )  # fmt: skip
        except Exception as error:  # noqa: BLE001 - a user's rule may raise anything
            self._sync_controls(self._settings)
            self._report(f"{type(error).__name__}: {error}")
            return old
        speed_changed = settings["cutoff"] != self._settings["cutoff"]
        self._settings = settings
        self.result = new
        self._sync_controls(settings)  # "auto" thresholds show the new calibrated values
        if speed_changed:
            self.viewer.speed = speed_payload(new, self._names, self._frames)
        self.viewer.bells = bells_payload(new, self._names, *self._window)
        if self._predictions:
            self.viewer.predictions = predictions_payload(
                new, self._names, self._matrix, *self._window
            )
        self._report()
        return new

    def _on_setting(self, change: dict[str, Any]) -> None:
        if self._busy:
            return
        settings = dict(self._settings)
        owner = change["owner"]
        for key in ("rule", "cutoff", "rest_speed", "min_distance"):
            if owner is getattr(self, key):
                settings[key] = change["new"]  # a threshold set by hand is fixed
            elif owner is getattr(self, f"{key}_auto", None):
                settings[key] = "auto" if change["new"] else getattr(self, key).value
        self._resegment(settings)


class LiveAttention:
    """Show an online segmenter's live state on a player, chunk by chunk.

    Each :meth:`push` feeds frames to the segmenter and updates the player's viewer from the
    events: its ``time`` goes to the last frame pushed (:attr:`kinelab.OnlineSegmenter.time`,
    clamped to the player's window) and its ``predictions`` trait holds the movements past
    their ``peak`` event whose ``end`` event has not come yet, on the joints that are
    attention points (not found dependent by the online pruning: the ``dependent`` of the
    last ``attention`` event): the browser draws a cross at each
    predicted landing point, labelled with the joint and the time left to the predicted end,
    until the ``end`` event removes it. Only what changed is sent (a trait set to an equal
    value sends nothing).

    For a live stream with no recording behind it, build it with :meth:`for_stream`: the
    viewer then draws the frames pushed.

    Parameters
    ----------
    player : AttentionPlayer
        Where the state is shown. Its payload holds the positions it draws, so the frames
        pushed should be those of its recording (a replay); the predictions it drew before
        are replaced by the live ones.
    segmenter : kinelab.OnlineSegmenter
        The segmenter fed by :meth:`push` (or by the caller, its events then passed to
        :meth:`update`). Its joints are matched to the player's by name; the others are
        left out.

    Attributes
    ----------
    player : AttentionPlayer or None
        None for a stream (:meth:`for_stream`).
    viewer : anywidget.AnyWidget
        The WebGL viewer the state is sent to (``player.viewer`` for a replay); display it.
    segmenter : kinelab.OnlineSegmenter
    active : dict of str to dict
        The ``peak`` event of each joint's movement in progress (joint name -> event as
        emitted: ``time``, ``emitted_at``, ``predicted_end`` in s, ``predicted_position``
        in m in the data frame), whether or not the joint is an attention point.
    dependent : set of str
        The joints found dependent by the last ``attention`` event (no prediction shown).
    started : dict of str to float
        The start time (s) of each joint's bell in progress (from its ``start`` event).
    updates : int
        How many updates were sent to the browser (:meth:`for_stream` only; 0 otherwise).

    Notes
    -----
    The ``predictions`` trait has the keys of :func:`kinelab.viz.webgl.predictions_payload`
    (``joint`` as an index into the player's joints, ``position`` in m in the viewer's
    display frame, rounded to 0.1 mm), with ``end`` None and ``shown_until`` None (shown
    until removed); ``emitted_at`` is rounded down to 0.1 ms, so the frame that emitted a
    prediction shows it. Joint names travel as data (the payload's ``joints``), never as
    markup. A new ``peak`` of a joint replaces its previous prediction; an ``end`` removes
    the prediction whose peak lies between the end's ``start`` and ``time``. The attention
    event that closes a bell (its speed back at rest) comes before its ``end`` at the fitted
    end of the movement: the prediction stays until that ``end``.

    Examples
    --------
    >>> import kinelab
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], noise=0.0005)
    >>> live = LiveAttention(AttentionPlayer(kinelab.segment(ds)),
    ...                      kinelab.OnlineSegmenter.for_dataset(ds))
    >>> frames = ds["position"].values
    >>> for k in range(0, 100, 5):                 # up to 0.99 s: the peak (0.9 s) is known
    ...     _ = live.push(frames[k : k + 5])
    >>> shown = live.player.viewer.predictions
    >>> live.player.time, shown["joint"], [round(v, 1) + 0.0 for v in shown["position"][0]]
    (0.99, [0], [0.3, 0.0, 1.0])
    >>> for k in range(100, len(frames), 5):       # the reach ends at 1.3 s
    ...     _ = live.push(frames[k : k + 5])
    >>> live.player.viewer.predictions["joint"], live.active
    ([], {})
    """

    def __init__(self, player: AttentionPlayer, segmenter: Any, /) -> None:
        from kinelab.viz.webgl import display_matrix

        if not isinstance(player, AttentionPlayer):
            raise KinelabError(
                f"LiveAttention needs an AttentionPlayer, got {type(player).__name__}"
            )
        _check_segmenter(segmenter)
        self.player: AttentionPlayer | None = player
        self.viewer = player.viewer
        self.segmenter = segmenter
        self.active: dict[str, dict[str, Any]] = {}
        self.dependent: set[str] = set()
        self.started: dict[str, float] = {}
        self.updates = 0
        self._scene: _LiveScene | None = None
        self._interval = 0.0  # s of stream between updates (for_stream)
        self._sent_time: float | None = None  # stream time of the last update (for_stream)
        self._pending = False  # state not sent yet (for_stream)
        self._index = {name: i for i, name in enumerate(player._names)}
        self._matrix = display_matrix(player.result)
        self.viewer.predictions = self.payload()

    @classmethod
    def for_stream(
        cls,
        segmenter: Any,
        /,
        *,
        view: str | Sequence[float] = DEFAULTS.view,
        trail: float = DEFAULTS.trail,
        rate: float = DEFAULTS.live_rate,
        skeleton: Any = None,
        title: str | None = None,
    ) -> LiveAttention:
        """A live view of a stream with no recording: the viewer draws the frames pushed.

        Built from the segmenter alone (its channel labels, rate, units and joint model):
        each :meth:`push` feeds the frames to the segmenter and keeps the last ones in a
        ring buffer; an update sent to the browser holds the latest frame (markers, joint
        centres, the skeleton's bones), the trail frames before it, the bells in progress
        (drawn as attention points) and the crosses at the predicted landing points with
        the time left.

        Parameters
        ----------
        segmenter : kinelab.OnlineSegmenter
            The stream's segmenter (e.g. ``kinelab.OnlineSegmenter(labels, rate=100.0)``).
        view : str or (float, float), default "front"
            Initial view, as for :class:`AttentionPlayer`.
        trail : float, default 0.3
            Length of the trail drawn behind each active joint, s (0 for none); at most
            :attr:`kinelab.settings.Settings.live_trail_frames` frames are kept.
        rate : float, default :attr:`kinelab.settings.Settings.live_rate`
            Most updates sent per second of stream time, Hz: a push sends one update at
            most, and pushes less than ``1 / rate`` after the last update are coalesced
            into the next one (:meth:`flush` sends what is pending, :meth:`close` too).
        skeleton : kinelab.model.skeleton.Skeleton or sequence of (str, str), optional
            Bones drawn between joints; default: the joint model's skeleton
            (:func:`kinelab.joint_skeleton` of the model applied to the labels).
        title : str, optional
            Shown above the viewer (as text); default: ``"live stream"``.

        Returns
        -------
        LiveAttention
            With :attr:`player` None and :attr:`viewer` the widget to display.

        Notes
        -----
        The viewer's points are the segmenter's joints, then the stream's markers that are
        not joints (drawn faint, without bones). The display frame (the body's vertical on
        display z, :func:`kinelab.viz.scene.display_frame`) and the named views are chosen
        from the first push that has a valid joint, then kept. An update sets two traits in
        one message: ``frames``, the last ``m`` frames (``m`` at most the ring's length)
        as little-endian float32 ``(m, points, 3)`` positions in m in the display frame
        (NaN: missing), and ``live`` (JSON): ``time`` (s, the last frame), ``frames``
        (``m``), ``views``, ``bells`` (one per bell in progress, as
        :func:`kinelab.viz.webgl.bells_payload`: before its peak event ``middle`` is the
        last frame's time and ``end`` as far after it; after it, the peak and the
        predicted end) and ``predictions`` (as for a replay). Labels travel as data
        (the payload's ``joints``), never as markup. The memory is bounded: the ring
        buffer and one entry per joint.

        Examples
        --------
        >>> import numpy as np, kinelab
        >>> from kinelab.synthetic.reaches import Reach, reach_positions
        >>> ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], noise=0.0005)
        >>> seg = kinelab.OnlineSegmenter(["RHand"], rate=100.0, units="m", model="markers")
        >>> live = LiveAttention.for_stream(seg)
        >>> frames = ds["position"].values
        >>> for k in range(0, 100, 5):             # up to 0.99 s: the peak (0.9 s) is known
        ...     _ = live.push(frames[k : k + 5])
        >>> state = live.viewer.live
        >>> state["time"], state["predictions"]["joint"], live.updates
        (0.99, [0], 20)
        >>> drawn = np.frombuffer(live.viewer.frames, "<f4").reshape(state["frames"], 1, 3)
        >>> bool(np.allclose(drawn[-1, 0], frames[99, 0], atol=1e-6))  # z up: as the data
        True
        >>> for k in range(100, len(frames), 5):   # the reach ends at 1.3 s
        ...     _ = live.push(frames[k : k + 5])
        >>> live.viewer.live["predictions"]["joint"], live.active
        ([], {})
        """
        from kinelab._checks import positive

        _check_segmenter(segmenter)
        for needed in ("markers", "rate", "units", "last_joints"):
            if not hasattr(segmenter, needed):
                raise KinelabError(
                    f"LiveAttention.for_stream needs a kinelab.OnlineSegmenter, got "
                    f"{type(segmenter).__name__} (no {needed!r})"
                )
        trail = float(trail or 0.0)
        if not (math.isfinite(trail) and trail >= 0):
            raise KinelabError(f"trail must be a duration >= 0 in s, got {trail}")
        positive(rate, "rate", "Hz")
        self = cls.__new__(cls)
        self.player = None
        self.segmenter = segmenter
        self.active, self.dependent, self.started = {}, set(), {}
        self.updates = 0
        scene = _LiveScene(segmenter, view=view, trail=trail, skeleton=skeleton)
        self._scene = scene
        self._index = {name: i for i, name in enumerate(scene.names)}
        self._matrix = scene.matrix
        self._interval = 1.0 / float(rate)
        self._sent_time = None
        self._pending = False
        self.viewer = viewer_widget_class()(
            payload=scene.payload("live stream" if title is None else str(title)),
            bells=_no_bells(),
            speed={},
            predictions={},
            view=scene.view,
            time=0.0,
        )
        self.viewer.layout.width = "100%"
        return self

    def __repr__(self) -> str:
        return (
            f"<LiveAttention: t = {self.segmenter.time:g} s, {len(self.active)} movements "
            f"past their peak>"
        )

    def push(self, frames: Any, /) -> list[dict[str, Any]]:
        """Feed frames to the segmenter, show the new state; return the events.

        Parameters
        ----------
        frames : array_like, shape (n, n_markers, 3) or (n_markers, 3)
            As for :meth:`kinelab.OnlineSegmenter.push` (the stream's units).

        Returns
        -------
        list of dict
            The events the frames made known (:meth:`kinelab.OnlineSegmenter.push`).
        """
        events = self.segmenter.push(frames)
        if self._scene is not None:
            x = np.asarray(frames, dtype=np.float64)
            if x.size:
                self._scene.add(x if x.ndim == 3 else x[None], self.segmenter.last_joints)
                self._pending = True
        self.update(events)
        return events

    def close(self) -> list[dict[str, Any]]:
        """End the stream (:meth:`kinelab.OnlineSegmenter.close`), show the state; the events."""
        events = self.segmenter.close()
        self.update(events)
        self.flush()
        return events

    def flush(self) -> None:
        """Send the pending state now (a stream's updates are coalesced, :meth:`for_stream`)."""
        if self._scene is not None and self._pending:
            self._send()

    def restart(self, segmenter: Any, /) -> None:
        """Go on with a new segmenter (a stream that started again); the state is cleared.

        Parameters
        ----------
        segmenter : kinelab.OnlineSegmenter
            The new stream's segmenter, with the same joints (:meth:`for_stream`: the
            points drawn stay those of the first).
        """
        _check_segmenter(segmenter)
        if list(segmenter.joints) != list(self.segmenter.joints):
            raise KinelabError("the new segmenter follows other joints than the live view's")
        self.segmenter = segmenter
        self.active.clear()
        self.started.clear()
        self.dependent.clear()
        if self._scene is not None:
            self._sent_time = None
            self._pending = True

    def update(self, events: Sequence[dict[str, Any]], /) -> None:
        """Apply events of :attr:`segmenter` (in the order emitted) and update the viewer."""
        for ev in events:
            kind, joint = ev.get("type"), str(ev.get("joint"))
            if kind == "start":
                self.started[joint] = float(ev["time"])
            elif kind == "peak":
                where = np.asarray(ev.get("predicted_position", ()), dtype=float)
                end = float(ev.get("predicted_end", math.nan))
                if where.shape == (3,) and np.isfinite(where).all() and math.isfinite(end):
                    self.active[joint] = dict(ev)
            elif kind == "attention":
                self.dependent = {str(j) for j in dict(ev.get("dependent") or {})}
            elif kind == "end":
                self.started.pop(joint, None)
                if joint in self.active:
                    peak = float(self.active[joint]["time"])
                    start = float(ev.get("start", -math.inf))
                    if start - 1e-9 <= peak <= float(ev["time"]) + 1e-9:
                        del self.active[joint]
            if kind in ("start", "peak", "attention", "end"):
                self._pending = True
        if self._scene is None:
            assert self.player is not None
            self.viewer.predictions = self.payload()
            self.player.show_time(self.segmenter.time)
            return
        now = float(self.segmenter.time)
        if self._pending and (
            self._sent_time is None or now - self._sent_time >= self._interval - 1e-9
        ):
            self._send()

    def payload(self) -> dict[str, Any]:
        """The ``predictions`` trait for the current state (see the class Notes).

        Returns
        -------
        dict
            One list per key, one item per prediction shown, sorted by ``emitted_at``.
        """
        keys = ("joint", "time", "emitted_at", "predicted_end", "position", "end", "shown_until")
        out: dict[str, Any] = {k: [] for k in keys}
        shown = [
            (joint, ev)
            for joint, ev in self.active.items()
            if joint in self._index and joint not in self.dependent
        ]
        matrix = self._scene.matrix if self._scene is not None else self._matrix
        for joint, ev in sorted(shown, key=lambda item: (item[1]["emitted_at"], item[0])):
            out["joint"].append(self._index[joint])
            out["time"].append(round(float(ev["time"]), 4))
            out["emitted_at"].append(math.floor(float(ev["emitted_at"]) * 1e4) / 1e4)
            out["predicted_end"].append(round(float(ev["predicted_end"]), 4))
            where = matrix @ np.asarray(ev["predicted_position"], dtype=float)
            out["position"].append([round(float(v), 4) for v in where])
            out["end"].append(None)
            out["shown_until"].append(None)
        return out

    def bells(self) -> dict[str, list]:
        """The bells in progress, as the ``bells`` of the ``live`` trait (:meth:`for_stream`).

        Returns
        -------
        dict
            Keys of :func:`kinelab.viz.webgl.bells_payload` (``joint`` as an index into the
            viewer's points; times in s), one item per joint whose ``start`` event came and
            whose ``end`` has not; ``kept`` False for the joints found dependent.
        """
        out = _no_bells()
        now = float(self.segmenter.time)
        for joint, start in sorted(self.started.items()):
            if joint not in self._index:
                continue
            peak = self.active.get(joint)
            if peak is None:  # rising: the bell's middle is now
                middle, end, speed = now, now + max(now - start, 1e-3), 0.0
            else:
                middle = float(peak["time"])
                end = max(float(peak["predicted_end"]), now)
                speed = float(peak.get("peak_speed") or 0.0)
            out["joint"].append(self._index[joint])
            out["start"].append(round(start, 4))
            out["middle"].append(round(min(middle, end), 4))
            out["end"].append(round(end, 4))
            out["peak"].append(round(speed, 4))
            out["kept"].append(joint not in self.dependent)
        return out

    def _send(self) -> None:
        assert self._scene is not None
        scene = self._scene
        frames = scene.recent()
        state = {
            "seq": self.updates + 1,
            "time": round(float(self.segmenter.time), 6),
            "frames": int(frames.shape[0]),
            "views": scene.views,
            "axes": scene.axes,
            "bells": self.bells(),
            "predictions": self.payload(),
        }
        with self.viewer.hold_sync():
            self.viewer.frames = frames.astype("<f4").tobytes()
            self.viewer.live = state
        self.updates += 1
        self._sent_time = float(self.segmenter.time)
        self._pending = False


def _check_segmenter(segmenter: Any) -> None:
    for needed in ("push", "close", "joints", "attention", "time"):
        if not hasattr(segmenter, needed):
            raise KinelabError(
                f"LiveAttention needs a kinelab.OnlineSegmenter, got {type(segmenter).__name__}"
            )


def _no_bells() -> dict[str, list]:
    return {k: [] for k in ("joint", "start", "middle", "end", "peak", "kept")}


class _LiveScene:
    """What the viewer of a stream draws: its points, bones, display frame and recent frames.

    The points are the segmenter's joints, then the markers that are not joints. The ring
    buffer holds the last ``capacity`` frames of every point (m, in the data frame).
    """

    def __init__(self, segmenter: Any, *, view: Any, trail: float, skeleton: Any) -> None:
        from kinelab.viz.scene import view_angles

        joints = [str(j) for j in segmenter.joints]
        markers = [str(m) for m in getattr(segmenter, "markers", joints)]
        extra = [k for k, m in enumerate(markers) if m not in set(joints)]
        self.joints = joints
        self.names = joints + [markers[k] for k in extra]
        self._extra = np.asarray(extra, dtype=np.int64)
        self._factor = 1e-3 if getattr(segmenter, "units", "m") == "mm" else 1.0
        self.rate = float(segmenter.rate)
        self.trail = trail
        frames = min(int(round(trail * self.rate)), int(DEFAULTS.live_trail_frames) - 1)
        self.capacity = max(1, frames + 1)
        self._ring = np.full((self.capacity, len(self.names), 3), np.nan)
        self._count = 0  # frames added in all
        self.matrix = np.eye(3)
        self.axes = ["x", "y", "z"]
        self._fixed = False
        named = ("front", "side", "top", "back", "left")
        if isinstance(view, str) and view not in named:
            raise KinelabError(f"view must be one of {', '.join(named)} or (azimuth, elevation)")
        self._view = view
        self.view = view if isinstance(view, str) else "custom"
        nothing = np.full((1, len(self.names), 3), np.nan)
        self.views = self._views(view_angles, nothing)
        self.edges = self._edges(segmenter, skeleton)

    def _views(self, view_angles: Any, display: np.ndarray) -> dict[str, list[float]]:
        named = ("front", "side", "top", "back", "left")
        chosen = [*named, "custom"] if not isinstance(self._view, str) else list(named)
        return {
            name: [
                round(float(v), 3)
                for v in view_angles(self._view if name == "custom" else name, self.names, display)
            ]
            for name in chosen
        }

    def _edges(self, segmenter: Any, skeleton: Any) -> list[list[int]]:
        index = {n: i for i, n in enumerate(self.joints)}
        if skeleton is None:
            pairs = _model_skeleton(segmenter)
        else:
            pairs = list(getattr(skeleton, "edges", skeleton))
        edges = []
        for pair in pairs:
            a, b = (str(v) for v in pair)
            if a in index and b in index:
                edges.append([index[a], index[b]])
        return edges

    def add(self, frames: np.ndarray, joints: np.ndarray) -> None:
        """Keep the last frames: ``frames`` (n, markers, 3) stream units, ``joints`` m."""
        n = frames.shape[0]
        keep = min(n, self.capacity)
        points = np.empty((keep, len(self.names), 3))
        points[:, : len(self.joints)] = joints[n - keep :]
        if self._extra.size:
            points[:, len(self.joints) :] = frames[n - keep :, self._extra] * self._factor
        slots = (self._count + (n - keep) + np.arange(keep)) % self.capacity
        self._ring[slots] = points
        self._count += n
        if not self._fixed:
            self._fix(joints)

    def _fix(self, joints: np.ndarray) -> None:
        """Choose the display frame and the views from the first push with a valid joint."""
        from kinelab.viz.scene import display_frame, view_angles

        if not np.isfinite(joints).all(axis=2).any():
            return
        matrix, axes = display_frame(self.joints, joints)
        self.matrix = np.asarray(matrix, dtype=float)
        self.axes = list(axes)
        self._fixed = True
        self.views = self._views(view_angles, self.recent())

    def recent(self) -> np.ndarray:
        """The frames kept, oldest first, in the display frame (m, points, 3) m."""
        m = min(self._count, self.capacity)
        slots = (self._count - m + np.arange(m)) % self.capacity
        return self._ring[slots] @ self.matrix.T

    def payload(self, title: str) -> dict[str, Any]:
        """The viewer's payload of a stream: no positions, the points' names and colours."""
        from kinelab.viz.style import joint_colours, point_style
        from kinelab.viz.webgl import _PROGRESS_LUT_SIZE, _SUBJECT_COLOURS, _hex, _subjects

        subject, subjects, prop = _subjects(self.joints, {})
        index_of = {name: k for k, name in enumerate(subjects)}
        for name in self.names[len(self.joints) :]:
            prefix = name.split(":", 1)[0].strip() if ":" in name else ""
            subject.append(index_of.get(prefix, -1))
            prop.append(True)
        colours = joint_colours(self.names)
        ramp = np.linspace(0.0, 1.0, _PROGRESS_LUT_SIZE)
        _, lut = point_style(np.ones(ramp.size, bool), np.ones(ramp.size), ramp)
        _, grey = point_style(np.zeros(1, bool), np.zeros(1), np.zeros(1))
        return {
            "format": "kinelab-viewer",
            "version": 1,
            "live": True,
            "title": title,
            "rule": "",
            "rate": self.rate,
            "t0": 0.0,
            "n": self.capacity,
            "joints": list(self.names),
            "subject": subject,
            "subjects": subjects,
            "subject_colours": [
                _SUBJECT_COLOURS[i % len(_SUBJECT_COLOURS)] for i in range(len(subjects))
            ],
            "prop": prop,
            "colours": [_hex(colours[n]) for n in self.names],
            "edges": [e for e in self.edges if not (prop[e[0]] or prop[e[1]])],
            "positions": None,
            "speed": None,
            "bells": _no_bells(),
            "views": self.views,
            "view": self.view,
            "axes": self.axes,
            "lut": [_hex(c) for c in lut],
            "grey": _hex(grey[0]),
            "trail": self.trail,
            "follow": False,
            "autoplay": False,
        }


def _model_skeleton(segmenter: Any) -> list[tuple[str, str]]:
    """The bones of the segmenter's joint model: its joint centres of one empty frame."""
    import warnings

    from kinelab.joint_centres import joint_centres, skeleton
    from kinelab.model.positions import make_positions

    model = str(getattr(segmenter, "joint_model", "markers"))
    if model == "markers":
        return []
    markers = [str(m) for m in segmenter.markers]
    empty = make_positions(
        np.full((1, len(markers), 3), np.nan), markers, float(segmenter.rate),
        units=str(segmenter.units),
    )  # fmt: skip
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return list(skeleton(joint_centres(empty, model=model)).edges)
    except Exception:  # noqa: BLE001 - a model that needs frames: no bones
        return []


def _number(value: Any) -> float | None:
    """A finite float, or None (e.g. ``cutoff="none"`` for an unfiltered speed)."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _threshold(value: Any) -> float | str | None:
    """A threshold of ``params``: ``"auto"``, a finite float, or None (the default)."""
    return "auto" if value == "auto" else _number(value)


def _shown(value: Any, params: dict[str, Any], key: str, fallback: float) -> float:
    """The number a threshold's slider shows.

    The value itself, or for ``"auto"`` the median of the values calibrated per joint
    (``params[key + "_by_joint"]``).
    """
    if value != "auto":
        return fallback if value is None else float(value)
    numbers = (_number(v) for v in dict(params.get(f"{key}_by_joint") or {}).values())
    used = [v for v in numbers if v is not None]
    return round(float(np.median(used)), 4) if used else fallback


def _threshold_text(params: dict[str, Any], key: str, unit: str) -> str:
    value = params.get(key)
    if value != "auto":
        return f"{value} {unit}"
    numbers = (_number(v) for v in dict(params.get(f"{key}_by_joint") or {}).values())
    used = [v for v in numbers if v is not None]
    if not used:
        return "auto"
    return f"auto ({min(used):.3f}–{max(used):.3f} {unit} by joint)"


def _auto_box(widgets: Any, what: str) -> Any:
    return widgets.Checkbox(
        value=False, description="auto", indent=False,
        tooltip=f"{what}: calibrated per joint (the slider shows their median)",
        layout=widgets.Layout(width="70px"),
    )  # fmt: skip


def _slider(
    widgets: Any,
    description: str,
    value: float | None,
    default: float,
    low: float,
    high: float,
    step: float,
    fmt: str,
    style: dict[str, str],
) -> Any:
    shown = default if value is None else value
    return widgets.FloatSlider(
        value=shown, min=min(low, shown), max=max(high, shown), step=step,
        description=description, continuous_update=False, readout_format=fmt,
        style=style,
    )  # fmt: skip


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")

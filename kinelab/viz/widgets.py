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
event until its ``end`` event.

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
        playback pauses or the user seeks, never per frame) and ``playing``.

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
    player : AttentionPlayer
    segmenter : kinelab.OnlineSegmenter
    active : dict of str to dict
        The ``peak`` event of each joint's movement in progress (joint name -> event as
        emitted: ``time``, ``emitted_at``, ``predicted_end`` in s, ``predicted_position``
        in m in the data frame), whether or not the joint is an attention point.
    dependent : set of str
        The joints found dependent by the last ``attention`` event (no prediction shown).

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
        for needed in ("push", "close", "joints", "attention", "time"):
            if not hasattr(segmenter, needed):
                raise KinelabError(
                    f"LiveAttention needs a kinelab.OnlineSegmenter, got {type(segmenter).__name__}"
                )
        self.player = player
        self.segmenter = segmenter
        self.active: dict[str, dict[str, Any]] = {}
        self.dependent: set[str] = set()
        self._index = {name: i for i, name in enumerate(player._names)}
        self._matrix = display_matrix(player.result)
        self.player.viewer.predictions = self.payload()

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
        self.update(events)
        return events

    def close(self) -> list[dict[str, Any]]:
        """End the stream (:meth:`kinelab.OnlineSegmenter.close`), show the state; the events."""
        events = self.segmenter.close()
        self.update(events)
        return events

    def update(self, events: Sequence[dict[str, Any]], /) -> None:
        """Apply events of :attr:`segmenter` (in the order emitted) and update the viewer."""
        for ev in events:
            kind, joint = ev.get("type"), str(ev.get("joint"))
            if kind == "peak":
                where = np.asarray(ev.get("predicted_position", ()), dtype=float)
                end = float(ev.get("predicted_end", math.nan))
                if where.shape == (3,) and np.isfinite(where).all() and math.isfinite(end):
                    self.active[joint] = dict(ev)
            elif kind == "attention":
                self.dependent = {str(j) for j in dict(ev.get("dependent") or {})}
            elif kind == "end" and joint in self.active:
                peak = float(self.active[joint]["time"])
                start = float(ev.get("start", -math.inf))
                if start - 1e-9 <= peak <= float(ev["time"]) + 1e-9:
                    del self.active[joint]
        self.player.viewer.predictions = self.payload()
        self.player.show_time(self.segmenter.time)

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
        for joint, ev in sorted(shown, key=lambda item: (item[1]["emitted_at"], item[0])):
            out["joint"].append(self._index[joint])
            out["time"].append(round(float(ev["time"]), 4))
            out["emitted_at"].append(math.floor(float(ev["emitted_at"]) * 1e4) / 1e4)
            out["predicted_end"].append(round(float(ev["predicted_end"]), 4))
            where = self._matrix @ np.asarray(ev["predicted_position"], dtype=float)
            out["position"].append([round(float(v), 4) for v in where])
            out["end"].append(None)
            out["shown_until"].append(None)
        return out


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

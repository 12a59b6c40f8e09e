"""The interactive attention-point player for Jupyter notebooks (ipywidgets).

:class:`AttentionPlayer` puts a :class:`kinelab.viz.animation.AttentionAnimator` behind
notebook controls:

- **playback**: a Play button (:class:`ipywidgets.Play`) linked to a frame slider, a
  playback-speed choice, and a view control (named views plus azimuth/elevation sliders);
- **research**: a pruning-rule dropdown fed by :func:`kinelab.pruning.rules` and sliders for
  the speed filter's cut-off, the rest speed and the minimum distance. Changing one
  re-runs :func:`kinelab.pipeline.segment` on the result's joints and updates the
  figure *in place*: the animator gets the new result
  (:meth:`kinelab.viz.animation.AttentionAnimator.set_result`: same 3-D axes and artists) and
  the timeline bars get new vertices; no new figure.

The figure is drawn off-screen (matplotlib's Agg canvas, no pyplot) and shown as a PNG in an
:class:`ipywidgets.Image`, so the player works with any notebook front end and needs no
interactive matplotlib backend; headless (e.g. under ``nbval``) the widgets display as text.

ipywidgets and matplotlib are imported here only: ``import kinelab`` does not import them.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS
from kinelab.viz.style import BAR_HALF_HEIGHT as _BAR_HALF_HEIGHT  # rows of plot_timeline

__all__ = ["AttentionPlayer", "PLAYBACK_SPEEDS", "VIEWS"]

#: Playback speeds offered (multiples of real time).
PLAYBACK_SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)

#: Named views offered by the view dropdown (see :func:`kinelab.viz.figures.view_angles`).
VIEWS = ("front", "side", "back", "left", "top")


# Figure layout (fractions of the figure): the stick figure above, the timeline below.
_LEFT, _RIGHT, _BOTTOM, _GAP, _TOP = 0.16, 0.97, 0.06, 0.05, 0.93


class AttentionPlayer:
    """Play a segmentation's attention points, and re-segment it with other settings.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to show (not modified). Re-segmentation starts from its joint
        centres (``result.joints``), so the joint model is kept.
    fps : float, default 10
        Frames per second of the animation (frame *i* shows time ``start + i / fps`` s);
        at playback speed 1 the Play widget advances one frame every ``1000 / fps`` ms.
    view : str or (float, float), default "front"
        Initial view: one of :data:`VIEWS` or ``(azimuth, elevation)`` in degrees.
    trail : float, default 0.3
        Length in s of the path drawn behind each active joint (0 for none).
    start, stop : float, optional
        First and last time shown, in s; default: the whole recording.
    truth : pandas.DataFrame, optional
        Known movements (columns ``joint, start, end`` in s, optionally ``peak``) drawn as
        hatched rows on the timeline.
    figsize : (float, float), default (6.4, 7.2)
        Figure size in inches.
    dpi : float, default 80
        Resolution of the PNG frames in dots per inch (lower is faster to play).

    Attributes
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation shown now (replaced when a research control changes).
    animator : kinelab.viz.animation.AttentionAnimator
        Draws the stick figure; kept for the player's lifetime (a re-segmentation passes
        the new result to its :meth:`~kinelab.viz.animation.AttentionAnimator.set_result`).
    figure : matplotlib.figure.Figure
        The one figure, kept for the player's lifetime.
    timeline_ax : matplotlib.axes.Axes
        The attention timeline; ``timeline_rows`` lists its joints, ``bars`` maps each to
        its :class:`~matplotlib.collections.PolyCollection` of kept bells.
    play, frame_slider, speed, view, azimuth, elevation : ipywidgets widgets
        Playback controls (``play.value`` and ``frame_slider.value`` are linked).
    rule, cutoff, rest_speed, min_distance : ipywidgets widgets
        Research controls (rule name; Hz; m/s; m).
    status : ipywidgets.HTML
        Bells found/kept, or the one-line error of a failed re-segmentation.
    image : ipywidgets.Image
        The current frame as PNG.
    widget : ipywidgets.VBox
        Everything, laid out; displaying the player displays it.
    renders : int
        Number of frames rendered so far.

    Notes
    -----
    Re-segmentation calls ``segment(result.joints, rule=..., cutoff=..., max_gap=...,
    rest_speed=..., min_distance=..., edges=..., **rule_params)`` with the result's own
    ``max_gap`` and ``edges``; the rule parameters kept are those of the previous rule
    that the new rule accepts (e.g. ``min_overlap``), the others take the new rule's
    defaults. The timeline rows are the joints with at least one bell; when they do not
    change (always the case for a rule change, since the rule only decides which bells
    are kept) the existing bar collections get new vertices, otherwise the timeline axes
    are cleared and drawn again. A failed re-segmentation (e.g. a user rule raising) leaves
    the current result in place and reports the error in :attr:`status`.

    Examples
    --------
    >>> import kinelab
    >>> from kinelab.viz.widgets import AttentionPlayer
    >>> seg = kinelab.segment(kinelab.synthetic_dancer(duration=3.0).positions)
    >>> player = AttentionPlayer(seg, fps=5)
    >>> player.frame_slider.value = 8            # t = 1.6 s
    >>> player.animator.frame, player.highlighted == seg.attention_at(1.6)
    (8, True)
    >>> player.rule.value = "none"               # keep every bell: re-segments
    >>> player.result.params["rule"]
    'none'
    """

    def __init__(
        self,
        result: Any,
        /,
        *,
        fps: float = 10.0,
        view: str | Sequence[float] = "front",
        trail: float = 0.3,
        start: float | None = None,
        stop: float | None = None,
        truth: Any = None,
        figsize: tuple[float, float] = (6.4, 7.2),
        dpi: float = 80.0,
    ) -> None:
        import ipywidgets as widgets
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from kinelab.pruning import rules

        for needed in ("joints", "bells", "speed", "skeleton", "params"):
            if not hasattr(result, needed):
                raise KinelabError(
                    f"AttentionPlayer needs a kinelab Segmentation (from kinelab.segment), "
                    f"got {type(result).__name__}"
                )
        self.result = result
        self.fps = float(fps)
        self.trail = trail
        self.start = start
        self.stop = stop
        self.truth = truth
        self.renders = 0
        self._busy = False  # True while controls are set programmatically

        self.figure = Figure(figsize=figsize, dpi=dpi)
        FigureCanvasAgg(self.figure)
        self.animator = self._new_animator(view)
        self.timeline_ax = self.figure.add_axes((_LEFT, _BOTTOM, _RIGHT - _LEFT, 0.2))
        self.timeline_rows: list[str] = []
        self.bars: dict[str, Any] = {}
        self._cursor: Any = None
        self._row_y: dict[str, float] = {}
        self._draw_timeline()

        n = self.animator.n_frames
        style = {"description_width": "initial"}
        self.play = widgets.Play(
            value=0, min=0, max=n - 1, step=1, interval=self._interval(1.0), description="play"
        )
        self.frame_slider = widgets.IntSlider(
            value=0, min=0, max=n - 1, step=1, description="frame", continuous_update=True,
            layout=widgets.Layout(width="55%"),
        )  # fmt: skip
        widgets.link((self.play, "value"), (self.frame_slider, "value"))
        self.speed = widgets.Dropdown(
            options=[(f"{s:g}×", s) for s in PLAYBACK_SPEEDS], value=1.0,
            description="speed", layout=widgets.Layout(width="140px"), style=style,
        )  # fmt: skip
        named = isinstance(view, str)
        self.view = widgets.Dropdown(
            options=[*VIEWS, "custom"], value=view if named and view in VIEWS else "custom",
            description="view", layout=widgets.Layout(width="160px"), style=style,
        )  # fmt: skip
        self.azimuth = widgets.FloatSlider(
            value=_wrap(self.animator.azim), min=-180.0, max=180.0, step=5.0,
            description="azimuth °", style=style,
        )  # fmt: skip
        self.elevation = widgets.FloatSlider(
            value=float(self.animator.elev), min=-90.0, max=90.0, step=5.0,
            description="elevation °", style=style,
        )  # fmt: skip

        params = result.params
        rate = float(params.get("rate") or result.joints.attrs.get("rate", 100.0))
        names = sorted(rules())
        current_rule = str(params.get("rule", DEFAULTS.rule))
        if current_rule not in names:
            names.insert(0, current_rule)
        self.rule = widgets.Dropdown(
            options=names, value=current_rule, description="pruning rule", style=style
        )
        self._settings: dict[str, Any] = {
            "rule": current_rule,
            "cutoff": _number(params.get("cutoff")),
            "rest_speed": _number(params.get("rest_speed")),
            "min_distance": _number(params.get("min_distance")),
        }
        top_cutoff = max(1.0, math.floor(0.45 * rate * 2) / 2)
        self.cutoff = _slider(
            widgets, "cutoff (Hz)", self._settings["cutoff"], DEFAULTS.cutoff, 1.0,
            min(20.0, top_cutoff), 0.5, ".1f", style,
        )  # fmt: skip
        self.rest_speed = _slider(
            widgets, "rest speed (m/s)", self._settings["rest_speed"], DEFAULTS.rest_speed,
            0.0, 0.2, 0.005, ".3f", style,
        )  # fmt: skip
        self.min_distance = _slider(
            widgets, "min distance (m)", self._settings["min_distance"], DEFAULTS.min_distance,
            0.0, 0.1, 0.005,
            ".3f", style,
        )  # fmt: skip
        self.status = widgets.HTML()
        self.image = widgets.Image(format="png")

        self.frame_slider.observe(self._on_frame, names="value")
        self.speed.observe(self._on_speed, names="value")
        self.view.observe(self._on_view, names="value")
        self.azimuth.observe(self._on_angles, names="value")
        self.elevation.observe(self._on_angles, names="value")
        for control in (self.rule, self.cutoff, self.rest_speed, self.min_distance):
            control.observe(self._on_setting, names="value")

        research = widgets.VBox(
            [
                widgets.HBox([self.rule, self.cutoff]),
                widgets.HBox([self.rest_speed, self.min_distance]),
                self.status,
            ]
        )
        self.widget = widgets.VBox(
            [
                widgets.HBox([self.play, self.frame_slider, self.speed]),
                widgets.HBox([self.view, self.azimuth, self.elevation]),
                self.image,
                widgets.HTML("<b>Segmentation settings</b> (re-run kinelab.segment)"),
                research,
            ]
        )
        self._report()
        self.render()

    # ------------------------------------------------------------------ display
    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        return self.widget._repr_mimebundle_(**kwargs)

    def __repr__(self) -> str:
        return (
            f"<AttentionPlayer: {self.animator.n_frames} frames at {self.fps:g} fps, "
            f"frame {self.animator.frame}, rule={self.result.params.get('rule')!r}>"
        )

    # ------------------------------------------------------------------ queries
    @property
    def frame(self) -> int:
        """The frame shown now."""
        return int(self.animator.frame)

    @property
    def time(self) -> float:
        """Time in s of the frame shown now."""
        return float(self.animator.times[self.animator.frame])

    @property
    def highlighted(self) -> list[str]:
        """Joints highlighted in the frame shown now (dataset order)."""
        row = self.animator.active[self.animator.frame]
        return [name for name, on in zip(self.animator.joints, row, strict=True) if on]

    def timeline_bars(self) -> dict[str, list[tuple[float, float]]]:
        """The bars drawn on the timeline: ``{joint: [(start, end), ...]}`` in s, sorted."""
        out: dict[str, list[tuple[float, float]]] = {}
        for name, collection in self.bars.items():
            spans = []
            for path in collection.get_paths():
                x = np.asarray(path.vertices[:, 0], dtype=float)
                spans.append((float(x.min()), float(x.max())))
            out[name] = sorted(spans)
        return out

    # ------------------------------------------------------------------ actions
    def show_frame(self, frame: int, /) -> None:
        """Show frame ``frame`` (also moves the slider and the Play widget)."""
        if self.frame_slider.value != frame:
            self.frame_slider.value = int(frame)  # triggers _on_frame
        else:
            self._goto(int(frame))

    def render(self) -> bytes:
        """Draw the figure and put it in :attr:`image`; return the PNG bytes."""
        buffer = io.BytesIO()
        self.figure.canvas.print_png(buffer)
        png = buffer.getvalue()
        self.image.value = png
        self.renders += 1
        return png

    def recompute(
        self,
        *,
        rule: str | None = None,
        cutoff: float | None = None,
        rest_speed: float | None = None,
        min_distance: float | None = None,
    ) -> Any:
        """Re-segment with new settings (None keeps the current one); redraw; return the result.

        Parameters
        ----------
        rule : str, optional
            A registered pruning rule (:func:`kinelab.pruning.rules`).
        cutoff : float, optional
            Cut-off of the speed filter, Hz.
        rest_speed : float, optional
            Rest speed, m/s.
        min_distance : float, optional
            Minimum distance of a sub-movement, m.

        Returns
        -------
        kinelab.pipeline.Segmentation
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
    def _interval(self, speed: float) -> int:
        return max(1, int(round(1000.0 / (self.fps * float(speed)))))

    def _new_animator(self, view: Any) -> Any:
        from kinelab.viz.animation import AttentionAnimator

        animator = AttentionAnimator(
            self.result, fps=self.fps, view=view, trail=self.trail, start=self.start,
            stop=self.stop, timeline=False, figure=self.figure,
        )  # fmt: skip
        return animator

    def _layout(self) -> None:
        """Place the stick figure above a timeline sized to its number of rows."""
        n_rows = max(1, len(self.timeline_ax.get_yticks()))
        height = float(np.clip(0.035 * (n_rows + 1), 0.12, 0.40))
        self.timeline_ax.set_position((_LEFT, _BOTTOM, _RIGHT - _LEFT, height))
        low = _BOTTOM + height + _GAP
        self.animator.ax.set_position((0.0, low, 1.0, _TOP - low))

    def _rows(self) -> list[str]:
        bells = self.result.bells
        with_bells = set(bells["joint"].astype(str)) if len(bells) else set()
        return [name for name in self.animator.joints if name in with_bells]

    def _kept_spans(self, name: str) -> list[tuple[float, float]]:
        bells = self.result.bells
        rows = bells.loc[bells["kept"].to_numpy(dtype=bool) & (bells["joint"] == name)]
        return [(float(s), float(e)) for s, e in zip(rows["start"], rows["end"], strict=True)]

    def _draw_timeline(self) -> None:
        """Update the bars in place when the rows are unchanged; else draw the axes again."""
        rows = self._rows()
        if rows == self.timeline_rows and self.bars:
            for name in rows:
                y = self._row_y[name]
                y0, y1 = y - _BAR_HALF_HEIGHT, y + _BAR_HALF_HEIGHT
                verts = [[(s, y0), (s, y1), (e, y1), (e, y0)] for s, e in self._kept_spans(name)]
                self.bars[name].set_verts(verts)
            self._layout()
            return
        from kinelab.viz.figures import plot_timeline

        ax = self.timeline_ax
        ax.cla()
        drawn = plot_timeline(
            self.result, truth=self.truth, joints=rows, ax=ax, show_overlap=False, title=None,
            legend=False,
        )  # fmt: skip
        times = self.animator.times
        ax.set_xlim(times[0], max(times[-1], times[0] + 1e-6))
        ax.xaxis.label.set_fontsize(8)
        ax.tick_params(axis="x", labelsize=7)
        self._cursor = ax.axvline(times[self.animator.frame], color="k", lw=1.2, zorder=5)
        self.timeline_rows = rows
        self.bars = dict(drawn.artists["bars"])
        self._row_y = {k: float(v) for k, v in drawn.artists["rows"].items()}
        self._layout()

    def _goto(self, frame: int) -> None:
        self.animator.update(frame)
        t = float(self.animator.times[frame])
        if self._cursor is not None:
            self._cursor.set_xdata([t, t])
        self.render()

    def _report(self, error: str | None = None) -> None:
        bells = self.result.bells
        kept = int(bells["kept"].sum()) if len(bells) else 0
        params = self.result.params
        text = (
            f"rule <b>{params.get('rule')}</b>: {len(bells)} bells found, {kept} kept "
            f"(cutoff {params.get('cutoff')} Hz, rest speed {params.get('rest_speed')} m/s, "
            f"min distance {params.get('min_distance')} m)"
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
                if value is not None:
                    control.max = max(control.max, value)
                    control.min = min(control.min, value)
                    control.value = value
        finally:
            self._busy = False

    def _resegment(self, settings: dict[str, Any]) -> Any:
        from kinelab.pipeline import segment
        from kinelab.pruning import rule_parameters

        old = self.result
        params = old.params
        previous = dict(params.get("rule_params") or {})
        try:
            accepted = rule_parameters(settings["rule"])
            rule_params = {k: v for k, v in previous.items() if k in accepted}
            new = segment(
                old.joints, rule=settings["rule"], cutoff=settings["cutoff"],
                max_gap=params.get("max_gap", 0.1), rest_speed=settings["rest_speed"],
                min_distance=settings["min_distance"], edges=bool(params.get("edges", True)),
                **rule_params,
            )  # fmt: skip
        except Exception as error:  # noqa: BLE001 - a user's rule may raise anything
            self._sync_controls(self._settings)
            self._report(f"{type(error).__name__}: {error}")
            return old
        self._settings = settings
        self.result = new
        frame = self.animator.frame
        self.animator.set_result(new)  # same figure, 3-D axes, view and artists
        self._draw_timeline()
        self._report()
        self._goto(frame)
        return new

    # ------------------------------------------------------------------ callbacks
    def _on_frame(self, change: dict[str, Any]) -> None:
        self._goto(int(change["new"]))

    def _on_speed(self, change: dict[str, Any]) -> None:
        self.play.interval = self._interval(change["new"])

    def _on_view(self, change: dict[str, Any]) -> None:
        name = change["new"]
        if name == "custom":
            return
        from kinelab.model.positions import to_units
        from kinelab.viz.scene import view_angles

        joints = to_units(self.result.joints, "m")
        pos = np.asarray(joints["position"].transpose("time", "marker", "axis").values, float)
        display = pos @ self.animator.matrix.T
        azim, elev = view_angles(name, self.animator.joints, display)
        self._busy = True
        try:
            self.azimuth.value = _wrap(azim)
            self.elevation.value = float(elev)
        finally:
            self._busy = False
        self._apply_angles()

    def _on_angles(self, change: dict[str, Any]) -> None:
        if self._busy:
            return
        self._busy = True
        try:
            self.view.value = "custom"
        finally:
            self._busy = False
        self._apply_angles()

    def _apply_angles(self) -> None:
        self.animator.ax.view_init(elev=self.elevation.value, azim=self.azimuth.value)
        self.render()

    def _on_setting(self, change: dict[str, Any]) -> None:
        if self._busy:
            return
        settings = dict(self._settings)
        owner = change["owner"]
        for key in ("rule", "cutoff", "rest_speed", "min_distance"):
            if owner is getattr(self, key):
                settings[key] = change["new"]
        self._resegment(settings)


def _number(value: Any) -> float | None:
    """A finite float, or None (e.g. ``cutoff="none"`` for an unfiltered speed)."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _wrap(angle: float) -> float:
    return (float(angle) + 180.0) % 360.0 - 180.0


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

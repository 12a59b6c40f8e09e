"""The attention-point animation: a 3-D stick figure whose moving joints light up.

:class:`AttentionAnimator` builds the figure once — a 3-D stick figure on top, the attention
timeline (:func:`kinelab.viz.figures.plot_timeline`) below with a time cursor — and precomputes
everything each frame needs (positions in metres, point sizes and colours, trails, texts).
Its :meth:`~AttentionAnimator.update` then only moves existing artists, so a frame costs
one redraw. :func:`animate` wraps it in a :class:`matplotlib.animation.FuncAnimation`;
:func:`kinelab.viz.export.export_animation` renders it to HTML, GIF or MP4.

matplotlib is imported inside the functions only (``import kinelab`` stays pyplot-free).
"""

from __future__ import annotations

import functools
import inspect
import math
import operator
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS
from kinelab.viz.figures import (
    _kept_ranges,
    _listed,
    _overlap_spans,
    _rectangles,
    _result_colours,
    _timeline_rows,
    describe,
    plot_timeline,
)
from kinelab.viz.scene import (
    _bone_polyline,
    _check_result,
    _edges,
    _joint_names,
    _limits,
    _positions_m,
    _quiet_nan,
    _setup_3d,
    bell_state,
    display_frame,
    view_angles,
)
from kinelab.viz.style import (
    BAR_HALF_HEIGHT,
    BONE_COLOUR,
    OVERLAP_COLOUR,
    point_style,
    progress_key,
)

__all__ = ["AttentionAnimator", "animate"]

#: Most points drawn along one joint's trail (older samples are skipped evenly).
MAX_TRAIL_POINTS = 16

# Part of the figure (left, bottom, right, top) holding the recording/rule line and the key.
_KEY_RECT = (0.5, 0.85, 1.0, 1.0)


def _freeze_ticks(ax: Any) -> Any:
    """Replace an axes' tick machinery by the same ticks, drawn once into an image.

    matplotlib re-lays out every tick (label boxes, positions) on each draw, which costs
    about 0.8 ms per tick, and renders every text again (about 1 ms each). The animation's
    timeline never zooms, so its frame, ticks, tick labels, grid and x label are drawn once
    (:func:`_rasterised`) and shown as one image under the axes' live artists (bars,
    band, cursor); the axes keeps its data limits and transforms. Returns the image.
    """
    x0, x1 = sorted(ax.get_xlim())
    xticks = [x for x in ax.get_xticks() if x0 - 1e-9 <= x <= x1 + 1e-9]
    xfmt = ax.xaxis.get_major_formatter()
    xfmt.set_locs(xticks)
    xlabels = [xfmt(x, k) for k, x in enumerate(xticks)]
    ylabels = [
        (y, t.get_text()) for y, t in zip(ax.get_yticks(), ax.get_yticklabels(), strict=True)
    ]
    xlabel = ax.get_xlabel()
    grid_on = any(line.get_visible() for line in ax.xaxis.get_gridlines())
    ax.set_axis_off()
    ax.patch.set_visible(False)
    position, xlim, ylim = ax.get_position(), ax.get_xlim(), ax.get_ylim()

    def paint(figure: Any) -> None:
        from matplotlib.transforms import blended_transform_factory

        oax = figure.add_axes(position.bounds)
        oax.set_xlim(xlim)
        oax.set_ylim(ylim)
        oax.set_axis_off()
        along_x = blended_transform_factory(oax.transData, oax.transAxes)
        along_y = blended_transform_factory(oax.transAxes, oax.transData)
        tick = 0.035
        xs = np.repeat(np.asarray(xticks, float), 3)
        ys = np.tile([0.0, -tick, np.nan], len(xticks))
        oax.plot(xs, ys, color="k", lw=0.8, transform=along_x, clip_on=False)
        if grid_on and xticks:
            oax.plot(
                xs,
                np.tile([0.0, 1.0, np.nan], len(xticks)),
                color="0.8",
                lw=0.6,
                transform=along_x,
                zorder=0.5,
            )
        oax.plot(
            [0, 1, 1, 0, 0],
            [0, 0, 1, 1, 0],
            color="k",
            lw=0.8,
            transform=oax.transAxes,
            clip_on=False,
        )
        for x, label in zip(xticks, xlabels, strict=True):
            oax.text(x, -1.6 * tick, label, transform=along_x, ha="center", va="top", fontsize=7)
        for y, label in ylabels:
            oax.text(-0.012, y, label, transform=along_y, ha="right", va="center", fontsize=7)
        if xlabel:
            oax.text(0.5, -0.2, xlabel, transform=oax.transAxes, ha="center", va="top", fontsize=8)

    return _rasterised(ax.figure, (0.0, 0.0, 1.0, min(1.0, position.y1 + 0.01)), paint)


@functools.cache
def _snapshot_class() -> type:
    """A BboxImage copied pixel for pixel when drawn at the size it was made for."""
    from matplotlib.image import BboxImage

    class Snapshot(BboxImage):
        def set_data(self, A: Any) -> None:
            super().set_data(A)
            self._rows_up = np.ascontiguousarray(np.asarray(A, dtype=np.uint8)[::-1])

        def draw(self, renderer: Any) -> None:
            box = self.get_window_extent(renderer)
            h, w = self._rows_up.shape[:2]
            if not self.get_visible() or abs(box.width - w) > 0.5 or abs(box.height - h) > 0.5:
                super().draw(renderer)  # hidden, or another resolution: resample
                return
            gc = renderer.new_gc()
            renderer.draw_image(gc, round(box.x0), round(box.y0), self._rows_up)
            gc.restore()
            self.stale = False

    return Snapshot


def _rasterised(
    figure: Any, rect: Sequence[float], paint: Any, image: Any = None, zorder: float = 0.0
) -> Any:
    """Static artists drawn once, shown as one image: a text costs ~1 ms per frame, this ~0.3.

    ``paint(fig)`` draws into an off-screen figure of ``figure``'s size and resolution;
    the pixels inside ``rect`` (left, bottom, right, top in figure fractions) become a
    :class:`matplotlib.image.BboxImage` on ``figure`` at the same place, drawn at
    ``zorder`` among the figure's axes (``image``, when given, gets the new pixels
    instead). Saved at another dpi the image is resampled.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.transforms import Bbox, TransformedBbox

    off = Figure(figsize=figure.get_size_inches(), dpi=figure.dpi)
    off.patch.set_alpha(0.0)
    canvas = FigureCanvasAgg(off)  # (becomes off.canvas)
    paint(off)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    height, width = rgba.shape[:2]
    x0, y0, x1, y1 = rect
    c0, c1 = max(0, math.floor(x0 * width)), min(width, math.ceil(x1 * width))
    r0, r1 = max(0, math.floor((1 - y1) * height)), min(height, math.ceil((1 - y0) * height))
    ink = rgba[r0:r1, c0:c1, 3] > 0  # crop to what was drawn: less to composite per frame
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size:
        r0, r1, c0, c1 = r0 + rows[0], r0 + rows[-1] + 1, c0 + cols[0], c0 + cols[-1] + 1
    pixels = rgba[r0:r1, c0:c1].copy()
    box = Bbox.from_extents(c0 / width, 1 - r1 / height, c1 / width, 1 - r0 / height)
    if image is None:
        image = _snapshot_class()(
            TransformedBbox(box, figure.transFigure), interpolation="auto", origin="upper",
            zorder=zorder,
        )  # fmt: skip
        figure.add_artist(image)
    else:
        image.bbox = TransformedBbox(box, figure.transFigure)
    image.set_data(pixels)
    return image


class AttentionAnimator:
    """A precomputed attention-point animation whose frames are drawn by :meth:`update`.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to animate (not modified).
    fps : float, default 25
        Frames per second of the animation; frame *i* shows time
        ``start + i * speed / fps`` s.
    speed : float, default 1
        Playback speed, recording seconds per second of animation: 0.25 plays four times
        slower than real time (slow motion, four times as many frames), 2 twice as fast.
        The frame's time text says so (``t = 0.50 s  ×0.25``).
    view : str or (float, float), default "front"
        ``"front"``, ``"back"``, ``"side"``, ``"left"``, ``"top"`` or ``(azimuth,
        elevation)`` in degrees; see :func:`kinelab.viz.scene.view_angles` (the front is
        inferred from left/right shoulder or hip joints, with
        :data:`kinelab.viz.scene.DEFAULT_VIEW` as the fallback).
    trail : float, default 0.3
        Length in s of the path drawn behind each active joint (0 for none).
    start, stop : float, optional
        First and last time shown, in s; default: the whole recording.
    joints : str or iterable of str, optional
        Rows of the timeline; default: every joint with a kept bell.
    truth : pandas.DataFrame, optional
        Known movements drawn on the timeline (see :func:`kinelab.viz.figures.plot_timeline`).
    timeline : bool, default True
        Draw the timeline axes with a cursor below the stick figure.
    style : {"floor", "axes"}, default "floor"
        A floor grid under the lowest joint and no 3-D axes (cheap to redraw), or
        matplotlib's 3-D axes with ticks in m (about twice the drawing time).
    labels : bool, default True
        Write each highlighted joint's name beside it, in its joint colour.
    key : bool, default True
        Draw, top right, the recording and rule (:func:`kinelab.viz.figures.describe`) and the
        key of the highlight's size and colour (:func:`kinelab.viz.style.progress_key`).
    figsize : (float, float), default (6.4, 7.2)
        Figure size in inches (ignored when ``figure`` is given).
    dpi : float, default 100
        Figure resolution in dots per inch (ignored when ``figure`` is given).
    figure : matplotlib.figure.Figure, optional
        An empty figure to draw into (e.g. from ``pyplot.figure()`` or a widget);
        default: a new figure on the non-interactive Agg canvas (no pyplot).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The stick-figure axes (display frame, metres, z up).
    timeline_ax : matplotlib.axes.Axes or None
    result : kinelab.pipeline.Segmentation
        The segmentation shown (replaced by :meth:`set_result`).
    times : numpy.ndarray
        Time in s of each frame.
    n_frames : int
    joints : list of str
        The joints drawn, in the order of the scatter's points.
    active : numpy.ndarray of bool, shape (n_frames, joint)
        Which joints hold attention at each frame (``result.attention_at(times[i])``).
    sizes, colours : numpy.ndarray
        Per-frame point sizes (points²) and RGBA colours, shapes (n_frames, joint) and
        (n_frames, joint, 4).
    joint_colours : dict
        ``{joint: RGBA}`` of trails, labels and timeline bars
        (:func:`kinelab.viz.style.joint_colours` of the full joint list).
    artists : dict
        ``"skeleton"`` (Line3D), ``"points"`` (Path3DCollection), ``"trails"`` {joint:
        Line3D}, ``"labels"`` {joint: Text3D}, ``"time_text"``, ``"active_text"``,
        ``"missing_text"`` (Text: joints without data at the frame), ``"key"``
        (BboxImage or None: the recording and rule and the key, drawn once as an image),
        ``"cursor"`` (Line2D or None), ``"bars"`` {joint: PolyCollection} and
        ``"overlap"`` of the timeline.

    Notes
    -----
    Positions of frame *i* are those of the recording's frame nearest ``times[i]``.
    :meth:`update` only calls ``set_data_3d``, sets ``_offsets3d``, ``set_sizes``,
    ``set_facecolor`` (from precomputed arrays), ``set_text``, ``set_position_3d``,
    ``set_visible`` and ``set_xdata``: no artist is created and nothing is computed per
    frame. :meth:`set_result` recomputes those arrays for another segmentation of the same
    joints and updates the artists in place.

    Examples
    --------
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> anim = AttentionAnimator(segment(synthetic_dancer(duration=2).positions), fps=10)
    >>> anim.n_frames
    20
    >>> _ = anim.update(5)
    >>> anim.artists["time_text"].get_text()
    't = 0.50 s'
    """

    def __init__(
        self,
        result: Any,
        *,
        fps: float = DEFAULTS.animation_fps,
        speed: float = DEFAULTS.playback_speed,
        view: str | Sequence[float] = DEFAULTS.view,
        trail: float = DEFAULTS.trail,
        start: float | None = None,
        stop: float | None = None,
        joints: Iterable[str] | str | None = None,
        truth: Any = None,
        timeline: bool = True,
        style: str = "floor",
        labels: bool = True,
        key: bool = True,
        figsize: tuple[float, float] = (6.4, 7.2),
        dpi: float = 100.0,
        figure: Any = None,
    ) -> None:
        _check_result(result, "joints", "bells", "skeleton", "speed")
        fps = float(fps)
        if not (math.isfinite(fps) and fps > 0):
            raise KinelabError(f"fps must be a positive number of frames per second, got {fps}")
        speed = float(speed)
        if not (math.isfinite(speed) and speed > 0):
            raise KinelabError(f"speed must be a positive factor (0.25 = slow motion), got {speed}")
        trail = float(trail or 0.0)
        if not (math.isfinite(trail) and trail >= 0):
            raise KinelabError(f"trail must be a duration >= 0 in s, got {trail}")
        self.result = result
        self.fps = fps
        self.speed = speed
        self.trail = trail
        self._rows_arg = joints
        self._truth = truth
        self._labels_on = bool(labels)
        names = _joint_names(result)
        self.joints = names
        rec_times = np.asarray(result.joints["time"].values, dtype=float)
        self._rec_times = rec_times
        t0 = float(rec_times[0]) if start is None else float(start)
        t1 = float(rec_times[-1]) if stop is None else float(stop)
        if not (rec_times[0] - 1e-9 <= t0 <= t1 <= rec_times[-1] + 1e-9):
            raise KinelabError(
                f"start/stop must satisfy {rec_times[0]:g} <= start <= stop <= "
                f"{rec_times[-1]:g} s, got start={t0:g}, stop={t1:g}"
            )
        self.n_frames = int(math.floor((t1 - t0) * fps / speed + 1e-9)) + 1
        self.times = t0 + np.arange(self.n_frames) * speed / fps
        frame_of = np.rint(np.interp(self.times, rec_times, np.arange(rec_times.size)))
        self._source = frame_of.astype(int)

        # --- geometry and highlights, once ----------------------------------------------
        pos = _positions_m(result.joints)
        matrix, axis_labels = display_frame(names, pos)
        self.matrix = matrix
        display = self._compute(result)
        self.azim, self.elev = view_angles(view, names, display)
        source = self._source
        shown = display[source[0] : source[-1] + 1]

        # --- artists, once --------------------------------------------------------------
        if figure is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            figure = Figure(figsize=figsize, dpi=dpi)
            FigureCanvasAgg(figure)
        self.figure = figure
        if timeline:
            grid = figure.add_gridspec(
                2,
                1,
                height_ratios=[3.6, 1.0],
                hspace=0.08,
                left=0.16,
                right=0.97,
                top=0.93,
                bottom=0.07,
            )
            self.ax = figure.add_subplot(grid[0], projection="3d")
            self.timeline_ax = figure.add_subplot(grid[1])
        else:
            self.ax = figure.add_subplot(projection="3d")
            self.timeline_ax = None
        ax = self.ax
        with _quiet_nan():
            floor = float(np.nanmin(shown[..., 2])) if np.isfinite(shown).any() else None
        _setup_3d(ax, _limits(shown), axis_labels, self.azim, self.elev, style=style, floor=floor)
        (skeleton,) = ax.plot(*self._bones[0], color=BONE_COLOUR, lw=1.8, solid_capstyle="round")
        points = ax.scatter(
            *self._points[0],
            s=self.sizes[0],
            c=self.colours[0],
            depthshade=False,
            edgecolors="none",
        )
        time_text = figure.text(0.02, 0.975, self._time_text[0], fontsize=10, va="top")
        active_text = figure.text(0.02, 0.945, self._active_text[0], fontsize=9, va="top")
        missing_text = figure.text(
            0.02, 0.918, self._missing_text[0], fontsize=7.5, va="top", color="0.45"
        )
        self._key = None
        if key:
            self._key = _rasterised(figure, _KEY_RECT, self._paint_key, zorder=5.0)
        self.artists: dict[str, Any] = {
            "skeleton": skeleton,
            "points": points,
            "trails": {},
            "labels": {},
            "time_text": time_text,
            "active_text": active_text,
            "missing_text": missing_text,
            "key": self._key,
            "cursor": None,
            "bars": {},
            "overlap": None,
        }
        self._ticks_image: Any = None
        self._spare_trails: list[Any] = []
        self._spare_labels: list[Any] = []
        self._assign_artists()
        if self.timeline_ax is not None:
            self._draw_timeline()
        self.frame = 0

    def _paint_key(self, figure: Any) -> None:
        """The recording and rule, and the highlight's key (top right; see ``_KEY_RECT``)."""
        figure.text(
            0.98, 0.975, describe(self.result), fontsize=8, va="top", ha="right", color="0.35"
        )
        progress_key(figure, 0.8, 0.905)

    # ------------------------------------------------------------------ precomputation
    def _compute(self, result: Any) -> np.ndarray:
        """Per-frame arrays of ``result`` (positions, highlights, trails, texts).

        Returns the recording's positions in the display frame, (T_rec, J, 3) in m.
        """
        names = self.joints
        pos = _positions_m(result.joints)
        display = pos @ self.matrix.T  # (T_rec, J, 3) in m
        here = display[self._source]  # (F, J, 3)
        edges = _edges(result.skeleton, names)
        self._bones = np.ascontiguousarray(_bone_polyline(here, edges).transpose(0, 2, 1))
        self._points = np.ascontiguousarray(here.transpose(0, 2, 1))  # (F, 3, J)
        self.active, weight, progress = bell_state(result, self.times, names)
        self.sizes, self.colours = point_style(self.active, weight, progress)
        self.joint_colours = _result_colours(result)

        # trails: joints that ever hold attention; samples at the recording's rate
        rec_times = self._rec_times
        rate = float(result.joints.attrs.get("rate", 1.0 / np.median(np.diff(rec_times))))
        back = int(round(self.trail * rate))
        self._trails: dict[str, np.ndarray] = {}
        ever = [names[j] for j in np.flatnonzero(self.active.any(axis=0))]
        if back > 0:
            step = max(1, math.ceil(back / (MAX_TRAIL_POINTS - 1)))
            offsets = np.arange(0, back + 1, step)[::-1]
            idx = self._source[:, None] - offsets[None, :]  # (F, L)
            valid = idx >= 0
            idx = np.clip(idx, 0, None)
            for name in ever:
                j = names.index(name)
                path = display[idx, j]  # (F, L, 3)
                path[~(valid & self.active[:, j, None])] = np.nan
                self._trails[name] = np.ascontiguousarray(path.transpose(0, 2, 1))
        self._labelled = ever if self._labels_on else []
        self._label_xyz = self._label_positions(here, self._labelled)

        pace = "" if self.speed == 1 else f"  ×{self.speed:g}"
        self._time_text = [f"t = {t:.2f} s{pace}" for t in self.times]
        self._active_text = [
            "attention: " + (", ".join(n for n, on in zip(names, row, strict=True) if on) or "–")
            for row in self.active
        ]
        lost = ~np.isfinite(here).all(axis=2)  # (F, J)
        self._missing_text = [
            f"no data: {_listed([n for n, x in zip(names, row, strict=True) if x])}"
            if row.any()
            else ""
            for row in lost
        ]
        return display

    def _label_positions(self, here: np.ndarray, labelled: list[str]) -> np.ndarray:
        """Where each label goes, (F, 3, L) in m: at its joint, moved down out of the way.

        In each frame the active labels, from the highest joint down, are kept at least
        4.5 % of the body height apart vertically (so a hand's and a wrist's names do not
        print on top of each other); NaN where the joint is inactive or has no data.
        """
        if not labelled:
            return np.zeros((self.n_frames, 3, 0))
        cols = [self.joints.index(n) for n in labelled]
        xyz = here[:, cols, :].copy()  # (F, L, 3)
        on = self.active[:, cols] & np.isfinite(xyz).all(axis=2)
        xyz[~on] = np.nan
        with _quiet_nan():
            height = float(np.nanmax(here[..., 2]) - np.nanmin(here[..., 2]))
        gap = 0.045 * (height if np.isfinite(height) and height > 0 else 1.0)
        z = np.where(on, xyz[..., 2], -np.inf)
        order = np.argsort(-z, axis=1, kind="stable")  # highest first
        ranked = np.take_along_axis(z, order, axis=1)
        k = np.arange(len(cols))[None, :]
        placed = np.minimum.accumulate(ranked + k * gap, axis=1) - k * gap
        placed = np.where(np.isfinite(ranked), placed, np.nan)
        z_out = np.empty_like(placed)
        np.put_along_axis(z_out, order, placed, axis=1)
        xyz[..., 2] = z_out
        return np.ascontiguousarray(xyz.transpose(0, 2, 1))

    def _assign_artists(self) -> None:
        """Give each trail and label its artist, reusing the existing ones."""
        ax = self.ax
        pools = (
            ("trails", self._spare_trails, list(self._trails)),
            ("labels", self._spare_labels, list(self._labelled)),
        )
        for kind, spare, wanted in pools:
            current: dict[str, Any] = self.artists[kind]
            for name in [n for n in current if n not in wanted]:
                artist = current.pop(name)
                artist.set_visible(False)
                spare.append(artist)
            for name in wanted:
                if name in current:
                    continue
                colour = self.joint_colours[name]
                if spare:
                    artist = spare.pop()
                    artist.set_visible(True)
                elif kind == "trails":
                    (artist,) = ax.plot([], [], [], lw=2.2, alpha=0.75)
                else:
                    artist = ax.text(
                        0.0, 0.0, 0.0, f"   {name}", fontsize=8, fontweight="bold", zorder=4
                    )
                if kind == "trails":
                    artist.set_color(colour)
                else:
                    artist.set_text(f"   {name}")
                    artist.set_color(colour)
                current[name] = artist
            self.artists[kind] = {name: current[name] for name in wanted}
        art = self.artists
        self._label_index = {name: self._labelled.index(name) for name in art["labels"]}
        self._changed = tuple(
            a
            for a in (
                art["skeleton"],
                art["points"],
                *art["trails"].values(),
                *art["labels"].values(),
                art["time_text"],
                art["active_text"],
                art["missing_text"],
                art["cursor"],
            )
            if a is not None
        )

    # ------------------------------------------------------------------ timeline
    def _draw_timeline(self) -> None:
        """Draw the timeline (rows, bars, frozen ticks, cursor) into :attr:`timeline_ax`."""
        tax = self.timeline_ax
        drawn = plot_timeline(
            self.result, joints=self._rows_arg, truth=self._truth, ax=tax, title=None,
            legend=False,
        )  # fmt: skip
        tax.set_xlim(self.times[0], max(self.times[-1], self.times[0] + 1e-6))
        if self._ticks_image is not None:
            self._ticks_image.remove()
        self._ticks_image = _freeze_ticks(tax)
        cursor = tax.axvline(self.times[0], color="k", lw=1.2, zorder=5)
        self._timeline_rows = _timeline_rows(self.result, self._truth, self._rows_arg)
        self._row_y = dict(drawn.artists["rows"])
        self._overlap_height = max(len(self._row_y), 1)
        self.artists.update(
            {"cursor": cursor, "bars": dict(drawn["bars"]), "overlap": drawn["overlap"]}
        )
        self._assign_artists()

    def _update_timeline(self) -> None:
        """New bars for :attr:`result`: in place when the rows are the same, else redrawn."""
        rows = _timeline_rows(self.result, self._truth, self._rows_arg)
        if rows != self._timeline_rows:
            self.timeline_ax.cla()
            self._draw_timeline()
            return
        for name, bars in self.artists["bars"].items():
            y = self._row_y[name]
            ranges = _kept_ranges(self.result, name)
            bars.set_verts(_rectangles(ranges, y - BAR_HALF_HEIGHT, 2 * BAR_HALF_HEIGHT))
        spans = _overlap_spans(self.result, rows)
        band = self.artists["overlap"]
        if band is not None:
            band.set_verts(_rectangles(spans, -0.5, self._overlap_height))
        elif spans:
            self.artists["overlap"] = self.timeline_ax.broken_barh(
                spans, (-0.5, self._overlap_height), facecolors=OVERLAP_COLOUR, zorder=0
            )

    # ------------------------------------------------------------------ public
    @classmethod
    def with_pyplot(cls, result: Any, **kwargs: Any) -> AttentionAnimator:
        """An animator on a pyplot figure (for interactive backends and notebooks)."""
        import matplotlib.pyplot as plt

        own = inspect.signature(cls).parameters  # (the defaults written once, below)
        figsize = kwargs.pop("figsize", own["figsize"].default)
        dpi = kwargs.pop("dpi", own["dpi"].default)
        return cls(result, figure=plt.figure(figsize=figsize, dpi=dpi), **kwargs)

    def frame_at(self, t: float) -> int:
        """Index of the frame nearest time ``t`` (s), clipped to the animation."""
        i = np.rint((float(t) - self.times[0]) * self.fps / self.speed)
        return int(np.clip(i, 0, self.n_frames - 1))

    def set_result(self, result: Any, /) -> tuple[Any, ...]:
        """Show another segmentation of the same joints, reusing the figure and its artists.

        Recomputes the per-frame arrays (highlights, trails, labels, texts), updates the
        timeline's bars in place (redrawn in the same axes only when its rows change) and
        redraws the current frame. The 3-D axes, its view, the skeleton and the points are
        kept; trail and label artists are reused, made only for joints that need more.

        Parameters
        ----------
        result : kinelab.pipeline.Segmentation
            E.g. ``segment(animator.result.joints, rule="chain")``: the same joint names
            and time axis as the current result.

        Returns
        -------
        tuple
            The artists changed by the redraw of the current frame (as :meth:`update`).

        Raises
        ------
        kinelab.KinelabError
            If ``result`` is not a segmentation of the same joints and times.
        """
        _check_result(result, "joints", "bells", "skeleton", "speed")
        times = np.asarray(result.joints["time"].values, dtype=float)
        if _joint_names(result) != self.joints or times.shape != self._rec_times.shape:
            raise KinelabError(
                "set_result needs a segmentation of the same joints and frames "
                f"({len(self.joints)} joints, {self._rec_times.size} frames); make a new "
                "AttentionAnimator for another recording"
            )
        self.result = result
        self._compute(result)
        self._assign_artists()
        if self._key is not None:
            _rasterised(self.figure, _KEY_RECT, self._paint_key, image=self._key)
        if self.timeline_ax is not None:
            self._update_timeline()
        return self.update(self.frame)

    def update(self, frame: int) -> tuple[Any, ...]:
        """Show frame ``frame`` (0 ≤ frame < :attr:`n_frames`); return the changed artists.

        Only moves existing artists from precomputed data; draw the canvas afterwards
        (``figure.canvas.draw()``) or let :class:`~matplotlib.animation.FuncAnimation` do it.
        """
        i = operator.index(frame)
        if not 0 <= i < self.n_frames:
            raise KinelabError(f"frame {i} is out of range 0..{self.n_frames - 1}")
        art = self.artists
        art["skeleton"].set_data_3d(*self._bones[i])
        points = art["points"]
        here = self._points[i]
        points._offsets3d = tuple(here)
        points.set_sizes(self.sizes[i])
        points.set_facecolor(self.colours[i])
        points.stale = True
        for name, line in art["trails"].items():
            line.set_data_3d(*self._trails[name][i])
        where = self._label_xyz[i]
        for name, label in art["labels"].items():
            xyz = where[:, self._label_index[name]]
            on = not np.isnan(xyz[0])
            label.set_visible(on)
            if on:
                label.set_position_3d(xyz)
        art["time_text"].set_text(self._time_text[i])
        art["active_text"].set_text(self._active_text[i])
        art["missing_text"].set_text(self._missing_text[i])
        if art["cursor"] is not None:
            t = self.times[i]
            art["cursor"].set_xdata([t, t])
        self.frame = i
        return self._changed


def animate(
    result: Any,
    *,
    fps: float = DEFAULTS.animation_fps,
    view: str | Sequence[float] = DEFAULTS.view,
    trail: float = DEFAULTS.trail,
    start: float | None = None,
    stop: float | None = None,
    repeat: bool = True,
    figure: Any = None,
    **kwargs: Any,
) -> Any:
    """The attention-point animation as a :class:`matplotlib.animation.FuncAnimation`.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to animate.
    fps : float, default 25
        Frames per second (also the playback rate: one frame every 1000 / fps ms).
    view : str or (float, float), default "front"
        See :class:`AttentionAnimator`.
    trail : float, default 0.3
        Trail length behind active joints, in s.
    start, stop : float, optional
        Time range shown, in s.
    repeat : bool, default True
        Loop the animation.
    figure : matplotlib.figure.Figure, optional
        Figure to draw into; default: a new pyplot figure (so interactive backends and
        notebooks can play it, e.g. ``IPython.display.HTML(anim.to_jshtml())``).
    **kwargs
        Passed on to :class:`AttentionAnimator` (``joints``, ``truth``, ``timeline``,
        ``figsize``, ``dpi``).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        With ``.animator`` (the :class:`AttentionAnimator`). Keep a reference to it while
        it plays.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> seg = segment(reach_positions([Reach(0.2, 0.6, (0.2, 0.0, 0.0))], joints=["RHand"]))
    >>> anim = animate(seg, fps=5.0, figure=Figure())
    >>> type(anim).__name__, anim.animator.n_frames >= 5
    ('FuncAnimation', True)
    """
    from matplotlib.animation import FuncAnimation

    common: dict[str, Any] = {
        "fps": fps,
        "view": view,
        "trail": trail,
        "start": start,
        "stop": stop,
    }
    if figure is None:
        animator = AttentionAnimator.with_pyplot(result, **common, **kwargs)
    else:
        animator = AttentionAnimator(result, figure=figure, **common, **kwargs)
    anim = FuncAnimation(
        animator.figure,
        animator.update,
        frames=animator.n_frames,
        init_func=lambda: animator.update(0),
        interval=1000.0 / animator.fps,
        repeat=repeat,
        blit=False,
        cache_frame_data=False,
    )
    anim.animator = animator  # type: ignore[attr-defined]  # (documented under Returns)
    return anim

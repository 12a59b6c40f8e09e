"""Figures of a segmentation: speed bells, the attention timeline and the 3-D pose.

Every function takes ``ax=None`` (a new figure is made when it is None), never calls
``plt.show()`` and returns a :class:`PlotArtists` holding the figure, the axes and the
artists it drew, so a caller (or a test) can restyle or read them back.

matplotlib is imported inside the functions only: ``import kinelab`` never imports
``matplotlib.pyplot``.

Conventions shared with :mod:`kinelab.viz.animation`
------------------------------------------------
- Positions are shown in **metres** whatever the dataset's units.
- The display frame has its **z axis up**. The vertical axis of the data is inferred
  (:func:`display_frame`); when it is not z the axes are cyclically permuted (a rotation,
  so handedness is kept) and the axis labels name the data axes.
- ``view="front"`` looks at the body's front, inferred from left/right joint pairs
  (:func:`view_angles`).
- A highlighted (attention) point's size follows the bell's progress — smallest at its
  start and end, largest at its middle — and its colour runs through the ``plasma_r``
  colormap from yellow (start) through red (middle) to purple (end); other points are
  small and grey (:func:`bell_state`, :func:`point_style`, drawn as a key by
  :func:`progress_key`).
- Every joint has **one colour** in every figure, the animation and the notebook player:
  :func:`joint_colours` of the result's full joint list (right side warm, left cool,
  axial green/grey; fixed for the standard joint names), so it does not change when a
  re-segmentation changes which joints have bells.
- Titles name the recording and the pruning rule (:func:`describe`); ``title=None``
  leaves them out.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS
from kinelab.speed import valid_runs
from kinelab.viz.scene import (
    DEFAULT_VIEW,
    _bone_polyline,
    _check_result,
    _edges,
    _joint_names,
    _limits,
    _positions_m,
    _quiet_nan,
    _setup_3d,
    _square_axes,
    bell_state,
    display_frame,
    view_angles,
)
from kinelab.viz.style import (
    BAR_HALF_HEIGHT,
    BONE_COLOUR,
    JOINT_PALETTE,
    OVERLAP_COLOUR,
    joint_colours,
    point_style,
    progress_key,
)

if TYPE_CHECKING:
    from matplotlib.artist import Artist

__all__ = [
    "PlotArtists",
    "plot_speed_bells",
    "plot_timeline",
    "plot_pose",
    "joint_colours",
    "JOINT_PALETTE",
    "describe",
    "progress_key",
    "display_frame",
    "view_angles",
    "bell_state",
    "point_style",
    "DEFAULT_VIEW",
]


@dataclass
class PlotArtists:
    """What a plotting function made: the figure, the axes and named artists.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure drawn on.
    ax : matplotlib.axes.Axes
        The axes drawn on (3-D axes for :func:`plot_pose`).
    artists : dict
        Named artists (see each function); ``obj["name"]`` is ``obj.artists["name"]``.
    """

    figure: Any
    ax: Any
    artists: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> Any:
        return self.artists[key]


def _select_joints(requested: Iterable[str] | str, names: Sequence[str]) -> list[str]:
    if isinstance(requested, str):
        requested = [requested]
    chosen = [str(j) for j in requested]
    unknown = [j for j in chosen if j not in names]
    if unknown:
        raise KinelabError(f"unknown joint(s) {unknown}; this result has {list(names)}")
    return list(dict.fromkeys(chosen))


def _result_colours(result: Any) -> dict[str, tuple[float, float, float, float]]:
    """Joint colours of a result: :func:`joint_colours` of its full joint list."""
    return joint_colours(_joint_names(result))


def _new_axes(
    ax: Any, *, projection: str | None = None, figsize=(8.0, 4.0), layout: str | None = None
) -> tuple[Any, Any]:
    if ax is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=figsize, layout=layout)
        ax = fig.add_subplot(projection=projection) if projection else fig.add_subplot()
        return fig, ax
    if projection == "3d" and getattr(ax, "name", "") != "3d":
        raise KinelabError("plot_pose needs 3-D axes: fig.add_subplot(projection='3d')")
    return ax.figure, ax


def describe(result: Any) -> str:
    """One line naming a result's recording and pruning rule, for figure titles.

    Examples
    --------
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> describe(segment(synthetic_dancer(duration=2).positions))
    'synthetic_dancer(seed=0) · rule lineage'
    """
    params = getattr(result, "params", None) or {}
    source = params.get("source") if isinstance(params, dict) else None
    joints = getattr(result, "joints", None)
    if not source and joints is not None:
        source = joints.attrs.get("source")
    parts = [str(source)] if source else []
    rule = params.get("rule") if isinstance(params, dict) else None
    if rule:
        parts.append(f"rule {rule}")
    return " · ".join(parts)


def _title(title: Any, automatic: str) -> str | None:
    """The title to draw: ``automatic`` for True, the string given, or None."""
    if title is True:
        return automatic
    if title is None or title is False:
        return None
    return str(title)


def _legend_place(fig: Any) -> dict[str, Any]:
    """Legend right of the axes when a layout engine makes room for it, else inside."""
    if fig.get_layout_engine() is not None:
        return {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "frameon": False,
                "borderaxespad": 0.0}  # fmt: skip
    return {"loc": "upper right", "framealpha": 0.85}


def _joined(what: str, context: str) -> str:
    return f"{what} — {context}" if context else what


def _listed(names: Sequence[str], most: int = 4) -> str:
    names = list(names)
    return ", ".join(names[:most]) + (f" and {len(names) - most} more" if len(names) > most else "")


# ---------------------------------------------------------------------------- figures
#: With ``notes="auto"``, one note per removed bell is written when at most this many
#: removed bells are shown (and the notes fit in :data:`NOTE_ROWS` rows); else a summary.
NOTES_ALL_MAX = 12
NOTE_ROWS = 3
_NOTE_FONTSIZE = 6.5


def _note_layout(
    ax: Any, items: list[tuple[float, float, str]], peak: float, fontsize: float
) -> tuple[list[int], float] | None:
    """Rows (0 = just above its bell) of notes so that none overlaps another, and ylim top.

    ``items`` are (x in s, top of the curves under the note in m/s, text). Sizes are
    estimated from the font size (0.62 em per character); None when the notes cannot
    fit in the axes' height.
    """
    pts = ax.figure.dpi / 72.0
    h, gap, pad = fontsize * 1.3 * pts, 2.0 * pts, 2.0 * pts
    widths = [(0.62 * fontsize * len(text) + 4.0) * pts for _, _, text in items]
    order = np.argsort([x for x, _, _ in items], kind="stable")
    box = ax.get_window_extent()
    height = box.height
    top = peak * 1.08
    levels = [0] * len(items)
    for _ in range(6):
        ax.set_ylim(0.0, top)
        to_px = ax.transData.transform
        placed: list[tuple[float, float, float, float]] = []
        for k in order:
            x, y, _ = items[k]
            xd, yd = to_px((x, y))
            for level in range(50):
                rect = (xd - widths[k] / 2, xd + widths[k] / 2, yd + gap + level * h)
                clash = any(
                    rect[0] < q[1] and q[0] < rect[1] and rect[2] < q[3] and q[2] < rect[2] + h
                    for q in placed
                )
                if not clash:
                    break
            placed.append((rect[0], rect[1], rect[2], rect[2] + h))
            levels[k] = level
        if max(q[3] for q in placed) <= box.y1 - pad:
            return levels, top
        need = []
        for (_, y, _), level in zip(items, levels, strict=True):
            room = height - pad - gap - (level + 1) * h
            if room <= 0.2 * height:
                return None
            need.append(y * height / room)
        top = max(top, max(need)) * 1.02
    return None


def plot_speed_bells(
    result: Any,
    joints: Iterable[str] | str | None = None,
    *,
    ax: Any = None,
    kept_alpha: float = 0.35,
    removed_alpha: float = 0.1,
    notes: str | bool | None = "auto",
    title: str | bool | None = True,
    legend: bool = True,
    submovements: Any = None,
) -> PlotArtists:
    """Speed of chosen joints over time with their bells (the paper's figure 2).

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to draw.
    joints : str or iterable of str, optional
        Joints to show; default: every joint with at least one bell (dataset order).
    ax : matplotlib.axes.Axes, optional
        Where to draw; default: a new 9 × 4 in figure (legend to the right of the axes).
    kept_alpha, removed_alpha : float, default 0.35 and 0.1
        Opacity (0-1) of the fill under kept and removed bells.
    notes : {"auto", "all", "summary", None}, default "auto"
        Which joint each removed bell depends on. ``"all"``: a short note "→ <joint>"
        above each removed bell, stacked so that no two overlap. ``"summary"``: per
        joint, in the legend, how many of its bells were removed and on which joints they
        depend. ``"auto"``: "all" for up to :data:`NOTES_ALL_MAX` removed bells shown,
        else "summary". None (or False): nothing. True means "auto".
    title : str or bool, default True
        True: "Joint speed and its bells — " + :func:`describe` (recording, rule); a
        string: that title; None or False: none.
    legend : bool, default True
        Draw the legend (right of the axes): each joint's colour and its kept/removed
        counts, and what the filled and faint bells mean. Without it, ``notes="summary"``
        is drawn as ``"all"``.
    submovements : pandas.DataFrame or True, optional
        Overlay minimum-jerk submovements (a :func:`kinelab.decompose` table; True: the
        result's own ``submovements``): each one's speed drawn thin under the measured
        speed, and the speed of their sum dashed.

    Returns
    -------
    PlotArtists
        ``artists``: ``"lines"`` {joint: Line2D of speed (m/s) vs time (s)},
        ``"fills"`` {bell index: PolyCollection under the bell, from start to end},
        ``"marks"`` {(joint, "kept" or "removed"): {"start"/"middle"/"end": Line2D}},
        ``"notes"`` {bell index: Text} for every removed bell shown (with "all" its own
        note, at its middle; with "summary" its joint's legend entry),
        ``"notes_mode"`` ("all", "summary" or None), ``"legend"`` (Legend or None); with
        ``submovements``, ``"submovements"`` {joint: [Line2D, ...]} and
        ``"submovement_sum"`` {joint: Line2D}.

    Notes
    -----
    Kept bells are filled at ``kept_alpha`` and their part of the curve drawn bold;
    removed ones are filled at ``removed_alpha`` with faint marks. Bell boundaries are
    vertical ticks (start, end) and the middle a dot, on the speed curve. Joint colours
    come from :func:`joint_colours` of the result's full joint list, as in every kinelab
    figure; a note has the colour of the removed bell's joint and names the joint its
    bell depends on.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> out = plot_speed_bells(segment(synthetic_dancer(duration=4).positions))
    >>> out["notes_mode"], sorted({t.get_text() for t in out["notes"].values()})
    ('all', ['→ RHand'])
    """
    _check_result(result, "speed", "bells", "joints")
    if notes is True:
        notes = "auto"
    elif notes is False:
        notes = None
    if notes not in ("auto", "all", "summary", None):
        raise KinelabError(f"notes must be 'auto', 'all', 'summary' or None, got {notes!r}")
    names = _joint_names(result)
    bells = result.bells
    if joints is None:
        with_bells = set(bells["joint"].astype(str)) if len(bells) else set()
        chosen = [n for n in names if n in with_bells]
    else:
        chosen = _select_joints(joints, names)
    colours = _result_colours(result)
    fig, ax = _new_axes(ax, figsize=(9.0, 4.0), layout="constrained")
    speed = result.speed
    t = np.asarray(speed["time"].values, dtype=float)
    shown = np.asarray(speed.sel(marker=chosen).transpose("time", "marker").values, float)
    lines: dict[str, Any] = {}
    fills: dict[Any, Any] = {}
    marks: dict[tuple[str, str], dict[str, Any]] = {}
    removed_rows: list[tuple[Any, str, str, int, float]] = []  # index, joint, dep, mid, top
    counts: dict[str, tuple[int, dict[str, int]]] = {}
    for name in chosen:
        colour = colours[name]
        v = np.asarray(speed.sel(marker=name).values, dtype=float)
        lines[name] = ax.plot(t, v, color=colour, lw=0.9, alpha=0.7, label=name)[0]
        rows = bells.loc[bells["joint"].astype(str) == name]
        for status, alpha in (("kept", 1.0), ("removed", 0.3)):
            sel = rows.loc[rows["kept"].to_numpy(dtype=bool) == (status == "kept")]
            if sel.empty:
                continue
            marks[(name, status)] = {}
            for part, marker, ms in (("start", "|", 9), ("middle", "o", 4), ("end", "|", 9)):
                idx = sel[f"{part}_index"].to_numpy(dtype=int)
                (mark,) = ax.plot(
                    t[idx],
                    v[idx],
                    ls="none",
                    marker=marker,
                    ms=ms,
                    mew=1.4,
                    color=colour,
                    alpha=alpha,
                    zorder=3,
                )
                marks[(name, status)][part] = mark
        n_kept = 0
        deps: dict[str, int] = {}
        for index, row in rows.iterrows():
            span = slice(int(row["start_index"]), int(row["end_index"]) + 1)
            kept = bool(row["kept"])
            fills[index] = ax.fill_between(
                t[span],
                0.0,
                v[span],
                where=np.isfinite(v[span]),
                color=colour,
                alpha=kept_alpha if kept else removed_alpha,
                lw=0,
                zorder=1,
            )
            if kept:
                n_kept += 1
                ax.plot(t[span], v[span], color=colour, lw=1.8, zorder=2)
                continue
            dep = str(row.get("dependent_on", "") or "")
            deps[dep] = deps.get(dep, 0) + 1
            mid = int(row["middle_index"])
            with _quiet_nan():  # above every curve shown, so kept peaks stay visible
                top = float(np.nanmax(shown[span])) if shown.size else float(v[mid])
            removed_rows.append((index, name, dep, mid, top if np.isfinite(top) else 0.0))
        counts[name] = (n_kept, deps)
    ax.set_xlim(t[0], t[-1])
    with _quiet_nan():
        peak = float(np.nanmax(shown)) if shown.size else float("nan")
    peak = peak if np.isfinite(peak) and peak > 0 else 1.0 / 1.08
    ax.set_ylim(0.0, peak * 1.08)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (m/s)")
    if not removed_rows or notes is None:
        mode = None
    elif not (legend and lines):
        mode = "all"  # the summary lives in the legend
    elif notes == "auto":
        mode = "all" if len(removed_rows) <= NOTES_ALL_MAX else "summary"
    else:
        mode = notes

    text = _title(title, _joined("Joint speed and its bells", describe(result)))
    if text:
        ax.set_title(text, fontsize=9)

    def draw_legend(mode: str | None) -> tuple[Any, dict[str, Any]]:
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        texts = []
        for name in chosen:
            n_kept, deps = counts[name]
            n_removed = sum(deps.values())
            label = f"{name}: {n_kept} kept" + (f", {n_removed} removed" if n_removed else "")
            if mode == "summary" and n_removed:
                on = sorted(deps.items(), key=lambda kv: (-kv[1], kv[0]))
                listed = ", ".join(f"{d or '?'}" + (f" {k}" if len(on) > 1 else "") for d, k in on)
                label += f",\ndepending on {listed}"
            texts.append(label)
        handles: list[Artist] = [Line2D([], [], color=colours[n], lw=2.0) for n in chosen]
        handles += [
            Patch(facecolor=(0.45, 0.45, 0.45, kept_alpha), edgecolor="0.6", lw=0.5),
            Patch(facecolor=(0.45, 0.45, 0.45, removed_alpha), edgecolor="0.6", lw=0.5),
        ]
        texts += [
            "kept bell: an attention point",
            "removed bell" + (" (→ joint it depends on)" if mode == "all" else ""),
        ]
        made = ax.legend(handles, texts, fontsize=7, **_legend_place(fig))
        return made, dict(zip(chosen, made.get_texts(), strict=False))

    made_legend, entry = draw_legend(mode) if legend and lines else (None, {})
    note_texts: dict[Any, Any] = {}
    if mode == "all":
        engine = fig.get_layout_engine()
        if engine is not None:  # place the axes first: the notes are laid out in pixels
            engine.execute(fig)
        items = [(float(t[mid]), top, f"→ {dep}" if dep else "removed")
                 for _, _, dep, mid, top in removed_rows]  # fmt: skip
        layout = _note_layout(ax, items, peak, _NOTE_FONTSIZE)
        crowded = layout is None or max(layout[0]) >= NOTE_ROWS
        if crowded and notes == "auto" and made_legend is not None:
            mode = "summary"
            made_legend, entry = draw_legend(mode)
            ax.set_ylim(0.0, peak * 1.08)
        else:
            levels, top = layout if layout is not None else ([0] * len(items), peak * 1.08)
            ax.set_ylim(0.0, top)
            for (index, joint, _, _, _), (x, y, text), level in zip(
                removed_rows, items, levels, strict=True
            ):
                note_texts[index] = ax.annotate(
                    text,
                    (x, y),
                    xytext=(0, 2.0 + level * _NOTE_FONTSIZE * 1.3),
                    textcoords="offset points",
                    ha="center",
                    va="bottom",
                    fontsize=_NOTE_FONTSIZE,
                    color=colours[joint],
                    alpha=0.9,
                )
    if mode == "summary":
        note_texts = {index: entry[joint] for index, joint, *_ in removed_rows}
    artists = {
        "lines": lines,
        "fills": fills,
        "marks": marks,
        "notes": note_texts,
        "notes_mode": mode,
        "legend": made_legend,
    }
    if submovements is not None and submovements is not False:
        artists.update(_draw_submovements(ax, result, submovements, chosen, colours, t))
    return PlotArtists(fig, ax, artists)


def _draw_submovements(
    ax: Any, result: Any, table: Any, chosen: list[str], colours: dict[str, Any], t: np.ndarray
) -> dict[str, Any]:
    """Each submovement's speed (thin) and the speed of their sum (dashed), per joint."""
    from kinelab.decompose import minimum_jerk_velocity, reconstruct

    if table is True:
        table = getattr(result, "submovements", None)
        if table is None:
            raise KinelabError("this result has no submovements: segment(..., level='submovement')")
    if not isinstance(table, pd.DataFrame):
        raise KinelabError("submovements must be a table from kinelab.decompose (or True)")
    parts: dict[str, list[Any]] = {}
    sums: dict[str, Any] = {}
    for name in chosen:
        rows = table[table["joint"].astype(str) == name]
        if rows.empty:
            continue
        parts[name] = [
            ax.plot(
                t,
                minimum_jerk_velocity(t, start=r.start, duration=r.duration, amplitude=r.amplitude),
                color=colours[name],
                lw=0.8,
                alpha=0.55,
                zorder=1.5,
            )[0]
            for r in rows.itertuples(index=False)
        ]
        total = np.linalg.norm(reconstruct(rows, t, joint=name), axis=1)
        sums[name] = ax.plot(t, total, color=colours[name], lw=1.2, ls="--", zorder=2.5)[0]
    return {"submovements": parts, "submovement_sum": sums}


def _timeline_rows(result: Any, truth: Any, joints: Iterable[str] | str | None) -> list[str]:
    """Rows of :func:`plot_timeline`: given joints, or those with a kept bell + truth's."""
    names = _joint_names(result)
    if joints is not None:
        return _select_joints(joints, names)
    bells = result.bells
    kept = bells.loc[bells["kept"].to_numpy(dtype=bool)] if len(bells) else bells
    truth_joints = [] if truth is None else [str(j) for j in truth["joint"].unique()]
    with_kept = set(kept["joint"].astype(str)) if len(kept) else set()
    chosen = [n for n in names if n in with_kept or n in truth_joints]
    return chosen + [j for j in truth_joints if j not in chosen]


def _kept_ranges(result: Any, name: str) -> list[tuple[float, float]]:
    """(start, duration) in s of each kept bell of joint ``name``."""
    bells = result.bells
    if not len(bells):
        return []
    sel = bells.loc[bells["kept"].to_numpy(dtype=bool) & (bells["joint"].astype(str) == name)]
    return [(float(a), float(b) - float(a)) for a, b in zip(sel["start"], sel["end"], strict=True)]


def _overlap_spans(result: Any, chosen: Sequence[str]) -> list[tuple[float, float]]:
    """(start, duration) in s of the times when two or more of ``chosen`` hold attention."""
    t = np.asarray(result.speed["time"].values, dtype=float)
    if len(chosen) < 2:
        return []
    active, _, _ = bell_state(result, t, chosen)
    first, stop = valid_runs(active.sum(axis=1) >= 2)
    last = stop - 1
    return [(float(t[a]), float(t[b] - t[a])) for a, b in zip(first, last, strict=True)]


def _rectangles(ranges: Sequence[tuple[float, float]], y0: float, height: float) -> list:
    """Vertices of broken_barh-like rectangles, for ``PolyCollection.set_verts``."""
    y1 = y0 + height
    return [[(x, y0), (x, y1), (x + w, y1), (x + w, y0)] for x, w in ranges]


def plot_timeline(
    result: Any,
    *,
    truth: pd.DataFrame | None = None,
    joints: Iterable[str] | str | None = None,
    ax: Any = None,
    show_overlap: bool = True,
    title: str | bool | None = True,
    legend: bool = True,
) -> PlotArtists:
    """One row per joint, one bar per kept bell from its start to its end.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to draw.
    truth : pandas.DataFrame, optional
        Known movements, columns ``joint, start, end`` (s) and optionally ``peak`` (s), e.g.
        :attr:`kinelab.synthetic.dancer.SyntheticRecording.truth`; drawn as a hatched row
        "<joint> truth" under each joint's row, peaks as black ticks.
    joints : str or iterable of str, optional
        Rows to show; default: every joint with a kept bell (dataset order), plus the
        joints of ``truth``.
    ax : matplotlib.axes.Axes, optional
        Where to draw; default: a new figure 9 in wide, 0.35 in per row.
    show_overlap : bool, default True
        Shade, in grey across all rows, the times when two or more of the shown joints
        hold attention at once (multi-joint regions).
    title : str or bool, default True
        True: "Attention points (kept bells) — " + :func:`describe`; a string: that
        title; None or False: none.
    legend : bool, default True
        Explain, right of the axes, the bars, the grey band and the truth rows drawn.

    Returns
    -------
    PlotArtists
        ``artists``: ``"bars"`` {joint: PolyCollection, one rectangle (start,
        end - start) per kept bell}, ``"truth_bars"`` and ``"truth_peaks"`` {joint: ...},
        ``"overlap"`` (PolyCollection or None), ``"rows"`` {row label: y},
        ``"legend"`` (Legend or None). Bars have the joints' :func:`joint_colours`.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> rec = synthetic_dancer(duration=4)
    >>> out = plot_timeline(segment(rec.positions), truth=rec.truth)
    >>> [row for row in out["rows"] if row.endswith("truth")]
    ['Head truth', 'RHand truth']
    """
    _check_result(result, "speed", "bells", "joints")
    if truth is not None:
        need = [c for c in ("joint", "start", "end") if c not in getattr(truth, "columns", ())]
        if need:
            raise KinelabError(f"truth table needs columns joint, start, end; missing {need}")
    truth_joints = [] if truth is None else [str(j) for j in truth["joint"].unique()]
    chosen = _timeline_rows(result, truth, joints)
    colours = _result_colours(result)
    n_rows = len(chosen) + (0 if truth is None else len(truth_joints))
    fig, ax = _new_axes(ax, figsize=(9.0, max(1.8, 0.35 * n_rows + 1.2)), layout="constrained")
    rows: dict[str, float] = {}
    bars: dict[str, Any] = {}
    truth_bars: dict[str, Any] = {}
    truth_peaks: dict[str, Any] = {}
    y = 0.0
    for name in chosen:
        colour = colours.get(name, (0.3, 0.3, 0.3, 1.0))
        rows[name] = y
        bars[name] = ax.broken_barh(
            _kept_ranges(result, name),
            (y - BAR_HALF_HEIGHT, 2 * BAR_HALF_HEIGHT),
            facecolors=colour,
            edgecolors="0.2",
            linewidths=0.5,
            zorder=2,
        )
        y += 1.0
        if truth is not None and name in truth_joints:
            label = f"{name} truth"
            rows[label] = y
            tr = truth.loc[truth["joint"].astype(str) == name]
            ranges = [
                (float(s), float(e) - float(s)) for s, e in zip(tr["start"], tr["end"], strict=True)
            ]
            truth_bars[name] = ax.broken_barh(
                ranges,
                (y - 0.3, 0.6),
                facecolors="none",
                edgecolors=colour,
                hatch="////",
                linewidths=0.8,
                zorder=2,
            )
            if "peak" in tr.columns:
                (truth_peaks[name],) = ax.plot(
                    tr["peak"].to_numpy(float),
                    np.full(len(tr), y),
                    ls="none",
                    marker="|",
                    ms=10,
                    mew=1.5,
                    color="k",
                    zorder=3,
                )
            y += 1.0
    overlap = None
    t = np.asarray(result.speed["time"].values, dtype=float)
    if show_overlap and len(chosen) > 1:
        spans = _overlap_spans(result, chosen)
        if spans:
            overlap = ax.broken_barh(
                spans, (-0.5, max(y, 1.0)), facecolors=OVERLAP_COLOUR, zorder=0
            )
    ax.set_yticks(list(rows.values()), list(rows), fontsize=8)
    ax.set_ylim(max(y, 1.0) - 0.5, -0.5)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time (s)")
    ax.grid(axis="x", alpha=0.3)
    text = _title(title, _joined("Attention points (kept bells)", describe(result)))
    if text:
        ax.set_title(text, fontsize=9)
    made_legend = None
    if legend:
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        entries: list[tuple[Artist, str]] = [
            (Patch(facecolor="0.6", edgecolor="0.2", lw=0.5), "kept bell: one movement")
        ]
        if overlap is not None:
            entries.append((Patch(facecolor=OVERLAP_COLOUR), "2 or more joints at once"))
        if truth_bars:
            entries.append(
                (Patch(facecolor="none", edgecolor="0.3", hatch="////", lw=0.8), "true movement")
            )
        if truth_peaks:
            entries.append(
                (Line2D([], [], ls="none", marker="|", ms=8, mew=1.5, color="k"), "true peak")
            )
        made_legend = ax.legend(*zip(*entries, strict=True), fontsize=7, **_legend_place(fig))
    return PlotArtists(
        fig,
        ax,
        {
            "bars": bars,
            "truth_bars": truth_bars,
            "truth_peaks": truth_peaks,
            "overlap": overlap,
            "rows": rows,
            "legend": made_legend,
        },
    )


def plot_pose(
    result: Any,
    t: float,
    *,
    ax: Any = None,
    markers: Iterable[str] | str | None = None,
    view: str | Sequence[float] = DEFAULTS.view,
    labels: bool = True,
    style: str = "axes",
    title: str | bool | None = True,
    key: bool | None = None,
) -> PlotArtists:
    """3-D stick figure at time ``t`` with that moment's attention points highlighted.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to draw.
    t : float
        Time in s; the pose is that of the nearest frame, the highlight that of ``t``.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        3-D axes to draw on; default: a new 4.8 × 6.4 in figure whose 3-D box fills its
        height.
    markers : str or iterable of str, optional
        Joints to draw; default: all. Skeleton edges are drawn between drawn joints.
    view : str or (float, float), default "front"
        See :func:`view_angles`.
    labels : bool, default True
        Write the highlighted joints' names beside them, in their :func:`joint_colours`.
    style : {"axes", "floor"}, default "axes"
        3-D axes with ticks in m, or no axes and a floor grid under the lowest joint.
    title : str or bool, default True
        True: the time, the attention joints, the joints without data at that frame and
        :func:`describe`; a string: that title; None or False: none.
    key : bool, optional
        Draw the :func:`progress_key` under the axes; default: only in a new figure.

    Returns
    -------
    PlotArtists
        ``artists``: ``"skeleton"`` (Line3D, NaN-separated bones), ``"points"``
        (Path3DCollection: one point per drawn joint, in the order of ``"joints"``;
        positions in m in the display frame, sizes and colours from
        :func:`point_style`), ``"joints"`` (list of str), ``"attention"`` (the highlighted
        joints = ``result.attention_at(t)`` ∩ drawn), ``"labels"`` {joint: Text},
        ``"missing"`` (drawn joints without a position at that frame, e.g. occluded),
        ``"matrix"`` (the display rotation, :func:`display_frame`), ``"key"``
        (:func:`progress_key` artists or None).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> result = segment(synthetic_dancer(duration=3).positions)
    >>> out = plot_pose(result, 0.8)
    >>> out["attention"], out["labels"]["RHand"].get_color() == joint_colours(
    ...     result.joint_names)["RHand"]
    (['RHand'], True)
    """
    _check_result(result, "joints", "bells", "skeleton")
    names = _joint_names(result)
    drawn = names if markers is None else _select_joints(markers, names)
    pos = _positions_m(result.joints)
    times = np.asarray(result.joints["time"].values, dtype=float)
    dt = (times[1] - times[0]) if times.size > 1 else 1.0
    t = float(t)
    if not (times[0] - dt / 2 <= t <= times[-1] + dt / 2):
        raise KinelabError(f"t = {t} s is outside the recording ({times[0]}-{times[-1]} s)")
    frame = int(np.clip(np.rint(np.interp(t, times, np.arange(times.size))), 0, times.size - 1))
    matrix, axis_labels = display_frame(names, pos)
    display = pos @ matrix.T
    cols = [names.index(n) for n in drawn]
    active, weight, progress = bell_state(result, [t], drawn)
    sizes, colours = point_style(active[0], weight[0], progress[0])
    here = display[frame, cols]
    own = ax is None
    fig, ax = _new_axes(ax, projection="3d", figsize=(4.8, 6.4))
    if own:
        _square_axes(ax, (0.0, 0.1, 1.0, 0.8))
    bones = _bone_polyline(here, _edges(result.skeleton, drawn))
    (skeleton_line,) = ax.plot(*bones.T, color=BONE_COLOUR, lw=1.8, solid_capstyle="round")
    points = ax.scatter(*here.T, s=sizes, c=colours, depthshade=False, edgecolors="none", zorder=3)
    attention = [n for n, on in zip(drawn, active[0], strict=True) if on]
    missing = [n for n, xyz in zip(drawn, here, strict=True) if not np.isfinite(xyz).all()]
    palette = _result_colours(result)
    texts = {}
    if labels:
        for n in attention:
            x, y, z = here[drawn.index(n)]
            texts[n] = ax.text(
                x, y, z, f"   {n}", fontsize=8, fontweight="bold", color=palette[n], zorder=4
            )
    azim, elev = view_angles(view, names, display)
    with _quiet_nan():
        floor = float(np.nanmin(display[..., 2])) if np.isfinite(display).any() else None
    _setup_3d(ax, _limits(display), axis_labels, azim, elev, style=style, floor=floor)
    lines = [f"t = {t:.2f} s — attention: {', '.join(attention) if attention else 'none'}"]
    if missing:
        lines.append(f"no data at this frame: {_listed(missing)}")
    context = describe(result)
    if context:
        lines.append(context)
    text = _title(title, "\n".join(lines))
    if text:
        ax.set_title(text, fontsize=9, linespacing=1.4)
    made_key = None
    if key or (key is None and own):
        made_key = progress_key(fig, 0.5, 0.042)
    return PlotArtists(
        fig,
        ax,
        {
            "skeleton": skeleton_line,
            "points": points,
            "joints": list(drawn),
            "attention": attention,
            "labels": texts,
            "missing": missing,
            "matrix": matrix,
            "key": made_key,
        },
    )

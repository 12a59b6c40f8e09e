"""3-D scene geometry: the display frame (metres, z up), named views, limits and bones.

Shared by :func:`kinelab.viz.figures.plot_pose`, :class:`kinelab.viz.animation.AttentionAnimator`
and the notebook player: :func:`display_frame` infers the vertical axis, :func:`view_angles`
the body's front, and :func:`bell_state` each joint's progress through its active bell.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import TracebackType
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.model.contracts import UNITS_TO_METRES

__all__ = ["display_frame", "view_angles", "bell_state", "DEFAULT_VIEW", "VIEW_ELEVATION"]


#: (azimuth, elevation) in degrees used by ``view="front"`` when the facing direction cannot
#: be inferred (no left/right joint pairs): an oblique view that shows all three axes.
DEFAULT_VIEW = (-60.0, 15.0)


#: Elevation, in degrees, of the named views "front", "back", "left" and "side".
VIEW_ELEVATION = 10.0


# ---------------------------------------------------------------------------- helpers
def _check_result(result: Any, *needs: str) -> None:
    missing = [name for name in needs if not hasattr(result, name)]
    if missing:
        raise KinelabError(
            f"expected a kinelab Segmentation (from kinelab.pipeline.segment); "
            f"{type(result).__name__} has no {', '.join(missing)}"
        )


def _joint_names(result: Any) -> list[str]:
    return [str(m) for m in result.joints["marker"].values]


def _positions_m(joints: Any) -> np.ndarray:
    """Joint positions as a float64 (time, joint, xyz) array in metres."""
    units = str(joints.attrs.get("units", "m"))
    if units not in UNITS_TO_METRES:
        raise KinelabError(f"joints dataset has unknown units {units!r}")
    pos = np.asarray(joints["position"].transpose("time", "marker", "axis").values, float)
    return pos * UNITS_TO_METRES[units]


_TOP = ("head",)


_BOTTOM = ("ankle", "toe", "foot", "heel", "pelvis", "hip")


def display_frame(names: Sequence[str], pos: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
    """The rotation that puts the body's vertical axis on display z, and the axis labels.

    Parameters
    ----------
    names : sequence of str
        Joint names.
    pos : numpy.ndarray
        Positions, shape (time, joint, 3), any length unit.

    Returns
    -------
    matrix : numpy.ndarray
        3 × 3 signed permutation with determinant +1: ``display = pos @ matrix.T``.
    labels : tuple of str
        Names of the data axes shown along display x, y, z (e.g. ``("z", "x", "y")``
        for y-up data, ``"-x"`` for a flipped axis).

    Notes
    -----
    The up vector is the mean of (head joints - lower-body joints) over time when joints
    named like ``*head*`` and ``*ankle*``/``*toe*``/``*hip*``/``*pelvis*`` exist; else
    the axis along which the joints spread most (median over time), assumed pointing
    up. The data axis nearest the up vector becomes display z, by a cyclic permutation of
    the axes (and a half-turn about display z when "up" is the negative direction).

    Examples
    --------
    >>> import numpy as np
    >>> pos = np.array([[[0, 0.9, 0], [0, 1.6, 0.0]]])  # y up
    >>> display_frame(["Pelvis", "Head"], pos)[1]
    ('z', 'x', 'y')
    """
    lower = [n.lower() for n in names]
    top = [i for i, n in enumerate(lower) if any(k in n for k in _TOP)]
    bottom = [i for i, n in enumerate(lower) if any(k in n for k in _BOTTOM)]
    up = None
    with np.errstate(invalid="ignore"), _quiet_nan():
        if top and bottom:
            v = np.nanmean(pos[:, top], axis=(0, 1)) - np.nanmean(pos[:, bottom], axis=(0, 1))
            if np.all(np.isfinite(v)) and np.linalg.norm(v) > 0:
                up = v
        if up is None:
            spread = np.nanmax(pos, axis=1) - np.nanmin(pos, axis=1)
            spread = np.nanmedian(spread, axis=0)
            spread = np.where(np.isfinite(spread), spread, 0.0)
            up = np.zeros(3)
            up[int(np.argmax(spread)) if np.any(spread > 0) else 2] = 1.0
    axis = int(np.argmax(np.abs(up)))
    sign = 1.0 if up[axis] >= 0 else -1.0
    # cyclic permutation bringing `axis` to display z: display k = data (axis + 1 + k) % 3
    order = [(axis + 1 + k) % 3 for k in range(3)]
    matrix = np.zeros((3, 3))
    for k, src in enumerate(order):
        matrix[k, src] = 1.0
    if sign < 0:  # half-turn about display x: flips display y and z, keeps handedness
        matrix[1:] *= -1.0
    labels = tuple(("-" if matrix[k, src] < 0 else "") + "xyz"[src] for k, src in enumerate(order))
    return matrix, labels


class _quiet_nan:
    """Silence numpy's 'Mean of empty slice' / 'All-NaN slice' RuntimeWarnings."""

    def __enter__(self) -> None:
        import warnings

        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self._cm.__exit__(exc_type, exc, traceback)


_PAIR_SWAPS = (("Right", "Left"), ("right", "left"), ("RIGHT", "LEFT"))


_PAIR_PREFERRED = ("shoulder", "sho", "hip", "asi", "clav", "upleg", "arm")


def _lateral_pairs(names: Sequence[str]) -> list[tuple[int, int]]:
    """Index pairs (right, left) of joints whose names differ only by side."""
    index = {n: i for i, n in enumerate(names)}
    pairs = []
    for name, i in index.items():
        partner = None
        for right, left in _PAIR_SWAPS:
            if right in name:
                partner = name.replace(right, left)
                break
        if partner is None and len(name) > 1 and name[0] in "Rr":
            partner = ("L" if name[0] == "R" else "l") + name[1:]
        if partner is None and len(name) > 2 and name[-2] in "_." and name[-1] in "Rr":
            partner = name[:-1] + ("L" if name[-1] == "R" else "l")
        if partner is not None and partner in index and partner != name:
            pairs.append((i, index[partner]))
    preferred = [p for p in pairs if any(k in names[p[0]].lower() for k in _PAIR_PREFERRED)]
    return preferred or pairs


def _front_direction(names: Sequence[str], display: np.ndarray) -> np.ndarray | None:
    """Horizontal unit vector the body faces, in display coordinates, or None."""
    pairs = _lateral_pairs(names)
    if not pairs:
        return None
    right = display[:, [p[0] for p in pairs]] - display[:, [p[1] for p in pairs]]
    with _quiet_nan():
        r = np.nanmean(right, axis=(0, 1))
    if not np.all(np.isfinite(r)):
        return None
    facing = np.array([-r[1], r[0], 0.0])  # up × right, up = display z
    norm = np.linalg.norm(facing)
    return facing / norm if norm > 1e-12 else None


def view_angles(
    view: str | Sequence[float], names: Sequence[str], display: np.ndarray
) -> tuple[float, float]:
    """Azimuth and elevation (degrees) of a named or explicit view.

    Parameters
    ----------
    view : str or (float, float)
        ``"front"``, ``"back"``, ``"side"`` (from the body's right), ``"left"``,
        ``"top"``, or an explicit ``(azimuth, elevation)`` in degrees, in the display
        frame (z up, see :func:`display_frame`).
    names : sequence of str
        Joint names (left/right pairs give the facing direction).
    display : numpy.ndarray
        Positions in the display frame, shape (time, joint, 3).

    Returns
    -------
    (float, float)
        ``(azimuth, elevation)`` for :meth:`mpl_toolkits.mplot3d.axes3d.Axes3D.view_init`.

    Notes
    -----
    The body's right is the mean over time of right-minus-left joint positions of pairs
    such as ``RShoulder``/``LShoulder``, ``RHip``/``LHip`` (``R``/``L`` prefixes,
    ``Right``/``Left`` anywhere, ``_R``/``_L`` suffixes; shoulders and hips preferred).
    Facing = up × right. The camera of ``"front"`` sits on the facing direction.
    Without such pairs, the named views are taken relative to :data:`DEFAULT_VIEW`.

    Examples
    --------
    >>> import numpy as np
    >>> display = np.array([[[0.0, -0.2, 1.4], [0.0, 0.2, 1.4]]])  # right at -y: faces +x
    >>> view_angles((30, 10), ["RShoulder", "LShoulder"], display)
    (30.0, 10.0)
    >>> azim, elev = view_angles("front", ["RShoulder", "LShoulder"], display)
    >>> round(azim) % 360, elev
    (0, 10.0)
    """
    if not isinstance(view, str):
        try:
            azim, elev = (float(v) for v in view)
        except (TypeError, ValueError):
            raise KinelabError(
                f"view must be 'front', 'back', 'side', 'left', 'top' or (azimuth, elevation) "
                f"in degrees, got {view!r}"
            ) from None
        return azim, elev
    facing = _front_direction(names, display)
    if facing is None:
        front_azim, front_elev = DEFAULT_VIEW
    else:
        front_azim, front_elev = math.degrees(math.atan2(facing[1], facing[0])), VIEW_ELEVATION
    named = {
        "front": (front_azim, front_elev),
        "back": (front_azim + 180.0, front_elev),
        "side": (front_azim - 90.0, front_elev),
        "right": (front_azim - 90.0, front_elev),
        "left": (front_azim + 90.0, front_elev),
        "top": (front_azim - 180.0, 90.0),
    }
    if view not in named:
        raise KinelabError(f"unknown view {view!r}; choose one of {sorted(named)} or (azim, elev)")
    azim, elev = named[view]
    return (azim + 180.0) % 360.0 - 180.0, elev


def _limits(
    display: np.ndarray, pad: float = 0.05, minimum: float = 0.2, ground: float = 0.45
) -> np.ndarray:
    """Axis limits (3, 2) in m around all positions, each at least ``minimum`` wide.

    The horizontal (display x, y) ranges are also at least ``ground`` × the vertical one,
    so a standing body gets a stage around it rather than a thin pillar of a box.
    """
    with _quiet_nan():
        lo = np.nanmin(display, axis=(0, 1))
        hi = np.nanmax(display, axis=(0, 1))
    lo = np.where(np.isfinite(lo), lo, -0.5)
    hi = np.where(np.isfinite(hi), hi, 0.5)
    width = np.maximum((hi - lo) * (1 + 2 * pad), minimum)
    width[:2] = np.maximum(width[:2], ground * width[2])
    centre, half = (lo + hi) / 2, width / 2
    return np.stack([centre - half, centre + half], axis=1)


def _nice_step(extent: float) -> float:
    """A round grid spacing (m) giving about four cells over ``extent`` m."""
    for step in (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0):
        if extent / step <= 5:
            return step
    return 10.0 ** math.ceil(math.log10(extent / 5))


def _floor_grid(limits: np.ndarray, floor: float) -> tuple[np.ndarray, float]:
    """NaN-separated polyline (N, 3) of a square grid on the plane z = floor."""
    (x0, x1), (y0, y1) = limits[0], limits[1]
    step = _nice_step(max(x1 - x0, y1 - y0))
    xs = np.arange(math.ceil(x0 / step), math.floor(x1 / step) + 1) * step
    ys = np.arange(math.ceil(y0 / step), math.floor(y1 / step) + 1) * step
    segments = [((x, y0), (x, y1)) for x in xs] + [((x0, y), (x1, y)) for y in ys]
    segments += [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1))]
    segments += [((x0, y1), (x0, y0))]
    out = np.full((3 * len(segments), 3), np.nan)
    for k, (a, b) in enumerate(segments):
        out[3 * k, :2], out[3 * k + 1, :2] = a, b
        out[3 * k : 3 * k + 2, 2] = floor
    return out, step


#: Part of the 3-D axes' square filled by the box: room for tick labels with
#: ``style="axes"``, nearly all of it with ``style="floor"``.
_FILL = {"axes": 0.88, "floor": 0.94}


#: An axis closer than this (|cos| of the angle) to the line of sight is seen end-on: its
#: ticks would all print on one spot, so they are hidden.
_END_ON = 0.94


def _view_vector(azim: float, elev: float) -> np.ndarray:
    a, e = math.radians(azim), math.radians(elev)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _fit_zoom(ax: Any, limits: np.ndarray, fill: float) -> float:
    """Zoom making the projected box fill ``fill`` of the axes' visible square.

    The 3-D axes draws in a square (clipped to it); the part of the square outside the
    figure (see :func:`_square_axes`) does not count.
    """
    import itertools

    from mpl_toolkits.mplot3d import proj3d

    corners = np.array(list(itertools.product(*limits)))
    x, y, _ = proj3d.proj_transform(*corners.T, ax.get_proj())
    half_w, half_h = float(np.max(np.abs(x))), float(np.max(np.abs(y)))
    view = ax.viewLim
    avail_x, avail_y = min(-view.x0, view.x1), min(-view.y0, view.y1)
    ax.apply_aspect()
    box, fig = ax.get_position(), ax.figure.transSubfigure
    if box.x0 < 0 or box.x1 > 1 or box.y0 < 0 or box.y1 > 1:
        inv = ax.transData.inverted()
        (lx, ly), (rx, ry) = inv.transform(fig.transform([(0.0, 0.0), (1.0, 1.0)]))
        avail_x = min(avail_x, -lx, rx)
        avail_y = min(avail_y, -ly, ry)
    ratios = [a / h for a, h in ((avail_x, half_w), (avail_y, half_h)) if h > 0]
    return fill * min(ratios) if ratios else 1.0


def _square_axes(ax: Any, rect: Sequence[float]) -> None:
    """Give ``ax`` a square as tall as ``rect`` (figure fractions), centred on it.

    A 3-D axes always draws in a square; in a portrait figure that square is limited by
    the figure's width and a standing body stays small. This square is as tall as the
    rectangle and may overhang the figure's sides, which only crops the empty margin
    beside the body (:func:`_fit_zoom` keeps the box inside the figure).
    """
    left, bottom, width, height = rect
    w_in, h_in = ax.figure.get_size_inches()
    side = height * h_in / w_in  # the square's width as a fraction of the figure width
    centre = left + width / 2
    ax.set_position((centre - side / 2, bottom, side, height))


def _setup_3d(
    ax: Any,
    limits: np.ndarray,
    labels: Sequence[str],
    azim: float,
    elev: float,
    style: str = "axes",
    floor: float | None = None,
    fill: float | None = None,
) -> dict[str, Any]:
    """Equal aspect ratio in metres, the view, and either axes or a floor grid.

    ``style="axes"``: matplotlib's 3-D axes with ticks in m (four at most per axis; the
    axis seen end-on gets none). ``style="floor"``: no axes; a square grid on the plane
    ``z = floor`` with its spacing written at a corner (much cheaper to draw, for
    animations). The box is zoomed to fill ``fill`` of the axes (default
    :data:`_FILL`).
    """
    if style not in ("axes", "floor"):
        raise KinelabError(f"style must be 'axes' or 'floor', got {style!r}")
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    aspect = tuple(limits[:, 1] - limits[:, 0])
    ax.set_box_aspect(aspect, zoom=1.0)
    ax.view_init(elev=elev, azim=azim)
    ax.set_proj_type("ortho")
    ax.set_box_aspect(aspect, zoom=_fit_zoom(ax, limits, _FILL[style] if fill is None else fill))
    made: dict[str, Any] = {}
    if style == "floor":
        ax.set_axis_off()
        z = limits[2, 0] if floor is None else floor
        grid, step = _floor_grid(limits, z)
        (made["floor"],) = ax.plot(*grid.T, color="0.8", lw=0.6, zorder=0)
        # the spacing, written under the grid's corner lowest-leftmost on the screen
        from mpl_toolkits.mplot3d import proj3d

        corners = np.array([(x, y, z) for x in limits[0] for y in limits[1]])
        sx, sy, _ = proj3d.proj_transform(*corners.T, ax.get_proj())
        x, y, _ = corners[int(np.argmin(sx + sy))]
        made["scale"] = ax.text(
            x, y, z, f"grid {step:g} m", fontsize=7, color="0.5", ha="left", va="top"
        )
        return made
    from matplotlib.ticker import MaxNLocator, NullLocator

    look = _view_vector(azim, elev)
    axes = (ax.xaxis, ax.yaxis, ax.zaxis)
    setters = (ax.set_xlabel, ax.set_ylabel, ax.set_zlabel)
    ax.tick_params(labelsize=7, pad=-1)
    for k, (axis, setter, label) in enumerate(zip(axes, setters, labels, strict=True)):
        axis.set_major_locator(MaxNLocator(4 if k == 2 else 3))
        if abs(look[k]) > _END_ON:  # seen end-on: ticks and grid would overprint
            axis.set_major_locator(NullLocator())
            setter("")
        else:
            setter(f"{label} (m)", fontsize=8, labelpad=-4)
    return made


def _edges(skeleton: Any, names: Sequence[str]) -> np.ndarray:
    """Skeleton edges as an (E, 2) int array of indices into ``names``."""
    index = {n: i for i, n in enumerate(names)}
    edges = getattr(skeleton, "edges", ()) if skeleton is not None else ()
    rows = [(index[a], index[b]) for a, b in edges if a in index and b in index]
    return np.array(rows, dtype=int).reshape(-1, 2)


def _bone_polyline(display: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Edges as one NaN-separated polyline: (..., 3 * E, 3) from (..., J, 3)."""
    a = display[..., edges[:, 0], :]
    b = display[..., edges[:, 1], :]
    gap = np.full_like(a, np.nan)
    return np.stack([a, b, gap], axis=-2).reshape(*display.shape[:-2], 3 * len(edges), 3)


def bell_state(
    result: Any, times: Any, names: Sequence[str] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each joint is in its kept bells at given times.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation (its kept bells: ``bells[bells.kept]``).
    times : array_like of float
        Times in s.
    names : sequence of str, optional
        Joints (columns); default: all joints of ``result``.

    Returns
    -------
    active : numpy.ndarray of bool, shape (time, joint)
        True where a kept bell spans the time (``start <= t <= end``, as
        :meth:`~kinelab.pipeline.Segmentation.attention_at`).
    weight : numpy.ndarray, shape (time, joint)
        0 at a bell's start and end, rising linearly to 1 at its middle; 0 when inactive.
    progress : numpy.ndarray, shape (time, joint)
        ``(t - start) / (end - start)`` in [0, 1]; NaN when inactive.

    Notes
    -----
    Where kept bells of one joint overlap (a chained movement shares a frame), the bell
    with the larger weight wins.

    Examples
    --------
    >>> from kinelab.pipeline import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> seg = segment(reach_positions([Reach(0.5, 1.0, (0.3, 0.0, 0.0))], joints=["RHand"]))
    >>> bell = seg.segments.iloc[0]
    >>> active, weight, progress = bell_state(seg, [0.1, bell["middle"]])
    >>> active[:, 0].tolist(), weight[:, 0].round(2).tolist(), round(float(progress[1, 0]), 2)
    ([False, True], [0.0, 1.0], 0.5)
    """
    t = np.atleast_1d(np.asarray(times, dtype=float))
    names = _joint_names(result) if names is None else list(names)
    column = {n: j for j, n in enumerate(names)}
    # which joints hold attention: the segmentation's own answer (attention_mask)
    mask = result.attention_mask(t)
    known = {str(m): k for k, m in enumerate(mask["marker"].values)}
    active = np.zeros((t.size, len(names)), dtype=bool)
    for j, name in enumerate(names):
        if name in known:
            active[:, j] = mask.values[:, known[name]]
    weight = np.full((t.size, len(names)), -1.0)
    progress = np.full((t.size, len(names)), np.nan)
    bells = result.bells
    kept = bells.loc[bells["kept"].to_numpy(dtype=bool)] if len(bells) else bells
    for row in kept.itertuples(index=False):
        col = column.get(str(row.joint))
        if col is None:
            continue
        start, middle, end = float(row.start), float(row.middle), float(row.end)
        inside = (t >= start) & (t <= end)
        if not inside.any():
            continue
        ti = t[inside]
        rise = (ti - start) / (middle - start) if middle > start else np.ones_like(ti)
        fall = (end - ti) / (end - middle) if end > middle else np.ones_like(ti)
        w = np.clip(np.where(ti <= middle, rise, fall), 0.0, 1.0)
        p = np.clip((ti - start) / (end - start), 0.0, 1.0) if end > start else ti * 0 + 0.5
        better = w > weight[inside, col]
        rows = np.flatnonzero(inside)[better]
        weight[rows, col] = w[better]
        progress[rows, col] = p[better]
    weight[~active] = 0.0
    return active, weight, progress

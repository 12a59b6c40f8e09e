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

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from kinelab.errors import KinelabError
from kinelab.model.contracts import UNITS_TO_METRES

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

#: (azimuth, elevation) in degrees used by ``view="front"`` when the facing direction cannot
#: be inferred (no left/right joint pairs): an oblique view that shows all three axes.
DEFAULT_VIEW = (-60.0, 15.0)

#: Elevation, in degrees, of the named views "front", "back", "left" and "side".
VIEW_ELEVATION = 10.0

#: Marker sizes (points²) of the pose scatter: grey points, highlighted points at a bell's
#: start/end and at its middle.
BASE_SIZE = 14.0
HIGHLIGHT_MIN_SIZE = 70.0
HIGHLIGHT_MAX_SIZE = 260.0
GREY = (0.55, 0.55, 0.55, 0.9)
BONE_COLOUR = "0.35"
PROGRESS_CMAP = "plasma_r"
_PROGRESS_RANGE = (0.05, 0.85)  # part of the colormap used from a bell's start to its end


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


def _select_joints(requested: Iterable[str] | str | None, names: Sequence[str]) -> list[str]:
    if isinstance(requested, str):
        requested = [requested]
    chosen = [str(j) for j in requested]  # type: ignore[union-attr]
    unknown = [j for j in chosen if j not in names]
    if unknown:
        raise KinelabError(f"unknown joint(s) {unknown}; this result has {list(names)}")
    return list(dict.fromkeys(chosen))


#: Fixed colour (hex) of each joint of the standard naming (``notes/pipeline.md``): the
#: subject's right in warm colours, the left in the mirrored cool ones, the axial joints in
#: greens and greys. Neighbours along a limb differ in hue (hand red, wrist magenta, elbow
#: orange, shoulder brown; hand blue, wrist purple, elbow cyan, shoulder indigo).
JOINT_PALETTE: dict[str, str] = {
    "Head": "#2ca02c",
    "Neck": "#7f7f7f",
    "Thorax": "#637939",
    "Pelvis": "#525252",
    "RShoulder": "#8c564b",
    "RElbow": "#ff7f0e",
    "RWrist": "#e7298a",
    "RHand": "#d62728",
    "RHip": "#b15928",
    "RKnee": "#f4a582",
    "RAnkle": "#a6761d",
    "RToe": "#f781bf",
    "LShoulder": "#393b79",
    "LElbow": "#17becf",
    "LWrist": "#9467bd",
    "LHand": "#1f77b4",
    "LHip": "#6baed6",
    "LKnee": "#5254a3",
    "LAnkle": "#4292c6",
    "LToe": "#01665e",
}

# Further colours of each family, for joints outside the standard naming.
_EXTRA = {
    "right": ("#e6550d", "#a50f15", "#fd8d3c", "#843c39", "#ad494a", "#d6616b", "#bd9e39"),
    "left": ("#3182bd", "#756bb1", "#08519c", "#9e9ac8", "#0570b0", "#8c6bb1", "#54278f"),
    "axial": ("#31a354", "#969696", "#006d2c", "#74c476", "#8c6d31", "#b5cf6b", "#252525"),
}


def _joint_side(name: str) -> str:
    """Side of a joint from its name: "right", "left" or "axial".

    A ``R``/``L`` prefix before a capital, digit or separator, a ``_R``/``_L`` suffix, or
    ``Right``/``Left`` anywhere in the name.
    """
    lower = name.lower()
    if "right" in lower:
        return "right"
    if "left" in lower:
        return "left"
    if len(name) > 1 and name[0] in "RL" and (name[1].isupper() or name[1] in "_.- 0123456789"):
        return "right" if name[0] == "R" else "left"
    if len(name) > 1 and name[0] in "rl" and name[1] in "_.-":
        return "right" if name[0] == "r" else "left"
    if len(name) > 2 and name[-2] in "_.-" and name[-1] in "RrLl":
        return "right" if name[-1] in "Rr" else "left"
    return "axial"


#: Colours of each family: its standard joints' colours, then the extra ones.
_FAMILY = {
    side: tuple(c for n, c in JOINT_PALETTE.items() if _joint_side(n) == side) + _EXTRA[side]
    for side in ("right", "left", "axial")
}


def _canonical(name: str) -> str | None:
    """The standard joint name ``name`` stands for (case-insensitive; ``Right``→``R``)."""
    key = name.replace("Right", "R").replace("Left", "L").replace("right", "R")
    key = key.replace("left", "L").lower()
    for known in JOINT_PALETTE:
        if known.lower() == key:
            return known
    return None


def _hex_rgba(colour: str) -> tuple[float, float, float, float]:
    value = colour.lstrip("#")
    return (*(int(value[k : k + 2], 16) / 255.0 for k in (0, 2, 4)), 1.0)  # type: ignore[return-value]


def joint_colours(names: Sequence[str]) -> dict[str, tuple[float, float, float, float]]:
    """One fixed colour per joint, from the joint's name and the result's full joint list.

    Parameters
    ----------
    names : sequence of str
        Every joint of the result (``result.joint_names``), not only the ones drawn: the
        mapping depends on this list only, so it stays the same when a re-segmentation
        changes which joints have bells.

    Returns
    -------
    dict
        ``{joint: (r, g, b, a)}``, distinct for up to 41 joints.

    Notes
    -----
    Joints of the standard naming (``Head``, ``RHand``, …, also spelt ``RightHand``) take
    their colour from :data:`JOINT_PALETTE`: right side warm, left side cool, axial green
    and grey. Any other joint gets a colour of its side's family (``R``/``L`` prefix,
    ``_R``/``_L`` suffix or ``Right``/``Left`` in the name; else axial), starting at a
    position given by a CRC-32 hash of its name and skipping colours already taken by
    other joints of the list; when its family is used up it takes any unused colour.

    Examples
    --------
    >>> c = joint_colours(["Head", "RHand", "LHand"])
    >>> c["RHand"] == joint_colours(["RHand"])["RHand"]
    True
    >>> [round(v, 2) for v in c["RHand"]]
    [0.84, 0.15, 0.16, 1.0]
    """
    import zlib

    unique = list(dict.fromkeys(str(n) for n in names))
    chosen: dict[str, str] = {}
    for name in unique:  # standard names first: they keep their colour whatever the list
        known = _canonical(name)
        if known is not None and JOINT_PALETTE[known] not in chosen.values():
            chosen[name] = JOINT_PALETTE[known]
    everything = list(dict.fromkeys(c for family in _FAMILY.values() for c in family))
    for name in unique:
        if name in chosen:
            continue
        used = set(chosen.values())
        family = _FAMILY[_joint_side(name)]
        h = zlib.crc32(name.encode("utf-8"))
        pick = None
        for pool in (family, everything):
            rotated = [pool[(h + k) % len(pool)] for k in range(len(pool))]
            pick = next((c for c in rotated if c not in used), None)
            if pick is not None:
                break
        chosen[name] = pick if pick is not None else family[h % len(family)]
    return {name: _hex_rgba(chosen[name]) for name in unique}


def _result_colours(result: Any) -> dict[str, tuple[float, float, float, float]]:
    """Joint colours of a result: :func:`joint_colours` of its full joint list."""
    return joint_colours(_joint_names(result))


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

    def __exit__(self, *exc: object) -> None:
        self._cm.__exit__(*exc)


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
    """
    t = np.atleast_1d(np.asarray(times, dtype=float))
    names = _joint_names(result) if names is None else list(names)
    column = {n: j for j, n in enumerate(names)}
    active = np.zeros((t.size, len(names)), dtype=bool)
    weight = np.full((t.size, len(names)), -1.0)
    progress = np.full((t.size, len(names)), np.nan)
    bells = result.bells
    kept = bells.loc[bells["kept"].to_numpy(dtype=bool)] if len(bells) else bells
    for row in kept.itertuples(index=False):
        j = column.get(str(row.joint))
        if j is None:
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
        better = w > weight[inside, j]
        rows = np.flatnonzero(inside)[better]
        weight[rows, j] = w[better]
        progress[rows, j] = p[better]
        active[inside, j] = True
    weight[~active] = 0.0
    return active, weight, progress


def point_style(
    active: np.ndarray, weight: np.ndarray, progress: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Marker sizes (points²) and RGBA colours of pose points from :func:`bell_state`.

    Parameters
    ----------
    active, weight, progress : numpy.ndarray
        As returned by :func:`bell_state` (any matching shapes).

    Returns
    -------
    sizes : numpy.ndarray, shape like ``active``
    colours : numpy.ndarray, shape ``active.shape + (4,)``

    Notes
    -----
    Inactive: :data:`BASE_SIZE`, :data:`GREY`. Active: size
    ``HIGHLIGHT_MIN_SIZE + (HIGHLIGHT_MAX_SIZE - HIGHLIGHT_MIN_SIZE) * weight`` and colour
    ``plasma_r(0.05 + 0.8 * progress)`` (yellow → red → purple).
    """
    from matplotlib import colormaps

    sizes = np.where(
        active, HIGHLIGHT_MIN_SIZE + (HIGHLIGHT_MAX_SIZE - HIGHLIGHT_MIN_SIZE) * weight, BASE_SIZE
    )
    lo, hi = _PROGRESS_RANGE
    shade = colormaps[PROGRESS_CMAP](lo + (hi - lo) * np.nan_to_num(progress, nan=0.0))
    colours = np.where(active[..., None], shade, np.asarray(GREY))
    return sizes.astype(float), colours.astype(float)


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


def progress_key(figure: Any, x: float, y: float, *, fontsize: float = 7.0) -> dict[str, Any]:
    """Draw the key of the highlighted points: their size and colour over one movement.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        Where to draw (figure-level artists: they never move with the axes).
    x, y : float
        Position (figure fractions) of the key's centre, at the height of its dots.
    fontsize : float, default 7
        Font size of its words, in points.

    Returns
    -------
    dict
        ``"dots"`` (CircleCollection: five points at 0, ¼, ½, ¾ and 1 of a movement,
        styled by :func:`point_style`) and ``"texts"`` (list of Text: a caption above the
        dots, "start", "peak speed" and "end" under them).
    """
    from matplotlib.collections import CircleCollection

    progress = np.linspace(0.0, 1.0, 5)
    sizes, colours = point_style(np.ones(5, bool), 1.0 - np.abs(2.0 * progress - 1.0), progress)
    w_in, h_in = figure.get_size_inches()
    x0, y0 = x * w_in, y * h_in  # inches
    step = 0.3
    xs = x0 + step * (np.arange(5) - 2)
    dots = CircleCollection(
        sizes, offsets=np.column_stack([xs, np.full(5, y0)]),
        offset_transform=figure.dpi_scale_trans, facecolors=colours, edgecolors="none",
    )  # fmt: skip
    figure.add_artist(dots)
    common = {"fontsize": fontsize, "ha": "center", "transform": figure.dpi_scale_trans}
    texts = [
        figure.text(
            x0,
            y0 + 0.14,
            "highlighted joint during one movement",
            color="0.25",
            va="bottom",
            **common,
        )  # fmt: skip
    ]
    for k, word in ((0, "start"), (2, "peak speed"), (4, "end")):
        texts.append(figure.text(xs[k], y0 - 0.14, word, color="0.35", va="top", **common))
    return {"dots": dots, "texts": texts}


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
        n_kept, deps = 0, {}
        for index, row in rows.iterrows():
            part = slice(int(row["start_index"]), int(row["end_index"]) + 1)
            kept = bool(row["kept"])
            fills[index] = ax.fill_between(
                t[part],
                0.0,
                v[part],
                where=np.isfinite(v[part]),
                color=colour,
                alpha=kept_alpha if kept else removed_alpha,
                lw=0,
                zorder=1,
            )
            if kept:
                n_kept += 1
                ax.plot(t[part], v[part], color=colour, lw=1.8, zorder=2)
                continue
            dep = str(row.get("dependent_on", "") or "")
            deps[dep] = deps.get(dep, 0) + 1
            mid = int(row["middle_index"])
            with _quiet_nan():  # above every curve shown, so kept peaks stay visible
                top = float(np.nanmax(shown[part])) if shown.size else float(v[mid])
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
        handles = [Line2D([], [], color=colours[n], lw=2.0) for n in chosen]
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


def _runs(flag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last index of each run of True in a 1-D bool array."""
    edges = np.diff(np.concatenate([[0], flag.astype(np.int8), [0]]))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1


#: Half the height of a timeline bar (row units) and the colour of the multi-joint band.
BAR_HALF_HEIGHT = 0.38
OVERLAP_COLOUR = (0.5, 0.5, 0.5, 0.18)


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
    first, last = _runs(active.sum(axis=1) >= 2)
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
        if name in truth_joints:
            label = f"{name} truth"
            rows[label] = y
            tr = truth.loc[truth["joint"].astype(str) == name]  # type: ignore[union-attr]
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

        entries = [(Patch(facecolor="0.6", edgecolor="0.2", lw=0.5), "kept bell: one movement")]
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
    view: str | Sequence[float] = "front",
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

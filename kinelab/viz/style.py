"""Colours and marker styles: one colour per joint everywhere, the bell-progress key.

:func:`joint_colours` gives every joint one colour in every figure, the animation and the
notebook player (right side warm, left cool, axial green/grey); :func:`point_style` sizes
and colours a highlighted point by its bell's progress (``plasma_r``), drawn as a key by
:func:`progress_key`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "JOINT_PALETTE",
    "joint_colours",
    "point_style",
    "progress_key",
    "BAR_HALF_HEIGHT",
    "OVERLAP_COLOUR",
    "BONE_COLOUR",
    "GREY",
]


#: Marker sizes (points²) of the pose scatter: grey points, highlighted points at a bell's
#: start/end and at its middle.
BASE_SIZE = 14.0


HIGHLIGHT_MIN_SIZE = 70.0


HIGHLIGHT_MAX_SIZE = 260.0


GREY = (0.55, 0.55, 0.55, 0.9)


BONE_COLOUR = "0.35"


PROGRESS_CMAP = "plasma_r"


_PROGRESS_RANGE = (0.05, 0.85)  # part of the colormap used from a bell's start to its end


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
    red, green, blue = (int(value[k : k + 2], 16) / 255.0 for k in (0, 2, 4))
    return (red, green, blue, 1.0)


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

    Examples
    --------
    >>> import numpy as np
    >>> sizes, colours = point_style(np.array([False, True]), np.array([0.0, 1.0]),
    ...                              np.array([np.nan, 0.5]))
    >>> sizes.tolist() == [BASE_SIZE, HIGHLIGHT_MAX_SIZE], colours.shape
    (True, (2, 4))
    """
    from matplotlib import colormaps

    sizes = np.where(
        active, HIGHLIGHT_MIN_SIZE + (HIGHLIGHT_MAX_SIZE - HIGHLIGHT_MIN_SIZE) * weight, BASE_SIZE
    )
    lo, hi = _PROGRESS_RANGE
    shade = colormaps[PROGRESS_CMAP](lo + (hi - lo) * np.nan_to_num(progress, nan=0.0))
    colours = np.where(active[..., None], shade, np.asarray(GREY))
    return sizes.astype(float), colours.astype(float)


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

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> key = progress_key(Figure(figsize=(4, 2)), 0.5, 0.1)
    >>> len(key["dots"].get_sizes()), [t.get_text() for t in key["texts"]][1:]
    (5, ['start', 'peak speed', 'end'])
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


#: Half the height of a timeline bar (row units) and the colour of the multi-joint band.
BAR_HALF_HEIGHT = 0.38


OVERLAP_COLOUR = (0.5, 0.5, 0.5, 0.18)

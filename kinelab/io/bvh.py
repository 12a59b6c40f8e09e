"""BVH (Biovision Hierarchy) reader: joint world positions by forward kinematics.

A BVH file has a HIERARCHY (a tree of joints, each with an OFFSET from its parent and a list
of CHANNELS) and a MOTION section (one line of channel values per frame). The reader
computes every joint's 3-D world position in every frame, so a BVH file loads like any
marker recording, with the joints as the ``marker`` coordinate.

Units
-----
BVH files do not say what length unit their numbers are in. ``read_bvh(..., units=...)``
names it (``"mm"``, ``"cm"``, ``"m"`` or ``"in"``) and ``scale`` multiplies the numbers
first, for files in an odd unit. Positions are returned in millimetres:
``position_mm = value * scale * (mm per unit)``. Without ``units`` the reader assumes
centimetres (the most common choice of exporters) and warns with
:class:`kinelab.KinelabWarning`. The CMU motion-capture database's BVH conversions keep the
ASF length unit of 1/0.45 inch, so read them with ``units="in", scale=1/0.45``.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from kinelab.errors import FileReadError, KinelabError, KinelabWarning, ValidationError
from kinelab.io.registry import register_reader
from kinelab.model.positions import make_positions

__all__ = ["read_bvh", "BVH_UNITS_TO_MM", "CHANNEL_NAMES"]

#: Length units accepted by ``read_bvh(units=...)`` and their size in millimetres.
BVH_UNITS_TO_MM: dict[str, float] = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}

#: The six BVH channel names (any subset, in any order, per joint).
CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")

# A sampling rate within this relative distance of a whole number of Hz is rounded to it
# (BVH stores 1/120 s as 0.0083333, i.e. 120.0005 Hz).
_RATE_ROUND_RTOL = 1e-4

_TOKEN = re.compile(r"[{}]|[^\s{}]+")
_MOTION = re.compile(r"^[ \t]*MOTION\b", re.MULTILINE)


@dataclass
class _Joint:
    name: str
    parent: int  # index in the joint list, -1 for a root
    line: int
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    channels: list[str] = field(default_factory=list)
    is_end: bool = False


def _sniff(head: bytes) -> bool:
    return head.lstrip(b"\xef\xbb\xbf \t\r\n").upper().startswith(b"HIERARCHY")


def _decode(raw: bytes) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _parse_hierarchy(path: Path, text: str) -> list[_Joint]:
    tokens = [
        (tok, lineno)
        for lineno, line in enumerate(text.splitlines(), start=1)
        for tok in _TOKEN.findall(line)
    ]
    if not tokens or tokens[0][0].upper() != "HIERARCHY":
        raise FileReadError(path, "not a BVH file (does not start with HIERARCHY)")
    joints: list[_Joint] = []
    stack: list[int] = []
    pos = 1

    def take(what: str) -> tuple[str, int]:
        nonlocal pos
        if pos >= len(tokens):
            raise FileReadError(path, f"HIERARCHY ends early: expected {what}")
        pos += 1
        return tokens[pos - 1]

    def number(what: str) -> float:
        tok, line = take(what)
        try:
            return float(tok)
        except ValueError:
            raise FileReadError(path, f"line {line}: expected {what}, got {tok!r}") from None

    def expect_brace(after: str) -> None:
        tok, line = take("'{'")
        if tok != "{":
            raise FileReadError(path, f"line {line}: expected '{{' after {after}, got {tok!r}")

    while pos < len(tokens):
        tok, line = take("a keyword")
        if tok in ("ROOT", "JOINT"):
            if tok == "ROOT" and stack:
                raise FileReadError(path, f"line {line}: ROOT inside another joint")
            if tok == "JOINT" and not stack:
                raise FileReadError(path, f"line {line}: JOINT outside a ROOT")
            if stack and joints[stack[-1]].is_end:
                raise FileReadError(path, f"line {line}: JOINT inside an End Site")
            name, _ = take(f"a name after {tok}")
            expect_brace(f"{tok} {name}")
            joints.append(_Joint(name, stack[-1] if stack else -1, line))
            stack.append(len(joints) - 1)
        elif tok == "End":
            site, _ = take("'Site'")
            if site != "Site" or not stack:
                raise FileReadError(path, f"line {line}: misplaced 'End {site}'")
            expect_brace("End Site")
            joints.append(_Joint("", stack[-1], line, is_end=True))
            stack.append(len(joints) - 1)
        elif tok == "OFFSET":
            if not stack:
                raise FileReadError(path, f"line {line}: OFFSET outside a joint")
            joints[stack[-1]].offset = np.array([number("an OFFSET value") for _ in range(3)])
        elif tok == "CHANNELS":
            if not stack or joints[stack[-1]].is_end:
                raise FileReadError(path, f"line {line}: CHANNELS outside a joint")
            count_tok, _ = take("the number of channels")
            if not count_tok.isdigit():
                raise FileReadError(path, f"line {line}: bad channel count {count_tok!r}")
            names = [take("a channel name")[0] for _ in range(int(count_tok))]
            bad = [n for n in names if n not in CHANNEL_NAMES]
            if bad or len(set(names)) != len(names):
                raise FileReadError(
                    path,
                    f"line {line}: bad CHANNELS {' '.join(names)} (each of "
                    f"{', '.join(CHANNEL_NAMES)} at most once)",
                )
            joints[stack[-1]].channels = names
        elif tok == "}":
            if not stack:
                raise FileReadError(path, f"line {line}: unmatched '}}'")
            stack.pop()
        else:
            raise FileReadError(path, f"line {line}: unexpected {tok!r} in HIERARCHY")
    if stack:
        raise FileReadError(path, f"HIERARCHY ends inside joint {joints[stack[-1]].name!r}")
    if not any(not j.is_end for j in joints):
        raise FileReadError(path, "HIERARCHY holds no joints")
    names = [j.name for j in joints if not j.is_end]
    dups = sorted(n for n, count in Counter(names).items() if count > 1)
    if dups:
        raise FileReadError(path, f"duplicate joint names: {', '.join(dups)}")
    return joints


def _parse_motion(path: Path, text: str, n_channels: int) -> tuple[np.ndarray, float]:
    lines = text.splitlines()
    header: dict[str, str] = {}
    index = 0
    while index < len(lines) and len(header) < 2:
        line = lines[index].strip()
        index += 1
        if not line:
            continue
        key, sep, value = line.partition(":")
        key = " ".join(key.split()).lower()
        if not sep or key not in ("frames", "frame time"):
            raise FileReadError(
                path, f"MOTION: expected 'Frames:' and 'Frame Time:' lines, got {line[:40]!r}"
            )
        header[key] = value.strip()
    if len(header) < 2:
        raise FileReadError(path, "MOTION: missing 'Frames:' or 'Frame Time:' line")
    try:
        n_frames = int(header["frames"])
        frame_time = float(header["frame time"])
    except ValueError:
        raise FileReadError(
            path, f"MOTION: bad Frames {header['frames']!r} or Frame Time {header['frame time']!r}"
        ) from None
    if n_frames < 1:
        raise FileReadError(path, f"MOTION: no frames (Frames: {n_frames})")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise FileReadError(path, f"MOTION: Frame Time must be > 0 s, got {frame_time!r}")
    body = "\n".join(lines[index:])
    try:
        values = np.array(body.split(), dtype=np.float64)
    except ValueError:
        bad = next(t for t in body.split() if not _is_float(t))
        raise FileReadError(path, f"MOTION: non-numeric value {bad[:20]!r}") from None
    expected = n_frames * n_channels
    if values.size != expected:
        rows = [len(line.split()) for line in lines[index:] if line.strip()]
        wrong = next((i for i, n in enumerate(rows) if n != n_channels), None)
        detail = (
            f"; frame {wrong + 1} has {rows[wrong]} values"
            if wrong is not None
            else f"; {len(rows)} complete frames"
        )
        raise FileReadError(
            path,
            f"MOTION: expected {n_frames} frames x {n_channels} channels = {expected} values, "
            f"found {values.size} (truncated?){detail}",
        )
    return values.reshape(n_frames, n_channels), frame_time


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _rate_from_frame_time(frame_time: float) -> float:
    rate = 1.0 / frame_time
    nearest = round(rate)
    if nearest > 0 and abs(rate - nearest) <= _RATE_ROUND_RTOL * rate:
        return float(nearest)
    return rate


def _axis_rotation(axis: str, degrees: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) about one coordinate axis, right-handed."""
    angle = np.deg2rad(degrees)
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((angle.size, 3, 3))
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    k = 3 - i - j
    out[:, k, k] = 1.0
    out[:, i, i] = c
    out[:, j, j] = c
    out[:, i, j] = -s
    out[:, j, i] = s
    return out


def _forward_kinematics(joints: list[_Joint], motion: np.ndarray) -> np.ndarray:
    """World positions (frames, joints, 3) in file units; vectorised over frames."""
    n_frames = motion.shape[0]
    positions = np.empty((n_frames, len(joints), 3))
    rotations: list[np.ndarray] = []  # world rotation of each joint (its parent's for an end)
    column = 0
    for index, joint in enumerate(joints):
        translation = np.broadcast_to(joint.offset, (n_frames, 3)).copy()
        local = None
        for name in joint.channels:
            values = motion[:, column]
            column += 1
            axis = "XYZ".index(name[0])
            if name.endswith("position"):
                translation[:, axis] += values
            else:
                rot = _axis_rotation(name[0], values)
                local = rot if local is None else local @ rot  # intrinsic: right-multiply
        if local is None:
            local = np.broadcast_to(np.eye(3), (n_frames, 3, 3))
        if joint.parent < 0:
            positions[:, index] = translation
            rotations.append(local)
        else:
            parent_rot = rotations[joint.parent]
            positions[:, index] = positions[:, joint.parent] + np.einsum(
                "fij,fj->fi", parent_rot, translation
            )
            rotations.append(parent_rot if joint.is_end else parent_rot @ local)
    return positions


def _end_site_names(joints: list[_Joint]) -> list[str]:
    taken = {j.name for j in joints if not j.is_end}
    names = []
    for joint in joints:
        if not joint.is_end:
            names.append(joint.name)
            continue
        base = f"{joints[joint.parent].name}_end"
        name, n = base, 1
        while name in taken:
            n += 1
            name = f"{base}{n}"
        taken.add(name)
        names.append(name)
    return names


@register_reader(
    "bvh",
    (".bvh",),
    sniff=_sniff,
    description="Biovision BVH skeleton animation (joint positions by forward kinematics)",
)
def read_bvh(
    path: Path,
    /,
    *,
    units: str | None = None,
    scale: float = 1.0,
    end_sites: bool = False,
) -> xr.Dataset:
    """Read a BVH file into joint world positions.

    Parameters
    ----------
    path : pathlib.Path
        The ``.bvh`` file.
    units : {"mm", "cm", "m", "in"}, optional
        Length unit of the file's OFFSET and position values (BVH does not record one).
        Default: assume ``"cm"`` and warn.
    scale : float, default 1.0
        Factor applied to the file's lengths before unit conversion (dimensionless), e.g.
        ``1 / 0.45`` with ``units="in"`` for CMU database conversions.
    end_sites : bool, default False
        Also return the End Site points, named ``<parent joint>_end``.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` in millimetres, one ``marker`` per joint in file
        order. ``rate`` is ``1 / Frame Time`` Hz, rounded to a whole number when within
        1e-4 (relative) of one (0.0083333 s → 120.0 Hz). Attributes: ``kind="joints"``;
        ``skeleton_parents`` and ``skeleton_children``, two parallel lists of joint names,
        one entry per bone (roots have no entry); ``bvh_units`` (unit assumed for the file),
        ``bvh_scale`` and ``bvh_frame_time`` (s, as written).

    Raises
    ------
    kinelab.FileReadError
        For a malformed HIERARCHY or MOTION section (the message gives the line or frame).

    Warns
    -----
    kinelab.KinelabWarning
        When ``units`` is not given.

    Notes
    -----
    Forward kinematics: each joint's local transform is the translation by its OFFSET plus
    its position channels, followed by its rotation channels composed in the order listed
    (intrinsic rotations, ``R = R1 @ R2 @ R3``, angles in degrees, right-handed axes). The
    global transform is the parent's global transform times the local one, so a joint's
    world position is ``p_parent + R_parent @ (offset + position channels)``. The
    computation is vectorised over frames and loops over joints only.

    Examples
    --------
    >>> import tempfile, pathlib, kinelab
    >>> text = '''HIERARCHY
    ... ROOT Hips
    ... { OFFSET 0 0 0 CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    ...   JOINT Spine { OFFSET 0 10 0 CHANNELS 3 Zrotation Xrotation Yrotation
    ...     End Site { OFFSET 0 5 0 } } }
    ... MOTION
    ... Frames: 2
    ... Frame Time: 0.0083333
    ... 0 0 0 0 0 0 0 0 0
    ... 0 0 0 90 0 0 0 0 0
    ... '''
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "chain.bvh"
    >>> _ = path.write_text(text)
    >>> ds = kinelab.load(path, units="cm")
    >>> ds.attrs["rate"], list(ds.marker.values)
    (120.0, ['Hips', 'Spine'])
    >>> ds.position.sel(marker="Spine").values.round(6)  # mm; 90 degrees about Z
    array([[   0.,  100.,    0.],
           [-100.,    0.,    0.]])
    """
    path = Path(path)
    assume_cm = units is None
    if assume_cm:
        units = "cm"  # warned about once the file has parsed (an unreadable file: one error)
    if units not in BVH_UNITS_TO_MM:
        raise KinelabError(
            f"{str(path)!r}: unknown BVH units {units!r}; choose one of "
            f"{', '.join(BVH_UNITS_TO_MM)}"
        )
    try:
        scale_f = float(scale)
    except (TypeError, ValueError):
        scale_f = float("nan")
    if not (np.isfinite(scale_f) and scale_f > 0):
        raise KinelabError(f"{str(path)!r}: scale must be a finite number > 0, got {scale!r}")

    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise FileReadError(path, f"cannot open: {exc.strerror or exc}") from exc
    text = _decode(raw)
    split = _MOTION.search(text)
    if split is None:
        if not _sniff(text[:64].encode("utf-8", errors="replace")):
            raise FileReadError(path, "not a BVH file (does not start with HIERARCHY)")
        raise FileReadError(path, "no MOTION section (truncated?)")
    joints = _parse_hierarchy(path, text[: split.start()])
    n_channels = sum(len(j.channels) for j in joints)
    if n_channels == 0:
        raise FileReadError(path, "HIERARCHY declares no CHANNELS")
    motion, frame_time = _parse_motion(path, text[split.end() :], n_channels)

    positions = _forward_kinematics(joints, motion) * (scale_f * BVH_UNITS_TO_MM[units])
    if assume_cm:
        import warnings

        warnings.warn(
            f"{str(path)!r}: BVH files do not record a length unit; assuming centimetres "
            "(pass units='mm'|'cm'|'m'|'in', and scale= for other units)",
            KinelabWarning,
            stacklevel=2,
        )
    names = _end_site_names(joints)
    keep = [i for i, j in enumerate(joints) if end_sites or not j.is_end]
    parents = [names[joints[i].parent] for i in keep if joints[i].parent >= 0]
    children = [names[i] for i in keep if joints[i].parent >= 0]
    try:
        return make_positions(
            positions[:, keep],
            [names[i] for i in keep],
            _rate_from_frame_time(frame_time),
            units="mm",
            source=path.name,
            format="bvh",
            attrs={
                "kind": "joints",
                "skeleton_parents": parents,
                "skeleton_children": children,
                "bvh_units": units,
                "bvh_scale": scale_f,
                "bvh_frame_time": frame_time,
            },
        )
    except ValidationError as exc:
        raise FileReadError(path, "; ".join(exc.problems)) from exc

"""Output folders and result files: the guards that nothing the user had is overwritten.

:func:`check_output_folder` refuses an output folder that is, or holds, an input;
:func:`write_result` writes a segmentation's ``segments.csv`` and ``params.json``
(atomically, :mod:`kinelab._atomic`). The command line, :mod:`kinelab.batch` and
:func:`kinelab.pipeline.segment_file` use them.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kinelab._atomic import atomic_path
from kinelab.errors import OutputError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "check_output_folder",
    "write_result",
    "events_table",
    "write_events",
    "joint_side",
    "OUTPUT_FILES",
    "SUBMOVEMENT_CSV_COLUMNS",
    "EVENT_CSV_COLUMNS",
]

#: The files :func:`write_result` writes, in this order.
OUTPUT_FILES = ("segments.csv", "params.json")
#: Columns of ``submovements.csv`` (``segment(..., level="submovement")``, the command
#: line's ``--submovements``): seconds, metres, m/s.
SUBMOVEMENT_CSV_COLUMNS = (
    "joint",
    "start",
    "peak",
    "end",
    "amplitude",
    "confidence",
    "duration",
    "peak_speed",
    "direction_x",
    "direction_y",
    "direction_z",
    "group",
    "unit",
    "evidence",
    "segment_start",
    "segment_end",
    "kept",
    "dependent_on",
)


def check_output_folder(out: Path, inputs: list[Path]) -> None:
    """Refuse an output folder that is an input file or holds one (nothing may be overwritten).

    Parameters
    ----------
    out : pathlib.Path
        The requested output folder.
    inputs : list of pathlib.Path
        The input recordings.

    Raises
    ------
    kinelab.OutputError
        If ``out`` is an existing file, an input file, or a folder that holds an input.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     trial = Path(tmp) / "trial.c3d"
    ...     _ = trial.write_bytes(b"")
    ...     check_output_folder(Path(tmp) / "out", [trial])      # a new folder beside: fine
    ...     check_output_folder(Path(tmp), [trial])
    Traceback (most recent call last):
    ...
    kinelab.errors.OutputError: ...
    """
    resolved = out.resolve()
    for path in inputs:
        src = path.resolve()
        if src == resolved:
            raise OutputError(f"{str(out)!r}: --out is the input file; choose an output folder")
        if src.parent == resolved:
            raise OutputError(
                f"{str(out)!r}: --out is the folder holding the input {path.name!r}; "
                "choose a separate output folder so that no input can be overwritten"
            )
    if out.exists() and not out.is_dir():
        raise OutputError(f"{str(out)!r}: --out exists and is not a folder")


def write_result(result: Any, out: Path, /, *, input: str | Path, **extra: Any) -> None:
    """Write ``segments.csv`` and ``params.json`` of a segmentation into ``out`` (atomically).

    A result of ``segment(..., level="submovement")`` also gets ``submovements.csv``
    (:data:`SUBMOVEMENT_CSV_COLUMNS`, one row per submovement). ``params.json`` is the
    result's ``params`` plus ``input`` (the recording's path); it is written last and an
    older one is removed first, so a ``params.json`` beside ``segments.csv`` always
    describes that table (an interrupted run leaves no mismatched pair).

    Parameters
    ----------
    result : kinelab.Segmentation
        The segmentation to write.
    out : pathlib.Path
        Output folder (created if missing).
    input : str or pathlib.Path
        The recording it was computed from (recorded in ``params.json``).
    **extra
        More JSON-serialisable entries of ``params.json`` (the command line's per-file
        choices such as ``subject``).

    Raises
    ------
    kinelab.OutputError
        As :meth:`kinelab.Segmentation.to_csv` (e.g. ``segments.csv`` would overwrite
        the input).

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> result = segment(reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0))], joints=["RHand"]))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_result(result, Path(tmp) / "out", input="reach.c3d")
    ...     sorted(p.name for p in (Path(tmp) / "out").iterdir())
    ...     json.loads((Path(tmp) / "out" / "params.json").read_text())["input"]
    ['params.json', 'segments.csv']
    'reach.c3d'
    """
    out.mkdir(parents=True, exist_ok=True)
    (out / "params.json").unlink(missing_ok=True)
    result.to_csv(out / "segments.csv")
    subs = getattr(result, "submovements", None)
    if subs is not None:
        with atomic_path(out / "submovements.csv") as tmp:
            subs.loc[:, list(SUBMOVEMENT_CSV_COLUMNS)].to_csv(
                tmp, index=False, float_format="%.9g", lineterminator="\n"
            )
    params = dict(result.params, input=str(input), **extra)
    with atomic_path(out / "params.json") as tmp:
        tmp.write_text(json.dumps(params, indent=2, sort_keys=True) + "\n", encoding="utf-8")


#: Columns of ``events.csv`` (:func:`events_table`): one row per start or end of a kept
#: attention segment, in time order.
EVENT_CSV_COLUMNS = ("bell", "subject", "joint", "event", "time", "frame", "context", "label")

_SUFFIX = re.compile(r"[-_. ]([RLrl])$")


def joint_side(name: str, /) -> str:
    """The C3D event context of a joint: ``"Right"``, ``"Left"`` or ``"General"``.

    Parameters
    ----------
    name : str
        A joint name, possibly ``SUBJECT:JOINT``.

    Returns
    -------
    str
        From a side prefix (``RHand``, ``L_knee``, ``l_elbow``, ``LeftElbow``) or suffix
        (``Elbow-R``); ``"General"`` otherwise (``Head``, ``Pelvis``).

    Examples
    --------
    >>> [joint_side(n) for n in ("RHand", "Anna:LKnee", "LeftElbow", "Elbow-R", "Head")]
    ['Right', 'Left', 'Left', 'Right', 'General']
    """
    joint = name.rsplit(":", 1)[-1].strip()
    sides = {"r": "Right", "l": "Left"}
    low = joint.lower()
    for word, side in (("right", "Right"), ("left", "Left")):
        if low.startswith(word) and len(joint) > len(word):
            return side
    if len(joint) >= 2 and joint[0] in "RL" and (joint[1].isupper() or joint[1] in "_-."):
        return sides[joint[0].lower()]
    if len(joint) >= 2 and joint[0] in "rl" and joint[1] in "_-.":
        return sides[joint[0]]
    match = _SUFFIX.search(joint)
    return sides[match.group(1).lower()] if match else "General"


def events_table(result: Any, /) -> pd.DataFrame:
    """The kept attention segments as events: a start and an end per segment, in time order.

    Parameters
    ----------
    result : kinelab.Segmentation
        A segmentation.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`EVENT_CSV_COLUMNS`: ``bell`` (the segment's row in ``segments.csv``,
        0 = first), ``subject`` (``""`` for one-person files), ``joint`` (without the
        subject), ``event`` (``"start"``/``"end"``), ``time`` (s from the first frame),
        ``frame`` (the file's own frame number, ``first_frame + round(time * rate)``),
        ``context`` (:func:`joint_side`) and ``label`` (``"RHand start"``).

    Examples
    --------
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> seg = segment(reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0))], joints=["RHand"]))
    >>> events_table(seg)[["joint", "event", "context", "label"]].values.tolist()
    [['RHand', 'start', 'Right', 'RHand start'], ['RHand', 'end', 'Right', 'RHand end']]
    """
    import numpy as np
    import pandas as pd

    bells = result.bells.reset_index(drop=True)
    kept = bells.loc[bells["kept"].to_numpy(dtype=bool)]
    first = int(result.params.get("first_frame", 0))
    rate = float(result.params["rate"])
    rows = []
    for event in ("start", "end"):
        names = kept["joint"].astype(str)
        times = kept[event].to_numpy(dtype=float)
        rows.append(
            pd.DataFrame(
                {
                    "bell": kept.index.to_numpy(dtype=np.int64),
                    "subject": [n.split(":", 1)[0] if ":" in n else "" for n in names],
                    "joint": [n.split(":", 1)[1] if ":" in n else n for n in names],
                    "event": event,
                    "time": times,
                    "frame": first + np.rint(times * rate).astype(np.int64),
                    "context": [joint_side(n) for n in names],
                }
            )
        )
    table = pd.concat(rows, ignore_index=True)
    table["label"] = table["joint"] + " " + table["event"]
    order = np.lexsort((table["event"].eq("start").to_numpy(), table["time"].to_numpy()))
    return table.iloc[order].reset_index(drop=True).loc[:, list(EVENT_CSV_COLUMNS)]


def write_events(result: Any, out: Path, /, *, input: str | Path) -> list[Path]:
    """Write ``events.csv`` and, for a C3D input, ``events.c3d`` into ``out`` (atomically).

    ``events.c3d`` is a copy of the input C3D (points, analogs, parameters) whose EVENT
    group gains the start and end of every kept attention segment
    (:func:`kinelab.io.c3d.events.write_c3d_events`: context Right/Left/General, label
    ``"RHand start"``, subject, description ``"kinelab attention segment"``); Nexus, Mokka
    and ezc3d show them at the frames of ``events.csv``.

    Parameters
    ----------
    result : kinelab.Segmentation
        The segmentation.
    out : pathlib.Path
        An existing folder.
    input : str or pathlib.Path
        The recording it was computed from.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    kinelab.OutputError
        If a file cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> result = segment(reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0))], joints=["RHand"]))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [p.name for p in write_events(result, Path(tmp), input="reach.tsv")]
    ['events.csv']
    """
    from kinelab.io.c3d.events import write_c3d_events

    table = events_table(result)
    written = [out / "events.csv"]
    with atomic_path(written[0]) as tmp:
        table.to_csv(tmp, index=False, float_format="%.9g", lineterminator="\n")
    if Path(input).suffix.lower() == ".c3d":
        c3d_events = table.assign(description="kinelab attention segment")
        written.append(write_c3d_events(Path(input), c3d_events, out / "events.c3d"))
    return written

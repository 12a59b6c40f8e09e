"""C3D events: write a copy of a C3D file with events added to its EVENT group, read them back.

The EVENT group (Oxford Metrics, 2001; read by Vicon Nexus, Mokka, ezc3d, BTK) holds
``USED`` events with their ``CONTEXTS`` (``"Left"``, ``"Right"``, ``"General"``),
``LABELS``, ``DESCRIPTIONS``, ``SUBJECTS``, ``ICON_IDS``, ``GENERIC_FLAGS`` and ``TIMES``
(2 x USED: whole minutes, then seconds). An event time is counted from frame 1, which is
time 0.0: the event at the file's frame number *f* is at ``(f - 1) / POINT:RATE`` s, so that
``f = round(time * rate) + 1`` reads it back (a trimmed trial whose first frame is 1368 keeps
its events' absolute times, as Nexus writes them).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from kinelab._atomic import atomic_path
from kinelab.errors import FileReadError, KinelabError, OutputError

__all__ = ["EVENT_COLUMNS", "write_c3d_events", "read_c3d_events", "event_time"]

#: Columns of an events table (:func:`read_c3d_events`; :func:`write_c3d_events` needs
#: ``context``, ``label`` and ``frame``, the others are optional).
EVENT_COLUMNS = ("context", "label", "frame", "time", "description", "subject")

_CONTEXTS = ("Left", "Right", "General")


def event_time(frame: int | np.ndarray | Sequence[int], rate: float, /) -> np.ndarray:
    """EVENT:TIMES seconds of file frame numbers: ``(frame - 1) / rate``.

    Parameters
    ----------
    frame : int or array_like of int
        The file's own frame numbers (1 is the first frame ever recorded).
    rate : float
        POINT:RATE, Hz.

    Returns
    -------
    numpy.ndarray
        Seconds from frame 1 (float64).

    Examples
    --------
    >>> event_time([1, 101, 1368], 100.0).tolist()
    [0.0, 1.0, 13.67]
    """
    frames = np.asarray(frame, dtype=np.float64)
    if not np.isfinite(rate) or rate <= 0:
        raise KinelabError(f"rate must be a positive number of Hz, got {rate!r}")
    return (frames - 1.0) / float(rate)


def _read(path: Path):
    import ezc3d

    try:
        return ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeError/IOError: one line
        raise FileReadError(path, f"ezc3d cannot read it ({exc})") from None


def _strings(group: dict, name: str, n: int) -> list[str]:
    if name not in group:
        return [""] * n
    values = [str(v) for v in np.atleast_1d(group[name]["value"]).tolist()]
    return (values + [""] * n)[:n]


def _events_of(c3d) -> pd.DataFrame:
    params = c3d["parameters"]
    rate = float(np.atleast_1d(params["POINT"]["RATE"]["value"])[0])
    group = params["EVENT"] if "EVENT" in params else {}
    n = int(np.atleast_1d(group["USED"]["value"])[0]) if "USED" in group else 0
    if n == 0:
        return pd.DataFrame({c: pd.Series(dtype=object) for c in EVENT_COLUMNS})
    times = np.asarray(group["TIMES"]["value"], dtype=np.float64).reshape(2, -1)[:, :n]
    seconds = times[0] * 60.0 + times[1]
    table = pd.DataFrame(
        {
            "context": _strings(group, "CONTEXTS", n),
            "label": _strings(group, "LABELS", n),
            "frame": np.rint(seconds * rate).astype(np.int64) + 1,
            "time": seconds,
            "description": _strings(group, "DESCRIPTIONS", n),
            "subject": _strings(group, "SUBJECTS", n),
        }
    )
    table.attrs["rate"] = rate
    return table


def read_c3d_events(path: str | os.PathLike[str], /) -> pd.DataFrame:
    """The events of a C3D file's EVENT group, as ezc3d reads them.

    Parameters
    ----------
    path : str or os.PathLike
        A C3D file.

    Returns
    -------
    pandas.DataFrame
        One row per event, columns :data:`EVENT_COLUMNS`: ``frame`` the file's frame number
        (``round(time * rate) + 1``), ``time`` in s from frame 1; ``attrs["rate"]`` in Hz.
        Empty (same columns) when the file has no events.

    Raises
    ------
    kinelab.FileReadError
        If ezc3d cannot read the file.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib, pandas as pd
    >>> from kinelab import make_positions, save
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> src = save(make_positions(np.ones((50, 1, 3)), ["A"], 100.0), folder / "a.c3d")
    >>> events = pd.DataFrame({"context": ["Right"], "label": ["RHand start"], "frame": [11]})
    >>> out = write_c3d_events(src, events, folder / "b.c3d")
    >>> read_c3d_events(out)[["context", "label", "frame"]].to_records(index=False).tolist()
    [('Right', 'RHand start', 11)]
    """
    path = Path(path)
    if not path.is_file():
        raise FileReadError(path, "no such file")
    return _events_of(_read(path))


def write_c3d_events(
    source: str | os.PathLike[str],
    events: pd.DataFrame,
    path: str | os.PathLike[str],
    /,
) -> Path:
    """Write a copy of the C3D file ``source`` with ``events`` added to its EVENT group.

    Parameters
    ----------
    source : str or os.PathLike
        The C3D file to copy (points, analogs and parameters as ezc3d reads them). Never
        modified.
    events : pandas.DataFrame
        One row per event: ``context`` (``"Left"``, ``"Right"`` or ``"General"``),
        ``label`` and ``frame`` (the file's own frame number, an integer); optional
        ``description`` and ``subject`` (text). Events already in ``source`` are kept,
        the new ones follow them.
    path : str or os.PathLike
        The file to write (atomically); it may not be ``source``.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    kinelab.KinelabError
        If a column is missing, a context or frame is invalid, or a text is longer than
        C3D stores (255 bytes).
    kinelab.FileReadError
        If ezc3d cannot read ``source``.
    kinelab.OutputError
        If ``path`` is ``source`` or ezc3d cannot write the copy.

    Notes
    -----
    Times are ``(frame - 1) / POINT:RATE`` s (see the module's docstring), stored as whole
    minutes and seconds as the C3D documentation asks; ezc3d reads them back at the same
    frames (:func:`read_c3d_events`).

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib, pandas as pd
    >>> from kinelab import make_positions, save
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> ds = make_positions(np.ones((50, 1, 3)), ["A"], 100.0, attrs={"first_frame": 1368})
    >>> src = save(ds, folder / "late.c3d")
    >>> events = pd.DataFrame({"context": ["Left"], "label": ["LHand end"], "frame": [1400]})
    >>> out = write_c3d_events(src, events, folder / "events.c3d")
    >>> row = read_c3d_events(out).iloc[0]
    >>> int(row["frame"]), round(float(row["time"]), 2)
    (1400, 13.99)
    """
    source, path = Path(source), Path(path)
    missing = [c for c in ("context", "label", "frame") if c not in events.columns]
    if missing:
        raise KinelabError(f"events need the column(s) {', '.join(missing)}")
    if path.exists() and path.resolve() == source.resolve():
        raise OutputError(f"{str(path)!r}: refusing to overwrite the input recording")
    contexts = [str(c) for c in events["context"]]
    wrong = sorted(set(contexts) - set(_CONTEXTS))
    if wrong:
        raise KinelabError(f"event contexts must be Left, Right or General, got {wrong[0]!r}")
    for name in ("label", "description", "subject"):
        if name in events.columns:
            long = [str(v) for v in events[name] if len(str(v).encode("utf-8")) > 255]
            if long:
                raise KinelabError(
                    f"event {name}s hold at most 255 bytes in C3D; {long[0][:40]!r}... is longer"
                )
    frames = pd.to_numeric(events["frame"], errors="coerce").to_numpy(dtype=np.float64)
    if not np.isfinite(frames).all() or (frames != np.rint(frames)).any() or (frames < 1).any():
        raise KinelabError("event frames must be whole frame numbers >= 1")
    if not source.is_file():
        raise FileReadError(source, "no such file")
    c3d = _read(source)
    old = _events_of(c3d)
    rate = float(np.atleast_1d(c3d["parameters"]["POINT"]["RATE"]["value"])[0])
    if not rate > 0:
        raise FileReadError(source, f"POINT:RATE is {rate!r}; events need a positive rate")
    seconds = np.concatenate([old["time"].to_numpy(dtype=np.float64), event_time(frames, rate)])
    minutes = np.floor(seconds / 60.0)
    n_new = len(events)

    def column(name: str) -> list[str]:
        new = [str(v) for v in events[name]] if name in events.columns else [""] * n_new
        return [str(v) for v in old[name]] + new

    c3d.add_parameter("EVENT", "USED", len(seconds))
    c3d.add_parameter("EVENT", "TIMES", np.vstack([minutes, seconds - minutes * 60.0]))
    c3d.add_parameter("EVENT", "CONTEXTS", [str(v) for v in old["context"]] + contexts)
    c3d.add_parameter("EVENT", "LABELS", column("label"))
    c3d.add_parameter("EVENT", "DESCRIPTIONS", column("description"))
    c3d.add_parameter("EVENT", "SUBJECTS", column("subject"))
    c3d.add_parameter("EVENT", "ICON_IDS", [0] * len(seconds))
    c3d.add_parameter("EVENT", "GENERIC_FLAGS", [0] * len(seconds))
    # ezc3d appends ".c3d" to other names: write in a private folder, then move atomically
    with tempfile.TemporaryDirectory(prefix="kinelab-events-") as folder:
        out = os.path.join(folder, "out.c3d")
        try:
            c3d.write(out)
        except Exception as exc:
            raise OutputError(f"{str(path)!r}: ezc3d could not write the C3D file: {exc}") from None
        with atomic_path(path) as tmp:
            shutil.copyfile(out, tmp)
    return path

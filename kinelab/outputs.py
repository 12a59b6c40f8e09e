"""Output folders and result files: the guards that nothing the user had is overwritten.

:func:`check_output_folder` refuses an output folder that is, or holds, an input;
:func:`write_result` writes a segmentation's ``segments.csv`` and ``params.json``
(atomically, :mod:`kinelab._atomic`). The command line, :mod:`kinelab.batch` and
:func:`kinelab.pipeline.segment_file` use them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from kinelab._atomic import atomic_path
from kinelab.errors import OutputError

__all__ = ["check_output_folder", "write_result", "OUTPUT_FILES", "SUBMOVEMENT_CSV_COLUMNS"]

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


def write_result(result: Any, out: Path, /, *, input: str | Path) -> None:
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
    params = dict(result.params, input=str(input))
    with atomic_path(out / "params.json") as tmp:
        tmp.write_text(json.dumps(params, indent=2, sort_keys=True) + "\n", encoding="utf-8")

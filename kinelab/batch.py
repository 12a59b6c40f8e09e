"""Many recordings at once on dask.distributed.

:func:`run_batch` segments every recording of a folder (or glob) in parallel on a
:mod:`dask.distributed` cluster — a local one by default, or any running cluster by its
scheduler address (HPC, cloud) — writing per-file outputs and a ``summary.csv``. It is
resumable: a file whose outputs are complete and up to date is skipped.

Output layout of :func:`run_batch`
----------------------------------
For an input ``IN/<rel>/<name>.<ext>`` (``<rel>`` relative to the input folder, or to the
fixed part of a glob) the outputs are ``OUT/<rel>/<name>/segments.csv`` and
``OUT/<rel>/<name>/params.json``, as written by ``kinelab segment``. When two inputs of one
folder share a name (``a.c3d`` and ``a.tsv``) both folders carry the suffix
(``a_c3d/``, ``a_tsv/``). ``OUT/summary.csv`` has one row per input, columns
:data:`SUMMARY_COLUMNS`.

``params.json`` gets one more key, ``"batch"``: the input's stamp (``input_size`` in bytes,
``input_mtime_ns``, ``input_sha256``), the requested ``options`` with every default filled
in, ``read_format``, ``model_file`` (size and mtime of a JSON joint mapping), the
``kinelab_version``, the counts shown in the summary and the warnings raised. It is written
last: a ``params.json`` with a ``"batch"`` key means the outputs beside it are complete.
A file is *up to date* when that record exists, ``segments.csv`` exists, and the input's
size and mtime (ns), the options, the reader format, the mapping file and the kinelab
version are unchanged; anything else is recomputed, after the old outputs are removed (so a
failed or interrupted recomputation never leaves an old ``segments.csv`` beside new
parameters).

Scripts that call :func:`run_batch` without ``scheduler`` start worker processes with the
``spawn`` method, so they need the usual ``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import json
import os
import sys
import time
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np
import pandas as pd

from kinelab._atomic import atomic_path
from kinelab._params import jsonable
from kinelab.errors import FileReadError, KinelabError, KinelabWarning, OutputError
from kinelab.outputs import check_output_folder
from kinelab.settings import DEFAULTS

__all__ = [
    "run_batch",
    "process_file",
    "find_inputs",
    "BatchInput",
    "check_batch_output",
    "SUMMARY_COLUMNS",
]

#: Columns of ``summary.csv`` (and of the table :func:`run_batch` returns), in this order.
SUMMARY_COLUMNS = (
    "file",
    "status",
    "duration",
    "joints",
    "bells",
    "bells_kept",
    "seconds",
    "error",
)

_OUTPUTS = ("segments.csv", "params.json")
#: Extra outputs of ``figures=True`` and ``events=True`` (removed with the others).
_EXTRA_OUTPUTS = (
    "speed_bells.png",
    "timeline.png",
    "animation.html",
    "events.csv",
    "events.c3d",
)
_GLOB_CHARS = frozenset("*?[")


# --------------------------------------------------------------------------------------
# Inputs and output folders
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BatchInput:
    """One recording of a batch.

    Attributes
    ----------
    path : pathlib.Path
        The recording, absolute.
    file : str
        Its path relative to the batch's input folder (POSIX separators): the ``file``
        column of the summary.
    name : str
        Its output folder relative to ``--out`` (POSIX separators).
    """

    path: Path
    file: str
    name: str


def _known_suffixes() -> set[str]:
    from kinelab.io import readers

    return {s.lower() for r in readers().values() for s in r.suffixes}


def _expand(spec: str | os.PathLike[str], suffixes: set[str]) -> tuple[list[Path], Path]:
    """Files named by one input spec (folder, glob or file) and the folder they hang from."""
    text = os.fspath(spec)
    path = Path(text)
    if path.is_dir():
        files = [
            p
            for p in path.rglob("*")
            if p.is_file()
            and p.suffix.lower() in suffixes
            and not any(part.startswith(".") for part in p.relative_to(path).parts)
        ]
        return files, path
    if path.is_file():
        return [path], path.parent
    if _GLOB_CHARS & set(text):
        parts = Path(text).parts
        fixed = []
        for part in parts:
            if _GLOB_CHARS & set(part):
                break
            fixed.append(part)
        base = Path(*fixed) if fixed else Path(".")
        files = [Path(p) for p in glob.glob(text, recursive=True) if Path(p).is_file()]
        return files, base
    raise KinelabError(f"{text!r}: no such file, folder or matching files")


def find_inputs(
    inputs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
) -> list[BatchInput]:
    """The recordings a batch processes, with their summary names and output folders.

    Parameters
    ----------
    inputs : str, os.PathLike or sequence of them
        Each one a folder (every file under it, recursively, whose suffix a kinelab reader
        claims; hidden files and folders are left out), a glob pattern (every matching
        file, whatever its suffix; ``**`` recurses) or a file.

    Returns
    -------
    list of BatchInput
        Sorted by ``file``; each recording once. ``file`` is relative to the common folder
        of the inputs (a glob's folder is its part before the first wildcard).

    Raises
    ------
    kinelab.KinelabError
        If an input names nothing, or no recording is found at all.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ("a.c3d", "a.tsv", "sub/b.c3d", "notes.txt"):
    ...     (d / name).parent.mkdir(exist_ok=True)
    ...     _ = (d / name).write_text("x")
    >>> [(i.file, i.name) for i in find_inputs(d)]
    [('a.c3d', 'a_c3d'), ('a.tsv', 'a_tsv'), ('sub/b.c3d', 'sub/b')]
    """
    return _find(inputs)[0]


def _find(
    inputs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
) -> tuple[list[BatchInput], list[Path]]:
    """:func:`find_inputs`, and the folder each input spec hangs from (absolute)."""
    specs = [inputs] if isinstance(inputs, (str, os.PathLike)) else list(inputs)
    if not specs:
        raise KinelabError("no input given (a folder, a glob pattern or files)")
    suffixes = _known_suffixes()
    found: dict[Path, Path] = {}
    bases = []
    for spec in specs:
        files, base = _expand(spec, suffixes)
        bases.append(base.absolute())
        for f in files:
            found.setdefault(Path(os.path.abspath(f)), base)
    if not found:
        shown = ", ".join(repr(os.fspath(s)) for s in specs)
        raise KinelabError(
            f"{shown}: no recordings found (kinelab reads {', '.join(sorted(suffixes))})"
        )
    root = Path(os.path.commonpath([os.path.abspath(b) for b in bases]))
    rels = sorted((PurePosixPath(Path(os.path.relpath(p, root)).as_posix()), p) for p in found)
    names = _output_names([r for r, _ in rels])
    items = [
        BatchInput(path=p, file=str(r), name=str(n)) for (r, p), n in zip(rels, names, strict=True)
    ]
    return items, bases


def _output_names(rels: Sequence[PurePosixPath]) -> list[PurePosixPath]:
    """Output folder of each input: its path without suffix, made unique (see module doc)."""
    key = [(r.parent, r.stem.casefold()) for r in rels]
    counts: dict[tuple[PurePosixPath, str], int] = {}
    for k in key:
        counts[k] = counts.get(k, 0) + 1
    names = []
    for r, k in zip(rels, key, strict=True):
        if counts[k] > 1 and r.suffix:
            names.append(r.parent / f"{r.stem}_{r.suffix[1:]}")
        else:
            names.append(r.parent / r.stem)
    seen: set[str] = set()
    unique = []
    for n in names:  # any collision left (a_c3d.tsv next to a.c3d + a.tsv): number them
        candidate, number = n, 1
        while str(candidate).casefold() in seen:
            number += 1
            candidate = n.parent / f"{n.name}-{number}"
        seen.add(str(candidate).casefold())
        unique.append(candidate)
    return unique


def _is_within(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_batch_output(
    out: str | os.PathLike[str], inputs: Sequence[BatchInput], roots: Iterable[Path] = ()
) -> None:
    """Refuse an output folder that overlaps the inputs (the input folders are never written).

    Parameters
    ----------
    out : str or os.PathLike
        The requested output folder.
    inputs : sequence of BatchInput
        The batch's recordings.
    roots : iterable of pathlib.Path, optional
        The input folders as given (a folder, or a glob's fixed part), even those without
        recordings directly in them.

    Raises
    ------
    kinelab.OutputError
        If ``out`` is an input, equals or lies inside a folder holding inputs (or an input
        folder), holds an input, or exists and is not a folder.

    Examples
    --------
    >>> import tempfile, kinelab
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     src = Path(tmp) / "in"
    ...     src.mkdir()
    ...     _ = (src / "take.c3d").write_text("x")
    ...     inputs = find_inputs(src)
    ...     check_batch_output(Path(tmp) / "out", inputs)  # beside the inputs: fine
    ...     try:
    ...         check_batch_output(src / "out", inputs)
    ...     except kinelab.OutputError as exc:
    ...         print("refused:", "is inside the input folder" in str(exc))
    refused: True
    """
    out = Path(out)
    check_output_folder(out, [i.path for i in inputs])
    target = out.resolve()
    folders = {i.path.resolve().parent for i in inputs} | {Path(r).resolve() for r in roots}
    for folder in sorted(folders):
        if _is_within(target, folder):
            raise OutputError(
                f"{str(out)!r}: --out is inside the input folder {str(folder)!r}; choose a "
                "separate output folder so that no input can be overwritten or read back"
            )
    for item in inputs:
        if _is_within(item.path.resolve(), target):
            raise OutputError(
                f"{str(out)!r}: --out holds the input {item.file!r}; choose an output folder "
                "outside the input folders"
            )


# --------------------------------------------------------------------------------------
# Up-to-date records
# --------------------------------------------------------------------------------------


def _stamp(path: Path) -> dict[str, int]:
    st = path.stat()
    return {"input_size": int(st.st_size), "input_mtime_ns": int(st.st_mtime_ns)}


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _plain_json(value: Any) -> Any:
    """A JSON round trip of the options (tuples → lists, numpy → Python), for comparisons."""
    return json.loads(json.dumps(jsonable(value), sort_keys=True))


def _options_key(
    options: dict[str, Any],
    read_format: str | None,
    *,
    figures: bool = False,
    events: bool = False,
) -> dict[str, Any]:
    from kinelab._version import __version__

    model = options.get("model")
    model_file = None
    if isinstance(model, (str, os.PathLike)) and Path(model).is_file():
        model_file = _stamp(Path(model))  # a JSON mapping: its edits count as new options
    key = {
        "options": _plain_json(_full_options(options)),
        "read_format": read_format,
        "model_file": model_file,
        "kinelab_version": str(__version__),
    }
    extra = [name for name, on in (("events", events), ("figures", figures)) if on]
    if extra:  # absent when none: older records stay up to date for plain runs
        key["extra_outputs"] = extra
    return key


def _up_to_date(item: BatchInput, folder: Path, key: dict[str, Any]) -> dict[str, Any] | None:
    """The stored batch record when ``folder`` holds complete outputs matching the input."""
    params = folder / "params.json"
    if not (folder / "segments.csv").is_file() or not params.is_file():
        return None
    try:
        record = json.loads(params.read_text(encoding="utf-8")).get("batch")
        stamp = _stamp(item.path)
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(record, dict):
        return None
    for name, value in {**stamp, **key}.items():
        if record.get(name) != value:
            return None
    return record


def _clear_outputs(folder: Path) -> None:
    """Remove a folder's outputs, params.json first, and temporary files of killed runs."""
    for name in ("params.json", "segments.csv", *_EXTRA_OUTPUTS):
        with contextlib.suppress(FileNotFoundError):
            (folder / name).unlink()
    if folder.is_dir():
        for name in (*_OUTPUTS, *_EXTRA_OUTPUTS):
            for part in folder.glob(f".{name}.*.part"):
                with contextlib.suppress(FileNotFoundError):
                    part.unlink()


# --------------------------------------------------------------------------------------
# One file (runs on a worker)
# --------------------------------------------------------------------------------------


def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def _naming(path: Path, message: str) -> str:
    """The message, with the file named first when it does not name it already."""
    if str(path) in message or path.name in message:
        return message
    return f"{str(path)!r}: {message}"


def process_file(
    path: str | os.PathLike[str],
    folder: str | os.PathLike[str],
    options: dict[str, Any],
    read_format: str | None = None,
    *,
    figures: bool = False,
    events: bool = False,
) -> dict[str, Any]:
    """Segment one recording into ``folder``; never raises for a bad file.

    The task each dask worker runs. Old outputs in ``folder`` are removed first; then
    ``segments.csv`` and ``params.json`` are written (atomically, by
    :func:`kinelab.pipeline.segment_file`) and ``params.json`` is rewritten with its
    ``"batch"`` record, last. On any failure the folder's outputs are removed again.

    Parameters
    ----------
    path : str or os.PathLike
        The recording.
    folder : str or os.PathLike
        Its output folder.
    options : dict
        Keyword arguments for :func:`kinelab.segment`.
    read_format : str, optional
        Force a reader.
    figures : bool, default False
        Also write ``speed_bells.png``, ``timeline.png`` and ``animation.html``
        (:func:`kinelab.viz.export.write_figures`, matplotlib's ``Agg`` backend).
    events : bool, default False
        Also write ``events.csv`` and, for a C3D input, ``events.c3d``
        (:func:`kinelab.outputs.write_events`).

    Returns
    -------
    dict
        Always ``status`` (``"ok"`` or ``"error"``), ``error`` (one line, ``""`` when ok)
        and ``seconds`` (processing time, s); when the file was segmented, also
        ``duration`` (s), ``joints``, ``bells``, ``bells_kept`` and ``warnings`` (the file's
        warnings, one line each). A :class:`kinelab.KinelabError` gives its message; an
        ``OSError`` while writing gives ``cannot write outputs``; anything else is an
        ``internal error``.

    Examples
    --------
    >>> import tempfile, kinelab
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     take = kinelab.save(kinelab.synthetic_dancer(duration=2.0).positions,
    ...                         Path(tmp) / "take.nc")
    ...     done = process_file(take, Path(tmp) / "out" / "take", {"rule": "paper"})
    ...     written = sorted(p.name for p in (Path(tmp) / "out" / "take").iterdir())
    ...     bad = Path(tmp) / "bad.c3d"
    ...     _ = bad.write_text("not a C3D file")
    ...     failed = process_file(bad, Path(tmp) / "out" / "bad", {})
    >>> done["status"], done["joints"], done["bells"], done["bells_kept"], written
    ('ok', 20, 4, 1, ['params.json', 'segments.csv'])
    >>> failed["status"], failed["error"].endswith("not a C3D file: it is text")
    ('error', True)
    """
    from kinelab.pipeline import segment_file

    start = time.perf_counter()
    path, folder = Path(path), Path(folder)
    row: dict[str, Any] = {"status": "error", "error": ""}
    try:
        try:
            stamp = _stamp(path)
            digest = _sha256(path)
        except OSError as exc:
            raise FileReadError(path, f"cannot read: {exc.strerror or exc}") from exc
        _clear_outputs(folder)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", KinelabWarning)
            result = segment_file(path, folder, options, read_format)
            if events:
                from kinelab.outputs import write_events

                write_events(result, folder, input=path)
            if figures:
                import matplotlib

                matplotlib.use("Agg")  # a worker never opens windows
                from kinelab.viz.export import write_figures

                write_figures(result, folder, progress=False)
        messages = [_one_line(w.message) for w in caught if issubclass(w.category, KinelabWarning)]
        bells = result.bells
        counts = {
            "duration": float(result.speed.sizes["time"] / float(result.params["rate"])),
            "joints": len(result.joint_names),
            "bells": int(len(bells)),
            "bells_kept": int(bells["kept"].sum()) if len(bells) else 0,
        }
        params = json.loads((folder / "params.json").read_text(encoding="utf-8"))
        params["batch"] = {
            **stamp,
            "input_sha256": digest,
            **_options_key(options, read_format, figures=figures, events=events),
            **counts,
            "warnings": messages,
        }
        with atomic_path(folder / "params.json") as tmp:
            tmp.write_text(json.dumps(params, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        row.update(counts, status="ok", warnings=messages)
    except KinelabError as exc:
        row["error"] = _naming(path, str(exc))
    except OSError as exc:  # the input was readable: the output folder is not writable
        row["error"] = _naming(path, f"cannot write outputs to {str(folder)!r}: {_one_line(exc)}")
    except Exception as exc:  # a bug: reported, never fatal to the batch
        row["error"] = _naming(
            path, f"internal error: {type(exc).__name__}: {_one_line(exc)} (please report it)"
        )
    except BaseException:  # interrupted (KeyboardInterrupt, worker shut down): leave nothing
        with contextlib.suppress(OSError):
            _clear_outputs(folder)
        raise
    if row["status"] != "ok":
        with contextlib.suppress(OSError):
            _clear_outputs(folder)
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
    row["seconds"] = time.perf_counter() - start
    return row


# --------------------------------------------------------------------------------------
# The batch
# --------------------------------------------------------------------------------------


def _absolute_model(options: dict[str, Any]) -> dict[str, Any]:
    """Make a JSON mapping path absolute, so that workers elsewhere find the same file."""
    from kinelab.joint_centres import joint_models

    model = options.get("model", DEFAULTS.model)
    if isinstance(model, (str, os.PathLike)) and str(model) not in ("auto", *joint_models()):
        if Path(model).is_file():
            return {**options, "model": os.path.abspath(model)}
    return options


def _full_options(options: dict[str, Any]) -> dict[str, Any]:
    """The options with every default of :func:`kinelab.segment` and of the rule filled in.

    Checks the rule and its parameters (so a typo fails before any worker starts); two
    requests that mean the same (a default given or left out) give the same record.
    """
    import inspect

    from kinelab.pipeline import segment
    from kinelab.pruning import bind_rule_params, resolve_rule

    sig = inspect.signature(segment)
    named = {
        name: p.default
        for name, p in sig.parameters.items()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }
    full = {**named, **{k: v for k, v in options.items() if k in named}}
    per_file = ("subject", "exclude", "include")  # segment_file's (--subject, --exclude ...)
    rule_params = {k: v for k, v in options.items() if k not in named and k not in per_file}
    func, name = resolve_rule(full["rule"])
    full["rule_params"] = bind_rule_params(func, name, rule_params)
    full.update({k: options[k] for k in per_file if k in options})
    return full


@contextlib.contextmanager
def _dask_client(workers: int, scheduler: Any, n_tasks: int):
    """A dask.distributed Client: a new LocalCluster, or the cluster at ``scheduler``."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler is None:
        n = max(1, min(int(workers), n_tasks))
        with (
            LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # any free port: never clash with another cluster
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster, set_as_default=False) as client,
        ):
            yield client
    elif isinstance(scheduler, Client):
        yield scheduler
    else:
        address = getattr(scheduler, "scheduler_address", scheduler)
        try:
            client = Client(address, timeout=10, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise KinelabError(
                f"cannot connect to the dask scheduler {address!r}: {_one_line(exc)}"
            ) from exc
        with client:
            yield client


def run_batch(
    inputs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    workers: int = DEFAULTS.workers,
    scheduler: Any = None,
    progress: bool = True,
    read_format: str | None = None,
    figures: bool = False,
    events: bool = False,
    **segment_options: Any,
) -> pd.DataFrame:
    """Segment every recording of a folder or glob in parallel, on dask.distributed.

    Parameters
    ----------
    inputs : str, os.PathLike or sequence of them
        Folders, glob patterns or files (see :func:`find_inputs`).
    out : str or os.PathLike
        Output folder (created if missing); must not overlap the input folders.
    workers : int, default 2
        Worker processes of the local cluster started when ``scheduler`` is None (one
        thread each; never more than the files to process).
    scheduler : str, distributed.Client or cluster, optional
        An existing dask cluster: its scheduler address (``"tcp://host:8786"``), a
        ``Client`` (used, not closed) or a cluster object. The workers must see the input
        and output paths (shared file system) and have kinelab installed.
    progress : bool, default True
        Show a progress bar (tqdm) on stderr.
    read_format : str, optional
        Force a reader for every file (see ``kinelab formats``).
    figures : bool, default False
        Also write each file's ``speed_bells.png``, ``timeline.png`` and
        ``animation.html`` (as ``kinelab segment --figures``).
    events : bool, default False
        Also write each file's ``events.csv`` (and ``events.c3d`` for a C3D input), as
        ``kinelab segment --events``.
    **segment_options
        Keyword arguments for :func:`kinelab.segment` (``model``, ``rule``, ``cutoff`` in
        Hz, ``max_gap`` in s, ``rest_speed`` in m/s, ``min_distance`` in m, ``edges``,
        rule parameters).

    Returns
    -------
    pandas.DataFrame
        The summary, one row per recording in ``file`` order, columns
        :data:`SUMMARY_COLUMNS`: ``file`` (relative path), ``status`` (``"ok"``,
        ``"error"`` or ``"skipped"`` = up to date), ``duration`` (s of recording),
        ``joints``, ``bells``, ``bells_kept``, ``seconds`` (processing time, s; 0 when
        skipped) and ``error`` (one line). Also written to ``out/summary.csv``
        (atomically). ``.attrs``: ``out``, ``root`` (input folder), ``elapsed`` (s),
        ``warnings`` (``{file: [one-line warning, ...]}`` for the files that raised
        any, skipped files included: their record's).

    Raises
    ------
    kinelab.KinelabError
        Before any file is processed: no recordings found, an output folder overlapping
        the inputs (:class:`kinelab.OutputError`), an unknown pruning rule or rule
        parameter, an unreachable scheduler. A bad file never raises: its row says why.

    Notes
    -----
    Each file is one task (:func:`process_file`); tasks are independent, so the batch
    scales with the number of workers until the disk saturates. See the module
    documentation for the output layout and the up-to-date rule.

    Examples
    --------
    Two recordings on an in-process dask cluster (one thread); the second run finds the
    outputs up to date:

    >>> import tempfile
    >>> from pathlib import Path
    >>> from distributed import Client
    >>> import kinelab
    >>> with tempfile.TemporaryDirectory() as tmp, Client(
    ...     processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0"
    ... ) as client:
    ...     src = Path(tmp) / "in"
    ...     src.mkdir()
    ...     for seed in (1, 2):
    ...         rec = kinelab.synthetic_dancer(duration=3.0, rate=50.0, seed=seed)
    ...         _ = kinelab.save(rec.positions, src / f"trial{seed}.nc")
    ...     first = run_batch(src, Path(tmp) / "out", scheduler=client, progress=False)
    ...     again = run_batch(src, Path(tmp) / "out", scheduler=client, progress=False)
    >>> first["status"].tolist(), again["status"].tolist()
    (['ok', 'ok'], ['skipped', 'skipped'])
    """
    started = time.perf_counter()
    items, roots = _find(inputs)
    out = Path(out)
    check_batch_output(out, items, roots)
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise KinelabError(f"workers must be an integer >= 1, got {workers!r}")
    options = _absolute_model(dict(segment_options))
    # checks the rule and its parameters
    key = _options_key(options, read_format, figures=figures, events=events)
    out_abs = Path(os.path.abspath(out))

    rows: dict[int, dict[str, Any]] = {}
    todo = []
    for i, item in enumerate(items):
        record = _up_to_date(item, out_abs / item.name, key)
        if record is not None:
            rows[i] = {
                "status": "skipped",
                **{k: record.get(k) for k in ("duration", "joints", "bells", "bells_kept")},
                "seconds": 0.0,
                "error": "",
                "warnings": list(record.get("warnings") or []),
            }
        else:
            todo.append(i)

    if todo:
        rows.update(
            _run_tasks(
                items,
                todo,
                out_abs,
                options,
                read_format,
                workers,
                scheduler,
                progress,
                extras={"figures": bool(figures), "events": bool(events)},
            )
        )
    out_abs.mkdir(parents=True, exist_ok=True)
    table = _summary_table(items, rows)
    with atomic_path(out_abs / "summary.csv") as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g", lineterminator="\n")
    table.attrs.update(
        out=str(out_abs),
        root=os.path.commonpath([str(i.path.parent) for i in items]),
        elapsed=time.perf_counter() - started,
        warnings={
            items[i].file: [str(m) for m in rows[i]["warnings"]]
            for i in range(len(items))
            if rows[i].get("warnings")
        },
    )
    return table


def _run_tasks(
    items: Sequence[BatchInput],
    todo: list[int],
    out: Path,
    options: dict[str, Any],
    read_format: str | None,
    workers: int,
    scheduler: Any,
    progress: bool,
    *,
    extras: dict[str, bool] | None = None,
) -> dict[int, dict[str, Any]]:
    """Run :func:`process_file` for ``items[i]``, ``i`` in ``todo``, on dask; rows by ``i``."""
    from distributed import as_completed
    from tqdm.auto import tqdm

    rows: dict[int, dict[str, Any]] = {}
    with warnings.catch_warnings():
        # dask's own notices (ports, sockets of a cluster being closed) are not the user's
        warnings.simplefilter("ignore", ResourceWarning)
        warnings.filterwarnings("ignore", category=UserWarning, module=r"distributed(\.|$)")
        with _dask_client(workers, scheduler, len(todo)) as client:
            out.mkdir(parents=True, exist_ok=True)
            futures = {
                client.submit(
                    process_file,
                    str(items[i].path),
                    str(out / items[i].name),
                    options,
                    read_format,
                    pure=False,
                    **(extras or {}),
                ): i
                for i in todo
            }
            bar = tqdm(
                total=len(todo),
                desc="kinelab batch",
                unit="file",
                file=sys.stderr,
                disable=not progress,
            )
            failed = 0
            with bar:
                for future in as_completed(list(futures), loop=client.loop):
                    i = futures.pop(future)
                    try:
                        rows[i] = future.result()
                    except Exception as exc:  # the worker died (memory, crash) or was lost
                        message = f"internal error: worker failed: {type(exc).__name__}: "
                        rows[i] = {
                            "status": "error",
                            "error": _naming(items[i].path, message + _one_line(exc)),
                            "seconds": float("nan"),
                        }
                    failed += rows[i]["status"] != "ok"
                    bar.update(1)
                    if failed:
                        bar.set_postfix(failed=failed)
                    del future
    return rows


def _summary_table(items: Sequence[BatchInput], rows: dict[int, dict[str, Any]]) -> pd.DataFrame:
    records = []
    for i, item in enumerate(items):
        row = rows[i]
        records.append(
            {
                "file": item.file,
                "status": row["status"],
                "duration": row.get("duration"),
                "joints": row.get("joints"),
                "bells": row.get("bells"),
                "bells_kept": row.get("bells_kept"),
                "seconds": row.get("seconds"),
                "error": row.get("error", ""),
            }
        )
    table = pd.DataFrame.from_records(records, columns=list(SUMMARY_COLUMNS))
    table["duration"] = pd.to_numeric(table["duration"], errors="coerce").astype(float)
    table["seconds"] = pd.to_numeric(table["seconds"], errors="coerce").astype(float)
    for name in ("joints", "bells", "bells_kept"):
        table[name] = pd.to_numeric(table[name], errors="coerce").astype("Int64")
    table["error"] = table["error"].fillna("").astype(str)
    return table

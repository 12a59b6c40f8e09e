"""``kinelab batch``: segment every recording of a folder in parallel, on dask.distributed."""

from __future__ import annotations

import argparse
import sys

from kinelab.cli.segment import add_segment_options, segment_options, show_progress
from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS

__all__ = ["register", "EXIT_FAILED"]

#: Exit status when at least one file failed (the others were still processed).
EXIT_FAILED = 2

_MAX_LISTED = 30  # longer batches list only their failures (summary.csv has every row)

_EPILOG = """\
outputs:
  OUT/<relative path of each input without suffix>/segments.csv and params.json
  (as `kinelab segment` writes them; a_c3d/ and a_tsv/ when a.c3d and a.tsv share a folder;
  with --figures also the PNGs and animation.html, with --events events.csv/events.c3d),
  OUT/summary.csv: file, status (ok / error / skipped), duration (s of recording), joints,
  bells, bells_kept, seconds (processing time), error (one line).

re-running skips the files whose outputs are complete and up to date (same input size and
modification time, same options and joint-mapping file, same kinelab version); everything
else is recomputed. Each file's warnings are printed (`kinelab: warning: FILE: ...`)
and kept in its params.json.
Outputs are written atomically; params.json is written last.

exit status:
  0  every file is ok or skipped
  2  at least one file failed (its row in summary.csv says why), or a usage error
  1  internal error
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``batch`` sub-command to the parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="kinelab")
    >>> sub = parser.add_subparsers(dest="command")
    >>> register(sub)
    >>> args = parser.parse_args(["batch", "data", "more/*.c3d", "--out", "out", "--workers", "4"])
    >>> args.inputs, args.out, args.workers, args.scheduler, args.func.__name__
    (['data', 'more/*.c3d'], 'out', 4, None, '_cmd_batch')
    """
    p = sub.add_parser(
        "batch",
        help="segment every recording of a folder (or glob) in parallel on dask.distributed",
        description=(
            "Runs `kinelab segment` on every recording found (a folder is searched\n"
            "recursively for the suffixes kinelab reads; quote a glob such as\n"
            "'data/**/*.c3d'), on a local dask cluster of --workers processes or on an\n"
            "existing dask cluster (--scheduler). One bad file never stops the batch."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("inputs", nargs="+", metavar="INPUT_DIR_OR_GLOB", help="folder, glob or files")
    p.add_argument("--out", required=True, help="output folder (created; outside the inputs)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=DEFAULTS.workers,
        metavar="N",
        help="worker processes of the local dask cluster, one thread each (default 2)",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running dask scheduler, e.g. tcp://10.0.0.5:8786 (HPC, cloud)",
    )
    p.add_argument(
        "--figures",
        action="store_true",
        help="also write each file's speed_bells.png, timeline.png and animation.html",
    )
    p.add_argument(
        "--events",
        action="store_true",
        help="also write each file's events.csv (and events.c3d for a C3D input)",
    )
    add_segment_options(p)
    p.set_defaults(func=_cmd_batch)


def _without_source(message: str) -> str:
    """A warning without its leading quoted file name (the batch names the file itself)."""
    if message.startswith("'") and "': " in message:
        return message.split("': ", 1)[1]
    return message


def _cmd_batch(args: argparse.Namespace) -> int:
    from kinelab.batch import run_batch

    if args.workers < 1:
        raise KinelabError(f"--workers must be at least 1, got {args.workers}")
    table = run_batch(
        args.inputs,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=show_progress(args),
        read_format=args.format,
        figures=args.figures,
        events=args.events,
        **segment_options(args),
    )
    for file, messages in table.attrs.get("warnings", {}).items():
        for message in messages:
            print(f"kinelab: warning: {file}: {_without_source(message)}", file=sys.stderr)
    counts = table["status"].value_counts()
    n_ok, n_skip, n_err = (int(counts.get(k, 0)) for k in ("ok", "skipped", "error"))
    failed = table[table["status"] == "error"]
    for _, row in failed.iterrows():
        print(f"kinelab: error: {row['error']}", file=sys.stderr)
    print(
        f"{len(table)} file(s): {n_ok} ok, {n_skip} skipped (up to date), {n_err} failed "
        f"in {table.attrs.get('elapsed', float('nan')):.1f} s"
    )
    shown = table if len(table) <= _MAX_LISTED else failed
    for _, row in shown.iterrows():
        detail = (
            f"{row['bells']} bells, {row['bells_kept']} kept, {row['duration']:.1f} s"
            if row["status"] != "error"
            else row["error"]
        )
        print(f"  {row['status']:<7} {row['file']}: {detail}")
    print(f"wrote {table.attrs.get('out', args.out)}/summary.csv")
    return EXIT_FAILED if n_err else 0

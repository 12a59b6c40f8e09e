"""The ``kinelab`` command line.

``kinelab info FILE`` describes a recording; ``kinelab formats`` lists the readers;
``kinelab segment INPUT --out DIR`` runs the method and writes ``segments.csv``.
Errors that a user's input can cause are printed as one line on stderr and exit with
status 2 (never a traceback); ``--traceback`` shows the full trace for bug reports.
"""

from __future__ import annotations

import argparse
import signal
import sys
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from kinelab.errors import KinelabError

__all__ = ["main"]

EXIT_USAGE = 2  # bad input or usage: argparse uses 2 as well
EXIT_INTERNAL = 1


def _cmd_info(args: argparse.Namespace) -> int:
    from kinelab.io import load
    from kinelab.joint_centres import MARKERS_NAME
    from kinelab.joint_centres.markersets import describe_recognition, recognise

    ds = load(args.file, **({"format": args.format} if args.format else {}))
    from kinelab.joint_centres.subjects import select_subject, subject_names

    print(describe(ds))
    names = subject_names(ds)
    if len(names) > 1:
        print(f"subjects:  {len(names)}: {', '.join(names)} (each segmented on its own markers)")
        for name in names:
            print()
            print(f"subject {name}:")
            print(describe_recognition(select_subject(ds, name)))
        return 0
    print()
    text = describe_recognition(ds)  # which joint model matched, with which markers, why
    if recognise(ds).model != MARKERS_NAME or ds.attrs.get("kind") == "joints":
        print(text)
        return 0
    from kinelab.joint_centres.functional import auto_body, describe_inferred

    verdict = auto_body(ds)  # no rule fits: what the motion says, and auto's choice
    if verdict.accepted:
        head = "joint model: inferred from the motion (no rule fits the labels; see below)"
        text = text.replace("joint model: markers", head, 1)
    print(text)
    print()
    print(describe_inferred(ds, verdict))
    return 0


def describe(ds) -> str:
    """A human-readable summary of a position dataset (what ``kinelab info`` prints)."""
    pos = ds["position"]
    n_frames, n_markers = pos.sizes["time"], pos.sizes["marker"]
    rate = float(ds.attrs["rate"])
    missing = np.isnan(pos.values).any(axis=2).mean(axis=0)
    lines = [
        f"file:      {ds.attrs.get('source', '')}",
        f"format:    {ds.attrs.get('format', '')}",
        f"rate:      {rate:g} Hz",
        f"frames:    {n_frames}",
        f"duration:  {n_frames / rate:.3f} s",
        f"units:     {ds.attrs['units']}",
        f"markers:   {n_markers}",
    ]
    for key in ("kind", "subjects", "first_frame"):
        if key in ds.attrs:
            lines.append(f"{key + ':':<10} {ds.attrs[key]}")
    lines.append(f"missing:   {100 * float(np.isnan(pos.values).mean()):.1f}% of samples")
    width = max(len(str(m)) for m in ds["marker"].values)
    lines.append("")
    lines.append(f"  {'marker':<{width}}  missing")
    for label, frac in zip(ds["marker"].values, missing, strict=True):
        lines.append(f"  {label:<{width}}  {100 * frac:6.1f}%")
    return "\n".join(lines)


def _cmd_formats(args: argparse.Namespace) -> int:
    from kinelab.io import readers

    for name, reader in sorted(readers().items()):
        options = ", ".join(reader.options) or "-"
        print(
            f"{name:<14} {' '.join(reader.suffixes):<10} {reader.description}  [options: {options}]"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    from kinelab._version import __version__

    parser = argparse.ArgumentParser(
        prog="kinelab",
        description="Attention points from motion capture (joint centres, speed, bells, pruning).",
    )
    parser.add_argument("--version", action="version", version=f"kinelab {__version__}")
    parser.add_argument(
        "--traceback", action="store_true", help="show the full traceback on errors (bug reports)"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    info = sub.add_parser("info", help="describe a recording (rate, frames, units, markers, gaps)")
    info.add_argument("file", help="recording: .c3d, .tsv, .csv, .trc, .bvh, .mat or .nc")
    info.add_argument("--format", help="force a reader (see `kinelab formats`)")
    info.set_defaults(func=_cmd_info)

    formats = sub.add_parser("formats", help="list the file formats kinelab reads")
    formats.set_defaults(func=_cmd_formats)

    for register in _extra_commands():
        register(sub)
    return parser


# Further sub-commands (segment, ...) live in their own modules; each has a register(sub).
def _extra_commands() -> list[Callable[[argparse._SubParsersAction], None]]:
    from kinelab.cli import animate, batch, segment, stream

    return [segment.register, animate.register, batch.register, stream.register]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stdout(io.StringIO()) as out:
    ...     status = main(["formats"])
    >>> status, "c3d" in out.getvalue().split()
    (0, True)
    >>> main(["info", "no-such-file.c3d"])  # one line on stderr, exit status 2
    2
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = _exit_cleanly_on_sigterm()
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = _show_warning
        try:
            return int(args.func(args) or 0)
        except KinelabError as exc:
            if args.traceback:
                raise
            print(f"kinelab: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        except KeyboardInterrupt:
            print("kinelab: interrupted", file=sys.stderr)
            return 130
        except Exception as exc:  # a bug: still one line, with a way to get the details
            if args.traceback:
                raise
            print(
                f"kinelab: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} "
                "(please report it; rerun with --traceback for details)",
                file=sys.stderr,
            )
            return EXIT_INTERNAL
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)


def _exit_cleanly_on_sigterm():
    """Turn SIGTERM into SystemExit so atomic writes remove their temporary files.

    Returns the previous handler (None when it cannot be set outside the main thread).
    """

    def terminate(signum, frame):  # noqa: ARG001
        raise SystemExit(128 + signum)

    try:
        return signal.signal(signal.SIGTERM, terminate)
    except ValueError:  # not in the main thread (e.g. main() called from a worker thread)
        return None


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"kinelab: warning: {' '.join(str(message).split())}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

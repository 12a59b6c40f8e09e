"""``kinelab stream`` and ``kinelab replay``: the online segmenter on files and live streams.

``kinelab stream INPUT --replay --out EVENTS.jsonl`` runs a recording through
:class:`kinelab.OnlineSegmenter` as fast as it can and writes one JSON object per event.
``kinelab stream --lsl NAME`` segments a live Lab Streaming Layer marker stream and
publishes the events (an LSL marker stream, and JSON lines on stdout);
``kinelab replay FILE --lsl NAME`` publishes a recording as such a live stream.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from kinelab._atomic import atomic_path
from kinelab.cli.segment import add_joints_option, parse_rule_params
from kinelab.errors import KinelabError, OutputError
from kinelab.settings import DEFAULTS, PAPER

__all__ = ["register", "online_options"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``stream`` and ``replay`` sub-commands to the parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="kinelab")
    >>> sub = parser.add_subparsers(dest="command")
    >>> register(sub)
    >>> args = parser.parse_args(["stream", "take.c3d", "--replay", "--out", "events.jsonl"])
    >>> args.command, args.replay, args.out, args.lsl, args.func.__name__
    ('stream', True, 'events.jsonl', None, '_cmd_stream')
    >>> args = parser.parse_args(["replay", "take.c3d", "--lsl", "dancer", "--speed", "2"])
    >>> args.command, args.lsl, args.speed, args.loop, args.func.__name__
    ('replay', 'dancer', 2.0, False, '_cmd_replay')
    """
    p = sub.add_parser(
        "stream",
        help="online segmentation: a file replayed (--replay --out) or a live LSL stream (--lsl)",
        description=(
            "Causal, frame-by-frame segmentation with predicted end time and end point at "
            "each peak. With --replay, INPUT is read and pushed as fast as possible; events "
            "go to --out as JSON lines. With --lsl NAME, the LSL stream NAME is read live and "
            "the events are published as the LSL marker stream NAME-events and printed as "
            "JSON lines."
        ),
    )
    p.add_argument("input", nargs="?", help="recording to replay (with --replay)")
    p.add_argument("--replay", action="store_true", help="replay INPUT as fast as possible")
    p.add_argument("--out", help="events file (.jsonl) for --replay; '-' for stdout")
    p.add_argument("--lsl", metavar="NAME", help="read the live LSL marker stream NAME")
    p.add_argument(
        "--chunk",
        type=int,
        metavar="FRAMES",
        help=(
            "--replay: frames pushed at a time (default: "
            f"{DEFAULTS.replay_chunk:g} s of frames; event times do not depend on it)"
        ),
    )
    p.add_argument(
        "--duration", type=float, metavar="S", help="--lsl: stop after this many seconds"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=DEFAULTS.stream_timeout,
        metavar="S",
        help="--lsl: give up when no stream is found / no data comes for this long (s)",
    )
    p.add_argument(
        "--sites",
        metavar="FILE",
        help="start from the landing sites in FILE (if it exists) and save what was learnt "
        "there at the end (JSON, kinelab.online.write_landing): a later trial of the same "
        "task then predicts from the earlier ones",
    )
    add_online_options(p)
    p.set_defaults(func=_cmd_stream)

    r = sub.add_parser(
        "replay",
        help="publish a recording as a live LSL marker stream (for trying `stream --lsl`)",
        description=(
            "Publishes FILE's markers as an LSL stream of type MoCap (3 channels per marker, "
            "labels 'MARKER_X' ..., unit metres) at its frame rate times --speed."
        ),
    )
    r.add_argument("input", help="recording (.c3d, .tsv, .csv, .trc, .bvh, .mat, .nc)")
    r.add_argument("--lsl", required=True, metavar="NAME", help="name of the stream to publish")
    r.add_argument(
        "--speed",
        type=float,
        default=DEFAULTS.publish_speed,
        help="playback speed (1 = real time)",
    )
    r.add_argument("--loop", action="store_true", help="start again at the end")
    r.add_argument("--format", help="force a reader (see `kinelab formats`)")
    r.set_defaults(func=_cmd_replay)


def add_online_options(p: argparse.ArgumentParser) -> None:
    """The segmenter's options (those of ``kinelab segment`` that apply online)."""
    add_joints_option(p)
    p.add_argument("--rule", default=PAPER.rule, help="online pruning rule (paper, none)")
    p.add_argument(
        "--rule-param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the rule: min_overlap=0.5",
    )
    p.add_argument("--cutoff", type=float, metavar="HZ", help="low-pass cut-off, Hz")
    p.add_argument("--max-gap", type=float, metavar="S", help="longest gap interpolated, s")
    p.add_argument("--rest-speed", type=float, metavar="M_S", help="speed counted as rest, m/s")
    p.add_argument("--min-distance", type=float, metavar="M", help="smallest movement kept, m")
    p.add_argument(
        "--placement",
        default=DEFAULTS.online_placement,
        choices=("onset", "crossing", "flank"),
        help="boundaries at the fitted onset/end (default), at the rest-speed crossing, or "
        "by the offline onset rule on the flanks (starts emitted at the peak)",
    )
    p.add_argument(
        "--prediction",
        default=DEFAULTS.online_prediction,
        choices=("minimum-jerk", "adaptive"),
        help="the end predicted at a peak: the symmetric minimum-jerk bell (default), or "
        "the bell shape learnt from the stream's completed bells",
    )
    p.add_argument(
        "--direction",
        default=DEFAULTS.online_prediction_direction,
        choices=("heading", "onset"),
        help="the landing point predicted at a peak: along the joint's current heading "
        "(default), or along the line from the movement's onset through the joint now",
    )
    p.add_argument(
        "--landing",
        default=DEFAULTS.online_landing,
        choices=("auto", "sites", "kinematic"),
        help="the landing point at a peak: where an earlier movement of the joint ended, "
        "once such sites have predicted its ends better than the kinematics (auto, the "
        "default), whenever one fits (sites), or from the kinematics alone (kinematic)",
    )
    p.add_argument("--format", help="force a reader (see `kinelab formats`)")


def online_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments for :class:`kinelab.OnlineSegmenter` from parsed options.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="demo")
    >>> add_online_options(parser)
    >>> args = parser.parse_args(
    ...     ["--joints", "markers", "--rule", "paper", "--cutoff", "8",
    ...      "--rule-param", "min_overlap=0.5"]
    ... )
    >>> options = online_options(args)
    >>> sorted(options)
    ['cutoff', 'direction', 'landing', 'min_overlap', 'model', 'placement', 'prediction', 'rule']
    >>> options["model"], options["rule"], options["cutoff"], options["min_overlap"]
    ('markers', 'paper', 8.0, 0.5)
    >>> online_options(parser.parse_args(["--rule-param", "gap=1"]))
    Traceback (most recent call last):
    ...
    kinelab.errors.KinelabError: unknown online rule parameter(s) gap: min_overlap
    """
    options: dict[str, Any] = {
        "model": args.joints,
        "rule": args.rule,
        "placement": args.placement,
        "prediction": args.prediction,
        "direction": args.direction,
        "landing": args.landing,
    }
    for name in ("cutoff", "max_gap", "rest_speed", "min_distance"):
        value = getattr(args, name)
        if value is not None:
            options[name] = value
    params = parse_rule_params(args.rule_param)
    unknown = sorted(set(params) - {"min_overlap"})
    if unknown:
        raise KinelabError(f"unknown online rule parameter(s) {', '.join(unknown)}: min_overlap")
    if "min_overlap" in params:
        options["min_overlap"] = params["min_overlap"]
    return options


def _cmd_stream(args: argparse.Namespace) -> int:
    if args.lsl and args.replay:
        raise KinelabError("choose one of --replay (a file) and --lsl NAME (a live stream)")
    if args.lsl:
        if args.input:
            raise KinelabError("--lsl reads a live stream: give no INPUT file")
        from kinelab.lsl import segment_stream

        return segment_stream(
            args.lsl,
            settings=online_options(args),
            duration=args.duration,
            timeout=args.timeout,
            sites=args.sites,
        )
    if not args.replay:
        raise KinelabError("give --replay INPUT --out EVENTS.jsonl, or --lsl NAME")
    if not args.input:
        raise KinelabError("--replay needs an INPUT recording")
    if not args.out:
        raise KinelabError("--replay needs --out EVENTS.jsonl (or --out - for stdout)")
    from kinelab.io import load
    from kinelab.online import event_json, read_landing, stream_dataset, write_landing

    path = Path(args.input)
    if args.out != "-":
        out = Path(args.out)
        if out.exists() and out.resolve() == path.resolve():
            raise OutputError(f"{str(out)!r}: --out is the input file; choose another name")
        if not out.parent.is_dir():
            raise OutputError(f"{str(out)!r}: folder {str(out.parent)!r} does not exist")
        if out.is_dir():
            raise OutputError(f"{str(out)!r}: --out is a folder; give a file name (.jsonl)")
    options = online_options(args)
    sites = _sites_file(args.sites, path)
    if sites is not None and sites.exists():
        options.update(read_landing(sites))
    ds = load(path, **({"format": args.format} if args.format else {}))
    seg, events = stream_dataset(ds, chunk=args.chunk, **options)
    if sites is not None:
        write_landing(seg, sites)
    text = "".join(event_json(e) + "\n" for e in events)
    if args.out == "-":
        sys.stdout.write(text)
        return 0
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    counts = {k: sum(e["type"] == k for e in events) for k in ("start", "peak", "end")}
    print(
        f"{len(seg.joints)} joints ({seg.joint_model}), {ds.sizes['time']} frames: "
        f"{counts['start']} starts, {counts['peak']} peaks, {counts['end']} ends; "
        f"delay compensated {1000 * seg.delay:.1f} ms"
    )
    print(f"wrote {out}")
    return 0


def _sites_file(name: str | None, *inputs: Path) -> Path | None:
    """``--sites FILE`` as a path, refused where it would overwrite an input or a folder."""
    if name is None:
        return None
    sites = Path(name)
    if sites.is_dir():
        raise OutputError(f"{name!r}: --sites is a folder; give a file name (.json)")
    if not sites.parent.is_dir():
        raise OutputError(f"{name!r}: folder {str(sites.parent)!r} does not exist")
    for other in inputs:
        if sites.exists() and other.exists() and sites.resolve() == other.resolve():
            raise OutputError(f"{name!r}: --sites is the input file; choose another name")
    return sites


def _cmd_replay(args: argparse.Namespace) -> int:
    from kinelab.io import load
    from kinelab.lsl import publish_recording

    if not (args.speed > 0):
        raise KinelabError(f"--speed must be > 0, got {args.speed!r}")
    ds = load(args.input, **({"format": args.format} if args.format else {}))
    return publish_recording(ds, args.lsl, speed=args.speed, loop=args.loop)

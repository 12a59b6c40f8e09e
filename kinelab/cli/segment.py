"""``kinelab segment``: the paper's method on one recording, written to an output folder."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from kinelab.errors import KinelabError
from kinelab.outputs import OUTPUT_FILES, check_output_folder
from kinelab.settings import DEFAULTS

__all__ = [
    "register",
    "add_segment_options",
    "add_joints_option",
    "parse_rule_params",
    "segment_options",
    "show_progress",
]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``segment`` sub-command to the parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="kinelab")
    >>> sub = parser.add_subparsers(dest="command")
    >>> register(sub)
    >>> args = parser.parse_args(["segment", "take.c3d", "--out", "out", "--cutoff", "8"])
    >>> args.command, args.input, args.out, args.cutoff, args.figures, args.func.__name__
    ('segment', 'take.c3d', 'out', 8.0, False, '_cmd_segment')
    """
    p = sub.add_parser(
        "segment",
        help="find attention points (kept bells) in a recording; writes segments.csv, params.json",
        description=(
            "Joint centres -> speed -> velocity-based extrema -> bells -> dependency pruning. "
            "Writes OUT/segments.csv (one row per bell, kept and removed) and OUT/params.json."
        ),
    )
    p.add_argument(
        "input",
        nargs="?",
        help="recording (.c3d, .tsv, .csv, .trc, .bvh, .mat, .nc); default with --params: "
        "the recording that run used",
    )
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument(
        "--params",
        metavar="PARAMS_JSON",
        help="repeat a run: every setting (mapping, rule, parameters) from its params.json",
    )
    p.add_argument(
        "--figures",
        action="store_true",
        help="also write speed_bells.png, timeline.png and animation.html (plays in any browser)",
    )
    p.add_argument(
        "--submovements",
        action="store_true",
        help=(
            "decompose each joint's velocity into minimum-jerk submovements and prune those "
            "instead of bells; also writes submovements.csv"
        ),
    )
    p.add_argument(
        "--events",
        action="store_true",
        help=(
            "also write events.csv (start and end of each kept attention segment, with the "
            "file's frame numbers) and, for a C3D input, events.c3d: a copy with these events"
        ),
    )
    add_segment_options(p)
    p.set_defaults(func=_cmd_segment)


def add_joints_option(p: argparse.ArgumentParser) -> None:
    """``--joints``: the joint model of step 1 (``segment``, ``batch``, ``animate``, ``stream``).

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="demo")
    >>> add_joints_option(parser)
    >>> parser.parse_args(["--joints", "plug-in-gait"])
    Namespace(joints='plug-in-gait')
    >>> parser.parse_args([]).joints == DEFAULTS.model
    True
    """
    p.add_argument(
        "--joints",
        default=DEFAULTS.model,
        metavar="MODEL_OR_MAPPING",
        help="joint model: auto, plug-in-gait, markers, a shipped mapping name, or a JSON file",
    )


def add_segment_options(p: argparse.ArgumentParser) -> None:
    """The method's options, shared by ``segment``, ``batch`` and ``animate``.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="demo")
    >>> add_segment_options(parser)
    >>> args = parser.parse_args(["--rule", "paper", "--exclude", "Stick*", "--no-edges"])
    >>> args.rule, args.exclude, args.no_edges, args.rest_speed
    ('paper', ['Stick*'], True, None)
    """
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar on stderr (none either when stderr is not a terminal)",
    )
    add_joints_option(p)
    p.add_argument(
        "--rule",
        default=DEFAULTS.rule,
        help=(
            "pruning rule: lineage, paper, chain, peak_speed, none, or your own as "
            "package.module:function"
        ),
    )
    p.add_argument(
        "--rule-param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the rule, e.g. --rule-param min_overlap=0.3 (repeatable)",
    )
    p.add_argument(
        "--cutoff", type=float, default=DEFAULTS.cutoff, metavar="HZ", help="low-pass cut-off, Hz"
    )
    p.add_argument(
        "--max-gap",
        type=float,
        default=DEFAULTS.max_gap,
        metavar="S",
        help="longest gap interpolated, s",
    )
    p.add_argument("--rest-speed", type=float, metavar="M_S", help="speed counted as rest, m/s")
    p.add_argument(
        "--min-distance", type=float, metavar="M", help="smallest movement kept by extrema, m"
    )
    p.add_argument(
        "--no-edges",
        action="store_true",
        help="do not treat the first/last valid samples as bell boundaries",
    )
    p.add_argument(
        "--subject",
        metavar="NAME",
        help="segment one subject of a multi-subject file (`kinelab info` lists them)",
    )
    p.add_argument(
        "--exclude",
        action="append",
        default=[],
        metavar="PATTERN",
        help="leave out markers whose labels match (shell pattern, e.g. 'Stick*'; repeatable)",
    )
    p.add_argument(
        "--include",
        action="append",
        default=[],
        metavar="PATTERN",
        help="never treat these markers as props (by default props are left out of the joints)",
    )
    p.add_argument("--format", help="force a reader (see `kinelab formats`)")


def parse_rule_params(items: list[str]) -> dict[str, Any]:
    """Parse ``NAME=VALUE`` strings; values are read as JSON when they can be (numbers, true).

    Parameters
    ----------
    items : list of str
        The ``--rule-param`` values.

    Returns
    -------
    dict
        Name → value.

    Raises
    ------
    kinelab.KinelabError
        For an item without ``=`` or without a name.

    Examples
    --------
    >>> parse_rule_params(["min_overlap=0.3", "note=fast", "strict=true"])
    {'min_overlap': 0.3, 'note': 'fast', 'strict': True}
    """
    params: dict[str, Any] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        if not sep or not name.strip():
            raise KinelabError(f"--rule-param expects NAME=VALUE, got {item!r}")
        try:
            params[name.strip()] = json.loads(raw)
        except json.JSONDecodeError:
            params[name.strip()] = raw
    return params


def segment_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments for :func:`kinelab.segment` from parsed command-line options.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="demo")
    >>> add_segment_options(parser)
    >>> args = parser.parse_args(
    ...     ["--joints", "markers", "--rule", "paper", "--cutoff", "8",
    ...      "--rule-param", "min_overlap=0.3", "--no-edges"]
    ... )
    >>> options = segment_options(args)
    >>> sorted(options)
    ['cutoff', 'edges', 'max_gap', 'min_overlap', 'model', 'rule']
    >>> options["model"], options["rule"], options["cutoff"], options["edges"]
    ('markers', 'paper', 8.0, False)
    >>> options["min_overlap"]
    0.3
    """
    rule: Any = args.rule
    if ":" in str(rule):  # a rule of one's own: package.module:function
        from kinelab.reproduce import import_rule

        rule = import_rule(str(rule))
    options: dict[str, Any] = {
        "model": args.joints,
        "rule": rule,
        "cutoff": args.cutoff,
        "max_gap": args.max_gap,
        "edges": not args.no_edges,
    }
    if args.rest_speed is not None:
        options["rest_speed"] = args.rest_speed
    if args.min_distance is not None:
        options["min_distance"] = args.min_distance
    options.update(parse_rule_params(args.rule_param))
    if getattr(args, "submovements", False):
        options["level"] = "submovement"
    if getattr(args, "subject", None):
        options["subject"] = args.subject  # taken out by kinelab.pipeline.segment_file
    if getattr(args, "exclude", None):
        options["exclude"] = list(args.exclude)  # (so are these two)
    if getattr(args, "include", None):
        options["include"] = list(args.include)
    return options


def show_progress(args: argparse.Namespace) -> bool:
    """Progress bars only on a terminal, and not with ``--no-progress`` (logs stay clean).

    Examples
    --------
    >>> import argparse
    >>> show_progress(argparse.Namespace(no_progress=True))
    False
    """
    import sys

    return not getattr(args, "no_progress", False) and sys.stderr.isatty()


def _cmd_segment(args: argparse.Namespace) -> int:
    if args.params:  # repeat a recorded run
        from kinelab.reproduce import options_from_params

        recorded, options = options_from_params(args.params)
        path = Path(args.input) if args.input else recorded
    elif args.input:
        path, options = Path(args.input), segment_options(args)
    else:
        raise KinelabError("segment needs an INPUT recording (or --params PARAMS_JSON)")
    out = Path(args.out)
    check_output_folder(out, [path])
    from kinelab.pipeline import segment_file

    result = segment_file(path, out, options, args.format)
    written = [out / name for name in OUTPUT_FILES]
    if result.submovements is not None:
        written.append(out / "submovements.csv")
    if args.events:
        from kinelab.outputs import write_events

        written += write_events(result, out, input=path)
    if args.figures:
        import matplotlib

        matplotlib.use("Agg")  # the command line never opens windows
        from kinelab.viz.export import write_figures

        written += write_figures(result, out, progress=show_progress(args))
    print(result.summary())
    print()
    print("wrote " + ", ".join(str(p) for p in written))
    return 0

"""``kinelab animate``: the attention-point animation of a recording, as HTML, GIF or MP4."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kinelab.cli.segment import add_segment_options, segment_options, show_progress
from kinelab.errors import KinelabError, OutputError
from kinelab.settings import DEFAULTS

__all__ = ["register"]

SUFFIXES = (".html", ".htm", ".gif", ".mp4")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``animate`` sub-command to the parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="kinelab")
    >>> sub = parser.add_subparsers(dest="command")
    >>> register(sub)
    >>> args = parser.parse_args(["animate", "take.c3d", "--out", "take.html", "--view", "side"])
    >>> args.command, args.input, args.out, args.view, args.func.__name__
    ('animate', 'take.c3d', 'take.html', 'side', '_cmd_animate')
    """
    p = sub.add_parser(
        "animate",
        help="the attention-point viewer as .html (WebGL, any browser), or a .gif/.mp4 animation",
        description=(
            "Segments the recording (same options as `kinelab segment`) and renders the stick "
            "figure with the attention points highlighted while their bell is active."
        ),
    )
    p.add_argument("input", help="recording (.c3d, .tsv, .csv, .trc, .bvh, .mat, .nc)")
    p.add_argument("--out", required=True, help="output file: .html, .gif or .mp4 (needs ffmpeg)")
    p.add_argument(
        "--fps",
        type=float,
        help=(
            f".gif/.mp4: frames per second (default {DEFAULTS.gif_fps:g} gif, "
            f"{DEFAULTS.mp4_fps:g} mp4)"
        ),
    )
    p.add_argument("--dpi", type=float, help=".gif/.mp4: resolution of the frames")
    p.add_argument(
        "--speed",
        type=float,
        metavar="FACTOR",
        help=".gif/.mp4: playback speed (default 1 = real time; 0.25 = four times slower)",
    )
    p.add_argument(
        "--view",
        default=DEFAULTS.view,
        help="front, back, side, left, top, or AZIMUTH,ELEVATION (default %(default)s)",
    )
    p.add_argument(
        "--predictions",
        action=argparse.BooleanOptionalAction,
        default=DEFAULTS.viewer_predictions,
        help=(
            ".html: also draw, from each movement's peak until it ends, where and when the "
            "online segmenter predicts it lands (default: %(default)s)"
        ),
    )
    p.add_argument("--start", type=float, help="first time shown, s")
    p.add_argument("--stop", type=float, help="last time shown, s")
    add_segment_options(p)
    p.set_defaults(func=_cmd_animate)


def _view(text: str):
    if "," in text:
        azim, elev = (float(v) for v in text.split(",", 1))
        return (azim, elev)
    return text


def _cmd_animate(args: argparse.Namespace) -> int:
    from kinelab.io import load
    from kinelab.pipeline import segment
    from kinelab.viz.export import export_animation

    path, out = Path(args.input), Path(args.out)
    if out.resolve() == path.resolve():
        raise OutputError(f"{str(out)!r}: --out is the input file; choose another name")
    if out.suffix.lower() not in SUFFIXES:
        raise OutputError(f"{str(out)!r}: choose an output ending in {', '.join(SUFFIXES)}")
    if not out.parent.is_dir():
        raise OutputError(f"{str(out)!r}: folder {str(out.parent)!r} does not exist")
    html = out.suffix.lower() in (".html", ".htm")
    if args.predictions and not html:
        raise KinelabError(f"{str(out)!r}: --predictions applies to the .html viewer only")
    ds = load(path, **({"format": args.format} if args.format else {}))
    result = segment(ds, **segment_options(args))
    # the HTML viewer also draws the markers left out of the joints (props), faint
    extra: dict[str, Any] = {"markers": ds, "predictions": args.predictions} if html else {}
    written = export_animation(
        result,
        out,
        fps=args.fps,
        dpi=args.dpi,
        speed=args.speed,
        progress=show_progress(args),
        view=_view(args.view),
        start=args.start,
        stop=args.stop,
        **extra,
    )
    print(f"wrote {written} ({written.stat().st_size / 1e6:.1f} MB)")
    return 0

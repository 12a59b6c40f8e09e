"""Export the attention-point animation to HTML, GIF or MP4.

:func:`export_animation` renders an :class:`kinelab.animation.AttentionAnimator` frame by
frame (with a tqdm progress bar) and writes, atomically:

- ``.html``/``.htm`` — the WebGL viewer (:mod:`kinelab.viz.webgl`): one self-contained
  page holding the three.js bundle and the data (quantised, compressed positions, speeds,
  bells); rotate, zoom, play in the browser, with no server and no network. About 0.4 MB
  per recorded minute of 39 markers at 100 Hz, plus the 0.55 MB bundle.
- ``.gif`` — an animated GIF written with Pillow.
- ``.mp4`` — H.264 video through ffmpeg (which must be installed).

GIF and MP4 frames are drawn by matplotlib (:class:`kinelab.animation.AttentionAnimator`).
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from kinelab._atomic import atomic_path
from kinelab.errors import KinelabError, OutputError
from kinelab.settings import DEFAULTS as SETTINGS

__all__ = [
    "export_animation",
    "write_figures",
    "busiest_joints",
    "FORMATS",
    "DEFAULTS",
    "FIGURE_FILES",
    "SPEED_BELLS_JOINTS",
]

#: Most joints drawn in ``speed_bells.png`` by :func:`write_figures`: beyond this many
#: curves the figure is unreadable (and the legend outgrows the axes), so only the
#: :func:`busiest_joints` are drawn, as its title says.
SPEED_BELLS_JOINTS = SETTINGS.speed_bells_joints

#: The files :func:`write_figures` writes (``kinelab segment --figures``), in this order.
FIGURE_FILES = ("speed_bells.png", "timeline.png", "animation.html")

#: File suffixes handled by :func:`export_animation` and the format they select.
FORMATS = {".html": "html", ".htm": "html", ".gif": "gif", ".mp4": "mp4"}

#: Default frames per second and resolution (dpi) of the GIF and MP4 formats (from
#: :data:`kinelab.settings.DEFAULTS`).
DEFAULTS: dict[str, dict[str, float]] = {
    "html": {},
    "gif": {"fps": SETTINGS.gif_fps, "dpi": SETTINGS.gif_dpi},
    "mp4": {"fps": SETTINGS.mp4_fps, "dpi": SETTINGS.mp4_dpi},
}

FFMPEG_MISSING = "ffmpeg not found; install it or use .html/.gif"


def export_animation(
    result: Any,
    path: str | Path,
    *,
    format: str | None = None,
    fps: float | None = None,
    dpi: float | None = None,
    speed: float | None = None,
    progress: bool = True,
    autoplay: bool = True,
    **kwargs: Any,
) -> Path:
    """Write the attention-point animation of ``result`` as an HTML viewer, a GIF or an MP4.

    Parameters
    ----------
    result : kinelab.segmentation.Segmentation
        The segmentation to animate.
    path : str or pathlib.Path
        Output file, written atomically (a complete file or nothing).
    format : {"html", "gif", "mp4"}, optional
        Default: from the suffix (``.html``/``.htm``, ``.gif``, ``.mp4``).
    fps : float, optional
        GIF/MP4 only: frames per second; default 10 for GIF, 25 for MP4 (the HTML viewer
        plays the recording's own frames at any speed).
    dpi : float, optional
        GIF/MP4 only: resolution of the (6.4 × 7.2 in) figure; default 60 for GIF
        (384 × 432 px), 100 for MP4.
    speed : float, optional
        GIF/MP4 only: playback speed, recording seconds per second of video (default 1,
        real time; 0.25 = slow motion, four times as many frames). The HTML viewer has its
        own speed control.
    progress : bool, default True
        GIF/MP4: show a tqdm progress bar (on stderr) while frames render.
    autoplay : bool, default True
        HTML only: start playing when the page opens.
    **kwargs
        HTML: passed to :func:`kinelab.viz.webgl.viewer_payload` (``view``, ``trail``,
        ``start``, ``stop``, ``follow``, ``props``, ``markers``, ``predictions``: the
        predicted landing points of the online segmenter, drawn from each peak until its
        movement ends). GIF/MP4: passed to
        :class:`kinelab.animation.AttentionAnimator` (``view``, ``trail``, ``start``,
        ``stop``, ``joints``, ``truth``, ``timeline``, ``style``, ``labels``, ``key``,
        ``figsize``).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    kinelab.KinelabError
        For an unsupported format, bad settings, an unbuilt viewer bundle (HTML; run
        ``make``), and for MP4 when ffmpeg is not installed (checked before rendering).
    kinelab.OutputError
        If the output folder does not exist.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> result = segment(synthetic_dancer(duration=1).positions)
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "dancer.gif"
    >>> export_animation(result, out, fps=5, dpi=30, progress=False).stat().st_size > 0
    True
    """
    path = Path(path)
    if format is None:
        kind = FORMATS.get(path.suffix.lower())
        if kind is None:
            raise KinelabError(
                f"{str(path)!r}: cannot export to {path.suffix or 'a file without suffix'!r}; "
                f"use one of {', '.join(sorted(FORMATS))}"
            )
    elif format in DEFAULTS:
        kind = format
    else:
        raise KinelabError(f"format must be 'html', 'gif' or 'mp4', got {format!r}")
    if not path.parent.is_dir():
        raise OutputError(f"{str(path)!r}: folder {str(path.parent)!r} does not exist")
    if kind == "html":
        if fps is not None or dpi is not None:
            raise KinelabError(
                "fps and dpi apply to .gif/.mp4; the HTML viewer plays the recording's frames"
            )
        if speed is not None:
            raise KinelabError("speed applies to .gif/.mp4; the HTML viewer has its own control")
        from kinelab.viz.webgl import write_viewer_html

        return write_viewer_html(result, path, autoplay=autoplay, **kwargs)
    if kind == "mp4" and not _ffmpeg_available():
        raise KinelabError(f"{str(path)!r}: {FFMPEG_MISSING}")
    fps = float(DEFAULTS[kind]["fps"] if fps is None else fps)
    dpi = float(DEFAULTS[kind]["dpi"] if dpi is None else dpi)
    if not dpi > 0:
        raise KinelabError(f"dpi must be positive, got {dpi}")

    from kinelab.viz.animation import AttentionAnimator

    speed = SETTINGS.playback_speed if speed is None else speed
    animator = AttentionAnimator(result, fps=fps, dpi=dpi, speed=speed, **kwargs)
    with atomic_path(path) as tmp:
        if kind == "gif":
            _write_gif(animator, tmp, path, progress)
        else:
            _write_mp4(animator, tmp, path, dpi, progress)
    return path


def write_figures(
    result: Any, out: Path, /, *, animation: bool = True, progress: bool = True
) -> list[Path]:
    """Write the paper's figures (and the HTML animation) of a segmentation into ``out``.

    Parameters
    ----------
    result : kinelab.Segmentation
        The segmentation to show.
    out : pathlib.Path
        An existing folder.
    animation : bool, default True
        Also write ``animation.html`` (self-contained; plays in any browser, offline).
    progress : bool, default True
        Show a progress bar while the animation renders.

    Returns
    -------
    list of pathlib.Path
        The files written (each atomically): ``speed_bells.png``, ``timeline.png`` and
        ``animation.html`` (:data:`FIGURE_FILES`). ``speed_bells.png`` shows every joint
        with a kept bell, or, beyond :data:`SPEED_BELLS_JOINTS` of them, the
        :func:`busiest_joints` (its title says how many of how many).

    Notes
    -----
    The figures are drawn with matplotlib's current backend (the command line and
    :func:`kinelab.run_batch` select the non-interactive ``Agg``) and closed after saving.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> result = segment(reach_positions([Reach(0.5, 1.0, (0.2, 0.0, 0.0))], joints=["RHand"]))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [p.name for p in write_figures(result, Path(tmp), animation=False)]
    ['speed_bells.png', 'timeline.png']
    """
    import matplotlib.pyplot as plt

    from kinelab.viz.figures import describe, plot_speed_bells, plot_timeline

    written = []
    overlay = True if getattr(result, "submovements", None) is not None else None
    kept = result.segments
    joints = list(dict.fromkeys(kept["joint"])) or None
    title: str | bool = True
    if joints is not None and len(joints) > SPEED_BELLS_JOINTS:
        shown = busiest_joints(result, SPEED_BELLS_JOINTS)
        title = (
            f"Joint speed and its bells: the {len(shown)} joints with the most attention "
            f"points (of {len(joints)} with any) — {describe(result)}"
        )
        joints = shown
    for name, draw in (
        (
            "speed_bells.png",
            lambda: plot_speed_bells(result, joints, submovements=overlay, title=title),
        ),
        ("timeline.png", lambda: plot_timeline(result)),
    ):
        artists = draw()
        try:
            with atomic_path(out / name) as tmp:
                artists.figure.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
        finally:
            plt.close(artists.figure)
        written.append(out / name)
    if animation:
        written.append(export_animation(result, out / "animation.html", progress=progress))
    return written


def busiest_joints(result: Any, n: int = SPEED_BELLS_JOINTS, /) -> list[str]:
    """The ``n`` joints with the most kept bells (attention points), in the joints' order.

    Parameters
    ----------
    result : kinelab.Segmentation
        A segmentation.
    n : int, default :data:`SPEED_BELLS_JOINTS`
        How many joints (an integer >= 1).

    Returns
    -------
    list of str
        At most ``n`` joints with at least one kept bell: most kept bells first, ties
        broken by the larger summed distance of the kept bells (m), then by the joints'
        order; returned in the order of ``result.joint_names``.

    Examples
    --------
    >>> from kinelab import segment
    >>> from kinelab.synthetic.reaches import Reach, reach_positions
    >>> result = segment(reach_positions(
    ...     [Reach(0.5, 1.0, (0.2, 0.0, 0.0), ("RHand",)), Reach(2.0, 0.8, (0, 0.2, 0), ("LHand",)),
    ...      Reach(3.5, 0.8, (0, 0.3, 0), ("LHand",))], joints=["RHand", "LHand"]))
    >>> busiest_joints(result, 1)
    ['LHand']
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise KinelabError(f"n must be an integer >= 1, got {n!r}")
    kept = result.segments
    names = [str(j) for j in result.joint_names]
    per = kept.groupby(kept["joint"].astype(str))
    counts, travel = per.size(), per["distance"].sum()
    ranked = sorted(
        counts.index,
        key=lambda j: (-int(counts[j]), -float(travel[j]), names.index(j) if j in names else 0),
    )
    chosen = set(ranked[:n])
    return [j for j in names if j in chosen]


# ----------------------------------------------------------------------------- helpers
def _ffmpeg_available() -> bool:
    from matplotlib import animation

    return shutil.which("ffmpeg") is not None and animation.writers.is_available("ffmpeg")


@contextmanager
def _progress_bar(total: int, desc: str, enabled: bool) -> Iterator[Any]:
    """A tqdm bar, or a silent stand-in when disabled or tqdm is not installed."""
    bar = None
    if enabled:
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - tqdm is a dependency
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=total, desc=desc, unit="frame", leave=False)

    class _Silent:
        def update(self, n: int = 1) -> None:
            pass

    try:
        yield bar if bar is not None else _Silent()
    finally:
        if bar is not None:
            bar.close()


def _frames(animator: Any, path: Path, progress: bool) -> Iterator[Any]:
    """Render every frame; yield it as an RGB :class:`PIL.Image.Image`."""
    import numpy as np
    from PIL import Image

    canvas = animator.figure.canvas
    with _progress_bar(animator.n_frames, f"rendering {path.name}", progress) as bar:
        for i in range(animator.n_frames):
            animator.update(i)
            canvas.draw()
            rgba = np.asarray(canvas.buffer_rgba())
            yield Image.fromarray(rgba[..., :3].copy())
            bar.update(1)


def _write_gif(animator: Any, tmp: Path, path: Path, progress: bool) -> None:
    from PIL import Image

    frames = [
        im.quantize(colors=128, dither=Image.Dither.NONE)
        for im in _frames(animator, path, progress)
    ]
    duration = max(10, int(round(1000.0 / animator.fps)))
    frames[0].save(
        tmp,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=duration,
        loop=0,
        disposal=1,
    )


def _write_mp4(animator: Any, tmp: Path, path: Path, dpi: float, progress: bool) -> None:
    from matplotlib.animation import FFMpegWriter

    writer = FFMpegWriter(fps=animator.fps, codec="h264", extra_args=["-f", "mp4"])
    try:
        with writer.saving(animator.figure, str(tmp), dpi):
            with _progress_bar(animator.n_frames, f"rendering {path.name}", progress) as bar:
                for i in range(animator.n_frames):
                    animator.update(i)
                    writer.grab_frame()
                    bar.update(1)
    except (OSError, subprocess.CalledProcessError) as exc:
        raise KinelabError(f"{str(path)!r}: ffmpeg failed: {exc}") from exc

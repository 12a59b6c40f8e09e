"""Export the attention-point animation to HTML, GIF or MP4.

:func:`export_animation` renders an :class:`kinelab.viz.animation.AttentionAnimator` frame by
frame (with a tqdm progress bar) and writes, atomically:

- ``.html``/``.htm`` — one self-contained page: the frames embedded as base64 PNG (or
  JPEG) images and a small player (play/pause, step, scrubber, speed, loop; space and the
  arrow keys). It plays in any browser from the file, with no server and no network.
- ``.gif`` — an animated GIF written with Pillow.
- ``.mp4`` — H.264 video through ffmpeg (which must be installed).

The defaults keep the 30 s bundled sample's HTML well under 10 MB: 15 frames/s, 80 dpi
(512 × 576 px), 64-colour PNG frames of about 7 kB — 4.2 MB in all, 5.6 MB with the truth
rows on the timeline (see :func:`export_animation`, Notes).
"""

from __future__ import annotations

import base64
import html
import io
import json
import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from kinelab._atomic import atomic_path
from kinelab.errors import KinelabError, OutputError

__all__ = ["export_animation", "FORMATS", "DEFAULTS"]

#: File suffixes handled by :func:`export_animation` and the format they select.
FORMATS = {".html": "html", ".htm": "html", ".gif": "gif", ".mp4": "mp4"}

#: Default frames per second and resolution (dpi) per format.
DEFAULTS = {
    "html": {"fps": 15.0, "dpi": 80.0},
    "gif": {"fps": 10.0, "dpi": 60.0},
    "mp4": {"fps": 25.0, "dpi": 100.0},
}

FFMPEG_MISSING = "ffmpeg not found; install it or use .html/.gif"


def export_animation(
    result: Any,
    path: str | Path,
    *,
    fps: float | None = None,
    dpi: float | None = None,
    quality: int = 70,
    frame_format: str = "png",
    progress: bool = True,
    autoplay: bool = True,
    **kwargs: Any,
) -> Path:
    """Render the attention-point animation of ``result`` to an HTML, GIF or MP4 file.

    Parameters
    ----------
    result : kinelab.pipeline.Segmentation
        The segmentation to animate.
    path : str or pathlib.Path
        Output file; its suffix selects the format: ``.html``/``.htm``, ``.gif`` or
        ``.mp4``. Written atomically (a complete file or nothing).
    fps : float, optional
        Frames per second; default 15 for HTML, 10 for GIF, 25 for MP4.
    dpi : float, optional
        Resolution in dots per inch of the (6.4 × 7.2 in) figure; default 80 for HTML
        (512 × 576 px), 60 for GIF (384 × 432 px), 100 for MP4.
    quality : int, default 70
        JPEG quality (1-95) of the HTML frames when ``frame_format="jpeg"``.
    frame_format : {"png", "jpeg"}, default "png"
        Image format of the HTML frames. PNG frames are reduced to a 64-colour palette:
        crisp lines and text, and about half the size of JPEG at quality 70 for these
        flat drawings.
    progress : bool, default True
        Show a tqdm progress bar (on stderr) while frames render.
    autoplay : bool, default True
        HTML only: start playing when the page opens.
    **kwargs
        Passed on to :class:`kinelab.viz.animation.AttentionAnimator`: ``view``, ``trail``
        (s), ``start``, ``stop`` (s), ``joints``, ``truth``, ``timeline``, ``style``,
        ``labels``, ``key``, ``figsize`` (in).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    kinelab.KinelabError
        For an unsupported suffix, bad settings, and for ``.mp4`` when ffmpeg is not
        installed (checked before anything is rendered).
    kinelab.OutputError
        If the output folder does not exist.

    Notes
    -----
    Size of the HTML file ≈ 6 kB of page + frames × (image size × 4/3 for base64).
    Measured on the bundled 30 s sample (``data_samples/dancer_30s.c3d``, 450 frames at
    the defaults, matplotlib 3.11, with the joint labels and the key): PNG frames give
    4.2 MB (5.6 MB with ``truth``); JPEG frames at quality 70 give 11.8 MB with ``truth``
    (9.5 MB at quality 50), so JPEG needs a lower ``quality``, ``fps`` or ``dpi`` to stay
    under 10 MB. Rendering takes about 10 s (20 ms per frame).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from kinelab.synthetic.dancer import synthetic_dancer
    >>> from kinelab.pipeline import segment
    >>> result = segment(synthetic_dancer(duration=1).positions)
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "dancer.html"
    >>> export_animation(result, out, fps=5, progress=False).stat().st_size < 200_000
    True
    """
    path = Path(path)
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise KinelabError(
            f"{str(path)!r}: cannot export to {path.suffix or 'a file without suffix'!r}; "
            f"use one of {', '.join(sorted(FORMATS))}"
        )
    if not path.parent.is_dir():
        raise OutputError(f"{str(path)!r}: folder {str(path.parent)!r} does not exist")
    if frame_format not in ("jpeg", "png"):
        raise KinelabError(f"frame_format must be 'jpeg' or 'png', got {frame_format!r}")
    if not (isinstance(quality, int) and 1 <= quality <= 95):
        raise KinelabError(f"quality must be an int between 1 and 95, got {quality!r}")
    if kind == "mp4" and not _ffmpeg_available():
        raise KinelabError(f"{str(path)!r}: {FFMPEG_MISSING}")
    fps = float(DEFAULTS[kind]["fps"] if fps is None else fps)
    dpi = float(DEFAULTS[kind]["dpi"] if dpi is None else dpi)
    if not dpi > 0:
        raise KinelabError(f"dpi must be positive, got {dpi}")

    from kinelab.viz.animation import AttentionAnimator

    animator = AttentionAnimator(result, fps=fps, dpi=dpi, **kwargs)
    with atomic_path(path) as tmp:
        if kind == "html":
            _write_html(animator, tmp, path, quality, frame_format, progress, autoplay)
        elif kind == "gif":
            _write_gif(animator, tmp, path, progress)
        else:
            _write_mp4(animator, tmp, path, dpi, progress)
    return path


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


def _encode(image: Any, frame_format: str, quality: int) -> str:
    buf = io.BytesIO()
    if frame_format == "jpeg":
        image.save(buf, format="JPEG", quality=quality, optimize=True)
    else:
        from PIL import Image

        palette = image.quantize(colors=64, method=Image.Quantize.FASTOCTREE)
        palette.save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _write_html(
    animator: Any,
    tmp: Path,
    path: Path,
    quality: int,
    frame_format: str,
    progress: bool,
    autoplay: bool,
) -> None:
    width, height = animator.figure.canvas.get_width_height()
    source = ""
    params = getattr(animator.result, "params", None) or {}
    if isinstance(params, dict):
        source = str(params.get("source") or "")
    title = f"kinelab attention points — {source}" if source else "kinelab attention points"
    head = _HTML_HEAD.format(
        title=html.escape(title), width=width, height=height, last=animator.n_frames - 1
    )
    settings = {
        "fps": animator.fps,
        "mime": f"image/{frame_format}",
        "autoplay": bool(autoplay),
        "times": [round(float(t), 4) for t in animator.times],
    }
    with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(head)
        fh.write("<script>\nconst KL = " + json.dumps(settings) + ";\nKL.frames = [\n")
        for image in _frames(animator, path, progress):
            fh.write('"' + _encode(image, frame_format, quality) + '",\n')
        fh.write("];\n" + _PLAYER_JS + "</script>\n</body>\n</html>\n")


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


_HTML_HEAD = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="kinelab">
<title>{title}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 1em; color: #222; }}
h1 {{ font-size: 1.05em; font-weight: 600; }}
#kl-player {{ display: inline-block; }}
#kl-frame {{ display: block; width: {width}px; max-width: 100%; height: auto;
  border: 1px solid #ddd; }}
.kl-controls {{ display: flex; gap: .4em; align-items: center; margin-top: .4em; }}
.kl-controls input[type=range] {{ flex: 1; }}
#kl-time {{ font-variant-numeric: tabular-nums; min-width: 11em; }}
.kl-help {{ color: #777; font-size: .8em; }}
</style>
</head>
<body>
<h1>{title}</h1>
<div id="kl-player">
<img id="kl-frame" width="{width}" height="{height}" alt="attention-point animation frame">
<div class="kl-controls">
<button id="kl-play" type="button">Play</button>
<button id="kl-prev" type="button" title="previous frame">&#9664;</button>
<button id="kl-next" type="button" title="next frame">&#9654;</button>
<input id="kl-scrub" type="range" min="0" max="{last}" value="0" step="1"
  aria-label="frame">
</div>
<div class="kl-controls">
<span id="kl-time"></span>
<label>speed <select id="kl-speed"><option>0.25</option><option>0.5</option>
<option selected>1</option><option>2</option></select></label>
<label><input id="kl-loop" type="checkbox" checked> loop</label>
</div>
<p class="kl-help">Space: play/pause &middot; &larr;/&rarr;: step one frame</p>
</div>
"""

_PLAYER_JS = """(function () {
  var n = KL.frames.length, i = 0, playing = false, last = null, acc = 0;
  var img = document.getElementById("kl-frame");
  var scrub = document.getElementById("kl-scrub");
  var play = document.getElementById("kl-play");
  var label = document.getElementById("kl-time");
  var speed = document.getElementById("kl-speed");
  var loop = document.getElementById("kl-loop");
  function show(k) {
    i = Math.max(0, Math.min(n - 1, k));
    img.src = "data:" + KL.mime + ";base64," + KL.frames[i];
    scrub.value = i;
    label.textContent = "t = " + KL.times[i].toFixed(2) + " s (frame " + (i + 1) + "/" + n + ")";
  }
  function tick(now) {
    if (!playing) return;
    if (last === null) last = now;
    acc += (now - last) / 1000 * KL.fps * parseFloat(speed.value);
    last = now;
    var step = Math.floor(acc);
    if (step > 0) {
      acc -= step;
      var k = i + step;
      if (k >= n) {
        if (loop.checked) { k = k % n; } else { show(n - 1); setPlaying(false); return; }
      }
      show(k);
    }
    window.requestAnimationFrame(tick);
  }
  function setPlaying(p) {
    playing = p;
    play.textContent = p ? "Pause" : "Play";
    if (p) {
      if (i >= n - 1) show(0);
      last = null; acc = 0;
      window.requestAnimationFrame(tick);
    }
  }
  play.addEventListener("click", function () { setPlaying(!playing); });
  document.getElementById("kl-prev").addEventListener("click", function () {
    setPlaying(false); show(i - 1);
  });
  document.getElementById("kl-next").addEventListener("click", function () {
    setPlaying(false); show(i + 1);
  });
  scrub.addEventListener("input", function () {
    setPlaying(false); show(parseInt(scrub.value, 10));
  });
  document.addEventListener("keydown", function (e) {
    if (e.target && e.target.tagName === "SELECT") return;
    if (e.key === " ") { e.preventDefault(); setPlaying(!playing); }
    else if (e.key === "ArrowLeft") { e.preventDefault(); setPlaying(false); show(i - 1); }
    else if (e.key === "ArrowRight") { e.preventDefault(); setPlaying(false); show(i + 1); }
  });
  show(0);
  if (KL.autoplay && n > 1) setPlaying(true);
})();
"""

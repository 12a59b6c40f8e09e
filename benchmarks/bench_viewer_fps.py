"""Frames per second of the WebGL viewer playing a 2-minute, 39-marker recording.

Usage (from the repository root)::

    python benchmarks/bench_viewer_fps.py [--seconds 5] [--repeats 3] [--predictions]

Exports the viewer page (:func:`kinelab.export_animation`) of a synthetic dancer of
2 minutes shown marker by marker (39 joints at 100 Hz, 0.5 mm noise, occlusions), opens it
in headless Chromium (Debian's ``chromium`` driven by Playwright, WebGL by SwiftShader:
the CPU draws, as on a laptop without a usable GPU driver, so this is the slow case) at
1366×768, presses Space and counts the viewer's ``requestAnimationFrame`` callbacks while
playing. Reports

- frames per second while playing (goal: >= 50) and the milliseconds of JavaScript per
  drawn frame;
- baseline: the ``requestAnimationFrame`` rate of an empty page in the same browser, same
  flags and viewport, measured in the same run (the browser's own frame clock, 60 Hz when
  nothing holds it back); the ratio viewer / empty page (goal: >= 50 / 60 = 0.83);
- the CPU time all Chromium processes (renderer, GPU process running SwiftShader, browser)
  used per frame, for the viewer and the empty page (Linux ``/proc``). On a machine whose
  cores are busy with other work the frame rate drops by waiting, the CPU per frame much
  less: at most 20 ms per frame is what 50 frames/s needs from one free core.

Median of ``--repeats`` runs of ``--seconds`` each, with the 1-minute load average (the
browser shares the machine's cores). Written to ``benchmarks/_results/bench_viewer_fps.json``.
Needs ``chromium`` and the ``playwright`` Python package, and the built bundle
(``make viewer``); says so and exits 0 when one is missing. ``--predictions`` measures the
page made with ``predictions=True`` (the online segmenter's predicted landing points drawn
too), written to ``bench_viewer_fps_predictions.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import DATA, RESULTS  # noqa: E402
from kinelab import export_animation, segment, synthetic_dancer  # noqa: E402
from kinelab.viz.webgl import bundle_path  # noqa: E402

#: Chromium without network, sandbox or GPU; WebGL through SwiftShader (as tests/ use it).
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
GOAL_FPS = 50.0

EMPTY_PAGE = """<!DOCTYPE html><html><body><script>
window.frames_ = 0;
const tick = () => { window.frames_++; requestAnimationFrame(tick); };
requestAnimationFrame(tick);
</script></body></html>"""


def browser_cpu_s() -> float:
    """CPU seconds (user + system) used so far by this process's Chromium descendants.

    Linux ``/proc`` only (NaN elsewhere): every process whose chain of parents reaches this
    one and whose command is chromium (browser, GPU, renderer and utility processes).
    """
    proc = Path("/proc")
    if not proc.is_dir():
        return float("nan")
    parent: dict[int, int] = {}
    stats: dict[int, list[str]] = {}
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            text = (entry / "stat").read_text()
        except OSError:
            continue
        name = text[text.index("(") + 1 : text.rindex(")")]
        fields = text[text.rindex(")") + 2 :].split()
        parent[int(entry.name)] = int(fields[1])
        if "chrom" in name.lower():
            stats[int(entry.name)] = fields
    me = os.getpid()
    ticks = 0
    for pid, fields in stats.items():
        p, seen = pid, 0
        while p not in (0, 1, me) and seen < 64:
            p, seen = parent.get(p, 0), seen + 1
        if p == me:
            ticks += int(fields[11]) + int(fields[12])  # utime, stime
    return ticks / os.sysconf("SC_CLK_TCK")


def page_file(predictions: bool = False) -> Path:
    """The exported viewer page of the 2-minute, 39-marker recording (with predictions).

    Made once and again whenever the bundle is newer than it (the page inlines the bundle:
    a page kept from an older build would measure the older viewer).
    """
    DATA.mkdir(parents=True, exist_ok=True)
    path = DATA / f"viewer_fps_2min_39markers{'_predictions' if predictions else ''}.html"
    if not path.exists() or path.stat().st_mtime < bundle_path().stat().st_mtime:
        rec = synthetic_dancer(duration=120.0, seed=3, gaps=4)
        result = segment(rec.positions, model="markers")
        export_animation(result, path, autoplay=False, predictions=predictions)
    return path


def empty_rate(browser, seconds: float) -> dict[str, float]:
    """requestAnimationFrame callbacks per second and browser CPU ms per frame, empty page."""
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    try:
        page = context.new_page()
        page.set_content(EMPTY_PAGE)
        page.wait_for_function("window.frames_ > 5")
        cpu = browser_cpu_s()
        a = page.evaluate("[window.frames_, performance.now()]")
        page.wait_for_timeout(1000 * seconds)
        b = page.evaluate("[window.frames_, performance.now()]")
        cpu = browser_cpu_s() - cpu
    finally:
        context.close()
    return {
        "empty_page_fps": (b[0] - a[0]) / ((b[1] - a[1]) / 1000.0),
        "empty_page_cpu_ms_per_frame": 1000.0 * cpu / max(1, b[0] - a[0]),
    }


def viewer_rate(browser, url: str, seconds: float) -> dict[str, float]:
    """Frames per second and JavaScript ms per frame of the viewer while it plays."""
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    snapshot = "window.kinelabViewer.snapshot()"
    try:
        page = context.new_page()
        page.route("**/*", lambda r: r.continue_() if r.request.url == url else r.abort())
        page.goto(url)
        page.wait_for_function("window.kinelabViewer && window.kinelabViewer.stats.renders > 0")
        page.keyboard.press("Space")
        page.wait_for_timeout(500)  # past the first frames (shader compilation)
        cpu = browser_cpu_s()
        a = page.evaluate(snapshot)
        page.wait_for_timeout(1000 * seconds)
        b = page.evaluate(snapshot)
        cpu = browser_cpu_s() - cpu
    finally:
        context.close()
    if not (a["playing"] and b["playing"]):
        raise RuntimeError("the viewer did not play")
    frames = b["playingFrames"] - a["playingFrames"]
    elapsed = (b["playingMs"] - a["playingMs"]) / 1000.0
    draws = b["renders"] - a["renders"]
    return {
        "fps": frames / elapsed,
        "draw_ms": (b["drawMs"] - a["drawMs"]) / max(1, draws),
        "cpu_ms_per_frame": 1000.0 * cpu / max(1, frames),
        "played_s": b["time"] - a["time"],
        "elapsed_s": elapsed,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--predictions", action="store_true", help="the page with predictions")
    args = parser.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    missing = [
        what
        for what, ok in (
            ("chromium", chromium is not None),
            ("the playwright package", sync_playwright is not None),
            ("the viewer bundle (make viewer)", bundle_path().is_file()),
        )
        if not ok
    ]
    if missing:
        print(f"bench_viewer_fps: not measured, missing {', '.join(missing)}")
        return 0
    path = page_file(args.predictions)
    size_mb = path.stat().st_size / 1e6
    runs = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=FLAGS, timeout=60_000)
        try:
            for _ in range(args.repeats):
                base = empty_rate(browser, args.seconds)
                view = viewer_rate(browser, path.as_uri(), args.seconds)
                ratio = view["fps"] / base["empty_page_fps"]
                runs.append({**base, **view, "ratio": ratio})
        finally:
            browser.close()
    med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    report = {
        "recording": "synthetic dancer, 2 min, 39 markers shown as joints, 100 Hz",
        "predictions": bool(args.predictions),
        "page_mb": size_mb,
        "page_mb_per_min": size_mb / 2.0,
        "seconds": args.seconds,
        "runs": runs,
        **med,
        "goal_fps": GOAL_FPS,
        "cpus": os.cpu_count(),
        "loadavg": os.getloadavg()[0],
    }
    print(
        f"viewer playing 2 min x 39 markers{' with predictions' if args.predictions else ''} "
        f"({size_mb:.2f} MB page, 1366x768, SwiftShader): "
        f"{med['fps']:.1f} frames/s (goal >= {GOAL_FPS:g}), {med['draw_ms']:.2f} ms of "
        f"JavaScript per frame; empty page {med['empty_page_fps']:.1f} frames/s; ratio "
        f"{med['ratio']:.2f} (goal >= {GOAL_FPS / 60:.2f}); load {report['loadavg']:.1f} "
        f"on {os.cpu_count()} cores"
    )
    print(
        f"browser CPU per frame: viewer {med['cpu_ms_per_frame']:.1f} ms, empty page "
        f"{med['empty_page_cpu_ms_per_frame']:.1f} ms (at most {1000 / GOAL_FPS:g} ms for "
        f"{GOAL_FPS:g} frames/s on one free core)"
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    name = "bench_viewer_fps_predictions.json" if args.predictions else "bench_viewer_fps.json"
    (RESULTS / name).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

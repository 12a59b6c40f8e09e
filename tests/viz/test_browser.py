"""The exported WebGL viewer in a real headless browser, with no server and no network.

Uses Debian's chromium (installed by .ci/run) driven by Playwright's Python client with
``executable_path`` (Playwright's own browser download is never used), WebGL through
SwiftShader (``--use-angle=swiftshader``: no GPU needed). Skips with a reason where either
is missing, or where the viewer bundle is not built (``make viewer``).
"""

from __future__ import annotations

import io
import shutil

import numpy as np
import pytest

import kinelab
from kinelab.viz.webgl import bundle_path

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.skipif(CHROMIUM is None, reason="no chromium browser on this machine"),
    pytest.mark.skipif(not bundle_path().is_file(), reason="viewer bundle not built (make viewer)"),
]

# Flags that keep Chromium from reaching for the network on a closed machine, as root, and
# give it WebGL without a GPU (SwiftShader).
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
HOSTILE = "</script><img src=x onerror=alert(1)>"
SNAPSHOT = "window.kinelabViewer.snapshot()"


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)


@pytest.fixture(scope="module")
def two_minutes(tmp_path_factory):
    """A 2-minute, 39-marker recording shown marker by marker (39 joints at 100 Hz)."""
    rec = kinelab.synthetic_dancer(duration=120.0, seed=3, gaps=4)
    result = kinelab.segment(rec.positions, model="markers")
    path = tmp_path_factory.mktemp("html") / "attention points é.html"
    kinelab.export_animation(result, path, autoplay=False)
    return result, path


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS, timeout=60_000)
        try:
            yield chromium
        finally:
            chromium.close()


class Page:
    """A page of ``browser`` recording every request, page error and dialog."""

    def __init__(self, browser, url):
        self.context = browser.new_context(viewport={"width": 1366, "height": 768})
        self.requests: list[str] = []
        self.errors: list[str] = []
        self.dialogs: list[str] = []
        self.context.on("request", lambda r: self.requests.append(r.url))
        # anything but the file itself is refused (and recorded above)
        self.context.route(
            "**/*",
            lambda route: (
                route.continue_() if route.request.url == url else route.abort("blockedbyclient")
            ),
        )
        self.page = self.context.new_page()
        self.page.set_default_timeout(30_000)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("dialog", lambda d: (self.dialogs.append(d.message), d.dismiss()))
        self.page.goto(url)
        self.page.wait_for_function(
            "window.kinelabViewer && window.kinelabViewer.stats.renders > 0"
        )

    def snapshot(self):
        return self.page.evaluate(SNAPSHOT)

    def drawn(self, action):
        """Do ``action()`` and wait until the viewer has drawn the picture it asked for."""
        before = self.snapshot()["renders"]
        action()
        self.page.wait_for_function(
            f"window.kinelabViewer.stats.renders > {before} && !window.kinelabViewer.dirty"
        )

    def canvas(self) -> np.ndarray:
        return _pixels(self.page.locator(".klv-stage canvas").screenshot())

    def close(self):
        self.context.close()


def test_size_is_at_most_1_mb_per_recorded_minute(two_minutes):
    _, path = two_minutes
    size = path.stat().st_size
    assert size <= 2 * 1_000_000, f"{size / 2e6:.2f} MB per minute"
    # the data, bundle apart, is much smaller than float32 positions (12000 x 39 x 3 x 4 bytes)
    data = size - bundle_path().stat().st_size
    assert data < 0.3 * 12_000 * 39 * 3 * 4


def test_viewer_draws_plays_rotates_and_jumps_offline(browser, two_minutes):
    result, path = two_minutes
    p = Page(browser, path.as_uri())
    try:
        page = p.page
        webgl = page.evaluate(
            "window.kinelabViewer.renderer.getContext() instanceof WebGL2RenderingContext"
        )
        first = p.snapshot()
        before = p.canvas()
        # Space plays: time runs and the picture changes
        page.keyboard.press("Space")
        page.wait_for_function(f"{SNAPSHOT}.time > 0.8")
        playing = p.snapshot()
        page.keyboard.press("Space")  # pause
        paused = p.snapshot()
        after_play = p.canvas()
        # a drag on the paused canvas rotates the view
        box = page.locator(".klv-stage canvas").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 180, y + 30, steps=8)
        page.mouse.up()
        page.wait_for_timeout(100)
        rotated = p.snapshot()
        after_drag = p.canvas()
        # ArrowRight steps one frame
        page.keyboard.press("ArrowRight")
        stepped = p.snapshot()
        # a click on a kept bell of the timeline jumps to its start
        bell = page.evaluate(
            """() => {
              const v = window.kinelabViewer, b = v.bells, r = v.timeline.getBoundingClientRect();
              const k = b.kept.findIndex((kept, i) => kept && b.end[i] - b.start[i] > 0.4
                                                  && b.start[i] > 10);
              const row = v._rows.indexOf(b.joint[k]);
              const x = r.left + v._timeToX((b.start[k] + b.end[k]) / 2, r.width);
              const y = r.top + 4 + (row + 0.5) * v._rowHeight;
              return {x, y, start: b.start[k], joint: v.data.joints[b.joint[k]]};
            }"""
        )
        page.mouse.click(bell["x"], bell["y"])
        jumped = p.snapshot()
        # the removed bells appear on demand
        page.check(".klv-side input[type=checkbox] >> nth=1")
        rows_with_removed = page.evaluate("window.kinelabViewer._rows.length")
        rows_kept = len(set(result.segments["joint"]))
    finally:
        p.close()
    assert webgl
    assert first["playing"] is False and first["time"] == 0
    assert playing["playing"] and not paused["playing"] and paused["time"] > 0.8
    assert (
        np.abs(after_play - before).mean() > 0.02 and (np.abs(after_play - before) > 30).sum() > 50
    )
    assert before.std() > 3 and (before < 200).mean() > 0.002  # a real picture, not blank
    assert rotated["camera"] != paused["camera"] and rotated["time"] == paused["time"]
    assert (np.abs(after_drag - after_play) > 30).sum() > 200
    assert stepped["frame"] == paused["frame"] + 1
    assert jumped["time"] == pytest.approx(bell["start"]) and not jumped["playing"]
    assert rows_with_removed > rows_kept
    assert p.errors == [] and p.dialogs == []
    # self-contained: nothing but the file itself was requested
    assert p.requests == [path.as_uri()], p.requests


def test_playing_draws_frames_continuously(browser, two_minutes, record_property):
    # The 50 frames/s goal is a speed goal: benchmarks/bench_viewer_fps.py measures it
    # against the browser's own frame clock. Here: playback runs in the browser and keeps
    # drawing (a loose bound a loaded 2-core CI machine meets), and the rate is reported.
    _, path = two_minutes
    p = Page(browser, path.as_uri())
    try:
        p.page.keyboard.press("Space")
        p.page.wait_for_timeout(500)
        a = p.snapshot()
        p.page.wait_for_timeout(2000)
        b = p.snapshot()
    finally:
        p.close()
    frames = b["playingFrames"] - a["playingFrames"]  # requestAnimationFrame callbacks
    fps = frames / ((b["playingMs"] - a["playingMs"]) / 1000.0)
    record_property("frames_per_second", round(fps, 1))
    print(f"viewer playing 2 min x 39 markers: {fps:.1f} frames/s")
    assert b["time"] > a["time"] and p.errors == []
    # a picture is drawn when the shown frame changes: at 100 Hz data, in every callback
    assert b["renders"] - a["renders"] >= frames - 1
    assert frames >= 5, f"{frames} frames drawn in 2 s of playback ({fps:.1f} frames/s)"


def test_slow_playback_draws_only_new_frames(browser, two_minutes):
    # at 0.1x the 100 Hz recording shows 10 new frames a second: the scene is drawn for
    # those, not in every requestAnimationFrame callback, and the clock still follows
    _, path = two_minutes
    p = Page(browser, path.as_uri())
    try:
        p.page.select_option(".klv-controls select", "0.1")
        p.page.keyboard.press("Space")
        p.page.wait_for_timeout(300)
        a = p.snapshot()
        p.page.wait_for_timeout(1500)
        b = p.snapshot()
        clock = p.page.locator(".klv-clock").text_content()
    finally:
        p.close()
    frames = b["playingFrames"] - a["playingFrames"]
    new = b["frame"] - a["frame"]
    drawn = b["renders"] - a["renders"]
    assert b["playing"] and p.errors == []
    elapsed = (b["playingMs"] - a["playingMs"]) / 1000.0
    assert abs((b["time"] - a["time"]) - 0.1 * elapsed) < 0.01  # 0.1 s played per second
    assert frames > new + 5, (frames, new)  # more callbacks than new frames, or no test
    assert new - 1 <= drawn <= new + 1, (drawn, new, frames)
    shown = float(clock.split(" s /")[0])
    assert abs(shown - b["time"]) <= 0.05, (clock, b["time"])  # the clock follows


def test_removed_bells_are_drawn_in_the_scene_on_demand(browser, two_minutes):
    _, path = two_minutes
    p = Page(browser, path.as_uri())
    try:
        page = p.page
        # the WebGL picture alone: the joint labels (DOM over the canvas) hidden
        page.evaluate("window.kinelabViewer.labelLayer.style.visibility = 'hidden'")
        # the middle of a removed bell whose joint is in no kept bell then
        moment = page.evaluate(
            """() => {
              const b = window.kinelabViewer.bells;
              for (let k = 0; k < b.start.length; k++) {
                if (b.kept[k] || b.end[k] - b.start[k] < 0.3) continue;
                const t = b.middle[k];
                const busy = b.start.some((s, i) => b.kept[i] && b.joint[i] === b.joint[k]
                                                    && s <= t && t <= b.end[i]);
                if (!busy) return {t, joint: window.kinelabViewer.data.joints[b.joint[k]]};
              }
              return null;
            }"""
        )
        p.drawn(lambda: page.evaluate(f"window.kinelabViewer.seek({moment['t']})"))
        hidden = p.snapshot()
        off = p.canvas()
        box = page.locator(".klv-side input[type=checkbox] >> nth=1")
        p.drawn(box.check)
        shown = p.snapshot()
        on = p.canvas()
        grey_labels = page.evaluate(
            "[...document.querySelectorAll('.klv-label.klv-removed')]"
            ".filter(e => e.style.display !== 'none').map(e => e.textContent)"
        )
        p.drawn(box.uncheck)
        again = p.snapshot()
        off_again = p.canvas()
    finally:
        p.close()
    assert moment is not None
    assert hidden["removed"] == [] and not hidden["showRemoved"]
    assert moment["joint"] in shown["removed"] and shown["showRemoved"]
    assert moment["joint"] not in shown["active"]  # drawn as removed, not as attention
    assert moment["joint"] in grey_labels
    assert shown["time"] == hidden["time"] and shown["camera"] == hidden["camera"]
    # the removed bells' joints appear in the picture, and go when unchecked
    assert (np.abs(on - off) > 30).sum() > 20
    assert again["removed"] == [] and np.abs(off_again - off).max() < 1
    assert p.errors == []


def test_a_second_subject_in_its_colour_and_props_faint(browser, tmp_path):
    import warnings

    from PIL import Image

    from tests.joint_centres import markerset_files as mf

    a, b = mf.dancer(seed=5, duration=6.0), mf.dancer(seed=6, duration=6.0)
    ds = mf.with_props(mf.two_subjects(a, b, sync=False), sync=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)  # "left out of the joints"
        result = kinelab.segment(ds)
    path = tmp_path / "two players.html"
    kinelab.export_animation(result, path, autoplay=False, markers=ds)
    p = Page(browser, path.as_uri())
    try:
        page = p.page
        page.evaluate("window.kinelabViewer.labelLayer.style.visibility = 'hidden'")
        png = page.locator(".klv-stage canvas").screenshot()
        rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
        state = page.evaluate(
            """() => {
              const v = window.kinelabViewer, d = v.data, a = v.jointBalls.geometry.attributes;
              const c = a.color.array;
              const scale = (j) => a.size.array[j];
              const colour = (j) => [c[3 * j], c[3 * j + 1], c[3 * j + 2]];
              const bones = v.boneMesh.instanceColor.array;
              const bone = (k) => Array.from(bones.slice(3 * k, 3 * k + 3));
              const first = d.edges.findIndex(([x]) => d.subject[x] === 0);
              const second = d.edges.findIndex(([x]) => d.subject[x] === 1);
              const props = d.joints.map((n, j) => j).filter((j) => d.prop[j]);
              const r = v.canvas.getBoundingClientRect();
              const onScreen = props.map((j) => {
                const n = v.n, P = v.positions, i = v.frame();
                const q = v._v.set(P[3 * j * n + i], P[(3 * j + 1) * n + i], P[(3 * j + 2) * n + i])
                  .project(v.camera);
                return [((q.x + 1) / 2) * r.width, ((1 - q.y) / 2) * r.height];
              });
              const body = d.joints.findIndex((n, j) => !d.prop[j] && !v.activeJoints.includes(j));
              return {subjects: d.subjects, props: props.map((j) => d.joints[j]),
                      propColour: colour(props[0]), propScale: scale(props[0]),
                      bodyScale: scale(body), first: bone(first), second: bone(second),
                      onScreen};
            }"""
        )
        # hovering one of Anna's joints names it, with its subject and speed
        spot = page.evaluate(
            """() => {
              const v = window.kinelabViewer, d = v.data, r = v.canvas.getBoundingClientRect();
              const j = d.joints.indexOf("Anna:Head"), n = v.n, P = v.positions, i = v.frame();
              const q = v._v.set(P[3 * j * n + i], P[(3 * j + 1) * n + i], P[(3 * j + 2) * n + i])
                .project(v.camera);
              return [r.left + ((q.x + 1) / 2) * r.width, r.top + ((1 - q.y) / 2) * r.height];
            }"""
        )
        p.drawn(lambda: page.mouse.move(*spot))
        tip = page.locator(".klv-tip").text_content()
        page.mouse.move(1, 1)
        # hide the props (the last joints) and look at the same picture again
        page.evaluate(
            "(() => { const v = window.kinelabViewer; v.draw(); "
            "v.jointBalls.geometry.setDrawRange(0, v.J - v.data.prop.filter(Boolean).length); "
            "v.renderer.render(v.scene, v.camera); })()"
        )
        without = p.canvas()
    finally:
        p.close()
    assert state["subjects"] == ["Derrick", "Anna"]
    assert state["props"] == ["Stick1", "Stick2"]
    assert tip.startswith("Anna:Head (Anna) · ") and tip.endswith(" m/s"), tip
    srgb = np.array([0x17, 0x64, 0xAB]) / 255.0
    blue = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)  # three.js
    assert np.allclose(state["second"], blue, atol=0.01)  # Anna's bones in her colour
    assert not np.allclose(state["first"], blue, atol=0.2)
    # her colour is on screen: bluish pixels (blue well above red; Derrick's are grey)
    bluish = (rgb[..., 2] - rgb[..., 0] > 80) & (rgb[..., 2] > 120)
    assert bluish.sum() > 100, bluish.sum()
    # props: light grey (linear 0.5 is sRGB #bcbcbc), smaller than the body's joints, and
    # drawn where they are (the picture there changes when they are hidden)
    assert min(state["propColour"]) > 0.5 and state["propScale"] < state["bodyScale"]
    grey = _pixels(png)
    for x, y in state["onScreen"]:
        xi, yi = int(round(x)), int(round(y))
        patch = (slice(max(0, yi - 3), yi + 4), slice(max(0, xi - 3), xi + 4))
        assert np.abs(grey[patch] - without[patch]).max() > 10, (x, y)
    assert p.errors == []


def test_hostile_labels_stay_text(browser, tmp_path):
    rec = kinelab.synthetic_dancer(duration=3.0, seed=5)
    ds = rec.positions
    labels = [str(m) for m in ds["marker"].values]
    labels[labels.index("RFIN")] = HOSTILE
    ds = ds.assign_coords(marker=labels)
    ds.attrs["source"] = f"{HOSTILE}.c3d"
    result = kinelab.segment(ds, model="markers", rule="none")
    path = tmp_path / f"{'x' * 3}.html"
    kinelab.export_animation(result, path, autoplay=False, predictions=True)
    text = path.read_text(encoding="utf-8")
    assert text.count("</script>") == 2  # the JSON's and the module's own ends, no other
    assert "<img" not in text.split('<script type="module">')[0]
    p = Page(browser, path.as_uri())
    try:
        page = p.page
        images = page.evaluate("document.images.length")
        title = page.title()
        shown = page.locator(".klv-title").text_content()
        joints = page.evaluate("window.kinelabViewer.data.joints")
        # the hostile joint's label, shown while its bell is active, is text
        k = page.evaluate(f"window.kinelabViewer.data.joints.indexOf({HOSTILE!r})")
        start = page.evaluate(
            f"(() => {{ const b = window.kinelabViewer.bells; "
            f"const i = b.joint.findIndex((j, i) => j === {k} && b.kept[i]); "
            f"return i < 0 ? null : b.middle[i]; }})()"
        )
        label = None
        if start is not None:
            page.evaluate(f"window.kinelabViewer.seek({start})")
            page.wait_for_timeout(150)
            label = page.evaluate(
                "[...document.querySelectorAll('.klv-label')].map(e => e.textContent)"
            )
        # and its predicted landing point's label, shown after its peak, is text too
        emitted = page.evaluate(
            f"(() => {{ const p = window.kinelabViewer.data.predictions; "
            f"const i = p.joint.indexOf({k}); return i < 0 ? null : p.emitted_at[i]; }})()"
        )
        predicted = []
        if emitted is not None:
            page.evaluate(f"window.kinelabViewer.seek({emitted + 0.01})")
            page.wait_for_timeout(150)
            predicted = page.evaluate(
                "[...document.querySelectorAll('.klv-label.klv-predicted')]"
                ".filter(e => e.style.display !== 'none').map(e => e.textContent)"
            )
        images_after = page.evaluate("document.images.length")
    finally:
        p.close()
    assert images == 0 and p.dialogs == [] and p.errors == []
    assert HOSTILE in title and HOSTILE in shown
    assert HOSTILE in joints
    assert start is not None and HOSTILE in label
    assert emitted is not None and any(t.startswith(f"{HOSTILE} ") for t in predicted)
    assert images_after == 0
    assert all(u.startswith("file:") for u in p.requests)


def test_a_prediction_is_drawn_from_its_peak_until_its_movement_ends(browser, tmp_path):
    import json

    from kinelab.synthetic.reaches import Reach, reach_positions

    reach = Reach(0.5, 0.8, (0.3, 0.0, 0.0), ("RHand",))
    ds = reach_positions([reach], joints=["RHand", "Head"], noise=5e-4)
    result = kinelab.segment(ds)
    path = tmp_path / "predicted.html"
    kinelab.export_animation(result, path, autoplay=False, predictions=True)
    p = Page(browser, path.as_uri())
    try:
        page = p.page
        pred = page.evaluate("window.kinelabViewer.data.predictions")
        emitted, until = pred["emitted_at"][0], pred["shown_until"][0]
        shown = {}
        pictures = {}
        page.evaluate("window.kinelabViewer.labelLayer.style.visibility = 'hidden'")
        for name, t in (("before", emitted - 0.05), ("after", until), ("during", emitted + 0.02)):
            p.drawn(lambda t=t: page.evaluate(f"window.kinelabViewer.seek({t})"))
            shown[name] = p.snapshot()["predicted"]
            pictures[name] = p.canvas()
        # the same frame without the predictions: the cross alone makes the difference
        p.drawn(lambda: page.evaluate("window.kinelabViewer.setPredictions(null)"))
        pictures["without"] = p.canvas()
        hidden = p.snapshot()["predicted"]
        p.drawn(lambda: page.evaluate(f"window.kinelabViewer.setPredictions({json.dumps(pred)})"))
        restored = p.snapshot()["predicted"]
        page.evaluate("window.kinelabViewer.labelLayer.style.visibility = ''")
        p.drawn(lambda: page.evaluate(f"window.kinelabViewer.seek({emitted + 0.02})"))
        labels = page.evaluate(
            "[...document.querySelectorAll('.klv-label.klv-predicted')]"
            ".filter(e => e.style.display !== 'none').map(e => e.textContent)"
        )
    finally:
        p.close()
    assert len(pred["emitted_at"]) == 1 and abs(pred["predicted_end"][0] - 1.3) < 0.04
    assert shown["before"] == [] and shown["after"] == []
    (during,) = shown["during"]
    assert during["joint"] == "RHand" and during["position"] == pred["position"][0]
    # the label: the joint and the time left to the predicted end, at the shown frame
    frame_t = round((emitted + 0.02) * 100) / 100
    left = f"{max(0.0, pred['predicted_end'][0] - frame_t):.2f} s"
    assert during["label"] == f"RHand {left}" and labels == [during["label"]]
    # the cross is in the picture while the prediction is active, and only the cross differs
    assert hidden == [] and restored == shown["during"]
    changed = np.abs(pictures["during"] - pictures["without"]) > 30
    assert changed.sum() > 10
    rows, cols = np.nonzero(changed)
    assert np.ptp(rows) < 60 and np.ptp(cols) < 60  # one small marker, not the whole picture
    assert p.errors == []


def test_a_live_prediction_is_drawn_until_the_kernel_removes_it(browser, tmp_path):
    import json

    pytest.importorskip("anywidget")
    from kinelab.synthetic.reaches import Reach, reach_positions
    from kinelab.viz.widgets import AttentionPlayer, LiveAttention

    reach = Reach(0.5, 0.8, (0.3, 0.0, 0.0), ("RHand",))
    ds = reach_positions([reach], joints=["RHand", "Head"], noise=5e-4)
    result = kinelab.segment(ds)
    live = LiveAttention(AttentionPlayer(result), kinelab.OnlineSegmenter.for_dataset(ds))
    frames, states = ds["position"].values, []
    for k in range(0, len(frames), 10):  # the states the widget's trait takes, in order
        live.push(frames[k : k + 10])
        if not states or live.player.viewer.predictions != states[-1][1]:
            states.append((live.player.time, live.player.viewer.predictions))
    (_, empty), (t_peak, drawn), (t_end, removed) = states
    path = tmp_path / "live.html"
    kinelab.export_animation(result, path, autoplay=False)
    p = Page(browser, path.as_uri())
    try:
        page = p.page
        seen = {}
        for name, payload, t in (
            ("at the peak", drawn, t_peak),
            ("past its predicted end", drawn, drawn["predicted_end"][0] + 0.3),
            ("after the end event", removed, t_end),
        ):
            p.drawn(lambda t=t, payload=payload: page.evaluate(
                f"window.kinelabViewer.setPredictions({json.dumps(payload)});"
                f"window.kinelabViewer.seek({t})"
            ))  # fmt: skip
            seen[name] = p.snapshot()["predicted"]
    finally:
        p.close()
    assert empty["joint"] == [] and drawn["shown_until"] == [None] and removed["joint"] == []
    (at_peak,) = seen["at the peak"]
    assert at_peak["joint"] == "RHand" and at_peak["position"] == drawn["position"][0]
    left = f"{max(0.0, drawn['predicted_end'][0] - t_peak):.2f} s"
    assert at_peak["label"] == f"RHand {left}"
    (late,) = seen["past its predicted end"]  # still moving: shown until removed, at 0 s left
    assert {**late, "label": ""} == {**at_peak, "label": ""} and late["label"] == "RHand 0.00 s"
    assert seen["after the end event"] == []
    assert p.errors == []


_MOUNT_LIVE = """async ([source, payload]) => {
  // the bundle's anywidget entry, mounted on a stand-in for the widget's model
  const url = URL.createObjectURL(new Blob([source], { type: "text/javascript" }));
  const widget = (await import(url)).default;
  const attrs = { payload, bells: payload.bells, speed: {}, predictions: {}, view: payload.view,
                  time: 0, playing: false, live: {}, frames: new DataView(new ArrayBuffer(0)) };
  const listeners = {};
  const model = {
    get: (k) => attrs[k], set: (k, v) => { attrs[k] = v; }, save_changes() {},
    on: (e, f) => { (listeners[e] = listeners[e] || []).push(f); }, off() {},
  };
  window.kinelabLive = (state, b64) => {  // one message of the kernel: frames, then live
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    attrs.frames = new DataView(bytes.buffer);
    attrs.live = state;
    for (const f of listeners["change:live"] || []) f();
  };
  const el = document.getElementById("root");
  await widget.render({ model, el });
  window.kinelabViewer = el.kinelabViewer;
}"""


def test_a_live_stream_is_drawn_from_the_kernels_updates(browser, tmp_path):
    """The anywidget entry of the bundle, fed the traits LiveAttention.for_stream sends: the
    last frame's points where the kernel put them, the cross from the peak to the end, the
    labels (hostile) as text, no request, no dialog."""
    import base64

    pytest.importorskip("anywidget")
    from kinelab.synthetic.reaches import Reach, reach_positions
    from kinelab.viz.webgl import read_bundle
    from kinelab.viz.widgets import LiveAttention

    reach = Reach(0.5, 0.8, (0.3, 0.0, 0.0), (HOSTILE,))
    ds = reach_positions([reach], joints=["Head", HOSTILE], noise=5e-4)
    seg = kinelab.OnlineSegmenter([str(m) for m in ds["marker"].values], rate=100.0,
                                  units="m", model="markers")  # fmt: skip
    live = LiveAttention.for_stream(seg, title=HOSTILE)
    page_file = tmp_path / "live.html"
    page_file.write_text('<!DOCTYPE html><meta charset="utf-8"><div id="root"></div>')
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    requests: list[str] = []
    dialogs: list[str] = []
    errors: list[str] = []
    url = page_file.as_uri()
    context.on("request", lambda r: requests.append(r.url))
    context.route(
        "**/*",
        lambda route: (
            route.continue_() if route.request.url == url else route.abort("blockedbyclient")
        ),
    )
    page = context.new_page()
    page.set_default_timeout(30_000)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
    frames, seen = ds["position"].values, []
    try:
        page.goto(url)
        page.evaluate(_MOUNT_LIVE, [read_bundle(), live.viewer.payload])
        page.wait_for_function("window.kinelabViewer && window.kinelabViewer.stats.renders > 0")
        for k in range(0, len(frames), 10):
            before = live.updates
            live.push(frames[k : k + 10])
            if live.updates == before:
                continue
            state = live.viewer.live
            raw = base64.b64encode(live.viewer.frames).decode()
            renders = page.evaluate(SNAPSHOT)["renders"]
            page.evaluate("([s, b]) => window.kinelabLive(s, b)", [state, raw])
            page.wait_for_function(
                f"window.kinelabViewer.stats.renders > {renders} && !window.kinelabViewer.dirty"
            )
            seen.append((state, np.frombuffer(live.viewer.frames, "<f4"), page.evaluate(SNAPSHOT)))
        title = page.locator(".klv-title").text_content()
        images = page.evaluate("document.querySelectorAll('img').length")
    finally:
        context.close()
    assert errors == [] and dialogs == [] and images == 0
    assert requests == [url]  # the bundle came as text: no request
    assert title == HOSTILE
    matrix = live._scene.matrix
    crossed = []
    for state, raw, snap in seen:
        assert snap["live"] and snap["time"] == pytest.approx(state["time"])
        last = raw.reshape(state["frames"], 2, 3)[-1]
        for j in range(2):  # the balls drawn: the last frame's points (float32)
            assert snap["points"][j] == pytest.approx(last[j].tolist(), abs=1e-6)
        assert np.abs(last - frames[round(state["time"] * 100)] @ matrix.T).max() < 1e-6
        crossed.append([p["joint"] for p in snap["predicted"]])
        for p in snap["predicted"]:  # the label: text, the joint and the time left
            left = state["predictions"]["predicted_end"][0] - state["time"]
            assert p["label"] == f"{HOSTILE} {max(0.0, left):.2f} s"
            assert p["position"] == state["predictions"]["position"][0]
    sent = [bool(state["predictions"]["joint"]) for state, _, _ in seen]
    assert [c == [HOSTILE] for c in crossed] == sent
    first = crossed.index([HOSTILE])
    assert crossed[first:].index([]) > 0 and crossed[-1] == []  # drawn, then removed

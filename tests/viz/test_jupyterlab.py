"""Notebook 05 in a real JupyterLab, driven by headless Chromium (issue 12).

Starts JupyterLab on 127.0.0.1 (a random free port, a random token, its own config, data
and runtime folders, no update checks or news feed), opens a copy of
``notebooks/05_animation.ipynb`` in the Chromium of ``tests/viz/test_browser.py`` (Debian's
chromium driven by Playwright, WebGL by SwiftShader; every request not to the server is
refused and recorded), runs all cells, and checks that

- every cell ran without an error and the AttentionPlayer drew a WebGL canvas;
- Play changes the picture while the kernel stays idle (playback is the browser's);
- choosing another rule in the dropdown re-segments in place: same viewer, same canvas,
  new bells, the status line says the new rule.

Skips with a reason where jupyterlab, playwright, chromium or the viewer bundle is missing.
The server stops when the test ends; were the test killed, the kernel is culled after 60 s
idle and the server then shuts itself down (``shutdown_no_activity_timeout``).
"""

from __future__ import annotations

import io
import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from kinelab.settings import DEFAULTS
from kinelab.viz.webgl import bundle_path
from tests.viz.test_browser import CHROMIUM, FLAGS

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "notebooks" / "05_animation.ipynb"
SAMPLE = ROOT / "data_samples" / "dancer_30s.c3d"

pytestmark = [
    pytest.mark.skipif(CHROMIUM is None, reason="no chromium browser on this machine"),
    pytest.mark.skipif(not bundle_path().is_file(), reason="viewer bundle not built (make viewer)"),
]

# The viewer of the notebook's player: the anywidget element holds it (js/src/index.js).
VIEWER = "document.querySelector('.klv').parentElement.kinelabViewer"


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_ready(url: str, server: subprocess.Popen, log: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if server.poll() is not None:
            tail = log.read_text(errors="replace").splitlines()[-5:]
            raise RuntimeError(f"jupyter lab exited with code {server.returncode}: {tail}")
        try:
            with urllib.request.urlopen(url, timeout=2) as answer:  # 127.0.0.1 only
                if answer.status == 200:
                    return
        except OSError:
            time.sleep(0.3)
    raise TimeoutError(f"jupyter lab did not answer within {timeout:g} s")


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab server on 127.0.0.1 serving a folder holding a copy of notebook 05."""
    pytest.importorskip("jupyterlab", reason="jupyterlab is not installed")
    home = tmp_path_factory.mktemp("lab")
    work = home / "work"
    work.mkdir()
    shutil.copy(NOTEBOOK, work / NOTEBOOK.name)
    port, token = _free_port(), secrets.token_hex(16)
    env = {
        **os.environ,
        "JUPYTER_CONFIG_DIR": str(home / "config"),
        "JUPYTER_RUNTIME_DIR": str(home / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(home / "settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces"),
        "IPYTHONDIR": str(home / "ipython"),
        "MPLBACKEND": "Agg",
        # the notebook's parameters cell: the bundled sample, its first 14 s (as nbval runs)
        "KINELAB_NB_SAMPLE": str(SAMPLE),
        "KINELAB_NB_DURATION": "14",
        "KINELAB_NB_SHARED": str(ROOT.parent / "shared" / "data"),
    }
    command = [
        sys.executable, "-m", "jupyterlab", "--no-browser",
        "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={work}", "--ServerApp.open_browser=False",
        "--ServerApp.shutdown_no_activity_timeout=120",
        "--MappingKernelManager.cull_idle_timeout=60",
        "--MappingKernelManager.cull_interval=10",
        "--KernelManager.ip=127.0.0.1",
        "--LabApp.news_url=", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
        "--LabApp.expose_app_in_browser=True", "--LabApp.extension_manager=readonly",
        "--ServerApp.terminals_enabled=False",
    ]  # fmt: skip
    if hasattr(os, "geteuid") and os.geteuid() == 0:  # CI containers run as root
        command.append("--allow-root")
    log = open(home / "server.log", "wb")  # noqa: SIM115 - closed below
    server = subprocess.Popen(
        command, cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    base = f"http://127.0.0.1:{port}"
    try:
        _wait_ready(f"{base}/api/status?token={token}", server, home / "server.log", 60)
        yield {"base": base, "token": token, "log": home / "server.log", "work": work}
    finally:
        server.terminate()
        try:
            server.wait(timeout=15)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=5)
        log.close()


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS, timeout=60_000)
        try:
            yield chromium
        finally:
            chromium.close()


def _kernel_status(page) -> str:
    return page.evaluate(
        "window.jupyterapp.shell.currentWidget.context.sessionContext.session.kernel.status"
    )


def test_notebook_05_runs_plays_and_resegments_in_jupyterlab(lab, browser):
    base, token = lab["base"], lab["token"]
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    elsewhere: list[str] = []

    def route(r):
        if r.request.url.startswith(f"{base}/"):
            r.continue_()
        else:
            elsewhere.append(r.request.url)
            r.abort("blockedbyclient")

    context.route("**/*", route)
    page = context.new_page()
    page.set_default_timeout(60_000)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(f"{base}/lab/tree/{NOTEBOOK.name}?token={token}")
        page.wait_for_function(
            "window.jupyterapp && window.jupyterapp.shell.currentWidget"
            " && window.jupyterapp.shell.currentWidget.context"
            " && window.jupyterapp.shell.currentWidget.context.sessionContext.session"
            " && window.jupyterapp.shell.currentWidget.context.sessionContext.session.kernel"
            " && window.jupyterapp.shell.currentWidget.context.sessionContext.session"
            ".kernel.status === 'idle'"
        )
        page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
        # every code cell has run, and the kernel is idle again
        page.wait_for_function(
            """() => {
              const nb = window.jupyterapp.shell.currentWidget;
              const cells = [...nb.content.model.cells].filter(c => c.type === 'code');
              return cells.every(c => c.executionCount !== null)
                && nb.context.sessionContext.session.kernel.status === 'idle';
            }""",
            timeout=120_000,
        )
        outputs = page.evaluate(
            """() => [...window.jupyterapp.shell.currentWidget.content.model.cells]
                 .filter(c => c.type === 'code')
                 .map(c => c.outputs.toJSON().map(o => o.output_type === 'error'
                      ? `${o.ename}: ${o.evalue}` : null).filter(Boolean))"""
        )
        page.wait_for_function(f"{VIEWER} && {VIEWER}.stats.renders > 0")
        stage = page.locator(".klv-stage canvas")
        stage.scroll_into_view_if_needed()
        webgl = page.evaluate(f"{VIEWER}.renderer.getContext() instanceof WebGL2RenderingContext")
        page.evaluate(f"{VIEWER}.canvas.dataset.kinelabMark = 'first'")
        first = page.evaluate(f"{VIEWER}.snapshot()")
        before = _pixels(stage.screenshot())
        executed = page.evaluate(
            "[...window.jupyterapp.shell.currentWidget.content.model.cells]"
            ".map(c => c.executionCount || 0).reduce((a, b) => Math.max(a, b), 0)"
        )

        # Play: the picture changes while the kernel stays idle
        page.locator(".klv-controls button").first.click()
        statuses = []
        for _ in range(6):
            page.wait_for_timeout(250)
            statuses.append(_kernel_status(page))
        playing = page.evaluate(f"{VIEWER}.snapshot()")
        during = _pixels(stage.screenshot())
        page.locator(".klv-controls button").first.click()  # pause
        executed_after_play = page.evaluate(
            "[...window.jupyterapp.shell.currentWidget.content.model.cells]"
            ".map(c => c.executionCount || 0).reduce((a, b) => Math.max(a, b), 0)"
        )

        # the rule dropdown re-segments in place
        dropdown = page.locator(".widget-dropdown select").first
        old_rule = dropdown.input_value()
        old_kept = page.evaluate(f"{VIEWER}.bells.kept.filter(Boolean).length")
        dropdown.select_option("none")
        page.wait_for_function(
            f"{VIEWER}.bells.kept.filter(Boolean).length !== {old_kept}", timeout=60_000
        )
        page.wait_for_function(
            "[...document.querySelectorAll('.widget-html')]"
            ".some(e => e.textContent.includes('rule none'))"
        )
        after = page.evaluate(
            f"""() => ({{kept: {VIEWER}.bells.kept.filter(Boolean).length,
                        every: {VIEWER}.bells.kept.every(Boolean),
                        mark: {VIEWER}.canvas.dataset.kinelabMark,
                        viewers: document.querySelectorAll('.klv').length}})"""
        )
    finally:
        context.close()
    assert all(not o for o in outputs), outputs
    assert webgl and first["renders"] > 0
    assert before.std() > 3  # a real picture, not blank
    assert playing["time"] > first["time"] and playing["playingFrames"] > 3
    assert (np.abs(during - before) > 30).sum() > 50
    assert set(statuses) == {"idle"}, statuses  # no kernel work per frame
    assert executed_after_play == executed
    assert old_rule == DEFAULTS.rule  # the notebook drives other players, not the shown one
    assert after["mark"] == "first" and after["viewers"] == 1  # the same viewer and canvas
    assert after["every"] and after["kept"] > old_kept  # rule "none" keeps every bell
    assert errors == [], errors
    assert elsewhere == [], elsewhere


_LIVE_CELLS = [
    """import json
import kinelab
from kinelab.synthetic.reaches import Reach, reach_positions

reach = Reach(0.5, 0.8, (0.3, 0.0, 0.0), ("RHand",))
ds = reach_positions([reach], joints=["Head", "RHand"], noise=0.0005)
seg = kinelab.OnlineSegmenter(["Head", "RHand"], rate=100.0, units="m", model="markers")
live = kinelab.LiveAttention.for_stream(seg)
frames = ds["position"].values
live.viewer""",
    """for k in range(0, 100, 5):  # up to 0.99 s: past the peak (0.9 s), before the end
    live.push(frames[k : k + 5])
live.flush()
state = live.viewer.live
print(json.dumps({"time": state["time"], "crosses": state["predictions"],
                  "last": (frames[99] @ live._scene.matrix.T).tolist(),
                  "updates": live.updates}))""",
]


def test_a_live_stream_is_drawn_in_jupyterlab(lab, browser):
    """LiveAttention.for_stream in a real JupyterLab: the binary frames and the JSON state
    reach the viewer through the widget's comm in one message each push, and the viewer draws
    the last frame pushed where the kernel put it, with the cross and its label."""
    nbformat = pytest.importorskip("nbformat")
    base, token = lab["base"], lab["token"]
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(source) for source in _LIVE_CELLS]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3"}
    nbformat.write(nb, lab["work"] / "live.ipynb")
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    elsewhere: list[str] = []

    def route(r):
        if r.request.url.startswith(f"{base}/"):
            r.continue_()
        else:
            elsewhere.append(r.request.url)
            r.abort("blockedbyclient")

    context.route("**/*", route)
    page = context.new_page()
    page.set_default_timeout(60_000)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(f"{base}/lab/tree/live.ipynb?token={token}")
        # the workspace may restore notebook 05 (the other test's) too: wait until this one is
        # the current widget, and its kernel idle, before running its cells
        page.wait_for_function(
            "window.jupyterapp && window.jupyterapp.shell.currentWidget"
            " && window.jupyterapp.shell.currentWidget.context"
            " && window.jupyterapp.shell.currentWidget.context.path === 'live.ipynb'"
            " && window.jupyterapp.shell.currentWidget.context.sessionContext.session"
            " && window.jupyterapp.shell.currentWidget.context.sessionContext.session.kernel"
            " && window.jupyterapp.shell.currentWidget.context.sessionContext.session"
            ".kernel.status === 'idle'"
        )
        page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
        page.wait_for_function(
            """() => {
              const nb = window.jupyterapp.shell.currentWidget;
              const cells = [...nb.content.model.cells].filter(c => c.type === 'code');
              return cells.every(c => c.executionCount !== null)
                && nb.context.sessionContext.session.kernel.status === 'idle';
            }""",
            timeout=120_000,
        )
        outputs = page.evaluate(
            """() => [...window.jupyterapp.shell.currentWidget.content.model.cells]
                 .filter(c => c.type === 'code')
                 .map(c => c.outputs.toJSON().map(o => o.output_type === 'error'
                      ? `${o.ename}: ${o.evalue}` : (o.text || null)).filter(Boolean))"""
        )
        assert outputs[0] == [] and len(outputs[1]) == 1, outputs
        sent = json.loads("".join(outputs[1][0]))
        page.wait_for_function(
            f"{VIEWER} && {VIEWER}.stats.renders > 0 && {VIEWER}.time === {sent['time']}"
            f" && !{VIEWER}.dirty"
        )
        shown = page.evaluate(f"{VIEWER}.snapshot()")
    finally:
        context.close()
    assert shown["live"] and 1 <= shown["liveUpdates"] <= sent["updates"]
    assert shown["points"][0] == pytest.approx(sent["last"][0], abs=1e-6)  # Head (float32)
    assert shown["points"][1] == pytest.approx(sent["last"][1], abs=1e-6)  # RHand
    (cross,) = shown["predicted"]
    assert sent["crosses"]["joint"] == [1] and cross["joint"] == "RHand"
    assert cross["position"] == sent["crosses"]["position"][0]
    left = max(0.0, sent["crosses"]["predicted_end"][0] - sent["time"])
    assert cross["label"] == f"RHand {left:.2f} s"
    assert errors == [], errors
    assert elsewhere == [], elsewhere

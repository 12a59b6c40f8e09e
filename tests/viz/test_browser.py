"""The exported HTML animation plays in a real headless browser, with no server and no network.

Uses Debian's chromium (installed by .ci/run) driven by Playwright's Python client with
``executable_path`` (Playwright's own browser download is never used). Skips with a reason
where either is missing.
"""

from __future__ import annotations

import io
import shutil

import numpy as np
import pytest

import kinelab

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium browser on this machine")

# Flags that keep Chromium from reaching for the network on a closed machine, as root.
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)


@pytest.fixture(scope="module")
def html_file(tmp_path_factory):
    rec = kinelab.synthetic_dancer(duration=4.0, seed=3)
    result = kinelab.segment(rec.positions)
    path = tmp_path_factory.mktemp("html") / "attention points é.html"
    kinelab.export_animation(result, path, fps=10, progress=False, autoplay=False)
    return path


def test_exported_html_draws_and_plays_offline(html_file):
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            context = browser.new_context(viewport={"width": 900, "height": 900})
            requests: list[str] = []
            context.on("request", lambda r: requests.append(r.url))
            page = context.new_page()
            page.goto(html_file.as_uri())
            page.wait_for_function("document.getElementById('kl-frame').complete")
            frame = page.locator("#kl-frame")
            before = _pixels(frame.screenshot())
            start_value = page.eval_on_selector("#kl-scrub", "e => Number(e.value)")
            page.click("#kl-play")
            page.wait_for_function(
                "Number(document.getElementById('kl-scrub').value) >= 5", timeout=15_000
            )
            page.click("#kl-play")  # pause
            after = _pixels(frame.screenshot())
            end_value = page.eval_on_selector("#kl-scrub", "e => Number(e.value)")
        finally:
            browser.close()
    # the figure is drawn: a real picture, not a blank page
    assert before.std() > 5 and (before < 200).mean() > 0.005
    # pressing play advances the frames and changes what is shown
    assert end_value > start_value
    assert np.abs(after - before).mean() > 0.1
    assert (np.abs(after - before) > 30).sum() > 50
    # self-contained: nothing but the file itself (and data: URIs) was requested
    assert all(u.startswith(("file:", "data:")) for u in requests), requests

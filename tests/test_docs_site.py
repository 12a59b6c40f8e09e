"""The documentation site: its generators (always), and the built site (after ``make docs``).

The generator tests run in ``make test``: every public name gets an API page and the CLI page
lists every subcommand. The built-site tests need ``docs/_build/html`` (``make docs`` builds it,
then runs this file with ``KINELAB_DOCS_BUILT=1``, which turns a missing site into a failure):
every local link and image points to a file that exists, the notebooks are rendered with their
figures, every public function has its page, and the home page opens offline in headless
Chromium (as in ``tests/viz/test_browser.py``).
"""

from __future__ import annotations

import importlib.util
import inspect
import os
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

import kinelab
from tests.conftest import ROOT

SITE = ROOT / "docs" / "_build" / "html"
BUILT = (SITE / "index.html").exists()
REQUIRED = os.environ.get("KINELAB_DOCS_BUILT") == "1"


def _generator():
    spec = importlib.util.spec_from_file_location(
        "kinelab_docs", ROOT / "docs" / "_ext" / "kinelab_docs.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --- the generators -------------------------------------------------------------------------


def test_every_public_name_gets_an_api_page_once(tmp_path, monkeypatch):
    gen = _generator()
    monkeypatch.setattr(gen, "GENERATED", tmp_path)
    gen.write_api(kinelab)
    pages = sorted(p.stem for p in (tmp_path / "api").glob("*.rst"))
    assert pages == sorted(kinelab.__all__)
    grouped = [n for _, members in gen.public_groups(kinelab) for n in members]
    assert sorted(grouped) == sorted(kinelab.__all__)
    assert len(grouped) == len(set(grouped))
    index = (tmp_path / "api" / "index.md").read_text(encoding="utf-8")
    assert index.count("](") >= len(kinelab.__all__)
    text = (tmp_path / "api" / "segment.rst").read_text(encoding="utf-8")
    assert ".. autofunction:: segment" in text
    assert ":members:" in (tmp_path / "api" / "Segmentation.rst").read_text(encoding="utf-8")


def test_a_new_public_name_lands_under_more(monkeypatch):
    gen = _generator()

    class Fake:
        __all__ = ["segment", "brand_new"]
        segment = kinelab.segment

        @staticmethod
        def brand_new():
            """New."""

    Fake.brand_new.__module__ = "kinelab.newmodule"
    groups = dict(gen.public_groups(Fake))
    assert groups["More · `kinelab.newmodule`"] == ["brand_new"]


def test_cli_reference_lists_every_subcommand_and_option(tmp_path, monkeypatch):
    gen = _generator()
    monkeypatch.setattr(gen, "GENERATED", tmp_path)
    gen.write_cli()
    text = (tmp_path / "cli.md").read_text(encoding="utf-8")
    parser = gen._find_parser()
    subs = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"][0]
    for name, sub in subs.choices.items():
        assert f"## `kinelab {name}`" in text
        for action in sub._actions:
            for flag in action.option_strings:
                assert flag in text, (name, flag)
    assert "--rest-speed" in text and "usage: kinelab segment" in text


def test_notebook_index_lists_every_numbered_notebook(tmp_path, monkeypatch):
    gen = _generator()
    monkeypatch.setattr(gen, "GENERATED", tmp_path)
    gen.write_notebook_index()
    text = (tmp_path / "notebooks.md").read_text(encoding="utf-8")
    for path in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        assert f"</notebooks/{path.stem}>" in text
        assert f"../notebooks/{path.stem}\n" in text


def test_evaluation_tables_include_the_accuracy_protocol(tmp_path, monkeypatch):
    gen = _generator()
    monkeypatch.setattr(gen, "GENERATED", tmp_path)
    gen.write_evaluation_tables()
    text = (tmp_path / "evaluation_tables.md").read_text(encoding="utf-8")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    # the speed table, then the accuracy section under a heading of its own
    assert "| what | result |" in text and "### Accuracy (out of sample)" in text
    assert text.index("| what | result |") < text.index("### Accuracy (out of sample)")
    assert "| held-out subject | method |" in text and "Leave-one-run-out" in text
    # every table row of the README's accuracy section reaches the page, numbers and all
    accuracy = readme.split("## Accuracy (out of sample)", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in accuracy.splitlines() if line.startswith("| ")]
    assert len(rows) > 10 and all(row in text for row in rows)
    # headings nest under the page's "## The measured tables": none at level 2 or 1
    assert not re.search(r"^#{1,2} ", text, re.M)
    assert "#### Overlapping movements" in text


# --- the built site -------------------------------------------------------------------------

built = pytest.mark.skipif(
    not BUILT and not REQUIRED, reason="the site is not built (make docs builds and tests it)"
)


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.images: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        for key in ("href", "src"):
            if attrs.get(key):
                self.links.append(attrs[key])
        if tag == "img" and attrs.get("src"):
            self.images.append(attrs["src"])


def _parse(path: Path) -> _Links:
    parser = _Links()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def _pages():
    return sorted(p for p in SITE.rglob("*.html") if "_static" not in p.parts)


@built
def test_site_exists():
    assert (SITE / "index.html").exists(), "make docs did not build docs/_build/html"


@built
def test_every_local_link_and_image_points_to_an_existing_file():
    parsed = {p: _parse(p) for p in _pages()}
    broken = []
    for page, links in parsed.items():
        for link in links.links:
            parts = urlsplit(link)
            if parts.scheme or link.startswith(("//", "mailto:", "javascript:")):
                continue
            target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{page.relative_to(SITE)}: {link}")
            elif parts.fragment and target.suffix == ".html" and target in parsed:
                if unquote(parts.fragment) not in parsed[target].ids:
                    broken.append(f"{page.relative_to(SITE)}: {link} (no such anchor)")
    assert not broken, "\n".join(broken[:40])


@built
def test_notebooks_are_rendered_with_their_figures():
    pages = sorted((SITE / "notebooks").glob("[0-9][0-9]_*.html"))
    sources = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    assert [p.stem for p in pages] == [s.stem for s in sources]
    assert len(pages) >= 8
    for page in pages:
        parsed = _parse(page)
        figures = [i for i in parsed.images if "_images/" in i or i.startswith("data:image")]
        assert figures, f"{page.name}: no figure rendered"
        text = page.read_text(encoding="utf-8")
        assert 'class="output' in text or "cell_output" in text, f"{page.name}: no outputs"
        assert "Traceback" not in text, f"{page.name}: an error was rendered"


@built
def test_every_public_name_has_its_api_page_with_examples():
    missing = []
    for name in kinelab.__all__:
        page = SITE / "_generated" / "api" / f"{name}.html"
        if not page.exists():
            missing.append(name)
            continue
        text = page.read_text(encoding="utf-8")
        if f'id="kinelab.{name}"' not in text:
            missing.append(f"{name} (no anchor)")
        doc = inspect.getdoc(getattr(kinelab, name)) or ""
        if re.search(r"^Examples\n-{8}", doc, re.M) and ">>>" not in text.replace("&gt;", ">"):
            missing.append(f"{name} (examples not rendered)")
    assert not missing, missing


@built
def test_parameters_page_lists_every_setting():
    text = (SITE / "parameters.html").read_text(encoding="utf-8")
    names = set()
    for func in (kinelab.speed, kinelab.find_extrema, kinelab.segment):
        for p in inspect.signature(func).parameters.values():
            if p.kind is p.KEYWORD_ONLY:
                names.add(p.name)
    missing = sorted(n for n in names if f'<span class="pre">{n}</span>' not in text)
    assert not missing, f"parameters page lacks {missing}"


@built
def test_method_page_reproduces_figures_2_and_3():
    text = (SITE / "method.html").read_text(encoding="utf-8")
    assert "Figure 2 of the paper, reproduced" in text
    assert "Figure 3 of the paper, reproduced" in text
    assert len(_parse(SITE / "method.html").images) >= 2
    assert (SITE / "figure3_animation.html").stat().st_size > 10_000


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@built
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium browser on this machine")
def test_site_opens_offline_in_chromium():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            context = browser.new_context(viewport={"width": 1200, "height": 900})
            requests: list[str] = []
            context.on("request", lambda r: requests.append(r.url))
            page = context.new_page()
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto((SITE / "index.html").as_uri())
            assert "kinelab" in page.title()
            # the navigation is drawn and leads to a rendered notebook with its figure
            page.goto((SITE / "notebooks" / "04_bells_pruning.html").as_uri())
            page.wait_for_load_state("load")
            widths = page.eval_on_selector_all(
                "img", "els => els.map(e => e.complete ? e.naturalWidth : 0)"
            )
            nav = page.locator("nav").count()
        finally:
            browser.close()
    assert nav >= 1
    assert widths and max(widths) > 100, widths
    assert not errors, errors
    assert all(u.startswith(("file:", "data:")) for u in requests), [
        u for u in requests if not u.startswith(("file:", "data:"))
    ]

"""LICENSE, CITATION.cff and CHANGELOG.md: present, consistent with pyproject.toml, and valid.

``cffconvert --validate`` (the reference validator of the Citation File Format) is run where it
is installed: on PATH, or in the tool environment ``make cite-check`` creates (cffconvert pins
an old jsonschema that the Jupyter stack cannot share, so it lives in a virtualenv of its own;
CI runs ``make cite-check``). The structural checks below run everywhere.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

from tests.conftest import ROOT

yaml = pytest.importorskip("yaml")

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
CFF = ROOT / "CITATION.cff"


def _cffconvert() -> str | None:
    tool = ROOT / ".venv" / "tools" / "cffconvert" / "bin" / "cffconvert"
    return str(tool) if tool.exists() else shutil.which("cffconvert")


def test_licence_file_is_the_one_pyproject_names():
    assert PYPROJECT["license"]["text"] == "BSD-3-Clause"
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("BSD 3-Clause License")
    author = PYPROJECT["authors"][0]["name"]
    assert re.search(rf"Copyright \(c\) \d{{4}}, {author}", text)
    # the three clauses, the third one naming no endorsement
    assert len(re.findall(r"^[123]\. ", text, re.M)) == 3
    assert "endorse or promote" in text


def test_citation_agrees_with_pyproject_and_cites_the_study_first():
    cff = yaml.safe_load(CFF.read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0"
    assert cff["version"] == PYPROJECT["version"]
    assert cff["license"] == PYPROJECT["license"]["text"]
    assert cff["authors"] == [{"name": PYPROJECT["authors"][0]["name"]}]
    study = cff["references"][0]
    assert [a["family-names"] for a in study["authors"]] == ["Morita", "Igarashi", "Furukawa"]
    assert "kinesthesia" in study["title"].lower()
    for ref in cff["references"]:
        assert {"type", "title", "authors"} <= set(ref), ref.get("title")
        if "doi" in ref:
            assert re.fullmatch(r"10\.\d{4,9}/\S+", str(ref["doi"])), ref["doi"]


def test_citation_validates_against_the_cff_schema():
    tool = _cffconvert()
    if tool is None:
        pytest.skip("cffconvert is not installed (make cite-check installs it in .venv/tools)")
    out = subprocess.run(
        [tool, "--validate", "-i", str(CFF)], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "valid" in out.stdout.lower()


def test_citation_schema_check_rejects_a_broken_file(tmp_path):
    tool = _cffconvert()
    if tool is None:
        pytest.skip("cffconvert is not installed (make cite-check installs it in .venv/tools)")
    broken = tmp_path / "CITATION.cff"
    broken.write_text(CFF.read_text(encoding="utf-8").replace("doi: 10.1038/29528", "doi: 42"))
    out = subprocess.run(
        [tool, "--validate", "-i", str(broken)], capture_output=True, text=True, timeout=60
    )
    assert out.returncode != 0


def test_changelog_has_an_unreleased_section_and_the_current_version():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## (.+)$", text, re.M)
    assert headings[0] == "Unreleased"
    assert any(h.startswith(PYPROJECT["version"]) for h in headings)

"""The committed notebooks: clean, parameterised, relative paths, a title and a "Try this".

The notebooks are *run* by nbval with the rest of the suite (``pytest --nbval-lax
--nbval-current-env notebooks/``, settings in ``notebooks/conftest.py``); this file checks
what is committed.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
EXPECTED = [
    "01_loading.ipynb",
    "02_joint_centres.ipynb",
    "03_speed_extrema.ipynb",
    "04_bells_pruning.ipynb",
    "05_animation.ipynb",
    "06_pruning_rules.ipynb",
    "07_why_bells.ipynb",
    "08_real_recordings.ipynb",
    "09_submovements.ipynb",
    "10_predicting.ipynb",
]
PATHS = [NOTEBOOKS / name for name in EXPECTED]
IDS = [p.stem for p in PATHS]

#: Environment variables a parameters cell may read.
KNOWN_PARAMETERS = {
    "KINELAB_NB_SAMPLE",
    "KINELAB_NB_DURATION",
    "KINELAB_NB_SHARED",
    "KINELAB_NB_RUNS",
}
#: Code that reads data (a recording, the synthetic dancer or the real-data folder).
LOADS_DATA = re.compile(
    r"kinelab\.load\(|synthetic_dancer\(|overlapping_reaches\(|SHARED\b|read_labelled_segments\("
)
#: Absolute paths: POSIX roots, home folders, Windows drives, file URLs.
ABSOLUTE = re.compile(
    r"""(?:["'`(\s]|^)(?:/(?:tmp|work|home|Users|usr|var|etc|opt|mnt|root|data|shared)\b"""
    r"""|~/|[A-Za-z]:[\\/]|file://)""",
    re.MULTILINE,
)


def read(path: Path):
    return nbformat.read(path, as_version=4)


def code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def test_the_numbered_notebooks_are_all_there():
    assert sorted(p.name for p in NOTEBOOKS.glob("*.ipynb")) == EXPECTED


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_notebook_is_valid_and_uses_the_python3_kernel(path):
    nb = read(path)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    assert nb.metadata["kernelspec"]["language"] == "python"
    raw = json.loads(path.read_text(encoding="utf-8"))
    assert raw["nbformat"] == 4


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_notebook_is_committed_without_outputs(path):
    nb = read(path)
    dirty = [
        k
        for k, cell in enumerate(nb.cells)
        if cell.cell_type == "code" and (cell.outputs or cell.execution_count is not None)
    ]
    assert not dirty, f"{path.name}: cells {dirty} have outputs or execution counts"
    # no widget state or other run-time metadata either
    assert "widgets" not in nb.metadata


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_notebook_starts_with_a_title_and_ends_with_try_this(path):
    nb = read(path)
    first, last = nb.cells[0], nb.cells[-1]
    assert first.cell_type == "markdown"
    number = path.name[:2]
    assert re.match(rf"# {number} · \S", first.source), first.source.splitlines()[0]
    assert "**What this notebook shows.**" in first.source
    assert last.cell_type == "markdown"
    if last.source.startswith("## What to explore next"):
        # converted notebooks: exercises with solutions, then where to go next
        # (tests/test_notebook_text.py checks both)
        return
    assert "Try this" in last.source.splitlines()[0]
    assert last.source.count("\n- ") >= 2, "Try this should suggest a few things"


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_notebook_that_loads_data_has_a_parameters_cell_first(path):
    nb = read(path)
    cells = code_cells(nb)
    tagged = [c for c in cells if "parameters" in c.metadata.get("tags", [])]
    loads = any(LOADS_DATA.search(c.source) for c in cells)
    if not loads:
        assert not tagged
        return
    assert len(tagged) == 1, f"{path.name}: one code cell tagged 'parameters' expected"
    assert cells[0] is tagged[0], "the parameters cell is the first code cell"
    source = tagged[0].source
    names = set(re.findall(r"KINELAB_NB_\w+", source))
    assert names, "the parameters read the environment (KINELAB_NB_*)"
    assert names <= KNOWN_PARAMETERS
    # parameters are plain assignments (tools such as papermill inject new ones after it)
    tree = ast.parse(source)
    assert all(isinstance(n, (ast.Import, ast.ImportFrom, ast.Assign)) for n in tree.body)
    # every notebook that reads the sample lets tests shorten it
    if any("SAMPLE" in c.source for c in cells[1:]):
        assert "KINELAB_NB_DURATION" in names and "KINELAB_NB_SAMPLE" in names


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_notebook_uses_relative_paths_only(path):
    nb = read(path)
    for k, cell in enumerate(nb.cells):
        hit = ABSOLUTE.search(cell.source)
        assert hit is None, f"{path.name} cell {k}: absolute path {hit.group(0)!r}"
    sources = "\n".join(c.source for c in code_cells(nb))
    for literal in re.findall(r"""["']((?:\.\./)+[^"']+)["']""", sources):
        assert literal.startswith(("../data_samples/", "../../shared/data")), literal


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_notebook_code_is_python_and_calls_the_library(path):
    nb = read(path)
    sources = [c.source for c in code_cells(nb)]
    for source in sources:
        # IPython magics are allowed on their own lines; the rest must be Python
        python = "\n".join(line for line in source.splitlines() if not line.startswith("%"))
        ast.parse(python)
    assert any("kinelab" in s for s in sources)
    assert "%matplotlib inline" in sources[1] or "%matplotlib inline" in sources[0]


def test_the_widget_notebook_drives_the_player_and_exports_html():
    sources = "\n".join(c.source for c in code_cells(read(NOTEBOOKS / "05_animation.ipynb")))
    assert "AttentionPlayer(" in sources
    assert "viewer.time" in sources and "rule.value" in sources
    assert "export_animation(" in sources and "TemporaryDirectory" in sources


def test_the_real_data_notebooks_skip_without_shared_data():
    for name in ("01_loading.ipynb", "08_real_recordings.ipynb"):
        sources = [c.source for c in code_cells(read(NOTEBOOKS / name))]
        uses = [s for s in sources if "SHARED" in s or "HAVE_" in s]
        guarded = [s for s in uses if "if HAVE_" in s or ".exists()" in s]
        assert guarded, f"{name}: real files must be guarded by exists() checks"
        readers = [s for s in sources if re.search(r"load(_run)?\((VMCI|DANCE|vicon)", s)]
        assert all("if HAVE_" in s for s in readers), f"{name}: an unguarded read of shared data"


def test_readme_lists_every_notebook_and_conftest_shortens_them():
    readme = (NOTEBOOKS / "README.md").read_text(encoding="utf-8")
    for name in EXPECTED:
        assert f"`{name}`" in readme
    conftest = (NOTEBOOKS / "conftest.py").read_text(encoding="utf-8")
    assert 'os.environ.setdefault("KINELAB_NB_DURATION"' in conftest
    assert 'os.environ.setdefault("MPLBACKEND", "Agg")' in conftest

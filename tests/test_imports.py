"""``import kinelab`` is light: public names are imported on first use (PEP 562)."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import kinelab

INIT = Path(kinelab.__file__)
HEAVY = ("scipy", "matplotlib", "dask", "distributed", "ipywidgets", "anywidget")


def _imported_after(code: str) -> list[str]:
    """Top-level packages of HEAVY (and scipy.integrate, scipy.signal) imported by ``code``."""
    probe = (
        f"{code}; import sys; heavy = {HEAVY!r} + ('scipy.integrate', 'scipy.signal');"
        "print(','.join(sorted(m for m in sys.modules if m in heavy)))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return [m for m in out.stdout.strip().split(",") if m]


def test_import_kinelab_imports_nothing_heavy():
    assert _imported_after("import kinelab") == []


def test_segmenting_imports_no_plotting_or_cluster():
    # segment needs scipy.signal (for the filter; it imports scipy.integrate itself) and
    # xarray imports dask as soon as it builds an array; nothing else heavy is imported
    code = (
        "import kinelab; rec = kinelab.synthetic_dancer(duration=2.0, seed=1);"
        "kinelab.segment(rec.positions)"
    )
    imported = set(_imported_after(code))
    assert "scipy.signal" in imported  # the probe sees what segment imports
    assert not imported & {"matplotlib", "distributed", "ipywidgets", "anywidget"}


def test_every_public_name_resolves_and_dir_lists_it():
    assert set(kinelab.__all__) <= set(dir(kinelab))
    for name in kinelab.__all__:
        assert getattr(kinelab, name) is not None, name
    # functions named like submodules stay the functions once the submodules are imported
    importlib.import_module("kinelab.pipeline")  # imports kinelab.speed, kinelab.joint_centres

    assert callable(kinelab.speed) and kinelab.speed.__name__ == "speed"
    assert callable(kinelab.joint_centres) and kinelab.joint_centres.__name__ == "joint_centres"


def test_submodules_are_attributes_as_before():
    code = "import kinelab; print(kinelab.viz.figures.__name__, kinelab.pipeline.__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["kinelab.viz.figures", "kinelab.pipeline"]


def test_unknown_name_is_an_attribute_error():
    try:
        kinelab.no_such_name  # noqa: B018
    except AttributeError as error:
        assert "no_such_name" in str(error)
    else:
        raise AssertionError("kinelab.no_such_name did not raise AttributeError")


def test_lazy_table_matches_the_type_checking_imports():
    """The names under ``if TYPE_CHECKING:`` are exactly the lazy ones, from the same modules."""
    tree = ast.parse(INIT.read_text())
    checked: dict[str, tuple[str, str]] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom)
                for alias in imp.names:
                    checked[alias.asname or alias.name] = (imp.module, alias.name)
    assert checked == kinelab._LAZY
    eager = {n for n in kinelab.__all__ if n not in kinelab._LAZY}
    assert eager == {
        "FileReadError",
        "KinelabError",
        "KinelabWarning",
        "MissingMarkersError",
        "OutputError",
        "UnsupportedFormatError",
        "ValidationError",
        "decompose",
        "joint_centres",
        "joint_models",
        "joint_skeleton",
        "speed",
    }

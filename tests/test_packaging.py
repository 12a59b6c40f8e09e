"""Packaging promises: environment.yml and pyproject.toml agree; the public API is documented."""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import re
import subprocess
import sys

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

import kinelab
from tests.conftest import ROOT

NOT_PACKAGES = {"python", "pip"}


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~\[; ]", requirement.strip(), maxsplit=1)[0].lower().replace("_", "-")


def _pyproject_requirements() -> dict[str, str]:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(meta["dependencies"])
    for extra in meta["optional-dependencies"].values():
        reqs.extend(extra)
    # conda-forge's dask package includes distributed, pip's needs the extra: compare bounds only
    return {_name(r): re.sub(r"\[.*?\]", "", r.replace(" ", "")) for r in reqs}


def _environment_requirements() -> dict[str, str]:
    """Conda and pip entries of environment.yml (a flat YAML list; no YAML library needed)."""
    entries = {}
    text = (ROOT / "environment.yml").read_text()
    for line in text.split("\ndependencies:", 1)[1].splitlines():
        match = re.match(r"^\s+-\s+([^#\s][^#]*?)\s*$", line)
        if not match or match.group(1).endswith(":") or match.group(1).startswith("-e"):
            continue
        entries[_name(match.group(1))] = match.group(1).replace(" ", "")
    return {k: v for k, v in entries.items() if k not in NOT_PACKAGES}


def test_environment_and_pyproject_list_the_same_packages():
    conda, pip = _environment_requirements(), _pyproject_requirements()
    assert sorted(conda) == sorted(pip), (
        f"only in environment.yml: {sorted(set(conda) - set(pip))}; "
        f"only in pyproject.toml: {sorted(set(pip) - set(conda))}"
    )
    assert conda == pip, "version bounds differ between environment.yml and pyproject.toml"


def test_environment_installs_kinelab_itself():
    assert re.search(r"^\s+-\s+-e \.\s*$", (ROOT / "environment.yml").read_text(), re.M)


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    commands = re.findall(r"^make \w+", text, re.M)
    assert commands[:2] == ["make demo", "make test"]


def test_every_public_name_is_documented_with_parameters_and_returns():
    missing = []
    for name in kinelab.__all__:
        obj = getattr(kinelab, name)
        doc = inspect.getdoc(obj) or ""
        if not doc:
            missing.append(name)
        elif inspect.isfunction(obj) and inspect.signature(obj).parameters:
            if "Parameters" not in doc or ("Returns" not in doc and "Yields" not in doc):
                missing.append(f"{name} (numpydoc sections)")
    assert not missing, f"undocumented public API: {missing}"


def test_every_public_function_has_a_runnable_example():
    """An Examples section with a doctest (``>>>``) on every function of ``kinelab.__all__``.

    (The doctests themselves run with ``--doctest-modules``.)
    """
    lacking = []
    for name in kinelab.__all__:
        obj = getattr(kinelab, name)
        if not inspect.isfunction(obj):
            continue
        doc = inspect.getdoc(obj) or ""
        examples = doc.split("Examples\n--------", 1)
        if len(examples) != 2 or ">>>" not in examples[1]:
            lacking.append(name)
    assert not lacking, f"public functions without an Examples section: {lacking}"


def _has_example(obj) -> bool:
    doc = inspect.getdoc(obj) or ""
    examples = doc.split("Examples\n--------", 1)
    return len(examples) == 2 and ">>>" in examples[1]


def test_every_public_function_of_every_unit_has_a_runnable_example():
    """The functions in each public module's ``__all__`` (defined there) have a doctest."""
    import pkgutil

    lacking, seen = set(), set()
    for info in pkgutil.walk_packages(kinelab.__path__, "kinelab."):
        if any(part.startswith("_") for part in info.name.split(".")[1:]):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name, None)
            if not inspect.isfunction(obj) or obj.__module__ != info.name:
                continue
            full = f"{info.name}.{name}"
            seen.add(full)
            if not _has_example(obj):
                lacking.add(full)
    assert not lacking, f"public functions without an Examples section: {sorted(lacking)}"
    assert len(seen) > 150  # the walk found the package


def test_public_modules_import_without_side_effects():
    code = (
        "import sys, warnings; warnings.simplefilter('error');"
        "import kinelab;"
        "heavy = ('matplotlib.pyplot', 'ipywidgets', 'dask.distributed');"
        "bad = [m for m in heavy if m in sys.modules];"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"importing kinelab imported {out.stdout.strip()}"


def test_version_matches_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert kinelab.__version__ == meta["version"]
    assert importlib.metadata.version("kinelab") == meta["version"]

"""Paths with spaces, apostrophes, dashes and accents work everywhere.

Every reader (through ``kinelab.load``), ``kinelab.save``, ``kinelab info`` and
``kinelab segment`` are given ``données d'essai/essai 1 — é.<suffix>``; the numbers must be
those of the same file under a plain name, and messages must show the name as it is.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kinelab
from kinelab.pipeline import CSV_COLUMNS
from tests.conftest import shared_file

ROOT = Path(__file__).resolve().parents[2]
FOLDER = "données d'essai"
STEM = "essai 1 — é"

REAL = {
    ".c3d": ("kineticstoolkit/c3d_test_suite/Sample01/Eb015pi.c3d", {}),
    ".tsv": ("vMCI_segmentation/subject1_run1.tsv", {}),
    ".csv": ("UE_ADLdatabase/ADL001_static.csv", {}),
    ".trc": ("pyomeca/markers.trc", {}),
    ".bvh": ("bvh11/131_01.bvh", {"units": "in", "scale": 1 / 0.45}),
    ".mat": ("mocaptoolbox/mcdemodata.mat", {"name": "dance1"}),
}


def _quiet_load(path, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)  # the real files' own notes
        return kinelab.load(path, **options)


@pytest.mark.shared_data
@pytest.mark.parametrize("suffix", sorted(REAL))
def test_every_reader_reads_odd_paths(tmp_path, suffix):
    rel, options = REAL[suffix]
    original = shared_file(rel)
    odd = tmp_path / FOLDER / f"{STEM}{suffix}"
    odd.parent.mkdir()
    shutil.copyfile(original, odd)
    a, b = _quiet_load(original, **options), _quiet_load(odd, **options)
    np.testing.assert_array_equal(a["position"].values, b["position"].values)
    assert list(a["marker"].values) == list(b["marker"].values)
    assert b.attrs["source"] == odd.name


@pytest.mark.shared_data
def test_errors_and_warnings_show_the_odd_name(tmp_path):
    odd = tmp_path / FOLDER / f"{STEM}.tsv"
    odd.parent.mkdir()
    text = shared_file(REAL[".tsv"][0]).read_text(encoding="utf-8")
    odd.write_text(text, encoding="utf-8")  # its header says 2734 frames for 738 rows
    with pytest.warns(kinelab.KinelabWarning, match=f"{STEM}.tsv.*NO_OF_FRAMES"):
        kinelab.load(odd)
    odd.write_text(text[: len(text) // 2], encoding="utf-8")  # cut inside a row
    with pytest.raises(kinelab.FileReadError, match=f"{FOLDER}/{STEM}.tsv.*truncated") as info:
        kinelab.load(odd)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("suffix", [".nc", ".c3d"])
def test_save_and_load_back_with_odd_paths(tmp_path, suffix):
    rec = kinelab.synthetic_dancer(duration=3.0, rate=100.0, seed=4)
    folder = tmp_path / FOLDER
    folder.mkdir()
    path = kinelab.save(rec.positions, folder / f"{STEM}{suffix}")
    assert path.exists() and sorted(p.name for p in folder.iterdir()) == [path.name]
    back = kinelab.load(path)
    np.testing.assert_allclose(
        back["position"].values, rec.positions["position"].values, rtol=1e-6, atol=1e-3
    )  # float32 in C3D
    assert back.attrs["source"] == (rec.positions.attrs["source"] if suffix == ".nc" else path.name)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "kinelab.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )


def test_command_line_with_odd_paths(tmp_path):
    rec = kinelab.synthetic_dancer(duration=8.0, rate=100.0, seed=9)
    folder = tmp_path / FOLDER
    folder.mkdir()
    src = kinelab.save(rec.positions, folder / f"{STEM}.c3d")
    out = tmp_path / "résultats d'essai — 1"
    with ThreadPoolExecutor(max_workers=2) as pool:
        info, seg = pool.map(
            lambda args: _cli(*args), [("info", src), ("segment", src, "--out", out)]
        )
    assert info.returncode == 0, info.stderr
    assert f"file:      {src.name}" in info.stdout
    assert "markers:   39" in info.stdout
    assert seg.returncode == 0, seg.stderr
    table = pd.read_csv(out / "segments.csv", keep_default_na=False)
    assert tuple(table.columns) == CSV_COLUMNS and len(table) > 0
    params = json.loads((out / "params.json").read_text(encoding="utf-8"))
    assert params["input"] == str(src)
    assert str(out / "segments.csv") in seg.stdout

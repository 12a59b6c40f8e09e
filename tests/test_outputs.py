"""segments.csv: the columns in order, then the file's own frame numbers."""

from __future__ import annotations

import numpy as np
import pandas as pd

import kinelab
from kinelab.cli import main
from kinelab.pipeline import CSV_COLUMNS
from tests.joint_centres import markerset_files as mf


def test_segments_csv_gains_the_files_frame_numbers(tmp_path):
    rec = mf.dancer(seed=2, duration=6.0)
    ds = rec.positions.assign_attrs(first_frame=1368)
    path = kinelab.save(ds, tmp_path / "late_start.c3d")
    assert kinelab.load(path).attrs["first_frame"] == 1368
    assert main(["segment", str(path), "--out", str(tmp_path / "o")]) == 0
    table = pd.read_csv(tmp_path / "o" / "segments.csv", keep_default_na=False)
    assert tuple(table.columns) == CSV_COLUMNS
    assert list(table.columns[:8]) == [
        "joint", "start", "middle", "end", "peak_speed", "distance", "kept", "dependent_on"
    ]  # fmt: skip
    assert len(table) > 3
    np.testing.assert_array_equal(table["start_frame"], 1368 + np.rint(table["start"] * 100))
    np.testing.assert_array_equal(table["end_frame"], 1368 + np.rint(table["end"] * 100))
    assert table["start_frame"].min() >= 1368


def test_no_progress_bars_when_stderr_is_not_a_terminal(tmp_path, capfd):
    rec = mf.dancer(seed=2, duration=2.0)
    path = kinelab.save(rec.positions, tmp_path / "short.c3d")
    assert main(["segment", str(path), "--out", str(tmp_path / "o"), "--figures"]) == 0
    assert main(["animate", str(path), "--out", str(tmp_path / "a.html")]) == 0
    err = capfd.readouterr().err
    assert "\r" not in err and "rendering" not in err  # stderr is captured: not a terminal
    assert main(["segment", str(path), "--out", str(tmp_path / "p"), "--no-progress"]) == 0

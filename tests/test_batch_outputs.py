"""`kinelab batch` on real recordings: warnings printed per file, --figures and --events."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("distributed")

from kinelab.cli import main  # noqa: E402
from tests.conftest import shared_file  # noqa: E402

FILES = ("vMCI_segmentation/subject1_run2.tsv", "ezc3d-testFiles/Vicon.c3d")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One batch of a vMCI reach (TSV, a box beside the arm) and Vicon.c3d, with both extras."""
    root = tmp_path_factory.mktemp("real") / "in"
    root.mkdir()
    for name in FILES:
        shutil.copyfile(shared_file(name), root / name.rsplit("/", 1)[1])
    out = root.parent / "out"
    return root, out


def test_batch_prints_warnings_per_file_and_writes_figures_and_events(run, capsys):
    root, out = run
    args = ["batch", str(root), "--out", str(out), "--workers", "1", "--no-progress"]
    assert main([*args, "--figures", "--events"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    warned = [line for line in err if line.startswith("kinelab: warning: ")]
    assert warned == err  # nothing else on stderr (no progress bar, no traceback)
    by_file = {}
    for line in warned:
        file, message = line.removeprefix("kinelab: warning: ").split(": ", 1)
        by_file.setdefault(file, []).append(message)
    assert sorted(by_file) == ["Vicon.c3d", "subject1_run2.tsv"]
    assert any(m.startswith("2 marker(s) are not the body") and "Box back" in m
               for m in by_file["subject1_run2.tsv"])  # fmt: skip
    assert any("8 marker(s) are not the body" in m and "boite:avant_droit" in m
               for m in by_file["Vicon.c3d"])  # fmt: skip
    for file, messages in by_file.items():  # the same warnings as params.json records
        folder = out / file.rsplit(".", 1)[0]
        recorded = json.loads((folder / "params.json").read_text())["batch"]["warnings"]
        assert len(recorded) == len(messages) and all(
            r.endswith(m) for r, m in zip(recorded, messages, strict=True)
        )
        names = {p.name for p in folder.iterdir()}
        assert {"speed_bells.png", "timeline.png", "animation.html", "events.csv"} <= names
        assert ("events.c3d" in names) == file.endswith(".c3d")
        table = pd.read_csv(folder / "segments.csv", keep_default_na=False)
        kept = table[table["kept"] == True]  # noqa: E712
        events = pd.read_csv(folder / "events.csv", keep_default_na=False)
        assert len(events) == 2 * len(kept) > 0
        assert sorted(events["frame"]) == sorted([*kept["start_frame"], *kept["end_frame"]])
    vmci = pd.read_csv(out / "subject1_run2" / "events.csv", keep_default_na=False)
    assert vmci["frame"].min() >= 1511  # the TSV's own frame numbers (it starts at frame 1511)


def test_batch_rerun_skips_and_still_prints_the_warnings(run, capsys):
    root, out = run
    assert (out / "summary.csv").is_file()  # the previous test ran
    args = ["batch", str(root), "--out", str(out), "--workers", "1", "--no-progress"]
    stamp = (out / "Vicon" / "speed_bells.png").stat().st_mtime_ns
    assert main([*args, "--figures", "--events"]) == 0
    captured = capsys.readouterr()
    assert "2 file(s): 0 ok, 2 skipped (up to date), 0 failed" in captured.out
    assert "kinelab: warning: Vicon.c3d: 8 marker(s) are not the body" in captured.err
    assert (out / "Vicon" / "speed_bells.png").stat().st_mtime_ns == stamp
    # a plain run needs nothing the outputs lack: still up to date
    assert main(args) == 0
    assert "0 ok, 2 skipped" in capsys.readouterr().out
    summary = pd.read_csv(out / "summary.csv")
    assert np.array_equal(summary["status"], ["skipped", "skipped"])

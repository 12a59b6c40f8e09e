"""Attention segments as C3D events (a copy of the input) and as a tidy events CSV."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import kinelab
from kinelab.cli import main
from kinelab.io.c3d.events import read_c3d_events, write_c3d_events
from kinelab.outputs import EVENT_CSV_COLUMNS, joint_side
from tests.conftest import shared_file
from tests.joint_centres import markerset_files as mf


def _ezc3d_events(path):
    """Frames, contexts and labels of a C3D file's events, read with ezc3d alone."""
    import ezc3d

    c3d = ezc3d.c3d(str(path))
    group = c3d["parameters"]["EVENT"]
    rate = float(c3d["parameters"]["POINT"]["RATE"]["value"][0])
    times = np.asarray(group["TIMES"]["value"], dtype=float)
    seconds = times[0] * 60.0 + times[1]
    n = int(group["USED"]["value"][0])
    frames = np.rint(seconds * rate).astype(int) + 1
    return n, frames, list(group["CONTEXTS"]["value"]), list(group["LABELS"]["value"]), c3d


def _kept_frames(out):
    table = pd.read_csv(out / "segments.csv", keep_default_na=False)
    kept = table[table["kept"] == True]  # noqa: E712
    return sorted(kept["start_frame"].tolist() + kept["end_frame"].tolist())


def test_vicon_c3d_events_round_trip_through_ezc3d(tmp_path):
    source = shared_file("ezc3d-testFiles/Vicon.c3d")
    out = tmp_path / "o"
    assert main(["segment", str(source), "--out", str(out), "--events", "--no-progress"]) == 0
    events = pd.read_csv(out / "events.csv", keep_default_na=False)
    assert tuple(events.columns) == EVENT_CSV_COLUMNS
    # 7 kept bells on this box-handling task, a start and an end each: 6 of the hand and
    # wrist, and a 15 mm shoulder movement that a 17 mm trunk movement carries (the lineage
    # rule's distal_margin gives that near tie to the shoulder; the trunk's bell is
    # dependent on the elbow)
    assert len(events) == 14
    assert sorted(events["frame"]) == _kept_frames(out)
    assert set(events["context"]) == {"Right"}
    assert set(events["joint"]) == {"RHand", "RWrist", "RShoulder"}
    assert (np.diff(events["time"]) >= 0).all()
    n, frames, contexts, labels, copy = _ezc3d_events(out / "events.c3d")
    assert n == 14
    np.testing.assert_array_equal(frames, events["frame"])
    assert contexts == events["context"].tolist() and labels == events["label"].tolist()
    # the rest of the file is the input's: points and the 38 analog channels
    import ezc3d

    original = ezc3d.c3d(str(source))
    np.testing.assert_array_equal(copy["data"]["points"], original["data"]["points"])
    assert copy["data"]["analogs"].shape == original["data"]["analogs"].shape == (1, 38, 11600)
    np.testing.assert_array_equal(copy["data"]["analogs"], original["data"]["analogs"])
    back = read_c3d_events(out / "events.c3d")
    np.testing.assert_array_equal(back["frame"], events["frame"])


def test_trimmed_trial_events_keep_the_files_frame_numbers(tmp_path):
    rec = mf.dancer(seed=3, duration=8.0, distractors=("head_nod", "left_reach"))
    path = kinelab.save(rec.positions.assign_attrs(first_frame=1368), tmp_path / "late.c3d")
    out = tmp_path / "o"
    assert main(["segment", str(path), "--out", str(out), "--events", "--no-progress"]) == 0
    events = pd.read_csv(out / "events.csv", keep_default_na=False)
    assert len(events) >= 4 and events["frame"].min() >= 1368
    np.testing.assert_array_equal(events["frame"], 1368 + np.rint(events["time"] * 100.0))
    assert sorted(events["frame"]) == _kept_frames(out)
    assert {"Left", "Right", "General"} >= set(events["context"])
    _, frames, _, labels, copy = _ezc3d_events(out / "events.c3d")
    np.testing.assert_array_equal(frames, events["frame"])
    times = np.asarray(copy["parameters"]["EVENT"]["TIMES"]["value"], dtype=float)
    np.testing.assert_allclose(times[0] * 60 + times[1], (events["frame"] - 1) / 100.0, atol=1e-5)
    assert labels == [f"{j} {e}" for j, e in zip(events["joint"], events["event"], strict=True)]


def test_events_already_in_the_file_are_kept_and_bad_events_refused(tmp_path):
    src = kinelab.save(mf.dancer(seed=4, duration=2.0).positions, tmp_path / "a.c3d")
    first = pd.DataFrame({"context": ["Left"], "label": ["Foot Strike"], "frame": [12]})
    one = write_c3d_events(src, first, tmp_path / "one.c3d")
    more = pd.DataFrame(
        {"context": ["Right", "General"], "label": ["RHand start", "Head end"], "frame": [40, 7]}
    )
    two = write_c3d_events(one, more, tmp_path / "two.c3d")
    back = read_c3d_events(two)
    assert back[["context", "label", "frame"]].values.tolist() == [
        ["Left", "Foot Strike", 12], ["Right", "RHand start", 40], ["General", "Head end", 7]
    ]  # fmt: skip
    assert read_c3d_events(src).empty
    with pytest.raises(kinelab.KinelabError, match="Left, Right or General"):
        write_c3d_events(src, first.assign(context="Up"), tmp_path / "x.c3d")
    with pytest.raises(kinelab.KinelabError, match="whole frame numbers"):
        write_c3d_events(src, first.assign(frame=2.5), tmp_path / "x.c3d")
    with pytest.raises(kinelab.KinelabError, match="column"):
        write_c3d_events(src, first.drop(columns="frame"), tmp_path / "x.c3d")
    with pytest.raises(kinelab.KinelabError, match="at most 255 bytes"):
        write_c3d_events(src, first.assign(label="x" * 300), tmp_path / "x.c3d")
    unicode = write_c3d_events(src, first.assign(subject="Zoë", label="<b>"), tmp_path / "u.c3d")
    assert read_c3d_events(unicode)[["subject", "label"]].values.tolist() == [["Zoë", "<b>"]]
    with pytest.raises(kinelab.OutputError, match="overwrite the input"):
        write_c3d_events(src, first, src)
    assert not (tmp_path / "x.c3d").exists()


def test_two_subjects_events_name_the_subject(tmp_path):
    a = mf.dancer(seed=5, duration=6.0, distractors=("left_reach",))
    b = mf.dancer(seed=6, duration=6.0, distractors=("head_nod",))
    path = kinelab.save(mf.two_subjects(a, b, sync=False), tmp_path / "two.c3d")
    out = tmp_path / "o"
    assert main(["segment", str(path), "--out", str(out), "--events", "--no-progress"]) == 0
    events = pd.read_csv(out / "events.csv", keep_default_na=False)
    assert set(events["subject"]) == {"Derrick", "Anna"}
    assert not events["joint"].str.contains(":").any()
    back = read_c3d_events(out / "events.c3d")
    assert back["subject"].tolist() == events["subject"].tolist()


def test_non_c3d_input_gets_the_events_csv_only(tmp_path):
    path = kinelab.save(mf.dancer(seed=8, duration=4.0).positions, tmp_path / "d.nc")
    out = tmp_path / "o"
    assert main(["segment", str(path), "--out", str(out), "--events", "--no-progress"]) == 0
    assert (out / "events.csv").is_file() and not (out / "events.c3d").exists()


@pytest.mark.parametrize(
    ("name", "side"),
    [("RHand", "Right"), ("LKnee", "Left"), ("Anna:RElbow", "Right"), ("l_elbow", "Left"),
     ("LeftWrist", "Left"), ("Knee-R", "Right"), ("Head", "General"), ("Root", "General"),
     ("Lumbar", "General"), ("M07", "General")],
)  # fmt: skip
def test_joint_side(name, side):
    assert joint_side(name) == side

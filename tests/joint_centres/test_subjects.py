"""Several subjects in one file: per-subject joints, pruning never across people."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import kinelab
from kinelab.cli import main
from kinelab.joint_centres.subjects import select_subject, subject_names, subject_of
from tests.joint_centres import markerset_files as mf


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    a = mf.dancer(seed=5, duration=12.0, distractors=("head_nod", "left_reach"))
    b = mf.dancer(seed=6, duration=12.0, distractors=("head_nod", "left_reach"))
    path = tmp_path_factory.mktemp("two") / "two_players.c3d"
    kinelab.save(mf.two_subjects(a, b), path)
    return path, a, b


def test_each_subject_gets_its_own_joints(two):
    path, a, b = two
    ds = kinelab.load(path)
    assert subject_names(ds) == ["Derrick", "Anna"]
    with pytest.warns(kinelab.KinelabWarning, match=r"belong to no body .*Sync"):
        joints = kinelab.joint_centres(ds)
    names = [str(m) for m in joints["marker"].values]
    assert len(names) == 40 and names[0] == "Derrick:Head" and "Anna:RHand" in names
    assert joints.attrs["joint_model"] == "Derrick:plug-in-gait,Anna:plug-in-gait"
    for who, rec, shift in (("Derrick", a, 0.0), ("Anna", b, 2000.0)):
        got = joints["position"].sel(marker=f"{who}:RWrist").values - [shift, 0, 0]
        true = rec.joint_centres["position"].sel(marker="RWrist").values
        assert np.nanmean(np.linalg.norm(got - true, axis=1)) < 2.0
    edges = kinelab.joint_skeleton(joints).edges
    assert all(subject_of(p) == subject_of(c) for p, c in edges) and len(edges) == 38
    assert "Anna:RElbow=Anna:C7+Anna:CLAV" in "".join(joints.attrs["joint_markers"])


def test_pruning_never_crosses_subjects(two, tmp_path):
    path, _, _ = two
    assert main(["segment", str(path), "--out", str(tmp_path / "o")]) == 0
    table = pd.read_csv(tmp_path / "o" / "segments.csv", keep_default_na=False)
    removed = table[table["kept"] == False]  # noqa: E712
    assert len(removed) > 10
    assert (removed["joint"].map(subject_of) == removed["dependent_on"].map(subject_of)).all()
    assert set(table["joint"].map(subject_of)) == {"Derrick", "Anna"}
    kept = table[table["kept"] == True]  # noqa: E712
    assert {"Derrick:RHand", "Anna:RHand"} <= set(kept["joint"])
    for rule in ("chain", "peak_speed"):
        out = tmp_path / rule
        assert main(["segment", str(path), "--out", str(out), "--rule", rule]) == 0
        t = pd.read_csv(out / "segments.csv", keep_default_na=False)
        t = t[t["dependent_on"] != ""]
        assert (t["joint"].map(subject_of) == t["dependent_on"].map(subject_of)).all()


def test_subject_option_picks_one(two, tmp_path, capsys):
    path, _, _ = two
    assert main(["segment", str(path), "--out", str(tmp_path / "a"), "--subject", "Anna"]) == 0
    table = pd.read_csv(tmp_path / "a" / "segments.csv", keep_default_na=False)
    assert "RHand" in set(table["joint"]) and not any(":" in j for j in table["joint"])
    params = json.loads((tmp_path / "a" / "params.json").read_text())
    assert params["subject"] == "Anna" and params["joint_model"] == "plug-in-gait"
    assert main(["segment", str(path), "--out", str(tmp_path / "b"), "--subject", "Zoe"]) == 2
    assert "no subject 'Zoe'; subjects: Derrick, Anna" in capsys.readouterr().err


def test_info_lists_the_subjects(two, capsys):
    path, _, _ = two
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "subjects:  2: Derrick, Anna" in out
    assert "subject Derrick:\njoint model: plug-in-gait (20 joints)" in out
    assert "subject Anna:\njoint model: plug-in-gait (20 joints)" in out


def test_select_subject_keeps_a_stripped_single_subject():
    ds = kinelab.make_positions(np.zeros((2, 1, 3)), ["LSHO"], 100.0, attrs={"subjects": ["D"]})
    assert select_subject(ds, "D") is ds


def test_dask_backed_two_subjects_equals_in_memory(two):
    path, _, _ = two
    ds = kinelab.load(path)
    with pytest.warns(kinelab.KinelabWarning):
        eager = kinelab.segment(ds)
    with pytest.warns(kinelab.KinelabWarning):
        chunked = kinelab.segment(ds.chunk({"marker": 7}))
    pd.testing.assert_frame_equal(chunked.bells, eager.bells)

"""Props and non-body markers: left out of the joints, reported, never a kept bell."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest

import kinelab
from kinelab.cli import main
from kinelab.joint_centres.props import NonBodyWarning, find_props
from tests.joint_centres import markerset_files as mf


@pytest.fixture(scope="module")
def rec():
    return mf.dancer(seed=7, duration=10.0)


def _segment_cli(path, out, *extra):
    assert main(["segment", str(path), "--out", str(out), *extra]) == 0
    table = pd.read_csv(out / "segments.csv", keep_default_na=False)
    params = json.loads((out / "params.json").read_text())
    return table, params


def test_stick_and_sync_in_a_descriptive_dance(rec, tmp_path, capsys):
    path = kinelab.save(mf.with_props(mf.descriptive(rec)), tmp_path / "dance.c3d")
    with pytest.warns(NonBodyWarning, match=r"Stick1 \(label 'stick'\).*Sync \(label 'sync'\)"):
        joints = kinelab.joint_centres(kinelab.load(path))
    assert joints.attrs["joint_model"] == "descriptive"
    table, params = _segment_cli(path, tmp_path / "o")
    assert not {"Stick1", "Stick2", "Sync"} & set(table["joint"])
    assert params["excluded_markers"] == [
        "Stick1=label 'stick'", "Stick2=label 'stick'", "Sync=label 'sync'"
    ]  # fmt: skip
    assert "are not the body (or never move)" in capsys.readouterr().err


def test_unnamed_props_found_from_their_motion(rec):
    ds = mf.with_props(mf.descriptive(rec), names=("P1", "P2"), sync="S9")
    props = find_props(ds, candidates=["P1", "P2", "S9"], body=["Elbow-R", "Knee-L", "Chest"])
    assert props == {"P1": "moves alone", "P2": "moves alone", "S9": "static"}
    # a marker riding on the body is not a prop
    assert find_props(ds, candidates=["UpperArm-R"], body=["Elbow-R"]) == {}


def test_markers_model_leaves_props_out_and_include_brings_them_back(rec, tmp_path):
    path = kinelab.save(mf.with_props(mf.anonymous(rec)), tmp_path / "anon.c3d")
    table, params = _segment_cli(path, tmp_path / "o")
    assert params["joint_model"] == "markers"
    assert not {"Stick1", "Stick2", "Sync"} & set(table["joint"])
    excluded = dict(x.split("=") for x in params["excluded_markers"])
    assert excluded["Stick1"] == excluded["Stick2"] == "label 'stick'"
    assert excluded["Sync"] == "label 'sync'"
    # body parts that rest all through (the feet, the resting arm) are static: no bell anyway
    assert all(v == "static" for k, v in excluded.items() if k.startswith("M"))
    kept = table[table["kept"] == True]  # noqa: E712
    assert len(kept) > 0
    table, params = _segment_cli(path, tmp_path / "i", "--include", "stick*")
    assert {"Stick1", "Stick2"} <= set(table["joint"]) and "Sync" not in set(table["joint"])
    assert params["include"] == ["stick*"]
    table, params = _segment_cli(path, tmp_path / "x", "--exclude", "M0*", "--exclude", "s*")
    assert not any(j.startswith(("M0", "S")) for j in table["joint"])
    assert params["exclude"] == ["M0*", "s*"]


def test_props_never_carry_a_kept_bell_in_a_file_of_each_set(rec, tmp_path):
    for build in (mf.cmu41, mf.isb, mf.clusters, mf.anonymous):
        ds = mf.with_props(build(rec))
        with pytest.warns(NonBodyWarning), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*no joint model matches")
            seg = kinelab.segment(ds)
        if build is not mf.anonymous:
            assert seg.params["joint_model"] == {"isb": "isb-cast"}.get(
                build.__name__, build.__name__.replace("cmu41", "cmu-41")
            )
        assert not {"Stick1", "Stick2", "Sync"} & set(seg.bells["joint"]), build.__name__


def test_chain_rule_without_a_skeleton_is_a_clear_error(rec, tmp_path, capsys):
    path = kinelab.save(mf.anonymous(rec), tmp_path / "anon.c3d")
    code = main(["segment", str(path), "--out", str(tmp_path / "o"), "--rule", "chain"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("kinelab: error: 'anon.c3d': the 'chain' rule needs a skeleton")
    assert 'mapping with "edges"' in err and "--rule paper" in err
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)
        seg = kinelab.segment(mf.anonymous(rec), rule="none")
    with pytest.raises(kinelab.KinelabError, match="needs a skeleton"):
        kinelab.prune(seg.bells, seg.speed, rule="chain", skeleton=kinelab.Skeleton())


def test_exclude_everything_is_an_error(rec):
    from kinelab.joint_centres.props import exclude_markers

    with pytest.raises(kinelab.KinelabError, match="leaves no marker"):
        exclude_markers(mf.anonymous(rec), ["*"])
    assert np.all(exclude_markers(mf.anonymous(rec), [])["marker"] == mf.anonymous(rec)["marker"])


def test_one_frame_or_dask_data_are_judged_by_labels_only(rec):
    ds = mf.with_props(mf.descriptive(rec), sync="Sync")
    labels = ["Stick1", "Stick2", "Sync", "Knee-L"]
    assert find_props(ds.isel(time=slice(0, 1)), candidates=labels) == {
        "Stick1": "label 'stick'", "Stick2": "label 'stick'", "Sync": "label 'sync'"
    }  # fmt: skip
    lazy = ds.chunk({"marker": 8})
    assert find_props(lazy, candidates=labels) == find_props(ds.isel(time=[0]), candidates=labels)
    with pytest.raises(kinelab.KinelabError, match="static_range must be a positive"):
        find_props(ds, static_range=0)

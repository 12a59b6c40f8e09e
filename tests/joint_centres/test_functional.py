"""The inferred body (issue 11): rigid segments, functional joint centres and a skeleton
from the motion alone, checked against the synthetic dancer's true joint centres."""

from __future__ import annotations

import numpy as np
import pytest

import kinelab
from kinelab.errors import KinelabError
from kinelab.joint_centres.functional import infer_body, inferred_joint_centres
from kinelab.model.positions import make_positions


@pytest.fixture(scope="module")
def dancer():
    return kinelab.synthetic_dancer(duration=60.0, distractors=("head_nod", "left_reach"), seed=3)


@pytest.fixture(scope="module")
def inferred(dancer):
    body = infer_body(dancer.positions)
    return body, inferred_joint_centres(dancer.positions, body)


def _segment_of(body, marker):
    return next(set(s) for s in body.segments if marker in s)


def test_rigid_segments_are_the_moving_parts(inferred):
    body, _ = inferred
    assert _segment_of(body, "RFHD") == {"LFHD", "RFHD", "LBHD", "RBHD"}
    assert _segment_of(body, "RFIN") == {"RELB", "RFRM", "RWRA", "RWRB", "RFIN"}
    assert _segment_of(body, "LFIN") == {"LELB", "LFRM", "LWRA", "LWRB", "LFIN"}
    root = set(body.segments[body.roots[0]])
    assert _segment_of(body, "RUPA") == {"RUPA"}
    assert {"C7", "STRN", "RASI", "LANK"} <= root  # the dancer's legs do not move
    assert body.unattached == ()  # RSHO carries the shoulder centre (the girdle)


def _error_mm(joints, name, truth):
    diff = joints.position.sel(marker=name).values - truth
    return float(np.nanmedian(np.linalg.norm(diff, axis=1)))


def _joint_carrying(body, marker):
    (name,) = [j["name"] for j in body.joints if marker in body.segments[j["child"]]]
    return name


def test_joint_centres_are_near_the_true_centres(dancer, inferred):
    body, joints = inferred
    truth = dancer.joint_centres.position
    elbow, shoulder = _joint_carrying(body, "RFIN"), _joint_carrying(body, "RUPA")
    head = _joint_carrying(body, "RFHD")
    # measured 3.4 mm: the flexion axis fixes the elbow but for its place along the axis,
    # which is taken from the shoulder's plane
    assert _error_mm(joints, elbow, truth.sel(marker="RElbow").values) < 8.0
    # measured 0.8 mm: the shoulder moves with the girdle (up to 4 cm), and so with RSHO,
    # which carries its centre (30 mm when the centre was fixed in the trunk's frame)
    assert _error_mm(joints, shoulder, truth.sel(marker="RShoulder").values) < 5.0
    assert next(j for j in body.joints if j["name"] == shoulder)["carrier"] == "RSHO"
    # the nod pivot: 160 mm above the thorax centre, 15 mm behind it (measured 4.3 mm)
    pivot = truth.sel(marker="Thorax").values + np.array([0.0, -15.0, 160.0])
    assert _error_mm(joints, head, pivot) < 8.0
    assert joints.attrs["joint_model"] == "inferred"


def test_the_skeleton_hangs_the_right_arm_and_the_head_from_the_trunk(inferred):
    body, joints = inferred
    sk = kinelab.Skeleton.from_attr(joints.attrs["skeleton_edges"])
    elbow, shoulder = _joint_carrying(body, "RFIN"), _joint_carrying(body, "RUPA")
    head = _joint_carrying(body, "RFHD")
    assert sk.parent(head) == "root" and sk.parent(shoulder) == "root"
    assert sk.parent(elbow) == shoulder
    assert sk.parent("RFIN") == elbow  # the hand's end point: farthest from the elbow


def test_units_do_not_change_the_body(dancer, inferred):
    _, joints = inferred
    metres = dancer.positions.copy()
    metres["position"] = metres["position"] / 1000.0
    metres.attrs["units"] = "m"
    again = inferred_joint_centres(metres)
    assert list(again.marker.values) == list(joints.marker.values)
    np.testing.assert_allclose(again.position.values * 1000.0, joints.position.values, atol=1e-6)


def _nods_kept(dancer, seg, joint):
    """Fraction of the true head nods whose peak lies in a kept bell of ``joint``."""
    kept = seg.segments
    mine = kept[kept["joint"] == joint]
    nods = dancer.truth[dancer.truth["joint"] == "Head"]["peak"].to_numpy()
    inside = [bool(((mine["start"] <= t) & (mine["end"] >= t)).any()) for t in nods]
    return float(np.mean(inside))


@pytest.mark.parametrize("rule", ["lineage", "chain"])
def test_the_inferred_skeleton_keeps_the_head_nods_as_plug_in_gait_does(dancer, inferred, rule):
    body, _ = inferred
    # the head segment's end point: its marker farthest from the pivot
    (head_end,) = [n for n, k, _ in body.ends if "RFHD" in body.segments[k]]
    assert head_end in {"LFHD", "RFHD", "LBHD", "RBHD"}
    inferred_share = _nods_kept(
        dancer, kinelab.segment(dancer.positions, model="inferred", rule=rule), head_end
    )
    rule_based = _nods_kept(
        dancer, kinelab.segment(dancer.positions, model="plug-in-gait", rule=rule), "Head"
    )
    # measured 1.0 and 1.0 (20 nod halves) with either rule
    assert inferred_share >= rule_based - 0.05, (inferred_share, rule_based)
    assert inferred_share >= 0.9


def test_no_body_without_three_rigid_markers():
    rng = np.random.default_rng(0)
    ds = make_positions(rng.normal(size=(200, 2, 3)) * 100, ["a", "b"], 100.0)
    with pytest.raises(KinelabError, match="no rigid segment of 3 markers"):
        infer_body(ds)

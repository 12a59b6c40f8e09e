"""The inferred body (issue 11): rigid segments, functional joint centres and a skeleton
from the motion alone, checked against the synthetic dancer's true joint centres."""

from __future__ import annotations

import re
import warnings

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


@pytest.mark.parametrize(
    ("seed", "duration", "rate", "noise", "gaps", "limits"),
    [
        # the upper arm is {RUPA, RELB}, 2 markers (measured 3.6, 1.6, 3.5 mm; the elbow was
        # 179 mm before the noise-compensated fit and quality)
        (1, 60.0, 60.0, 1.0, 0.0, (10.0, 6.0, 8.0)),
        # 1.5 mm noise and gaps (measured 9.7, 2.5, 5.0 mm; the elbow was 47 mm)
        (2, 30.0, 120.0, 1.5, 5.0, (20.0, 8.0, 10.0)),
    ],
)
def test_noise_gaps_and_small_segments_keep_the_right_arm_and_the_nod_pivot(
    seed, duration, rate, noise, gaps, limits
):
    rec = kinelab.synthetic_dancer(
        duration=duration,
        rate=rate,
        noise=noise,
        gaps=gaps,
        distractors=("head_nod", "left_reach"),
        seed=seed,
    )
    body = infer_body(rec.positions)
    joints = inferred_joint_centres(rec.positions, body)
    truth = rec.joint_centres.position
    elbow, shoulder = _joint_carrying(body, "RFIN"), _joint_carrying(body, "RUPA")
    pivot = truth.sel(marker="Thorax").values + np.array([0.0, -15.0, 160.0])
    errors = (
        _error_mm(joints, elbow, truth.sel(marker="RElbow").values),
        _error_mm(joints, shoulder, truth.sel(marker="RShoulder").values),
        _error_mm(joints, _joint_carrying(body, "RFHD"), pivot),
    )
    assert all(e < limit for e, limit in zip(errors, limits, strict=True)), errors


def test_the_skeleton_hangs_the_right_arm_and_the_head_from_the_trunk(inferred):
    body, joints = inferred
    sk = kinelab.Skeleton.from_attr(joints.attrs["skeleton_edges"])
    elbow, shoulder = _joint_carrying(body, "RFIN"), _joint_carrying(body, "RUPA")
    head = _joint_carrying(body, "RFHD")
    assert sk.parent(head) == "root" and sk.parent(shoulder) == "root"
    assert sk.parent(elbow) == shoulder
    assert sk.parent("RFIN") == elbow  # the hand's end point: farthest from the elbow


def test_the_rarely_moving_left_arm_is_fitted_carried_by_its_shoulder_marker(dancer, inferred):
    body, joints = inferred
    truth = dancer.joint_centres.position
    sk = kinelab.Skeleton.from_attr(joints.attrs["skeleton_edges"])
    upper = _segment_of(body, "LUPA")
    assert upper == {"LSHO", "LUPA"}  # the upper arm hardly moves about the girdle
    (shoulder,) = [j for j in body.joints if set(body.segments[j["child"]]) == upper]
    (elbow,) = [j for j in body.joints if "LFIN" in body.segments[j["child"]]]
    # LSHO stays within the rigid tolerance of LUPA but moves with the girdle: the
    # shoulder is refitted carried by it, with the elbow's centre as a second point
    assert not shoulder["placed"] and shoulder["carrier"] == "LSHO" and shoulder["determined"]
    assert sk.parent(shoulder["name"]) == "root"
    assert sk.parent(elbow["name"]) == shoulder["name"] and sk.parent("LFIN") == elbow["name"]
    # measured 2.1 and 2.5 mm (30 and 52 mm when the shoulder was placed at LSHO)
    assert _error_mm(joints, elbow["name"], truth.sel(marker="LElbow").values) < 10.0
    assert _error_mm(joints, shoulder["name"], truth.sel(marker="LShoulder").values) < 10.0


@pytest.mark.parametrize(
    ("seed", "duration", "rate", "noise", "gaps"),
    [
        (2, 30.0, 120.0, 1.5, 5.0),  # the upper arm {LSHO, LUPA, LELB} has a frame
        (13, 45.0, 60.0, 2.0, 10.0),  # 2 mm noise at 60 Hz: the shoulder turns 21 degrees
        # the left shoulder and elbow were 276 and 245 mm off before the coupled refits and
        # the pair search within max_reach (a still left arm kept its distance to a leg)
        (22, 45.0, 120.0, 1.5, 5.0),
    ],
)
def test_every_joint_of_a_hard_dancer_is_within_25_mm(seed, duration, rate, noise, gaps):
    rec = kinelab.synthetic_dancer(
        duration=duration,
        rate=rate,
        noise=noise,
        gaps=gaps,
        distractors=("head_nod", "left_reach"),
        seed=seed,
    )
    body = infer_body(rec.positions)
    joints = inferred_joint_centres(rec.positions, body)
    truth = rec.joint_centres.position
    targets = {m: truth.sel(marker=m).values for m in ("RShoulder", "RElbow", "LShoulder")}
    targets["LElbow"] = truth.sel(marker="LElbow").values
    targets["pivot"] = truth.sel(marker="Thorax").values + np.array([0.0, -15.0, 160.0])
    errors = {}
    for j in body.joints:  # each fitted joint against the true centre nearest it
        found = {k: _error_mm(joints, j["name"], v) for k, v in targets.items()}
        nearest = min(found, key=found.__getitem__)
        errors[nearest] = found[nearest]
    # measured seed 2: 9.7, 2.4, 17.2, 6.1, 5.0 mm (the left shoulder was 51 mm, the
    # left elbow 69 mm); seed 13: 5.9, 3.1, 3.6, 11.6, 5.7 mm (49, 16 mm); seed 22: 3.4,
    # 2.3, 4.9, 6.6, 5.0 mm
    assert set(errors) == set(targets), errors
    assert max(errors.values()) < 25.0, errors
    assert all(j["determined"] for j in body.joints)


def test_each_joint_records_its_estimate_and_quality(dancer, inferred):
    body, joints = inferred
    lines = list(joints.attrs["joint_quality"])
    assert len(lines) == len(body.joints)
    by_name = {j["name"]: j for j in body.joints}
    head = by_name[_joint_carrying(body, "RFHD")]
    # the nod is a hinge: its axis is free, placed by the prior (20 mm standard deviation)
    assert head["estimate"] == "fitted, axis from prior"
    assert head["axis_uncertainty"] == pytest.approx(0.02)
    assert 25.0 < head["rotation"] < 50.0  # nods of 15-30 degrees, measured 36
    shoulder = by_name[_joint_carrying(body, "RUPA")]
    assert shoulder["estimate"] == "fitted" and shoulder["rotation"] > 50.0  # measured 73
    assert shoulder["uncertainty"] < 0.002  # a ball joint fixed by the data, measured 0.4 mm
    line = next(x for x in lines if x.startswith(shoulder["name"] + ":"))
    assert "carried by RSHO" in line and "POORLY" not in line and "halves" in line
    # the centres fitted on the trial's two halves agree for every joint the data fix
    # (measured 0-2 mm; reported, not used to decide)
    assert all(j["split"] < 0.005 for j in body.joints), [j["split"] for j in body.joints]


def test_a_joint_that_hardly_turns_is_flagged_and_warned(dancer):
    # with a 90-degree threshold the head's nods (36 degrees) do not determine its pivot
    body = infer_body(dancer.positions, min_rotation=90.0)
    head = next(j for j in body.joints if "RFHD" in body.segments[j["child"]])
    assert not head["determined"]
    with pytest.warns(kinelab.KinelabWarning, match="poorly determined.*" + head["name"]):
        joints = inferred_joint_centres(dancer.positions, body)
    assert any(x.endswith("POORLY DETERMINED") for x in joints.attrs["joint_quality"])


def test_info_describes_the_inferred_body_when_no_rule_fits(tmp_path, capsys):
    from kinelab.cli import main

    rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    ds = rec.positions.assign_coords(
        marker=[f"m{i:02d}" for i in range(rec.positions.sizes["marker"])]
    )
    path = kinelab.save(ds, tmp_path / "unnamed.nc")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    block = out[out.index("inferred body") :].splitlines()
    assert "3 joints" in block[0]
    assert len(block) >= 4 and all("rotation" in line for line in block[1:4]), block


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


def _two_free_bodies(rate=100.0, seconds=20.0):
    """Two rigid bodies of 4 markers, 1 m apart, turning and moving independently."""
    t = np.arange(int(rate * seconds)) / rate
    shape = np.array([[0, 0, 0], [80, 0, 0], [0, 60, 0], [0, 0, 70]], float)
    bodies = []
    for k, (f, phase) in enumerate([(0.3, 0.0), (0.17, 1.3)]):
        angle = 0.8 * np.sin(2 * np.pi * f * t + phase)
        c, s = np.cos(angle), np.sin(angle)
        rot = np.zeros((len(t), 3, 3))
        rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1
        move = np.stack([1000.0 * k + 200 * np.sin(t * (0.5 + k)), 100 * np.cos(t), 0 * t], 1)
        bodies.append(np.einsum("tij,mj->tmi", rot, shape) + move[:, None, :])
    data = np.concatenate(bodies, axis=1) + np.random.default_rng(1).normal(0, 0.5, (len(t), 8, 3))
    return make_positions(data, [f"m{i}" for i in range(8)], rate)


def test_no_body_when_no_two_segments_share_a_joint(tmp_path):
    ds = _two_free_bodies()
    with pytest.raises(KinelabError, match="no two segments move about a common joint"):
        infer_body(ds)
    from kinelab.cli import main

    path = kinelab.save(ds, tmp_path / "free.nc")
    assert main(["segment", str(path), "--joints", "inferred", "--out", str(tmp_path / "o")]) == 2


def test_a_real_serve_too_deformable_for_rigid_segments_fails_in_one_line(tmp_path, capsys):
    # Plug-in Gait on a tennis serve (50 Hz, 22 s): skin movement moves trunk marker pairs by
    # 18-45 mm and the elbow marker by 54 mm against the wrist's, beyond the 12 mm tolerance
    from kinelab.cli import main
    from tests.conftest import shared_file

    path = shared_file("kineticstoolkit/kinematics_tennis_serve.c3d")
    out = tmp_path / "serve"
    assert main(["segment", str(path), "--joints", "inferred", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "kinematics_tennis_serve.c3d" in err[0], err
    assert "no body can be inferred" in err[0]
    # the line says why: measured 16 mm (median; 2-47 mm) against the 12 mm tolerance
    found = re.search(r"second steadiest partner changes its distance by (\d+) mm", err[0])
    assert found and int(found.group(1)) > 12 and "slide on the skin" in err[0], err[0]


def _arm_in_frame(carrier_offset, seconds=30.0, rate=100.0, noise=0.0005):
    """Frames (runs of 3) of two points of an upper arm turning about a moving shoulder, m.

    The shoulder moves 20 mm (a girdle); the carrier is ``carrier_offset`` from it, fixed
    in the frame (a shoulder marker), the other point turns about the shoulder 200 mm away.
    """
    from kinelab.joint_centres.functional import _fit_frames

    t = (np.arange(int(rate * seconds)) / rate)[_fit_frames(int(rate * seconds))]
    flex, abd = 0.6 * np.sin(2 * np.pi * 0.2 * t), 0.4 * np.sin(2 * np.pi * 0.13 * t + 1.0)
    shoulder = np.stack([0.02 * np.sin(2 * np.pi * 0.2 * t), 0 * t, 0.01 * np.cos(t)], axis=1)
    arm = np.stack([np.sin(abd), np.sin(flex) * np.cos(abd), -np.cos(flex) * np.cos(abd)], 1)
    carrier = shoulder + np.asarray(carrier_offset)
    other = shoulder + 0.2 * arm
    x = np.stack([carrier, other], axis=1)
    return x + np.random.default_rng(0).normal(0, noise, x.shape), shoulder


def test_a_carried_refit_finds_a_shoulder_that_moves_with_its_marker():
    from kinelab.joint_centres.functional import _inner_carried_fit

    x, shoulder = _arm_in_frame([0.0, 0.0, 0.045])  # the marker 45 mm above the centre
    fit = _inner_carried_fit(x, 0.02)
    assert fit is not None and fit["carrier"] == 0
    found = fit["centre"] + x[:, 0] - fit["carrier_mean"]
    assert np.median(np.linalg.norm(found - shoulder, axis=1)) < 0.005


def test_a_rigid_segment_gives_no_carried_centre_at_its_own_marker():
    from kinelab.joint_centres.functional import _inner_carried_fit

    # both points on the arm (an upper-arm marker and an elbow marker): each lies on a
    # sphere about the other, a trivial centre at the carrier, which must not be taken
    x, shoulder = _arm_in_frame([0.0, 0.0, 0.0])
    x[:, 0] = shoulder + 0.5 * (x[:, 1] - shoulder)  # halfway along the arm
    assert _inner_carried_fit(x, 0.02) is None


def test_a_stick_held_in_the_hand_is_left_out_of_the_inferred_body(dancer, inferred):
    from kinelab.joint_centres.props import NonBodyWarning

    _, plain = inferred
    ds = dancer.positions
    fin, elb = (ds.position.sel(marker=m).values for m in ("RFIN", "RELB"))
    stick = np.stack([fin + 0.5 * (fin - elb), fin + 1.5 * (fin - elb)], axis=1)
    held = make_positions(
        np.concatenate([ds.position.values, stick], axis=1),
        [*map(str, ds.marker.values), "Stick1", "Stick2"],
        float(ds.attrs["rate"]),
        units=str(ds.attrs["units"]),
        source="dance_with_stick.c3d",
    )
    # by motion alone the stick is rigid with the forearm and its tip the hand's end point
    alone = infer_body(held)
    assert {"Stick1", "Stick2"} <= _segment_of(alone, "RFIN")
    assert "Stick2" in {name for name, _, _ in alone.ends}
    with pytest.warns(NonBodyWarning, match=r"Stick1 \(label 'stick'\), Stick2"):
        joints = kinelab.joint_centres(held, model="inferred")
    assert list(joints.attrs["excluded_markers"]) == [
        "Stick1=label 'stick'",
        "Stick2=label 'stick'",
    ]
    # left out first, so the body is the dancer's own
    assert list(joints.marker.values) == list(plain.marker.values)
    np.testing.assert_array_equal(joints.position.values, plain.position.values)


def test_a_carried_box_is_not_part_of_the_inferred_body(capsys):
    # ezc3d's Vicon.c3d: a box (labels boite:...) handled by the subject; by motion alone
    # one joint was "carried by LARMl" between the forearm and the box
    from kinelab.cli import main
    from tests.conftest import shared_file

    path = shared_file("ezc3d-testFiles/Vicon.c3d")
    ds = kinelab.load(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        joints = kinelab.joint_centres(ds, model="inferred")
    assert any("8 marker(s) are not the body" in str(w.message) for w in caught)
    assert not [m for m in joints.marker.values if "boite" in str(m)]
    assert all("boite" not in str(e) for e in joints.attrs["joint_markers"])
    assert len(joints.attrs["excluded_markers"]) == 8
    assert main(["info", str(path)]) == 0  # a rule fits: info shows no inferred body
    assert "inferred body" not in capsys.readouterr().out


def test_halves_that_disagree_beyond_their_noise_are_measured_in_standard_errors():
    from kinelab.joint_centres.functional import _split_half

    x, shoulder = _arm_in_frame([0.0, 0.0, 0.045])
    arm = x[:, 1:] - shoulder[:, None]  # a point turning 200 mm about a fixed centre
    distance, z = _split_half(arm, 0.02, None)
    assert distance < 0.002 and z < 3.0, (distance, z)  # one centre: within the noise
    moved = arm.copy()
    half = 3 * (len(arm) // 6)
    moved[half:] += [0.0, 0.0, 0.02]  # the centre 20 mm higher in the second half
    distance, z = _split_half(moved, 0.02, None)
    assert distance == pytest.approx(0.02, abs=0.003) and z > 6.0, (distance, z)
    # a direction the prior placed is left out of the distance
    distance, _ = _split_half(moved, 0.02, np.array([0.0, 0.0, 1.0]))
    assert distance < 0.003


def test_a_real_body_whose_halves_disagree_is_flagged(capsys):
    # UE-ADL's forward reach 2 (cluster markers): its four inferred joints pass the rotation
    # and residual checks, but the centres of the trial's two halves lie 13-133 mm (7.9-30
    # standard errors) apart, and none of the 6 rule-based joints is within 25 mm of them
    from kinelab.joint_centres.props import drop_props
    from tests.conftest import shared_file

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)  # its 10 empty columns
        ds = kinelab.load(shared_file("UE_ADLdatabase/ADL001FR2.csv"))
    body_markers, props = drop_props(ds)
    assert set(props) == {"LFB", "LTHUM"}  # static
    body = infer_body(body_markers)
    assert len(body.joints) == 4
    assert all(j["rotation"] >= 20.0 and j["quality"] < 0.05 for j in body.joints)
    assert all(j["split_z"] > 6.0 and not j["determined"] for j in body.joints)
    # the synthetic dancers' joints, all within 18 mm of the truth, stay below 6 (measured
    # at most 4.7 on the 12 default and held-out dancers, 2.8 on the 6 unseen ones)

"""Joint centres: Plug-in Gait rules, marker-mean mappings, the "markers" model."""

from __future__ import annotations

import importlib
import json
import sys
import warnings
from importlib import resources

import numpy as np
import pytest
import xarray as xr

import kinelab
from kinelab.errors import (
    FileReadError,
    KinelabError,
    KinelabWarning,
    MissingMarkersError,
    ValidationError,
)
from kinelab.joint_centres import (
    PIG_EDGES,
    PIG_MEASUREMENTS,
    _chord,
    joint_centres,
    joint_models,
    skeleton,
)
from kinelab.model.positions import make_positions, to_units
from tests.conftest import shared_file

PIG_JOINTS = [
    "Head",
    "Neck",
    "Thorax",
    "Pelvis",
    "RShoulder",
    "RElbow",
    "RWrist",
    "RHand",
    "LShoulder",
    "LElbow",
    "LWrist",
    "LHand",
    "RHip",
    "RKnee",
    "RAnkle",
    "RToe",
    "LHip",
    "LKnee",
    "LAnkle",
    "LToe",
]


def _pos(ds: xr.Dataset, name: str) -> np.ndarray:
    return ds["position"].sel(marker=name).values


def _length(ds: xr.Dataset, a: str, b: str) -> np.ndarray:
    return np.linalg.norm(_pos(ds, a) - _pos(ds, b), axis=-1)


def _drop(ds: xr.Dataset, *labels: str) -> xr.Dataset:
    keep = [m for m in ds["marker"].values if m not in labels]
    return ds.sel(marker=keep)


@pytest.fixture(scope="module")
def tennis() -> xr.Dataset:
    return kinelab.load(shared_file("kineticstoolkit/kinematics_tennis_serve.c3d"))


@pytest.fixture(scope="module")
def tennis_joints(tennis: xr.Dataset) -> xr.Dataset:
    return joint_centres(tennis)


@pytest.fixture(scope="module")
def dance() -> xr.Dataset:
    return kinelab.load(shared_file("mocaptoolbox/mcdemodata.mat"), name="dance1")


@pytest.fixture(scope="module")
def vmci() -> xr.Dataset:
    with pytest.warns(KinelabWarning, match="NO_OF_FRAMES"):
        return kinelab.load(shared_file("vMCI_segmentation/subject1_run1.tsv"))


# --------------------------------------------------------------------------------------
# The chord function and the Harrington hip regression, on exact geometry
# --------------------------------------------------------------------------------------


def test_chord_function_matches_published_example_and_its_definition():
    thi = np.array([[468.14, 325.09, 673.12]])
    hjc = np.array([[355.90, 365.38, 940.69]])
    kne = np.array([[452.35, 329.06, 524.77]])
    kjc = _chord(thi, hjc, kne, 59.5)
    # Worked example of pyCGM's findJointC (its docstring): [396.25, 347.92, 518.63].
    np.testing.assert_allclose(kjc[0], [396.25, 347.92, 518.63], atol=0.01)
    assert np.linalg.norm(kjc - kne) == pytest.approx(59.5)  # at delta from the marker
    assert np.dot((hjc - kjc)[0], (kne - kjc)[0]) == pytest.approx(0.0, abs=1e-9)  # right angle
    normal = np.cross(thi - kne, hjc - kne)[0]
    assert np.dot(kjc[0] - kne[0], normal) == pytest.approx(0.0, abs=1e-9)  # in the plane
    # on the side of the HJC-KNE line opposite the thigh marker
    axis = (hjc - kne)[0] / np.linalg.norm(hjc - kne)
    side_thi = (thi - kne)[0] - np.dot((thi - kne)[0], axis) * axis
    side_kjc = (kjc - kne)[0] - np.dot((kjc - kne)[0], axis) * axis
    assert np.dot(side_thi, side_kjc) < 0


def test_harrington_hips_on_a_level_pelvis():
    # Pelvis facing +x, left +y, up +z; PW = 250 mm, PD = 150 mm.
    markers = {
        "LASI": [0.0, 125.0, 1000.0],
        "RASI": [0.0, -125.0, 1000.0],
        "LPSI": [-150.0, 40.0, 1000.0],
        "RPSI": [-150.0, -40.0, 1000.0],
    }
    ds = make_positions(np.array([list(markers.values())] * 3), list(markers), 100.0)
    with pytest.warns(KinelabWarning, match="skipped"):
        joints = joint_centres(ds, model="plug-in-gait")
    assert list(joints["marker"].values) == ["Pelvis", "RHip", "LHip"]
    x, y, z = -0.24 * 150 - 9.9, -0.30 * 250 - 10.9, 0.33 * 250 + 7.3
    np.testing.assert_allclose(_pos(joints, "RHip")[0], [x, -z, 1000.0 + y])
    np.testing.assert_allclose(_pos(joints, "LHip")[0], [x, z, 1000.0 + y])
    np.testing.assert_allclose(_pos(joints, "Pelvis")[0], [x, 0.0, 1000.0 + y])
    # SACR instead of the two PSIS markers gives the same pelvis frame and depth
    sacr = dict(markers, SACR=[-150.0, 0.0, 1000.0])
    del sacr["LPSI"], sacr["RPSI"]
    ds2 = make_positions(np.array([list(sacr.values())] * 3), list(sacr), 100.0)
    with pytest.warns(KinelabWarning, match="skipped"):
        joints2 = joint_centres(ds2, model="plug-in-gait")
    np.testing.assert_allclose(joints2["position"].values, joints["position"].values)


# --------------------------------------------------------------------------------------
# Plug-in Gait on the real tennis serve
# --------------------------------------------------------------------------------------


def test_tennis_serve_gives_every_pig_joint_with_plausible_constant_segments(tennis_joints):
    joints = tennis_joints
    assert joints.attrs["joint_model"] == "plug-in-gait"
    assert joints.attrs["kind"] == "joints"
    assert joints.attrs["units"] == "m"
    assert list(joints["marker"].values) == PIG_JOINTS
    assert not np.isnan(joints["position"].values).any()  # no gaps in this file
    assert set(skeleton(joints).edges) == set(PIG_EDGES)
    for side in "RL":
        upper = _length(joints, f"{side}Shoulder", f"{side}Elbow")
        forearm = _length(joints, f"{side}Elbow", f"{side}Wrist")
        thigh = _length(joints, f"{side}Hip", f"{side}Knee")
        shank = _length(joints, f"{side}Knee", f"{side}Ankle")
        hand = _length(joints, f"{side}Wrist", f"{side}Hand")
        # measured: upper arm 0.258/0.252 m, std 1.07/1.04 cm (robust std 0.90/1.0 cm);
        # two-frame marker glitches and the acromion marker's skin motion dominate.
        assert 0.22 < np.median(upper) < 0.34
        assert upper.std() < 0.012
        robust = 1.4826 * np.median(np.abs(upper - np.median(upper)))
        assert robust < 0.0105
        # forearm 0.264/0.261 m, std 1.09/1.14 cm: it shortens by 3-13 cm in the 5 serves'
        # deepest elbow flexion because the raw ELB-to-wrist-marker distance does too.
        assert 0.22 < np.median(forearm) < 0.32 and forearm.std() < 0.013
        assert 0.33 < np.median(thigh) < 0.50 and thigh.std() < 0.015
        assert 0.33 < np.median(shank) < 0.50 and shank.std() < 0.01
        assert 0.05 < np.median(hand) < 0.15
    hip_width = _length(joints, "RHip", "LHip")
    assert 0.12 < hip_width[0] < 0.22 and np.ptp(hip_width) < 1e-9  # rigid by construction
    z = {j: _pos(joints, j)[:, 2] for j in ("Head", "Neck", "Thorax", "Pelvis", "RKnee")}
    assert (z["Head"] > z["Neck"]).all() and (z["Neck"] > z["Thorax"]).all()
    assert (z["Thorax"] > z["Pelvis"]).all() and (z["Pelvis"] > z["RKnee"]).all()


def test_pig_offsets_equal_the_measurements(tennis, tennis_joints):
    r = PIG_MEASUREMENTS["marker_diameter"] / 2
    for side in "RL":
        wri = (_pos(tennis, f"{side}WRA") + _pos(tennis, f"{side}WRB")) / 2
        expected = {
            "Shoulder": (f"{side}SHO", PIG_MEASUREMENTS["shoulder_offset"] + r),
            "Elbow": (f"{side}ELB", PIG_MEASUREMENTS["elbow_width"] / 2 + r),
            "Hand": (f"{side}FIN", PIG_MEASUREMENTS["hand_thickness"] / 2 + r),
            "Knee": (f"{side}KNE", PIG_MEASUREMENTS["knee_width"] / 2 + r),
            "Ankle": (f"{side}ANK", PIG_MEASUREMENTS["ankle_width"] / 2 + r),
        }
        for joint, (marker, mm) in expected.items():
            distance = _length_to(tennis_joints, f"{side}{joint}", _pos(tennis, marker))
            np.testing.assert_allclose(distance, mm / 1000, rtol=1e-9)
        np.testing.assert_array_equal(_pos(tennis_joints, f"{side}Wrist"), wri)
    # medial: in the rest pose of the first 0.5 s, the elbow and knee centres lie towards
    # the body's midline from the ELB and KNE markers (left = LASI - RASI)
    rest = slice(0, 25)
    left = _pos(tennis, "LASI")[rest] - _pos(tennis, "RASI")[rest]
    left /= np.linalg.norm(left, axis=1, keepdims=True)
    for side, sign in (("R", 1.0), ("L", -1.0)):
        # measured: elbow 28/24 mm of 42 (the humerus is internally rotated at rest),
        # knee 52/56 mm of 57, ankle 37/41 mm of 42
        for joint, marker, mm, share in (
            ("Elbow", "ELB", 42.0, 0.5),
            ("Knee", "KNE", 57.0, 0.85),
            ("Ankle", "ANK", 42.0, 0.85),
        ):
            offset = (
                _pos(tennis_joints, f"{side}{joint}")[rest] - _pos(tennis, f"{side}{marker}")[rest]
            )
            medial = sign * np.sum(offset * left, axis=1)
            assert (medial > share * mm / 1000).all(), (side, joint, medial.min())


def _length_to(ds: xr.Dataset, joint: str, point: np.ndarray) -> np.ndarray:
    return np.linalg.norm(_pos(ds, joint) - point, axis=-1)


def test_measurements_move_the_centres(tennis):
    wider = joint_centres(tennis, model="plug-in-gait", measurements={"knee_width": 120.0})
    distance = _length_to(wider, "RKnee", _pos(tennis, "RKNE"))
    np.testing.assert_allclose(distance, (60.0 + 7.0) / 1000)
    assert "knee_width=120 mm" in wider.attrs["joint_measurements"]
    with pytest.raises(KinelabError, match="unknown Plug-in Gait measurement"):
        joint_centres(tennis, model="plug-in-gait", measurements={"knee_wdth": 1.0})
    with pytest.raises(KinelabError, match="only used by the 'plug-in-gait'"):
        joint_centres(tennis, model="markers", measurements={"knee_width": 1.0})


def test_upper_arm_marker_steadies_the_elbow(tennis, tennis_joints):
    without = joint_centres(_drop(tennis, "RUPA", "LUPA"))  # optional: no warning
    assert "RUPA" in tennis_joints.attrs["joint_markers"][5]
    for side in "RL":
        with_upa = _length(tennis_joints, f"{side}Elbow", f"{side}Wrist").std()
        per_frame = _length(without, f"{side}Elbow", f"{side}Wrist").std()
        # measured: 1.09 vs 1.79 cm (R), 1.14 vs 1.57 cm (L)
        assert with_upa < 0.8 * per_frame
        np.testing.assert_array_equal(
            _pos(without, f"{side}Wrist"), _pos(tennis_joints, f"{side}Wrist")
        )


def test_pig_in_millimetres_equals_pig_in_metres(tennis, tennis_joints):
    in_mm = joint_centres(to_units(tennis, "mm"))
    assert in_mm.attrs["units"] == "mm"
    np.testing.assert_allclose(
        in_mm["position"].values, tennis_joints["position"].values * 1000, rtol=0, atol=1e-9
    )


def test_nan_markers_give_nan_joints_only_in_those_frames(tennis_joints):
    gappy = kinelab.load(shared_file("kineticstoolkit/kinematics_tennis_serve_nan.c3d"))
    joints = joint_centres(gappy)
    rsho_gap = np.isnan(_pos(gappy, "RSHO")).any(axis=1)
    assert 0 < rsho_gap.sum() < len(rsho_gap)
    for joint in ("RShoulder", "RElbow"):  # depend on RSHO
        np.testing.assert_array_equal(np.isnan(_pos(joints, joint)).any(axis=1), rsho_gap)
    untouched = [j for j in PIG_JOINTS if j not in ("RShoulder", "RElbow")]
    full = tennis_joints.sel(marker=untouched)
    np.testing.assert_allclose(
        joints.sel(marker=untouched)["position"].values, full["position"].values, rtol=0, atol=1e-12
    )
    # the elbow axis is calibrated over the trial, so the gaps move it a little elsewhere
    ok = ~rsho_gap
    moved = _length_to(joints, "RElbow", _pos(tennis_joints, "RElbow"))[ok]
    assert moved.max() < 0.003  # measured 1.5 mm


def test_missing_marker_skips_its_joints_with_a_warning(tennis, tennis_joints):
    with pytest.warns(KinelabWarning, match=r"LKnee \(missing LKNE\).*LAnkle \(missing LKNE\)"):
        joints = joint_centres(_drop(tennis, "LKNE"))
    assert joints.attrs["joint_model"] == "plug-in-gait"  # auto still chooses PiG
    assert list(joints["marker"].values) == [j for j in PIG_JOINTS if j not in ("LKnee", "LAnkle")]
    edges = set(skeleton(joints).edges)
    assert ("LHip", "LKnee") not in edges and ("LAnkle", "LToe") not in edges
    assert ("LHip", "LToe") in edges  # the skipped joints are bridged
    same = list(joints["marker"].values)
    xr.testing.assert_equal(joints["position"], tennis_joints["position"].sel(marker=same))
    # a missing head marker skips the head only and names the marker
    with pytest.warns(KinelabWarning, match=r"Head \(missing RBHD\)"):
        no_head = joint_centres(_drop(tennis, "RBHD"), model="plug-in-gait")
    assert "Head" not in no_head["marker"].values and len(no_head["marker"]) == 19


def test_no_computable_joint_raises(vmci):
    with pytest.raises(MissingMarkersError, match="plug-in-gait"):
        joint_centres(vmci, model="plug-in-gait")
    with pytest.raises(MissingMarkersError, match="Shoulder"):
        joint_centres(vmci.sel(marker=["Thumb", "Index"]), model="vmci-arm")


def test_marker_order_does_not_matter(tennis, tennis_joints):
    rng = np.random.default_rng(7)
    shuffled = tennis.isel(marker=rng.permutation(tennis.sizes["marker"]))
    xr.testing.assert_identical(joint_centres(shuffled), tennis_joints)


def test_input_is_never_mutated(tennis, dance):
    for ds, model in ((tennis, "auto"), (dance, "auto"), (dance, "markers")):
        before = ds.copy(deep=True)
        joints = joint_centres(ds, model=model)
        joints["position"].values[:] = 0.0  # the output shares no memory with the input
        joints.attrs["kind"] = "changed"
        xr.testing.assert_identical(ds, before)


def test_time_coordinate_is_kept_when_sliced(tennis):
    part = tennis.isel(time=slice(100, 150))
    joints = joint_centres(part)
    np.testing.assert_array_equal(joints["time"].values, part["time"].values)
    assert joints["time"].values[0] == pytest.approx(2.0)


# --------------------------------------------------------------------------------------
# Plug-in Gait against the synthetic dancer's true joint centres
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def dancer():
    from kinelab.synthetic.dancer import synthetic_dancer

    return synthetic_dancer(
        duration=20.0, rate=50.0, seed=5, noise=0.5, gaps=10, distractors=("head_nod", "left_reach")
    )


def test_pig_rules_recover_the_synthetic_dancers_joint_centres(dancer):
    joints = joint_centres(dancer.positions)
    truth = dancer.joint_centres.sel(marker=PIG_JOINTS)
    assert joints.attrs["joint_model"] == "plug-in-gait"
    assert list(joints["marker"].values) == PIG_JOINTS
    assert set(skeleton(joints).edges) == set(skeleton(truth).edges)
    error = np.linalg.norm(joints["position"].values - truth["position"].values, axis=-1)
    mean = dict(zip(PIG_JOINTS, np.nanmean(error, axis=0), strict=True))
    worst = dict(zip(PIG_JOINTS, np.nanmax(error, axis=0), strict=True))
    # measured (mm, mean/max): rules that match the dancer's geometry recover it to the
    # 0.5 mm marker noise (Head 0.4/0.9, Pelvis 0.6/2.0, knees 1.2/4.5, ankles 1.3/4.7,
    # wrists 0.6/1.5, hands 0.8/2.2); the PiG shoulder chord sits ~1 cm medial of the
    # dancer's (8/15), which moves the elbows (R 6/14, L 12/18); TOE is 12 mm above the toe.
    exact = [j for j in PIG_JOINTS if not j.endswith(("Shoulder", "Elbow", "Toe"))]
    for joint in exact:
        assert mean[joint] < 2.0 and worst[joint] < 6.0, (joint, mean[joint], worst[joint])
    for joint in ("RShoulder", "LShoulder", "RElbow", "LElbow"):
        assert mean[joint] < 15.0 and worst[joint] < 25.0, (joint, mean[joint], worst[joint])
    for joint in ("RToe", "LToe"):
        assert 10.0 < mean[joint] < 14.0
    assert np.nanmax(error) < 30.0  # the goal: rough centres within ~1-3 cm


def test_dancer_gaps_give_nan_exactly_where_a_needed_marker_is_missing(dancer):
    markers = dancer.positions
    joints = joint_centres(markers)
    assert dancer.gaps.shape[0] == 10
    missing = np.isnan(markers["position"].values).any(axis=-1)  # (time, marker)
    labels = list(markers["marker"].values)

    def gap(*names: str) -> np.ndarray:
        return missing[:, [labels.index(m) for m in names]].any(axis=1)

    for entry in joints.attrs["joint_markers"]:
        joint, used = entry.split("=")
        needed = used.split("+")
        if joint.endswith("Elbow"):
            # the calibrated flexion axis needs SJC, ELB and UPA in the frame; without UPA
            # the frame falls back on the arm plane, which needs the wrist markers
            side = joint[0]
            core = [m for m in needed if m[1:] not in ("UPA", "WRA", "WRB")]
            expected = gap(*core) | (gap(f"{side}UPA") & gap(f"{side}WRA", f"{side}WRB"))
        else:
            expected = gap(*needed)
        got = np.isnan(_pos(joints, joint)).any(axis=-1)
        np.testing.assert_array_equal(got, expected, err_msg=joint)
    assert np.isnan(joints["position"].values).any()  # the gaps did reach some joints


# --------------------------------------------------------------------------------------
# Mapping models on the real marker sets
# --------------------------------------------------------------------------------------


def _mapping(name: str) -> dict:
    folder = resources.files("kinelab.joint_centres") / "models"
    text = (folder / f"{name}.json").read_text(encoding="utf-8")
    return json.loads(text)


@pytest.mark.parametrize(
    ("fixture", "name", "n_joints"),
    [("dance", "mocaptoolbox-28", 20), ("vmci", "vmci-arm", 4)],
)
def test_mapping_joint_is_exactly_the_mean_of_its_markers(request, fixture, name, n_joints):
    ds = request.getfixturevalue(fixture)
    joints = joint_centres(ds)  # auto recognises the marker set
    assert joints.attrs["joint_model"] == name
    spec = _mapping(name)
    assert list(joints["marker"].values) == list(spec["joints"]) and len(spec["joints"]) == n_joints
    for joint, markers in spec["joints"].items():
        expected = ds["position"].sel(marker=markers).values.mean(axis=1)
        np.testing.assert_array_equal(_pos(joints, joint), expected)
    edges = skeleton(joints).edges
    assert edges == tuple(tuple(e) for e in spec["edges"]) and len(edges) == n_joints - 1
    assert set(skeleton(joints).joints) == set(spec["joints"])  # one connected tree


def test_dance_mapping_gives_plausible_segments(dance):
    joints = joint_centres(dance, model="mocaptoolbox-28")
    for a, b, low, high in [
        ("RElbow", "RWrist", 200, 300),
        ("LElbow", "LWrist", 200, 300),
        ("RKnee", "RAnkle", 330, 450),
        ("RHip", "LHip", 150, 250),
    ]:
        length = _length(joints, a, b)
        assert low < np.median(length) < high and length.std() < 10  # mm
    head, pelvis = _pos(joints, "Head")[:, 2], _pos(joints, "Pelvis")[:, 2]
    assert (head > _pos(joints, "Neck")[:, 2]).all() and (head > pelvis).all()


def test_isb_mapping_on_prefixed_c3d_and_on_trc():
    vicon = kinelab.load(shared_file("ezc3d-testFiles/Vicon.c3d"))
    assert "Daphnee:EPICl" in vicon["marker"].values  # two subjects: prefixes kept
    with pytest.warns(KinelabWarning, match="NumFrames"):
        trc = kinelab.load(shared_file("pyomeca/markers.trc"))
    for ds, prefix in ((vicon, "Daphnee:"), (trc, "")):
        joints = joint_centres(ds)
        assert joints.attrs["joint_model"] == "isb-upper-limb"
        assert list(joints["marker"].values) == list(_mapping("isb-upper-limb")["joints"])
        epicondyles = ds["position"].sel(marker=[f"{prefix}EPICl", f"{prefix}EPICm"]).values
        np.testing.assert_array_equal(_pos(joints, "RElbow"), epicondyles.mean(axis=1))
        assert f"RElbow={prefix}EPICl+{prefix}EPICm" in joints.attrs["joint_markers"]
        forearm = np.nanmedian(_length(joints, "RElbow", "RWrist"))
        assert 220 < forearm < 320  # mm
    # the Vicon file's occlusions stay NaN, frame by frame
    styl = vicon["position"].sel(marker=["Daphnee:STYLr", "Daphnee:STYLu"]).values
    gap = np.isnan(styl).any(axis=(1, 2))
    np.testing.assert_array_equal(np.isnan(_pos(joint_centres(vicon), "RWrist")).any(axis=1), gap)


def test_dict_json_file_and_shipped_name_agree(dance, tmp_path):
    spec = _mapping("mocaptoolbox-28")
    path = tmp_path / "dance.json"
    path.write_text(json.dumps(spec), encoding="utf-8")
    by_name = joint_centres(dance, model="mocaptoolbox-28")
    xr.testing.assert_identical(joint_centres(dance, model=path), by_name)
    xr.testing.assert_identical(joint_centres(dance, model=str(path)), by_name)
    xr.testing.assert_identical(joint_centres(dance, model=spec), by_name)
    plain = joint_centres(dance, model=spec["joints"])  # bare {joint: [markers]}: no edges
    assert plain.attrs["joint_model"] == "custom" and plain.attrs["skeleton_edges"] == []
    xr.testing.assert_equal(plain["position"], by_name["position"])


def test_mapping_bridges_skipped_joints_and_warns(dance):
    model = {
        "name": "chain",
        "joints": {"A": ["Hip_FL"], "B": ["NoSuchMarker", "Knee_L"], "C": ["Ankle_L"]},
        "edges": [["A", "B"], ["B", "C"]],
    }
    with pytest.warns(KinelabWarning, match=r"chain: skipped 1 joint\(s\): B \(missing NoSuch"):
        joints = joint_centres(dance, model=model)
    assert list(joints["marker"].values) == ["A", "C"]
    assert skeleton(joints).edges == (("A", "C"),)


def test_bad_models_raise_one_line_errors(dance, tmp_path):
    with pytest.raises(ValidationError, match="joint 'Head': expected a non-empty list"):
        joint_centres(dance, model={"Head": []})
    with pytest.raises(ValidationError, match="unknown joint"):
        joint_centres(dance, model={"joints": {"A": ["Spine"]}, "edges": [["A", "Z"]]})
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(FileReadError, match="bad.json.*not valid JSON"):
        joint_centres(dance, model=bad)
    nameless = tmp_path / "nameless.json"
    nameless.write_text(json.dumps({"joints": {"A": ["Spine"]}}), encoding="utf-8")
    with pytest.raises(FileReadError, match="'name' must be a non-empty string"):
        joint_centres(dance, model=nameless)
    with pytest.raises(FileReadError, match="no such joint mapping file"):
        joint_centres(dance, model=tmp_path / "absent.json")
    with pytest.raises(KinelabError, match="unknown joint model 'plugingait'"):
        joint_centres(dance, model="plugingait")


# --------------------------------------------------------------------------------------
# The "markers" model, auto-selection, built-in names
# --------------------------------------------------------------------------------------


def test_markers_model_is_identity(dance):
    joints = joint_centres(dance, model="markers")
    xr.testing.assert_equal(joints["position"], dance["position"])
    assert joints.attrs["joint_model"] == "markers" and joints.attrs["kind"] == "joints"
    assert joints.attrs["skeleton_edges"] == []
    for key, value in dance.attrs.items():
        assert joints.attrs[key] == value
    again = joint_centres(joints)  # kind="joints" input: auto keeps it as it is
    xr.testing.assert_identical(again, joints)


def test_bvh_joints_pass_through_with_their_skeleton():
    bvh = kinelab.load(shared_file("bvh11/131_01.bvh"), units="cm")
    joints = joint_centres(bvh, model="markers")
    assert joints.attrs["joint_model"] == "markers"
    xr.testing.assert_equal(joints["position"], bvh["position"])
    edges = skeleton(joints).edges
    assert len(edges) == 30 and ("RightKnee", "RightAnkle") in edges
    assert edges == skeleton(bvh).edges  # read from the reader's parent/child lists


def test_auto_recognises_bvh_joint_names_and_keeps_their_positions():
    bvh = kinelab.load(shared_file("bvh11/131_01.bvh"), units="cm")
    joints = joint_centres(bvh)
    assert joints.attrs["joint_model"] == "bvh"
    taken = {"RElbow": "RightElbow", "LHand": "lhand", "Thorax": "Chest", "Pelvis": "Hips"}
    for joint, label in taken.items():
        np.testing.assert_array_equal(
            joints["position"].sel(marker=joint).values, bvh["position"].sel(marker=label).values
        )
    assert joints.sizes["marker"] == 20
    edges = skeleton(joints).edges
    assert ("RElbow", "RWrist") in edges and ("Pelvis", "RHip") in edges


def test_auto_falls_back_to_markers_with_a_warning():
    ds = kinelab.make_positions(np.zeros((3, 3, 3)), ["Marker_1", "Marker_2", "Marker_3"], 30.0)
    with pytest.warns(KinelabWarning, match="no joint model matches"):
        joints = joint_centres(ds)
    assert joints.attrs["joint_model"] == "markers"
    assert list(joints["marker"].values) == list(ds["marker"].values)


def test_joint_models_lists_the_shipped_mappings():
    names = joint_models()
    assert names[:2] == ["markers", "plug-in-gait"]
    assert {"mocaptoolbox-28", "vmci-arm", "isb-upper-limb"} <= set(names)
    for name in names[2:]:
        assert _mapping(name)["name"] == name  # file name = model name


def test_joints_survive_a_netcdf_round_trip(tennis_joints, tmp_path):
    path = kinelab.save(tennis_joints.isel(time=slice(0, 5)), tmp_path / "joints.nc")
    back = kinelab.load(path)
    assert skeleton(back) == skeleton(tennis_joints)
    assert back.attrs["joint_model"] == "plug-in-gait"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = joint_centres(back)  # kind="joints": passes through, provenance kept
    xr.testing.assert_identical(again, back)


# --------------------------------------------------------------------------------------
# Blocks of frames and dask-backed input
# --------------------------------------------------------------------------------------

_MAPPING = {"Head": ["LFHD", "RFHD", "LBHD", "RBHD"], "RArm": ["RSHO", "RELB", "RELB", "RWRA"]}


@pytest.mark.parametrize(
    ("model", "drop"),
    [("plug-in-gait", []), ("plug-in-gait", ["LUPA"]), ("markers", []), (_MAPPING, [])],
    ids=["pig", "pig-without-LUPA", "markers", "mapping"],
)
def test_blocks_of_frames_give_exactly_the_joints_of_one_block(dancer, model, drop, monkeypatch):
    module = importlib.import_module("kinelab.joint_centres")
    markers = dancer.positions.drop_sel(marker=drop)  # 1000 frames, 10 gaps
    assert markers.sizes["time"] <= module._BLOCK_FRAMES
    whole = joint_centres(markers, model=model)  # one block
    assert np.isfinite(whole["position"].values).mean() > 0.9
    # 16 blocks, the last one partial: the trial constants (pelvis size, elbow axes) are
    # still measured over the whole trial, so every value is the same to the last bit
    monkeypatch.setattr(module, "_BLOCK_FRAMES", 64)
    xr.testing.assert_identical(joint_centres(markers, model=model), whole)


def test_dask_input_is_read_by_time_chunk_and_inf_raises_the_in_memory_error(dancer):
    pytest.importorskip("dask")
    markers = dancer.positions
    lazy = markers.chunk({"time": 300, "marker": 7})
    joints = joint_centres(lazy)
    assert isinstance(joints["position"].data, np.ndarray)
    xr.testing.assert_identical(joints, joint_centres(markers))
    xr.testing.assert_identical(
        joint_centres(lazy, model="markers"), joint_centres(markers, model="markers")
    )

    bad = markers.copy(deep=True)
    bad["position"].values[650, 3, 0] = -np.inf  # in the third time chunk
    with pytest.raises(ValidationError, match="±inf") as in_memory:
        joint_centres(bad)
    with pytest.raises(ValidationError) as lazily:
        joint_centres(bad.chunk({"time": 300}))
    assert str(lazily.value) == str(in_memory.value)


def test_elbow_frames_kept_from_the_calibration_equal_those_computed_again(dancer, monkeypatch):
    # short recordings: the joints pass reads the elbow frames the calibration met rather
    # than computing them again; the joints must be the same, bit for bit (with gaps, UPA)
    module = importlib.import_module("kinelab.joint_centres")
    callers: list[str] = []
    real = module._elbow_frame

    def counted(*args):
        callers.append(sys._getframe(1).f_code.co_name)  # calibrate or joints
        return real(*args)

    monkeypatch.setattr(module, "_elbow_frame", counted)
    ds = dancer.positions
    kept = joint_centres(ds)
    assert "calibrate" in callers and "joints" not in callers  # the kept path was taken
    callers.clear()
    monkeypatch.setattr(module, "_KEPT_ELBOW_VALUES", 0)
    computed = joint_centres(ds)
    assert "joints" in callers
    xr.testing.assert_identical(kept, computed)
    assert kept["position"].values.tobytes() == computed["position"].values.tobytes()

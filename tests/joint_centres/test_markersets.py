"""Marker-set recognition: file -> model -> joints, on generated files of each set and on the
shared recordings."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kinelab
from kinelab.cli import main
from kinelab.joint_centres.markersets import aliases, describe_recognition, recognise
from tests.conftest import shared_file
from tests.joint_centres import markerset_files as mf

PIG_JOINTS = [
    "Head", "Neck", "Thorax", "Pelvis", "RShoulder", "RElbow", "RWrist", "RHand",
    "LShoulder", "LElbow", "LWrist", "LHand", "RHip", "RKnee", "RAnkle", "RToe",
    "LHip", "LKnee", "LAnkle", "LToe",
]  # fmt: skip
ARMS = ["RShoulder", "RElbow", "RWrist", "RHand", "LShoulder", "LElbow", "LWrist", "LHand"]
LEGS = ["RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle"]


@pytest.fixture(scope="module")
def rec():
    return mf.dancer(seed=3)


# builder, suffix, expected model, expected joints, {joint: max mean error in mm}
CASES = {
    "cmu-41": (
        mf.cmu41, ".c3d", "cmu-41", PIG_JOINTS,
        {"Pelvis": 3, "RHip": 3, "RKnee": 3, "RAnkle": 3, "LKnee": 3, "RWrist": 3, "RHand": 3,
         "RElbow": 20, "RShoulder": 15},
    ),
    "mocaptoolbox-28": (mf.mocap_toolbox, ".c3d", "mocaptoolbox-28", PIG_JOINTS, {"RWrist": 3}),
    "mocaptoolbox-prefixed": (
        lambda r: mf.mocap_toolbox(r, prefix="S1_"), ".c3d", "mocaptoolbox", PIG_JOINTS,
        {"Pelvis": 3, "RHip": 3, "LHip": 3, "RWrist": 3, "Head": 3},
    ),
    "descriptive": (
        mf.descriptive, ".c3d", "descriptive", PIG_JOINTS,
        {"Pelvis": 3, "RHip": 3, "RKnee": 3, "RAnkle": 3, "RWrist": 3, "Head": 3},
    ),
    "descriptive-underscore": (
        lambda r: mf.descriptive(r, sep="_"), ".c3d", "descriptive", PIG_JOINTS, {"RKnee": 3},
    ),
    "isb-prefixed": (
        mf.isb, ".c3d", "isb-cast",
        [j for j in PIG_JOINTS if j != "Head"],
        {"RKnee": 2, "LKnee": 2, "RAnkle": 2, "LAnkle": 2, "RElbow": 2, "LElbow": 2,
         "RWrist": 2, "Pelvis": 3, "RHip": 3},
    ),
    "clusters": (
        mf.clusters, ".c3d", "clusters",
        ["Neck", "Thorax", "RShoulder", "RElbow", "RWrist", "RHand", "LShoulder", "LElbow",
         "LWrist", "LHand"],
        {"RElbow": 2, "RWrist": 2, "LElbow": 2, "LWrist": 2},
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(CASES))
def test_generated_file_model_joints(case, rec, tmp_path):
    build, suffix, model, joints, accuracy = CASES[case]
    path = kinelab.save(build(rec), tmp_path / f"{case}{suffix}")
    ds = kinelab.load(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", kinelab.KinelabWarning)  # no skipped joint, no fallback
        out = kinelab.joint_centres(ds)
    assert out.attrs["joint_model"] == model
    assert [str(m) for m in out["marker"].values] == joints
    for joint, tol in accuracy.items():
        error = np.linalg.norm(
            out["position"].sel(marker=joint).values
            - rec.joint_centres["position"].sel(marker=joint).values,
            axis=1,
        )
        assert np.nanmean(error) < tol, (joint, float(np.nanmean(error)))
    edges = kinelab.joint_skeleton(out).edges
    assert set(j for e in edges for j in e) == set(joints)  # one connected skeleton


SHARED = {
    # file: (model, joints that must be there)
    "kineticstoolkit/kinematics_tennis_serve.c3d": ("plug-in-gait", PIG_JOINTS),
    "mocaptoolbox/mcdemodata.mat": ("mocaptoolbox-28", PIG_JOINTS),  # dance1
    "bvh11/131_01.bvh": ("bvh", PIG_JOINTS),
    "ezc3d-testFiles/Vicon.c3d": ("isb-upper-limb", ["Pelvis", "RShoulder", "RElbow", "RHand"]),
    "vMCI_segmentation/subject1_run1.tsv": ("vmci-arm", ["Thorax", "RShoulder", "RHand"]),
    "UE_ADLdatabase/ADL001FR1.csv": ("clusters", ["Thorax", "RShoulder", "RHand", "LHand"]),
    "UE_ADLdatabase/ADL001_static.csv": (
        "clusters", ["RShoulder", "RElbow", "RWrist", "RHand", "LElbow", "LWrist"],
    ),
    "kineticstoolkit/kinematics_racing_propulsion.c3d": (
        "descriptive", ["Head", "Thorax", "RElbow", "RHand", "LElbow", "LHand"],
    ),
    "ezc3d-testFiles/FP_Type3.c3d": ("clusters", ["Pelvis", "RHip", "RKnee", "LAnkle"]),
    "kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d": (
        "isb-cast", ["Neck", "Thorax", "RShoulder", "RElbow", "LWrist"],
    ),
}  # fmt: skip


@pytest.mark.parametrize("relative", sorted(SHARED))
def test_shared_recording_model_joints(relative):
    model, joints = SHARED[relative]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        options = {"name": "dance1"} if relative.endswith(".mat") else {}
        ds = kinelab.load(shared_file(relative), **options)
        out = kinelab.joint_centres(ds)
    assert out.attrs["joint_model"] == model
    names = [str(m) for m in out["marker"].values]
    assert set(joints) <= set(names), sorted(set(joints) - set(names))
    assert np.isfinite(out["position"].values).any(axis=(0, 2)).all()  # no empty joint


def test_cmu_file_gets_the_plug_in_gait_rules(rec):
    cmu = kinelab.joint_centres(mf.cmu41(rec))
    pig = kinelab.joint_centres(rec.positions)
    np.testing.assert_allclose(cmu["position"].values, pig["position"].values, atol=1e-9)
    assert "RKnee=plug-in-gait" in list(cmu.attrs["joint_rules"])
    assert "LKnee=LFWT+RFWT+LBWT+RBWT+LTHI+LKNE" in list(cmu.attrs["joint_markers"])


@pytest.mark.parametrize(
    "labels, joint, expected",
    [
        (["LeftElbow", "LeftWrist", "LeftShoulder"], "LElbow", ["LeftElbow"]),
        (["l_elbow", "l_wrist", "l_shoulder"], "LElbow", ["l_elbow"]),
        (["R.Elbow", "R.Wrist", "R.Shoulder"], "RElbow", ["R.Elbow"]),
        (["Elbow_R", "Wrist_R", "Shoulder_R"], "RWrist", ["Wrist_R"]),
        (["ArmL1", "ArmL2", "LateralEpicondyleL", "GloveL1", "GloveL2", "Sternum"], "LHand",
         ["GloveL1", "GloveL2"]),
        (["Subj:RHLE", "Subj:RHME", "Subj:RAC", "Subj:RRSP", "Subj:RUSP"], "RElbow",
         ["Subj:RHLE", "Subj:RHME"]),
        (["ELD", "EMD", "ACD", "PSRD", "PSUD"], "RWrist", ["PSRD", "PSUD"]),
    ],
)  # fmt: skip
def test_label_forms(labels, joint, expected):
    assert recognise(labels).joints[joint] == expected


def test_bvh_names_lowercase_and_daz():
    daz = ["Hips", "Spine", "Spine1", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm",
           "LeftHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"]  # fmt: skip
    ds = kinelab.make_positions(np.zeros((2, len(daz), 3)), daz, 30.0, format="bvh")
    joints = recognise(ds).joints
    assert joints["LShoulder"] == ["LeftArm"] and joints["LWrist"] == ["LeftHand"]
    assert joints["Thorax"] == ["Spine1"] and joints["LHip"] == ["LeftUpLeg"]


def test_unknown_labels_fall_back_with_a_pointer_to_info():
    rec_ = recognise(["Marker_1", "Marker_2", "Box back"])
    assert rec_.model == "markers" and rec_.unknown == ("Marker_1", "Marker_2", "Box back")
    assert "no label names a body landmark" in rec_.reasons["recognised landmarks"]


def test_alias_table_is_data_and_consistent():
    table = aliases()
    canonical = set(table["landmarks"])
    for _joint, alternatives in table["joints"].items():
        for alt in alternatives:
            for token in alt:
                base = token.replace("{s}", "")
                if token.startswith("{s}"):
                    assert base in canonical and table["landmarks"][base]["sided"], token
                else:
                    assert base[1:] in canonical or base in canonical, token
    seen: dict[str, str] = {}
    for landmark, entry in table["landmarks"].items():  # one alias, one landmark
        for names in entry["names"].values():
            for name in names:
                key = ("S" if entry["sided"] else "C") + "".join(
                    c for c in name.lower() if c.isalnum()
                )
                assert seen.setdefault(key, landmark) == landmark, (name, landmark, seen[key])


def test_info_says_which_model_matched_and_why_not_others(rec, tmp_path, capsys):
    path = kinelab.save(mf.isb(rec), tmp_path / "isb.c3d")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "joint model: isb-cast (19 joints)" in out
    assert "RKnee" in out and "XR_FLE+XR_FME" in out
    assert "prefix stripped: 'X'" in out
    assert "plug-in-gait: missing marker(s)" in out


def test_describe_lists_unknown_and_empty_labels():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = kinelab.load(shared_file("kineticstoolkit/kinematics_racing_propulsion.c3d"))
    text = describe_recognition(ds)
    assert "WheelchairFront" in text.split("unknown labels):")[1]
    assert "Probe1" in text.split("empty (no sample, left out):")[1]


def test_readme_mapping_examples_work_as_written(tmp_path):
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    section = readme.split("## How `--joints auto` chooses the joint model")[1].split("\n## ")[0]
    blocks = re.findall(r"```json\n(.*?)```", section, re.S)
    assert len(blocks) == 2
    labels = ["RSHO", "RELB", "RMEP", "RFIN", "C7"]
    data = np.random.default_rng(0).normal(size=(20, len(labels), 3))
    ds = kinelab.make_positions(data, labels, 100.0, source="arm.c3d")
    kinelab.save(ds, tmp_path / "arm.c3d")
    for k, block in enumerate(blocks):
        path = tmp_path / f"mapping{k}.json"
        path.write_text(block)
        assert main(["segment", str(tmp_path / "arm.c3d"), "--out", str(tmp_path / f"o{k}"),
                     "--joints", str(path)]) == 0  # fmt: skip
        joints = kinelab.joint_centres(ds, model=path)
        assert list(joints["marker"].values) == ["RShoulder", "RElbow", "RHand"]
        np.testing.assert_allclose(
            joints["position"].sel(marker="RElbow").values, data[:, 1:3].mean(axis=1)
        )
    assert joints.attrs["joint_model"] == "my-arm"
    assert kinelab.joint_skeleton(joints).edges == (("RShoulder", "RElbow"), ("RElbow", "RHand"))


@pytest.mark.parametrize("build", [mf.cmu41, mf.isb, mf.clusters])
def test_dask_backed_recognised_set_equals_in_memory(build, rec):
    ds = build(rec)
    lazy = ds.chunk({"marker": 5})
    eager = kinelab.segment(ds)
    chunked = kinelab.segment(lazy)
    assert chunked.params == eager.params
    np.testing.assert_allclose(
        chunked.joints["position"].values, eager.joints["position"].values, atol=1e-9
    )
    pd.testing.assert_frame_equal(chunked.bells, eager.bells)


@pytest.mark.parametrize("name", ["ADL001FR1.csv", "ADL001FR2.csv"])
def test_one_clean_reach_gives_one_kept_attention_point(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)  # the empty anatomical markers
        seg = kinelab.segment(kinelab.load(shared_file(f"UE_ADLdatabase/{name}")))
    assert seg.params["joint_model"] == "clusters"
    assert seg.segments["joint"].tolist() == ["RHand"]


def test_recognition_is_computed_once_per_label_set_and_each_caller_owns_its_copy():
    labels = ["pR_FLE", "pR_FME", "pR_FAL", "pR_TAM", "pR_HLE", "pR_HME"]
    first = recognise(labels)
    first.joints["RKnee"].append("junk")  # a caller's edits stay its own
    first.reasons["x"] = "y"
    again = recognise(list(labels))
    assert again.joints["RKnee"] == ["pR_FLE", "pR_FME"] and "x" not in again.reasons
    assert again.model == first.model == "isb-cast"
    # the same labels in a dataset, with one label empty: recognised without it
    ds = kinelab.make_positions(np.ones((3, len(labels), 3)), labels, 100.0)
    ds["position"][:, 0, :] = np.nan
    empty = recognise(ds)
    assert empty.empty == ("pR_FLE",) and empty.joints["RKnee"] == ["pR_FME"]

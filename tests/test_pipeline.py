"""segment(): the whole pipeline on synthetic and real reaches, and the Segmentation object."""

from __future__ import annotations

import csv
import json
import warnings

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from kinelab.errors import KinelabError, KinelabWarning, OutputError
from kinelab.model.positions import make_positions
from kinelab.pipeline import CSV_COLUMNS, Segmentation, segment
from tests.conftest import shared_file

RATE = 100.0
ARM = ["RShoulder", "RElbow", "RWrist", "RHand"]
ARM_EDGES = ["RShoulder>RElbow", "RElbow>RWrist", "RWrist>RHand"]


def arm_reach(noise: float = 0.2, seed: int = 0, duration: float = 5.0) -> xr.Dataset:
    """Planar shoulder–elbow–wrist–hand reach out (1–2 s) and back (3–4 s), in mm.

    Minimum-jerk joint angles: shoulder flexion 0.2 → 1.2 rad, elbow 1.2 → 0.6 rad, upper
    arm 300 mm, forearm 260 mm, hand 80 mm beyond the wrist; the shoulder itself slides
    60 mm forward (trunk lean). The hand travels furthest, then wrist, elbow, shoulder.
    """
    t = np.arange(int(round(duration * RATE))) / RATE

    def ramp(t0: float, t1: float) -> np.ndarray:
        s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
        return 10 * s**3 - 15 * s**4 + 6 * s**5

    g = ramp(1.0, 2.0) - ramp(3.0, 4.0)
    zero = np.zeros_like(g)
    shoulder = np.stack([60.0 * g, zero, 1400.0 + zero], axis=1)
    upper = 0.2 + 1.0 * g
    fore = upper + 1.2 - 0.6 * g
    elbow = shoulder + 300.0 * np.stack([np.sin(upper), zero, -np.cos(upper)], axis=1)
    direction = np.stack([np.sin(fore), zero, -np.cos(fore)], axis=1)
    wrist = elbow + 260.0 * direction
    hand = wrist + 80.0 * direction
    xyz = np.stack([shoulder, elbow, wrist, hand], axis=1)
    xyz = xyz + np.random.default_rng(seed).normal(0.0, noise, xyz.shape)
    return make_positions(
        xyz,
        ARM,
        RATE,
        units="mm",
        source="synthetic-reach",
        attrs={"kind": "joints", "skeleton_edges": ARM_EDGES},
    )


@pytest.fixture(scope="module")
def reach() -> xr.Dataset:
    return arm_reach()


@pytest.fixture(scope="module")
def seg(reach) -> Segmentation:
    return segment(reach)


# ----------------------------------------------------------------------------- known answers
def test_reach_keeps_the_hand_bells_and_marks_the_arm_dependent(seg):
    bells = seg.bells
    assert set(bells["joint"]) == set(ARM)
    assert (bells.groupby("joint").size() == 2).all()  # out and back, on every joint
    kept = seg.segments
    assert list(kept["joint"]) == ["RHand", "RHand"]
    np.testing.assert_allclose(kept["start"], [1.0, 3.0], atol=0.1)
    np.testing.assert_allclose(kept["end"], [2.0, 4.0], atol=0.1)
    # each reach travels the hand's noise-free path length (bells trim the slow ends)
    hand = arm_reach(noise=0.0)["position"].sel(marker="RHand").values
    path = np.linalg.norm(np.diff(hand, axis=0), axis=1).sum() / 2 / 1000.0
    np.testing.assert_allclose(kept["distance"], path, rtol=0.03)
    others = bells[bells["joint"] != "RHand"]
    assert not others["kept"].any()
    assert (others["dependent_on"] == "RHand").all()  # paper: the strongest winner
    d = bells.groupby("joint")["distance"].mean()
    assert d["RHand"] > d["RWrist"] > d["RElbow"] > d["RShoulder"]


def test_chain_rule_on_the_reach_follows_the_chain(reach):
    out = segment(reach, rule="chain")
    dep = out.bells.groupby("joint")["dependent_on"].agg(set).to_dict()
    assert dep == {
        "RHand": {""},
        "RWrist": {"RHand"},
        "RElbow": {"RWrist"},
        "RShoulder": {"RElbow"},
    }
    assert out.params["rule_params"] == {"max_links": 1, "min_overlap": 0.5}
    assert out.skeleton.link_distance("RShoulder", "RHand") == 3


def test_none_rule_keeps_all_bells(reach):
    out = segment(reach, rule="none")
    assert len(out.segments) == len(out.bells) == 8


def test_a_user_rule_goes_through_segment(reach):
    def slowest_only(bells, speed, /, *, skeleton=None, below=0.1):
        kept = bells["peak_speed"] < below
        return pd.DataFrame({"kept": kept, "dependent_on": np.where(kept, "", "?")}, bells.index)

    out = segment(reach, rule=slowest_only, below=0.2)
    assert set(out.segments["joint"]) == {"RShoulder"}
    assert out.params["rule"] == "slowest_only"
    assert out.params["rule_params"] == {"below": 0.2}
    assert out.bells.attrs["rule"] == "slowest_only"


# ----------------------------------------------------------------------------- degenerate input
def test_an_all_nan_joint_has_no_bells_and_does_not_break_the_others():
    ds = arm_reach()
    pos = ds["position"].values.copy()
    pos[:, ARM.index("RWrist"), :] = np.nan
    ds2 = make_positions(pos, ARM, RATE, attrs={"kind": "joints", "skeleton_edges": ARM_EDGES})
    out = segment(ds2, rule="chain")
    assert "RWrist" not in set(out.bells["joint"])
    assert out.speed.sel(marker="RWrist").isnull().all()
    assert list(out.segments["joint"]) == ["RHand", "RHand"]


@pytest.mark.parametrize(
    "case",
    ["one frame", "constant", "all nan", "two frames"],
)
def test_no_movement_gives_no_bells_and_no_crash(case):
    n = {"one frame": 1, "two frames": 2}.get(case, 300)
    xyz = np.tile(np.array([100.0, 200.0, 1000.0]), (n, len(ARM), 1))
    xyz = xyz + np.arange(len(ARM))[None, :, None] * 50.0
    if case == "all nan":
        xyz[:] = np.nan
    ds = make_positions(xyz, ARM, RATE, attrs={"kind": "joints", "skeleton_edges": ARM_EDGES})
    for rule in ("paper", "chain"):
        out = segment(ds, rule=rule)
        assert len(out.bells) == 0 and len(out.segments) == 0
        assert list(out.bells.columns[-2:]) == ["kept", "dependent_on"]
        assert out.attention_at(0.0) == []
        assert not out.attention_mask().values.any()
        assert "0 found, 0 kept" in out.summary()


# ----------------------------------------------------------------------------- attention
def test_attention_at_names_the_moving_joint(seg):
    assert seg.attention_at(1.5) == ["RHand"]
    assert seg.attention_at(3.5) == ["RHand"]
    assert seg.attention_at(0.5) == []
    assert seg.attention_at(2.5) == []
    start = float(seg.segments["start"].iloc[0])
    assert seg.attention_at(start) == ["RHand"]  # bells include their ends
    with pytest.raises(KinelabError, match="attention_mask"):
        seg.attention_at(np.array([1.0, 2.0]))


def test_attention_mask_is_vectorised_and_agrees_with_attention_at(seg):
    mask = seg.attention_mask()
    assert mask.dims == ("time", "marker") and mask.dtype == bool
    assert list(mask["marker"].values) == ARM
    np.testing.assert_array_equal(mask["time"].values, seg.speed["time"].values)
    # brute force from the kept bells
    t = mask["time"].values
    expected = np.zeros(mask.shape, dtype=bool)
    for row in seg.segments.itertuples():
        expected[:, ARM.index(row.joint)] |= (t >= row.start) & (t <= row.end)
    np.testing.assert_array_equal(mask.values, expected)
    assert 0.35 < mask.sel(marker="RHand").mean() < 0.45  # ~2 s of 5 s, from the true onsets
    some = np.array([0.5, 1.5, 2.5, 3.5])
    sub = seg.attention_mask(some)
    assert [list(np.array(ARM)[row]) for row in sub.values] == [seg.attention_at(x) for x in some]


def test_attention_mask_counts_overlapping_bells_correctly():
    # two overlapping kept bells of one joint (possible with a user rule)
    bells = pd.DataFrame(
        {
            "joint": ["A", "A", "B"],
            "start": [1.0, 1.5, 0.0],
            "middle": [1.2, 2.0, 0.1],
            "end": [2.0, 3.0, 0.2],
            "peak_speed": [1.0, 1.0, 1.0],
            "distance": [0.1, 0.1, 0.1],
            "kept": [True, True, False],
            "dependent_on": ["", "", "A"],
        }
    )
    joints = make_positions(np.zeros((400, 2, 3)), ["A", "B"], RATE)
    speed = xr.DataArray(
        np.zeros((400, 2)),
        dims=("time", "marker"),
        coords={"time": joints.time, "marker": ["A", "B"]},
    )
    s = Segmentation(joints, None, speed, pd.DataFrame(), bells, {})
    m = s.attention_mask([0.1, 1.2, 1.75, 2.5, 3.0, 3.01]).values
    assert m[:, 0].tolist() == [False, True, True, True, True, False]
    assert not m[:, 1].any()  # B's bell was not kept


# ----------------------------------------------------------------------------- output
def test_to_csv_writes_exactly_the_documented_columns(seg, tmp_path):
    path = seg.to_csv(tmp_path / "segments.csv")
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == list(CSV_COLUMNS)
    assert len(rows) == 1 + len(seg.bells)
    back = pd.read_csv(path, keep_default_na=False)
    assert back["kept"].tolist() == seg.bells["kept"].tolist()
    assert back["dependent_on"].tolist() == seg.bells["dependent_on"].tolist()
    np.testing.assert_allclose(back["distance"], seg.bells["distance"], rtol=1e-5)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["segments.csv"]  # no temp file left


def test_to_csv_refuses_a_missing_folder_and_the_input_file(seg, reach, tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        seg.to_csv(tmp_path / "nope" / "out.csv")
    recording = tmp_path / "trial.tsv"
    recording.write_text("original")
    ds = reach.copy()
    ds.attrs["source"] = str(recording)
    out = segment(ds, rule="none")
    with pytest.raises(OutputError, match="overwrite the input"):
        out.to_csv(recording)
    assert recording.read_text() == "original"


def test_summary_lists_joints_bells_found_and_kept(seg):
    text = seg.summary()
    assert "bells:   8 found, 2 kept" in text
    lines = {line.split()[0]: line.split()[1:] for line in text.splitlines()[6:]}
    assert lines == {
        "RShoulder": ["2", "0"],
        "RElbow": ["2", "0"],
        "RWrist": ["2", "0"],
        "RHand": ["2", "2"],
    }
    assert "RHand" in repr(seg) or "4 joints" in repr(seg)


def test_params_are_complete_and_json_serialisable(seg):
    import inspect

    import kinelab
    from kinelab.extrema import find_extrema

    stage_default = {k: p.default for k, p in inspect.signature(find_extrema).parameters.items()}

    params = json.loads(json.dumps(seg.params))
    assert params == {
        "kinelab_version": kinelab.__version__,
        "source": "synthetic-reach",
        "rate": 100.0,
        "units": "mm",
        "first_frame": 0,
        "model": "auto",
        "joint_model": "markers",
        "cutoff": 6.0,
        "max_gap": 0.1,
        "rest_speed": stage_default["rest_speed"],
        "min_distance": stage_default["min_distance"],
        "rest_speed_by_joint": seg.extrema.attrs["rest_speed_by_joint"],
        "min_distance_by_joint": seg.extrema.attrs["min_distance_by_joint"],
        "extrema": {
            "placement": "settle",
            "merge": "prominence",
            "min_prominence": 0.15,
            "min_pause": 0.2,
            "pause_noise": 4.75,
            "knee_level": 2.0,
            "knee_tail": 0.15,
            "knee_shape": 0.0,
            "knees_first": True,
            "moving_edges": True,
        },
        "pause_speed_by_joint": seg.extrema.attrs["pause_speed_by_joint"],
        "edges": True,
        "rule": "lineage",
        "rule_params": {"min_overlap": 0.5, "distal_margin": 0.25},
    }


def test_stage_parameters_are_passed_on_and_recorded(reach):
    out = segment(
        reach, rest_speed=0.05, min_distance=0.02, cutoff=4.0, max_gap=0.2, min_overlap=0.8
    )
    assert out.params["rest_speed"] == 0.05 and out.extrema.attrs["rest_speed"] == 0.05
    assert out.params["min_distance"] == 0.02
    assert out.params["cutoff"] == 4.0 and out.speed.attrs["cutoff"] == 4.0
    assert out.params["max_gap"] == 0.2
    assert out.params["rule_params"] == {"min_overlap": 0.8, "distal_margin": 0.25}
    model = {"name": "arm", "joints": {j: [j] for j in ARM}, "edges": [["RElbow", "RHand"]]}
    out2 = segment(reach, model=model, rule="chain")
    json.dumps(out2.params)
    assert out2.params["joint_model"] == "arm"
    # RWrist and RShoulder are outside that skeleton: compared with nobody, kept
    assert set(out2.segments["joint"]) == {"RHand", "RWrist", "RShoulder"}
    assert set(out2.bells.loc[~out2.bells["kept"], "joint"]) == {"RElbow"}


def test_input_is_not_mutated(reach):
    before = reach.copy(deep=True)
    segment(reach, rule="chain")
    xr.testing.assert_identical(reach, before)


def test_bad_rule_or_parameter_fails_before_any_computation(reach):
    with pytest.raises(KinelabError, match="unknown pruning rule 'nope'; known rules: .*paper"):
        segment(reach, rule="nope")
    with pytest.raises(KinelabError, match="has no parameter"):
        segment(reach, min_overlp=0.3)


# ----------------------------------------------------------------------------- real data
@pytest.mark.shared_data
def test_vicon_box_handling_keeps_the_hand_and_drops_the_wrist():
    import kinelab

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KinelabWarning)
        ds = kinelab.load(shared_file("ezc3d-testFiles/Vicon.c3d"))
        out = segment(ds, rule="paper")
    bells = out.bells
    hand, wrist = bells[bells["joint"] == "RHand"], bells[bells["joint"] == "RWrist"]
    assert len(hand) == 5 and hand["kept"].all()  # measured: 5 of 5
    assert len(wrist) == 5 and not wrist["kept"].any()
    assert (wrist["dependent_on"] == "RHand").all()
    # the three fast hand movements (box handling, ~2 m/s) are attention points
    assert (out.segments["peak_speed"] > 1.2).sum() >= 3


@pytest.mark.shared_data
def test_vmci_reaches_attention_on_the_hand_and_chain_keeps_a_superset():
    import kinelab

    totals = {"paper": {}, "chain": {}}
    for run in range(1, 10):
        path = shared_file(f"vMCI_segmentation/subject1_run{run}.tsv")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KinelabWarning)
            ds = kinelab.load(path)
        paper, chain = segment(ds, rule="paper"), segment(ds, rule="chain")
        assert paper.params["joint_model"] == "vmci-arm"
        # fewer comparisons can only remove fewer bells
        assert (chain.bells["kept"] | ~paper.bells["kept"]).all()
        for name, out in (("paper", paper), ("chain", chain)):
            for joint, g in out.bells.groupby("joint"):
                k, n = totals[name].get(joint, (0, 0))
                totals[name][joint] = (k + int(g["kept"].sum()), n + len(g))
    frac = {r: {j: k / n for j, (k, n) in t.items()} for r, t in totals.items()}
    # measured over runs 1-9 (paper, 2026-12-22): RHand 64/64, RShoulder 3/80, Thorax 9/83
    # kept (knee_level 0: 3/81 and 8/84; the knees widen one creeping thorax stop)
    assert frac["paper"]["RHand"] >= 0.9
    assert frac["paper"]["RShoulder"] <= 0.2
    assert frac["paper"]["Thorax"] <= 0.12
    assert frac["chain"]["Thorax"] >= frac["paper"]["Thorax"]


def test_segment_head_nod_during_a_reach_paper_versus_chain():
    from kinelab.joint_centres import PIG_EDGES
    from kinelab.model.skeleton import Skeleton
    from kinelab.synthetic.reaches import Reach, reach_positions

    names = ["Head", "Neck", "Thorax", "RShoulder", "RElbow", "RWrist", "RHand"]
    plan = [
        Reach(1.0, 1.0, (0.25, 0.0, 0.0), ("RElbow", "RWrist", "RHand")),
        Reach(1.0, 1.0, (0.15, 0.0, 0.05), ("RWrist", "RHand")),
        Reach(1.0, 1.0, (0.03, 0.0, 0.0), ("RHand",)),
        Reach(1.1, 0.5, (0.0, 0.02, -0.05), ("Head",)),  # a nod, at the same time
    ]
    ds = reach_positions(plan, joints=names, duration=3.0, noise=0.0002)
    edges = Skeleton(PIG_EDGES).restrict(names).to_attr()
    ds = ds.assign_attrs(skeleton_edges=edges)
    paper, chain = segment(ds, rule="paper"), segment(ds, rule="chain")
    assert chain.skeleton.link_distance("Head", "RHand") == 5
    lineage = segment(ds)  # the default keeps the nod and drops the dragged joints
    assert {r.joint: r.kept for r in lineage.bells.itertuples()} == {
        "RHand": True,
        "RWrist": False,
        "RElbow": False,
        "Head": True,
    }

    def verdicts(out):
        return {r.joint: (r.kept, r.dependent_on) for r in out.bells.itertuples()}

    assert verdicts(paper) == {
        "RHand": (True, ""),
        "RWrist": (False, "RHand"),
        "RElbow": (False, "RHand"),
        "Head": (False, "RHand"),  # the nod is lost
    }
    assert verdicts(chain) == {
        "RHand": (True, ""),
        "RWrist": (False, "RHand"),
        "RElbow": (False, "RWrist"),
        "Head": (True, ""),  # the nod is kept
    }
    assert chain.attention_at(1.35) == ["Head", "RHand"]
    assert paper.attention_at(1.35) == ["RHand"]


# ----------------------------------------------------------------------------- long and lazy


@pytest.fixture(scope="module")
def dancer():
    from kinelab.synthetic.dancer import synthetic_dancer

    return synthetic_dancer(duration=12.0, seed=5, gaps=8).positions  # 39 PiG markers


def test_dask_input_takes_the_chunked_path_and_equals_the_in_memory_result(dancer, monkeypatch):
    pytest.importorskip("dask")
    import kinelab.pipeline as kp

    chunked = kp._segment_dask
    calls = []
    monkeypatch.setattr(kp, "_segment_dask", lambda *a, **k: calls.append(k) or chunked(*a, **k))
    lazy = dancer.chunk({"marker": 5})
    seg = segment(lazy, rule="chain", max_links=2, rest_speed=0.04)
    ref = segment(dancer, rule="chain", max_links=2, rest_speed=0.04)
    assert len(ref.bells) > 20 and 0 < ref.bells["kept"].sum() < len(ref.bells)
    pd.testing.assert_frame_equal(seg.bells, ref.bells)
    pd.testing.assert_frame_equal(seg.extrema, ref.extrema)
    xr.testing.assert_identical(seg.speed, ref.speed)
    assert seg.params == ref.params and seg.skeleton == ref.skeleton
    assert hasattr(seg.joints["position"].data, "dask")  # computed on demand only
    xr.testing.assert_identical(seg.joints.compute(), ref.joints)
    # 4 joints a task (segment_chunked's own tests check that no task loads every marker)
    assert calls == [{"joints_per_chunk": 4, "scheduler": None}]
    with pytest.raises(KinelabError, match="unknown pruning rule"):
        segment(lazy, rule="nosuch")


@pytest.mark.parametrize(
    ("marker", "frame"),
    [("RFIN", 500), ("RBAK", 700), ("LFHD", 0)],
    ids=["used-by-a-joint", "used-by-no-joint", "first-frame"],
)
def test_inf_in_dask_input_raises_the_in_memory_error(dancer, marker, frame):
    pytest.importorskip("dask")
    from kinelab.errors import ValidationError

    bad = dancer.copy(deep=True)
    bad["position"].values[frame, list(dancer["marker"].values).index(marker), 1] = np.inf
    with pytest.raises(ValidationError, match="±inf") as in_memory:
        segment(bad)
    with pytest.raises(ValidationError) as lazily:
        segment(bad.chunk({"marker": 5}))
    assert str(lazily.value) == str(in_memory.value)


def test_peak_memory_is_a_fraction_of_the_position_array():
    import tracemalloc

    from kinelab.synthetic.dancer import synthetic_dancer

    ds = synthetic_dancer(duration=120.0, rate=120.0, seed=1).positions  # 14 400 frames
    segment(ds.isel(time=slice(0, 600)))  # imports and caches, outside the measurement
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        seg = segment(ds)
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    # measured 0.9x (joints 0.51x + speed 0.17x + a few blocks); it was 3.8x when speed
    # filtered all joints at once and joint centres made full-length temporaries
    assert len(seg.bells) > 100
    assert peak < 1.5 * ds["position"].nbytes

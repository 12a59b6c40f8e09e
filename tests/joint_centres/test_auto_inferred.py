"""``--joints auto`` when no rule fits the labels (issue 11): the body inferred from the
motion when it passes the checks of ``auto_body``, else the markers with the reason."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import kinelab
from kinelab.joint_centres import NoModelWarning
from kinelab.joint_centres.functional import auto_body
from kinelab.pipeline import segment_chunked
from tests.conftest import shared_file


def _random_labels(ds, seed=0):
    rng = np.random.default_rng(seed)
    names = ["".join(rng.choice(list("bcdfghjkmnpqrstvwxz"), 5)) for _ in ds["marker"].values]
    assert len(set(names)) == len(names)
    return ds.assign_coords(marker=names), dict(zip(ds["marker"].values, names, strict=True))


def _vmci():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)  # the header's frame count
        return kinelab.load(shared_file("vMCI_segmentation/subject2_run1.tsv"))


@pytest.fixture(scope="module")
def dancer():
    return kinelab.synthetic_dancer(duration=60.0, distractors=("head_nod", "left_reach"), seed=3)


@pytest.fixture(scope="module")
def unlabelled(dancer):
    return _random_labels(dancer.positions)


def _joints(ds):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        joints = kinelab.joint_centres(ds)
    return joints, [w for w in caught if issubclass(w.category, kinelab.KinelabWarning)]


def test_auto_infers_the_body_of_an_unlabelled_dancer_within_25_mm(dancer, unlabelled):
    ds, _ = unlabelled
    joints, caught = _joints(ds)
    assert joints.attrs["joint_model"] == "inferred"
    assert any("using the body inferred from the motion" in str(w.message) for w in caught)
    assert not any(issubclass(w.category, NoModelWarning) for w in caught)
    truth = dancer.joint_centres.position
    targets = {j: truth.sel(marker=j).values for j in ("RElbow", "RShoulder", "LElbow")}
    targets["LShoulder"] = truth.sel(marker="LShoulder").values
    targets["nod pivot"] = truth.sel(marker="Thorax").values + np.array([0.0, -15.0, 160.0])
    centres = [str(m) for m in joints["marker"].values if "_jc" in str(m)]
    assert len(centres) == 5
    for name in centres:  # each fitted centre, against its nearest true joint
        x = joints.position.sel(marker=name).values
        error = min(np.nanmedian(np.linalg.norm(x - t, axis=1)) for t in targets.values())
        assert error < 25.0, (name, error)  # measured 1.7-8.9 mm on this dancer


def test_its_chain_rule_keeps_the_head_nods(dancer, unlabelled):
    ds, renamed = unlabelled
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)
        seg = kinelab.segment(ds, rule="chain")
    assert seg.params["joint_model"] == "inferred"
    head = {renamed[m] for m in ("LFHD", "RFHD", "LBHD", "RBHD")}
    (end,) = [j for j in seg.joints["marker"].values if j in head]
    kept = seg.segments[seg.segments["joint"] == end]
    nods = dancer.truth[dancer.truth["joint"] == "Head"]["peak"].to_numpy()
    share = np.mean([((kept["start"] <= t) & (kept["end"] >= t)).any() for t in nods])
    assert share >= 0.9  # measured 1.0, as Plug-in Gait's Head


def test_the_same_body_as_inferred_from_every_frame(unlabelled):
    from kinelab.joint_centres.functional import infer_body
    from kinelab.joint_centres.props import drop_props, without_markers

    ds, _ = unlabelled
    verdict = auto_body(ds)  # reads a subsample of frames only
    assert verdict.accepted and verdict.frames < ds.sizes["time"]
    body_ds, props = drop_props(ds)
    assert props == verdict.props
    whole = infer_body(without_markers(ds, props))
    assert verdict.body is not None
    assert [j["name"] for j in whole.joints] == [j["name"] for j in verdict.body.joints]
    for a, b in zip(whole.joints, verdict.body.joints, strict=True):
        np.testing.assert_array_equal(a["local"], b["local"])


def test_a_body_missing_its_elbow_is_refused_with_the_reason():
    # vMCI subject2_run1: one marker on the arm between the shoulder and the hand (Elbow):
    # the inferred body goes shoulder -> that marker -> a joint at the wrist, and the
    # shoulder-wrist distance changes by 203 mm as the elbow bends
    ds, renamed = _random_labels(_vmci())
    joints, caught = _joints(ds)
    assert joints.attrs["joint_model"] == "markers"
    (why,) = [str(w.message) for w in caught if issubclass(w.category, NoModelWarning)]
    assert "the body inferred from the motion is refused" in why
    assert "it bends, a joint is missing in it" in why
    assert "a limb it lacks" in why  # the fingers: no segment of the skeleton
    verdict = auto_body(ds)
    (bent,) = [r for r in verdict.reasons if "bends" in r]
    assert int(bent.split(" by ")[1].split(" mm")[0]) > 100


def test_no_body_at_all_gives_the_markers_and_says_why():
    from tests.joint_centres.test_functional import _two_free_bodies

    joints, caught = _joints(_two_free_bodies())
    assert joints.attrs["joint_model"] == "markers"
    (why,) = [str(w.message) for w in caught if issubclass(w.category, NoModelWarning)]
    assert "refused (no body inferred: no two segments move about a common joint" in why


def test_labelled_files_never_infer_a_body(monkeypatch, dancer):
    import importlib

    functional = importlib.import_module("kinelab.joint_centres.functional")

    def fail(*args, **kwargs):
        raise AssertionError("auto_body called on a labelled file")

    monkeypatch.setattr(functional, "auto_body", fail)
    assert kinelab.joint_centres(dancer.positions).attrs["joint_model"] == "plug-in-gait"


@pytest.mark.parametrize("case", ["accepted", "refused"])
def test_the_chunked_path_chooses_as_in_memory(case):
    if case == "accepted":
        rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
        ds, _ = _random_labels(rec.positions)
    else:
        ds, _ = _random_labels(_vmci())
    with warnings.catch_warnings(record=True) as memory_warnings:
        warnings.simplefilter("always")
        memory = kinelab.segment(ds, rule="chain" if case == "accepted" else "lineage")
    with warnings.catch_warnings(record=True) as chunked_warnings:
        warnings.simplefilter("always")
        chunked = segment_chunked(
            ds.chunk({"marker": 5}),
            joints_per_chunk=2,
            rule="chain" if case == "accepted" else "lineage",
        )
    model = {"accepted": "inferred", "refused": "markers"}[case]
    assert memory.params["joint_model"] == chunked.params["joint_model"] == model
    assert list(memory.joints["marker"].values) == list(chunked.joints["marker"].values)
    for key in ("skeleton_edges", "excluded_markers", "joint_markers"):
        assert memory.joints.attrs.get(key) == chunked.joints.attrs.get(key), key
    np.testing.assert_array_equal(memory.joints.position.values, chunked.joints.position.values)
    assert memory.bells.equals(chunked.bells)

    def said(caught):
        return sorted(str(w.message) for w in caught if "no joint model" in str(w.message))

    assert said(memory_warnings) == said(chunked_warnings) and len(said(memory_warnings)) == 1


def test_info_says_what_auto_makes_of_the_inferred_body(tmp_path, capsys, unlabelled):
    from kinelab.cli import main

    rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    ds, _ = _random_labels(rec.positions)
    assert main(["info", str(kinelab.save(ds, tmp_path / "unnamed.nc"))]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "joint model: inferred from the motion (no rule fits the labels; see below)" in out
    assert out[-1].startswith("--joints auto, when no rule fits the labels: uses this body: ")
    free = _random_labels(_vmci())[0]
    assert main(["info", str(kinelab.save(free, tmp_path / "arm.nc"))]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "joint model: markers" in out
    last = out[-1]
    assert last.startswith("--joints auto, when no rule fits the labels: the markers as joints;")
    assert "this body is refused: " in last and "a joint is missing in it" in last


def test_a_live_plan_says_it_cannot_infer_a_body():
    from kinelab.joint_centres.plan import joint_plan

    with pytest.warns(NoModelWarning, match="cannot infer a body from the motion"):
        plan = joint_plan(["q1", "q2", "q3"])
    assert plan.joint_model == "markers"


def test_a_live_plan_takes_a_body_fitted_on_a_recording():
    from kinelab.joint_centres.plan import joint_plan
    from kinelab.online import OnlineSegmenter

    rec = kinelab.synthetic_dancer(duration=20.0, distractors=("head_nod",))
    ds, _ = _random_labels(rec.positions)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)
        offline = kinelab.joint_centres(ds)
    body = auto_body(ds).body
    labels = [str(m) for m in ds["marker"].values]
    plan = joint_plan(labels, model=body)
    assert plan.joint_model == "inferred" and plan.joints == list(offline["marker"].values)
    np.testing.assert_array_equal(plan(ds["position"].values), offline["position"].values)
    live = OnlineSegmenter(labels, rate=float(ds.attrs["rate"]), model=body)
    assert live.joints == plan.joints
    with pytest.raises(kinelab.KinelabError, match="the inferred body needs markers"):
        joint_plan(labels[:-10], model=body)


def _with_props(ds):
    """``ds`` with a marker labelled as a sync marker and a static one (props to leave out)."""
    import xarray as xr

    rng = np.random.default_rng(7)
    n = ds.sizes["time"]
    sync = ds["position"].sel(marker="RFIN").values + 40.0  # moves with the hand, by label
    still = np.array([900.0, -400.0, 10.0]) + rng.normal(0.0, 0.3, (n, 3))  # static
    extra = ds.isel(marker=[0, 1]).assign_coords(marker=["Sync", "q_still"])
    extra["position"] = (("time", "marker", "axis"), np.stack([sync, still], axis=1))
    return xr.concat([ds, extra], dim="marker", combine_attrs="override")


def _run_inferred(data, **chunked):
    """``segment(data, model="inferred")`` (chunked: on the dask path) and its warnings."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        seg = (segment_chunked if chunked else kinelab.segment)(
            data, model="inferred", rule="chain", **chunked
        )
    said = [str(w.message) for w in caught if issubclass(w.category, kinelab.KinelabWarning)]
    return seg, sorted(said)


def _same_inferred_segmentation(memory, chunked):
    assert memory.params["joint_model"] == chunked.params["joint_model"] == "inferred"
    names = list(memory.joints["marker"].values)
    assert names == list(chunked.joints["marker"].values)
    for key in ("skeleton_edges", "excluded_markers", "joint_markers", "joint_quality"):
        assert memory.joints.attrs.get(key) == chunked.joints.attrs.get(key), key
    np.testing.assert_array_equal(memory.joints.position.values, chunked.joints.position.values)
    assert memory.bells.equals(chunked.bells) and len(memory.bells) > 0
    assert memory.segments.equals(chunked.segments)
    # every joint needs every segment's poses: one task reads each marker once (groups of 2
    # joints would each have read every marker)
    assert chunked.joints["position"].chunks[1] == (len(names),)
    return names


def test_joints_inferred_chunked_is_the_body_in_memory(dancer):
    # --joints inferred on dask chunks: the body of the trial's motion (the frames auto_body
    # reads: 5000 of 6000 here), not of one frame, as in memory
    ds = _with_props(dancer.positions)
    assert ds.sizes["time"] > 5000  # the subsample is not the trial
    memory, memory_said = _run_inferred(ds)
    chunked, chunked_said = _run_inferred(ds.chunk({"marker": 5}), joints_per_chunk=2)
    names = _same_inferred_segmentation(memory, chunked)
    assert len(names) == 9  # root, 5 fitted centres, 3 end points
    assert memory.joints.attrs["excluded_markers"] == ["Sync=label 'sync'", "q_still=static"]
    assert memory_said == chunked_said and len(memory_said) == 1  # the props, once


def test_joints_inferred_chunked_warns_once_of_poor_joints():
    # a real recording whose inferred body has poorly determined joints: said once, as in
    # memory (the chunked path's probe says it; its task does not say it again)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)
        ds = kinelab.load(shared_file("UE_ADLdatabase/ADL001FR1.csv"))
    memory, memory_said = _run_inferred(ds)
    chunked, chunked_said = _run_inferred(ds.chunk({"marker": 5}), joints_per_chunk=2)
    _same_inferred_segmentation(memory, chunked)
    assert memory_said == chunked_said
    assert sum("poorly determined" in text for text in chunked_said) == 1

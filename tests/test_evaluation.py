"""How right kinelab is: boundary F1, spurious bells and coverage on known and labelled data.

The thresholds sit a little below what ``benchmarks/bench_accuracy.py`` measures with the
defaults (numbers in the comments). They are checked to fail when the pipeline is broken:
``test_thresholds_fail_when_the_pipeline_is_broken`` runs the same assertions with pruning
disabled (``rule="none"``) and without the low-pass filter (``cutoff=None``).
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import kinelab
from kinelab.errors import FileReadError, KinelabError, KinelabWarning
from kinelab.evaluation import (
    coverage,
    evaluate_dancer,
    evaluate_labelled,
    independent_joints,
    labelled_boundaries,
    movement_boundaries,
    movement_bounds,
    pooled_scores,
    read_labelled_segments,
    segment_boundaries,
    speed_minima,
)
from kinelab.synthetic.reaches import score_boundaries
from tests.conftest import shared_file

# Synthetic dancer: 2 seeds x 30 s, 100 Hz, 0.5 mm noise, 5 gaps, head nods (55 reaches).
# Measured with the defaults (rule "paper"): F1@100 = 0.954, F1@50 = 0.769, 2 spurious kept
# bells (RElbow bells that out-travel the hand over their overlap), time coverage 0.885,
# peaks covered 0.964. Broken: rule="none" 0.829 / 71 spurious; cutoff=None 0.822 / 87.
DANCER_SEEDS = (0, 1)
MIN_F1_100 = 0.92
MIN_F1_50 = 0.72
MAX_SPURIOUS = 3
MIN_COVERAGE_TIME = 0.85
MIN_COVERAGE_PEAKS = 0.92

# vMCI subject 1, runs 1-9, kept RHand bell boundaries vs the union of labelled boundaries,
# TP/FP/FN pooled over runs. Measured: F1@200 = 0.769, F1@100 = 0.567; speed minima 0.453.
# Published at +-200 ms: vMCI 0.54, simple speed minima 0.49. cutoff=None gives 0.622.
VMCI_PUBLISHED = 0.54
MIN_VMCI_F1_200 = 0.70
MIN_VMCI_F1_100 = 0.50


@pytest.fixture(scope="module")
def dancers() -> list[kinelab.SyntheticRecording]:
    return [
        kinelab.synthetic_dancer(duration=30.0, rate=100.0, seed=s, noise=0.5, gaps=5)
        for s in DANCER_SEEDS
    ]


def dancer_metrics(recs, **kw) -> dict[str, float]:
    evs = [evaluate_dancer(r, kinelab.segment(r.positions, **kw)) for r in recs]
    n = [e["n_reaches"] for e in evs]
    return {
        "f1_100": pooled_scores(e["scores"][0.1] for e in evs)["f1"],
        "f1_50": pooled_scores(e["scores"][0.05] for e in evs)["f1"],
        "spurious": sum(e["spurious"] for e in evs),
        "coverage_time": float(np.mean([e["coverage"]["time"] for e in evs])),
        "coverage_peaks": sum(e["coverage"]["peaks"] * k for e, k in zip(evs, n, strict=True))
        / sum(n),
    }


def check_dancer(m: dict[str, float]) -> None:
    assert m["f1_100"] >= MIN_F1_100, m
    assert m["f1_50"] >= MIN_F1_50, m
    assert m["spurious"] <= MAX_SPURIOUS, m
    assert m["coverage_time"] >= MIN_COVERAGE_TIME, m
    assert m["coverage_peaks"] >= MIN_COVERAGE_PEAKS, m


# ----------------------------------------------------------------------------- synthetic dancer
def test_kept_hand_bells_find_the_reaches_of_the_synthetic_dancer(dancers):
    check_dancer(dancer_metrics(dancers))


@pytest.mark.parametrize(
    "broken",
    [{"rule": "none"}, {"cutoff": None, "extrema": "paper"}],
    ids=["no pruning", "no filter (fixed thresholds)"],
)
def test_thresholds_fail_when_the_pipeline_is_broken(dancers, broken):
    m = dancer_metrics(dancers, **broken)
    with pytest.raises(AssertionError):
        check_dancer(m)
    assert m["spurious"] > 10 * MAX_SPURIOUS  # every dependent arm bell survives
    assert m["f1_100"] < MIN_F1_100


def test_dancer_reference_merges_overlapping_reaches_at_the_speed_minimum(dancers):
    rec = dancers[0]
    truth = rec.truth[rec.truth.joint == "RHand"].reset_index(drop=True)
    bounds = movement_bounds(rec.truth, joint_centres=rec.joint_centres)
    assert len(bounds) == len(truth)
    overlap = np.flatnonzero(truth["start"].to_numpy()[1:] < truth["end"].to_numpy()[:-1])
    assert overlap.size > 0  # the dancer superposes some reaches (p_overlap = 0.2)
    for k in overlap:
        dip = bounds["end"][k]
        assert bounds["start"][k + 1] == dip
        assert truth["peak"][k] < dip < truth["peak"][k + 1]
        # the dip is where the true hand speed is lowest between the two peaks
        xyz = rec.joint_centres.position.sel(marker="RHand").values
        v = np.linalg.norm(np.gradient(xyz, axis=0), axis=1)
        t = rec.joint_centres.time.values
        between = (t >= truth["peak"][k]) & (t <= truth["peak"][k + 1])
        assert v[t == dip][0] == pytest.approx(v[between].min())
    others = np.setdiff1d(np.arange(len(truth)), np.r_[overlap, overlap + 1])
    np.testing.assert_array_equal(bounds["start"][others], truth["start"][others])
    unique = movement_boundaries(rec.truth, joint_centres=rec.joint_centres)
    assert np.all(np.diff(unique) > 0)
    assert set(np.round(unique, 9)) == set(np.round(np.r_[bounds.start, bounds.end], 9))


def test_independent_joints_follow_the_distractors():
    assert independent_joints({"distractors": []}) == ("RHand", "RWrist")
    assert independent_joints({"distractors": ["head_nod", "left_reach"]}) == (
        "RHand",
        "RWrist",
        "Head",
        "LHand",
        "LWrist",
    )


# ----------------------------------------------------------------------------- scoring helpers
def test_segment_boundaries_and_coverage_on_a_hand_made_table():
    bells = pd.DataFrame(
        {
            "joint": ["RHand", "RHand", "RWrist", "RElbow"],
            "start": [1.0, 2.0, 4.0, 1.0],
            "end": [2.0, 3.0, 5.0, 3.0],
            "kept": [True, True, True, False],
        }
    )
    np.testing.assert_array_equal(segment_boundaries(bells, joints=["RHand"]), [1, 2, 3])
    np.testing.assert_array_equal(
        segment_boundaries(bells, joints=["RHand", "RElbow"], kept_only=False), [1, 2, 3]
    )
    truth = pd.DataFrame(
        {
            "joint": ["RHand"] * 3,
            "start": [0.5, 3.5, 6.0],
            "peak": [1.5, 4.5, 6.5],
            "end": [2.5, 4.8, 7.0],
        }
    )
    c = coverage(bells, truth)  # [0.5,2.5] ∩ [1,3] = 1.5; [3.5,4.8] ∩ [4,5] = 0.8; none of [6,7]
    assert c["time"] == pytest.approx((1.5 + 0.8) / (2.0 + 1.3 + 1.0))
    assert c["peaks"] == pytest.approx(2 / 3)
    assert coverage(bells, truth, joints=["RElbow"])["time"] == 0.0  # not kept


def test_pooled_scores_sum_matches_over_recordings():
    a = score_boundaries([1.0, 2.0, 9.0], [1.05, 2.1], 0.2)  # 2 of 3 found right
    b = score_boundaries([5.0], [5.0, 6.0, 7.0], 0.2)  # 1 of 3 truths found
    s = pooled_scores([a, b])
    assert (s["n_matched"], s["n_found"], s["n_truth"]) == (3, 4, 5)
    assert s["precision"] == 0.75 and s["recall"] == 0.6
    assert s["f1"] == pytest.approx(2 * 0.75 * 0.6 / 1.35)
    assert s["mean_abs_error"] == pytest.approx((0.05 + 0.1 + 0.0) / 3)


def test_speed_minima_finds_every_dip_but_none_next_to_a_gap():
    t = np.arange(400) / 100.0
    v = 0.5 + 0.4 * np.cos(2 * np.pi * t)  # minima at 0.5, 1.5, 2.5, 3.5 s
    v[240:260] = np.nan  # a gap at 2.4-2.6 s hides the 2.5 s dip
    speed = xr.DataArray(
        v[:, None], dims=("time", "marker"), coords={"time": t, "marker": ["RHand"]}
    )
    np.testing.assert_allclose(speed_minima(speed, joint="RHand"), [0.5, 1.5, 3.5])
    with pytest.raises(KinelabError, match="joint"):
        speed_minima(speed)


def test_labelled_boundaries_levels_on_nested_labels():
    segs = [
        {"start index": 100, "end index": 160, "label": "approach"},
        {"start index": 100, "end index": 130, "label": "approach_part"},
        {"start index": 131, "end index": 162, "label": "approach_part"},
        {"start index": 170, "end index": 200, "label": "move"},
        {"start index": 200, "end index": 230, "label": "idle"},
    ]
    kw = {"first_frame": 100, "rate": 10.0}
    top = labelled_boundaries(segs, level="top", **kw)
    np.testing.assert_allclose(top, [0, 6, 7, 10, 13])
    finest = labelled_boundaries(segs, level="finest", **kw)
    np.testing.assert_allclose(finest, [0, 3, 3.1, 6.2, 7, 10, 13])
    union = labelled_boundaries(segs, level="union", **kw)
    np.testing.assert_allclose(union, [0, 3, 3.1, 6, 6.2, 7, 10, 13])
    with pytest.raises(KinelabError, match="level"):
        labelled_boundaries(segs, level="coarse", **kw)


def test_read_labelled_segments_reports_bad_files(tmp_path):
    good = tmp_path / "ok.json"
    good.write_text(
        json.dumps(
            [
                {"start index": 5, "end index": 9, "label": "a"},
                {"start index": 1, "end index": 5, "label": "b"},
            ]
        )
    )
    table = read_labelled_segments(good)
    assert table.to_dict("list") == {
        "start_frame": [1, 5],
        "end_frame": [5, 9],
        "label": ["b", "a"],
    }
    for name, text, match in [
        ("notjson.json", "{oops", "not a JSON"),
        ("dict.json", '{"a": 1}', "JSON list"),
        ("keys.json", '[{"start": 1}]', "segment 0"),
        ("order.json", '[{"start index": 9, "end index": 2, "label": "x"}]', "before it starts"),
    ]:
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(FileReadError, match=match) as err:
            read_labelled_segments(path)
        assert name in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(FileReadError, match="cannot read"):
        read_labelled_segments(tmp_path / "absent.json")


# ----------------------------------------------------------------------------- real labels
@pytest.fixture(scope="module")
def vmci_runs():
    runs = []
    for r in range(1, 10):
        path = shared_file(f"vMCI_segmentation/subject1_run{r}.tsv")
        with warnings.catch_warnings():  # trimmed exports: NO_OF_FRAMES is stale
            warnings.simplefilter("ignore", KinelabWarning)
            ds = kinelab.load(path)
        labels = read_labelled_segments(path.with_name(f"subject1_run{r}_manually_segmented.json"))
        runs.append((ds, labels))
    return runs


def vmci_pooled(runs, found_per_run) -> dict[float, dict[str, float]]:
    per: dict[float, list] = {0.1: [], 0.2: []}
    for (ds, labels), found in zip(runs, found_per_run, strict=True):
        ev = evaluate_labelled(
            found,
            labels,
            first_frame=ds.attrs["first_frame"],
            rate=ds.attrs["rate"],
            levels=("union",),
        )
        for tol in per:
            per[tol].append(ev["union"][tol])
    return {tol: pooled_scores(s) for tol, s in per.items()}


def test_reference_sets_of_the_labelled_runs(vmci_runs):
    counts = {"union": 0, "finest": 0, "top": 0}
    for ds, labels in vmci_runs:
        for level in counts:
            ref = labelled_boundaries(
                labels, first_frame=ds.attrs["first_frame"], rate=ds.attrs["rate"], level=level
            )
            assert ref[0] == 0.0  # the exports start at the first labelled frame
            assert ref[-1] == pytest.approx(float(ds.time[-1]))  # ... and end at the last
            counts[level] += len(ref)
    assert counts == {"union": 111, "finest": 104, "top": 96}


def test_kinelab_beats_the_published_segmenters_on_the_labelled_reaches(vmci_runs):
    found, minima = [], []
    for ds, _ in vmci_runs:
        seg = kinelab.segment(ds)
        assert seg.params["joint_model"] == "vmci-arm"  # what model="auto" picks
        found.append(segment_boundaries(seg.bells, joints=["RHand"]))
        minima.append(speed_minima(seg.speed, joint="RHand"))
    ours = vmci_pooled(vmci_runs, found)
    base = vmci_pooled(vmci_runs, minima)
    assert ours[0.2]["f1"] > VMCI_PUBLISHED
    assert ours[0.2]["f1"] >= MIN_VMCI_F1_200
    assert ours[0.1]["f1"] >= MIN_VMCI_F1_100
    # the simple-minima baseline scored with the same code lands near its published 0.49
    assert 0.40 <= base[0.2]["f1"] <= 0.52
    assert ours[0.2]["f1"] - base[0.2]["f1"] >= 0.2


def test_brief_stops_read_as_one_boundary():
    bells = pd.DataFrame(
        {
            "joint": ["RHand", "RHand", "RHand", "RElbow"],
            "start": [1.0, 2.2, 4.0, 3.1],
            "end": [2.0, 3.0, 5.0, 3.9],
            "kept": [True, True, True, True],
        }
    )
    # a 0.2 s stop of the hand is one boundary at its middle; a 1 s stop stays two; the
    # elbow's bell starting 0.1 s after the hand's end is another joint's: not joined
    np.testing.assert_allclose(segment_boundaries(bells, join=0.3), [1, 2.1, 3, 3.1, 3.9, 4, 5])
    np.testing.assert_allclose(
        segment_boundaries(bells, join=1.5, joints=["RHand"]), [1, 2.1, 3.5, 5]
    )
    assert segment_boundaries(bells, join=0.0).tolist() == [1, 2, 2.2, 3, 3.1, 3.9, 4, 5]
    with pytest.raises(KinelabError, match="join must be"):
        segment_boundaries(bells, join=-0.1)


@pytest.mark.filterwarnings("ignore:.*not the body")
def test_brief_stops_match_the_labels_of_subject_2():
    """Subject 2's labels put one boundary in each brief stop, as the default ``min_pause``
    (0.2 s, chosen with subject 1) does: the default bells' F1 beats the speed-minima
    baseline (0.804 at +-100 ms, 0.887 at +-200 ms) and reaches 0.90 at +-200 ms.
    Measured 2026-12-22: 0.848 and 0.929 (``knee_level=0``: 0.828 and 0.909, and with
    ``min_pause=0.1`` as well, 0.774 and 0.849)."""
    runs = []
    for r in range(1, 7):
        path = shared_file(f"vMCI_segmentation/subject2_run{r}.tsv")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KinelabWarning)
            ds = kinelab.load(path)
        labels = read_labelled_segments(path.with_name(f"subject2_run{r}_manually_segmented.json"))
        runs.append((ds, labels))
    found, short, minima = [], [], []
    for ds, _ in runs:
        seg = kinelab.segment(ds)
        found.append(segment_boundaries(seg.bells, joints=["RHand"]))
        seg = kinelab.segment(ds, extrema={"min_pause": 0.1})
        short.append(segment_boundaries(seg.bells, joints=["RHand"]))
        t = seg.speed["time"].values  # the baseline as benchmarks/bench_accuracy.py: + ends
        minima.append(np.r_[t[0], speed_minima(seg.speed, joint="RHand"), t[-1]])
    ours, before, base = (vmci_pooled(runs, x) for x in (found, short, minima))
    assert ours[0.2]["f1"] >= 0.90
    assert ours[0.2]["f1"] >= before[0.2]["f1"] + 0.04
    for tol in (0.1, 0.2):
        assert ours[tol]["f1"] > base[tol]["f1"]
    # reading brief stops as one boundary after the fact no longer changes much
    joined = [
        segment_boundaries(kinelab.segment(ds).bells, joints=["RHand"], join=0.4) for ds, _ in runs
    ]
    assert abs(vmci_pooled(runs, joined)[0.2]["f1"] - ours[0.2]["f1"]) <= 0.1


def test_vmci_threshold_fails_without_the_filter(vmci_runs):
    found = [
        segment_boundaries(
            kinelab.segment(ds, cutoff=None, extrema="paper").bells, joints=["RHand"]
        )
        for ds, _ in vmci_runs
    ]
    assert vmci_pooled(vmci_runs, found)[0.2]["f1"] < MIN_VMCI_F1_200

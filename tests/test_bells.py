"""Tests of kinelab.bells.find_bells, the known-answer factories and boundary scoring.

End to end (positions → speed → extrema → bells) on minimum-jerk reaches with known
answers, degenerate inputs, gaps, noise, and the hand-labelled vMCI reaches.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from kinelab.bells import BELL_COLUMNS, find_bells
from kinelab.errors import KinelabWarning, MissingMarkersError, ValidationError
from kinelab.extrema import PAPER
from kinelab.extrema import find_extrema as _find_extrema
from kinelab.model.positions import make_positions
from kinelab.speed import speed
from kinelab.synthetic.reaches import (
    Reach,
    boundary_times,
    minimum_jerk,
    minimum_jerk_speed,
    reach_positions,
    reach_speed,
    score_boundaries,
    with_gaps,
)
from tests.conftest import shared_file

# These tests pin the rules of the paper's method (Osaki et al. 2000 with fixed thresholds,
# boundaries at the threshold crossing): kinelab.extrema.PAPER. The self-calibrating
# defaults are tested in tests/test_onset_protocol.py.
find_extrema = functools.partial(_find_extrema, **PAPER)

RATE = 100.0
CONTRACT = [
    "joint", "start", "middle", "end", "peak_speed", "distance", "duration",
    "start_index", "middle_index", "end_index",
]  # fmt: skip


def bells_of(ds, **kwargs):
    v = speed(ds, **{k: kwargs.pop(k) for k in ("cutoff", "max_gap") if k in kwargs})
    return find_bells(find_extrema(v, **kwargs), v), v


def rest_crossings(reaches, t, joint="RHand", rest=0.05):
    """Truth: last frame at rest before, and first frame at rest after, the movement."""
    moving = np.flatnonzero(reach_speed(reaches, t, joint) >= rest)
    return moving[0] - 1, moving[-1] + 1


def test_one_minimum_jerk_reach_is_exactly_one_bell_at_the_true_frames():
    reach = Reach(0.5, 1.0, (0.3, 0.0, 0.0))
    ds = reach_positions([reach], rate=RATE)
    bells, v = bells_of(ds)
    assert len(bells) == 1
    bell = bells.iloc[0]
    first, last = rest_crossings([reach], ds.time.values)
    assert abs(bell.start_index - first) <= 1
    assert abs(bell.middle_index - 100) <= 1  # true peak at t0 + duration / 2 = 1.0 s
    assert abs(bell.end_index - last) <= 1
    assert bell.start_kind == "rest-end" and bell.end_kind == "rest-start"
    assert bell.peak_speed == pytest.approx(reach.peak_speed, rel=1e-3)  # 0.5625 m/s
    # distance: the analytic integral over the bell's span (the first and last 8 % of the
    # duration, below 5 cm/s, carry 1.4 mm each of the 0.3 m)
    t = ds.time.values[bell.start_index : bell.end_index + 1]
    assert bell.distance == pytest.approx(np.trapezoid(reach_speed([reach], t, "RHand"), t), 1e-3)
    assert 0.296 < bell.distance < 0.298
    assert bell.duration == pytest.approx(bell.end - bell.start)
    assert list(bells.columns)[: len(CONTRACT)] == CONTRACT
    assert list(bells.columns) == list(BELL_COLUMNS)
    assert bells.attrs["rest_speed"] == 0.05


def test_two_reaches_with_a_rest_are_two_rest_separated_bells():
    reaches = [Reach(0.5, 0.8), Reach(2.0, 0.8, (-0.2, 0.1, 0.0))]
    ds = reach_positions(reaches, rate=RATE)
    bells, _ = bells_of(ds)
    assert len(bells) == 2
    first, second = bells.iloc[0], bells.iloc[1]
    assert first.end_kind == "rest-start" and second.start_kind == "rest-end"
    assert first.end_index < second.start_index
    assert abs(first.end_index - rest_crossings(reaches[:1], ds.time.values)[1]) <= 1
    assert abs(second.start_index - rest_crossings(reaches[1:], ds.time.values)[0]) <= 1
    assert [round(m, 2) for m in bells.middle] == [0.9, 2.4]


def test_two_chained_reaches_share_their_boundary_at_the_true_minimum():
    reaches = [Reach(0.5, 0.8, (0.3, 0.0, 0.0)), Reach(1.1, 0.8, (0.2, 0.1, 0.0))]
    ds = reach_positions(reaches, rate=RATE)
    bells, v = bells_of(ds)
    assert len(bells) == 2
    assert bells.end_index.iloc[0] == bells.start_index.iloc[1]
    assert bells.end_kind.iloc[0] == "min" == bells.start_kind.iloc[1]
    t = ds.time.values
    truth = reach_speed(reaches, t, "RHand")
    between = (t > 0.9) & (t < 1.5)
    true_min = np.flatnonzero(between)[np.argmin(truth[between])]
    assert abs(bells.end_index.iloc[0] - true_min) <= 1
    path_length = np.trapezoid(truth, t)  # the 2 bells cover the whole path but the rests
    assert bells.distance.sum() == pytest.approx(path_length, rel=5e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_mm_of_noise_with_filtering_still_gives_the_right_bells(seed):
    reaches = [Reach(0.5, 0.8), Reach(2.0, 0.8, (-0.2, 0.1, 0.0))]
    clean, _ = bells_of(reach_positions(reaches, rate=RATE))
    noisy, _ = bells_of(reach_positions(reaches, rate=RATE, noise=0.001, seed=seed))
    assert len(noisy) == 2
    cols = ["start", "middle", "end"]
    assert np.abs(noisy[cols].to_numpy() - clean[cols].to_numpy()).max() <= 0.05
    # Without filtering (cutoff=None) the same signals give 4 to 9 bells (seeds 0-5:
    # 4, 6, 7, 9, 4, 7; 14-29 extrema): the 0.1 m/s differentiated noise is full of
    # sign changes and bumps above the rest threshold.
    unfiltered, _ = bells_of(
        reach_positions(reaches, rate=RATE, noise=0.001, seed=seed), cutoff=None
    )
    assert len(unfiltered) > 2


@pytest.mark.parametrize(
    "xyz",
    [
        np.tile(np.arange(100.0)[:, None, None], (1, 1, 3)),  # constant speed
        np.full((100, 1, 3), np.nan),  # all-NaN joint
        np.zeros((1, 1, 3)),  # one frame
        np.zeros((2, 1, 3)),  # two frames
        minimum_jerk(np.arange(6) / RATE, 0.0, 0.05, [0, 0, 0], [10, 0, 0])[:, None, :],
    ],
    ids=["constant-speed", "all-nan", "one-frame", "two-frames", "very-short"],
)
def test_degenerate_recordings_give_no_bells_and_no_crash(xyz):
    bells, _ = bells_of(make_positions(xyz, ["RHand"], rate=RATE, units="mm"))
    assert len(bells) == 0
    assert list(bells.columns) == list(BELL_COLUMNS)
    assert bells["start_index"].dtype == np.int64 and bells["distance"].dtype == np.float64


def test_the_table_s_dtypes_are_the_same_with_and_without_bells():
    # the text columns are Python objects (not a string dtype pandas 3 would infer)
    empty, _ = bells_of(make_positions(np.zeros((2, 1, 3)), ["RHand"], rate=RATE, units="mm"))
    bells, _ = bells_of(reach_positions([Reach(0.5, 1.0)], rate=RATE))
    assert len(bells) == 1 and len(empty) == 0
    assert bells.dtypes.astype(str).tolist() == empty.dtypes.astype(str).tolist()
    assert bells[["joint", "start_kind", "end_kind"]].dtypes.tolist() == [np.dtype(object)] * 3


def test_a_long_gap_splits_a_reach_and_no_bell_spans_it():
    reach = Reach(0.5, 1.0)
    ds = with_gaps(reach_positions([reach], rate=RATE), [("RHand", 1.05, 1.3)])
    bells, v = bells_of(ds)
    # before the gap: departure, peak, cut by the gap (edge); after: decelerating only
    assert len(bells) == 1
    bell = bells.iloc[0]
    assert (bell.start_kind, bell.end_kind) == ("rest-end", "edge")
    assert bell.end == pytest.approx(1.04)
    # the odd extension at the cut holds the velocity, so the filtered peak drifts towards
    # the edge by 3 frames (true peak at 1.0 s) but keeps its speed
    assert 1.0 <= bell.middle <= 1.04
    assert bell.peak_speed == pytest.approx(reach.peak_speed, rel=0.01)
    assert bells_of(ds, edges=False)[0].empty  # without edges the cut bell is not closed


def test_a_short_gap_is_bridged_and_changes_nothing():
    reaches = [Reach(0.5, 0.8), Reach(2.0, 0.8, (-0.2, 0.1, 0.0))]
    ds = reach_positions(reaches, rate=RATE)
    reference, _ = bells_of(ds)
    bridged, _ = bells_of(with_gaps(ds, [("RHand", 0.85, 0.93), ("RHand", 1.6, 1.7)]))
    pd.testing.assert_frame_equal(
        bridged[["start_index", "middle_index", "end_index"]],
        reference[["start_index", "middle_index", "end_index"]],
    )
    np.testing.assert_allclose(bridged.distance, reference.distance, rtol=2e-3)


def test_parent_and_child_moving_together_have_the_same_bells():
    reaches = [
        Reach(0.5, 0.8, joints=("RElbow", "RHand")),
        Reach(2.0, 0.6, (0, 0, 0.2), ("RHand",)),
    ]
    ds = reach_positions(reaches, rate=RATE, joints=("RElbow", "RHand"))
    bells, _ = bells_of(ds)
    elbow, hand = bells[bells.joint == "RElbow"], bells[bells.joint == "RHand"]
    assert len(elbow) == 1 and len(hand) == 2
    cols = ["start_index", "middle_index", "end_index", "distance"]
    np.testing.assert_allclose(elbow[cols].to_numpy(), hand[cols].to_numpy()[:1])
    assert bells.joint.tolist() == ["RElbow", "RHand", "RHand"]  # sorted by joint, start


def test_bells_never_span_nan_even_from_a_hand_made_table():
    s = np.concatenate([np.linspace(0, 1, 50), np.linspace(1, 0, 50)])
    s[70:75] = np.nan
    v = xr.DataArray(s[:, None], dims=("time", "marker"),
                     coords={"time": np.arange(100) / RATE, "marker": ["A"]})  # fmt: skip
    table = pd.DataFrame(
        {"joint": "A", "index": [0, 49, 99], "time": [0.0, 0.49, 0.99],
         "kind": ["edge", "max", "edge"], "speed": [0.0, 1.0, 0.0]}
    )  # fmt: skip
    assert find_bells(table, v).empty
    ok = find_bells(table.assign(index=[0, 49, 69]), v)
    assert len(ok) == 1 and ok.distance.item() == pytest.approx(np.trapezoid(s[:70], dx=0.01))


def test_inputs_are_checked_and_not_mutated():
    ds = reach_positions([Reach(0.5, 0.8)], rate=RATE)
    v = speed(ds)
    ext = find_extrema(v)
    ext_before, v_before = ext.copy(), v.copy(deep=True)
    bells = find_bells(ext, v)
    pd.testing.assert_frame_equal(ext, ext_before)
    xr.testing.assert_identical(v, v_before)
    # the columns are read from a copy without the attrs; the table's own stay, and the
    # bells get a copy of them
    assert ext.attrs == ext_before.attrs and "rest_speed_by_joint" in ext.attrs
    assert bells.attrs == ext.attrs and bells.attrs is not ext.attrs
    with pytest.raises(MissingMarkersError, match="LHand"):
        find_bells(ext.assign(joint="LHand"), v)
    with pytest.raises(ValidationError, match="kind"):
        find_bells(ext.drop(columns="kind"), v)
    with pytest.raises(ValidationError, match="outside"):
        find_bells(ext.assign(index=ext["index"] + 1000), v)


# --- the known-answer factories and scoring (kinelab.synthetic.reaches) -------------------------


def test_minimum_jerk_factories():
    t = np.linspace(0.0, 1.0, 101)
    x = minimum_jerk(t, 0.0, 1.0, [0, 0, 0], [0.3, 0.4, 0.0])
    np.testing.assert_allclose(x[[0, 50, 100]], [[0, 0, 0], [0.15, 0.2, 0], [0.3, 0.4, 0]])
    v = minimum_jerk_speed(t, 0.0, 1.0, 0.5)
    np.testing.assert_allclose(np.gradient(np.linalg.norm(x, axis=1), t)[1:-1], v[1:-1], atol=2e-3)
    assert v.max() == pytest.approx(1.875 * 0.5)
    assert Reach(0.0, 1.0, (0.3, 0.4, 0.0)).peak_speed == pytest.approx(0.9375)


def test_score_boundaries_matches_one_to_one_within_tolerance():
    s = score_boundaries([1.0, 1.02, 2.0, 5.0], [1.01, 2.09, 3.0], tolerance=0.1)
    # 1.0 and 1.02 both near 1.01: only one may match; 2.0 matches 2.09; 5.0 and 3.0 not
    assert (s["n_matched"], s["n_found"], s["n_truth"]) == (2, 4, 3)
    assert s["precision"] == 0.5 and s["recall"] == pytest.approx(2 / 3)
    assert s["f1"] == pytest.approx(2 * 0.5 * (2 / 3) / (0.5 + 2 / 3))
    assert s["mean_abs_error"] == pytest.approx((0.01 + 0.09) / 2)
    # greedy on sorted times is optimal in count: chained near-misses all match
    chain = score_boundaries([0.0, 0.1, 0.2, 0.3], [0.05, 0.15, 0.25, 0.35], tolerance=0.06)
    assert chain["n_matched"] == 4
    assert score_boundaries([], [], 0.1)["f1"] == 1.0  # nothing to find, nothing found
    none_found = score_boundaries([], [1.0], 0.1)
    assert (none_found["precision"], none_found["recall"], none_found["f1"]) == (1.0, 0.0, 0.0)
    assert score_boundaries([3.0, 1.0], [1.05, 2.95], 0.1)["n_matched"] == 2  # any order


def test_boundary_times_and_with_gaps():
    bells = pd.DataFrame(
        {"joint": ["A", "A", "B"], "start": [0.0, 1.0, 0.5], "end": [1.0, 2.0, 0.7]}
    )
    np.testing.assert_array_equal(boundary_times(bells, joint="A"), [0.0, 1.0, 2.0])
    ds = reach_positions([Reach(0.5, 0.8)], rate=RATE, joints=("A", "B"), units="mm")
    gappy = with_gaps(ds, [("B", 0.2, 0.3)])
    missing = gappy.position.isnull().any("axis")
    assert int(missing.sel(marker="B").sum()) == 10 and int(missing.sel(marker="A").sum()) == 0
    assert gappy.attrs == ds.attrs and not ds.position.isnull().any()


# --- real recordings: hand-labelled pick-and-place reaches ------------------------------


def _vmci_hand(run):
    """Hand speed (centroid of the three hand markers) and labelled boundaries (s)."""
    from kinelab.io import load

    path = shared_file(f"vMCI_segmentation/subject1_run{run}.tsv")
    with pytest.warns(KinelabWarning, match="NO_OF_FRAMES"):  # exports are trimmed
        ds = load(path)
    hand = ds.position.sel(marker=["Hand top", "Hand right", "Hand left"]).mean("marker")
    joints = make_positions(hand.values[:, None, :], ["Hand"], ds.attrs["rate"], units="mm")
    labels = json.loads(path.with_name(f"subject1_run{run}_manually_segmented.json").read_text())
    top = [lab for lab in labels if not lab["label"].endswith("_part")]
    frames = {
        f - ds.attrs["first_frame"] for lab in top for f in (lab["start index"], lab["end index"])
    }
    return speed(joints), np.array(sorted(frames)) / ds.attrs["rate"]


@pytest.mark.shared_data
def test_vmci_labelled_boundaries_are_recovered_with_the_default_thresholds():
    found_default, found_low = [], []
    for run in range(1, 10):
        v, truth = _vmci_hand(run)
        for rest, out in ((None, found_default), (0.02, found_low)):
            kw = {} if rest is None else {"rest_speed": rest}
            bells = find_bells(find_extrema(v, **kw), v)
            out.append(score_boundaries(boundary_times(bells), truth, tolerance=0.15))

    def total(scores):
        m, f, g = (sum(s[k] for s in scores) for k in ("n_matched", "n_found", "n_truth"))
        return m / f, m / g

    precision, recall = total(found_default)
    assert sum(s["n_truth"] for s in found_default) == 96
    assert recall >= 0.8 and precision >= 0.5  # measured 0.85 and 0.59
    # 20 mm/s finds the arrivals late, after the hand's creeping phase: recall 0.62
    assert total(found_low)[1] < recall - 0.1

"""Promise 4 and properties of the method on small synthetic recordings.

Properties (hypothesis, random minimum-jerk reaches with noise and gaps): bells never
overlap within a joint; start < middle < end; kept + removed = all bells, and
``dependent_on`` is empty exactly for kept bells; the result does not depend on the order of
the markers, on mm vs m, or on where the recording starts (slicing off leading frames
shifts every bell away from the cut by exactly that time). Degenerate signals: all-NaN
joints, a joint whose markers are missing, constant positions, 1, 2 and too few frames for
the filter, huge coordinates, non-finite rates: never a crash, always a clear error or the
documented fallback.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kinelab
from kinelab import KinelabError, KinelabWarning, MissingMarkersError, ValidationError
from kinelab.synthetic.reaches import Reach, reach_positions, with_gaps

JOINTS = ["RHand", "LHand", "Head", "RElbow"]
RATES = [60.0, 100.0, 120.0]
PROPERTY_SETTINGS = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


@st.composite
def recordings(draw, gaps: bool = True):
    """A 4-8 s recording of 1-3 joints making 1-5 noisy minimum-jerk reaches."""
    joints = draw(st.lists(st.sampled_from(JOINTS), min_size=1, max_size=3, unique=True))
    duration = draw(st.floats(4.0, 8.0))
    reaches = []
    for _ in range(draw(st.integers(1, 5))):
        t0 = draw(st.floats(0.2, duration - 1.0))
        length = draw(st.floats(0.3, min(1.5, duration - t0 - 0.1)))
        move = draw(st.tuples(*[st.floats(-0.4, 0.4)] * 3))
        if math.hypot(*move) < 0.05:
            move = (0.1, 0.0, 0.0)
        who = tuple(draw(st.lists(st.sampled_from(joints), min_size=1, unique=True)))
        reaches.append(Reach(t0, length, move, who))
    ds = reach_positions(
        reaches,
        rate=draw(st.sampled_from(RATES)),
        duration=duration,
        joints=joints,
        noise=0.0005,  # 0.5 mm: no two joints have exactly equal speeds
        seed=draw(st.integers(0, 1000)),
    )
    if gaps and draw(st.booleans()):
        holes = []
        for _ in range(draw(st.integers(1, 3))):
            start = draw(st.floats(0.0, duration))
            holes.append((draw(st.sampled_from(joints)), start, start + draw(st.floats(0.01, 0.5))))
        ds = with_gaps(ds, holes)
    return ds


def _segment(ds, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error", KinelabWarning)  # no warning expected on clean input
        return kinelab.segment(ds, **kw)


def _table(seg) -> pd.DataFrame:
    cols = [
        "joint",
        "start",
        "middle",
        "end",
        "start_index",
        "middle_index",
        "end_index",
        "kept",
        "dependent_on",
    ]
    return seg.bells[cols].sort_values(["joint", "start"]).reset_index(drop=True)


@PROPERTY_SETTINGS
@given(ds=recordings())
def test_bells_are_ordered_disjoint_and_accounted_for(ds):
    seg = _segment(ds)
    bells = seg.bells
    assert (bells["start"] < bells["middle"]).all() and (bells["middle"] < bells["end"]).all()
    assert (bells["start_index"] < bells["middle_index"]).all()
    assert (bells["middle_index"] < bells["end_index"]).all()
    for joint, rows in bells.groupby("joint"):
        rows = rows.sort_values("start")
        assert (rows["start"].to_numpy()[1:] >= rows["end"].to_numpy()[:-1]).all(), (
            f"overlapping bells for {joint}:\n{rows}"
        )
    kept = bells["kept"].to_numpy(dtype=bool)
    assert len(seg.segments) + int((~kept).sum()) == len(bells)
    assert ((bells["dependent_on"] == "") == kept).all()
    assert set(bells.loc[~kept, "dependent_on"]) <= set(seg.joint_names)
    assert set(bells["joint"]) <= set(seg.joint_names)
    # Bells lie inside the recording, on its time grid.
    t = ds["time"].values
    assert bells["start"].ge(t[0]).all() and bells["end"].le(t[-1]).all()
    np.testing.assert_allclose(bells["start"], t[bells["start_index"]], rtol=0, atol=1e-9)


@PROPERTY_SETTINGS
@given(ds=recordings(), data=st.data())
def test_marker_order_does_not_matter(ds, data):
    perm = data.draw(st.permutations(range(ds.sizes["marker"])))
    shuffled = ds.isel(marker=list(perm))
    a, b = _table(_segment(ds)), _table(_segment(shuffled))
    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=0, atol=1e-9)


@PROPERTY_SETTINGS
@given(ds=recordings())
def test_millimetres_or_metres_give_the_same_bells(ds):
    a = _table(_segment(ds))
    b = _table(_segment(kinelab.to_units(ds, "mm")))
    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=0, atol=1e-9)


@PROPERTY_SETTINGS
@given(ds=recordings(gaps=False), data=st.data())
def test_slicing_off_leading_frames_shifts_bells_exactly(ds, data):
    rate = float(ds.attrs["rate"])
    k = data.draw(st.integers(1, int(rate)))  # up to 1 s cut
    values = ds["position"].values
    markers = [str(m) for m in ds["marker"].values]
    cut = kinelab.make_positions(
        values[k:], markers, rate, units=ds.attrs["units"], attrs={"kind": "joints"}
    )
    # Fixed thresholds: "auto" calibrates them on the whole recording, so cutting frames may
    # change them (by design); placement and merging must still only shift.
    fixed = {"rest_speed": 0.05, "min_distance": 0.02}
    a, b = _table(_segment(ds, **fixed)), _table(_segment(cut, **fixed))
    shift = k / rate
    margin = 1.5  # s after the cut: filter start-up and edge bells differ, nothing else
    far_a = a[a["start"] >= shift + margin].reset_index(drop=True)
    far_b = b[b["start"] + shift >= shift + margin].reset_index(drop=True)
    far_b = far_b.assign(
        start=far_b["start"] + shift,
        middle=far_b["middle"] + shift,
        end=far_b["end"] + shift,
        start_index=far_b["start_index"] + k,
        middle_index=far_b["middle_index"] + k,
        end_index=far_b["end_index"] + k,
    )
    # Verdicts of bells that overlap one that started before the margin may differ.
    early = pd.concat(
        [
            a[a["start"] < shift + margin],
            b.assign(end=b["end"] + shift)[b["start"] + shift < shift + margin],
        ]
    )
    horizon = early["end"].max() if len(early) else -np.inf
    keep_a, keep_b = far_a["start"] > horizon, far_b["start"] > horizon
    cols = ["joint", "start", "middle", "end", "start_index", "middle_index", "end_index"]
    pd.testing.assert_frame_equal(far_a[cols], far_b[cols], check_exact=False, rtol=0, atol=1e-9)
    verdict = ["kept", "dependent_on"]
    assert far_a.loc[keep_a, verdict].values.tolist() == far_b.loc[keep_b, verdict].values.tolist()


# ----------------------------------------------------------------------- degenerate signals


def _two_reaches(**kw):
    return reach_positions(
        [
            Reach(0.5, 1.0, (0.3, 0.0, 0.0), ("RHand",)),
            Reach(2.0, 0.8, (0.0, 0.2, 0.0), ("LHand",)),
        ],
        joints=["RHand", "LHand", "Head"],
        duration=4.0,
        noise=0.0005,
        **kw,
    )


def _joints(values, markers, rate=100.0, units="m"):
    return kinelab.make_positions(values, markers, rate, units=units, attrs={"kind": "joints"})


def test_all_nan_joint_is_skipped_and_others_unchanged():
    ds = _two_reaches()
    values = ds["position"].values.copy()
    values[:, 1] = np.nan  # LHand never seen
    seg = _segment(_joints(values, ["RHand", "LHand", "Head"]))
    assert seg.speed.sel(marker="LHand").isnull().all()
    assert "LHand" not in set(seg.bells["joint"])
    alone = _segment(ds.isel(marker=[0, 2]))
    pd.testing.assert_frame_equal(
        _table(seg)[["joint", "start", "end"]], _table(alone)[["joint", "start", "end"]]
    )


def test_every_joint_nan_gives_no_bells():
    ds = _two_reaches()
    seg = _segment(_joints(np.full(ds["position"].shape, np.nan), ["RHand", "LHand", "Head"]))
    assert len(seg.bells) == 0 and seg.attention_at(1.0) == []


def test_joint_with_missing_markers_is_skipped_with_a_warning():
    rec = kinelab.synthetic_dancer(duration=5.0, rate=100.0, seed=3)
    markers = [m for m in rec.positions["marker"].values if not str(m).startswith("RWR")]
    with pytest.warns(KinelabWarning, match=r"RWrist \(missing RWRA, RWRB\)"):
        seg = kinelab.segment(rec.positions.sel(marker=markers))
    assert not {"RElbow", "RWrist", "RHand"} & set(seg.joint_names)
    assert {"LHand", "Head", "Pelvis"} <= set(seg.joint_names)


def test_no_marker_of_the_model_is_a_clear_error():
    rec = kinelab.synthetic_dancer(duration=5.0, rate=100.0, seed=3)
    with pytest.raises(MissingMarkersError, match="missing marker"):
        kinelab.segment(rec.positions.isel(marker=[0]), model="plug-in-gait")


def test_constant_positions_give_no_bells():
    seg = _segment(_joints(np.full((400, 2, 3), 1.25), ["RHand", "Head"]))
    assert len(seg.bells) == 0
    np.testing.assert_allclose(seg.speed.values, 0.0, atol=1e-12)


@pytest.mark.parametrize("n_frames", [1, 2, 3, 5, 8])
def test_recordings_shorter_than_the_filter_fall_back_to_no_speed(n_frames):
    """Documented fallback (kinelab.speed.speed Notes, step 4): runs shorter than
    max(3, ceil(0.5 rate / cutoff)) samples (9 at 100 Hz, 6 Hz) are left NaN: no bells."""
    ds = _two_reaches()
    seg = _segment(_joints(ds["position"].values[:n_frames], ["RHand", "LHand", "Head"]))
    assert seg.speed.sizes["time"] == n_frames
    assert seg.speed.isnull().all()
    assert len(seg.bells) == 0


def test_huge_coordinates_give_the_same_bells():
    ds = _two_reaches()
    mm = kinelab.to_units(ds, "mm")
    far = _joints(mm["position"].values + 1e12, ["RHand", "LHand", "Head"], units="mm")
    pd.testing.assert_frame_equal(
        _table(_segment(mm)), _table(_segment(far)), check_exact=False, rtol=0, atol=1e-9
    )


@pytest.mark.parametrize("scale", [1e100, 1e300, 1e306])
def test_absurd_coordinates_never_crash(scale):
    """Far beyond any lab (1e300 m): a clear error or a result, never another exception."""
    ds = _two_reaches()
    absurd = _joints(ds["position"].values * scale, ["RHand", "LHand", "Head"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy overflow notices
        try:
            seg = kinelab.segment(absurd)
        except KinelabError as exc:
            assert "\n" not in str(exc)
            return
    assert (seg.bells["start"] < seg.bells["end"]).all()


@pytest.mark.parametrize("rate", [math.inf, -math.inf, math.nan, 0.0, -100.0])
def test_non_finite_or_non_positive_rates_are_refused(rate):
    ds = _two_reaches()
    with pytest.raises(ValidationError, match="rate"):
        _joints(ds["position"].values, ["RHand", "LHand", "Head"], rate=rate)
    bad = ds.copy()
    bad.attrs["rate"] = rate
    with pytest.raises(ValidationError, match="rate"):
        kinelab.segment(bad)


@pytest.mark.parametrize("rate", [1e-3, 5.0])
def test_rates_too_low_for_the_filter_are_a_clear_error(rate):
    ds = _two_reaches()
    slow = _joints(ds["position"].values, ["RHand", "LHand", "Head"], rate=rate)
    with pytest.raises(KinelabError, match="Nyquist"):
        kinelab.segment(slow)

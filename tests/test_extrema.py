"""Tests of kinelab.extrema.find_extrema: rules, merging, edges, NaN, table contract."""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from kinelab.errors import KinelabError, ValidationError
from kinelab.extrema import EXTREMA_COLUMNS, PAPER
from kinelab.extrema import find_extrema as _find_extrema
from kinelab.speed import speed
from kinelab.synthetic.reaches import Reach, reach_positions, reach_speed

# These tests pin the rules of the paper's method (Osaki et al. 2000 with fixed thresholds,
# boundaries at the threshold crossing): kinelab.extrema.PAPER. The self-calibrating
# defaults are tested in tests/test_onset_protocol.py.
find_extrema = functools.partial(_find_extrema, **PAPER)

RATE = 100.0


def as_speed(*columns, names=None, rate=RATE):
    """Speed DataArray (m/s) from 1-D arrays, one per joint."""
    values = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    names = names or [f"J{k}" for k in range(values.shape[1])]
    t = np.arange(values.shape[0]) / rate
    return xr.DataArray(
        values,
        dims=("time", "marker"),
        coords={"time": t, "marker": names},
        name="speed",
        attrs={"units": "m/s", "rate": rate, "source": "test"},
    )


def knots(times, values, duration=2.0, rate=RATE):
    """Piecewise-linear speed through (time, value) knots, sampled at ``rate``."""
    t = np.arange(int(round(duration * rate))) / rate
    return np.interp(t, times, values)


def kinds(table, joint=None):
    rows = table if joint is None else table[table.joint == joint]
    return rows["kind"].tolist()


def test_one_reach_rest_max_rest_at_the_true_frames():
    reach = Reach(0.5, 1.0, (0.3, 0.0, 0.0))
    ds = reach_positions([reach], rate=RATE)
    ext = find_extrema(speed(ds))
    assert kinds(ext) == ["edge", "rest-end", "max", "rest-start", "edge"]
    truth = reach_speed([reach], ds.time.values, "RHand")
    moving = np.flatnonzero(truth >= 0.05)
    by_kind = ext.set_index("kind")["index"]
    assert abs(by_kind["rest-end"] - (moving[0] - 1)) <= 1  # last frame at rest
    assert abs(by_kind["rest-start"] - (moving[-1] + 1)) <= 1  # first frame at rest again
    assert abs(by_kind["max"] - 100) <= 1
    assert list(ext.columns) == list(EXTREMA_COLUMNS)
    assert ext["index"].dtype == np.int64
    assert ext.attrs["rest_speed"] == 0.05 and ext.attrs["min_distance"] == 0.02
    assert ext.attrs["edges"] is True and ext.attrs["rate"] == RATE


def test_a_pause_gives_an_arrival_and_a_departure_not_a_minimum():
    ds = reach_positions([Reach(0.5, 0.8), Reach(2.0, 0.8, (-0.2, 0.1, 0.0))], rate=RATE)
    ext = find_extrema(speed(ds))
    assert kinds(ext) == [
        "edge", "rest-end", "max", "rest-start", "rest-end", "max", "rest-start", "edge",
    ]  # fmt: skip
    arrival, departure = ext["index"].iloc[3], ext["index"].iloc[4]
    assert arrival < departure  # two boundaries, the pause between them


def test_plateaus_give_one_extremum_at_their_middle():
    s = [0.1, 0.2, 0.3, 0.3, 0.3, 0.2, 0.1, 0.1, 0.1, 0.1, 0.2, 0.3, 0.3, 0.2]
    ext = find_extrema(as_speed(s), min_distance=0.0)
    assert kinds(ext) == ["edge", "max", "min", "max", "edge"]
    assert ext["index"].tolist() == [0, 3, 7, 11, 13]  # floor of the middle, as find_peaks


def test_a_small_wiggle_is_merged_by_the_spatial_criterion():
    t = np.arange(300) / RATE
    bell = np.where((t > 1.0) & (t < 2.0), 0.5 * np.sin(np.pi * (t - 1.0)), 0.0)
    wiggle = bell + 0.04 * np.exp(-(((t - 1.7) / 0.02) ** 2))
    raw = find_extrema(as_speed(wiggle), min_distance=0.0)
    assert kinds(raw) == ["edge", "rest-end", "max", "min", "max", "rest-start", "edge"]
    # the dip/peak pair of the wiggle travels less than the default 2 cm
    dip, bump = raw["index"].iloc[3], raw["index"].iloc[4]
    assert 0.005 < np.trapezoid(wiggle[dip : bump + 1], dx=1 / RATE) < 0.02  # 8.8 mm
    merged = find_extrema(as_speed(wiggle))
    assert kinds(merged) == ["edge", "rest-end", "max", "rest-start", "edge"]
    assert merged["index"].iloc[2] == 150  # the larger peak survives
    assert kinds(find_extrema(as_speed(wiggle), min_distance=0.005)) == kinds(raw)


@pytest.mark.parametrize(("m1", "m2", "kept"), [(0.10, 0.11, 100), (0.11, 0.10, 104)])
def test_the_deeper_dip_survives_a_merge(m1, m2, kept):
    # big peak, dip m1, tiny peak, dip m2, big peak: the tiny peak merges away with the
    # shallower of its two dips; the deeper one stays the boundary
    s = knots([0, 0.5, 1.0, 1.02, 1.04, 1.5, 1.99], [0.0, 1.0, m1, 0.12, m2, 1.0, 0.0])
    raw = find_extrema(as_speed(s), min_distance=0.0)
    assert kinds(raw).count("min") == 2 and kinds(raw).count("max") == 3
    ext = find_extrema(as_speed(s))
    assert kinds(ext) == ["edge", "rest-end", "max", "min", "max", "rest-start", "edge"]
    assert ext[ext.kind == "min"]["index"].item() == kept
    assert ext[ext.kind == "max"]["index"].tolist() == [50, 150]


def test_an_edge_acts_as_the_larger_flank_of_a_wiggle():
    # the recording starts during a deceleration (edge at 0.8 m/s) with a small wiggle:
    # the wiggle merges into the unobserved peak before the edge, so there is no max
    s = knots([0, 0.05, 0.07, 0.6], [0.8, 0.5, 0.52, 0.0])
    raw = find_extrema(as_speed(s), min_distance=0.0)
    assert kinds(raw) == ["edge", "min", "max", "rest-start", "edge"]
    assert kinds(find_extrema(as_speed(s))) == ["edge", "rest-start", "edge"]


def test_an_isolated_bump_during_a_pause_is_removed_and_the_pause_stays_one():
    s = knots([0, 0.9, 1.0, 1.1, 2.0], [0.0, 0.0, 0.07, 0.0, 0.0])  # travels 3.5 mm
    assert kinds(find_extrema(as_speed(s), min_distance=0.0)) == [
        "edge", "rest-end", "max", "rest-start", "edge",
    ]  # fmt: skip
    assert kinds(find_extrema(as_speed(s))) == ["edge", "edge"]
    assert kinds(find_extrema(as_speed(s), min_distance=0.003)) == kinds(
        find_extrema(as_speed(s), min_distance=0.0)
    )


def test_movements_cut_by_the_recording_keep_their_boundaries_as_edges():
    # a reach already under way at the first frame, another cut by the last frame
    reaches = [Reach(-0.3, 0.8), Reach(1.4, 1.0, (0, 0.3, 0))]
    ds = reach_positions(reaches, rate=RATE, duration=2.0)
    ext = find_extrema(speed(ds))
    assert kinds(ext) == ["edge", "max", "rest-start", "rest-end", "max", "edge"]
    assert kinds(find_extrema(speed(ds), edges=False)) == ["max", "rest-start", "rest-end", "max"]
    assert find_extrema(speed(ds), edges=False).attrs["edges"] is False


def test_nothing_is_found_across_nan_and_each_run_has_its_edges():
    s = knots([0, 0.5, 0.8, 1.2, 1.5, 2.0], [0.0, 0.6, 0.0, 0.0, 0.6, 0.0])
    s[90:110] = np.nan
    ext = find_extrema(as_speed(s))
    assert kinds(ext) == [
        "edge", "rest-end", "max", "rest-start", "edge", "edge", "rest-end", "max",
        "rest-start", "edge",
    ]  # fmt: skip
    assert ext["index"].tolist()[4:6] == [89, 110]
    assert np.isfinite(ext["speed"]).all()


def test_degenerate_signals():
    n = 50
    speeds = as_speed(
        np.full(n, 0.3), np.zeros(n), np.full(n, np.nan), names=["Const", "Still", "Empty"]
    )
    ext = find_extrema(speeds)
    assert kinds(ext, "Const") == ["edge", "edge"]
    assert kinds(ext, "Still") == ["edge", "edge"]
    assert kinds(ext, "Empty") == []
    assert kinds(find_extrema(as_speed([0.2]))) == ["edge"]
    assert kinds(find_extrema(as_speed([0.2, 0.3]))) == ["edge", "edge"]
    assert kinds(find_extrema(as_speed([0.2, 0.3]), edges=False)) == []
    empty = find_extrema(as_speed([np.nan, np.nan]))
    assert list(empty.columns) == list(EXTREMA_COLUMNS) and len(empty) == 0
    assert empty["index"].dtype == np.int64 and empty["speed"].dtype == np.float64


def test_sorted_by_joint_then_time_and_input_untouched():
    bell = knots([0, 0.5, 1.0, 1.5], [0.0, 0.5, 0.0, 0.0])
    speeds = as_speed(bell, bell[::-1].copy(), names=["b", "a"])
    before = speeds.copy(deep=True)
    ext = find_extrema(speeds)
    assert ext["joint"].tolist() == ["a"] * 5 + ["b"] * 5
    for _, group in ext.groupby("joint"):
        assert group["time"].is_monotonic_increasing
    xr.testing.assert_identical(speeds, before)
    assert isinstance(ext, pd.DataFrame) and ext.index.equals(pd.RangeIndex(len(ext)))


def test_bad_inputs_raise_kinelab_errors():
    good = as_speed(np.zeros(5))
    for kwargs in ({"rest_speed": -0.1}, {"min_distance": float("nan")}, {"rest_speed": "x"}):
        with pytest.raises(KinelabError):
            find_extrema(good, **kwargs)
    with pytest.raises(ValidationError, match="dims"):
        find_extrema(good.T)
    with pytest.raises(ValidationError, match="DataArray"):
        find_extrema(good.to_dataset())
    with pytest.raises(ValidationError, match="negative"):
        find_extrema(as_speed([0.1, -0.1, 0.2]))


def test_memory_layout_of_the_speed_array_does_not_change_the_extrema():
    v = speed(reach_positions([Reach(0.5, 0.8), Reach(1.6, 0.5)], joints=("RElbow", "RHand")))
    c_order = v.copy(data=np.ascontiguousarray(v.values))
    f_order = v.copy(data=np.asfortranarray(v.values))
    table = find_extrema(v)
    assert (table["kind"] == "max").sum() >= 4
    pd.testing.assert_frame_equal(find_extrema(c_order), table)
    pd.testing.assert_frame_equal(find_extrema(f_order), table)


@pytest.mark.parametrize("width", [1, 2, 3, 7, 8])
def test_the_block_median_by_sorting_is_numpys_median_bit_for_bit(width):
    # calibrate_rest's block medians of all joints at once (_rest_speeds) sort each block
    # rather than partition it: the same values, ties included
    from kinelab.extrema import _median_last

    rng = np.random.default_rng(width)
    blocks = np.abs(rng.normal(0.0, 0.05, size=(4, 60, width)))
    blocks[0, :5] = 0.02  # ties
    blocks[1, :5, :1] = 0.0
    assert _median_last(blocks).tobytes() == np.median(blocks, axis=-1).tobytes()


def _mixed_speeds():
    """Six joints: bumps and rests, NaN gaps, runs of 1 and 2 samples, a plateau, > 1 m/s."""
    rng = np.random.default_rng(3)
    t = np.arange(3000) / RATE
    cols = []
    for k in range(5):
        bumps = np.clip(np.sin(2 * np.pi * (0.3 + 0.07 * k) * t + k), 0.0, None) ** 2
        v = (0.15 + 0.35 * k) * bumps + np.abs(rng.normal(0.0, 0.004, t.size))
        if k >= 2:  # the others are one run each
            v[400 + 50 * k : 430 + 50 * k] = np.nan  # a gap
            v[1000], v[1002], v[1005] = np.nan, np.nan, np.nan  # runs of one and two samples
            v[1001], v[1003:1005] = 0.3, (0.3, 0.0001)
            v[1990], v[2060] = np.nan, np.nan
        v[2000:2050] = 0.5 + 6e-10 * (-1.0) ** np.arange(50)  # plateaus with float ripple
        v[2500:2550] = 0.9 + 6e-10 * (-1.0) ** np.arange(50)
        cols.append(v)
    cols.append(np.full(t.size, np.nan))  # never seen
    return as_speed(*cols, names=["wrist", "elbow", "head", "knee", "ankle", "lost"])


@pytest.mark.parametrize(
    "settings",
    [{}, PAPER, {"placement": "floor"}, {"knee_shape": 0.5}, {"edges": False}],
    ids=["default", "paper", "floor", "shape", "no-edges"],
)
@pytest.mark.parametrize("batch", [1, 10**9])
def test_joints_found_together_equal_each_joint_alone(settings, batch, monkeypatch):
    # the joints' runs are one array, each rule one pass over it: no rule may look across
    # a run's end (into a gap or the next joint), whatever the number of joints per pass
    import kinelab.extrema as module

    monkeypatch.setattr(module, "_BATCH_SAMPLES", batch)
    v = _mixed_speeds()
    noise = {name: 0.004 for name in v.marker.values}
    together = _find_extrema(v, noise_speed=noise, **settings)
    alone = [
        _find_extrema(v.isel(marker=[j]), noise_speed=noise, **settings)
        for j in np.argsort(v.marker.values)
    ]
    expected = pd.concat(alone, ignore_index=True).astype(together.dtypes.to_dict())
    assert len(together) > 100
    pd.testing.assert_frame_equal(together, expected, check_exact=True)
    for key in ("rest_speed_by_joint", "min_distance_by_joint", "pause_speed_by_joint"):
        joined = {k: x for part in alone for k, x in part.attrs[key].items()}
        assert together.attrs[key] == joined


@pytest.mark.parametrize(
    "settings", [{}, {"placement": "floor"}, {"knee_shape": 0.5}], ids=["default", "floor", "shape"]
)
def test_each_run_of_a_joint_gives_the_extrema_it_gives_alone(settings):
    # with fixed thresholds, the extrema of a joint with gaps are those of each of its runs
    # on its own (runs of 1 and 2 samples, a run whose own peak is below 1 m/s while the
    # joint's is above: the plateau threshold is the run's)
    v = _mixed_speeds().sel(marker=["ankle"])
    fixed = dict(settings, rest_speed=0.05, min_distance=0.02, noise_speed={"ankle": 0.004})
    whole = _find_extrema(v, **fixed)
    finite = np.isfinite(v.values[:, 0])
    edges = np.diff(np.concatenate(([0], finite.view(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    assert {1, 2} <= set((stops - starts).tolist())
    parts = []
    for a, b in zip(starts, stops, strict=True):
        part = _find_extrema(v.isel(time=slice(a, b)), **fixed)
        parts.append(part.assign(index=part["index"] + a))
    expected = pd.concat(parts, ignore_index=True).astype(whole.dtypes.to_dict())
    pd.testing.assert_frame_equal(whole, expected, check_exact=True)

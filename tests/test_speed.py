"""Tests of kinelab.speed.speed: units, filtering, gaps, runs, purity."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from kinelab.errors import KinelabError, ValidationError
from kinelab.model.positions import make_positions
from kinelab.speed import speed, valid_runs
from kinelab.synthetic.reaches import Reach, reach_positions, reach_speed, with_gaps

# the module (kinelab.speed is also the function, which `import ... as` would give)
kinematics = importlib.import_module("kinelab.speed")

REACH = Reach(0.5, 1.0, (0.3, 0.1, 0.0))


def test_constant_velocity_is_exact_up_to_the_edges():
    t = np.arange(200) / 100.0
    xyz = np.zeros((200, 1, 3))
    xyz[:, 0, 0] = 250.0 * t  # mm
    xyz[:, 0, 1] = -100.0 * t
    v = speed(make_positions(xyz, ["A"], rate=100.0, units="mm"))
    assert v.name == "speed" and v.dims == ("time", "marker")
    assert v.dtype == np.float64
    # Padding of 3 cut-off periods: no start-up transient even at the run's ends.
    np.testing.assert_allclose(v.values[:, 0], np.hypot(0.25, 0.1), atol=1e-5)


def test_minimum_jerk_speed_matches_the_analytic_bell():
    ds = reach_positions([REACH], rate=100.0)
    v = speed(ds).values[:, 0]
    truth = reach_speed([REACH], ds.time.values, "RHand")
    # 6 Hz keeps the bell: peak within 0.1 %, everywhere within 3 mm/s.
    assert v.max() == pytest.approx(REACH.peak_speed, rel=1e-3)
    assert np.abs(v - truth).max() < 0.003
    assert int(np.argmax(v)) == 100


def test_speed_in_metres_per_second_for_mm_and_m_input():
    v_m = speed(reach_positions([REACH], units="m"))
    v_mm = speed(reach_positions([REACH], units="mm"))
    np.testing.assert_allclose(v_mm.values, v_m.values, rtol=1e-12, atol=1e-12)
    assert v_mm.attrs["units"] == v_m.attrs["units"] == "m/s"


def test_attrs_record_the_parameters():
    ds = reach_positions([REACH], rate=120.0)
    v = speed(ds, cutoff=8.0, order=4, max_gap=0.05)
    assert v.attrs["rate"] == 120.0
    assert v.attrs["cutoff"] == 8.0
    assert v.attrs["order"] == 4
    assert v.attrs["max_gap"] == 0.05
    assert v.attrs["min_run"] == 8  # ceil(0.5 * 120 / 8)
    assert v.attrs["source"] == "synthetic"
    assert speed(ds, cutoff=None).attrs["cutoff"] == "none"
    for value in v.attrs.values():  # netCDF-friendly
        assert isinstance(value, str | int | float) and not isinstance(value, bool)


def test_filter_removes_differentiated_noise():
    # 1 mm white noise at 100 Hz on a still marker: the Notes' numbers.
    rng = np.random.default_rng(0)
    ds = make_positions(rng.normal(0.0, 1.0, (6000, 1, 3)), ["A"], rate=100.0, units="mm")
    raw = speed(ds, cutoff=None).values[:, 0]
    filtered = speed(ds).values[:, 0]
    assert 0.09 < raw.mean() < 0.13  # measured 0.113 m/s
    assert filtered.mean() < 0.012  # measured 0.0104 m/s
    assert np.percentile(filtered, 95) < 0.02  # measured 0.0187 m/s


def test_short_gap_is_bridged_close_to_the_gap_free_speed():
    ds = reach_positions([REACH], rate=100.0)
    reference = speed(ds).values[:, 0]
    # A 10-frame (0.1 s) gap at the steepest acceleration, and one at the peak.
    for start, bound in ((0.7, 0.035), (0.95, 0.005)):
        gappy = with_gaps(ds, [("RHand", start, start + 0.1)])
        assert int(gappy.position.isnull().any("axis").sum()) == 10
        v = speed(gappy).values[:, 0]
        assert np.isfinite(v).all()
        assert np.abs(v - reference).max() < bound  # measured 0.030, 0.0015 m/s
        far = np.abs(ds.time.values - (start + 0.05)) > 0.4
        assert np.abs(v - reference)[far].max() < 2e-3


def test_long_gap_splits_and_stays_nan():
    ds = reach_positions([REACH], rate=100.0)
    gappy = with_gaps(ds, [("RHand", 0.9, 1.01)])  # 11 frames > 0.1 s
    v = speed(gappy).values[:, 0]
    t = ds.time.values
    inside = (t >= 0.9 - 1e-9) & (t < 1.01 - 1e-9)
    assert np.isnan(v[inside]).all() and inside.sum() == 11
    assert np.isfinite(v[~inside]).all()
    # max_gap=0.11 bridges the same gap
    assert np.isfinite(speed(gappy, max_gap=0.11).values).all()


def test_filter_never_crosses_a_long_gap():
    ds = with_gaps(reach_positions([REACH], rate=100.0), [("RHand", 0.9, 1.2)])
    xyz = ds.position.values.copy()
    xyz[120:, 0, :] += np.random.default_rng(3).normal(0.0, 0.05, (xyz.shape[0] - 120, 3))
    xyz[150:, 0, 0] += 0.2  # a jump after the gap too
    altered = make_positions(xyz, ["RHand"], rate=100.0, units="m")
    before = speed(ds).values[:90, 0]
    np.testing.assert_array_equal(speed(altered).values[:90, 0], before)
    assert np.isfinite(before).all()


def test_no_extrapolation_at_the_ends_and_partial_nan_frames_are_missing():
    ds = reach_positions([REACH], rate=100.0)
    xyz = ds.position.values.copy()
    xyz[:3, 0, :] = np.nan  # short leading gap: never extrapolated
    xyz[-2:, 0, 1] = np.nan  # one axis missing is a missing frame
    v = speed(make_positions(xyz, ["RHand"], 100.0, units="m")).values[:, 0]
    assert np.isnan(v[:3]).all() and np.isnan(v[-2:]).all()
    assert np.isfinite(v[3:-2]).all()


def test_runs_too_short_to_filter_are_nan():
    rate = 100.0
    ds = reach_positions([REACH], rate=rate)
    xyz = ds.position.values.copy()
    xyz[50:70] = np.nan
    xyz[75:95] = np.nan  # leaves an island of 5 frames (70..74) < min_run = 9
    xyz[120:140] = np.nan
    xyz[149:160] = np.nan  # island 140..148: 9 frames = min_run, kept
    v = speed(make_positions(xyz, ["RHand"], rate, units="m"))
    assert v.attrs["min_run"] == 9
    assert np.isnan(v.values[70:75, 0]).all()
    assert np.isfinite(v.values[140:149, 0]).all()


@pytest.mark.parametrize("n_frames", [1, 2, 5])
def test_tiny_recordings_give_nan_not_a_crash(n_frames):
    ds = make_positions(np.zeros((n_frames, 2, 3)), ["A", "B"], rate=100.0)
    v = speed(ds)
    assert v.shape == (n_frames, 2)
    assert np.isnan(v.values).all()


def test_all_nan_joint_does_not_disturb_the_others():
    ds = reach_positions([REACH], rate=100.0, joints=("RElbow", "RHand"))
    xyz = ds.position.values.copy()
    xyz[:, 0, :] = np.nan
    v = speed(make_positions(xyz, ["RElbow", "RHand"], 100.0, units="m"))
    assert np.isnan(v.sel(marker="RElbow")).all()
    np.testing.assert_array_equal(v.sel(marker="RHand").values, speed(ds).values[:, 1])


def test_grouped_and_blocked_processing_equals_one_joint_at_a_time(monkeypatch):
    names = [f"J{k}" for k in range(7)]
    ds = reach_positions([REACH, Reach(2.0, 0.6, (0.0, 0.2, 0.1))], rate=100.0, joints=names)
    gaps = [("J1", 0.7, 0.75), ("J2", 1.0, 1.5), ("J3", 1.0, 1.5), ("J4", 0.0, 0.3)]
    gaps += [("J5", 2.1, 2.15), ("J5", 2.3, 2.6), ("J6", 0.4, 0.45)]
    gappy = with_gaps(ds, gaps)
    together = speed(gappy)
    monkeypatch.setattr(kinematics, "_BLOCK_VALUES", 1)  # one joint per block
    for name in names:
        alone = speed(gappy.sel(marker=[name]))
        np.testing.assert_allclose(together.sel(marker=name), alone.sel(marker=name), atol=1e-12)
    np.testing.assert_allclose(speed(gappy).values, together.values, atol=1e-12)


def test_input_is_never_mutated():
    ds = with_gaps(reach_positions([REACH], units="mm"), [("RHand", 0.7, 0.75)])
    before = ds.copy(deep=True)
    speed(ds)
    xr.testing.assert_identical(ds, before)


def test_bad_parameters_raise_kinelab_errors():
    ds = reach_positions([REACH], rate=100.0)
    for kwargs in (
        {"cutoff": 50.0},
        {"cutoff": 0.0},
        {"cutoff": "fast"},
        {"order": 0},
        {"order": 2.5},
        {"max_gap": -1.0},
        {"max_gap": float("nan")},
    ):
        with pytest.raises(KinelabError):
            speed(ds, **kwargs)
    with pytest.raises(ValidationError):
        speed(xr.Dataset())


def test_valid_runs():
    starts, stops = valid_runs(np.array([True, True, False, False, True, False, True]))
    assert starts.tolist() == [0, 4, 6] and stops.tolist() == [2, 5, 7]
    assert [a.size for a in valid_runs(np.zeros(0, dtype=bool))] == [0, 0]


@settings(max_examples=40, deadline=None)
@given(
    arrays(
        np.float64,
        st.tuples(st.integers(1, 60), st.integers(1, 3), st.just(3)),
        elements=st.one_of(st.floats(-2000, 2000), st.just(np.nan)),
    ),
    st.sampled_from([None, 6.0, 20.0]),
)
def test_speed_is_non_negative_or_nan(xyz, cutoff):
    ds = make_positions(xyz, [f"M{k}" for k in range(xyz.shape[1])], rate=50.0, units="mm")
    v = speed(ds, cutoff=cutoff).values
    assert v.shape == xyz.shape[:2]
    assert not np.isinf(v).any()
    assert (v[np.isfinite(v)] >= 0).all()
    # never extrapolated: no speed before a joint's first or after its last valid frame
    valid = np.isfinite(xyz).all(axis=2)
    for m in range(xyz.shape[1]):
        seen = np.flatnonzero(valid[:, m])
        outside = np.ones(xyz.shape[0], dtype=bool)
        if seen.size:
            outside[seen[0] : seen[-1] + 1] = False
        assert np.isnan(v[outside, m]).all()


def test_dask_backed_positions_give_the_same_speed_and_inf_raises(monkeypatch):
    pytest.importorskip("dask")
    names = [f"J{k}" for k in range(5)]
    ds = reach_positions([REACH, Reach(2.0, 0.6, (0.0, 0.2, 0.1))], rate=100.0, joints=names)
    ds = with_gaps(ds, [("J1", 0.7, 0.75), ("J2", 1.0, 1.5), ("J4", 0.0, 9.0)])
    ref = speed(ds)
    assert np.isnan(ref.sel(marker="J4")).all() and np.isfinite(ref.sel(marker="J0")).all()
    # two joints at a time, within chunks of 3 markers: blocks [0, 2), [2, 3), [3, 5)
    monkeypatch.setattr(kinematics, "_BLOCK_VALUES", 2 * 3 * ds.sizes["time"])
    for chunks in ({"marker": 3}, {"time": 64}):
        lazy = speed(ds.chunk(chunks))
        assert isinstance(lazy.data, np.ndarray)
        xr.testing.assert_identical(lazy, ref)
    bad = ds.copy(deep=True)
    bad["position"].values[120, 3, 2] = np.inf
    with pytest.raises(ValidationError, match="±inf") as in_memory:
        speed(bad)
    with pytest.raises(ValidationError) as lazily:
        speed(bad.chunk({"marker": 3}))
    assert str(lazily.value) == str(in_memory.value)


def test_copy_by_groups_of_joints_and_frames_gives_the_same_bits(monkeypatch):
    # 7 joints with gaps, copied 2 (then 1) joints and 4096 frames at a time by default;
    # one joint and 7 frames at a time must give every value to the last bit, and the
    # result is laid out one contiguous row per joint (its transpose is C-ordered)
    names = [f"J{k}" for k in range(7)]
    ds = reach_positions([REACH, Reach(2.0, 0.6, (0.0, 0.2, 0.1))], rate=100.0, joints=names)
    gappy = with_gaps(ds, [("J1", 0.7, 0.75), ("J2", 1.0, 1.5), ("J6", 0.0, 0.3)])
    default = speed(gappy)
    assert default.values.T.flags.c_contiguous
    assert np.isnan(default.sel(marker="J2").values[110:140]).all()
    monkeypatch.setattr(kinematics, "_GROUP_JOINTS", 1)
    monkeypatch.setattr(kinematics, "_COPY_FRAMES", 7)
    np.testing.assert_array_equal(speed(gappy).values, default.values)


# all joints in one batch / two per batch, filtered together / two per batch, one per call
@pytest.mark.parametrize("frames", [600, 8000, 9000])
def test_joints_filtered_together_equal_each_joint_alone_bit_for_bit(frames):
    # speed filters the joints of a batch that are one run in one sosfiltfilt call and the
    # others run by run: every joint's speed is that of the joint alone, exactly
    from kinelab.synthetic.dancer import synthetic_dancer

    joints = synthetic_dancer(duration=frames / 100.0, rate=100.0, seed=4).joint_centres
    xyz = joints["position"].values.copy()
    xyz[frames // 3 : frames // 3 + 5, 1] = np.nan  # a bridged gap
    xyz[frames // 2 : frames // 2 + 40, 4] = np.nan  # a long gap: two runs
    xyz[:, 6] = np.nan  # never seen
    names = [str(m) for m in joints["marker"].values]
    ds = make_positions(xyz, names, 100.0, units="mm")
    together = speed(ds)
    assert np.isnan(together.values[:, 6]).all() and np.isnan(together.values[:, 4]).any()
    for k, name in enumerate(names):
        alone = speed(ds.isel(marker=[k]))
        assert together.values[:, k].tobytes() == alone.values[:, 0].tobytes(), name


@pytest.mark.parametrize("order, cutoff", [(1, 10.0), (2, 6.0), (4, 6.0), (3, 25.0)])
@pytest.mark.parametrize(
    "shape, padlen", [((3, 500), 60), ((12, 61), 60), ((3, 8), 0), ((6, 9), 3)]
)
def test_zero_phase_is_scipy_sosfiltfilt_bit_for_bit(order, cutoff, shape, padlen):
    # speed's filter: scipy's sosfiltfilt with the initial states designed once, which
    # must give every bit of scipy's (this test fails if a scipy release changes them)
    from scipy.signal import sosfiltfilt

    (sos, zi), _, _ = kinematics._filter_design(100.0, cutoff, order)
    rng = np.random.default_rng(order + shape[1])
    x = rng.normal(size=shape).cumsum(axis=-1)
    want = sosfiltfilt(sos, x, axis=-1, padlen=padlen)
    for data in (x, np.asfortranarray(x), np.repeat(x, 2, axis=-1)[:, ::2]):  # any layout
        got = kinematics._zero_phase(sos, zi, data, padlen=padlen)
        assert got.shape == want.shape and got.tobytes() == np.ascontiguousarray(want).tobytes()
    assert kinematics._zero_phase(sos, zi, x[0], padlen=padlen).tobytes() == want[0].tobytes()
    # the design is made once and never handed out writable
    cached_sos, cached_zi = kinematics._butter_low(order, cutoff, 100.0)
    assert not cached_sos.flags.writeable and not cached_zi.flags.writeable
    assert sos is not cached_sos and sos.flags.writeable


@pytest.mark.parametrize("rate", [50.0, 120.0, 240.0])
@pytest.mark.parametrize("noise_mm", [0.3, 1.0, 2.0])
@pytest.mark.parametrize("units", ["m", "mm"])
def test_rest_noise_recovers_the_known_noise_during_reaches(rate, noise_mm, units):
    # 30 cm reaches a third of the time: the fast phases do not bias the robust estimate
    reaches = [Reach(t, 0.8, (0.3 * (-1) ** k, 0.1, 0.0)) for k, t in enumerate(range(1, 20, 3))]
    ds = reach_positions(
        reaches, rate=rate, noise=noise_mm / 1000, units=units, duration=21.0, seed=3
    )
    noise = kinematics.rest_noise(ds)
    assert list(noise.columns) == ["sigma", "speed"] and list(noise.index) == ["RHand"]
    assert noise.loc["RHand", "sigma"] == pytest.approx(noise_mm / 1000, rel=0.06)
    # the speed of the same noise on a still joint, as speed() computes it
    still = reach_positions([], rate=rate, noise=noise_mm / 1000, duration=60.0, seed=4)
    seen = float(speed(still).mean())
    gain = noise.loc["RHand", "speed"] / noise.loc["RHand", "sigma"]
    assert gain * noise_mm / 1000 == pytest.approx(seen, rel=0.03)


def test_rest_noise_of_a_noiseless_joint_is_zero_and_of_a_missing_one_nan():
    ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], joints=("RHand", "LHand"))
    ds["position"].loc[{"marker": "LHand"}] = np.nan
    noise = kinematics.rest_noise(ds)
    assert noise.loc["RHand", "sigma"] < 1e-6 and noise.loc["RHand", "speed"] < 1e-4
    assert np.isnan(noise.loc["LHand"]).all()
    with pytest.raises(KinelabError, match="cutoff"):
        kinematics.rest_noise(ds, cutoff=80.0)


def test_zero_phase_without_scipys_private_kernel_is_the_same(monkeypatch):
    # the in-place kernel is scipy's private one; without it, sosfilt itself: same bits
    import sys

    (sos, zi), _, _ = kinematics._filter_design(120.0, 6.0, 2)
    x = np.random.default_rng(3).normal(size=(6, 700)).cumsum(axis=-1)
    fast = kinematics._zero_phase(sos, zi, x, padlen=60)
    monkeypatch.setitem(sys.modules, "scipy.signal._sosfilt", None)  # import fails
    slow = kinematics._zero_phase(sos, zi, x, padlen=60)
    assert fast.tobytes() == slow.tobytes()


@pytest.mark.parametrize("n", [1, 2, 5, 6000, 6001])
def test_the_noise_median_is_numpys_median_bit_for_bit(n):
    # rest_noise's medians partition the rows themselves (no NaN check: finite values)
    rng = np.random.default_rng(n)
    rows = rng.normal(0.0, 1e-4, size=(3, n))
    rows[1, : n // 2] = rows[1, 0]  # ties
    got = kinematics._median_rows(rows)
    assert got.tobytes() == np.median(rows, axis=-1).tobytes()

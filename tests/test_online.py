"""kinelab.OnlineSegmenter: causal events, their timing and predictions, gaps, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from benchmarks.online_eval import (
    arc_reaches,
    of,
    offline_agreement,
    run_online,
    score_labelled,
    score_reaches,
    separate_reaches,
    vmci_runs,
)
from kinelab import KinelabError, KinelabWarning, OnlineSegmenter, save
from kinelab.online import fit_minimum_jerk, stream_dataset
from kinelab.synthetic.reaches import Reach, minimum_jerk_speed, reach_positions, with_gaps
from tests.conftest import ROOT, SHARED_DATA

KEYS = {"type", "joint", "time", "emitted_at"}


@pytest.fixture(scope="module")
def synthetic():
    """Two randomised recordings of 12 separate reaches each, streamed frame by frame."""
    out = []
    for seed in (11, 12):
        ds, reaches = separate_reaches(seed)
        out.append((ds, reaches, run_online(ds, chunk=1)))
    return out


def test_events_are_never_emitted_before_they_happen(synthetic):
    for ds, _, events in synthetic:
        assert events
        for e in events:
            assert KEYS <= set(e) and e["type"] in ("start", "peak", "end", "attention")
            assert e["emitted_at"] >= e["time"] - 1e-12, e
            assert e["emitted_at"] <= float(ds["time"][-1]) + 1e-9
        emitted = [e["emitted_at"] for e in events]
        assert emitted == sorted(emitted)
        for e in of(events, "peak"):
            assert len(e["predicted_position"]) == 3 and e["predicted_end"] >= e["time"]


def test_done_when_numbers_on_synthetic_reaches(synthetic):
    for _, reaches, events in synthetic:
        s = score_reaches(events, reaches)
        assert s["start_f1"] >= 0.95, s
        assert s["n_peaks"] == len(reaches)
        assert s["peak_latency_median"] <= 0.060, s
        assert s["end_time_mae"] <= 0.040, s
        assert s["end_point_error_median"] <= 0.10, s
        assert not of(events, "start", "Head"), "a still joint never starts"


#: Offline settings of placement="flank": the offline onset rule, the paper's thresholds,
#: Osaki's merging and no pause rule, as online.
FLANK_OFFLINE = {
    "rest_speed": 0.05,
    "min_distance": 0.02,
    # knee_level 0: the onset read from the flank alone, the rule the online flank placement
    # reads causally (it has no knees of creeping stops)
    "extrema": {"placement": "onset", "merge": "osaki", "min_pause": 0.0, "knee_level": 0.0},
}


def test_agrees_with_offline_segment_with_the_same_placement(synthetic):
    for ds, _, _ in synthetic:
        events = run_online(ds, chunk=3, placement="crossing")
        agreement = offline_agreement(ds, events, tolerance=0.1)
        assert agreement["f1"] >= 0.95, agreement
        # the offline onset rule read off the causal flanks (measured 1.0)
        events = run_online(ds, chunk=3, placement="flank")
        agreement = offline_agreement(ds, events, tolerance=0.1, **FLANK_OFFLINE)
        assert agreement["f1"] >= 0.95, agreement
        assert agreement["n_online"] == agreement["n_offline"]
        for e in events:
            assert e["emitted_at"] >= e["time"] - 1e-12, e
        # a start at rest waits for the peak, whose flank it is read from
        starts, peaks = of(events, "start", "RHand"), of(events, "peak", "RHand")
        assert len(starts) == len(peaks) == 12
        for a, b in zip(starts, peaks, strict=True):
            assert a["emitted_at"] == b["emitted_at"] and a["time"] < b["time"]


@pytest.mark.parametrize("placement", ["onset", "flank"])
def test_event_times_do_not_depend_on_the_chunk_size(placement):
    ds, _ = separate_reaches(5, n=4)
    ref = [e for e in run_online(ds, chunk=1, placement=placement) if e["type"] != "attention"]
    for chunk in (2, 7, 64, 10_000):
        got = run_online(ds, chunk=chunk, placement=placement)
        got = [e for e in got if e["type"] != "attention"]
        assert [(e["type"], e["joint"]) for e in got] == [(e["type"], e["joint"]) for e in ref]
        np.testing.assert_allclose([e["time"] for e in got], [e["time"] for e in ref], atol=1e-6)
        for a, b in zip(got, ref, strict=True):
            assert a["emitted_at"] >= b["emitted_at"] - 1e-9  # larger chunks: known later
            if a["type"] == "peak":
                np.testing.assert_allclose(a["predicted_end"], b["predicted_end"], atol=1e-6)


def test_input_is_not_modified_and_settings_are_recorded():
    ds, _ = separate_reaches(1, n=2)
    before = ds.copy(deep=True)
    seg, _ = stream_dataset(ds, chunk=50, rest_speed=0.04)
    assert ds.identical(before)
    assert seg.params["rest_speed"] == 0.04 and seg.params["cutoff"] == 6.0
    json.dumps(seg.params)
    # the lag compensated is the 2nd-order Butterworth's group delay plus half a sample
    assert seg.delay == pytest.approx(np.sqrt(2) / (2 * np.pi * 6.0) + 0.005, abs=0.002)


def test_fit_recovers_a_filtered_minimum_jerk_bell():
    from scipy.signal import butter, sosfilt

    rate = 100.0
    t = np.arange(0, 1.5, 1 / rate)
    x = np.cumsum(minimum_jerk_speed(t, 0.3, 0.7, 0.25)) / rate
    sos = butter(2, 6.0, output="sos", fs=rate)
    s = np.abs(np.diff(sosfilt(sos, x), prepend=0.0)) * rate
    t0, d, a, _ = fit_minimum_jerk(t[:75], s[:75], rate=rate, sos=sos, onset_range=(0.0, 0.45))
    assert t0 == pytest.approx(0.3, abs=0.01)
    assert d == pytest.approx(0.7, abs=0.02)
    assert a == pytest.approx(0.25, rel=0.03)


def test_short_gap_is_bridged_and_long_gap_ends_the_bell():
    reach = Reach(0.5, 1.0, (0.3, 0.0, 0.0), ("RHand",))
    ds = reach_positions([reach], rate=100.0, joints=["RHand"], noise=0.0003)
    base = [e for e in run_online(ds, chunk=5) if e["type"] != "attention"]
    short = with_gaps(ds, [("RHand", 0.8, 0.86)])  # 6 frames < max_gap
    got = [e for e in run_online(short, chunk=5) if e["type"] != "attention"]
    assert [e["type"] for e in got] == [e["type"] for e in base] == ["start", "peak", "end"]
    np.testing.assert_allclose([e["time"] for e in got], [e["time"] for e in base], atol=0.02)
    long = with_gaps(ds, [("RHand", 1.2, 1.6)])  # 0.4 s, in the falling half
    got = [e for e in run_online(long, chunk=1) if e["type"] != "attention"]
    ends = of(got, "end")
    assert ends[0]["kind"] == "edge" and ends[0]["time"] == pytest.approx(1.19, abs=0.011)


def test_dropped_frames_as_nan_rows_are_survived():
    ds, reaches = separate_reaches(3, n=4)
    x = ds["position"].values.copy()
    x[200:205] = np.nan  # a dropped chunk of 50 ms, all channels
    seg = OnlineSegmenter.for_dataset(ds)
    events = []
    for k in range(0, len(x), 10):
        events += seg.push(x[k : k + 10])
    events += seg.close()
    assert score_reaches(events, reaches)["start_f1"] >= 0.95


def test_a_stream_that_restarts_after_a_long_gap_reads_nothing_from_before_it():
    """After a gap longer than max_gap the events are those of the new part alone (the
    buffers' samples from before the gap were read by the fit of a bell the new part starts
    in: its peak was missed, its landing point metres off)."""
    first, _ = separate_reaches(2, n=3)
    later, reaches = separate_reaches(3, n=4)
    k0 = int(round((reaches[0].t0 + 0.15) * 100.0))  # the stream comes back mid-reach
    x_a, x_b = first["position"].values, later["position"].values[k0:]
    gap = np.full((100,) + x_a.shape[1:], np.nan)  # 1 s, longer than max_gap
    x = np.concatenate([x_a, gap, x_b])
    offset = (len(x_a) + len(gap)) / 100.0
    alone = OnlineSegmenter.for_dataset(later, prediction="minimum-jerk")
    ref = alone.push(x_b) + alone.close()
    seg = OnlineSegmenter.for_dataset(later, prediction="minimum-jerk")
    got = [e for e in seg.push(x) + seg.close() if e["emitted_at"] >= offset]
    kinds = ("start", "peak", "end")
    got, ref = [[e for e in ev if e["type"] in kinds] for ev in (got, ref)]
    assert ref[0]["kind"] == "edge" and len(of(ref, "peak")) == 4
    assert [(e["type"], e["joint"]) for e in got] == [(e["type"], e["joint"]) for e in ref]
    for a, b in zip(got, ref, strict=True):
        assert a["time"] - offset == pytest.approx(b["time"], abs=1e-6)
        if a["type"] == "peak":
            assert a["predicted_end"] - offset == pytest.approx(b["predicted_end"], abs=1e-6)
            np.testing.assert_allclose(a["predicted_position"], b["predicted_position"], atol=1e-6)


def test_joints_moving_together_give_one_attention_point():
    reaches = [
        Reach(0.5, 0.8, (0.3, 0.0, 0.0), ("RElbow", "RHand")),
        Reach(0.5, 0.8, (0.2, 0, 0), ("RHand",)),
    ]
    ds = reach_positions(reaches, joints=["RElbow", "RHand", "Head"], noise=0.0003)
    _, events = stream_dataset(ds, chunk=4)
    assert of(events, "start", "RElbow") and of(events, "start", "RHand")
    attention = of(events, "attention")
    assert any(
        a["joints"] == ["RHand"] and a["dependent"] == {"RElbow": "RHand"} for a in attention
    )
    assert not any("RElbow" in a["joints"] and "RHand" in a["joints"] for a in attention[1:])
    assert attention[-1]["joints"] == []
    _, events = stream_dataset(ds, chunk=4, rule="none")
    assert any(a["joints"] == ["RElbow", "RHand"] for a in of(events, "attention"))


def test_frames_that_do_not_match_the_stream_are_refused():
    seg = OnlineSegmenter(["A", "B"], rate=100.0, units="m", model="markers")
    with pytest.raises(KinelabError, match=r"do not match the stream's 2 channels"):
        seg.push(np.zeros((4, 3, 3)))
    with pytest.raises(KinelabError, match="do not match"):
        seg.push(np.zeros((4, 2, 2)))
    with pytest.raises(KinelabError, match="inf"):
        seg.push(np.full((1, 2, 3), np.inf))
    assert seg.push(np.zeros((2, 3))) == []  # one frame, no leading axis
    for bad in ({"rate": 0}, {"rate": 100.0, "cutoff": 60}, {"rate": 100.0, "rule": "chain"}):
        with pytest.raises(KinelabError):
            OnlineSegmenter(["A"], model="markers", **bad)
    with pytest.raises(KinelabError, match="units"):
        OnlineSegmenter(["A"], rate=100.0, units="inch")
    with pytest.raises(KinelabError, match="different"):
        OnlineSegmenter(["A", "A"], rate=100.0)


def test_plug_in_gait_markers_stream(tmp_path):
    sample = ROOT / "data_samples" / "dancer_30s.c3d"
    if not sample.exists():
        pytest.skip("bundled sample not generated yet")
    from kinelab import load

    ds = load(sample)
    seg, events = stream_dataset(ds.isel(time=slice(0, 1500)), chunk=50)
    assert seg.joint_model == "plug-in-gait" and "RHand" in seg.joints
    assert of(events, "start", "RHand") and of(events, "peak", "RHand")


def test_replaying_a_file_gives_the_events_of_pushing_its_frames():
    """stream_dataset computes the joints in large blocks once the constants are fixed."""
    from kinelab.synthetic.dancer import synthetic_dancer

    ds = synthetic_dancer(duration=12.0, rate=50.0, seed=4).positions
    seg, replayed = stream_dataset(ds, chunk=25, calibration=3.0)
    assert seg.joint_model == "plug-in-gait" and seg.params["calibration"] == 3.0
    live = OnlineSegmenter.for_dataset(ds, calibration=3.0)
    x = ds["position"].values
    pushed = [e for k in range(0, x.shape[0], 25) for e in live.push(x[k : k + 25])]
    pushed += live.close()
    assert len(replayed) > 20 and replayed == pushed


@pytest.mark.parametrize(
    "relative", ["bvh11/131_01.bvh", "UE_ADLdatabase/ADL001FR1.csv", "ezc3d-testFiles/Vicon.c3d"]
)
def test_a_recording_streamed_gets_the_offline_joints(relative):
    """BVH names recognised, empty channels left out of the model choice, as offline."""
    from kinelab import joint_centres, load
    from tests.conftest import shared_file

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = load(shared_file(relative))
        offline = joint_centres(ds)
    seg = OnlineSegmenter.for_dataset(ds)
    assert seg.joint_model == offline.attrs["joint_model"]
    assert seg.joints == [str(m) for m in offline["marker"].values]


def test_replay_does_not_import_scipy_signal():
    """Importing scipy.signal costs about a second: the online path has its own filter."""
    code = (
        "import sys;"
        "from kinelab.synthetic.reaches import Reach, reach_positions;"
        "from kinelab.online import stream_dataset;"
        "ds = reach_positions([Reach(0.5, 0.6, (0.2, 0.0, 0.0))], rate=100.0);"
        "seg, events = stream_dataset(ds);"
        "assert [e['type'] for e in events if e['type'] != 'attention'] == "
        "['start', 'peak', 'end'], events;"
        "print('scipy.signal' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


@pytest.mark.skipif(not SHARED_DATA.is_dir(), reason="../shared/data is absent")
def test_real_labelled_reaches():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KinelabWarning)  # the TSV headers' frame counts
        runs = vmci_runs(SHARED_DATA / "vMCI_segmentation")
    if not runs:
        pytest.skip("vMCI_segmentation recordings absent")
    name, ds, labels = runs[0]
    seg, events = stream_dataset(ds, chunk=4, prediction="adaptive")
    s = score_labelled(ds, events, labels)
    assert s["n_scored"] >= 0.8 * s["n_segments"]
    assert s["start_f1_200ms"] >= 0.6, s
    # the shape learnt over the run (7 hand bells): a longer deceleration and a longer way
    # after the peak than the minimum-jerk bell's (measured 1.19 and 2.21 on subject1_run1);
    # the predictions are no worse than the symmetric ones (measured 0.55 vs 0.56 s of
    # mean end time error against the labels, 31 vs 31 % of the amplitude): on runs this
    # short the prior holds for most peaks (README, "Live")
    shape = seg.shape["RHand"]
    assert shape["bells"] >= 5 and 1.05 <= shape["deceleration_ratio"] <= 2.0, shape
    assert shape["distance_ratio"] >= 2.1, shape
    symmetric = score_labelled(ds, run_online(ds, chunk=4), labels)  # the default
    assert np.mean(s["end_errors"]) <= 1.05 * np.mean(symmetric["end_errors"])
    assert np.median(s["point_errors"]) <= 1.05 * np.median(symmetric["point_errors"])
    # the offline onset rule read off the causal flanks agrees with offline onset placement
    # much better than the fitted onset does (measured 0.80 vs 0.57 on this run)
    flank = offline_agreement(ds, run_online(ds, chunk=4, placement="flank"), **FLANK_OFFLINE)
    fitted = offline_agreement(ds, events, **FLANK_OFFLINE)
    assert flank["f1"] >= 0.75 and flank["f1"] >= fitted["f1"] + 0.15, (flank, fitted)
    agreement = offline_agreement(ds, run_online(ds, chunk=4, placement="crossing"))
    # (measured 0.91 on this run: real speed wobbles near rest_speed, where the causal and
    # the zero-phase speed cross it at different frames; see benchmarks/bench_online.py)
    assert agreement["f1"] >= 0.85, agreement


def test_cli_replay_writes_json_lines(tmp_path):
    ds, _ = separate_reaches(2, n=3)
    rec = tmp_path / "reaches.nc"
    save(ds, rec)
    out = tmp_path / "events.jsonl"
    result = subprocess.run(
        [sys.executable, "-m", "kinelab.cli", "stream", str(rec), "--replay", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    kinds = [e["type"] for e in lines]
    assert kinds.count("start") == kinds.count("peak") == kinds.count("end") == 3
    for e in lines:
        assert e["emitted_at"] >= e["time"]
        if e["type"] == "peak":
            assert {"predicted_end", "predicted_position"} <= set(e)
    bad = subprocess.run(
        [sys.executable, "-m", "kinelab.cli", "stream", str(rec), "--replay"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "--out" in bad.stderr and "Traceback" not in bad.stderr
    bad = subprocess.run(
        [sys.executable, "-m", "kinelab.cli", "stream", str(rec), "--replay", "--out", str(rec)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "input file" in bad.stderr


def _asymmetric_reaches(ratio: float, n: int = 12, seed: int = 0):
    """RHand reaches whose deceleration lasts ``ratio`` times their acceleration.

    Each is the first half of a minimum-jerk movement (acceleration, time ``ta``, distance
    ``d``) followed by the second half of a longer one (deceleration, ``ratio * ta``,
    ``ratio * d``: the peak speeds match), so the true ratios are ``ratio`` (time) and
    ``1 + ratio`` (distance). Returns (dataset in m, [(t0, peak time, end, start, end
    position)]).
    """
    rng = np.random.default_rng(seed)
    rate, noise = 100.0, 0.0005
    plan, t = [], 0.6
    for _ in range(n):
        ta, d = float(rng.uniform(0.2, 0.45)), float(rng.uniform(0.05, 0.2))
        u = rng.normal(size=3)
        plan.append((t, ta, d, u / np.linalg.norm(u)))
        t += ta * (1 + ratio) + float(rng.uniform(0.5, 0.9))
    ds = reach_positions([], rate=rate, duration=t + 0.5, joints=["RHand", "Head"], noise=0.0)
    time = ds["time"].values
    x = ds["position"].values.copy()
    pos, truth = np.array([0.0, 0.0, 1.0]), []
    along = np.zeros_like(time)
    for t0, ta, d, u in plan:
        up = np.clip((time - t0) / (2 * ta), 0, 0.5)  # phase of the accelerating movement
        s = 10 * up**3 - 15 * up**4 + 6 * up**5  # 0 .. 0.5
        td = ratio * ta
        down = np.clip((time - t0 - ta) / (2 * td) + 0.5, 0.5, 1.0)
        s2 = 10 * down**3 - 15 * down**4 + 6 * down**5  # 0.5 .. 1
        step = 2 * d * s + 2 * ratio * d * (s2 - 0.5)
        x[:, 0, :] += step[:, None] * u[None, :]
        along += step
        end = pos + (d + ratio * d) * u
        truth.append((t0, t0 + ta, t0 + ta + td, pos.copy(), end))
        pos = end
    x[:, 0, :] += np.array([0.0, 0.0, 1.0]) - x[0, 0, :]
    x += np.random.default_rng(seed + 1).normal(0.0, noise, x.shape)
    out = ds.copy()
    out["position"] = (ds["position"].dims, x)
    out["position"].attrs = ds["position"].attrs
    return out, truth


def _prediction_errors(events, truth):
    """Per true reach: |predicted - true end| (s), |predicted - true end point| / amplitude."""
    peaks = of(events, "peak", "RHand")
    out = []
    for t0, _, end, start, stop in truth:
        inside = [p for p in peaks if t0 <= p["time"] <= end]
        assert inside, (t0, end)
        p = inside[0]
        amp = np.linalg.norm(stop - start)
        point = np.linalg.norm(np.asarray(p["predicted_position"]) - stop) / amp
        out.append((abs(p["predicted_end"] - end), point))
    return np.array(out)


def test_the_shape_learnt_from_completed_bells_predicts_a_longer_deceleration():
    ds, truth = _asymmetric_reaches(1.6)
    seg, adaptive = stream_dataset(ds, chunk=1, prediction="adaptive")
    _, symmetric = stream_dataset(ds, chunk=1, prediction="minimum-jerk")
    shape = seg.shape["RHand"]
    assert shape["bells"] == len(truth)
    # learnt from the bells: the true ratios are 1.6 and 2.6
    assert shape["deceleration_ratio"] == pytest.approx(1.6, abs=0.15), shape
    assert shape["distance_ratio"] == pytest.approx(2.6, abs=0.25), shape
    a, s = _prediction_errors(adaptive, truth), _prediction_errors(symmetric, truth)
    # the first bells: the minimum-jerk prior holds (shrinkage), both predict alike
    np.testing.assert_allclose(a[:2], s[:2], atol=1e-9)
    # once learnt (the last half): the end time error falls from ~0.6 x the deceleration
    # overshoot to a few frames, the end point error to a few per cent
    late = slice(len(truth) // 2, None)
    assert a[late, 0].mean() < 0.4 * s[late, 0].mean(), (a[late, 0], s[late, 0])
    assert a[late, 0].mean() <= 0.040 and np.median(a[late, 1]) <= 0.10, a[late]
    assert np.median(s[late, 1]) > 0.2  # the symmetric prediction lands short
    for e in of(adaptive, "peak"):
        assert e["emitted_at"] >= e["time"] and e["predicted_end"] >= e["time"]
    # a still joint learns nothing; the state stays bounded (the last shape_memory bells)
    assert seg.shape["Head"] == {"deceleration_ratio": 1.0, "distance_ratio": 2.0, "bells": 0.0}
    small, _ = stream_dataset(ds, chunk=1, shape_memory=3)
    assert small._shape.shape == (2, 3, 3) and small.shape["RHand"]["bells"] == 3.0


def test_a_learnt_prediction_uses_only_the_frames_seen_when_it_is_emitted():
    """No look-ahead: a stream cut where a peak is emitted frame by frame gives the same
    prediction as the whole recording pushed in one block (whose buffers hold the future)."""
    ds, _ = _asymmetric_reaches(1.6)
    _, framewise = stream_dataset(ds, chunk=1, prediction="adaptive")
    _, block = stream_dataset(ds, chunk=10**6, prediction="adaptive")
    t, x = ds["time"].values, ds["position"].values
    peaks, whole = of(framewise, "peak", "RHand"), of(block, "peak", "RHand")
    assert len(peaks) == len(whole) and whole[-1]["deceleration_ratio"] > 1.3  # learnt
    for p, w in list(zip(peaks, whole, strict=True))[2::3]:
        seen = int(np.searchsorted(t, p["emitted_at"] + 1e-9))  # frames up to the emission
        cut = OnlineSegmenter.for_dataset(ds, prediction="adaptive").push(x[:seen])
        (q,) = [e for e in of(cut, "peak", "RHand") if abs(e["time"] - p["time"]) < 1e-9]
        for key in ("predicted_end", "predicted_position", "deceleration_ratio", "distance_ratio"):
            np.testing.assert_allclose(q[key], w[key], rtol=0, atol=1e-9)
            np.testing.assert_allclose(q[key], p[key], rtol=0, atol=1e-9)


def test_cli_prediction_option_reaches_the_segmenter(tmp_path):
    """``kinelab stream --prediction adaptive`` gives the learnt shape's predictions; the
    default, the symmetric ones (those of ``stream_dataset`` with the same settings)."""
    ds, _ = _asymmetric_reaches(1.6, n=6)
    rec = tmp_path / "asymmetric.nc"
    save(ds, rec)
    got = {}
    for option in ([], ["--prediction", "adaptive"]):
        out = tmp_path / f"events{len(option)}.jsonl"
        cmd = [sys.executable, "-m", "kinelab.cli", "stream", str(rec), "--replay", "--out"]
        result = subprocess.run(
            [*cmd, str(out), *option], capture_output=True, text=True, timeout=120
        )
        assert result.returncode == 0, result.stderr
        lines = [json.loads(line) for line in out.read_text().splitlines()]
        got[tuple(option)] = [e for e in lines if e["type"] == "peak" and e["joint"] == "RHand"]
    for option, prediction in (((), "minimum-jerk"), (("--prediction", "adaptive"), "adaptive")):
        ref = of(stream_dataset(ds, chunk=100, prediction=prediction)[1], "peak", "RHand")
        assert len(got[option]) == len(ref) == 6
        for a, b in zip(got[option], ref, strict=True):
            assert a["predicted_end"] == pytest.approx(b["predicted_end"], abs=1e-6)
    assert {e["deceleration_ratio"] for e in got[()]} == {1.0}
    assert got[("--prediction", "adaptive")][-1]["deceleration_ratio"] > 1.3


def test_the_shape_settings_are_checked_and_recorded():
    seg, _ = stream_dataset(separate_reaches(1, n=2)[0], chunk=50, shape_prior=4.0)
    assert seg.params["prediction"] == "minimum-jerk" and seg.params["shape_prior"] == 4.0
    assert stream_dataset(separate_reaches(1, n=2)[0], chunk=50)[0].shape["RHand"] == {
        "deceleration_ratio": 1.0,
        "distance_ratio": 2.0,
        "bells": 2.0,
    }  # the default predicts the symmetric bell, whatever it learnt
    for bad in ({"prediction": "mean"}, {"shape_memory": 0}, {"shape_memory": 2.5},
                {"shape_prior": 0.0}):  # fmt: skip
        with pytest.raises(KinelabError):
            OnlineSegmenter(["A"], rate=100.0, model="markers", **bad)


def _point_errors(events, truth):
    """Per reach, the first peak event inside it: |predicted - true end point| / amplitude."""
    peaks = of(events, "peak", "RHand")
    out = []
    for t0, end, start, stop in truth:
        (p, *_) = [p for p in peaks if t0 <= p["time"] <= end]
        out.append(np.linalg.norm(np.asarray(p["predicted_position"]) - stop))
        out[-1] /= np.linalg.norm(stop - start)
    return np.array(out)


def test_the_heading_ties_on_straight_reaches_and_wins_on_curved_ones(synthetic):
    """``direction="heading"`` (the default) against ``"onset"``: on straight minimum-jerk
    reaches the heading is the onset-to-peak direction, so the two agree; on reaches along
    circular arcs the heading has turned with the path and lands much closer."""
    for ds, reaches, events in synthetic:  # straight: the default, frame by frame
        heading = np.array(score_reaches(events, reaches)["point_errors"])
        onset = np.array(
            score_reaches(run_online(ds, chunk=50, direction="onset"), reaches)["point_errors"]
        )
        # measured: medians 1.8 vs 1.4 % and 1.8 vs 1.6 % of the amplitude, worst 7.2 %
        assert abs(np.median(heading) - np.median(onset)) <= 0.006, (heading, onset)
        assert np.median(heading) <= 0.03 and heading.max() <= 0.08, heading
    ds, truth = arc_reaches(0)
    heading_events = run_online(ds, chunk=1)
    heading = _point_errors(heading_events, truth)
    onset = _point_errors(run_online(ds, chunk=1, direction="onset"), truth)
    # measured: median 14.3 vs 25.4 % of the amplitude, closer on all 8 reaches
    assert np.median(heading) <= 0.7 * np.median(onset), (heading, onset)
    assert (heading < onset).all(), (heading, onset)
    for e in heading_events:
        assert e["emitted_at"] >= e["time"] - 1e-12, e
    # the direction changes where the landing point lies, nothing else
    for a, b in zip(heading_events, run_online(ds, chunk=1, direction="onset"), strict=True):
        assert {k: v for k, v in a.items() if k != "predicted_position"} == {
            k: v for k, v in b.items() if k != "predicted_position"
        }


def test_the_direction_setting_is_checked_recorded_and_reaches_the_cli():
    import argparse

    from kinelab.cli.stream import add_online_options, online_options

    seg, _ = stream_dataset(separate_reaches(1, n=2)[0], chunk=50)
    assert seg.params["direction"] == "heading" and seg.params["heading_window"] == 0.083
    seg, _ = stream_dataset(separate_reaches(1, n=2)[0], chunk=50, direction="onset")
    assert seg.params["direction"] == "onset"
    with pytest.raises(KinelabError, match="direction must be one of"):
        OnlineSegmenter(["A"], rate=100.0, model="markers", direction="chord")
    parser = argparse.ArgumentParser(prog="demo")
    add_online_options(parser)
    assert online_options(parser.parse_args([]))["direction"] == "heading"
    assert online_options(parser.parse_args(["--direction", "onset"]))["direction"] == "onset"


def _one_reach(**settings):
    """One 0.3 m reach along x from (0, 0, 1) m, and its peak event."""
    ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], rate=100.0, noise=0.0005)
    (peak,) = of(stream_dataset(ds, chunk=10, **settings)[1], "peak", "RHand")
    return peak


def test_a_site_the_movement_heads_for_is_where_it_lands():
    """``landing="sites"``: a site near the kinematic landing point (in angle and distance)
    is the prediction; one behind, off to the side or ten times too far is not."""
    kinematic = _one_reach(landing="kinematic")
    assert kinematic["landing"] == "kinematic"
    assert kinematic["predicted_position"] == pytest.approx([0.3, 0.0, 1.0], abs=0.02)
    for site, used in (
        ((0.33, 0.02, 1.0), True),  # 3 cm from the kinematic point: taken
        ((0.5, 0.1, 1.0), True),  # farther on, 16 deg off: still within the limits
        ((-0.3, 0.0, 1.0), False),  # behind
        ((0.15, 0.3, 1.0), False),  # 90 deg off the heading
        ((3.0, 0.0, 1.0), False),  # 2.85 m to go where the kinematics say ~0.15 m
    ):
        peak = _one_reach(landing="sites", sites={"RHand": [site]})
        assert (peak["landing"] == "site") is used, (site, peak)
        expected = site if used else kinematic["predicted_position"]
        assert peak["predicted_position"] == pytest.approx(expected, abs=1e-9)
        moved = ("predicted_position", "landing", "predicted_end", "predicted_duration",
                 "predicted_distance")  # fmt: skip
        assert {k: v for k, v in peak.items() if k not in moved} == {
            k: v for k, v in kinematic.items() if k not in moved
        }
        if not used:
            assert peak["predicted_end"] == kinematic["predicted_end"]
            continue
        # the end time: a minimum-jerk deceleration (15/8 of the way over the peak speed)
        # over the way from the peak to the site; the true peak is at 0.9 s, x = 0.15 m
        way = np.linalg.norm(np.subtract(site, (0.15, 0.0, 1.0)))
        assert peak["predicted_end"] == pytest.approx(
            0.9 + 1.875 * way / peak["peak_speed"], abs=0.03
        )
        assert peak["predicted_distance"] == pytest.approx(
            np.linalg.norm(np.subtract(site, (0.0, 0.0, 1.0))), abs=0.01
        )


def test_sites_are_learnt_where_the_task_repeats_and_used_only_from_ends_already_seen():
    from benchmarks.online_eval import target_reaches

    ds, reaches = target_reaches(3)
    seg, events = stream_dataset(ds, chunk=10, landing="sites")
    # every end at rest left a site at the hand's position there: the task's four targets
    # (1 cm of scatter; the end is placed within a frame or two of the true stop)
    here = np.array([0.0, 0.0, 1.0])
    goals = []
    for r in reaches:
        here = here + np.asarray(r.displacement)
        goals.append(here)
    goals = np.array(goals)
    learnt = seg.sites["RHand"]
    ends = [e for e in of(events, "end", "RHand") if e["kind"] == "rest"]
    assert len(learnt) == len(ends) == len(reaches)
    gap = np.linalg.norm(learnt[:, None, :] - goals[None, :, :], axis=2).min(axis=1)
    assert np.median(gap) <= 0.005 and gap.max() <= 0.02, gap
    peaks = of(events, "peak", "RHand")
    on_site = [p for p in peaks if p["landing"] == "site"]
    assert len(on_site) >= len(peaks) // 2, [p["landing"] for p in peaks]
    # each prediction on a site uses only the ends emitted before it: the stream cut at
    # the peak's emission gives the same landing point
    x = ds["position"].values
    for p in on_site[:3]:
        n = int(round(p["emitted_at"] * 100.0)) + 1
        cut = OnlineSegmenter.for_dataset(ds, landing="sites")
        got = [e for e in cut.push(x[:n]) if e["type"] == "peak" and e["joint"] == "RHand"]
        assert got[-1]["time"] == pytest.approx(p["time"])
        assert got[-1]["predicted_position"] == pytest.approx(p["predicted_position"])
        prior = [e for e in ends if e["emitted_at"] <= p["emitted_at"]]
        assert prior


def test_auto_landing_keeps_the_kinematics_where_they_predict_better(synthetic):
    """On minimum-jerk reaches the kinematic landing point is exact and a site (scattered,
    or where another reach ended) is not: ``landing="auto"`` (the default) sees that from
    the ends and keeps the kinematic points, where ``"sites"`` would use a site."""
    from benchmarks.online_eval import target_reaches

    for ds in [target_reaches(5)[0], *(d for d, _, _ in synthetic)]:
        auto = of(run_online(ds, chunk=10), "peak", "RHand")
        kinematic = of(run_online(ds, chunk=10, landing="kinematic"), "peak", "RHand")
        assert [p["predicted_position"] for p in auto] == [
            p["predicted_position"] for p in kinematic
        ]
        assert {p["landing"] for p in auto} == {"kinematic"}
    sites = of(run_online(target_reaches(5)[0], chunk=10, landing="sites"), "peak", "RHand")
    assert sum(p["landing"] == "site" for p in sites) >= 5


@pytest.mark.skipif(not SHARED_DATA.is_dir(), reason="../shared/data is absent")
def test_landing_sites_on_the_labelled_reaches_streamed_as_a_session():
    """Each subject's vMCI runs streamed one after another: the default (``auto``) lands
    on learnt sites and its median end-point error falls far below the kinematic one's
    (measured 33.9 % -> 19.5 % on subject 1, 33.9 % -> 5.8 % on subject 2 with the
    default limits, 90 deg / 12x, chosen on both subjects; each chosen on the other
    subject: 20.4 % and 7.6 %; README, ``benchmarks/online_landing.py``), and so does its
    end time error."""
    from benchmarks.online_landing import session_errors

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KinelabWarning)
        runs = vmci_runs(SHARED_DATA / "vMCI_segmentation")
    subjects = {}
    for run in runs:
        subjects.setdefault(run[0].split("_")[0], []).append(run)
    if set(subjects) != {"subject1", "subject2"}:
        pytest.skip("vMCI_segmentation recordings absent")
    for name, limit in (("subject1", 0.25), ("subject2", 0.10)):
        auto = session_errors(subjects[name])
        kinematic = session_errors(subjects[name], landing="kinematic")
        assert np.median(kinematic["errors"]) >= 0.30, name
        assert np.median(auto["errors"]) <= limit, (name, np.median(auto["errors"]))
        assert auto["sites_used"] >= 0.4 and kinematic["sites_used"] == 0.0
        # the end time from the way to the site (measured 564 -> 390 ms on subject 1,
        # 347 -> 244 ms on subject 2, mean absolute error against the labelled ends)
        assert np.mean(auto["end_errors"]) <= 0.8 * np.mean(kinematic["end_errors"]), name


def test_the_landing_settings_are_checked_recorded_and_reach_the_cli():
    import argparse

    from kinelab.cli.stream import add_online_options, online_options

    seg, _ = stream_dataset(separate_reaches(1, n=2)[0], chunk=50)
    assert seg.params["landing"] == "auto"
    assert (seg.params["landing_angle"], seg.params["landing_ratio"]) == (90.0, 12.0)
    for bad in ({"landing": "targets"}, {"landing_angle": 0.0}, {"landing_angle": 180.0},
                {"landing_ratio": 1.0}, {"landing_memory": 0},
                {"sites": {"Head": [[0.0, 0.0, 0.0]]}}):  # fmt: skip
        with pytest.raises(KinelabError):
            OnlineSegmenter(["A"], rate=100.0, model="markers", **bad)
    parser = argparse.ArgumentParser(prog="demo")
    add_online_options(parser)
    assert online_options(parser.parse_args([]))["landing"] == "auto"
    assert online_options(parser.parse_args(["--landing", "sites"]))["landing"] == "sites"


def test_landing_sites_are_saved_and_read_back_and_bad_files_are_one_line(tmp_path):
    from benchmarks.online_eval import target_reaches
    from kinelab.online import read_landing, write_landing

    ds, _ = target_reaches(3)
    seg, _ = stream_dataset(ds, chunk=10, landing="sites")
    path = tmp_path / "sites.json"
    write_landing(seg, path)
    state = read_landing(path)
    assert np.array_equal(state["sites"]["RHand"], seg.sites["RHand"])
    assert state["site_wins"]["RHand"] == seg.site_wins["RHand"] and seg.site_wins["RHand"]
    later = OnlineSegmenter.for_dataset(ds, landing="sites", **state)
    assert np.array_equal(later.sites["RHand"], seg.sites["RHand"])
    assert later.site_wins == seg.site_wins
    good = json.loads(path.read_text())
    for name, content in (
        ("not_json.json", "{sites"),
        ("other.json", json.dumps({"format": "something-else"})),
        ("mm.json", json.dumps({**good, "units": "mm"})),
        ("shape.json", json.dumps({**good, "joints": {"RHand": {"sites": [[1, 2]]}}})),
        ("nan.json", json.dumps({**good, "joints": {"RHand": {"sites": [[1, 2, None]]}}})),
        ("wins.json", json.dumps({**good, "joints": {"RHand": {"site_wins": [1, 0]}}})),
    ):
        bad = tmp_path / name
        bad.write_text(content)
        with pytest.raises(KinelabError, match=name) as info:
            read_landing(bad)
        assert "\n" not in str(info.value)
    with pytest.raises(KinelabError, match="missing.json"):
        read_landing(tmp_path / "missing.json")
    with pytest.raises(KinelabError, match="'LHand' is not a joint of the stream"):
        OnlineSegmenter.for_dataset(ds, sites={"LHand": [[0.0, 0.0, 1.0]]})
    with pytest.raises(KinelabError, match=r"needs \(n, 3\) positions"):
        OnlineSegmenter.for_dataset(ds, sites={"RHand": [[0.0, 1.0]]})


def test_cli_stream_sites_carries_what_one_trial_learnt_to_the_next(tmp_path):
    """``kinelab stream --sites FILE``: the first trial writes the sites it learnt, the next
    starts from them, so its first movements can already land on them."""
    from benchmarks.online_eval import target_reaches

    ds, _ = target_reaches(3)
    rec = tmp_path / "trial.nc"
    save(ds, rec)
    sites = tmp_path / "sites.json"
    cmd = [sys.executable, "-m", "kinelab.cli", "stream", str(rec), "--replay"]
    first_peaks = []
    for k in range(2):
        out = tmp_path / f"events{k}.jsonl"
        result = subprocess.run(
            [*cmd, "--out", str(out), "--landing", "sites", "--sites", str(sites)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 0, result.stderr
        peaks = [json.loads(x) for x in out.read_text().splitlines()]
        peaks = [e for e in peaks if e["type"] == "peak" and e["joint"] == "RHand"]
        first_peaks.append(peaks[0]["landing"])
        saved = json.loads(sites.read_text())
        assert saved["format"] == "kinelab-landing-sites" and saved["units"] == "m"
        # 16 ends at rest per trial, the last 32 kept
        assert len(saved["joints"]["RHand"]["sites"]) == min(16 * (k + 1), 32)
    assert first_peaks == ["kinematic", "site"]
    sites.write_text("not json")
    bad = subprocess.run(
        [*cmd, "--out", str(tmp_path / "x.jsonl"), "--sites", str(sites)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "sites.json" in bad.stderr and "Traceback" not in bad.stderr
    assert sites.read_text() == "not json"  # nothing the user had is overwritten
    bad = subprocess.run(
        [*cmd, "--out", str(tmp_path / "x.jsonl"), "--sites", str(rec)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "input file" in bad.stderr

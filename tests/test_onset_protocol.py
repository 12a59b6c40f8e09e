"""Issue 10: boundaries at the true onset, self-calibrating thresholds, prominence merging,
the 'lineage' pruning rule, the randomised synthetic families and the evaluation helpers.

Every number checked here is measured on known synthetic truth (minimum-jerk reaches) or
on held-out family seeds that ``benchmarks/bench_accuracy.py`` never chooses on.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import kinelab
from kinelab.errors import KinelabError
from kinelab.evaluation import evaluate_family, interval_iou, signed_errors
from kinelab.extrema import PAPER, calibrate_rest, find_extrema, place_at_floor
from kinelab.speed import rest_noise
from kinelab.synthetic.families import FAMILIES, random_recording
from kinelab.synthetic.reaches import Reach, reach_positions


def _reaches(rate: float, noise_mm: float, seed: int = 0):
    """Eight reaches of 2-60 cm, 0.4-1.2 s, separated by still pauses; their truth."""
    rng = np.random.default_rng(seed)
    t, reaches = 0.5, []
    for _ in range(8):
        dur = float(rng.uniform(0.4, 1.2))
        dist = float(rng.choice([0.02, 0.05, 0.2, 0.6]))
        d = rng.normal(size=3)
        reaches.append(Reach(t, dur, tuple(dist * d / np.linalg.norm(d))))
        t += dur + float(rng.uniform(0.6, 1.5))
    ds = reach_positions(
        reaches, rate=rate, duration=t + 0.5, units="m", noise=noise_mm / 1000.0, seed=seed
    )
    return ds, reaches


def _timing(ds, reaches, **kw):
    v = kinelab.speed(ds)
    bells = kinelab.find_bells(find_extrema(v, **kw), v)
    starts = signed_errors(bells["start"], [r.t0 for r in reaches], 0.15)
    ends = signed_errors(bells["end"], [r.end for r in reaches], 0.15)
    return starts, ends, len(bells)


@pytest.mark.parametrize("rate", [50.0, 100.0, 240.0])
@pytest.mark.parametrize("noise_mm", [0.0, 0.5])
def test_onset_placement_is_within_a_frame_of_the_true_onset(rate, noise_mm):
    # measured (ms, median start / end error, seeds 0+1): noiseless within 3 ms at 50,
    # 100 and 240 Hz; 0.5 mm noise +6 / -3 ms at 100 Hz, within a frame elsewhere
    ds, reaches = _reaches(rate, noise_mm)
    starts, ends, n = _timing(ds, reaches)
    assert n == len(reaches)  # one bell per reach, 2 cm to 60 cm, one default
    assert starts.size == ends.size == len(reaches)
    ds, more = _reaches(rate, noise_mm, seed=1)
    s1, e1, _ = _timing(ds, more)
    starts, ends = np.r_[starts, s1], np.r_[ends, e1]
    frame = 1.0 / rate
    assert abs(np.median(starts)) <= max(frame, 0.010)
    assert abs(np.median(ends)) <= max(frame, 0.010)


def test_threshold_crossing_is_late_and_early():
    ds, reaches = _reaches(100.0, 0.0)
    starts, ends, _ = _timing(ds, reaches, **PAPER)
    assert np.median(starts) > 0.02  # the crossing of 0.05 m/s: tens of ms late ...
    assert np.median(ends) < -0.02  # ... and early at the end
    fixed = dict(PAPER, placement="onset")
    starts, ends, _ = _timing(ds, reaches, **fixed)
    assert abs(np.median(starts)) <= 0.01 and abs(np.median(ends)) <= 0.01


def test_same_boundaries_in_mm_and_m():
    ds, _ = _reaches(120.0, 0.5)
    a = find_extrema(kinelab.speed(ds))
    b = find_extrema(kinelab.speed(kinelab.to_units(ds, "mm")))
    assert a["index"].tolist() == b["index"].tolist()


def test_calibrate_rest_follows_noise_and_movement_scale():
    rng = np.random.default_rng(1)
    quiet = np.abs(rng.normal(0, 0.002, 5000))
    assert calibrate_rest(quiet) == 0.02  # the floor
    loud = np.abs(rng.normal(0, 0.03, 5000))  # 2 mm noise at 50 Hz is about this
    assert 1.5 * np.median(loud) < calibrate_rest(loud) <= 3 * np.median(loud)
    fast = np.r_[quiet, np.full(1000, 2.0)]
    assert calibrate_rest(fast) == pytest.approx(0.1)  # 5 % of 2 m/s
    assert calibrate_rest(np.full(10, np.nan)) == 0.02


@pytest.mark.parametrize("frames", [5, 4000, 13_001])  # under a block, under / over the cap
def test_rest_speeds_of_all_joints_at_once_equal_calibrate_rest_bit_for_bit(frames):
    # find_extrema calibrates the joints without NaN together: the same numbers, exactly
    rng = np.random.default_rng(frames)
    quiet = np.abs(rng.normal(0, 0.004, (frames, 3)))
    moving = np.abs(rng.normal(0, 0.004, (frames, 3))) + np.linspace(0, 1.5, frames)[:, None]
    gappy = moving[:, :1].copy()
    gappy[frames // 3 : frames // 2] = np.nan
    values = np.c_[quiet, moving, gappy, np.full(frames, np.nan)]
    names = [f"J{k}" for k in range(values.shape[1])]
    v = xr.DataArray(
        values,
        dims=("time", "marker"),
        coords={"time": np.arange(frames) / 100.0, "marker": names},
        attrs={"units": "m/s", "rate": 100.0},
    )
    used = find_extrema(v).attrs["rest_speed_by_joint"]
    assert used == {name: calibrate_rest(values[:, k]) for k, name in enumerate(names)}
    assert len(set(used.values())) >= 4  # the columns really differ


def test_auto_settings_are_recorded_and_overridable():
    ds, _ = _reaches(100.0, 0.0)
    v = kinelab.speed(ds)
    ext = find_extrema(v)
    assert ext.attrs["rest_speed"] == "auto" and ext.attrs["min_distance"] == "auto"
    assert ext.attrs["rest_speed_by_joint"]["RHand"] >= 0.02
    fixed = find_extrema(v, rest_speed=0.07, min_distance=0.03)
    assert fixed.attrs["rest_speed_by_joint"] == {"RHand": 0.07}
    assert fixed.attrs["min_distance_by_joint"] == {"RHand": 0.03}
    seg = kinelab.segment(ds, model="markers")
    assert seg.params["rest_speed"] == "auto" and "RHand" in seg.params["rest_speed_by_joint"]
    assert seg.params["extrema"]["placement"] == "settle"
    assert kinelab.segment(ds, model="markers", extrema="paper").params["rest_speed"] == 0.05


@pytest.mark.parametrize(
    "kw",
    [{"placement": "late"}, {"merge": "x"}, {"min_prominence": 1.5}, {"min_pause": -1}],
)
def test_bad_extrema_settings_raise(kw):
    ds, _ = _reaches(100.0, 0.0)
    with pytest.raises(KinelabError):
        find_extrema(kinelab.speed(ds), **kw)
    with pytest.raises(KinelabError):
        kinelab.segment(ds, model="markers", extrema={"late": 1})


def test_a_wobble_stays_one_bell_with_prominence():
    # one 0.8 m/s reach whose speed dips by 10 % in the middle: one movement
    t = np.arange(300) / 100.0
    bell = np.clip(np.sin(np.pi * (t - 0.5) / 1.6), 0, None) * (t < 2.1) * 0.8
    wobble = bell * (1 - 0.1 * np.exp(-(((t - 1.3) / 0.06) ** 2)))
    import xarray as xr

    v = xr.DataArray(
        wobble[:, None], dims=("time", "marker"), coords={"time": t, "marker": ["RHand"]}
    )
    assert (find_extrema(v)["kind"] == "max").sum() == 1
    osaki = find_extrema(v, merge="osaki", min_distance=0.02)
    assert (osaki["kind"] == "max").sum() == 2  # the paper's spatial criterion splits it


def test_place_at_floor_moves_rest_boundaries_only():
    v = np.array([0.5, 0.2, 0.04, 0.01, 0.005, 0.006, 0.003, 0.002, 0.03, 0.3])
    kinds = np.array(["max", "rest-start", "rest-end", "max"])
    out = place_at_floor(v, np.array([0, 2, 7, 9]), kinds)
    assert out.tolist() == [0, 4, 7, 9]


def test_lineage_keeps_a_nod_and_removes_the_dragged_elbow():
    reaches = [
        Reach(0.5, 1.0, (0.3, 0.0, 0.0), ("RHand",)),
        Reach(0.5, 1.0, (0.1, 0.0, 0.0), ("RElbow",)),
        Reach(0.8, 0.5, (0.0, 0.0, 0.05), ("Head",)),
    ]
    ds = reach_positions(reaches, joints=["RHand", "RElbow", "Head"], duration=2.5)
    v = kinelab.speed(ds)
    bells = kinelab.find_bells(find_extrema(v), v)
    sk = kinelab.Skeleton([("Neck", "Head"), ("Neck", "RElbow"), ("RElbow", "RHand")])
    out = kinelab.prune(bells, v, rule="lineage", skeleton=sk)
    verdict = dict(zip(out["joint"], out["kept"], strict=True))
    assert verdict == {"RHand": True, "RElbow": False, "Head": True}
    paper = kinelab.prune(bells, v, rule="paper", skeleton=sk)
    assert not dict(zip(paper["joint"], paper["kept"], strict=True))["Head"]


def _carried_forearm(elbow_m: float):
    """A hand reach of 5 cm with an elbow bell of ``elbow_m`` over the same span."""
    reaches = [
        Reach(0.5, 0.6, (0.05, 0.0, 0.0), ("RHand",)),
        Reach(0.5, 0.6, (elbow_m, 0.0, 0.0), ("RElbow",)),
    ]
    ds = reach_positions(reaches, joints=["RHand", "RElbow"], duration=1.8, units="m")
    v = kinelab.speed(ds)
    bells = kinelab.find_bells(find_extrema(v), v)
    sk = kinelab.Skeleton([("RElbow", "RHand")])
    return bells, v, sk


@pytest.mark.parametrize(
    ("elbow_m", "margin", "hand_kept"),
    [
        (0.055, 0.25, True),  # a near tie (elbow 10 % farther) goes to the hand
        (0.055, 0.0, False),  # the plain comparison gives it to the elbow
        (0.045, 0.0, True),
        (0.070, 0.25, False),  # an elbow 40 % farther still takes the movement
    ],
)
def test_lineage_gives_a_near_tie_to_the_descendant(elbow_m, margin, hand_kept):
    bells, v, sk = _carried_forearm(elbow_m)
    out = kinelab.prune(bells, v, rule="lineage", skeleton=sk, distal_margin=margin)
    verdict = dict(zip(out["joint"], out["kept"], strict=True))
    assert verdict == {"RHand": hand_kept, "RElbow": not hand_kept}
    assert out.attrs["rule_params"]["distal_margin"] == margin


def test_distal_margin_removes_the_elbow_points_of_small_reaches():
    # A held-out seed of the 'small' family (2-6 cm reaches, 60 Hz, 0.9 mm noise) where the
    # plain comparison hands the hand's reaches to the elbow: 6 false elbow points in 40 s
    # (measured), 2 with the margin (both where the hand is occluded and the elbow is not).
    rec = random_recording("small", 102, duration=40.0)
    plain = evaluate_family(rec, kinelab.segment(rec.positions, distal_margin=0.0))
    default = evaluate_family(rec, kinelab.segment(rec.positions))
    assert plain["false_per_min"] >= 6.0
    assert default["false_per_min"] <= 3.0
    assert default["f1@100"] >= plain["f1@100"] + 0.03


def test_distal_margin_is_checked():
    bells, v, sk = _carried_forearm(0.05)
    with pytest.raises(KinelabError, match="distal_margin"):
        kinelab.prune(bells, v, rule="lineage", skeleton=sk, distal_margin=-0.1)


def test_families_are_randomised_and_reproducible():
    a = random_recording("small", 7, duration=5.0)
    b = random_recording("small", 7, duration=5.0)
    assert a.positions.equals(b.positions) and a.params == b.params
    rates = {random_recording(f, s, duration=3.0).params["rate"] for f in FAMILIES for s in (0, 1)}
    assert len(rates) >= 3 and min(rates) >= 50 and max(rates) <= 240
    pre = random_recording("still", 1, duration=3.0, prefix=True)
    assert all(str(m).startswith("Subj:") for m in pre.positions["marker"].values)
    with pytest.raises(KinelabError):
        random_recording("nope", 1)


# Held-out family seeds (benchmarks/bench_accuracy.py chooses on still/dense seeds 0-3):
# measured with the defaults, 30 s each: see the floors below.
@pytest.mark.parametrize("family", ["creep", "small", "large", "noisy"])
def test_held_out_family_accuracy_floor(family):
    rec = random_recording(family, 200, duration=30.0)
    e = evaluate_family(rec, kinelab.segment(rec.positions))
    assert e["f1@100"] >= 0.85
    assert abs(e["bias_start"]) <= 0.02 and abs(e["bias_end"]) <= 0.02
    broken = evaluate_family(rec, kinelab.segment(rec.positions, cutoff=None, rule="none"))
    assert broken["f1@100"] < e["f1@100"]


def test_interval_iou_and_signed_errors():
    assert interval_iou([], []) == 1.0
    assert interval_iou([(0.0, 1.0)], [(2.0, 3.0)]) == 0.0
    assert signed_errors([1.02], [1.0], 0.05).tolist() == pytest.approx([0.02])


@pytest.mark.parametrize("rate", [60.0, 100.0, 240.0])
def test_a_brief_stop_is_one_boundary_at_its_middle(rate):
    """Stops shorter than ``min_pause`` (0.2 s) give one boundary halfway through the stop,
    longer ones an arrival and a departure at the true end and start."""
    stops = (0.06, 0.15, 0.3, 0.6)
    t0, chain = 0.5, []
    for k, stop in enumerate((*stops, None)):
        chain.append(Reach(t0, 0.6, (0.25 * (-1) ** k, 0.0, 0.0)))
        t0 += 0.6 + (stop or 0.0)
    ds = reach_positions(chain, rate=rate, duration=t0 + 0.5, units="m", noise=5e-4, seed=0)
    v = kinelab.speed(ds)
    bells = kinelab.find_bells(find_extrema(v), v)
    assert len(bells) == len(chain)
    start, end = bells["start"].to_numpy(), bells["end"].to_numpy()
    frame = 1.0 / rate
    for k, stop in enumerate(stops):
        if stop < 0.2:  # one boundary, shared by the two bells, in the stop's middle
            assert end[k] == start[k + 1]
            middle = chain[k].end + stop / 2
            assert abs(end[k] - middle) <= max(2 * frame, 0.01)
        else:  # two: where the hand arrives and where it leaves
            assert abs(end[k] - chain[k].end) <= max(2 * frame, 0.01)
            assert abs(start[k + 1] - chain[k + 1].t0) <= max(2 * frame, 0.01)
    every = kinelab.find_bells(find_extrema(v, min_pause=0.0), v)  # every stop: two
    assert len(every) == len(chain)
    assert (every["start"].to_numpy()[1:] > every["end"].to_numpy()[:-1]).all()


def _brief_stop(creep: bool, rate: float, noise_mm: float, **kw):
    """The arrival and departure frames of a 0.12 s stop between two reaches.

    ``creep``: the hand drifts 7 mm through the stop (mean 30-40 mm/s, below the rest
    speed), as the labelled hands do through a grasp; otherwise it truly rests.
    """
    from kinelab.speed import rest_noise, speed

    reaches = [Reach(0.5, 0.8, (0.3, 0.0, 0.0)), Reach(1.42, 0.8, (-0.2, 0.1, 0.0))]
    if creep:
        reaches.append(Reach(1.21, 0.3, (0.0, 0.0, 0.007)))
    ds = reach_positions(reaches, rate=rate, noise=noise_mm / 1000, duration=3.0)
    noise = rest_noise(ds)["speed"].to_dict()
    ex = find_extrema(speed(ds), rest_speed=0.05, noise_speed=noise, **kw)
    stop = ex[(ex.time > 1.0) & (ex.time < 1.7)]
    assert stop["kind"].tolist() == ["rest-start", "rest-end"]
    return stop["index"].tolist()


@pytest.mark.parametrize(
    ("rate", "noise_mm"), [(50.0, 0.3), (120.0, 0.3), (120.0, 1.0), (240.0, 0.3), (240.0, 1.0)]
)
def test_a_brief_true_rest_keeps_two_boundaries_a_creeping_stop_one(rate, noise_mm):
    # pause_noise: the true rest averages 1-1.4 times the noise speed, the creep 4-15 times
    arrive, depart = _brief_stop(False, rate, noise_mm, pause_noise=3.0)
    assert (depart - arrive) / rate > 0.08  # both kept, about the true 0.12 s apart
    arrive, depart = _brief_stop(True, rate, noise_mm, pause_noise=3.0)
    assert arrive == depart  # one boundary, at the middle
    # pause_noise=0 (and pause_speed=0): every brief stop is collapsed
    arrive, depart = _brief_stop(False, rate, noise_mm, pause_noise=0.0)
    assert arrive == depart


def test_pause_noise_limit_is_recorded_and_zero_without_the_noise_speed():
    ds = reach_positions([Reach(0.5, 0.8, (0.3, 0.0, 0.0))], noise=0.0005)
    v = kinelab.speed(ds)
    with pytest.raises(KinelabError, match="pause_noise"):
        find_extrema(v, pause_noise=-1.0, noise_speed={"RHand": 0.01})
    ex = find_extrema(v, pause_noise=3.0, noise_speed={"RHand": 0.01})
    assert ex.attrs["pause_noise"] == 3.0
    assert ex.attrs["pause_speed_by_joint"] == {"RHand": pytest.approx(0.03)}
    for given in (None, {}, {"RHand": float("nan")}):  # no noise term: limit 0
        ex = find_extrema(v, pause_noise=3.0, noise_speed=given)
        assert ex.attrs["pause_speed_by_joint"] == {"RHand": 0.0}
    seg = kinelab.segment(ds)  # one reach: no brief stop, so no noise estimated
    assert seg.params["extrema"]["pause_noise"] == kinelab.settings.DEFAULTS.pause_noise
    assert seg.params["pause_speed_by_joint"] == {"RHand": None}
    # two reaches with a 0.15 s stop between them: the default estimates the hand's noise
    two = reach_positions(
        [Reach(0.5, 0.8, (0.3, 0.0, 0.0)), Reach(1.45, 0.8, (-0.3, 0.0, 0.0))],
        duration=3.0,
        noise=0.0005,
    )
    seg = kinelab.segment(two)
    limit = seg.params["pause_speed_by_joint"]["RHand"]
    assert 0.002 < limit / kinelab.settings.DEFAULTS.pause_noise < 0.01  # 0.5 mm: ~5 mm/s
    assert limit == pytest.approx(
        kinelab.settings.DEFAULTS.pause_noise * rest_noise(two).loc["RHand", "speed"], rel=1e-12
    )


def test_the_noise_is_estimated_only_for_joints_with_a_brief_stop():
    from kinelab.speed import RestNoise

    two = reach_positions(
        [Reach(0.5, 0.8, (0.3, 0.0, 0.0)), Reach(1.45, 0.8, (-0.3, 0.0, 0.0))],
        duration=3.0,
        noise=0.0005,
        joints=("RHand", "Head"),
        origin={"Head": (0.0, 0.0, 1.7)},
    )
    still = two.copy(deep=True)  # the head does not move: no brief stop
    still["position"].values[:, 1] = (0.0, 0.0, 1.7)
    still["position"].values[:, 1] += np.random.default_rng(1).normal(0, 0.0005, (len(two.time), 3))
    noise = RestNoise(still)
    assert "Head" in noise and "Nose" not in noise and noise.known == {}  # nothing estimated
    ex = find_extrema(kinelab.speed(still), noise_speed=noise)
    assert list(noise.known) == ["RHand"]
    assert ex.attrs["pause_speed_by_joint"]["Head"] is None
    assert noise["Head"] == pytest.approx(rest_noise(still).loc["Head", "speed"], rel=1e-12)
    # the same boundaries as with every joint's noise given at once
    every = {str(k): float(x) for k, x in rest_noise(still)["speed"].items()}
    eager = find_extrema(kinelab.speed(still), noise_speed=every)
    assert ex.equals(eager)
    assert eager.attrs["pause_speed_by_joint"]["Head"] == pytest.approx(
        kinelab.settings.DEFAULTS.pause_noise * every["Head"]
    )


def test_the_default_keeps_true_brief_rests_on_a_training_recording():
    # TRAIN family still, seed 3 (120 Hz, 0.86 mm noise; measured by bench_accuracy's
    # protocol): with every brief stop collapsed (pause_noise=0) F1 at +-50 ms is 0.926,
    # the default keeps the true 0.1-0.2 s rests' two boundaries: 1.000
    rec = random_recording("still", 3, duration=40.0)
    default = evaluate_family(rec, kinelab.segment(rec.positions))
    collapsed = evaluate_family(rec, kinelab.segment(rec.positions, extrema={"pause_noise": 0.0}))
    assert default["f1@50"] == pytest.approx(1.0, abs=1e-9)
    assert collapsed["f1@50"] == pytest.approx(0.926, abs=0.002)
    assert default["f1@100"] == collapsed["f1@100"] == pytest.approx(1.0)


def _braking_stop(rate: float, creep: float = 0.02, end: float = 2.2, start: float = 3.2):
    """Hand speed (m/s) of two reaches that brake steadily into a stop the hand creeps through.

    The first reach rises to 0.6 m/s at 0.7 s and slows *linearly* to the creep at ``end``
    (the knee, where its labellers mark the end of the movement); the next leaves the creep
    at ``start`` the same way. During the stop the hand creeps at 10-30 mm/s (slowest at
    its middle). A linear flank is not minimum-jerk: the onset read from its 20 % and 50 %
    points lands 18 % of its 1.5 s beyond the knee (0.27 s).
    """
    t = np.arange(0.0, 5.5, 1.0 / rate)
    up = 0.6 * np.sin(np.pi / 2 * np.clip((t - 0.2) / 0.5, 0, 1)) ** 2
    down = 0.6 * np.sin(np.pi / 2 * np.clip((5.2 - t) / 0.5, 0, 1)) ** 2
    reach = np.where(t < 0.7, up, np.where(t < end, 0.6 * (end - t) / (end - 0.7), 0.0))
    reach += np.where(t > 4.7, down, np.where(t > start, 0.6 * (t - start) / (4.7 - start), 0.0))
    middle = 0.5 * (end + start)
    wobble = creep * (1 - 0.5 * np.cos(2 * np.pi * (t - middle) / (start - end)))
    s = reach + wobble * ((t > 0.7) & (t < 4.7))
    return xr.DataArray(
        s[:, None], dims=("time", "marker"), coords={"time": t, "marker": ["RHand"]}
    )


def _stop_times(v, **kw):
    ex = find_extrema(v, rest_speed=0.05, **kw)
    stop = ex[(ex.time > 1.0) & (ex.time < 4.5)]
    assert stop["kind"].tolist() == ["rest-start", "rest-end"]
    return stop["time"].tolist()


@pytest.mark.parametrize("rate", [50.0, 60.0, 100.0, 240.0])
def test_knee_places_a_creeping_stop_where_the_braking_flank_meets_its_level(rate):
    v = _braking_stop(rate)
    creeping = {"RHand": 0.002}  # the stop's mean speed, ~0.02 m/s, is 10x this noise speed
    # the onset read from the flank: 0.27-0.30 s inside the stop at every rate (measured)
    arrive, depart = _stop_times(v, noise_speed=creeping, knee_level=0.0)
    assert 0.25 < arrive - 2.2 < 0.32 and 0.25 < 3.2 - depart < 0.32
    # the knee: where the flank comes down to twice the stop's median speed (~0.04 m/s),
    # 0.4 m/s^2 braking -> 30-35 ms before the true knee (measured 2.167-2.18 / 3.22-3.233 s)
    arrive, depart = _stop_times(v, noise_speed=creeping, knee_level=2.0)
    assert -0.045 < arrive - 2.2 < -0.015 and -0.045 < 3.2 - depart < -0.015
    # a joint resting there (the stop below pause_noise x its noise speed): the onset stays
    rest = _stop_times(v, noise_speed={"RHand": 0.01}, knee_level=2.0)
    assert rest == _stop_times(v, noise_speed=creeping, knee_level=0.0)
    # a tail shorter than knee_tail is read as a minimum-jerk flank: the onset stays
    # (with the shape test off: the linear flank's shape moves it, below)
    short = _stop_times(v, noise_speed=creeping, knee_level=2.0, knee_tail=0.35, knee_shape=0)
    assert short == rest


def test_knee_leaves_minimum_jerk_reaches_into_creep_and_rest_alone():
    # the synthetic truth: minimum-jerk reaches ending in still pauses (TRAIN family) or in
    # pauses the hand wobbles through at 5-25 mm/s (held-out family `creep`, a seed it is
    # never scored on): the flank meets twice the stop's level within knee_tail (0.15 s) of
    # the onset, so every boundary stays where the onset placement puts it
    for family, seed in (("still", 0), ("creep", 7)):
        rec = random_recording(family, seed, duration=30.0)
        off = kinelab.segment(rec.positions, extrema={"knee_level": 0.0})
        on = kinelab.segment(rec.positions, extrema={"knee_level": 2.0})
        a = off.extrema[["joint", "index", "kind"]].reset_index(drop=True)
        b = on.extrema[["joint", "index", "kind"]].reset_index(drop=True)
        assert a.equals(b), family
        assert on.params["extrema"]["knee_level"] == 2.0
        assert on.extrema.attrs["knee_tail"] == kinelab.settings.DEFAULTS.knee_tail


def test_flank_shape_tells_a_steadily_braking_flank_from_a_minimum_jerk_one():
    from kinelab.extrema import _flank_shape

    # from the stop (index 0) out to the peak; ratio of 50->20 % to peak->50 % times
    u = np.linspace(0.0, 0.5, 3001)  # phase of a minimum-jerk reach, onset to peak
    mj = 16 * u**2 * (1 - u) ** 2
    assert _flank_shape(mj) == pytest.approx(0.374, abs=0.001)
    assert _flank_shape(np.linspace(0.0, 1.0, 3001)) == pytest.approx(0.6, abs=0.001)
    # on a creep of 3 % of the peak the minimum-jerk flank reads 0.37-0.38 (measured 0.376)
    assert _flank_shape(mj + 0.03) == pytest.approx(0.376, abs=0.005)
    assert _flank_shape(np.array([0.0, 1.0])) == 0.0


@pytest.mark.parametrize("rate", [50.0, 60.0, 100.0, 240.0])
def test_knee_shape_moves_a_steady_flank_whatever_its_tail(rate):
    v = _braking_stop(rate)
    creeping = {"RHand": 0.002}
    onset = _stop_times(v, noise_speed=creeping, knee_level=0.0)
    knee = _stop_times(v, noise_speed=creeping, knee_level=2.0, knee_shape=0.0)
    # a tail (0.30 s) shorter than knee_tail (0.35 s): the tail test alone leaves the onset,
    # the shape test (the linear flank reads 0.6 >= 0.5) moves both to the knee
    long_tail = {"knee_level": 2.0, "knee_tail": 0.35}
    assert _stop_times(v, noise_speed=creeping, **long_tail, knee_shape=0.0) == onset
    assert _stop_times(v, noise_speed=creeping, **long_tail, knee_shape=0.5) == knee
    arrive, depart = knee
    assert -0.045 < arrive - 2.2 < -0.015 and -0.045 < 3.2 - depart < -0.015
    # above the flank's ratio the shape test does not fire
    assert _stop_times(v, noise_speed=creeping, **long_tail, knee_shape=0.7) == onset
    # a resting joint keeps its onsets whatever the flank's shape
    rest = _stop_times(v, noise_speed={"RHand": 0.01}, **long_tail, knee_shape=0.5)
    assert rest == onset


def test_knee_shape_leaves_a_minimum_jerk_flank_into_creep_at_its_onset():
    # two minimum-jerk reaches (0.6 m/s peaks, 1.0 s) around a stop crept through at
    # 20-30 mm/s: each flank reads ~0.38 < 0.5, and with a knee_tail longer than the
    # tail the boundaries stay at the onsets, at every setting of knee_shape below 0.38
    rate = 100.0
    t = np.arange(0.0, 4.0, 1.0 / rate)

    def mj(t0: float) -> np.ndarray:
        u = np.clip(t - t0, 0.0, 1.0)
        return 0.6 * 16 * u**2 * (1 - u) ** 2

    s = mj(0.2) + mj(2.2) + 0.025 * ((t > 1.1) & (t < 2.3))
    v = xr.DataArray(s[:, None], dims=("time", "marker"), coords={"time": t, "marker": ["RHand"]})
    kw = {"noise_speed": {"RHand": 0.002}, "rest_speed": 0.05, "knee_level": 2.0}

    def stop(**more):
        ex = find_extrema(v, **kw, knee_tail=1.0, **more)
        ex = ex[(ex.time > 0.8) & (ex.time < 2.6)]
        assert ex["kind"].tolist() == ["rest-start", "rest-end"]
        return ex["time"].tolist()

    onset = stop(knee_shape=0.0)
    assert stop(knee_shape=0.5) == onset
    assert stop(knee_shape=0.3) != onset  # not vacuous: 0.38 >= 0.3 moves them


@pytest.mark.parametrize(
    "kw", [{"knee_level": -1.0}, {"knee_tail": float("nan")}, {"knee_shape": -0.5}]
)
def test_bad_knee_settings_raise(kw):
    with pytest.raises(KinelabError, match="knee"):
        find_extrema(_braking_stop(60.0), **kw)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_lognormal_reach_ends_where_the_hand_comes_to_rest(seed):
    """``placement="settle"`` (rule 6): a flank not minimum-jerk ends at its floor.

    Plamondon's lognormal reaches of the foreign generator (benchmarks/foreign.py: 120-150
    Hz, 28-32 markers, tremor, drift, 1/f noise), true end where the intended speed is zero.
    The minimum-jerk onset read from the flank's 20 % and 50 % points ended them a median
    86 ms early (F1 at +-50 ms 0.50); settled, measured: F1@50 0.95 / 1.0, median end
    error +3 / -14 ms, starts -6 / -10 ms (seeds 0 / 1, 20 s).
    """
    from benchmarks.foreign import foreign_recording

    rec = foreign_recording("plamondon", seed, duration=20.0)
    flat = evaluate_family(rec, kinelab.segment(rec.positions, extrema={"placement": "settle"}))
    assert flat["f1@100"] == 1.0
    assert flat["f1@50"] >= 0.9
    assert abs(flat["bias_end"]) <= 0.02 and abs(flat["bias_start"]) <= 0.015


@pytest.mark.parametrize("rate", [50.0, 60.0, 100.0, 240.0])
def test_knees_first_measures_a_creeping_stop_between_its_knees(rate):
    # the braking stop: onsets 0.44 s apart, knees ~1.06 s apart (measured at every rate);
    # with min_pause between the two, the order of the rules decides
    v = _braking_stop(rate)
    creeping = {"RHand": 0.002}
    kw = {"rest_speed": 0.05, "noise_speed": creeping, "knee_level": 2.0, "min_pause": 0.6}

    def stop(**more):
        ex = find_extrema(v, **kw, **more)
        return ex[(ex.time > 1.0) & (ex.time < 4.5)]

    first = stop(knees_first=True)
    assert first["kind"].tolist() == ["rest-start", "rest-end"]
    arrive, depart = first["time"].tolist()
    assert -0.045 < arrive - 2.2 < -0.015 and -0.045 < 3.2 - depart < -0.015  # the knees
    after = stop(knees_first=False)  # measured between the onsets: brief, one boundary
    assert after["time"].nunique() == 1 and 2.4 < after["time"].iloc[0] < 3.0
    assert first.attrs["knees_first"] is True and after.attrs["knees_first"] is False
    # a stop longer than min_pause either way: the order does not matter
    kw["min_pause"] = 0.2
    assert stop(knees_first=True)["time"].tolist() == stop(knees_first=False)["time"].tolist()


def _moving_start(rate: float, lead: float = 0.03, dip: bool = False) -> xr.DataArray:
    """A run that starts with the hand creeping forward at ``lead`` m/s, speeding up
    (+0.02 m/s per s), into a 1 s minimum-jerk reach at 0.4 s, then still; with ``dip``
    the lead-in slows to a floor at 0.1 s first."""
    t = np.arange(0.0, 3.0, 1.0 / rate)
    u = np.clip(t - 0.4, 0.0, 1.0)
    s = 0.6 * 16 * u**2 * (1 - u) ** 2 + np.where(t < 1.4, lead + 0.02 * t, 0.0)
    s = np.where(t < 1.4, s, 0.001)
    if dip:
        s = s - np.where(t < 0.2, 0.01 * (1 - np.abs(t - 0.1) / 0.1), 0.0)
    return xr.DataArray(
        s[:, None], dims=("time", "marker"), coords={"time": t, "marker": ["RHand"]}
    )


@pytest.mark.parametrize("rate", [50.0, 60.0, 100.0, 240.0])
def test_moving_edges_start_a_bell_the_joint_was_already_moving_in_at_the_edge(rate):
    def first_start(v, **kw):
        ex = find_extrema(v, rest_speed=0.05, noise_speed={"RHand": 0.002}, **kw)
        return float(ex[ex["kind"] == "rest-end"]["time"].iloc[0])

    v = _moving_start(rate)
    # the onset read from the reach's flank: near the reach's onset (0.4 s), not the edge
    onset = first_start(v, moving_edges=False)
    assert 0.3 < onset < 0.5
    # creeping at 30 mm/s (15 x the noise speed) and speeding up from the first sample:
    # the movement was under way when the run began
    assert first_start(v) == 0.0
    # a joint whose first sample is below the pause_noise limit (4.75 x 10 mm/s) rests
    slow = find_extrema(v, rest_speed=0.05, noise_speed={"RHand": 0.01})
    assert float(slow[slow["kind"] == "rest-end"]["time"].iloc[0]) == onset
    # a floor before the crossing: the joint was seen slowing down, the onset stays
    assert first_start(_moving_start(rate, dip=True)) == pytest.approx(onset, abs=1.5 / rate)
    assert first_start(_moving_start(rate, dip=True)) > 0.25
    # the same at a run's end: the reversed signal ends at its last sample
    back = v.copy(data=v.values[::-1])
    ex = find_extrema(back, rest_speed=0.05, noise_speed={"RHand": 0.002})
    last = ex[ex["kind"] == "rest-start"]["index"].iloc[-1]
    assert last == v.sizes["time"] - 1
    assert find_extrema(v, moving_edges=False).attrs["moving_edges"] is False

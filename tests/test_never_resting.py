"""Issue 10: a joint that never rests (a dancer's hand, a wheelchair racer's arms).

``rest_speed="auto"`` once put such a joint "at rest" most of the time -- three times its
slowest phases -- and found almost none of its movements. These tests check the cap of
:func:`kinelab.extrema.calibrate_rest` on known truth (overlapping minimum-jerk reaches
that never stop: every boundary is a speed minimum), that still or noisy joints and the
labelled reaches are left alone, and the real recordings where it mattered.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import kinelab
from kinelab.extrema import calibrate_rest
from kinelab.synthetic.reaches import never_resting, score_boundaries
from tests.conftest import shared_file


def test_calibrate_rest_caps_a_joint_that_never_rests_and_not_a_noisy_still_one():
    t = np.arange(0.0, 20.0, 0.01)
    cyclic = 2.0 + 1.5 * np.sin(2 * np.pi * t)  # 0.5-3.5 m/s strokes at 1 Hz
    scale = np.percentile(cyclic, 95)
    assert calibrate_rest(cyclic, noise_speed=0.005) == pytest.approx(0.1 * scale)
    assert calibrate_rest(cyclic) == pytest.approx(0.1 * scale)  # noise unknown: the floor
    # a floor the joint's noise explains is noise, whatever its level: not capped
    assert calibrate_rest(cyclic, noise_speed=1.0) > 0.9 * np.min(cyclic) * 3
    rng = np.random.default_rng(0)
    still = np.linalg.norm(rng.normal(0.0, 0.03, (3000, 3)), axis=1)  # noise alone, ~48 mm/s
    noise_speed = float(np.mean(still))
    uncapped = calibrate_rest(still, noise_speed=np.inf)
    assert calibrate_rest(still, noise_speed=noise_speed) == uncapped
    assert uncapped > 0.05
    # a reaching hand whose slowest phases are a few cm/s: unchanged
    reaching = np.r_[np.full(400, 0.03), np.full(600, 1.2)]
    assert calibrate_rest(reaching, noise_speed=0.002) == pytest.approx(0.09)


def test_never_resting_truth_is_what_it_says():
    ds, truth = never_resting(3, duration=12.0, rate=120.0, noise=0.0)
    v = kinelab.speed(ds, cutoff=None).sel(marker="RHand").values
    assert (v < 0.05).mean() < 0.01  # never at rest (a reversal may touch 0.03 m/s)
    i = np.searchsorted(ds["time"].values, truth)
    assert np.all(v[i] <= v[np.maximum(i - 3, 0)]) and np.all(v[i] <= v[i + 3])  # minima
    assert 10 <= truth.size <= 40


def test_a_hand_that_never_rests_is_cut_at_its_speed_minima():
    scores = []
    for seed in range(3):
        ds, truth = never_resting(
            seed, rate=(50.0, 100.0, 240.0)[seed], units=("m", "mm")[seed % 2]
        )
        seg = kinelab.segment(ds, model="markers")
        bells = seg.bells[seg.bells["joint"] == "RHand"]
        found = np.unique(np.r_[bells["start"].to_numpy(), bells["end"].to_numpy()])
        found = found[(found > 0.3) & (found < 25.7)]
        scores.append(score_boundaries(found, truth, 0.05)["f1"])
        rest = seg.params["rest_speed_by_joint"]["RHand"]
        assert 0.05 < rest < 0.15  # 10 % of its 95th percentile speed, not 3x its dips
    # before the cap: rest speeds of 0.4-0.9 m/s and F1 0.3 (mean), 0.0 (worst)
    assert min(scores) >= 0.85
    assert np.mean(scores) >= 0.93


def test_real_recordings_of_joints_that_never_rest():
    path = shared_file("kineticstoolkit/kinematics_racing_propulsion.c3d")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)
        seg = kinelab.segment(kinelab.load(path))
    v = seg.speed.sel(marker="RHand").values
    bells = seg.bells[seg.bells["joint"] == "RHand"]
    # 10 s of wheelchair racing, 1.3-5.8 m/s: once no bell at all (rest speed 5.3 m/s)
    assert len(bells) >= 30 and bells["kept"].all()
    assert seg.params["rest_speed_by_joint"]["RHand"] < 0.6
    # every boundary between two of its bells is a local minimum of its speed
    inner = np.searchsorted(seg.speed["time"].values, bells["start"].to_numpy()[1:])
    assert all(v[i] <= v[max(i - 2, 0) : i + 3].min() + 1e-12 for i in inner)

    dance = shared_file("mocaptoolbox/mcdemodata.mat")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)
        seg = kinelab.segment(kinelab.load(dance, name="dance1"))
    # 25 s of dance, the hand never still (0.05-1.0 m/s): 7 hand bells before, now >= 40
    assert (seg.segments["joint"] == "RHand").sum() >= 40

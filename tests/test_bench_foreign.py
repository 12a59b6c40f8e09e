"""The foreign synthetic dancer (benchmarks/foreign.py): its truth is what it says it is,
and the benchmark's scoring runs (benchmarks/bench_foreign.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import kinelab
from benchmarks.bench_foreign import METHODS, score_recording
from benchmarks.foreign import FAMILIES, MARKER_SETS, foreign_recording


def _rows(rec, joint):
    return rec.truth[rec.truth["joint"] == joint].reset_index(drop=True)


def _index(rec, times):
    t = rec.positions["time"].values
    return np.clip(np.searchsorted(t, times), 0, t.size - 1)


@pytest.mark.parametrize("family", ["plamondon", "corrective"])
def test_intended_speed_is_zero_outside_each_movement_and_positive_inside(family):
    rec = foreign_recording(family, 0, duration=20.0)
    rate = rec.positions.attrs["rate"]
    for joint in ("RHand", "Head", "LHand"):
        rows, v = _rows(rec, joint), rec.intended_speed[joint]
        assert len(rows) >= (1 if joint == "LHand" else 3)
        busy = np.zeros(v.size, bool)
        for _, r in rows.iterrows():
            i0, i1 = _index(rec, [r["start"], r["end"]])
            busy[i0 + 1 : i1 - 1] = True
            inner = v[i0 + 2 : i1 - 2]
            assert inner.size and (inner > 0).all()  # moving all along its interval
            assert r["start"] < r["peak"] < r["end"]
        # two samples clear of every interval, the intended joint is exactly still
        quiet = ~np.convolve(busy, np.ones(5), mode="same").astype(bool)
        assert quiet.sum() > 0.2 * v.size
        assert np.abs(v[quiet]).max() < 1e-9 * rate
    # head nods come in halves: down then up
    kinds = _rows(rec, "Head")["kind"].tolist()
    assert kinds[0::2] == ["nod down"] * len(kinds[0::2])
    assert kinds[1::2] == ["nod up"] * len(kinds[1::2])


def test_measured_hand_speed_at_a_true_start_is_at_its_rest_level():
    rec = foreign_recording("skewed", 2, duration=30.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        v = kinelab.speed(kinelab.joint_centres(rec.positions)).sel(marker="RHand").values
    rows = _rows(rec, "RHand")
    t = rec.positions["time"].values
    at_start, pause_level, peaks = [], [], []
    for k in range(1, len(rows)):
        gap = rows["start"][k] - rows["end"][k - 1]
        if gap < 0.6:
            continue
        pause = (t > rows["end"][k - 1] + 0.2) & (t < rows["start"][k] - 0.2)
        if not np.isfinite(v[pause]).all():
            continue
        i0 = int(np.searchsorted(t, rows["start"][k], side="right")) - 1  # last sample <= it
        ip = int(_index(rec, [rows["peak"][k]])[0])
        at_start.append(v[i0])
        pause_level.append(np.percentile(v[pause], 90))
        peaks.append(v[ip])
    assert len(at_start) >= 5
    at_start, pause_level, peaks = map(np.asarray, (at_start, pause_level, peaks))
    # at the true start the hand is still at rest: within the pause's noise (plus the
    # zero-phase filter's spread), a few percent of the reach's peak speed
    assert np.median(at_start) < 2.0 * np.median(pause_level)
    assert np.median(at_start / peaks) < 0.05


def test_overlapping_reaches_have_a_dip_and_corrections_do_not():
    rec = foreign_recording("overlap", 1, duration=40.0)
    rows, v = _rows(rec, "RHand"), rec.intended_speed["RHand"]
    pairs = 0
    for k in range(1, len(rows)):
        if rows["start"][k] < rows["end"][k - 1]:
            ia, ib = _index(rec, [rows["peak"][k - 1], rows["peak"][k]])
            assert v[ia : ib + 1].min() < 0.6 * min(v[ia], v[ib])
            pairs += 1
    assert pairs >= 3
    rec = foreign_recording("corrective", 1, duration=30.0)
    rows, v = _rows(rec, "RHand"), rec.intended_speed["RHand"]
    assert (rows["kind"] == "reach+correction").all()
    for _, r in rows.iterrows():
        i0, i1 = _index(rec, [r["start"], r["end"]])
        inner = v[i0:i1]
        # no deep dip: after the peak the speed falls, with at most a shallow dip
        after = inner[int(np.argmax(inner)) :]
        tail = after[: max(1, int(0.8 * after.size))]
        drops = np.maximum.accumulate(tail[::-1])[::-1] - tail  # depth below a later peak
        later_peak = np.maximum.accumulate(tail[::-1])[::-1]
        assert (drops <= 0.5 * later_peak + 1e-9).all()


def test_recordings_vary_and_kinelab_reads_both_marker_sets():
    seen_sets, seen_rates, seen_units = set(), set(), set()
    for family in FAMILIES:
        for seed in range(3):
            rec = foreign_recording(family, seed, duration=4.0)
            p = rec.params
            seen_sets.add(p["marker_set"])
            seen_rates.add(p["rate"])
            seen_units.add(p["units"])
            assert rec.positions.attrs["units"] == p["units"]
    assert seen_sets == set(MARKER_SETS) and seen_units == {"mm", "m"}
    assert min(seen_rates) <= 60 and max(seen_rates) >= 200
    for marker_set in MARKER_SETS:
        rec = next(
            r
            for s in range(10)
            if (r := foreign_recording("noisy", s, duration=3.0)).params["marker_set"] == marker_set
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            jc = kinelab.joint_centres(rec.positions)
        names = {str(m) for m in jc["marker"].values}
        assert {"RHand", "RWrist", "RElbow", "Head", "LHand", "LWrist"} <= names
        # the joint centres kinelab computes are the generator's (before noise: within
        # a few mm of noise, drift and tremor)
        # kinelab's hand centre may sit off the generator's (Plug-in Gait's rules put it
        # in the palm) but moves with it: the same speed
        got = kinelab.speed(jc).sel(marker="RHand").values
        rate = rec.positions.attrs["rate"]
        want = (
            np.linalg.norm(
                np.gradient(rec.joint_centres["position"].sel(marker="RHand").values, axis=0),
                axis=1,
            )
            * rate
        )
        ok = np.isfinite(got)
        assert np.corrcoef(got[ok], want[ok])[0, 1] > 0.95


def test_same_seed_same_recording():
    a = foreign_recording("scales", 5, duration=3.0)
    b = foreign_recording("scales", 5, duration=3.0)
    assert a.truth.equals(b.truth)
    np.testing.assert_array_equal(a.positions["position"].values, b.positions["position"].values)


def test_scoring_runs_on_a_tiny_recording():
    rec = foreign_recording("skewed", 0, duration=8.0)
    for name, method in METHODS.items():
        e = score_recording(rec, method)
        assert 0.0 <= e["f1@100"] <= 1.0 and 0.0 <= e["f1@50"] <= e["f1@100"] + 1e-12
        assert e["n_reaches"] == int((rec.truth["joint"] == "RHand").sum())
        assert e["family"] == "skewed" and e["minutes"] == pytest.approx(8.0 / 60.0, abs=0.01)
        if method is None:
            assert np.isnan(e["false_per_min"])
        else:
            assert e["false_per_min"] >= 0 and 0 <= e["distractors_kept"] <= 1, name

"""The synthetic dancer: determinism, known truth, geometry, noise, gaps, sway, sample files."""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.signal import find_peaks

import kinelab
from kinelab.errors import KinelabError
from kinelab.model.skeleton import Skeleton
from kinelab.synthetic.dancer import (
    GEOMETRY,
    JOINTS,
    MARKERS,
    SKELETON,
    synthetic_dancer,
)
from kinelab.synthetic.reaches import minimum_jerk_profile

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "data_samples"


def joint(rec, name: str) -> np.ndarray:
    return rec.joint_centres.position.sel(marker=name).values


def marker(rec, name: str) -> np.ndarray:
    return rec.positions.position.sel(marker=name).values


def speed(p: np.ndarray, rate: float) -> np.ndarray:
    """Speed in m/s from mm positions, central differences."""
    return np.linalg.norm(np.gradient(p, axis=0), axis=1) * rate / 1000.0


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.fixture(scope="module")
def clean():
    """Noiseless, gap-free, sway-free recording (exact geometry in the body frame)."""
    return synthetic_dancer(duration=20.0, rate=100.0, seed=5, noise=0.0, sway=0.0)


@pytest.fixture(scope="module")
def swaying():
    """Noiseless recording with sway and both distractors."""
    return synthetic_dancer(
        duration=20.0, rate=100.0, seed=6, noise=0.0, distractors=("head_nod", "left_reach")
    )


# --- structure and determinism --------------------------------------------------------


def test_structure():
    rec = synthetic_dancer(duration=10.0, rate=120.0, seed=2, gaps=4)
    pos, jc = rec.positions, rec.joint_centres
    assert pos.sizes == {"time": 1200, "marker": 39, "axis": 3}
    assert list(pos.marker.values) == list(MARKERS) and len(set(MARKERS)) == 39
    assert pos.attrs["units"] == "mm" and pos.attrs["rate"] == 120.0
    assert pos.attrs["format"] == "synthetic"
    assert list(jc.marker.values) == list(JOINTS)
    assert jc.attrs["kind"] == "joints" and jc.attrs["units"] == "mm"
    assert Skeleton.from_attr(jc.attrs["skeleton_edges"]).edges == SKELETON.edges
    assert set(SKELETON.joints) == set(JOINTS)
    assert not np.isnan(jc.position.values).any()
    assert list(rec.truth.columns) == ["joint", "start", "peak", "end"]
    assert rec.truth.start.is_monotonic_increasing
    assert ((rec.truth.start < rec.truth.peak) & (rec.truth.peak < rec.truth.end)).all()
    assert rec.truth.end.max() <= 10.0
    kinelab.validate_positions(pos)
    kinelab.validate_positions(jc)


def test_same_seed_same_arrays_other_seed_differs():
    a = synthetic_dancer(duration=8.0, seed=3, gaps=5)
    b = synthetic_dancer(duration=8.0, seed=3, gaps=5)
    c = synthetic_dancer(duration=8.0, seed=4, gaps=5)
    assert np.array_equal(a.positions.position.values, b.positions.position.values, equal_nan=True)
    assert np.array_equal(a.joint_centres.position.values, b.joint_centres.position.values)
    pd.testing.assert_frame_equal(a.truth, b.truth)
    pd.testing.assert_frame_equal(a.gaps, b.gaps)
    assert not np.allclose(
        a.joint_centres.position.values, c.joint_centres.position.values, atol=1.0
    )
    assert not a.truth.equals(c.truth)


def test_motion_does_not_depend_on_noise_gaps_or_duration():
    a = synthetic_dancer(duration=12.0, seed=9, noise=0.0)
    b = synthetic_dancer(duration=12.0, seed=9, noise=2.0, gaps=20)
    assert np.array_equal(a.joint_centres.position.values, b.joint_centres.position.values)
    pd.testing.assert_frame_equal(a.truth, b.truth)
    longer = synthetic_dancer(duration=20.0, seed=9, noise=0.0)
    early = longer.truth[longer.truth.end <= 11.9]
    pd.testing.assert_frame_equal(early, a.truth[a.truth.end <= 11.9])


# --- the movements and their truth ----------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_speed_bell_per_movement_at_the_truth_peak(seed):
    rate = 100.0
    rec = synthetic_dancer(
        duration=60.0, rate=rate, seed=seed, noise=0.0, distractors=("head_nod", "left_reach")
    )
    for name in ("RHand", "Head", "LHand"):
        rows = rec.truth[rec.truth.joint == name]
        assert len(rows) >= (25 if name == "RHand" else 3)
        v = speed(joint(rec, name), rate)
        peaks, _ = find_peaks(v, prominence=0.05)
        expected = np.round(rows.peak.to_numpy() * rate).astype(int)
        assert len(peaks) == len(rows), name
        assert np.max(np.abs(peaks - expected)) <= 1, name
        if name == "RHand":
            assert 0.3 <= v[peaks].min() and v[peaks].max() <= 2.0
            durations = (rows.end - rows.start).to_numpy()
            assert durations.min() >= 0.4 - 1e-12 and durations.max() <= 1.5 + 1e-12
            gaps = rows.start.to_numpy()[1:] - rows.end.to_numpy()[:-1]
            assert (gaps < -0.01).sum() >= 3  # overlapping (superposed) reaches
            assert (np.abs(gaps) < 1e-9).sum() >= 3  # chained reaches
            assert gaps.max() <= 1.5 + 1e-9
        else:  # distractor movements never overlap each other
            assert (rows.start.to_numpy()[1:] >= rows.end.to_numpy()[:-1]).all()


def test_isolated_reach_has_minimum_jerk_speed_profile(clean):
    rate = 100.0
    rows = clean.truth[clean.truth.joint == "RHand"].reset_index(drop=True)
    v = speed(joint(clean, "RHand"), rate)
    t = clean.joint_centres.time.values
    checked = 0
    for k, row in rows.iterrows():
        prev_end = rows.end[k - 1] if k else -1.0
        next_start = rows.start[k + 1] if k + 1 < len(rows) else np.inf
        if row.start < prev_end or next_start < row.end:
            continue  # superposed: not a pure minimum-jerk bell
        inside = (t >= row.start) & (t <= row.end)
        tau = (t[inside] - row.start) / (row.end - row.start)
        _, ds = minimum_jerk_profile(tau)
        shape = v[inside] / v[inside].max()
        assert np.max(np.abs(shape - ds / 1.875)) < 0.02
        assert abs(row.peak - (row.start + row.end) / 2) < 0.011  # symmetric bell
        checked += 1
    assert checked >= 5


def test_bone_lengths_are_constant(swaying):
    g = GEOMETRY
    for side in "RL":
        for a, b, length in (
            ("Shoulder", "Elbow", g.upper_arm),
            ("Elbow", "Wrist", g.forearm),
            ("Wrist", "Hand", g.hand),
            ("Hip", "Knee", g.thigh),
            ("Knee", "Ankle", g.shank),
        ):
            d = np.linalg.norm(joint(swaying, side + a) - joint(swaying, side + b), axis=1)
            assert np.max(np.abs(d - length)) < 1e-3, (side, a, b)  # mm: < 1e-6 m


def test_arm_follows_the_hand_and_shoulder_is_not_still(swaying):
    rate = 100.0
    sh = joint(swaying, "RShoulder")
    assert np.ptp(sh, axis=0).max() > 10.0  # girdle motion, mm
    v_sh, v_hand = speed(sh, rate), speed(joint(swaying, "RHand"), rate)
    assert v_sh.max() < 0.15 * v_hand.max()
    # Elbow and wrist move only when the hand does (dependent bells).
    v_el = speed(joint(swaying, "RElbow"), rate)
    still = v_hand < 0.03
    assert still.sum() > 100 and v_el[still].max() < 0.05


# --- geometry: markers at the documented offsets --------------------------------------


def test_markers_at_documented_offsets_from_joint_centres(clean):
    g, r = GEOMETRY, clean
    tol = 1e-6  # mm
    head = np.mean([marker(r, m) for m in ("LFHD", "RFHD", "LBHD", "RBHD")], axis=0)
    assert np.abs(head - joint(r, "Head")).max() < tol
    thorax = np.mean([marker(r, m) for m in ("C7", "T10", "CLAV", "STRN")], axis=0)
    assert np.abs(thorax - joint(r, "Thorax")).max() < tol
    assert np.abs((marker(r, "C7") + marker(r, "CLAV")) / 2 - joint(r, "Neck")).max() < tol
    assert np.abs(joint(r, "Pelvis") - (joint(r, "RHip") + joint(r, "LHip")) / 2).max() < tol
    for side, s in (("R", 1.0), ("L", -1.0)):
        lat = np.array([s, 0.0, 0.0])
        sjc, ejc = joint(r, side + "Shoulder"), joint(r, side + "Elbow")
        wjc, hand = joint(r, side + "Wrist"), joint(r, side + "Hand")
        # SHO straight above the shoulder centre (no sway here).
        np.testing.assert_allclose(marker(r, side + "SHO") - sjc, [[0, 0, 45.0]] * len(sjc))
        # ELB on the lateral elbow flexion axis.
        elb = marker(r, side + "ELB") - ejc
        assert np.abs(np.linalg.norm(elb, axis=1) - 42.0).max() < tol
        flex = s * unit(np.cross(wjc - ejc, sjc - ejc))
        assert np.abs(elb - 42.0 * flex).max() < tol
        # Wrist centre is the midpoint of WRA/WRB, 37 mm from each, across the forearm.
        wra, wrb = marker(r, side + "WRA"), marker(r, side + "WRB")
        assert np.abs((wra + wrb) / 2 - wjc).max() < tol
        assert np.abs(np.linalg.norm(wra - wjc, axis=1) - 37.0).max() < tol
        axis = unit(wjc - ejc)
        assert np.abs(np.sum((wra - wjc) * axis, axis=1)).max() < tol
        # FIN on the back of the hand, 22 mm from the hand centre.
        fin = marker(r, side + "FIN") - hand
        assert np.abs(np.linalg.norm(fin, axis=1) - 22.0).max() < tol
        assert np.abs(np.sum(fin * axis, axis=1)).max() < tol
        # Legs: KNE / ANK lateral, knee and ankle straight below the hip.
        hjc, kjc, ajc = (joint(r, side + j) for j in ("Hip", "Knee", "Ankle"))
        assert np.abs(marker(r, side + "KNE") - kjc - 57.0 * lat).max() < tol
        assert np.abs(marker(r, side + "ANK") - ajc - 42.0 * lat).max() < tol
        assert np.abs(hjc - kjc - [0, 0, g.thigh]).max() < tol
        assert np.abs(ajc[:, 2] - g.ankle_height).max() < tol
        np.testing.assert_allclose(marker(r, side + "HEE") - ajc, [[0, -65.0, -43.0]] * len(ajc))
        toe = joint(r, side + "Toe")
        np.testing.assert_allclose(marker(r, side + "TOE") - toe, [[0, 0, 12.0]] * len(toe))
        # THI and TIB lateral, in the coronal plane of the thigh / shank.
        thi = marker(r, side + "THI") - (hjc + 0.6 * (kjc - hjc))
        assert np.abs(thi - 75.0 * lat).max() < tol
    # Reference posture numbers quoted in the docs.
    assert np.abs(joint(r, "RHip")[0] - [86.5, 0.0, 885.0]).max() < 1e-6
    assert abs(marker(r, "LFHD")[0, 2] - 1620.0) < 25  # head markers near the top of 1.70 m


def test_hip_centres_follow_harrington_from_the_pelvis_markers(swaying):
    r = swaying
    rasi, lasi, rpsi, lpsi = (marker(r, m) for m in ("RASI", "LASI", "RPSI", "LPSI"))
    mid_asis, mid_psis = (rasi + lasi) / 2, (rpsi + lpsi) / 2
    pw = np.linalg.norm(rasi - lasi, axis=1, keepdims=True)
    pd_ = np.linalg.norm(mid_asis - mid_psis, axis=1, keepdims=True)
    assert np.allclose(pw, 240.0) and np.allclose(pd_, 170.0)
    lateral = unit(rasi - lasi)
    anterior = unit(mid_asis - mid_psis)
    anterior = unit(anterior - np.sum(anterior * lateral, axis=1, keepdims=True) * lateral)
    superior = np.cross(lateral, anterior)
    for side, s in (("R", 1.0), ("L", -1.0)):
        hjc = (
            mid_asis
            + s * (0.33 * pw + 7.3) * lateral
            - (0.24 * pd_ + 9.9) * anterior
            - (0.30 * pw + 10.9) * superior
        )
        assert np.abs(hjc - joint(r, side + "Hip")).max() < 1e-6
    # Anterior pelvic tilt: PSIS higher than ASIS by 170 sin(12°).
    np.testing.assert_allclose(
        mid_psis[:, 2] - mid_asis[:, 2], 170 * np.sin(np.radians(12)), atol=1
    )


def test_shoulder_marker_under_sway_stays_above_the_centre(swaying):
    d = marker(swaying, "RSHO") - joint(swaying, "RShoulder")
    assert np.abs(np.linalg.norm(d, axis=1) - 45.0).max() < 1e-6
    assert np.degrees(np.arccos(d[:, 2] / 45.0)).max() < 1.0


def test_knee_chord_geometry_holds(swaying):
    """PiG's chord rule: (HJC - KJC) ⟂ (KNE - KJC), THI in the hip-knee-KNE plane."""
    for side in "RL":
        hjc, kjc = joint(swaying, side + "Hip"), joint(swaying, side + "Knee")
        kne, thi = marker(swaying, side + "KNE"), marker(swaying, side + "THI")
        assert np.abs(np.sum((hjc - kjc) * (kne - kjc), axis=1)).max() < 1e-6
        normal = np.cross(hjc - kjc, kne - kjc)
        assert np.abs(np.sum(normal * (thi - kjc), axis=1)).max() < 1e-3


# --- noise, gaps, sway ----------------------------------------------------------------


def test_noise_std_matches_the_option():
    clean = synthetic_dancer(duration=10.0, seed=11, noise=0.0)
    noisy = synthetic_dancer(duration=10.0, seed=11, noise=0.8)
    diff = noisy.positions.position.values - clean.positions.position.values
    assert abs(diff.std() / 0.8 - 1) < 0.1
    assert abs(diff.mean()) < 0.02
    per_axis = diff.reshape(-1, 3).std(axis=0)
    assert np.all(np.abs(per_axis / 0.8 - 1) < 0.1)
    assert np.array_equal(clean.joint_centres.position.values, noisy.joint_centres.position.values)


def test_gap_count_and_nan_fraction():
    rate, duration, n_gaps = 100.0, 30.0, 60
    rec = synthetic_dancer(duration=duration, rate=rate, seed=12, noise=0.0, gaps=n_gaps)
    pos = rec.positions.position.values
    missing = np.isnan(pos)
    assert (missing.any(axis=2) == missing.all(axis=2)).all()  # whole samples missing
    assert len(rec.gaps) == n_gaps
    assert rec.gaps.frames.between(5, 50).all()  # 0.05-0.5 s at 100 Hz
    fraction = missing.any(axis=2).mean()
    assert fraction == rec.gaps.frames.sum() / (pos.shape[0] * pos.shape[1])
    expected = n_gaps * 0.275 * rate / (pos.shape[0] * pos.shape[1])  # mean length 0.275 s
    assert abs(fraction / expected - 1) < 0.2
    for g in rec.gaps.itertuples():  # the table says exactly where
        j = MARKERS.index(g.marker)
        i0 = int(round(g.start * rate))
        assert missing[i0 : i0 + g.frames, j].all()
        assert not missing[i0 - 1, j].any() if i0 > 0 else True
    rate_form = synthetic_dancer(duration=duration, seed=12, gaps=120.0)  # per minute
    assert len(rate_form.gaps) == 60
    assert not np.isnan(synthetic_dancer(duration=5.0, seed=1).positions.position.values).any()


def test_sway_amplitude_within_documented_range():
    rec = synthetic_dancer(duration=30.0, seed=13, noise=0.0, sway=5.0)
    pelvis = joint(rec, "Pelvis")
    assert np.abs(pelvis[:, 1]).max() <= 5.0 + 1e-9  # AP, mm
    assert np.abs(pelvis[:, 0]).max() <= 3.0 + 1e-9  # ML, mm
    assert np.ptp(pelvis[:, 1]) > 1.0 and np.ptp(pelvis[:, 0]) > 0.6  # it does sway
    assert speed(pelvis, 100.0).max() < 0.02  # slow: < 2 cm/s
    still = synthetic_dancer(duration=5.0, seed=13, noise=0.0, sway=0.0)
    assert np.ptp(joint(still, "Pelvis"), axis=0).max() == 0.0


def test_bad_arguments_raise_one_line_errors():
    for kwargs in (
        {"duration": -1.0},
        {"rate": 0},
        {"noise": -0.1},
        {"gaps": -2},
        {"distractors": ("cartwheel",)},
        {"seed": 1.5},
        {"reach_duration": (1.0, 0.5)},
    ):
        with pytest.raises(KinelabError, match=r"^[^\n]+$"):
            synthetic_dancer(duration=kwargs.pop("duration", 2.0), **kwargs)


# --- the bundled sample ---------------------------------------------------------------


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _committed(name: str) -> Path:
    path = SAMPLES / name
    if not path.exists():
        pytest.skip(f"sample file not generated yet: {path} (run data_samples/make_samples.py)")
    return path


def _make_samples_module():
    spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_make_samples_reproduces_the_committed_files(tmp_path):
    c3d, csv = _committed("dancer_30s.c3d"), _committed("dancer_30s_truth.csv")
    written = _make_samples_module().make_samples(tmp_path)
    assert [p.name for p in written] == [c3d.name, csv.name]
    assert _sha256(tmp_path / c3d.name) == _sha256(c3d)
    assert _sha256(tmp_path / csv.name) == _sha256(csv)


def test_bundled_sample_loads():
    path = _committed("dancer_30s.c3d")
    assert path.stat().st_size < 2_000_000
    ds = kinelab.load(path)
    assert ds.sizes == {"time": 3000, "marker": 39, "axis": 3}
    assert ds.attrs["rate"] == 100.0 and ds.attrs["units"] == "mm"
    assert list(ds.marker.values) == list(MARKERS)
    nan = np.isnan(ds.position.values).any(axis=2)
    assert 0 < nan.mean() < 0.01  # a few gaps
    truth = pd.read_csv(_committed("dancer_30s_truth.csv"))
    assert list(truth.columns) == ["joint", "start", "peak", "end"]
    assert set(truth.joint) == {"RHand", "Head"} and len(truth) > 20
    # The file holds the generator's markers (float32 in the C3D).
    rec = synthetic_dancer(**_make_samples_module().SAMPLE)
    np.testing.assert_allclose(ds.position.values, rec.positions.position.values, atol=1e-3)
    np.testing.assert_allclose(truth.peak, rec.truth.peak, atol=5e-5)

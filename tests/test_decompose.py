"""kinelab.decompose: minimum-jerk submovements with known answers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import kinelab
from kinelab.decompose import SUBMOVEMENT_COLUMNS, decompose, reconstruct, submovement_boundaries
from kinelab.evaluation import pooled_scores
from kinelab.synthetic.overlapping import evaluate_decomposition, overlapping_reaches
from kinelab.synthetic.reaches import Reach, reach_positions

RATE = 100.0


def _reaches(*reaches: Reach, duration: float = 4.0, noise: float = 0.0, seed: int = 0):
    """One joint making ``reaches``; ``noise`` in mm."""
    return reach_positions(
        list(reaches), rate=RATE, duration=duration, noise=noise / 1000.0, seed=seed
    )


def test_public_api() -> None:
    assert kinelab.decompose is decompose
    subs = decompose(_reaches(Reach(1.0, 0.6, (0.2, 0.1, 0.0))))
    assert tuple(subs.columns[: len(SUBMOVEMENT_COLUMNS)]) == SUBMOVEMENT_COLUMNS


@pytest.mark.parametrize("duration", [0.3, 0.6, 1.2])
@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_one_reach_gives_one_submovement(duration: float, noise: float) -> None:
    disp = (0.15, -0.1, 0.05)
    subs = decompose(_reaches(Reach(1.0, duration, disp), noise=noise))
    assert len(subs) == 1
    row = subs.iloc[0]
    assert row.start == pytest.approx(1.0, abs=0.02)
    assert row.peak == pytest.approx(1.0 + duration / 2, abs=0.01)
    assert row.end == pytest.approx(1.0 + duration, abs=0.03)
    assert row.amplitude == pytest.approx(np.linalg.norm(disp), rel=0.03)
    direction = np.array(disp) / np.linalg.norm(disp)
    assert row[["direction_x", "direction_y", "direction_z"]].to_numpy(float) @ direction > 0.999
    assert 0.9 <= row.confidence <= 1.0
    assert row.r2 > 0.98


@pytest.mark.parametrize("overlap", [0.1, 0.3, 0.5, 0.8])
def test_two_overlapping_reaches_give_two_onsets(overlap: float) -> None:
    d1, d2 = 0.6, 0.5
    t2 = 1.0 + d1 - overlap * min(d1, d2)
    ds = _reaches(Reach(1.0, d1, (0.2, 0.0, 0.0)), Reach(t2, d2, (0.0, 0.15, 0.05)))
    subs = decompose(ds)
    assert len(subs) == 2, subs
    np.testing.assert_allclose(subs.start, [1.0, t2], atol=2.0 / RATE)
    np.testing.assert_allclose(subs.duration, [d1, d2], atol=0.03)


def test_overlap_in_one_bell_is_split() -> None:
    # 80 % overlap, same direction: the speed shows one bell, the fit two submovements
    ds = _reaches(Reach(1.0, 0.6, (0.2, 0.0, 0.0)), Reach(1.12, 0.6, (0.2, 0.0, 0.0)))
    bells = kinelab.find_bells(kinelab.find_extrema(kinelab.speed(ds)), kinelab.speed(ds))
    assert len(bells) == 1
    subs = decompose(ds)
    assert len(subs) == 2
    np.testing.assert_allclose(subs.start, [1.0, 1.12], atol=0.03)


# ------------------------------------------------------------------ segments: the evidence rule
def _segments(ds, **kw):
    from kinelab.decompose import submovement_segments

    v = kinelab.speed(ds)
    bells = kinelab.find_bells(kinelab.find_extrema(v), v)
    return submovement_segments(decompose(ds), bells, v, **kw), bells


def test_segments_meet_at_the_speed_minimum_between_two_reaches() -> None:
    # two equal reaches in one direction, overlapping by 20 %: the speed dips once, halfway
    # between the peaks (the sum is symmetric about it), at 1.0 + 0.6 - 0.06 = 1.54 s
    ds = _reaches(Reach(1.0, 0.6, (0.2, 0.0, 0.0)), Reach(1.48, 0.6, (0.2, 0.0, 0.0)))
    subs, bells = _segments(ds)
    assert list(subs["evidence"]) == ["rest", "dip"]
    assert subs["unit"].nunique() == 2
    np.testing.assert_allclose(subs["start"], [1.0, 1.48], atol=2.0 / RATE)  # fits unchanged
    np.testing.assert_allclose(subs["segment_start"], [1.0, 1.54], atol=1.5 / RATE)
    np.testing.assert_allclose(subs["segment_end"], [1.54, 2.08], atol=1.5 / RATE)
    # the boundaries are the bells' (the speed's own onset, minimum and end)
    np.testing.assert_allclose(
        submovement_boundaries(subs),
        np.unique(np.r_[bells["start"], bells["end"]]),
    )


@pytest.mark.parametrize("overlap", [0.6, 0.8])
def test_a_hidden_onset_is_merged_unless_asked_for(overlap: float) -> None:
    # the pair alone: no one-submovement fit on the joint vouches for the model ("auto")
    d1, d2 = 0.6, 0.5
    t2 = 1.0 + d1 - overlap * min(d1, d2)
    ds = _reaches(Reach(1.0, d1, (0.2, 0.0, 0.0)), Reach(t2, d2, (0.0, 0.15, 0.05)))
    subs, bells = _segments(ds)
    assert len(bells) == 1  # the speed shows one movement
    assert list(subs["evidence"]) == ["rest", "merged"]
    assert subs["unit"].nunique() == 1
    np.testing.assert_allclose(subs["segment_start"], [1.0, 1.0], atol=2.0 / RATE)
    np.testing.assert_allclose(subs["segment_end"], [t2 + d2] * 2, atol=3.0 / RATE)
    hidden, _ = _segments(ds, hidden=True)
    assert list(hidden["evidence"]) == ["rest", "hidden"]
    np.testing.assert_allclose(hidden["segment_start"], [1.0, t2], atol=2.0 / RATE)
    np.testing.assert_allclose(hidden["segment_end"], [t2, t2 + d2], atol=3.0 / RATE)
    # as bells for pruning: one row per segment, its distance the sum of the amplitudes
    from kinelab.decompose import submovement_bells

    one = submovement_bells(subs, kinelab.speed(ds))
    assert len(one) == 1
    assert one["distance"].iloc[0] == pytest.approx(subs["amplitude"].sum())
    assert one["start"].iloc[0] == pytest.approx(subs["segment_start"].iloc[0])


def test_segments_input_unchanged_and_bad_input() -> None:
    from kinelab.decompose import submovement_segments

    ds = _reaches(Reach(1.0, 0.6, (0.2, 0.0, 0.0)))
    v = kinelab.speed(ds)
    bells = kinelab.find_bells(kinelab.find_extrema(v), v)
    subs = decompose(ds)
    before = subs.copy()
    out = submovement_segments(subs, bells, v)
    pd.testing.assert_frame_equal(subs, before)
    assert list(out["evidence"]) == ["rest"] and out.attrs["segments_hidden"] == "auto"
    joint = str(subs["joint"].iloc[0])
    assert out.attrs["segments_hidden_by_joint"] == {joint: True}  # a minimum-jerk reach
    assert out.attrs["segments_single_r2"][joint] > 0.99
    with pytest.raises(kinelab.KinelabError, match="hidden must be"):
        submovement_segments(subs, bells, v, hidden="yes")
    with pytest.raises(kinelab.KinelabError, match="min_single_r2"):
        submovement_segments(subs, bells, v, min_single_r2=1.5)
    with pytest.raises(kinelab.KinelabError, match="lacks column"):
        submovement_segments(subs.drop(columns="r2"), bells, v)
    assert len(submovement_segments(subs.drop(columns="r2"), bells, v, hidden=False)) == 1
    with pytest.raises(kinelab.KinelabError, match="bells table lacks"):
        submovement_segments(subs, bells.drop(columns="start_index"), v)
    with pytest.raises(kinelab.KinelabError, match="speed must be"):
        submovement_segments(subs, bells, v.values)
    # a submovement in no bell keeps its fitted support
    far = submovement_segments(subs, bells.iloc[:0], v)
    assert list(far["evidence"]) == ["model"]
    assert far["segment_start"].iloc[0] == pytest.approx(subs["start"].iloc[0])


def test_a_hidden_onset_is_trusted_where_single_movements_fit() -> None:
    # the 80 % pair of the test above, then a lone reach 1.5 s later
    ds = _reaches(
        Reach(1.0, 0.6, (0.2, 0.0, 0.0)),
        Reach(1.2, 0.5, (0.0, 0.15, 0.05)),
        Reach(2.7, 0.6, (0.1, 0.1, 0.0)),
    )
    subs, bells = _segments(ds)
    joint = str(subs["joint"].iloc[0])
    assert subs.attrs["segments_single_r2"][joint] > 0.999  # the lone reach: one profile
    assert list(subs["evidence"]) == ["rest", "hidden", "rest"]
    np.testing.assert_allclose(subs["segment_start"], [1.0, 1.2, 2.7], atol=2.0 / RATE)
    np.testing.assert_allclose(subs["segment_end"], [1.2, 1.7, 3.3], atol=3.0 / RATE)
    # the same fits, the lone reach explained to R² 0.94 (a real reach's slow start and
    # long deceleration): the model's hidden onset is not trusted
    from kinelab.decompose import submovement_segments

    lone = subs["group"] == subs["group"].iloc[-1]
    v = kinelab.speed(ds)
    skewed = submovement_segments(subs.assign(r2=np.where(lone, 0.94, subs["r2"])), bells, v)
    assert list(skewed["evidence"]) == ["rest", "merged", "rest"]
    assert skewed.attrs["segments_hidden_by_joint"] == {joint: False}
    at = submovement_segments(subs.assign(r2=np.where(lone, 0.95, subs["r2"])), bells, v)
    assert list(at["evidence"]) == ["rest", "hidden", "rest"]  # at the threshold: trusted


def test_segment_onsets_on_the_generator() -> None:
    """On :func:`overlapping_reaches` (tuning seeds 0-4, 0.3-1 mm noise) the segments' onsets
    — the fitted onset of each segment's first submovement — are the fit's where single
    movements fit the model ("auto"), and lose the hidden onsets when merged (False).

    Measured 2026-12-22 on seeds 0-19 with noise: decompose's onsets F1 0.981, segments
    "auto" 0.981, False 0.896, True 0.981.
    """
    from kinelab.synthetic.reaches import score_boundaries

    scores = {"auto": [], False: [], "fit": []}
    for seed in range(5):
        rec = overlapping_reaches(seed=seed)
        for hidden in ("auto", False):
            subs, _ = _segments(rec.positions, hidden=hidden)
            onsets = subs.groupby("unit")["start"].min().to_numpy()
            scores[hidden].append(score_boundaries(onsets, rec.truth["start"], 0.083))
            assert subs.attrs["segments_single_r2"]["RHand"] >= 0.95
        scores["fit"].append(score_boundaries(subs["start"], rec.truth["start"], 0.083))
    f1 = {k: pooled_scores(v)["f1"] for k, v in scores.items()}
    assert f1["auto"] == pytest.approx(f1["fit"], abs=0.005), f1
    assert f1["auto"] >= 0.95, f1
    assert 0.8 <= f1[False] <= f1["auto"] - 0.03, f1  # the merged hidden onsets are missed


def test_reconstruct_matches_the_truth() -> None:
    rec = overlapping_reaches(seed=5, n_bouts=2, noise=0.0, rate=100.0)
    subs = decompose(rec.positions)
    e = evaluate_decomposition(rec, subs)
    assert e["r2"] > 0.99
    t = rec.positions["time"].values
    model = reconstruct(subs, t, joint="RHand")
    assert model.shape == (t.size, 3)


def test_attrs_input_unchanged_and_reproducible() -> None:
    ds = _reaches(Reach(1.0, 0.6, (0.2, 0.1, 0.0)), Reach(1.4, 0.5, (0.0, 0.2, 0.0)), noise=0.5)
    before = ds.copy(deep=True)
    a = decompose(ds, seed=3)
    b = decompose(ds, seed=3)
    assert ds.identical(before)
    pd.testing.assert_frame_equal(a, b)
    assert a.attrs["seed"] == 3 and a.attrs["durations"] == [0.1, 2.0]
    assert a.attrs["rate"] == RATE and "method" in a.attrs
    assert ((a.confidence >= 0) & (a.confidence <= 1)).all()
    assert (a.end > a.peak).all() and (a.peak > a.start).all()


def test_rest_and_gaps() -> None:
    ds = _reaches(Reach(0.5, 0.5, (0.2, 0.0, 0.0)), Reach(2.5, 0.5, (0.0, 0.2, 0.0)))
    # a long gap between the two reaches, while the joint rests
    pos = ds["position"].values.copy()
    pos[150:200] = np.nan
    subs = decompose(ds.copy(data={"position": pos}))
    np.testing.assert_allclose(subs.start, [0.5, 2.5], atol=0.02)
    assert subs.group.nunique() == 2
    still = _reaches(Reach(5.0, 0.5, (0.2, 0.0, 0.0)), duration=3.0)  # never moves
    assert decompose(still).empty
    assert list(decompose(still).columns) == list(SUBMOVEMENT_COLUMNS)


def test_bad_input() -> None:
    ds = _reaches(Reach(1.0, 0.6, (0.2, 0.1, 0.0)))
    with pytest.raises(kinelab.ValidationError):
        decompose(ds.rename({"time": "t"}))
    for kw in (
        {"durations": (0.5, 0.1)},
        {"durations": "x"},
        {"max_bells": 0},
        {"refits": -1},
        {"penalty": float("nan")},
        {"fit_cutoff": 80.0},
        {"fit_rate": 0},
        {"tau": 0},
    ):
        with pytest.raises(kinelab.KinelabError):
            decompose(ds, **kw)
    with pytest.raises(TypeError):
        decompose(ds, 6.0)  # settings are keyword-only
    with pytest.raises(kinelab.KinelabError):
        reconstruct(pd.DataFrame({"joint": ["a"]}), np.zeros(3), joint="a")


def test_generator_is_reproducible_and_varied() -> None:
    a = overlapping_reaches(seed=11)
    b = overlapping_reaches(seed=11)
    assert a.positions.identical(b.positions)
    pd.testing.assert_frame_equal(a.truth, b.truth)
    rates = {overlapping_reaches(seed=s, n_bouts=1).params["rate"] for s in range(5)}
    assert len(rates) == 5 and all(60 <= r <= 120 for r in rates)
    t = a.truth
    assert t.duration.between(0.25, 0.9).all() and t.amplitude.between(0.03, 0.3).all()
    assert t.overlap.dropna().between(0.0, 0.9).all()
    norms = np.linalg.norm(t[["direction_x", "direction_y", "direction_z"]].to_numpy(), axis=1)
    np.testing.assert_allclose(norms, 1.0)


def test_benchmark_numbers_on_held_out_seeds() -> None:
    """The numbers of benchmarks/bench_decompose.py at relaxed floors, on 3 held-out seeds
    (the benchmark tunes on seeds 0-19 and reports on 100-139; these are 900-902)."""
    scores = {"noisy": [], "clean": [], "bells": []}
    sse = sst = 0.0
    for seed in (900, 901, 902):
        for noise, key in ((None, "noisy"), (0.0, "clean")):
            kw = {} if noise is None else {"noise": noise}
            rec = overlapping_reaches(seed=seed, n_bouts=4, **kw)
            e = evaluate_decomposition(rec, decompose(rec.positions))
            scores[key].append(e["onset"])
            if key == "noisy":
                scores["bells"].append(e["bells_onset"])
                sse += e["sse"]
                sst += e["sst"]
    f1 = {k: pooled_scores(v)["f1"] for k, v in scores.items()}
    assert f1["noisy"] >= 0.8
    assert f1["clean"] >= 0.85
    assert f1["noisy"] >= f1["bells"] + 0.1
    assert 1 - sse / sst >= 0.97


# ------------------------------------------------------------------ the pipeline and the CLI
def _pair_on_two_joints():
    return reach_positions(
        [
            Reach(1.0, 0.6, (0.2, 0.0, 0.0), ("RElbow", "RHand")),
            Reach(1.2, 0.5, (0.0, 0.15, 0.05), ("RHand",)),
        ],
        joints=["RElbow", "RHand"],
        rate=RATE,
        duration=3.0,
    )


def test_segment_at_submovement_level_prunes_submovements() -> None:
    ds = _pair_on_two_joints()
    bells = kinelab.segment(ds)
    subs = kinelab.segment(ds, level="submovement")
    # the default is untouched: no level in its record, no submovements
    assert bells.submovements is None and "level" not in bells.params
    assert subs.params["level"] == "submovement"
    assert subs.params["decompose"]["penalty"] == 1.5
    segs = subs.params["segments"]
    assert segs["hidden"] == "auto" and segs["min_single_r2"] == 0.95
    # the elbow's one reach fits one profile; the hand has no one-submovement movement
    assert segs["hidden_by_joint"] == {"RElbow": True, "RHand": False}
    # the hand's second reach starts at 80 % of the first: the speed shows no minimum, so
    # the two hand submovements are one segment, from the hand's measured onset to its end
    kept = subs.segments
    np.testing.assert_allclose(kept["start"], [1.0], atol=0.02)
    np.testing.assert_allclose(kept["end"], [1.7], atol=0.03)
    assert set(kept["joint"]) == {"RHand"}  # the elbow's submovement depends on the hand
    table = subs.submovements
    np.testing.assert_allclose(table["start"], [1.0, 1.0, 1.2], atol=0.02)  # fits kept
    assert list(table["evidence"]) == ["rest", "rest", "merged"]
    assert table["unit"].iloc[1] == table["unit"].iloc[2] != table["unit"].iloc[0]
    assert list(table["kept"]) == [False, True, True]
    assert list(table["dependent_on"]) == ["RHand", "", ""]
    with pytest.raises(kinelab.KinelabError):
        kinelab.segment(ds, level="submovements")


def test_plot_overlays_the_submovements() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result = kinelab.segment(_pair_on_two_joints(), level="submovement")
    out = kinelab.plot_speed_bells(result, ["RHand"], submovements=True)
    assert len(out["submovements"]["RHand"]) == 2
    dashed = out["submovement_sum"]["RHand"]
    assert dashed.get_linestyle() == "--"
    # the sum lies on the measured speed
    speed = result.speed.sel(marker="RHand").values
    assert np.nanmax(np.abs(dashed.get_ydata() - speed)) < 0.02
    plt.close(out.figure)
    with pytest.raises(kinelab.KinelabError):
        kinelab.plot_speed_bells(kinelab.segment(_pair_on_two_joints()), submovements=True)


def test_cli_writes_submovements_csv(tmp_path) -> None:
    import json

    from kinelab.cli import main

    ds = _pair_on_two_joints()
    src = tmp_path / "pair.nc"
    kinelab.save(ds, src)
    out = tmp_path / "out"
    assert main(["segment", str(src), "--out", str(out), "--submovements"]) == 0
    table = pd.read_csv(out / "submovements.csv", keep_default_na=False)
    assert list(table.columns[:6]) == ["joint", "start", "peak", "end", "amplitude", "confidence"]
    assert len(table) == 3
    np.testing.assert_allclose(table.loc[table.joint == "RHand", "start"], [1.0, 1.2], atol=0.02)
    assert list(table["evidence"]) == ["rest", "rest", "merged"]  # the hand's: one segment
    hand = table[table.joint == "RHand"]
    assert hand["segment_start"].nunique() == 1 and hand["unit"].nunique() == 1
    params = json.loads((out / "params.json").read_text())
    assert params["segments"]["hidden_by_joint"] == {"RElbow": True, "RHand": False}
    assert params["level"] == "submovement" and params["decompose"]["durations"] == [0.1, 2.0]
    plain = tmp_path / "plain"
    assert main(["segment", str(src), "--out", str(plain)]) == 0
    assert not (plain / "submovements.csv").exists()
    assert "level" not in json.loads((plain / "params.json").read_text())


# ------------------------------------------------------------------ the hand-labelled reaches
# vMCI pick-and-place, subjects 1-2 (15 runs, 60 Hz), right hand, union of the labels, TP/FP/FN
# pooled over runs per subject; the boundaries of the hand's kept segments of
# segment(ds, level="submovement") beside the kept hand bells of the default pipeline.
# Measured 2026-12-22 (F1 ±100 / ±200 ms), with the knees of creeping stops (knee_level 2):
# subject 1 segments 0.597 / 0.825, bells 0.594 / 0.821; subject 2 both 0.848 / 0.929.
# Before them (knee_level 0): subject 1 segments 0.559 / 0.768, bells 0.557 /
# 0.764; subject 2 both 0.828 / 0.909 (with min_pause 0.2 s; with 0.1 s, subject 1 segments
# 0.539 / 0.758, bells 0.536 / 0.755, subject 2 both 0.774 / 0.849). Before the evidence
# rule (every fitted onset, every end not overlapped): subject 1 0.416 / 0.647, subject 2
# 0.532 / 0.633 (the fitted onsets alone, hidden=True in the segments, still 0.45 / 0.64
# pooled). hidden="auto" (the default) trusts no hidden onset on these hands: their
# one-submovement fits reach a median R² of 0.83-0.94 per run, below fit_min_single_r2 = 0.95
# (chosen between subject 1 and seeds 0-19).
VMCI_RUNS = [(1, r) for r in range(1, 10)] + [(2, r) for r in range(1, 7)]
MAX_GAP_TO_BELLS = 0.01


@pytest.fixture(scope="module")
def vmci_scores():
    from kinelab.evaluation import evaluate_labelled, read_labelled_segments, segment_boundaries
    from tests.conftest import shared_file

    per = {s: {k: {0.1: [], 0.2: []} for k in ("bells", "subs")} for s in (1, 2)}
    ratios, single = [], []
    for subject, run in VMCI_RUNS:
        path = shared_file(f"vMCI_segmentation/subject{subject}_run{run}.tsv")
        with pytest.warns(kinelab.KinelabWarning):  # trimmed export; the box is not the body
            ds = kinelab.load(path)
            result = kinelab.segment(ds)
            level = kinelab.segment(ds, level="submovement")
        labels = read_labelled_segments(
            path.with_name(f"subject{subject}_run{run}_manually_segmented.json")
        )
        table = level.submovements
        subs = table[table["joint"] == "RHand"]
        single.append(
            (table.attrs["segments_single_r2"]["RHand"], table.attrs["segments_hidden_by_joint"])
        )
        kw = {
            "first_frame": int(ds.attrs["first_frame"]),
            "rate": float(ds.attrs["rate"]),
            "tolerances": (0.1, 0.2),
            "levels": ("union",),
        }
        bells = segment_boundaries(result.bells, joints=["RHand"])
        found = submovement_boundaries(subs[subs["kept"].to_numpy(dtype=bool)])
        for key, times in (("bells", bells), ("subs", found)):
            ev = evaluate_labelled(times, labels, **kw)["union"]
            for tol in (0.1, 0.2):
                per[subject][key][tol].append(ev[tol])
        # no submovement moves much farther than the hand travels meanwhile
        t = result.speed["time"].values
        travelled = np.concatenate(
            ([0.0], np.cumsum(np.nan_to_num(result.speed.sel(marker="RHand").values)[1:]))
        ) * (t[1] - t[0])
        a = np.clip(subs["start"].to_numpy(), t[0], t[-1])
        b = np.clip(subs["end"].to_numpy(), t[0], t[-1])
        path_ = np.interp(b, t, travelled) - np.interp(a, t, travelled)
        s0 = (a - subs["start"].to_numpy()) / subs["duration"].to_numpy()
        s1 = (b - subs["start"].to_numpy()) / subs["duration"].to_numpy()
        done = (10 - 15 * s1 + 6 * s1**2) * s1**3 - (10 - 15 * s0 + 6 * s0**2) * s0**3
        ratios += list(subs["amplitude"].to_numpy() * done / path_)
    f1 = {
        s: {k: {tol: pooled_scores(v)["f1"] for tol, v in d.items()} for k, d in by.items()}
        for s, by in per.items()
    }
    return f1, np.array(ratios), single


def test_real_reaches_have_no_cancelling_submovements(vmci_scores):
    _, ratios, _ = vmci_scores
    # bounded at 1.25 on the fitted (10 Hz) velocity; the pipeline's 6 Hz speed differs a bit
    assert ratios.max() <= 1.35, np.sort(ratios)[-5:]
    assert ratios.max() > 0.8  # not vacuous: the largest submovements do travel the path


def test_real_reaches_submovement_level_against_the_bell_level(vmci_scores):
    f1, _, single = vmci_scores
    # "auto": no run's hand fits its single reaches as minimum-jerk (median R² 0.83-0.94),
    # so no hidden onset is trusted on the hand
    assert all(r2 < 0.95 and not by_joint["RHand"] for r2, by_joint in single), single
    for subject, scores in f1.items():
        for tol in (0.1, 0.2):
            gap = scores["bells"][tol] - scores["subs"][tol]
            assert gap <= MAX_GAP_TO_BELLS, (subject, tol, f1)
    # the numbers measured (see above), so that a change shows
    # (placement "settle", the default since 2026-12-22: subject 1 segments 0.611 / 0.833,
    # bells 0.608 / 0.829, subject 2 both 0.889 / 0.929; with "onset" subject 1 0.620 at
    # +-100 ms: settle moves two of its boundaries away from the labels, see the README)
    assert f1[1]["subs"][0.1] == pytest.approx(0.611, abs=0.005), f1
    assert f1[2]["subs"][0.2] == pytest.approx(0.929, abs=0.005), f1

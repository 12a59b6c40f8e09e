"""Dependency pruning: the paper's rule, its overlap guard, the chain variant, the registry."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from kinelab.errors import KinelabError
from kinelab.model.skeleton import Skeleton
from kinelab.pruning import prune, register_rule, rule_parameters, rules

RATE = 100.0


# ----------------------------------------------------------------------------- helpers
def min_jerk(t: np.ndarray, start: float, end: float, distance: float) -> np.ndarray:
    """Minimum-jerk speed profile (m/s) travelling ``distance`` m between start and end (s)."""
    s = np.clip((t - start) / (end - start), 0.0, 1.0)
    return 30.0 * s**2 * (1.0 - s) ** 2 * distance / (end - start)


def make_speed(duration: float, profiles: dict[str, np.ndarray | float]) -> xr.DataArray:
    n = int(round(duration * RATE))
    t = np.arange(n) / RATE
    cols = []
    for value in profiles.values():
        cols.append(value(t) if callable(value) else np.full(n, float(value)))
    return xr.DataArray(
        np.column_stack(cols),
        dims=("time", "marker"),
        coords={"time": t, "marker": list(profiles)},
        name="speed",
        attrs={"units": "m/s", "rate": RATE},
    )


def make_bells(speed: xr.DataArray, spans: list[tuple[str, float, float]]) -> pd.DataFrame:
    """Bells table (stage-4 columns) for (joint, start s, end s) spans on sample times."""
    rows = []
    t = speed["time"].values
    for joint, start, end in spans:
        i0, i1 = int(round(start * RATE)), int(round(end * RATE))
        v = speed.sel(marker=joint).values[i0 : i1 + 1]
        im = i0 + int(np.argmax(v))
        rows.append(
            {
                "joint": joint,
                "start": t[i0],
                "middle": t[im],
                "end": t[i1],
                "peak_speed": float(v.max()),
                "distance": float(np.trapezoid(v, t[i0 : i1 + 1])),
                "duration": t[i1] - t[i0],
                "start_index": i0,
                "middle_index": im,
                "end_index": i1,
            }
        )
    bells = pd.DataFrame(rows).sort_values(["joint", "start"], kind="mergesort")
    return bells.reset_index(drop=True)


def verdict(out: pd.DataFrame) -> dict[tuple[str, float], tuple[bool, str]]:
    """(joint, start) → (kept, dependent_on), independent of row order."""
    assert not out[["joint", "start"]].duplicated().any()
    return {
        (j, round(s, 6)): (bool(k), d)
        for j, s, k, d in zip(
            out["joint"], out["start"], out["kept"], out["dependent_on"], strict=True
        )
    }


ARM = Skeleton(
    [
        ("Thorax", "Neck"),
        ("Neck", "Head"),
        ("Thorax", "RShoulder"),
        ("RShoulder", "RElbow"),
        ("RElbow", "RWrist"),
        ("RWrist", "RHand"),
    ]
)


# ----------------------------------------------------------------------------- paper rule
def test_parent_and_child_moving_together_keep_one_bell_on_the_hand():
    speed = make_speed(
        3.0,
        {
            "RHand": lambda t: min_jerk(t, 1.0, 2.0, 0.40),
            "RElbow": lambda t: min_jerk(t, 1.02, 2.03, 0.15),
        },
    )
    bells = make_bells(speed, [("RHand", 1.0, 2.0), ("RElbow", 1.02, 2.03)])
    out = prune(bells, speed)
    assert out["kept"].sum() == 1
    hand = out[out["joint"] == "RHand"].iloc[0]
    elbow = out[out["joint"] == "RElbow"].iloc[0]
    assert hand["kept"] and hand["dependent_on"] == ""
    assert not elbow["kept"] and elbow["dependent_on"] == "RHand"
    # the hand travelled further: 0.40 m vs 0.15 m
    assert hand["distance"] == pytest.approx(0.40, abs=1e-3)
    assert elbow["distance"] == pytest.approx(0.15, abs=1e-3)


def test_the_winner_is_the_joint_that_travelled_further_not_the_first_listed():
    # the elbow moves more than the hand here (e.g. a shoulder-driven push): the hand goes
    speed = make_speed(
        3.0,
        {
            "RHand": lambda t: min_jerk(t, 1.0, 2.0, 0.10),
            "RElbow": lambda t: min_jerk(t, 1.0, 2.0, 0.30),
        },
    )
    bells = make_bells(speed, [("RHand", 1.0, 2.0), ("RElbow", 1.0, 2.0)])
    out = prune(bells, speed)
    assert verdict(out) == {("RElbow", 1.0): (True, ""), ("RHand", 1.0): (False, "RElbow")}


def test_independent_joints_moving_at_separate_times_are_both_kept():
    speed = make_speed(
        4.0,
        {
            "RHand": lambda t: min_jerk(t, 0.5, 1.2, 0.35),
            "LHand": lambda t: min_jerk(t, 2.0, 2.8, 0.10),
        },
    )
    bells = make_bells(speed, [("RHand", 0.5, 1.2), ("LHand", 2.0, 2.8)])
    for min_overlap in (0.5, 0.0):
        out = prune(bells, speed, min_overlap=min_overlap)
        assert out["kept"].all()
        assert (out["dependent_on"] == "").all()


def test_pairs_that_do_not_overlap_are_left_alone_even_when_touching():
    # mutual nearest starts, but B starts exactly when A ends: zero overlap
    speed = make_speed(
        3.0,
        {
            "RHand": lambda t: min_jerk(t, 0.5, 1.5, 0.50),
            "RElbow": lambda t: min_jerk(t, 1.5, 2.0, 0.01) + 0.3,
        },
    )
    bells = make_bells(speed, [("RHand", 0.5, 1.5), ("RElbow", 1.5, 2.0)])
    out = prune(bells, speed, min_overlap=0.0)  # even the literal rule
    assert out["kept"].all()
    # one more frame of overlap and the literal rule judges them: the elbow (0.3 m/s
    # floor) out-travels the resting hand over that frame
    bells2 = make_bells(speed, [("RHand", 0.5, 1.5), ("RElbow", 1.49, 2.0)])
    out2 = prune(bells2, speed, min_overlap=0.0)
    assert verdict(out2)[("RHand", 0.5)] == (False, "RElbow")


def weak_point_case() -> tuple[pd.DataFrame, xr.DataArray]:
    """A 579 mm hand reach and a 16 mm elbow bell starting one frame before the reach ends."""
    speed = make_speed(
        3.0,
        {
            # reach 1.00–2.00 s on a 1 mm/s floor: 578 + 1 = 579 mm
            "RHand": lambda t: min_jerk(t, 1.0, 2.0, 0.578) + 0.001,
            # elbow drifting at 20 mm/s, small bell 1.99–2.40 s: 8.2 + 7.8 = 16 mm
            "RElbow": lambda t: min_jerk(t, 1.99, 2.40, 0.0078) + 0.02,
        },
    )
    bells = make_bells(speed, [("RHand", 1.0, 2.0), ("RElbow", 1.99, 2.40)])
    return bells, speed


def test_weak_point_case_is_built_as_described():
    bells, _ = weak_point_case()
    d = dict(zip(bells["joint"], bells["distance"], strict=True))
    assert d["RHand"] == pytest.approx(0.579, abs=5e-4)
    assert d["RElbow"] == pytest.approx(0.016, abs=5e-4)
    hand_end = bells.loc[bells["joint"] == "RHand", "end"].item()
    elbow_start = bells.loc[bells["joint"] == "RElbow", "start"].item()
    assert hand_end - elbow_start == pytest.approx(1 / RATE)


def test_literal_rule_lets_a_16mm_elbow_bell_delete_a_579mm_reach():
    bells, speed = weak_point_case()
    out = prune(bells, speed, min_overlap=0)
    v = verdict(out)
    assert v[("RHand", 1.0)] == (False, "RElbow")  # the published rule's failure
    assert v[("RElbow", 1.99)] == (True, "")


def test_guarded_default_keeps_the_long_reach():
    bells, speed = weak_point_case()
    out = prune(bells, speed)  # min_overlap = 0.5 of the shorter (0.41 s) bell
    assert out.attrs["rule_params"] == {"min_overlap": 0.5}
    v = verdict(out)
    assert v[("RHand", 1.0)] == (True, "")
    assert v[("RElbow", 1.99)] == (True, "")
    # the overlap covers 0.01 / 0.41 = 2.4 % of the shorter bell: judged only below that
    assert not prune(bells, speed, min_overlap=0.02)["kept"].iloc[1]  # RHand row
    assert prune(bells, speed, min_overlap=0.03)["kept"].all()


def test_only_mutual_nearest_starts_are_compared():
    # two hand bells; the elbow bell's nearest hand start is the second (1.05 vs 0.0),
    # but it overlaps the first (long) hand bell only
    speed = make_speed(
        4.0,
        {
            "RHand": lambda t: min_jerk(t, 0.0, 1.4, 0.6) + min_jerk(t, 1.5, 2.5, 0.3),
            "RElbow": lambda t: min_jerk(t, 0.9, 1.45, 0.05),
        },
    )
    bells = make_bells(speed, [("RHand", 0.0, 1.4), ("RHand", 1.5, 2.5), ("RElbow", 0.9, 1.45)])
    out = prune(bells, speed, min_overlap=0.0)
    # nearest hand start to 0.9 is 1.5 (|Δ| 0.6 < 0.9): pair (1.5, 0.9) does not overlap
    assert out["kept"].all()


# ----------------------------------------------------------------------------- many joints
def cascade_case() -> tuple[pd.DataFrame, xr.DataArray]:
    """A beats B, B beats C, A and C do not overlap, plus an unrelated joint D."""
    speed = make_speed(
        5.0,
        {
            "RHand": lambda t: min_jerk(t, 1.0, 2.0, 0.5),
            "RWrist": lambda t: min_jerk(t, 1.5, 2.5, 0.3),
            "RElbow": lambda t: min_jerk(t, 2.0, 3.0, 0.05),
            "LHand": lambda t: min_jerk(t, 0.1, 0.6, 0.2) + min_jerk(t, 3.5, 4.5, 0.2),
        },
    )
    bells = make_bells(
        speed,
        [
            ("RHand", 1.0, 2.0),
            ("RWrist", 1.5, 2.5),
            ("RElbow", 2.0, 3.0),
            ("LHand", 0.1, 0.6),
            ("LHand", 3.5, 4.5),
        ],
    )
    return bells, speed


def test_simultaneous_removal_judges_every_pair_on_the_original_bells():
    bells, speed = cascade_case()
    out = prune(bells, speed)
    assert verdict(out) == {
        ("RHand", 1.0): (True, ""),
        ("RWrist", 1.5): (False, "RHand"),
        # removed by RWrist although RWrist itself is removed: judged on the original bells
        ("RElbow", 2.0): (False, "RWrist"),
        ("LHand", 0.1): (True, ""),
        ("LHand", 3.5): (True, ""),
    }


@pytest.mark.parametrize("rule", ["paper", "chain", "peak_speed"])
def test_joint_order_invariance(rule):
    bells, speed = cascade_case()
    reference = verdict(prune(bells, speed, rule=rule, skeleton=ARM))
    joints = list(dict.fromkeys(bells["joint"]))
    for order in itertools.permutations(joints):
        rows = pd.concat([bells[bells["joint"] == j] for j in order])
        sp = speed.sel(marker=list(order))
        out = prune(rows, sp, rule=rule, skeleton=ARM)
        assert verdict(out) == reference, order
        assert out.index.equals(rows.index)


def random_case(seed: int, n_joints: int = 6, per_joint: int = 25):
    rng = np.random.default_rng(seed)
    duration = per_joint * 1.6 + 1.0
    joints = [f"J{k}" for k in range(n_joints)]
    profiles, spans = {}, []
    for j in joints:
        # consecutive bells on one joint (they may touch, never overlap), as stage 4 gives
        lengths = np.round(rng.uniform(0.2, 1.2, per_joint) * RATE) / RATE
        gaps = np.round(rng.uniform(0.0, 0.4, per_joint) * RATE) / RATE
        gaps[rng.random(per_joint) < 0.3] = 0.0
        starts = (
            np.round((np.cumsum(gaps) + np.concatenate([[0.0], np.cumsum(lengths)[:-1]])) * RATE)
            / RATE
        )
        dists = rng.uniform(0.01, 0.5, per_joint)
        profiles[j] = lambda t, s=starts, e=starts + lengths, d=dists: (
            sum(min_jerk(t, a, b, c) for a, b, c in zip(s, e, d, strict=True)) + 0.01
        )
        spans += [(j, float(a), float(a + b)) for a, b in zip(starts, lengths, strict=True)]
    speed = make_speed(duration, profiles)
    return make_bells(speed, spans), speed


def brute_force_paper(bells: pd.DataFrame, speed: xr.DataArray, min_overlap: float):
    """All-pairs reference implementation of the documented rule (slow, obvious)."""
    t = speed["time"].values
    best: dict[int, tuple[float, str]] = {}
    rows = list(bells.itertuples())
    by_joint: dict[str, list] = {}
    for r in rows:
        by_joint.setdefault(r.joint, []).append(r)
    for a, b in itertools.combinations(sorted(by_joint), 2):
        A = sorted(by_joint[a], key=lambda r: (r.start, r.end))
        B = sorted(by_joint[b], key=lambda r: (r.start, r.end))

        def nearest(r, others):  # ties → the earlier start
            return min(others, key=lambda o: (abs(o.start - r.start), o.start))

        for ra in A:
            rb = nearest(ra, B)
            if nearest(rb, A) is not ra:
                continue
            t0, t1 = max(ra.start, rb.start), min(ra.end, rb.end)
            shorter = min(ra.end - ra.start, rb.end - rb.start)
            if t1 - t0 <= 0 or t1 - t0 < min_overlap * shorter:
                continue
            sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
            da = np.trapezoid(speed.sel(marker=a).values[sel], t[sel])
            db = np.trapezoid(speed.sel(marker=b).values[sel], t[sel])
            for loser, winner, strength in ((ra, b, db), (rb, a, da)):
                if (loser is ra and da < db) or (loser is rb and db < da):
                    prev = best.get(loser.Index)
                    if prev is None or (strength, -ord(winner[-1])) > (prev[0], -ord(prev[1][-1])):
                        best[loser.Index] = (strength, winner)
    kept = pd.Series(True, index=bells.index)
    dep = pd.Series("", index=bells.index, dtype=object)
    for i, (_, w) in best.items():
        kept[i] = False
        dep[i] = w
    return kept, dep


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("min_overlap", [0.0, 0.5])
def test_vectorised_rule_matches_an_all_pairs_reference(seed, min_overlap):
    bells, speed = random_case(seed)
    out = prune(bells, speed, min_overlap=min_overlap)
    kept, dep = brute_force_paper(bells, speed, min_overlap)
    assert 0 < (~out["kept"]).sum() < len(bells)  # the case exercises both outcomes
    assert (out["kept"] == kept).all()
    assert (out["dependent_on"] == dep).all()


@pytest.mark.parametrize("seed", [3, 4])
def test_random_row_and_marker_permutations_do_not_change_the_result(seed):
    bells, speed = random_case(seed)
    reference = verdict(prune(bells, speed))
    rng = np.random.default_rng(seed)
    for _ in range(3):
        shuffled = bells.sample(frac=1.0, random_state=int(rng.integers(1 << 30)))
        markers = list(rng.permutation(speed["marker"].values))
        out = prune(shuffled, speed.sel(marker=markers))
        assert verdict(out) == reference


def test_kept_plus_removed_is_all_bells_and_columns_are_preserved():
    bells, speed = random_case(5)
    out = prune(bells, speed)
    assert len(out) == len(bells)
    assert out.index.equals(bells.index)
    assert list(out.columns) == list(bells.columns) + ["kept", "dependent_on"]
    pd.testing.assert_frame_equal(out[bells.columns], bells)
    assert out["kept"].dtype == bool
    removed = out[~out["kept"]]
    assert (removed["dependent_on"] != "").all()
    assert (out.loc[out["kept"], "dependent_on"] == "").all()
    # a removed bell names a joint other than its own
    assert (removed["dependent_on"] != removed["joint"]).all()


def test_inputs_are_not_mutated():
    bells, speed = cascade_case()
    bells_before, speed_before = bells.copy(deep=True), speed.copy(deep=True)
    prune(bells, speed, rule="chain", skeleton=ARM)
    prune(bells, speed)
    pd.testing.assert_frame_equal(bells, bells_before)
    xr.testing.assert_identical(speed, speed_before)


# ----------------------------------------------------------------------------- chain rule
def reach_and_nod() -> tuple[pd.DataFrame, xr.DataArray]:
    """A right-arm reach (wrist drives, elbow dragged along) and a head nod at the same time."""
    speed = make_speed(
        3.0,
        {
            "RWrist": lambda t: min_jerk(t, 1.0, 2.0, 0.50),
            "RElbow": lambda t: min_jerk(t, 1.02, 2.01, 0.20),
            "Head": lambda t: min_jerk(t, 1.05, 1.60, 0.05),
            # the rest of the skeleton is observed, and still
            "RHand": 0.0,
            "RShoulder": 0.0,
            "Neck": 0.0,
            "Thorax": 0.0,
        },
    )
    bells = make_bells(speed, [("RWrist", 1.0, 2.0), ("RElbow", 1.02, 2.01), ("Head", 1.05, 1.60)])
    return bells, speed


def test_paper_rule_deletes_a_head_nod_during_a_reach():
    bells, speed = reach_and_nod()
    v = verdict(prune(bells, speed, rule="paper"))
    assert v[("RWrist", 1.0)] == (True, "")
    assert v[("RElbow", 1.02)] == (False, "RWrist")
    assert v[("Head", 1.05)] == (False, "RWrist")  # strongest winner: the wrist


def test_chain_rule_keeps_the_head_nod():
    bells, speed = reach_and_nod()
    assert ARM.link_distance("Head", "RWrist") == 5
    out = prune(bells, speed, rule="chain", skeleton=ARM)
    assert out.attrs["rule"] == "chain"
    assert out.attrs["rule_params"] == {"max_links": 1, "min_overlap": 0.5}
    assert out.attrs["skeleton_edges"] == ARM.to_attr()
    v = verdict(out)
    assert v == {
        ("RWrist", 1.0): (True, ""),
        ("RElbow", 1.02): (False, "RWrist"),
        ("Head", 1.05): (True, ""),
    }


def test_chain_max_links_widens_the_comparison():
    bells, speed = reach_and_nod()
    # Head–RElbow is 4 links, Head–RWrist 5
    v4 = verdict(prune(bells, speed, rule="chain", skeleton=ARM, max_links=4))
    assert v4[("Head", 1.05)] == (False, "RElbow")
    v5 = verdict(prune(bells, speed, rule="chain", skeleton=ARM, max_links=5))
    assert v5[("Head", 1.05)] == (False, "RWrist")
    v3 = verdict(prune(bells, speed, rule="chain", skeleton=ARM, max_links=3))
    assert v3[("Head", 1.05)] == (True, "")


def test_chain_bridges_a_joint_never_observed():
    # elbow and hand move together; the wrist between them is 2 links from neither
    profiles = {
        "RHand": lambda t: min_jerk(t, 1.0, 2.0, 0.40),
        "RElbow": lambda t: min_jerk(t, 1.02, 2.03, 0.15),
    }
    observed = make_speed(3.0, {**profiles, "RWrist": 0.0})  # wrist still, observed
    lost = make_speed(3.0, {**profiles, "RWrist": np.nan})  # wrist lost all trial
    bells = make_bells(observed, [("RHand", 1.0, 2.0), ("RElbow", 1.02, 2.03)])
    skeleton = Skeleton([("RElbow", "RWrist"), ("RWrist", "RHand")])
    assert prune(bells, observed, rule="chain", skeleton=skeleton)["kept"].all()
    v = verdict(prune(bells, lost, rule="chain", skeleton=skeleton))
    assert v[("RElbow", 1.02)] == (False, "RHand")
    # absent from the speed array altogether: bridged the same way
    v2 = verdict(
        prune(bells, lost.sel(marker=["RHand", "RElbow"]), rule="chain", skeleton=skeleton)
    )
    assert v2 == v


def test_chain_ignores_joints_outside_the_skeleton_and_needs_a_skeleton():
    bells, speed = reach_and_nod()
    partial = Skeleton([("RElbow", "RWrist")])
    v = verdict(prune(bells, speed, rule="chain", skeleton=partial))
    assert v[("Head", 1.05)] == (True, "")
    assert v[("RElbow", 1.02)] == (False, "RWrist")
    with pytest.raises(KinelabError, match="needs the skeleton"):
        prune(bells, speed, rule="chain")
    with pytest.raises(KinelabError, match="max_links must be an integer >= 1"):
        prune(bells, speed, rule="chain", skeleton=ARM, max_links=0)


# ----------------------------------------------------------------------------- other rules
def test_peak_speed_rule_can_disagree_with_the_overlap_distance():
    # A: 1.0–2.0 s, 0.5 m (peak 0.94 m/s); B: 1.0–1.3 s, 0.12 m (peak 0.75 m/s).
    # Over the overlap 1.0–1.3 s A covers only 82 mm < 120 mm: paper removes A;
    # by peak speed A is faster and B goes.
    speed = make_speed(
        3.0,
        {
            "RHand": lambda t: min_jerk(t, 1.0, 2.0, 0.5),
            "LHand": lambda t: min_jerk(t, 1.0, 1.3, 0.12),
        },
    )
    bells = make_bells(speed, [("RHand", 1.0, 2.0), ("LHand", 1.0, 1.3)])
    assert verdict(prune(bells, speed)) == {
        ("RHand", 1.0): (False, "LHand"),
        ("LHand", 1.0): (True, ""),
    }
    out = prune(bells, speed, rule="peak_speed")
    assert verdict(out) == {("RHand", 1.0): (True, ""), ("LHand", 1.0): (False, "RHand")}
    assert out.attrs["rule_params"] == {"min_overlap": 0.5, "max_links": None}


def test_none_keeps_every_bell():
    bells, speed = random_case(6)
    out = prune(bells, speed, rule="none")
    assert out["kept"].all() and len(out) == len(bells)
    assert (out["dependent_on"] == "").all()
    assert out.attrs["rule"] == "none" and out.attrs["rule_params"] == {}


def test_empty_bells_table():
    _, speed = cascade_case()
    empty = make_bells(speed, [("RHand", 1.0, 2.0)]).iloc[:0]
    for rule in ("paper", "chain", "peak_speed", "none"):
        out = prune(empty, speed, rule=rule, skeleton=ARM)
        assert len(out) == 0 and {"kept", "dependent_on"} <= set(out.columns)


# ----------------------------------------------------------------------------- registry
def test_rules_lists_the_built_ins_and_their_parameters():
    names = rules()
    assert {"paper", "chain", "peak_speed", "none"} <= set(names)
    assert all(callable(f) for f in names.values())
    assert rule_parameters("paper") == {"min_overlap": 0.5}
    assert rule_parameters("chain") == {"max_links": 1, "min_overlap": 0.5}
    rules().clear()  # a copy: the registry is untouched
    assert "paper" in rules()


def longer_than(bells, speed, /, *, skeleton=None, min_distance=0.1):
    kept = bells["distance"] >= min_distance
    dep = np.where(kept, "", "(too short)")
    return pd.DataFrame({"kept": kept, "dependent_on": dep}, index=bells.index)


def test_a_user_rule_function_is_used_and_recorded():
    bells, speed = cascade_case()
    out = prune(bells, speed, rule=longer_than, min_distance=0.25)
    assert out.attrs["rule"] == "longer_than"
    assert out.attrs["rule_params"] == {"min_distance": 0.25}
    assert dict(zip(out["joint"] + "@" + out["start"].astype(str), out["kept"], strict=True)) == {
        "LHand@0.1": False,
        "LHand@3.5": False,
        "RElbow@2.0": False,
        "RHand@1.0": True,
        "RWrist@1.5": True,
    }
    # defaults are recorded too, and the params serialise to JSON
    out2 = prune(bells, speed, rule=longer_than)
    assert out2.attrs["rule_params"] == {"min_distance": 0.1}
    json.dumps(out2.attrs["rule_params"])


def test_a_registered_user_rule_is_found_by_name():
    register_rule("test-longer-than", replace=True)(longer_than)
    bells, speed = cascade_case()
    out = prune(bells, speed, rule="test-longer-than", min_distance=0.4)
    assert out.attrs["rule"] == "test-longer-than"
    assert out["kept"].sum() == 1
    register_rule("test-longer-than")(longer_than)  # same function again: allowed
    with pytest.raises(KinelabError, match="already registered"):
        register_rule("test-longer-than")(lambda bells, speed, /, **kw: None)


def test_a_rule_without_a_skeleton_parameter_still_works():
    def plain(bells, speed, /):
        return pd.DataFrame({"kept": True, "dependent_on": ""}, index=bells.index)

    bells, speed = cascade_case()
    assert prune(bells, speed, rule=plain)["kept"].all()


def test_unknown_rule_name_lists_the_known_ones():
    bells, speed = cascade_case()
    with pytest.raises(KinelabError, match=r"unknown pruning rule 'papr'.*chain.*none.*paper"):
        prune(bells, speed, rule="papr")
    with pytest.raises(KinelabError, match="rule must be a rule name or a callable"):
        prune(bells, speed, rule=3)


def test_unknown_or_invalid_parameters_are_reported():
    bells, speed = cascade_case()
    with pytest.raises(KinelabError, match=r"'paper' has no parameter\(s\) max_links"):
        prune(bells, speed, max_links=2)
    with pytest.raises(KinelabError, match="min_overlap must be a fraction"):
        prune(bells, speed, min_overlap=1.5)


@pytest.mark.parametrize(
    ("returned", "message"),
    [
        (lambda b: b["distance"] > 0.1, "returned Series; expected a DataFrame"),
        (lambda b: pd.DataFrame({"kept": True}, index=b.index), "no column.*dependent_on"),
        (
            lambda b: pd.DataFrame({"kept": True, "dependent_on": ""}, index=b.index[:2]),
            "returned 2 rows for 5 bells",
        ),
        (
            lambda b: pd.DataFrame({"kept": "yes", "dependent_on": ""}, index=b.index),
            "non-boolean 'kept'",
        ),
        (
            lambda b: pd.DataFrame({"kept": True, "dependent_on": 1}, index=b.index),
            "non-string 'dependent_on'",
        ),
        (
            lambda b: pd.DataFrame({"kept": True, "dependent_on": "RHand"}, index=b.index),
            "both kept and dependent",
        ),
        (
            lambda b: pd.DataFrame({"kept": True, "dependent_on": ""}, index=b.index + 100),
            "not indexed like the bells",
        ),
    ],
)
def test_a_user_rule_with_the_wrong_output_gets_a_clear_error(returned, message):
    def broken(bells, speed, /, *, skeleton=None):
        return returned(bells)

    bells, speed = cascade_case()
    with pytest.raises(KinelabError, match=rf"pruning rule 'broken' .*{message}"):
        prune(bells, speed, rule=broken)


def test_a_reordered_user_result_is_aligned_on_the_index():
    def backwards(bells, speed, /, *, skeleton=None):
        kept = bells["joint"] == "RHand"
        out = pd.DataFrame({"kept": kept, "dependent_on": np.where(kept, "", "x")})
        return out.set_index(bells.index).iloc[::-1]

    bells, speed = cascade_case()
    out = prune(bells, speed, rule=backwards)
    assert (out["kept"] == (out["joint"] == "RHand")).all()


def test_bad_inputs_are_reported():
    bells, speed = cascade_case()
    with pytest.raises(KinelabError, match="lacks column.*peak_speed"):
        prune(bells.drop(columns="peak_speed"), speed)
    with pytest.raises(KinelabError, match="no data for joint.*RElbow"):
        prune(bells, speed.sel(marker=["RHand", "RWrist", "LHand"]))
    with pytest.raises(KinelabError, match="dims"):
        prune(bells, speed.T)
    with pytest.raises(KinelabError, match="bells table.*expected a pandas.DataFrame"):
        prune(bells.to_dict(), speed)


@pytest.mark.parametrize("seed", [7, 8])
def test_chain_keeps_a_superset_of_paper_and_widening_it_converges_to_paper(seed):
    bells, speed = random_case(seed)
    line = Skeleton([(f"J{k}", f"J{k + 1}") for k in range(5)])  # J0-J1-...-J5
    paper = prune(bells, speed)
    previous = None
    for k in range(1, 6):
        chain = prune(bells, speed, rule="chain", skeleton=line, max_links=k)
        assert (chain["kept"] | ~paper["kept"]).all()  # fewer comparisons, fewer losses
        if previous is not None:
            assert (previous["kept"] | ~chain["kept"]).all()  # monotone in max_links
        previous = chain
    # with max_links = 5 every pair of the line is compared: the paper rule
    assert (previous["kept"] == paper["kept"]).all()
    assert (previous["dependent_on"] == paper["dependent_on"]).all()
    assert paper["kept"].sum() < prune(bells, speed, rule="chain", skeleton=line)["kept"].sum()


def test_each_loser_depends_on_its_strongest_winner_ties_to_the_first_name():
    from kinelab.pruning import _verdicts

    index = pd.Index([10, 11, 12, 13])
    losers = [np.array([0, 2, 0]), np.array([2, 0]), np.array([], dtype=int)]
    winners = [
        np.array(["RHand", "RElbow", "Head"], dtype=object),
        np.array(["LHand", "RWrist"], dtype=object),
        np.array([], dtype=object),
    ]
    strength = [np.array([0.3, 0.2, 0.5]), np.array([0.2, 0.5]), np.array([])]
    out = _verdicts(index, losers, winners, strength)
    assert out.index.equals(index)
    assert out["kept"].tolist() == [False, True, False, True]
    # row 0: Head and RWrist both 0.5, Head first by name; row 2: a tie at 0.2 -> LHand
    assert out["dependent_on"].tolist() == ["Head", "", "LHand", ""]

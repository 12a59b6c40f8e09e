"""Joints that never rest: the cap of ``rest_speed="auto"`` before and after (issue 10).

A dancer's hand moves all the time; three times its slowest phases (the rest speed
``calibrate_rest`` gave before the cap) put it "at rest" most of the time. This script
scores the default ``kinelab.segment`` with the cap and without it (the module constant
``kinelab.extrema._REST_CAP`` set to infinity: the code before, bit for bit) on:

1. synthetic hands that never rest (:func:`kinelab.synthetic.reaches.never_resting`,
   seeds 100-105 for each of 3 rates x 3 noise levels x 3 overlap ranges): F1 of the hand's
   bell boundaries against the true speed minima at ±50 and ±100 ms, with a speed-minima
   baseline (every local minimum of the filtered speed) beside them;
2. real recordings whose joints never rest (the MoCap Toolbox dances, a wheelchair racer,
   the walk in the same file): bells per joint, no truth;
3. the labelled vMCI reaches, to show they do not move (F1 at ±50/100/200 ms, IoU).

Neither constant of the cap was fitted: 0.05 m/s is the paper's fixed rest speed, 10 % the
upper end of fixed-fraction onset thresholds in reaching studies. Run::

    python benchmarks/never_resting.py            # about 2 minutes on 2 cores
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import ROOT, table  # noqa: E402

SHARED = ROOT.parent / "shared" / "data"
RATES = (50.0, 100.0, 240.0)
NOISES = (0.0, 0.001, 0.002)  # m
OVERLAPS = ((0.1, 0.3), (0.2, 0.45), (0.35, 0.5))
SEEDS = range(100, 106)
TOLS = (0.05, 0.1)


def _cap(on: bool) -> None:
    import kinelab.extrema as ex

    ex._REST_CAP = 0.10 if on else math.inf


def synthetic(on: bool) -> dict[str, list[float]]:
    """F1 at each tolerance of every recording, and of the speed-minima baseline."""
    import kinelab
    from kinelab.evaluation import speed_minima
    from kinelab.synthetic.reaches import never_resting, score_boundaries

    _cap(on)
    out: dict[str, list[float]] = {
        f"{m}@{round(1000 * t)}": [] for m in ("k", "min", "kv", "minv") for t in TOLS
    }
    for rate in RATES:
        for noise in NOISES:
            for overlap in OVERLAPS:
                for seed in SEEDS:
                    ds, truth = never_resting(seed, rate=rate, noise=noise, overlap=overlap)
                    visible = truth[_depth(seed, rate, overlap, truth) >= 0.15]
                    seg = kinelab.segment(ds, model="markers")
                    b = seg.bells[seg.bells["joint"] == "RHand"]
                    found = np.unique(np.r_[b["start"].to_numpy(), b["end"].to_numpy()])
                    found = found[(found > 0.3) & (found < 25.7)]
                    minima = speed_minima(seg.speed.sel(marker="RHand"))
                    minima = minima[(minima > 0.3) & (minima < 25.7)]
                    for t in TOLS:
                        key = round(1000 * t)
                        out[f"k@{key}"].append(score_boundaries(found, truth, t)["f1"])
                        out[f"min@{key}"].append(score_boundaries(minima, truth, t)["f1"])
                        out[f"kv@{key}"].append(score_boundaries(found, visible, t)["f1"])
                        out[f"minv@{key}"].append(score_boundaries(minima, visible, t)["f1"])
    return out


def _depth(seed: int, rate: float, overlap: tuple[float, float], truth: np.ndarray) -> np.ndarray:
    """Each true dip's depth below the lower of the two nearest maxima of the true speed
    (the same reaches without noise), a fraction of that maximum."""
    from scipy.signal import argrelmax

    from kinelab.synthetic.reaches import never_resting

    clean, _ = never_resting(seed, rate=rate, noise=0.0, overlap=overlap)
    v = np.linalg.norm(np.gradient(clean["position"].values[:, 0], 1.0 / rate, axis=0), axis=1)
    t = clean["time"].values
    tops = argrelmax(v)[0]
    i = np.searchsorted(t, truth)
    k = np.searchsorted(tops, i)
    left, right = v[tops[np.maximum(k - 1, 0)]], v[tops[np.minimum(k, tops.size - 1)]]
    lower = np.minimum(left, right)
    return (lower - v[i]) / lower


REAL = (
    ("mocaptoolbox/mcdemodata.mat", {"name": "dance1"}, "dance1 (25 s)"),
    ("mocaptoolbox/mcdemodata.mat", {"name": "dance2"}, "dance2 (25 s)"),
    ("mocaptoolbox/mcdemodata.mat", {"name": "walk1"}, "walk1"),
    ("kineticstoolkit/kinematics_racing_propulsion.c3d", {}, "wheelchair racing (10 s)"),
    ("kineticstoolkit/kinematics_tennis_serve.c3d", {}, "tennis serve"),
    ("ezc3d-testFiles/Vicon.c3d", {}, "Vicon box handling"),
)


def real(on: bool) -> list[list[Any]]:
    import kinelab

    _cap(on)
    rows = []
    for rel, kw, name in REAL:
        path = SHARED / rel
        if not path.exists():
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", kinelab.KinelabWarning)
            seg = kinelab.segment(kinelab.load(path, **kw))
        kept = seg.segments["joint"].value_counts()
        rest = seg.params["rest_speed_by_joint"].get("RHand", float("nan"))
        rows.append([name, len(seg.bells), len(seg.segments), int(kept.get("RHand", 0)), rest])
    return rows


def labelled(on: bool) -> dict[str, dict[str, float]]:
    from benchmarks.bench_accuracy import load_all_runs, real_found_all, real_scores

    _cap(on)
    runs = load_all_runs(SHARED)
    if runs is None:
        return {}
    out = {}
    for subject in ("subject1", "subject2"):
        rs = [r for r in runs if r[0] == subject]
        out[subject] = real_scores(rs, real_found_all(rs, {}))
    return out


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    start = time.perf_counter()
    res = {on: synthetic(on) for on in (False, True)}
    n = len(res[True]["k@50"])
    print(
        f"== 1. Synthetic hands that never rest: {n} recordings (3 rates x 3 noises x "
        f"3 overlaps x seeds {SEEDS.start}-{SEEDS.stop - 1}), F1 mean / worst"
    )
    rows = []
    for label, key, on in (
        ("before the cap", "k", False),
        ("**with the cap (default)**", "k", True),
        ("speed minima (baseline)", "min", True),
    ):
        rows.append(
            [label]
            + [
                f"{np.mean(res[on][f'{key}@{round(1000 * t)}']):.3f} / "
                f"{np.min(res[on][f'{key}@{round(1000 * t)}']):.3f}"
                for t in TOLS
            ]
        )
    print(table(rows, ["method", "F1@50", "F1@100"]))
    print("\nThe same against the dips at least 15 % deep in the true speed only (shallower ones")
    print("are what min_prominence merges, as the wobble of one bell):")
    rows = [
        [label]
        + [
            f"{np.mean(res[on][f'{key}@{round(1000 * t)}']):.3f} / "
            f"{np.min(res[on][f'{key}@{round(1000 * t)}']):.3f}"
            for t in TOLS
        ]
        for label, key, on in (
            ("before the cap", "kv", False),
            ("**with the cap (default)**", "kv", True),
            ("speed minima (baseline)", "minv", True),
        )
    ]
    print(table(rows, ["method", "F1@50", "F1@100"]))
    print("\n== 2. Real recordings whose joints never rest (no truth): before -> after")
    before, after = real(False), real(True)
    rows = [
        [
            b[0],
            f"{b[1]} -> {a[1]}",
            f"{b[2]} -> {a[2]}",
            f"{b[3]} -> {a[3]}",
            f"{b[4]:.3f} -> {a[4]:.3f}",
        ]
        for b, a in zip(before, after, strict=True)
    ]
    print(table(rows, ["recording", "bells", "kept", "kept RHand", "RHand rest speed (m/s)"]))
    print("\n== 3. Labelled vMCI reaches (kept RHand boundaries): before -> after")
    lb, la = labelled(False), labelled(True)
    rows = [
        [s] + [f"{lb[s][k]:.3f} -> {la[s][k]:.3f}" for k in ("f1@50", "f1@100", "f1@200", "iou")]
        for s in lb
    ]
    print(table(rows, ["subject", "F1@50", "F1@100", "F1@200", "IoU"]) if rows else "SKIPPED")
    print(f"\n(done in {time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

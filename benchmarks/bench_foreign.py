"""kinelab on synthetic dancers it was never tuned on (benchmarks/foreign.py), with baselines.

Usage::

    python benchmarks/bench_foreign.py [--seeds 4] [--first-seed 0] [--duration 60]
                                       [--families plamondon,skewed,...]

For every family of :mod:`benchmarks.foreign` and seed: the default ``kinelab.segment``
(``placement="settle"``), the same with ``extrema={"placement": "onset"}`` (the default
before it), the paper's method
(``extrema="paper", rule="paper"``) and the speed-minima baseline (every local minimum
of the 6 Hz filtered RHand speed plus the recording's ends, consecutive minima as
segments, as ``benchmarks/bench_accuracy.py`` has it), scored by
:func:`kinelab.evaluation.evaluate_family`: F1 of kept RHand/RWrist bell starts against
true starts plus ends against true ends at +-50 / +-100 ms, timing bias (median signed
error of starts leaving / ends reaching a still hand), kept bells per minute on joints
that never move on their own (all but RHand, RWrist, Head, LHand, LWrist), and the
fraction of head nods and left-hand reaches kept as attention points of their own joint.
The table gives median / worst over the seeds of each family and over all recordings.

Seeds 0-3 were looked at while the generator and ``placement="settle"`` were written, and
are in the synthetic gate of ``benchmarks/bench_accuracy.py`` (since 2026-12-22), which
chose ``settle`` as the default; seeds 100 and up are held out (the README's table is seeds
100-107, first run after the generator and ``settle`` were fixed). A JSON
copy goes to benchmarks/_results/bench_foreign.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, table  # noqa: E402
from benchmarks.foreign import FAMILIES, ForeignRecording, foreign_recording  # noqa: E402

#: Methods compared: ``segment()`` keywords, or None for the speed-minima baseline.
METHODS: dict[str, dict[str, Any] | None] = {
    "kinelab (defaults)": {},
    # the default before the protocol's gate included these families' seeds 0-3 (settle)
    "placement='onset'": {"extrema": {"placement": "onset"}},
    "paper's method": {"extrema": "paper", "rule": "paper"},
    "speed minima": None,
}


def minima_segmentation(rec: ForeignRecording) -> Any:
    """The speed-minima baseline as a segmentation: consecutive minima are RHand segments."""
    from kinelab import joint_centres, speed
    from kinelab.evaluation import speed_minima

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        v = speed(joint_centres(rec.positions)).sel(marker="RHand")
    t = v["time"].values
    edges = np.r_[t[0], speed_minima(v), t[-1]]
    bells = pd.DataFrame({"joint": "RHand", "start": edges[:-1], "end": edges[1:], "kept": True})
    return SimpleNamespace(bells=bells, segments=bells)


def score_recording(rec: ForeignRecording, method: dict[str, Any] | None) -> dict[str, Any]:
    """Scores of one recording by one method (:func:`kinelab.evaluation.evaluate_family`).

    ``method``: ``kinelab.segment`` keywords, or None for the speed-minima baseline (its
    pruning scores, false attention and distractors, are NaN: it segments the hand only).
    """
    from kinelab import segment
    from kinelab.evaluation import evaluate_family

    if method is None:
        out = evaluate_family(rec, minima_segmentation(rec))
        out.update(false_per_min=float("nan"), distractors_kept=float("nan"))
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            seg = segment(rec.positions, **method)
        out = evaluate_family(rec, seg)
    p = rec.params
    out.update(
        family=p["family"],
        seed=p["seed"],
        rate=p["rate"],
        units=p["units"],
        marker_set=p["marker_set"],
    )
    return out


def summary_rows(name: str, evs: list[dict[str, Any]], families: list[str]) -> list[list[str]]:
    def fmt(x: float, d: int = 3) -> str:
        return "nan" if not np.isfinite(x) else f"{x:.{d}f}"

    rows = []
    for fam in (*families, "all"):
        sub = [e for e in evs if fam in ("all", e["family"])]

        def col(key: str, sub: list[dict[str, Any]] = sub) -> np.ndarray:
            return np.array([e[key] for e in sub], dtype=float)

        f50, f100 = col("f1@50"), col("f1@100")
        bs, be = col("bias_start"), col("bias_end")
        fpm, kept, n_dis = col("false_per_min"), col("distractors_kept"), col("n_distractors")
        minutes = col("minutes")
        has = np.isfinite(kept) & (n_dis > 0)
        pooled_kept = (
            float(np.sum(kept[has] * n_dis[has]) / n_dis[has].sum()) if has.any() else np.nan
        )
        pooled_fpm = (
            float(np.nansum(fpm * minutes) / minutes.sum()) if np.isfinite(fpm).any() else np.nan
        )
        rows.append(
            [
                name,
                fam,
                f"{fmt(np.median(f50))} / {fmt(f50.min())}",
                f"{fmt(np.median(f100))} / {fmt(f100.min())}",
                f"{1000 * np.nanmedian(bs):+.0f} / {1000 * np.nanmedian(be):+.0f}",
                f"{fmt(np.nanmedian(fpm) if has.any() else np.nan, 1)} / "
                f"{fmt(np.nanmax(fpm) if has.any() else np.nan, 1)} / {fmt(pooled_fpm, 2)}",
                f"{fmt(np.nanmin(kept) if has.any() else np.nan, 2)} / {fmt(pooled_kept, 3)}",
            ]
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4, help="seeds per family (default 4)")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--duration", type=float, default=60.0, help="recording length, s")
    parser.add_argument("--families", default=",".join(FAMILIES), help="comma-separated")
    args = parser.parse_args(argv)
    families = [f for f in args.families.split(",") if f]
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    start = time.perf_counter()
    recs = [foreign_recording(fam, s, duration=args.duration) for fam in families for s in seeds]
    n_reach = sum(r.params["n_reaches"] for r in recs)
    print(
        f"== Foreign synthetic dancers: {len(families)} families x seeds "
        f"{seeds.start}-{seeds.stop - 1} x {args.duration:g} s; {n_reach} right-hand reaches"
    )
    results: dict[str, list[dict[str, Any]]] = {}
    rows: list[list[str]] = []
    for name, method in METHODS.items():
        results[name] = [score_recording(r, method) for r in recs]
        rows += summary_rows(name, results[name], families)
    header = [
        "method",
        "family",
        "F1@50 med/worst",
        "F1@100 med/worst",
        "bias start/end ms",
        "false/min med/worst/pooled",
        "distractors kept worst/pooled",
    ]
    print(table(rows, header))
    print(
        "F1: kept RHand/RWrist bell starts vs true starts + ends vs true ends (overlapping "
        "reaches: their\n  speed minimum); bias: median signed error (found - true) of starts "
        "after / ends before a pause;\n  false/min: kept bells per minute on joints that never "
        "move on their own; distractors kept:\n  head-nod halves and left-hand reaches whose "
        "peak lies in a kept bell of their own joint."
    )
    worst = min(results["kinelab (defaults)"], key=lambda e: e["f1@100"])
    print(
        f"worst recording (defaults, F1@100): {worst['family']} seed {worst['seed']} "
        f"({worst['rate']:g} Hz, {worst['units']}, {worst['marker_set']})"
    )
    print(f"(done in {time.perf_counter() - start:.0f} s)")
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_foreign.json").write_text(
        json.dumps({"args": vars(args), "results": results}, indent=1, default=float)
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

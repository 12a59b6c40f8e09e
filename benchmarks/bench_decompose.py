"""Minimum-jerk decomposition (``kinelab.decompose``): onsets, reconstruction and speed.

Usage::

    python benchmarks/bench_decompose.py [--quick] [--no-real] [--data ../shared/data]

Part 1 -- accuracy on randomised overlapping minimum-jerk movements
(:func:`kinelab.overlapping_reaches`: 6 bouts of 1-4 submovements, overlap
0-90 % of the shorter, durations 0.25-0.9 s, amplitudes 3-30 cm, directions uniform in 3-D,
rate 60-120 Hz, white marker noise 0.3-1 mm, or none). Submovement onsets are matched
one-to-one with the true onsets within +-83 ms and within +-5 samples (SSSUMO's
tolerance); the starts of kinelab's min-max-min bells (default ``speed`` -> ``find_extrema``
-> ``find_bells``) are scored the same way on the same recordings. R²: the reconstructed
velocity against the true noiseless velocity, pooled (1 - sum SSE / sum SST). Confidence
near / far: the mean confidence of the submovements whose onset lies within +-83 ms of a true
onset, and of the others (the false detections; their number in brackets). Segments: the
onsets of the movement segments of ``kinelab.decompose.submovement_segments`` (what
``segment(..., level="submovement")`` prunes: the fitted onset of each segment's first
submovement) at +-83 ms, with the default ``hidden="auto"`` / ``False`` (hidden onsets
merged) / ``True`` (every hidden onset its own segment); "single R²": the lowest and the
median over recordings of the hand's median one-submovement R² that ``"auto"`` compares with
``fit_min_single_r2`` (0.95). The settings were chosen on the TUNING seeds 0-19
(in-sample); the REPORT seeds 100-139 were not looked at while choosing (out-of-sample).
``--quick``: seeds 0-4 and 100-109.

Part 2 -- speed: one joint at 100 Hz, 30 bouts (about 70 s), 0.5 mm noise. ``decompose``
and the bells pass (``speed`` + ``find_extrema`` + ``find_bells`` on the same positions)
are timed alternately (3 repeats); reported: seconds, times real time, and the ratio
decompose / bells (median of the per-repeat ratios). Goal: >= 50x real time.

Part 3 -- the hand-labelled vMCI pick-and-place runs (subjects 1 and 2, 15 runs, 60 Hz):
``kinelab.segment(ds, level="submovement")``: the boundaries of the right hand's kept
segments (``kinelab.decompose.submovement_boundaries`` of a table from
``submovement_segments``: every segment start and end) against the labels (union level) at
+-100 and +-200 ms, beside the kept hand bells of ``kinelab.segment(ds)`` (the bell level),
per subject and pooled (the default ``hidden="auto"``); "merged" and "hidden onsets": the
same kept submovements re-grouped with ``hidden=False`` / ``True`` (not re-pruned); the
hand's median one-submovement R² per run is printed (``"auto"`` trusts hidden onsets at >=
0.95). Goal: not worse than the bell level by more than 0.01 F1. Nothing in ``decompose``
was tuned on these runs' scores, except the choice of requiring the effective-N criterion
for additions as well (an option the synthetic seeds could not tell apart): it was the
better one on each subject alone, so choosing it on one subject and reporting the other
gives the same numbers. The segments' threshold ``fit_min_single_r2`` = 0.95 was chosen on
the tuning seeds 0-19 and subject 1 (between subject 1's highest run, 0.935, and the seeds'
lowest recording, 0.971); subject 2 and the report seeds score it.

The published SSSUMO figures (Rudakov, Shock, Lappi & Cowley 2025, arXiv 2507.08028; onset
F1 within +-5 samples at 60 Hz on *their* generator of overlapped minimum-jerk
movements): peak detector 0.61, scattershot (Rohrer & Hogan) 0.63, SSSUMO 0.82 at 20 dB
and 0.93 without noise. They are quoted, not run, and are on their generator, not ours.
A JSON copy of the numbers goes to benchmarks/_results/bench_decompose.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
import warnings
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, ROOT, table  # noqa: E402

TUNING = range(0, 20)
REPORT = range(100, 140)
PUBLISHED = {"peak detector": 0.61, "scattershot": 0.63, "SSSUMO 20 dB": 0.82, "SSSUMO clean": 0.93}
VMCI = {1: range(1, 10), 2: range(1, 7)}
REAL_TOLS = (0.1, 0.2)


def accuracy(seeds: range, noise: float | None) -> dict[str, Any]:
    """Pooled onset scores and R² over ``seeds`` (noise None: the generator's 0.3-1 mm)."""
    import numpy as np

    from kinelab import decompose, find_bells, find_extrema, speed
    from kinelab.decompose import submovement_segments
    from kinelab.evaluation import pooled_scores
    from kinelab.synthetic.overlapping import evaluate_decomposition, overlapping_reaches
    from kinelab.synthetic.reaches import score_boundaries

    evs = []
    units: dict[bool | str, list[dict[str, float]]] = {"auto": [], False: [], True: []}
    single: list[float] = []
    for seed in seeds:
        kw = {} if noise is None else {"noise": noise}
        rec = overlapping_reaches(seed=seed, **kw)
        subs = decompose(rec.positions)
        evs.append(evaluate_decomposition(rec, subs))
        v = speed(rec.positions)
        bells = find_bells(find_extrema(v), v)
        for hidden in units:
            seg = submovement_segments(subs, bells, v, hidden=hidden)
            onsets = seg.groupby("unit")["start"].min().to_numpy()
            units[hidden].append(score_boundaries(onsets, rec.truth["start"], 0.083))
        r2 = seg.attrs["segments_single_r2"].get("RHand")
        single.append(float("nan") if r2 is None else r2)
    out: dict[str, Any] = {
        key: pooled_scores(e[key] for e in evs)
        for key in ("onset", "onset_samples", "bells_onset", "bells_onset_samples")
    }
    out["segment_onset"] = pooled_scores(units["auto"])
    out["segment_onset_merged"] = pooled_scores(units[False])
    out["segment_onset_hidden"] = pooled_scores(units[True])
    out["single_r2_min"] = float(np.nanmin(single))
    out["single_r2_median"] = float(np.nanmedian(single))
    out["r2"] = 1.0 - sum(e["sse"] for e in evs) / sum(e["sst"] for e in evs)
    near = [c for e in evs for c in e["confidence_near"]]
    far = [c for e in evs for c in e["confidence_far"]]
    out["confidence_near"] = float(np.mean(near)) if near else float("nan")
    out["confidence_far"] = float(np.mean(far)) if far else float("nan")
    out["n_far"] = len(far)
    out["n_recordings"] = len(evs)
    return out


def part1(tuning: range, report: range) -> dict[str, Any]:
    print("\n== Overlapping minimum-jerk movements (kinelab.overlapping_reaches)")
    results: dict[str, Any] = {}
    rows = []
    for name, seeds in (("tuning (in-sample)", tuning), ("report (held out)", report)):
        for label, noise in (("0.3-1 mm", None), ("none", 0.0)):
            r = accuracy(seeds, noise)
            results[f"{name} / noise {label}"] = r
            rows.append(
                [
                    name,
                    f"{seeds.start}-{seeds.stop - 1}",
                    label,
                    r["onset"]["n_truth"],
                    f"{r['onset']['f1']:.3f}",
                    f"{r['onset_samples']['f1']:.3f}",
                    f"{r['r2']:.4f}",
                    f"{r['segment_onset']['f1']:.3f} / {r['segment_onset_merged']['f1']:.3f}"
                    f" / {r['segment_onset_hidden']['f1']:.3f}",
                    f"{r['single_r2_min']:.3f} / {r['single_r2_median']:.3f}",
                    f"{r['bells_onset']['f1']:.3f}",
                    f"{r['bells_onset_samples']['f1']:.3f}",
                    f"{r['confidence_near']:.2f} / {r['confidence_far']:.2f} ({r['n_far']})",
                ]
            )
    print(
        table(
            rows,
            [
                "seeds",
                "",
                "noise",
                "onsets",
                "F1 ±83ms",
                "F1 ±5 smp",
                "R²",
                "segments ±83ms auto / False / True",
                "single R² min / median",
                "bells F1 ±83ms",
                "bells ±5 smp",
                "confidence near / far (n far)",
            ],
        )
    )
    print(
        "published (their generator, ±5 samples at 60 Hz): "
        + ", ".join(f"{k} {v:.2f}" for k, v in PUBLISHED.items())
    )
    return results


def part2(repeats: int = 3) -> dict[str, Any]:
    import numpy as np

    from kinelab import decompose, find_bells, find_extrema, speed
    from kinelab.synthetic.overlapping import overlapping_reaches

    rec = overlapping_reaches(seed=7, n_bouts=30, rate=100.0, noise=0.5)
    ds = rec.positions
    seconds = float(ds.sizes["time"]) / 100.0

    def bells() -> Any:
        v = speed(ds)
        return find_bells(find_extrema(v), v)

    bells()
    decompose(ds)  # warm up (imports)
    tb, td, cpu = [], [], []
    for _ in range(repeats):
        start = time.perf_counter()
        bells()
        tb.append(time.perf_counter() - start)
        start, cpu0 = time.perf_counter(), time.process_time()
        decompose(ds)
        td.append(time.perf_counter() - start)
        cpu.append(time.process_time() - cpu0)
    ratio = statistics.median(np.array(td) / np.array(tb))
    out = {
        "seconds_of_data": seconds,
        "decompose_s": statistics.median(td),
        "bells_s": statistics.median(tb),
        "decompose_x_real_time": seconds / statistics.median(td),
        "bells_x_real_time": seconds / statistics.median(tb),
        "ratio_decompose_to_bells": float(ratio),
        # CPU seconds of this process: what the machine's load does not inflate
        "decompose_cpu_s": statistics.median(cpu),
        "decompose_cpu_x_real_time": seconds / statistics.median(cpu),
    }
    print(f"\n== Speed: one joint, 100 Hz, {seconds:.0f} s of data, 0.5 mm noise")
    print(
        table(
            [
                [
                    "decompose",
                    f"{out['decompose_s']:.3f}",
                    f"{out['decompose_x_real_time']:.0f}x",
                    f"{ratio:.1f}",
                ],
                ["bells pass", f"{out['bells_s']:.4f}", f"{out['bells_x_real_time']:.0f}x", "1"],
            ],
            ["", "s", "real time", "ratio to bells"],
        )
    )
    print(
        f"decompose CPU time: {out['decompose_cpu_s']:.3f} s "
        f"({out['decompose_cpu_x_real_time']:.0f}x real time; {os.cpu_count()} cores)"
    )
    print("goal: decompose >= 50x real time")
    return out


def part3(data: Path) -> dict[str, Any] | None:
    from kinelab import KinelabWarning, find_bells, load, segment
    from kinelab.decompose import submovement_boundaries, submovement_segments
    from kinelab.evaluation import (
        evaluate_labelled,
        pooled_scores,
        read_labelled_segments,
        segment_boundaries,
    )

    folder = data / "vMCI_segmentation"
    if not folder.is_dir():
        print(f"\n(vMCI recordings not found in {folder}: part 3 skipped)")
        return None
    levels = ("bells", "segments (auto)", "merged", "hidden onsets")
    single: dict[str, float | None] = {}
    # per[subject][level][tolerance]: the runs' scores
    per: dict[int, dict[str, dict[float, list[dict[str, float]]]]] = {
        subject: {m: {t: [] for t in REAL_TOLS} for m in levels} for subject in VMCI
    }
    for subject, runs in VMCI.items():
        for r in runs:
            with warnings.catch_warnings():  # the exports are trimmed: NO_OF_FRAMES is stale;
                warnings.simplefilter("ignore", KinelabWarning)  # the box is not the body
                ds = load(folder / f"subject{subject}_run{r}.tsv")
                bells = segment_boundaries(segment(ds).bells, joints=["RHand"])
                result = segment(ds, level="submovement")
            labels = read_labelled_segments(
                folder / f"subject{subject}_run{r}_manually_segmented.json"
            )
            kept = result.submovements[result.submovements["kept"].to_numpy(dtype=bool)]
            found = submovement_boundaries(kept, joints=["RHand"])
            single[f"subject{subject}_run{r}"] = result.submovements.attrs[
                "segments_single_r2"
            ].get("RHand")
            # the same fits re-grouped, hidden onsets merged / each its own segment (kept as
            # pruned above)
            b = find_bells(result.extrema, result.speed)
            regrouped = {
                h: submovement_boundaries(
                    submovement_segments(kept, b, result.speed, hidden=h), joints=["RHand"]
                )
                for h in (False, True)
            }
            kw = {
                "first_frame": int(ds.attrs["first_frame"]),
                "rate": float(ds.attrs["rate"]),
                "tolerances": REAL_TOLS,
                "levels": ("union",),
            }
            for name, times in (
                ("bells", bells),
                ("segments (auto)", found),
                ("merged", regrouped[False]),
                ("hidden onsets", regrouped[True]),
            ):
                ev = evaluate_labelled(times, labels, **kw)["union"]
                for t in REAL_TOLS:
                    per[subject][name][t].append(ev[t])
    groups = {f"subject {k}": [k] for k in VMCI} | {"subjects 1-2": list(VMCI)}
    pooled = {
        g: {
            m: {t: pooled_scores(x for k in ks for x in per[k][m][t]) for t in REAL_TOLS}
            for m in levels
        }
        for g, ks in groups.items()
    }
    print("\n== vMCI pick-and-place, subjects 1-2 (15 runs), right hand, union of labels")
    rows = [
        [g, m] + [f"{pooled[g][m][t]['f1']:.3f} ({pooled[g][m][t]['n_found']})" for t in REAL_TOLS]
        for g in groups
        for m in levels
    ]
    print(table(rows, ["runs", "level", "F1 ±100 ms (found)", "F1 ±200 ms (found)"]))
    print("goal: submovements not worse than bells by more than 0.01 F1")
    print(
        "right hand's median one-submovement R² per run ('auto' trusts hidden onsets at >= 0.95): "
        + ", ".join(f"{k} {v:.3f}" if v is not None else f"{k} -" for k, v in single.items())
    )
    out: dict[str, Any] = {
        g: {m: {str(t): v for t, v in d.items()} for m, d in by.items()} for g, by in pooled.items()
    }
    out["single_r2"] = single
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer seeds")
    parser.add_argument("--no-real", action="store_true", help="skip the vMCI recordings")
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--parts", default="123", help="which parts to run (default 123)")
    args = parser.parse_args()
    tuning, report = (range(0, 5), range(100, 110)) if args.quick else (TUNING, REPORT)
    results: dict[str, Any] = {}
    if "1" in args.parts:
        results["accuracy"] = part1(tuning, report)
    if "2" in args.parts:
        results["speed"] = part2()
    if "3" in args.parts and not args.no_real:
        results["vmci"] = part3(args.data)
    results["published_sssumo"] = PUBLISHED
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / "bench_decompose.json"
    path.write_text(json.dumps(results, indent=2, default=float))
    print(f"\n(numbers saved to {path.relative_to(ROOT)})")


if __name__ == "__main__":
    main()

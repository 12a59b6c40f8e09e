"""How right is kinelab? Boundaries, spurious bells and coverage, on known and labelled data.

Usage::

    python benchmarks/bench_accuracy.py [--duration 60] [--data ../shared/data]
                                        [--legacy [--seeds 5] [--no-sweep]]

The protocol (default): every decision measured out of sample.

- Synthetic gate, first: :mod:`kinelab.synthetic.families`, TRAIN families/seeds only. A
  candidate passes when its median timing error is within one frame, its worst F1 at
  +-100 ms within 0.005 of the best candidate's and its worst F1 at +-50 ms >= 0.85; then,
  among those, on the independent generator's FOREIGN_TRAIN recordings
  (:mod:`benchmarks.foreign`, seeds 0-3), when its worst F1 at +-100 ms there is within
  0.005 of the best of them (no candidate meets the absolute targets there, see
  :func:`synthetic_protocol`).
- Real labelled reaches (every ``vMCI_segmentation/subject*_run*.tsv`` with labels), among
  the candidates that passed: **leave-one-subject-out** -- the one with the best pooled F1
  at +-200 ms (then +-100 ms) on the other subject(s) is scored on the held-out one (a tie,
  both within 0.002, goes to the best worst F1 at +-50 ms on the TRAIN families), every
  candidate and the speed minima baseline shown beside it -- and **leave-one-run-out**
  (the choice made on the other runs, per run). F1 at +-50/100/200 ms, IoU coverage,
  timing bias. The choice on every run is printed too: the default must be it.
- Synthetic report: every candidate on the HELD_OUT families and seeds (distribution and
  worst case), never used to choose.

``--legacy`` adds the former parts (in-sample on subject 1):

Part 1 -- the synthetic dancer (:func:`kinelab.synthetic_dancer`: Plug-in Gait markers,
100 Hz, 0.5 mm noise, 10 occlusion gaps per recording, head nods; a second set adds
left-hand reaches). For each pruning rule: precision / recall / F1 of the kept right-hand
(RHand, RWrist) bells' starts and ends against the true reaches' at +-50 and +-100 ms
(:func:`kinelab.evaluation.evaluate_dancer`: starts against starts, ends against ends, the
boundary between two overlapping reaches at their true speed minimum), the same scored as
one set of unique times, and against the literal truth (overlaps not merged); kept bells
on joints that never move on their own; the fraction of true reach time covered by kept
hand bells and of true reaches whose peak lies in one.

Part 2 -- the nine hand-labelled pick-and-place runs of subject 1
(``vMCI_segmentation/subject1_run*.tsv``, Qualisys, 60 Hz): kept hand-bell boundaries
against the labels at +-100 and +-200 ms, per run and pooled (TP/FP/FN summed over runs),
at three labelling levels (union of all boundaries -- the reference of the vMCI example;
finest -- parts instead of their parents; top -- parents only). Baselines: every local
minimum of the same filtered hand speed (published ~0.49 F1 at +-200 ms), and the
published vMCI result (0.54, quoted, not run).

Part 3 -- sensitivity: one parameter at a time around the defaults, on both data sets.

Skips part 2 (and its rows in part 3) with a message when the real recordings are absent.
A JSON copy of the numbers goes to benchmarks/_results/bench_accuracy.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, ROOT, table  # noqa: E402
from benchmarks.foreign import FAMILIES as FOREIGN_FAMILIES  # noqa: E402
from kinelab.settings import DEFAULTS  # noqa: E402

RULES = ("paper", "chain", "peak_speed", "none")
DANCER_TOLS = (0.05, 0.1)
REAL_TOLS = (0.1, 0.2)
LEVELS = ("union", "finest", "top")
PUBLISHED = {"simple speed minima (published)": 0.49, "vMCI (published)": 0.54}
VMCI_DIR = "vMCI_segmentation"
RUNS = range(1, 10)

# One-parameter-at-a-time variations around the defaults (segment() keywords).
SWEEP: list[tuple[str, dict[str, Any]]] = [
    ("defaults", {}),
    ("rest_speed=0.01", {"rest_speed": 0.01}),
    ("rest_speed=0.03", {"rest_speed": 0.03}),
    ("rest_speed=0.08", {"rest_speed": 0.08}),
    ("min_distance=0", {"min_distance": 0.0}),
    ("min_distance=0.01", {"min_distance": 0.01}),
    ("min_distance=0.05", {"min_distance": 0.05}),
    ("cutoff=4", {"cutoff": 4.0}),
    ("cutoff=8", {"cutoff": 8.0}),
    ("cutoff=None (no filter)", {"cutoff": None}),
    ("edges=False", {"edges": False}),
    ("min_overlap=0", {"min_overlap": 0.0}),
    ("min_overlap=0.8", {"min_overlap": 0.8}),
    ("rule=chain", {"rule": "chain"}),
    ("cutoff=4, min_distance=0.05", {"cutoff": 4.0, "min_distance": 0.05}),
    ("cutoff=4, rest_speed=0.08", {"cutoff": 4.0, "rest_speed": 0.08}),
]


def f(x: float, digits: int = 3) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.{digits}f}"


# ------------------------------------------------------------------------------ part 1
def dancers(seeds: int, duration: float, distractors: tuple[str, ...]) -> list[Any]:
    from kinelab import synthetic_dancer

    return [
        synthetic_dancer(
            duration=duration,
            rate=100.0,
            seed=seed,
            noise=0.5,
            gaps=int(round(10 * duration / 60.0)),
            distractors=distractors,
        )
        for seed in range(seeds)
    ]


def dancer_scores(recs: list[Any], **kw: Any) -> list[dict[str, Any]]:
    from kinelab import segment
    from kinelab.evaluation import evaluate_dancer

    out = []
    for r in recs:
        e = evaluate_dancer(r, segment(r.positions, **kw), tolerances=DANCER_TOLS)
        for joint in ("Head", "LHand"):
            e["n_" + joint] = int((r.truth["joint"] == joint).sum())
        out.append(e)
    return out


def dancer_summary(evs: list[dict[str, Any]]) -> dict[str, Any]:
    from kinelab.evaluation import pooled_scores

    out: dict[str, Any] = {}
    for key in ("scores", "unique", "literal"):
        out[key] = {tol: pooled_scores(e[key][tol] for e in evs) for tol in DANCER_TOLS}
    cov_t = [e["coverage"]["time"] for e in evs]
    n = [e["n_reaches"] for e in evs]
    peaks = sum(e["coverage"]["peaks"] * k for e, k in zip(evs, n, strict=True)) / sum(n)
    out["coverage_time"] = float(np.mean(cov_t))
    out["coverage_peaks"] = float(peaks)
    out["spurious"] = int(sum(e["spurious"] for e in evs))
    out["spurious_per_seed"] = [e["spurious"] for e in evs]
    by_joint: dict[str, int] = {}
    for e in evs:
        for j, k in e["spurious_by_joint"].items():
            by_joint[j] = by_joint.get(j, 0) + k
    out["spurious_by_joint"] = by_joint
    out["n_reaches"] = int(sum(n))
    for joint in ("Head", "LHand"):
        pairs = [
            (e["distractor_peaks"][joint], e["n_" + joint])
            for e in evs
            if joint in e["distractor_peaks"]
        ]
        if pairs and sum(k for _, k in pairs):
            out[f"{joint}_kept"] = sum(x * k for x, k in pairs) / sum(k for _, k in pairs)
    return out


def part1(seeds: int, duration: float, distractors: tuple[str, ...]) -> dict[str, Any]:
    recs = dancers(seeds, duration, distractors)
    n_reach = sum(int((r.truth.joint == "RHand").sum()) for r in recs)
    n_gap = sum(len(r.gaps) for r in recs)
    print(
        f"\n== Synthetic dancer: {seeds} seeds x {duration:g} s, 100 Hz, noise 0.5 mm, "
        f"{n_gap} gaps, distractors {'+'.join(distractors)}; {n_reach} right-hand reaches"
    )
    results: dict[str, Any] = {}
    per_seed: dict[str, list[dict[str, Any]]] = {}
    for rule in RULES:
        evs = dancer_scores(recs, rule=rule)
        per_seed[rule] = evs
        results[rule] = dancer_summary(evs)
    rows = []
    for rule in RULES:
        s = results[rule]
        a, b = s["scores"][0.05], s["scores"][0.1]
        rows.append(
            [
                rule,
                f(a["precision"]),
                f(a["recall"]),
                f(a["f1"]),
                f(b["precision"]),
                f(b["recall"]),
                f(b["f1"]),
                f(s["unique"][0.1]["f1"]),
                f(s["literal"][0.1]["f1"]),
                f"{1000 * b['mean_abs_error']:.0f}",
                s["spurious"],
                f(s["coverage_time"]),
                f(s["coverage_peaks"]),
                f(s.get("Head_kept", float("nan")), 2),
                f(s.get("LHand_kept", float("nan")), 2),
            ]
        )
    print(
        table(
            rows,
            [
                "rule",
                "P@50",
                "R@50",
                "F1@50",
                "P@100",
                "R@100",
                "F1@100",
                "F1@100 uniq",
                "F1@100 lit",
                "MAE ms",
                "spurious",
                "cov time",
                "cov peaks",
                "nods kept",
                "L reach kept",
            ],
        )
    )
    print(
        "F1@50/@100: kept RHand/RWrist bell starts vs true starts + ends vs true ends (+-50/100 "
        "ms;\n  overlapping reaches share the true speed minimum); uniq: one set of unique "
        "times;\n  lit: vs every true start/end, overlaps not merged. MAE: mean |error| of "
        "matches at +-100 ms.\n  spurious: kept bells on joints that never move on their own "
        "(all but RHand, RWrist,\n  Head, and LHand/LWrist with left reaches); cov time: "
        "fraction of true reach time inside\n  a kept hand bell (mean over seeds); cov peaks: "
        "fraction of reaches whose peak is in one.\n  nods kept / L reach kept: "
        "fraction of head-nod halves / left-hand movements whose peak lies in\n  a kept bell "
        "of their own joint (independent movements that pruning left alone)."
    )
    seed_rows = []
    for k, rec in enumerate(recs):
        row: list[Any] = [rec.params["seed"], int((rec.truth.joint == "RHand").sum())]
        for rule in RULES:
            e = per_seed[rule][k]
            row += [f(e["scores"][0.1]["f1"]), e["spurious"]]
        seed_rows.append(row)
    header = ["seed", "reaches"]
    for rule in RULES:
        header += [f"{rule} F1@100", "spur"]
    print("\nper seed:")
    print(table(seed_rows, header))
    where = {rule: results[rule]["spurious_by_joint"] for rule in RULES}
    print("spurious kept bells by joint:", json.dumps(where))
    return results


# ------------------------------------------------------------------------------ part 2
def load_runs(data: Path) -> list[tuple[int, Any, Any]] | None:
    from kinelab import KinelabWarning, load
    from kinelab.evaluation import read_labelled_segments

    folder = data / VMCI_DIR
    paths = [folder / f"subject1_run{r}.tsv" for r in RUNS]
    if not all(p.exists() for p in paths):
        return None
    runs = []
    for r, path in zip(RUNS, paths, strict=True):
        with warnings.catch_warnings():  # the exports are trimmed: NO_OF_FRAMES is stale
            warnings.simplefilter("ignore", KinelabWarning)
            ds = load(path)
        labels = read_labelled_segments(folder / f"subject1_run{r}_manually_segmented.json")
        runs.append((r, ds, labels))
    return runs


def real_found(runs: list[tuple[int, Any, Any]], **kw: Any) -> list[tuple[np.ndarray, str]]:
    """Kept hand-bell boundaries of each run, and the joint model used."""
    from kinelab import segment
    from kinelab.evaluation import segment_boundaries

    out = []
    for _, ds, _ in runs:
        seg = segment(ds, **kw)
        out.append((segment_boundaries(seg.bells, joints=["RHand"]), seg.params["joint_model"]))
    return out


def minima_found(runs: list[tuple[int, Any, Any]], *, ends: bool = False) -> list[np.ndarray]:
    """Baseline: every local minimum of the 6 Hz filtered hand speed (+ recording ends)."""
    from kinelab import joint_centres, speed
    from kinelab.evaluation import speed_minima

    out = []
    for _, ds, _ in runs:
        v = speed(joint_centres(ds, model="vmci-arm")).sel(marker="RHand")
        times = speed_minima(v)
        if ends:
            t = v["time"].values
            times = np.r_[t[0], times, t[-1]]
        out.append(times)
    return out


def raw_minima_found(runs: list[tuple[int, Any, Any]]) -> list[np.ndarray]:
    """Baseline as in the vMCI example: 'Hand top' at 20 Hz, unfiltered frame differences."""
    from scipy.signal import find_peaks

    out = []
    for _, ds, _ in runs:
        xyz = ds["position"].sel(marker="Hand top").values[::3]
        rate = float(ds.attrs["rate"]) / 3
        v = np.linalg.norm(np.diff(xyz, axis=0), axis=1) * rate
        idx, _ = find_peaks(-np.where(np.isfinite(v), v, np.inf))
        out.append((idx + 1) * 3 / float(ds.attrs["rate"]))
    return out


def score_runs(
    runs: list[tuple[int, Any, Any]], found: list[np.ndarray]
) -> dict[str, dict[float, list[dict[str, float]]]]:
    from kinelab.evaluation import evaluate_labelled

    per: dict[str, dict[float, list[dict[str, float]]]] = {
        lv: {t: [] for t in REAL_TOLS} for lv in LEVELS
    }
    for (_, ds, labels), times in zip(runs, found, strict=True):
        ev = evaluate_labelled(
            times,
            labels,
            first_frame=int(ds.attrs["first_frame"]),
            rate=float(ds.attrs["rate"]),
            tolerances=REAL_TOLS,
            levels=LEVELS,
        )
        for lv in LEVELS:
            for t in REAL_TOLS:
                per[lv][t].append(ev[lv][t])
    return per


def pooled(per: dict[str, dict[float, list[dict[str, float]]]]) -> dict[str, dict[float, Any]]:
    from kinelab.evaluation import pooled_scores

    return {lv: {t: pooled_scores(per[lv][t]) for t in REAL_TOLS} for lv in LEVELS}


def part2(runs: list[tuple[int, Any, Any]]) -> dict[str, Any]:
    from kinelab.evaluation import labelled_boundaries

    print("\n== Hand-labelled pick-and-place, vMCI subject 1, runs 1-9 (Qualisys, 60 Hz)")
    methods: dict[str, list[np.ndarray]] = {}
    models = set()
    for rule in RULES:
        got = real_found(runs, rule=rule)
        models |= {m for _, m in got}
        methods[f"kinelab {rule}"] = [times for times, _ in got]
    methods["speed minima (6 Hz filter)"] = minima_found(runs)
    methods["speed minima + recording ends"] = minima_found(runs, ends=True)
    methods["speed minima (Hand top, 20 Hz, raw)"] = raw_minima_found(runs)
    print(f'joint model picked by model="auto": {", ".join(sorted(models))}')
    per = {name: score_runs(runs, found) for name, found in methods.items()}
    pools = {name: pooled(p) for name, p in per.items()}

    # per-run table: default kinelab and the baseline, union level
    rows = []
    for k, (r, ds, labels) in enumerate(runs):
        n_ref = {
            lv: len(
                labelled_boundaries(
                    labels, first_frame=ds.attrs["first_frame"], rate=ds.attrs["rate"], level=lv
                )
            )
            for lv in LEVELS
        }
        kp = per["kinelab paper"]
        mn = per["speed minima (6 Hz filter)"]
        rows.append(
            [
                r,
                f"{ds.sizes['time'] / ds.attrs['rate']:.1f}",
                len(labels),
                "/".join(str(n_ref[lv]) for lv in LEVELS),
                kp["union"][0.2][k]["n_found"],
                f(kp["union"][0.1][k]["f1"], 2),
                f(kp["union"][0.2][k]["f1"], 2),
                f(kp["finest"][0.2][k]["f1"], 2),
                f(kp["top"][0.2][k]["f1"], 2),
                mn["union"][0.2][k]["n_found"],
                f(mn["union"][0.2][k]["f1"], 2),
            ]
        )
    total = pools["kinelab paper"]
    mtot = pools["speed minima (6 Hz filter)"]
    rows.append(
        [
            "all",
            "",
            sum(len(lb) for _, _, lb in runs),
            "/".join(str(total[lv][0.2]["n_truth"]) for lv in LEVELS),
            total["union"][0.2]["n_found"],
            f(total["union"][0.1]["f1"], 2),
            f(total["union"][0.2]["f1"], 2),
            f(total["finest"][0.2]["f1"], 2),
            f(total["top"][0.2]["f1"], 2),
            mtot["union"][0.2]["n_found"],
            f(mtot["union"][0.2]["f1"], 2),
        ]
    )
    print("\nper run (kinelab = defaults, rule paper; F1 of kept RHand bell boundaries):")
    print(
        table(
            rows,
            [
                "run",
                "s",
                "labels",
                "refs u/f/t",
                "found",
                "F1@100 union",
                "F1@200 union",
                "F1@200 finest",
                "F1@200 top",
                "minima found",
                "minima F1@200 union",
            ],
        )
    )

    rows = []
    for name, p in pools.items():
        row: list[Any] = [name, p["union"][0.2]["n_found"]]
        for lv in LEVELS:
            for t in REAL_TOLS:
                row.append(f(p[lv][t]["f1"]))
        row += [f(p["union"][0.2]["precision"]), f(p["union"][0.2]["recall"])]
        rows.append(row)
    for name, value in PUBLISHED.items():
        rows.append([name, "", "", f(value), "", "", "", "", "", ""])
    header = ["method", "found"]
    for lv in LEVELS:
        header += [f"{lv} @100", f"{lv} @200"]
    header += ["P union@200", "R union@200"]
    print("\noverall (TP/FP/FN summed over the 9 runs), F1:")
    print(table(rows, header))
    best = total["union"][0.2]["f1"]
    base = mtot["union"][0.2]["f1"]
    print(
        f"kinelab (defaults) at +-200 ms, union reference: F1 {best:.3f} -- "
        f"{best - base:+.3f} vs speed minima measured here ({base:.3f}), "
        f"{best - PUBLISHED['simple speed minima (published)']:+.3f} vs its published 0.49, "
        f"{best - PUBLISHED['vMCI (published)']:+.3f} vs vMCI's published 0.54."
    )
    print(
        "Reference levels: union = every distinct labelled start/end frame (as the vMCI "
        "example\n  script); finest = '_part' segments replace their parent; top = "
        "parents only. Times are\n  (frame - first_frame) / 60 Hz. NB: rest_speed and "
        "min_distance were chosen on these same\n  nine runs (kinelab.extrema Notes), so "
        "kinelab's real-data scores are in-sample."
    )
    return {"pooled": pools, "per_run": per}


# ------------------------------------------------------------------------------ part 3
def part3(recs: list[Any], runs: list[tuple[int, Any, Any]] | None) -> list[dict[str, Any]]:
    print("\n== Sensitivity: one parameter at a time around the defaults")
    rows, out = [], []
    for name, kw in SWEEP:
        evs = dancer_scores(recs, **kw)
        s = dancer_summary(evs)
        entry: dict[str, Any] = {
            "setting": name,
            "dancer_f1_50": s["scores"][0.05]["f1"],
            "dancer_f1_100": s["scores"][0.1]["f1"],
            "dancer_spurious": s["spurious"],
            "dancer_coverage_time": s["coverage_time"],
            "dancer_nods_kept": s.get("Head_kept", float("nan")),
        }
        row: list[Any] = [
            name,
            f(entry["dancer_f1_50"]),
            f(entry["dancer_f1_100"]),
            s["spurious"],
            f(s["coverage_time"]),
            f(entry["dancer_nods_kept"], 2),
        ]
        if runs is not None:
            found = [t for t, _ in real_found(runs, **kw)]
            p = pooled(score_runs(runs, found))
            entry.update(
                real_union_100=p["union"][0.1]["f1"],
                real_union_200=p["union"][0.2]["f1"],
                real_finest_200=p["finest"][0.2]["f1"],
                real_found=p["union"][0.2]["n_found"],
            )
            row += [
                f(entry["real_union_100"]),
                f(entry["real_union_200"]),
                f(entry["real_finest_200"]),
                entry["real_found"],
            ]
        rows.append(row)
        out.append(entry)
    header = ["setting", "dancer F1@50", "dancer F1@100", "spurious", "cov time", "nods kept"]
    if runs is not None:
        header += ["vMCI union@100", "vMCI union@200", "vMCI finest@200", "found"]
    print(table(rows, header))
    print(
        "(dancer: the main set of part 1, rule paper unless stated; vMCI: kept RHand bells, "
        "F1 pooled over runs)"
    )
    return out


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


# ------------------------------------------------------------------------------ protocol
#: Candidate methods the protocol chooses among (segment() keywords).
CANDIDATES: dict[str, dict[str, Any]] = {
    "paper": {"extrema": "paper", "rule": "paper"},
    # pause_noise 0: every brief stop collapsed, as these were measured before it
    "crossing": {"extrema": {"placement": "crossing", "pause_noise": 0.0}},
    "floor": {"extrema": {"placement": "floor", "pause_noise": 0.0}},
    # the defaults (min_pause 0.2 s; knee_level 2: see "onset, knee 0"; pause_noise 4.75:
    # a brief stop is collapsed only where its mean speed is above 4.75 times the speed
    # the joint's own position noise gives at rest, kinelab.speed.rest_noise). On TRAIN
    # still+dense seeds 0-3 the true >= 0.1 s rests average 1.0-4.7 times it, the
    # labelled reaches' brief stops 4.9-45 times
    "onset": {"extrema": {"placement": "onset"}},
    # onset, then a still stop's boundary whose flank is still moving there (its speed
    # above 3 x the stop's median and 1 % of the flank's rise over the floor) at the floor
    # (kinelab.extrema rule 6; the lognormal tails of benchmarks/foreign.py)
    "settle": {"extrema": {"placement": "settle"}},
    # without rule 7 of find_extrema (knee_level 2, the default since issue 10's placement
    # work: a creeping stop's boundaries at the knee where the flank meets twice the stop's
    # own median speed, when that is >= knee_tail 0.15 s from the onset)
    "onset, knee 0": {"extrema": {"placement": "onset", "knee_level": 0.0}},
    # rule 7's shape test (knee_shape; 0, off, is the default): a creeping stop's boundary
    # also goes to the knee when its flank takes >= knee_shape times as long from 50 % to
    # 20 % of its rise as from the peak to 50 % (minimum-jerk 0.374, constant braking 0.6):
    # the midpoint 0.5, 0.55 and the constant-braking ratio
    "onset, knee_shape 0.5": {"extrema": {"placement": "onset", "knee_shape": 0.5}},
    "onset, knee_shape 0.55": {"extrema": {"placement": "onset", "knee_shape": 0.55}},
    "onset, knee_shape 0.6": {"extrema": {"placement": "onset", "knee_shape": 0.6}},
    # the two placement rules of issue 10's held-out error analysis (both on by default):
    # knees_first (rule 7 before the brief-stop rule: a creeping stop measured between its
    # knees) and moving_edges (a run that starts or ends with the joint moving bounds its
    # bell at the edge); off, each and both (both off: the default before them)
    "onset, knees_first off": {"extrema": {"placement": "onset", "knees_first": False}},
    "onset, moving_edges off": {"extrema": {"placement": "onset", "moving_edges": False}},
    "onset, knees_first + moving_edges off": {
        "extrema": {"placement": "onset", "knees_first": False, "moving_edges": False}
    },
    # longer brief stops with the pause_noise test on (0.25/0.3 s above: with it off)
    "onset, min_pause 0.25": {"extrema": {"placement": "onset", "min_pause": 0.25}},
    "onset, min_pause 0.3": {"extrema": {"placement": "onset", "min_pause": 0.3}},
    # and crossed with the shape test of rule 7
    "onset, min_pause 0.25, knee_shape 0.5": {
        "extrema": {"placement": "onset", "min_pause": 0.25, "knee_shape": 0.5}
    },
    "onset, min_pause 0.25, knee_shape 0.55": {
        "extrema": {"placement": "onset", "min_pause": 0.25, "knee_shape": 0.55}
    },
    "onset, min_pause 0.3, knee_shape 0.5": {
        "extrema": {"placement": "onset", "min_pause": 0.3, "knee_shape": 0.5}
    },
    "onset, min_pause 0.3, knee_shape 0.55": {
        "extrema": {"placement": "onset", "min_pause": 0.3, "knee_shape": 0.55}
    },
    "onset, pause_noise 0": {
        "extrema": {"placement": "onset", "pause_noise": 0.0}
    },  # every brief stop collapsed
    "onset, pause_noise 3": {
        "extrema": {"placement": "onset", "pause_noise": 3.0}
    },  # 3 x: bounds noise alone
    "onset, pause 0.1": {"extrema": {"placement": "onset", "min_pause": 0.1, "pause_noise": 0.0}},
    "onset, pause 0.15": {"extrema": {"placement": "onset", "min_pause": 0.15, "pause_noise": 0.0}},
    "onset, pause 0.25": {"extrema": {"placement": "onset", "min_pause": 0.25, "pause_noise": 0.0}},
    "onset, pause 0.3": {"extrema": {"placement": "onset", "min_pause": 0.3, "pause_noise": 0.0}},
    # the lineage rule's plain comparison
    "onset, distal_margin 0": {
        "distal_margin": 0.0,
        "extrema": {"placement": "onset", "pause_noise": 0.0},
    },
}
#: The candidate that is kinelab's default (named after its placement).
DEFAULT = DEFAULTS.placement
#: Synthetic families and seeds the defaults may be chosen on ...
TRAIN = (("still", "dense"), range(0, 4))
#: ... and those they are scored on (never used to choose; seeds disjoint from TRAIN's).
#: Seeds 100-103 were reported from 2026-12-16 on (and looked at when the lineage rule's
#: distal_margin was added); seeds 300-303 were first run on 2026-12-22, after it was fixed.
HELD_OUT = (
    ("still", "dense", "creep", "small", "large", "noisy"),
    (*range(100, 104), *range(300, 304)),
)
#: The independent generator's families and seeds in the gate too (benchmarks/foreign.py;
#: since 2026-12-22, after placement="settle" was written looking at them); its seeds 100
#: and up are held out (benchmarks/bench_foreign.py --first-seed 100).
FOREIGN_TRAIN = (FOREIGN_FAMILIES, range(0, 4))
PROTOCOL_TOLS = (0.05, 0.1, 0.2)
#: The synthetic gate on TRAIN: median timing error within this many frames, worst F1 at
#: +-100 ms within this much of the best candidate's, worst F1 at +-50 ms at least this.
GATE_BIAS_FRAMES = 1.0
GATE_F1_100_SLACK = 0.005
GATE_F1_50 = 0.85
#: Real scores closer than this (F1 at +-200 and at +-100 ms) are a tie, broken by the
#: candidates' worst F1 at +-50 ms on the TRAIN synthetic families (never the held-out).
REAL_TIE = 0.002


def load_all_runs(data: Path) -> list[tuple[str, int, Any, Any]] | None:
    """(subject, run, positions, labels) of every labelled vMCI run present."""
    from kinelab import KinelabWarning, load
    from kinelab.evaluation import read_labelled_segments

    folder = data / VMCI_DIR
    if not folder.is_dir():
        return None
    out = []
    for path in sorted(folder.glob("subject*_run*.tsv")):
        subject, run = path.stem.split("_run")
        labels = folder / f"{path.stem}_manually_segmented.json"
        if not labels.exists():
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KinelabWarning)
            ds = load(path)
        out.append((subject, int(run), ds, read_labelled_segments(labels)))
    return out or None


def real_scores(runs: list[tuple[str, int, Any, Any]], found: list[Any]) -> dict[str, float]:
    """Pooled F1 at each tolerance, IoU coverage, timing bias (finest labels, kept RHand)."""
    from kinelab.evaluation import (
        interval_iou,
        labelled_boundaries,
        pooled_scores,
        signed_errors,
    )
    from kinelab.synthetic.reaches import score_boundaries

    per: dict[float, list[dict[str, float]]] = {t: [] for t in PROTOCOL_TOLS}
    ious, errors = [], []
    for (_, _, ds, labels), (times, intervals) in zip(runs, found, strict=True):
        ff, rate = int(ds.attrs["first_frame"]), float(ds.attrs["rate"])
        ref = labelled_boundaries(labels, first_frame=ff, rate=rate, level="finest")
        for t in PROTOCOL_TOLS:
            per[t].append(score_boundaries(times, ref, t))
        errors.append(signed_errors(times, ref, 0.2))
        moving = labels[labels["label"].astype(str) != "idle"]
        truth = np.column_stack(
            [(moving["start_frame"] - ff) / rate, (moving["end_frame"] - ff) / rate]
        )
        if intervals is not None:
            ious.append(interval_iou(intervals, truth))
    out = {f"f1@{round(1000 * t)}": pooled_scores(per[t])["f1"] for t in PROTOCOL_TOLS}
    err = np.concatenate(errors) if errors else np.zeros(0)
    out["iou"] = float(np.mean(ious)) if ious else float("nan")
    out["bias_ms"] = 1000 * float(np.median(err)) if err.size else float("nan")
    return out


def real_found_all(runs: list[tuple[str, int, Any, Any]], kw: dict[str, Any]) -> list[Any]:
    from kinelab import KinelabWarning, segment
    from kinelab.evaluation import segment_boundaries

    out = []
    for _, _, ds, _ in runs:
        with warnings.catch_warnings():  # the box markers are left out: said once per run
            warnings.simplefilter("ignore", KinelabWarning)
            seg = segment(ds, **kw)
        kept = seg.segments
        hand = kept[kept["joint"] == "RHand"]
        out.append(
            (
                segment_boundaries(seg.bells, joints=["RHand"]),
                hand[["start", "end"]].to_numpy(float),
            )
        )
    return out


def minima_all(runs: list[tuple[str, int, Any, Any]]) -> list[Any]:
    from kinelab import joint_centres, speed
    from kinelab.evaluation import speed_minima

    out = []
    for _, _, ds, _ in runs:
        v = speed(joint_centres(ds, model="vmci-arm")).sel(marker="RHand")
        times = speed_minima(v)
        t = v["time"].values
        edges = np.r_[t[0], times, t[-1]]
        out.append((edges, np.column_stack([edges[:-1], edges[1:]])))
    return out


def real_protocol(
    runs: list[tuple[str, int, Any, Any]],
    eligible: list[str],
    train_f1_50: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Leave-one-subject-out and leave-one-run-out on the labelled reaches.

    Only candidates that passed the synthetic gate (``eligible``) can be chosen; every
    candidate is scored and shown. The best pooled F1 at +-200 ms, then at +-100 ms, is
    chosen; candidates within ``REAL_TIE`` of it on both tie, and the tie goes to the best
    worst F1 at +-50 ms on the TRAIN families (``train_f1_50``), then to the default.
    """
    train_f1_50 = train_f1_50 or {}
    subjects = sorted({s for s, *_ in runs})
    found = {name: real_found_all(runs, kw) for name, kw in CANDIDATES.items()}
    names = list(CANDIDATES)
    found["speed minima"] = minima_all(runs)

    def pick(idx: list[int], name: str) -> Any:
        return [runs[i] for i in idx], [found[name][i] for i in idx]

    def choose(idx: list[int]) -> str:
        sc = {n: real_scores(*pick(idx, n)) for n in eligible}
        top = max(eligible, key=lambda n: (sc[n]["f1@200"], sc[n]["f1@100"], n == DEFAULT))
        tied = [
            n
            for n in eligible
            if abs(sc[n]["f1@200"] - sc[top]["f1@200"]) < REAL_TIE
            and abs(sc[n]["f1@100"] - sc[top]["f1@100"]) < REAL_TIE
        ]
        return max(tied, key=lambda n: (train_f1_50.get(n, -1.0), n == DEFAULT, n == top))

    print(f"\n== Real labelled reaches: {len(runs)} runs, subjects {', '.join(subjects)}")
    print("eligible (passed the synthetic gate): " + ", ".join(eligible))
    rows, report = [], {"loso": {}, "per_subject": {}, "eligible": eligible}
    for held in subjects:
        train = [i for i, r in enumerate(runs) if r[0] != held]
        test = [i for i, r in enumerate(runs) if r[0] == held]
        chosen = choose(train)
        test_scores = {n: real_scores(*pick(test, n)) for n in (*names, "speed minima")}
        report["loso"][held] = {"chosen": chosen, "scores": test_scores[chosen]}
        report["per_subject"][held] = test_scores
        for n in (*names, "speed minima"):
            sc = test_scores[n]
            tag = "chosen on the others -> " if n == chosen else ""
            rows.append(
                [
                    held,
                    tag + n + (" (default)" if n == DEFAULT else ""),
                    f(sc["f1@50"]),
                    f(sc["f1@100"]),
                    f(sc["f1@200"]),
                    f(sc["iou"]),
                    f"{sc['bias_ms']:+.0f}",
                ]
            )
    header = ["held-out subject", "method", "F1@50", "F1@100", "F1@200", "IoU", "bias ms"]
    print(table(rows, header))
    every = list(range(len(runs)))
    report["chosen_on_all"] = choose(every)
    print(
        f"chosen on every labelled run (in-sample for both subjects): {report['chosen_on_all']}"
        f" (the default: {DEFAULT})"
    )
    # leave one run out: choose on the other runs, score the run
    chosen_found, counts = [], {}
    for i in range(len(runs)):
        best = choose([k for k in every if k != i])
        counts[best] = counts.get(best, 0) + 1
        chosen_found.append(found[best][i])
    loro = real_scores(runs, chosen_found)
    report["loro"] = {"scores": loro, "chosen": counts}
    print(
        f"leave-one-run-out (choice per run on the other {len(runs) - 1}; chosen: "
        f"{json.dumps(counts)}): F1@50 {f(loro['f1@50'])} F1@100 {f(loro['f1@100'])} "
        f"F1@200 {f(loro['f1@200'])} IoU {f(loro['iou'])} bias {loro['bias_ms']:+.0f} ms"
    )
    print(
        "Scores: kept RHand bell boundaries vs the finest labels (parts replace their "
        "parents), TP/FP/FN pooled\n  over runs; IoU: kept RHand bells vs labelled "
        "non-idle segments (mean over runs); bias: median\n  found - label of matches at "
        "+-200 ms. Speed minima: every local minimum of the 6 Hz hand speed\n  plus the "
        "recording ends, consecutive minima as segments."
    )
    return report


def family_scores(families: tuple[str, ...], seeds: Any, kw: dict[str, Any], duration: float):
    from kinelab import segment
    from kinelab.evaluation import evaluate_family
    from kinelab.synthetic.families import random_recording

    out = []
    for fam in families:
        for seed in seeds:
            rec = random_recording(fam, seed, duration=duration)
            e = evaluate_family(rec, segment(rec.positions, **kw))
            e.update(family=fam, seed=seed, rate=rec.params["rate"], noise=rec.params["noise"])
            out.append(e)
    return out


def foreign_scores(families: tuple[str, ...], seeds: Any, kw: dict[str, Any], duration: float):
    """:func:`family_scores` on :mod:`benchmarks.foreign`'s independent generator."""
    from benchmarks.foreign import foreign_recording
    from kinelab import segment
    from kinelab.evaluation import evaluate_family

    out = []
    for fam in families:
        for seed in seeds:
            rec = foreign_recording(fam, seed, duration=duration)
            with warnings.catch_warnings():  # (its inferred bodies say so once each)
                warnings.simplefilter("ignore")
                e = evaluate_family(rec, segment(rec.positions, **kw))
            e.update(family=fam, seed=seed, rate=rec.params["rate"])
            out.append(e)
    return out


def synthetic_protocol(duration: float) -> dict[str, Any]:
    """Choose on TRAIN families/seeds; report on HELD_OUT."""
    fams, seeds = TRAIN
    print(
        f"\n== Synthetic families: choose on {'+'.join(fams)} seeds "
        f"{seeds.start}-{seeds.stop - 1}; report on {'+'.join(HELD_OUT[0])} seeds "
        f"{', '.join(map(str, HELD_OUT[1]))} ({duration:g} s each)"
    )
    train = {n: family_scores(fams, seeds, kw, duration) for n, kw in CANDIDATES.items()}
    ffams, fseeds = FOREIGN_TRAIN
    print(
        f"   and on benchmarks/foreign.py's {'+'.join(ffams)} seeds "
        f"{fseeds.start}-{fseeds.stop - 1} (its seeds 100+ held out: bench_foreign.py)"
    )

    def worst(evs: list[dict[str, Any]], key: str) -> float:
        return float(np.nanmin([e[key] for e in evs]))

    def bias_frames(evs: list[dict[str, Any]]) -> float:
        b = [e[k] * e["rate"] for e in evs for k in ("bias_start", "bias_end")]
        return float(np.nanmax(np.abs([np.nanmedian(b[0::2]), np.nanmedian(b[1::2])])))

    # The gate (issue 10's synthetic targets, on the training recordings only): median
    # start and end errors within one frame, worst F1 at +-100 ms within 0.005 of the best
    # candidate's, worst F1 at +-50 ms >= 0.85. Then, among those, on the foreign training
    # recordings: worst F1 at +-100 ms within 0.005 of the best of them there. Not their
    # absolute targets, which no candidate meets there (the 1/f noise and tremor of the
    # "noisy" family), nor the best of every candidate (the floor's, which fails the bias
    # on kinelab's families): a bar no candidate passes would empty the gate. The real
    # labelled reaches then choose among the candidates that pass (real_protocol);
    # without them, the best worst F1 at +-100 ms.
    best100 = max(worst(train[n], "f1@100") for n in CANDIDATES)
    passed = [
        n
        for n in CANDIDATES
        if bias_frames(train[n]) <= GATE_BIAS_FRAMES
        and worst(train[n], "f1@100") >= best100 - GATE_F1_100_SLACK
        and worst(train[n], "f1@50") >= GATE_F1_50
    ]
    # (the foreign recordings only for those: the others cannot pass)
    foreign = {n: foreign_scores(ffams, fseeds, CANDIDATES[n], duration) for n in passed}
    best_foreign = max((worst(foreign[n], "f1@100") for n in passed), default=np.nan)
    eligible = [
        n for n in passed if worst(foreign[n], "f1@100") >= best_foreign - GATE_F1_100_SLACK
    ] or list(CANDIDATES)
    chosen = max(eligible, key=lambda n: (worst(train[n], "f1@100"), n == DEFAULT))
    print(
        "training (worst F1@100, worst F1@50, |median bias| in frames; of those passing on "
        "kinelab's families, the same on the foreign ones): "
        + ", ".join(
            f"{n} {f(worst(train[n], 'f1@100'))}, {f(worst(train[n], 'f1@50'))}, "
            f"{bias_frames(train[n]):.1f}"
            + (
                f"; {f(worst(foreign[n], 'f1@100'))}, {f(worst(foreign[n], 'f1@50'))}, "
                f"{bias_frames(foreign[n]):.1f}"
                if n in foreign
                else ""
            )
            for n in CANDIDATES
        )
        + f"\n-> passed on kinelab's families: {', '.join(passed)}"
        + f"\n-> passed the gate: {', '.join(eligible)}; best on synthetic alone: {chosen}"
    )
    report: dict[str, Any] = {
        "chosen": chosen,
        "passed_kinelab_families": passed,
        "eligible": eligible,
        "train_f1_50": {n: worst(train[n], "f1@50") for n in CANDIDATES},
        "foreign_train": {
            n: {k: worst(foreign[n], k) for k in ("f1@50", "f1@100")} for n in foreign
        },
        "held_out": {},
    }
    rows = []
    for n, kw in CANDIDATES.items():
        evs = family_scores(*HELD_OUT, kw, duration)
        report["held_out"][n] = evs
        for fam in (*HELD_OUT[0], "all"):
            sub = [e for e in evs if fam in ("all", e["family"])]

            def col(key: str, sub: list[dict[str, Any]] = sub) -> np.ndarray:
                return np.array([e[key] for e in sub], dtype=float)

            bs, be = col("bias_start"), col("bias_end")
            pooled_false = float(
                np.sum(col("false_per_min") * col("minutes")) / col("minutes").sum()
            )
            n_dis = col("n_distractors")
            has = n_dis > 0
            pooled_kept = (
                float(np.sum(col("distractors_kept")[has] * n_dis[has]) / n_dis[has].sum())
                if has.any()
                else float("nan")
            )
            rows.append(
                [
                    n + (" (default)" if n == DEFAULT else ""),
                    fam,
                    f"{f(np.median(col('f1@50')))} / {f(col('f1@50').min())}",
                    f"{f(np.median(col('f1@100')))} / {f(col('f1@100').min())}",
                    f"{1000 * np.nanmedian(bs):+.0f} / {1000 * np.nanmedian(be):+.0f}",
                    f"{np.median(col('false_per_min')):.1f} / {col('false_per_min').max():.1f}"
                    f" / {pooled_false:.2f}",
                    f"{f(np.nanmedian(col('distractors_kept')), 2)} / "
                    f"{f(np.nanmin(col('distractors_kept')), 2)} / {f(pooled_kept, 3)}",
                ]
            )
    print(
        table(
            rows,
            [
                "method",
                "family",
                "F1@50 med/worst",
                "F1@100 med/worst",
                "bias start/end ms",
                "false/min med/worst/pooled",
                "distractors kept med/worst/pooled",
            ],
        )
    )
    print(
        "Held-out recordings: rate 50-240 Hz, mm or m, noise 0-1 mm (noisy: 1-2 mm), 0-20 "
        "gaps/min, head nods\n  and left-hand reaches, half with a subject prefix "
        "(kinelab.synthetic.families). F1: kept RHand/RWrist\n  bell starts vs true "
        "starts + ends vs true ends; bias: median signed error of starts after / ends\n  "
        "before a still pause; false/min: kept bells on joints that never move on their "
        "own, per minute;\n  pooled: over all the recordings' minutes / distractor "
        "movements."
    )
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="dancer recordings (default 5)")
    parser.add_argument("--duration", type=float, default=40.0, help="synthetic length, s")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sensitivity part")
    parser.add_argument(
        "--legacy", action="store_true", help="also run the old in-sample parts 1-3"
    )
    parser.add_argument(
        "--data",
        type=Path,
        default=ROOT.parent / "shared" / "data",
        help="folder holding vMCI_segmentation/ (default ../shared/data)",
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    report: dict[str, Any] = {"args": {k: str(v) for k, v in vars(args).items()}}
    report["synthetic"] = synthetic_protocol(args.duration)
    runs_all = load_all_runs(args.data)
    if runs_all is None:
        print(f"\n== Real labelled reaches: SKIPPED -- {args.data / VMCI_DIR} not found")
    else:
        report["real"] = real_protocol(
            runs_all, report["synthetic"]["eligible"], report["synthetic"]["train_f1_50"]
        )
    if not args.legacy:
        elapsed = time.perf_counter() - start
        print(f"\n(done in {elapsed:.0f} s)")
        RESULTS.mkdir(parents=True, exist_ok=True)
        (RESULTS / "bench_accuracy.json").write_text(json.dumps(_jsonable(report), indent=1))
        return 0

    report["dancer"] = part1(args.seeds, args.duration, ("head_nod",))
    report["dancer_left_reach"] = part1(args.seeds, args.duration, ("head_nod", "left_reach"))

    runs = load_runs(args.data)
    if runs is None:
        print(
            f"\n== Hand-labelled pick-and-place: SKIPPED -- {args.data / VMCI_DIR} "
            "(subject1_run1..9.tsv) not found; pass --data to point at the shared data folder."
        )
    else:
        report["vmci"] = part2(runs)["pooled"]

    if not args.no_sweep:
        recs = dancers(args.seeds, args.duration, ("head_nod",))
        report["sensitivity"] = part3(recs, runs)

    elapsed = time.perf_counter() - start
    print(f"\n(done in {elapsed:.0f} s)")
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_accuracy.json").write_text(json.dumps(_jsonable(report), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

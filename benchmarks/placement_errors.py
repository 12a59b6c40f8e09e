"""Where kinelab's hand boundaries miss the labelled ones: an error analysis (issue 10).

Usage::

    python benchmarks/placement_errors.py [--subject subject1] [--data ../shared/data]
                                          [--extrema '{"placement": "crossing"}'] [--detail]

For every labelled boundary (finest level) of the chosen subject's runs that no kept RHand
bell boundary matches, and every kept boundary that matches no label (one-to-one greedy
matching, as :func:`kinelab.synthetic.reaches.score_boundaries`), at +-200 and +-100 ms, the
speed profile there is classified:

- **late/early** (a misplacement): the nearest boundary of the other side lies within 0.6 s,
  so the two are the same event placed too far; its signed offset (found - label) is given,
  with the label's context: *pause* (the label is the end or start of a labelled ``idle``
  segment or lies in a stop of speed below the rest speed), *dip* (a local speed minimum
  between two movements with no rest), or *flank*;
- **missed** (no boundary within 0.6 s): a shallow dip merged away (the dip's depth relative
  to its lower neighbouring peak), or a stop collapsed to one boundary;
- **extra** (a found boundary with no label within 0.6 s): a split reach (a dip inside a
  labelled segment, its relative depth) or a boundary inside a labelled ``idle`` segment.

Also, for each pause (a labelled ``idle`` segment), the *creep* speed: the median hand speed
inside it, and the speed at its labelled ends relative to the neighbouring peak.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import ROOT  # noqa: E402

NEAR = 0.6  # s: a boundary this close on the other side is the same event, misplaced


def match(found: np.ndarray, truth: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Greedy one-to-one matching (as score_boundaries); masks of matched found / truth."""
    f_ok = np.zeros(found.size, bool)
    t_ok = np.zeros(truth.size, bool)
    i = j = 0
    fo, to = np.argsort(found), np.argsort(truth)
    while i < found.size and j < truth.size:
        a, b = found[fo[i]], truth[to[j]]
        if abs(a - b) <= tol + 1e-9:
            f_ok[fo[i]] = t_ok[to[j]] = True
            i += 1
            j += 1
        elif a < b:
            i += 1
        else:
            j += 1
    return f_ok, t_ok


def _count(items: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in items:
        out[x] = out.get(x, 0) + 1
    return out


def context(t: float, speed: np.ndarray, times: np.ndarray, idle: np.ndarray) -> dict[str, Any]:
    """The speed profile around a time: speed there, relative to the nearest peaks, pause."""
    i = int(np.clip(np.searchsorted(times, t), 0, times.size - 1))
    w = int(round(1.0 / (times[1] - times[0])))
    left = speed[max(0, i - w) : i + 1]
    right = speed[i : i + w + 1]
    peak = min(np.nanmax(left), np.nanmax(right))
    lo = max(0, i - w // 4)
    local_min = lo + int(np.nanargmin(speed[lo : i + w // 4 + 1]))
    in_idle = bool(np.any((idle[:, 0] - 0.02 <= t) & (t <= idle[:, 1] + 0.02)))
    return {
        "speed": float(speed[i]),
        "rel": float(speed[i] / peak) if peak > 0 else float("nan"),
        "dip_depth": float(1 - speed[local_min] / peak) if peak > 0 else float("nan"),
        "to_min_s": float(times[local_min] - t),
        "idle": in_idle,
    }


def analyse(subject: str, data: Path, extrema: dict[str, Any], detail: bool) -> dict[str, Any]:
    from kinelab import KinelabWarning, load, segment
    from kinelab.evaluation import labelled_boundaries, read_labelled_segments, segment_boundaries

    folder = data / "vMCI_segmentation"
    paths = sorted(folder.glob(f"{subject}_run*.tsv"), key=lambda p: int(p.stem.split("run")[1]))
    rows: dict[float, list[dict[str, Any]]] = {0.2: [], 0.1: []}
    creep = []
    totals = {0.2: [0, 0, 0], 0.1: [0, 0, 0]}
    for path in paths:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KinelabWarning)
            ds = load(path)
            seg = segment(ds, extrema=extrema) if extrema else segment(ds)
        labels = read_labelled_segments(folder / f"{path.stem}_manually_segmented.json")
        ff, rate = int(ds.attrs["first_frame"]), float(ds.attrs["rate"])
        ref = labelled_boundaries(labels, first_frame=ff, rate=rate, level="finest")
        found = segment_boundaries(seg.bells, joints=["RHand"])
        ex = seg.extrema[seg.extrema["joint"] == "RHand"]
        roles = {}
        for tt, kk in zip(ex["time"].to_numpy(float), ex["kind"].astype(str), strict=True):
            roles.setdefault(round(tt, 6), set()).add(kk)

        def role(x: float, roles: dict = roles) -> str:
            k = roles.get(round(x, 6), set())
            if {"rest-start", "rest-end"} <= k:
                return "collapsed stop"
            for name, label in (("rest-start", "arrival"), ("rest-end", "departure")):
                if name in k:
                    return label
            return "dip" if "min" in k else ("edge" if "edge" in k else "?")

        v = seg.speed.sel(marker="RHand").values
        t = seg.speed["time"].values
        idle_rows = labels[labels["label"].astype(str) == "idle"]
        idle = np.column_stack(
            [(idle_rows["start_frame"] - ff) / rate, (idle_rows["end_frame"] - ff) / rate]
        ).reshape(-1, 2)
        for a, b in idle:
            inside = v[(t >= a) & (t <= b)]
            if inside.size:
                creep.append(float(np.nanmedian(inside)))
        for tol in (0.2, 0.1):
            f_ok, t_ok = match(found, ref, tol)
            totals[tol][0] += int(f_ok.sum())
            totals[tol][1] += int((~f_ok).sum())
            totals[tol][2] += int((~t_ok).sum())
            for x in ref[~t_ok]:
                others = found[~f_ok]
                d = others - x
                near = d[np.abs(d) <= NEAR]
                off = float(near[np.argmin(np.abs(near))]) if near.size else float("nan")
                c = context(x, v, t, idle)
                kind = "misplaced" if np.isfinite(off) else "missed"
                # the found boundary it is (misplaced) or the nearest one (missed): its role
                ref_t = x + off if np.isfinite(off) else found[np.argmin(np.abs(found - x))]
                r = role(float(ref_t))
                into = (r == "arrival" and off > 0) or (r == "departure" and off < 0)
                rows[tol].append(
                    {
                        "run": path.stem,
                        "t": float(x),
                        "side": "label",
                        "kind": kind,
                        "offset": off,
                        "role": r,
                        "into_stop": bool(into),
                        **c,
                    }
                )
            for x in found[~f_ok]:
                d = ref[~t_ok] - x
                c = context(x, v, t, idle)
                if np.any(np.abs(d) <= NEAR):
                    continue  # counted with its label
                rows[tol].append(
                    {
                        "run": path.stem,
                        "t": float(x),
                        "side": "found",
                        "kind": "extra",
                        "offset": float("nan"),
                        "role": role(float(x)),
                        "into_stop": False,
                        **c,
                    }
                )
    report: dict[str, Any] = {
        "creep_median_mm_s": 1000 * float(np.median(creep)),
        "creep_q": [1000 * float(q) for q in np.percentile(creep, [10, 90])],
    }
    for tol in (0.2, 0.1):
        tp, fp, fn = totals[tol]
        r = rows[tol]
        mis = [x for x in r if x["kind"] == "misplaced"]
        offs = np.array([x["offset"] for x in mis])
        summary = {
            "tp": tp,
            "fp": fp,
            "fn": fn,
            "f1": 2 * tp / (2 * tp + fp + fn),
            "misplaced": len(mis),
            "misplaced_late": int(np.sum(offs > 0)),
            "misplaced_early": int(np.sum(offs < 0)),
            "misplaced_at_idle": int(sum(x["idle"] for x in mis)),
            "misplaced_into_stop": int(sum(x["into_stop"] for x in mis)),
            "misplaced_by_role": _count(x["role"] for x in mis),
            "missed_by_nearest_role": _count(x["role"] for x in r if x["kind"] == "missed"),
            "extra_by_role": _count(x["role"] for x in r if x["kind"] == "extra"),
            "offset_median_ms": 1000 * float(np.median(offs)) if offs.size else float("nan"),
            "missed": sum(x["kind"] == "missed" for x in r),
            "missed_at_idle": sum(x["kind"] == "missed" and x["idle"] for x in r),
            "missed_dip_depth_median": float(
                np.median([x["dip_depth"] for x in r if x["kind"] == "missed"] or [np.nan])
            ),
            "extra": sum(x["kind"] == "extra" for x in r),
            "extra_in_idle": sum(x["kind"] == "extra" and x["idle"] for x in r),
            "extra_dip_depth_median": float(
                np.median([x["dip_depth"] for x in r if x["kind"] == "extra"] or [np.nan])
            ),
        }

        # the F1 each error type costs: fixing all misplacements turns 2 errors into a TP
        def f1_with(tp2: int, fp2: int, fn2: int) -> float:
            return 2 * tp2 / (2 * tp2 + fp2 + fn2)

        m, k_missed, k_extra = len(mis), summary["missed"], summary["extra"]
        summary["f1_if_misplaced_fixed"] = f1_with(tp + m, fp - m, fn - m)
        summary["f1_if_missed_fixed"] = f1_with(tp + k_missed, fp, fn - k_missed)
        summary["f1_if_extra_removed"] = f1_with(tp, fp - k_extra, fn)
        report[f"tol_{round(1000 * tol)}"] = summary
        if detail:
            report[f"rows_{round(1000 * tol)}"] = r
    return report


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--subject", default="subject1")
    p.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    p.add_argument("--extrema", default="", help="extrema settings, JSON (default: defaults)")
    p.add_argument("--detail", action="store_true", help="every error, one per line")
    a = p.parse_args(argv)
    rep = analyse(a.subject, a.data, json.loads(a.extrema) if a.extrema else {}, a.detail)
    rows = {k: rep.pop(k) for k in list(rep) if k.startswith("rows_")}
    print(json.dumps(rep, indent=1))
    for k, r in rows.items():
        print(f"\n{k}:")
        for x in r:
            print(
                f"  {x['run']:>14} {x['t']:7.2f}s {x['kind']:9} off {1000 * x['offset']:+5.0f} ms"
                f"  v {1000 * x['speed']:5.0f} mm/s rel {x['rel']:.2f} dip {x['dip_depth']:.2f}"
                f" ->min {1000 * x['to_min_s']:+5.0f} ms idle {x['idle']} {x['role']}"
                f"{' into stop' if x['into_stop'] else ''}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

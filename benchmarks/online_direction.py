"""Where the landing point predicted at a peak lies: along the onset direction or the heading.

``python benchmarks/online_direction.py [--data ../shared/data]`` (about a minute). The
median end-point error at the peak event (over the amplitude) of the online segmenter's
``direction="onset"`` and ``direction="heading"`` with heading windows of 17-117 ms, on
synthetic reaches (separate straight minimum-jerk reaches, seeds 100-105 as in
``bench_online.py``; separate reaches along circular arcs, seeds 0-5; overlapping
submovements, ``kinelab.synthetic.overlapping_reaches`` seeds 0-9, against the submovement
holding the peak; the synthetic dancer's right-hand reaches, seeds 0-3) and on the labelled
vMCI reaches (``score_labelled``). The design rule: a window is admissible when it ties with
``"onset"`` on the straight reaches and the dancer (median within 0.3 percentage points);
among ``"onset"`` and the admissible windows, the one chosen on one subject is scored on
the other (leave one subject out, both ways).
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import Any

import numpy as np

import kinelab.online as online
from benchmarks.online_eval import (
    arc_reaches,
    of,
    run_online,
    score_labelled,
    score_reaches,
    separate_reaches,
    vmci_runs,
)
from kinelab.synthetic.dancer import synthetic_dancer
from kinelab.synthetic.overlapping import overlapping_reaches

ROOT = Path(__file__).resolve().parents[1]
WINDOWS = (0.017, 0.033, 0.05, 0.083, 0.117)


def _nearest_peak_errors(peaks: list, starts: Any, ends: Any, p: np.ndarray, t: np.ndarray) -> list:
    """Per true movement, the peak event inside it closest to its middle: error / amplitude."""
    out = []
    for a, b in zip(starts, ends, strict=True):
        inside = [e for e in peaks if a <= e["time"] <= b]
        if not inside:
            continue
        e = min(inside, key=lambda e: abs(e["time"] - 0.5 * (a + b)))
        ia, ib = np.searchsorted(t, a), min(int(np.searchsorted(t, b)), len(t) - 1)
        amp = float(np.linalg.norm(p[ib] - p[ia]))
        if amp >= 0.02:
            out.append(float(np.linalg.norm(np.asarray(e["predicted_position"]) - p[ib])) / amp)
    return out


def variants() -> dict[str, tuple[str, float]]:
    out = {"onset": ("onset", online._HEADING)}
    out.update({f"heading {1000 * w:.0f} ms": ("heading", w) for w in WINDOWS})
    return out


def errors(data: Path) -> dict[str, dict[str, list]]:
    """{group: {variant: [error / amplitude, ...]}}."""
    keep = online._HEADING
    res: dict[str, dict[str, list]] = {}
    cases = []
    for seed in range(100, 106):
        cases.append(("straight", separate_reaches(seed), "separate"))
    for seed in range(6):
        cases.append(("arc", arc_reaches(seed, n=10), "arc"))
    for seed in range(10):
        cases.append(("overlapping", overlapping_reaches(seed=seed, overlap=(0.2, 0.9)), "ovl"))
    for seed in range(4):
        cases.append(("dancer", synthetic_dancer(duration=30.0, seed=seed), "dancer"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, ds, labels in vmci_runs(data / "vMCI_segmentation"):
            cases.append((name.split("_")[0], (ds, labels), "vmci"))
    try:
        for group, case, kind in cases:
            for vname, (direction, window) in variants().items():
                online._HEADING = window
                acc = res.setdefault(group, {}).setdefault(vname, [])
                if kind == "separate":
                    ds, reaches = case
                    ev = run_online(ds, chunk=50, direction=direction)
                    acc += score_reaches(ev, reaches)["point_errors"]
                elif kind == "arc":
                    ds, truth = case
                    peaks = of(run_online(ds, chunk=50, direction=direction), "peak", "RHand")
                    p, t = ds["position"].values[:, 0], ds["time"].values
                    acc += _nearest_peak_errors(
                        peaks, [r[0] for r in truth], [r[1] for r in truth], p, t
                    )
                elif kind in ("ovl", "dancer"):
                    if kind == "ovl":
                        ds, truth = case.positions, case.truth
                        p = case.clean["position"].values[:, 0] * 1e-3
                    else:
                        ds, truth = case.positions, case.truth[case.truth["joint"] == "RHand"]
                        p = case.joint_centres["position"].sel(marker="RHand").values * 1e-3
                    peaks = of(run_online(ds, chunk=50, direction=direction), "peak", "RHand")
                    t = ds["time"].values
                    acc += _nearest_peak_errors(peaks, truth["start"], truth["end"], p, t)
                else:
                    ds, labels = case
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        ev = run_online(ds, chunk=60, direction=direction)
                        acc += score_labelled(ds, ev, labels)["point_errors"]
    finally:
        online._HEADING = keep
    return res


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the arcs' one marker is its joint; TSV headers
        res = errors(args.data)
    names = list(variants())
    print("median end-point error / amplitude, %   " + " | ".join(names))
    for group, d in res.items():
        n = len(d["onset"])
        print(
            f"{group} (n={n})".ljust(40) + " | ".join(f"{100 * np.median(d[v]):.1f}" for v in names)
        )
    med = {g: {v: float(np.median(x)) for v, x in d.items()} for g, d in res.items()}
    admissible = ["onset"] + [
        v
        for v in names[1:]
        if all(med[g][v] <= med[g]["onset"] + 0.003 for g in ("straight", "dancer"))
    ]
    print("admissible on synthetic (ties on straight reaches and the dancer):", admissible)
    subjects = [g for g in res if g.startswith("subject")]
    for chosen_on in subjects:
        for scored_on in subjects:
            if scored_on == chosen_on:
                continue
            best = min(admissible, key=lambda v: med[chosen_on][v])
            print(
                f"chosen on {chosen_on}: {best}; on {scored_on} (held out): "
                f"onset {100 * med[scored_on]['onset']:.1f} % -> {100 * med[scored_on][best]:.1f} %"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

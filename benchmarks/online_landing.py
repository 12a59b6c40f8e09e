"""Landing sites learnt online: where a movement will end, from where earlier ones ended.

Usage::

    python benchmarks/online_landing.py [--quick]

A task repeats its targets (the object, the shelf, the rest position of a pick-and-place
trial), so the place a hand last stopped at is a candidate for where the next movement
lands. ``OnlineSegmenter(landing="sites")`` keeps each joint's positions at its last ends
at rest and, at a peak event, takes the one closest to the kinematic prediction in angle
and log distance when it lies within ``landing_angle`` and ``landing_ratio`` of it. This
script measures it and chooses its two limits honestly:

1. **Real labelled reaches** (``../shared/data/vMCI_segmentation``, two subjects): each
   subject's runs streamed one after another (what a live session is) and each run as its
   own stream. The limits are chosen on one subject (lowest median end-point error over
   its session, relative to the movement's amplitude) and scored on the other, both ways.
2. **Synthetic reaches** never used for choosing: separate reaches to random targets (no
   site repeats: the sites must not hurt) and reaches among four fixed targets with 1 cm
   of scatter (a task's repeated targets), seeds 100-105.

Prints one table per part; ``--quick`` scores the default limits only.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import table  # noqa: E402
from benchmarks.online_eval import (  # noqa: E402
    run_online,
    score_labelled,
    score_reaches,
    separate_reaches,
    session,
    shifted,
    target_reaches,
    vmci_runs,
)
from kinelab.settings import DEFAULTS  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "vMCI_segmentation"
ANGLES = (30.0, 45.0, 60.0, 90.0, 120.0)
RATIOS = (3.0, 4.0, 6.0, 8.0, 12.0)
SEEDS = range(100, 106)


def _quiet(fn: Any, *args: Any, **kw: Any) -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kw)


def session_errors(items: list, **settings: Any) -> dict[str, Any]:
    """End-point errors (fraction of the amplitude) of one subject's runs streamed in turn."""
    ds, placed = session(items)
    events = _quiet(run_online, ds, chunk=10, **settings)
    point: list[float] = []
    end: list[float] = []
    for offset, (_, run, labels) in placed:
        duration = run.sizes["time"] / float(run.attrs["rate"])
        s = _quiet(score_labelled, run, shifted(events, offset, duration), labels)
        point += s["point_errors"]
        end += s["end_errors"]
    peaks = [e for e in events if e["type"] == "peak" and e["joint"] == "RHand"]
    site = sum(e.get("landing") == "site" for e in peaks)
    return {"errors": point, "end_errors": end, "sites_used": site / max(len(peaks), 1)}


def run_errors(items: list, *, carry: bool = False, **settings: Any) -> list[float]:
    """The same, each run a stream of its own: only its own earlier ends are sites, or
    (``carry``) also those of the earlier runs, saved and read back as ``kinelab stream
    --sites`` does (:func:`kinelab.online.write_landing`, :func:`~kinelab.online.read_landing`).
    """
    import tempfile

    from kinelab.online import read_landing, stream_dataset, write_landing

    out: list[float] = []
    with tempfile.TemporaryDirectory() as folder:
        state = Path(folder) / "sites.json"
        for _, run, labels in items:
            learnt = read_landing(state) if carry and state.exists() else {}
            seg, events = _quiet(stream_dataset, run, chunk=10, **settings, **learnt)
            if carry:
                write_landing(seg, state)
            out += _quiet(score_labelled, run, events, labels)["point_errors"]
    return out


def real(folder: Path, *, quick: bool) -> None:
    runs = _quiet(vmci_runs, folder)
    if not runs:
        print(f"no labelled runs in {folder}: the real part is skipped")
        return
    subjects: dict[str, list] = {}
    for run in runs:
        subjects.setdefault(run[0].split("_")[0], []).append(run)
    grid = (
        [(DEFAULTS.online_landing_angle, DEFAULTS.online_landing_ratio)]
        if quick
        else list(itertools.product(ANGLES, RATIOS))
    )
    scores: dict[tuple[str, Any], float] = {}
    for name, items in subjects.items():
        scores[name, "kinematic"] = float(
            np.median(session_errors(items, landing="kinematic")["errors"])
        )
        for angle, ratio in grid:
            e = session_errors(items, landing="auto", landing_angle=angle, landing_ratio=ratio)
            scores[name, (angle, ratio)] = float(np.median(e["errors"]))
    rows = []
    names = sorted(subjects)
    for held in names:
        train = [n for n in names if n != held]
        if not train:
            continue
        chosen = min(grid, key=lambda g: np.mean([scores[n, g] for n in train]))
        angle, ratio = chosen
        items = subjects[held]
        limits = {"landing_angle": angle, "landing_ratio": ratio}
        k = session_errors(items, landing="kinematic")
        s = session_errors(items, landing="sites", **limits)
        a = session_errors(items, landing="auto", **limits)
        carried = np.median(run_errors(items, carry=True, landing="auto", **limits))
        per_run = [
            np.median(run_errors(items, **mode))
            for mode in (
                {"landing": "kinematic"},
                {"landing": "sites", **limits},
                {"landing": "auto", **limits},
            )
        ]
        rows.append(
            [
                held,
                f"{angle:g} deg, {ratio:g}x "
                + ("(the defaults)" if quick else f"(chosen on {', '.join(train)})"),
                " / ".join(f"{np.median(x['errors']):.1%}" for x in (k, s, a)),
                f"{s['sites_used']:.0%} / {a['sites_used']:.0%}",
                " / ".join(f"{np.mean(np.asarray(x['errors']) < 0.1):.0%}" for x in (k, s, a)),
                " / ".join(f"{1e3 * np.mean(x['end_errors']):.0f}" for x in (k, s, a)),
                " / ".join(f"{e:.1%}" for e in per_run),
                f"{carried:.1%}",
            ]
        )
    print(
        "Real labelled reaches (RHand; end point error / amplitude, median; the session ="
        " a subject's runs streamed one after another)"
    )
    print(
        table(
            rows,
            [
                "held-out subject",
                "limits chosen",
                "session: kinematic / sites / auto",
                "peaks on a site: sites / auto",
                "within 10 %: kinematic / sites / auto",
                "end time MAE ms: kinematic / sites / auto",
                "each run alone: kinematic / sites / auto",
                "each run, sites carried (auto)",
            ],
        )
    )
    if not quick:
        print("\nthe grid (session median, every subject; in-sample for each):")
        head = ["angle", "ratio"] + names
        body = [[f"{a:g}", f"{r:g}"] + [f"{scores[n, (a, r)]:.1%}" for n in names] for a, r in grid]
        body.append(["kinematic", ""] + [f"{scores[n, 'kinematic']:.1%}" for n in names])
        print(table(body, head))


def synthetic() -> None:
    rows = []
    modes = ({"landing": "kinematic"}, {"landing": "sites"}, {"landing": "auto"})
    for family, make in (("random targets", separate_reaches), ("4 targets", target_reaches)):
        errors: list[list[float]] = [[] for _ in modes]
        for seed in SEEDS:
            ds, reaches = make(seed)
            for store, settings in zip(errors, modes, strict=True):
                events = _quiet(run_online, ds, chunk=10, **settings)
                store += score_reaches(events, reaches)["point_errors"]
        rows.append(
            [family, str(len(errors[0]))]
            + [f"{np.median(e):.1%} / {np.max(e):.1%}" for e in errors]
        )
    print(
        "\nSynthetic minimum-jerk reaches (seeds 100-105, never used for choosing; end point"
        " error / amplitude, median / worst)"
    )
    print(table(rows, ["family", "reaches", "kinematic", "sites", "auto"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the default limits only")
    parser.add_argument("--data", type=Path, default=DATA)
    args = parser.parse_args(argv)
    real(args.data, quick=args.quick)
    synthetic()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

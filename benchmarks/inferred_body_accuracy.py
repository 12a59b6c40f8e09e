"""Accuracy of the inferred body (``--joints inferred``) on synthetic dancers with known truth.

Run ``python benchmarks/inferred_body_accuracy.py`` (add ``--held-out`` for six more dancers
that were not looked at while the first method was developed, but were while its quality
checks and refits were; ``--fresh`` for six that tested the first version of the refit and
then helped fix it; ``--unseen`` for six run once, after the method was final): for each
dancer (rates 60-200 Hz,
marker noise 0.5-2 mm, 0-10 occlusion gaps per minute, head nods and left-hand reaches), the
median distance (mm) of each inferred joint centre to the true one, joints identified by the
segments they join: the right elbow (the forearm's joint), the right shoulder (the upper
arm's), the head's nod pivot (160 mm above the thorax centre, 15 mm behind it), the left
elbow (between the left forearm and the segment of LUPA) and the left shoulder (between the
segment of LUPA and the trunk); "not found" where the inferred skeleton has no such joint.
Then the share of the true head nods whose peak lies in a kept bell of the head's joint with
the ``chain`` rule, inferred skeleton / Plug-in Gait's (issue 11: "its chain rule keeps the
head nods as the rule-based skeleton does").

``--shared`` measures the inferred body on the real recordings in ``../shared/data``
(``--data`` to point elsewhere) instead, props left out as ``model="inferred"`` leaves
them, against the rule-based centres ``auto`` computes:
the number of inferred joints, how many are flagged poorly determined, the largest distance
between the centres fitted on the two halves of the trial, and for each rule-based joint the
median distance to the nearest inferred joint or end point (mm): the share of them within
25 mm and the median and worst of those distances. A file no rule fits has no comparison;
a file whose markers slide too far for rigid segments gives no body (``--rigid-tolerance``,
m, loosens the rigidity test).

``--auto`` measures what ``--joints auto`` makes of unlabelled files
(:func:`kinelab.joint_centres.functional.auto_body`): the 24 dancers above under random
labels (its verdict and the largest change of a segment's length, the bending check's
measure), then every shared recording, with what ``auto`` chooses (the rule, or for a file
no rule fits the inferred body or the markers) and the verdict on the inferred body.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import ROOT, table  # noqa: E402
from kinelab.settings import DEFAULTS  # noqa: E402

CASES = [  # seed, duration (s), rate (Hz), noise (mm), gaps per minute
    (3, 60.0, 100.0, 0.5, 0.0),
    (0, 60.0, 100.0, 0.5, 0.0),
    (1, 60.0, 60.0, 1.0, 0.0),
    (2, 30.0, 120.0, 1.5, 5.0),
    (4, 60.0, 100.0, 0.5, 10.0),
    (5, 90.0, 200.0, 2.0, 5.0),
]

#: Dancers first run after the method was written (2026-12-22): reported apart.
HELD_OUT = [
    (11, 60.0, 100.0, 1.0, 5.0),
    (12, 60.0, 120.0, 0.5, 0.0),
    (13, 45.0, 60.0, 2.0, 10.0),
    (14, 90.0, 100.0, 1.5, 0.0),
    (15, 60.0, 200.0, 1.0, 10.0),
    (16, 30.0, 100.0, 0.5, 5.0),
]

#: Dancers first run after the first version of the carried refit of a joint no fit
#: reaches (2026-12-22, session 5), which was developed on CASES and HELD_OUT; seeds 22,
#: 24 and 25 then showed its failures and were used to fix them (``--fresh``).
FRESH = [
    (21, 60.0, 100.0, 1.0, 0.0),
    (22, 45.0, 120.0, 1.5, 5.0),
    (23, 90.0, 60.0, 0.5, 10.0),
    (24, 30.0, 200.0, 2.0, 0.0),
    (25, 60.0, 100.0, 2.0, 5.0),
    (26, 60.0, 150.0, 0.5, 10.0),
]

#: Dancers run once, after the refit and the quality checks were final (``--unseen``).
UNSEEN = [
    (31, 60.0, 100.0, 1.0, 5.0),
    (32, 45.0, 60.0, 1.5, 0.0),
    (33, 90.0, 120.0, 0.5, 10.0),
    (34, 30.0, 100.0, 2.0, 5.0),
    (35, 60.0, 200.0, 1.5, 10.0),
    (36, 60.0, 100.0, 0.5, 0.0),
]

#: Real recordings (path under the shared data folder, MoCap Toolbox struct or None).
SHARED = [
    ("ezc3d-testFiles/Vicon.c3d", None),
    ("pyomeca/markers.trc", None),
    ("vMCI_segmentation/subject1_run1.tsv", None),
    ("vMCI_segmentation/subject2_run1.tsv", None),
    ("UE_ADLdatabase/ADL001FR1.csv", None),
    ("UE_ADLdatabase/ADL001FR2.csv", None),
    ("kineticstoolkit/kinematics_racing_propulsion.c3d", None),
    ("kineticstoolkit/kinematics_tennis_serve.c3d", None),
    ("kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d", None),
    ("mocaptoolbox/mcdemodata.mat", "dance1"),
    ("mocaptoolbox/mcdemodata.mat", "dance2"),
    ("mocaptoolbox/mcdemodata.mat", "walk1"),
    ("kineticstoolkit/c3d_test_suite/Sample01/Eb015pr.c3d", None),
    ("kineticstoolkit/c3d_test_suite/Sample02/pc_real.c3d", None),
    ("ezc3d-testFiles/Optotrak.c3d", None),
    ("kineticstoolkit/c3d_test_suite/Sample08/TESTAPI.c3d", None),
]

SHARED_HEADER = [
    "recording",
    "rule",
    "joints",
    "poor",
    "halves mm",
    "within 25 mm",
    "median mm",
    "worst mm",
]

HEADER = [
    "seed",
    "s",
    "Hz",
    "noise mm",
    "gaps/min",
    "R elbow",
    "R shoulder",
    "nod pivot",
    "L elbow",
    "L shoulder",
    "nods kept",
    "poor",
]


def _nods_kept(rec, seg, joint: str) -> float:
    kept = seg.segments[seg.segments["joint"] == joint]
    peaks = rec.truth[rec.truth["joint"] == "Head"]["peak"].to_numpy()
    return float(np.mean([((kept["start"] <= t) & (kept["end"] >= t)).any() for t in peaks]))


def errors(seed: int, duration: float, rate: float, noise: float, gaps: float) -> list[str]:
    import kinelab

    functional = importlib.import_module("kinelab.joint_centres.functional")
    rec = kinelab.synthetic_dancer(
        duration=duration,
        rate=rate,
        noise=noise,
        gaps=gaps,
        distractors=("head_nod", "left_reach"),
        seed=seed,
    )
    body = functional.infer_body(rec.positions)
    joints = functional.inferred_joint_centres(rec.positions, body)
    truth = rec.joint_centres.position
    pivot = truth.sel(marker="Thorax").values + np.array([0.0, -15.0, 160.0])

    def seg(marker: str) -> int:
        return next(k for k, s in enumerate(body.segments) if marker in s)

    def between(first: set[int], second: set[int]) -> list[str]:
        return [
            j["name"]
            for j in body.joints
            if (j["parent"] in first and j["child"] in second)
            or (j["parent"] in second and j["child"] in first)
        ]

    carries = {  # the joint each segment hangs from
        m: [j["name"] for j in body.joints if m in body.segments[j["child"]]]
        for m in ("RFIN", "RUPA", "RFHD")
    }
    if seg("RUPA") == seg("RFIN"):  # only where the upper arm is a segment of its own
        carries["RUPA"] = []
    trunk = {seg("C7")}
    found = {
        "RElbow": carries["RFIN"],
        "RShoulder": carries["RUPA"],
        "pivot": carries["RFHD"],
        "LElbow": between({seg("LWRA")}, {seg("LUPA")}) if seg("LWRA") != seg("LUPA") else [],
        "LShoulder": between({seg("LUPA")}, trunk) if seg("LUPA") not in trunk else [],
    }
    out = []
    for target, names in found.items():
        if not names:
            out.append("not found")
            continue
        true = pivot if target == "pivot" else truth.sel(marker=target).values
        diff = joints.position.sel(marker=names[0]).values - true
        out.append(f"{np.nanmedian(np.linalg.norm(diff, axis=1)):.1f}")
    (head_end,) = [n for n, k, _ in body.ends if "RFHD" in body.segments[k]] or ["?"]
    inferred = kinelab.segment(rec.positions, model="inferred", rule="chain")
    rule_based = kinelab.segment(rec.positions, model="plug-in-gait", rule="chain")
    out.append(
        f"{_nods_kept(rec, inferred, head_end):.2f}/{_nods_kept(rec, rule_based, 'Head'):.2f}"
    )
    out.append(str(sum(not j["determined"] for j in body.joints)))
    return out


def shared_row(data: Path, relative: str, name: str | None, rigid_tolerance: float) -> list[str]:
    """One ``--shared`` row: the inferred body of a real recording against ``auto``'s."""
    import kinelab
    from kinelab.errors import KinelabError

    functional = importlib.import_module("kinelab.joint_centres.functional")
    props = importlib.import_module("kinelab.joint_centres.props")
    ds = kinelab.load(data / relative, **({"name": name} if name else {}))
    label = relative + (f":{name}" if name else "")
    rule_based = kinelab.joint_centres(ds, model="auto")
    rule = str(rule_based.attrs["joint_model"])
    body_markers, _ = props.drop_props(ds)  # as model="inferred" leaves them out
    try:
        body = functional.infer_body(body_markers, rigid_tolerance=rigid_tolerance)
    except KinelabError as exc:
        reason = "markers slide" if "slide" in str(exc) else "no body"
        return [label, rule, reason, "", "", "", "", ""]
    inferred = functional.inferred_joint_centres(body_markers, body)
    to_mm = 1000.0 if ds.attrs["units"] == "m" else 1.0
    poor = sum(not j["determined"] for j in body.joints)
    splits = [j["split"] for j in body.joints if not np.isnan(j["split"])]
    halves = f"{1000.0 * max(splits):.0f}" if splits else "-"
    row = [label, rule, str(len(body.joints)), str(poor), halves]
    if rule == "markers":
        return [*row, "-", "-", "-"]
    a, b = rule_based.position.values, inferred.position.values
    nearest = []
    for k in range(a.shape[1]):
        d = np.nanmedian(np.linalg.norm(b - a[:, k : k + 1], axis=2), axis=0) * to_mm
        if np.isfinite(d).any():
            nearest.append(float(np.nanmin(d)))
    near = np.asarray(nearest)
    return [
        *row,
        f"{np.mean(near < 25.0):.2f} of {len(near)}",
        f"{np.median(near):.0f}",
        f"{near.max():.0f}",
    ]


def _random_labels(ds, seed: int):
    rng = np.random.default_rng(seed)
    names = ["".join(rng.choice(list("bcdfghjkmnpqrstvwxz"), 5)) for _ in ds["marker"].values]
    return ds.assign_coords(marker=names)


def auto_rows(data: Path) -> tuple[list[list[str]], list[list[str]]]:
    """``--auto``: the verdict on the dancers under random labels, then on the shared files."""
    import kinelab

    functional = importlib.import_module("kinelab.joint_centres.functional")
    props = importlib.import_module("kinelab.joint_centres.props")
    dancers = []
    for name, cases in (
        ("default", CASES),
        ("held-out", HELD_OUT),
        ("fresh", FRESH),
        ("unseen", UNSEEN),
    ):
        for seed, duration, rate, noise, gaps in cases:
            rec = kinelab.synthetic_dancer(
                duration=duration,
                rate=rate,
                noise=noise,
                gaps=gaps,
                distractors=("head_nod", "left_reach"),
                seed=seed,
            )
            ds = _random_labels(rec.positions, seed)
            verdict = functional.auto_body(ds)
            bones = functional._bones(verdict.body, props.without_markers(ds, verdict.props))
            worst = max(size for _, _, size in bones)
            chosen = kinelab.joint_centres(ds).attrs["joint_model"]
            dancers.append([name, str(seed), chosen, f"{1000 * worst:.1f}", verdict.summary()[:90]])
    files = []
    for relative, struct in SHARED:
        if not (data / relative).exists():
            continue
        ds = kinelab.load(data / relative, **({"name": struct} if struct else {}))
        chosen = str(kinelab.joint_centres(ds).attrs["joint_model"])
        verdict = functional.auto_body(ds)
        label = relative + (f":{struct}" if struct else "")
        files.append([label, chosen, verdict.summary()])
    return dancers, files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--held-out", action="store_true", help="the first held-out dancers")
    which.add_argument("--fresh", action="store_true", help="dancers that tested the refit")
    which.add_argument("--unseen", action="store_true", help="dancers run once, at the end")
    which.add_argument("--shared", action="store_true", help="the shared real recordings")
    which.add_argument("--auto", action="store_true", help="what --joints auto chooses")
    parser.add_argument(
        "--data",
        type=Path,
        default=ROOT.parent / "shared" / "data",
        help="the shared data folder (default ../shared/data)",
    )
    parser.add_argument(
        "--rigid-tolerance",
        type=float,
        default=DEFAULTS.body_rigid_tolerance,
        help="with --shared: infer_body's rigid_tolerance, m (default: the setting's)",
    )
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.auto:
        dancers, files = auto_rows(args.data)
        print(table(dancers, ["dancers", "seed", "auto", "bends mm", "verdict"]))
        print()
        print(table(files, ["recording", "auto", "verdict on the inferred body"]))
        return 0
    if args.shared:
        if not args.data.is_dir():
            print(f"{args.data} not found; pass --data to point at the shared data folder.")
            return 2
        found = [(r, n) for r, n in SHARED if (args.data / r).exists()]
        rows = [shared_row(args.data, r, n, args.rigid_tolerance) for r, n in found]
        print(table(rows, SHARED_HEADER))
        print(
            "joints: inferred joint centres; poor: flagged poorly determined; halves: the "
            "largest distance between a joint's centres fitted on the two halves of the "
            "trial; within 25 mm, median, worst: for each rule-based joint (auto), the median "
            "distance to the nearest inferred joint or end point"
        )
        return 0
    cases = HELD_OUT if args.held_out else FRESH if args.fresh else CASES
    cases = UNSEEN if args.unseen else cases
    rows = [[*map(str, case), *errors(*case)] for case in cases]
    print(table(rows, HEADER))
    print(
        "median distance to the true centre, mm; nods kept: share of the true head nods in "
        "a kept bell of the head's joint (chain rule), inferred / Plug-in Gait; poor: "
        "joints flagged poorly determined (attrs['joint_quality'])"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

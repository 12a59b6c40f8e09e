"""Accuracy of the inferred body (``--joints inferred``) on synthetic dancers with known truth.

Run ``python benchmarks/inferred_body_accuracy.py``: for six dancers (rates 60-200 Hz, marker
noise 0.5-2 mm, 0-10 occlusion gaps per minute, head nods and left-hand reaches), the median
distance (mm) of each inferred joint centre to the true one, joints identified by the segment
they carry: the right elbow (the forearm's joint), the right shoulder (the upper arm's), the
head's nod pivot (160 mm above the thorax centre, 15 mm behind it). "not found" where the
inferred skeleton has no such joint.
"""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import table  # noqa: E402

CASES = [  # seed, duration (s), rate (Hz), noise (mm), gaps per minute
    (3, 60.0, 100.0, 0.5, 0.0),
    (0, 60.0, 100.0, 0.5, 0.0),
    (1, 60.0, 60.0, 1.0, 0.0),
    (2, 30.0, 120.0, 1.5, 5.0),
    (4, 60.0, 100.0, 0.5, 10.0),
    (5, 90.0, 200.0, 2.0, 5.0),
]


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
    targets = {
        "RFIN": truth.sel(marker="RElbow").values,  # the joint the forearm hangs from
        "RUPA": truth.sel(marker="RShoulder").values,
        "RFHD": pivot,
    }
    out = []
    for marker, true in targets.items():
        found = [j["name"] for j in body.joints if marker in body.segments[j["child"]]]
        if marker == "RUPA":  # only where the upper arm is a segment of its own
            found = [
                j["name"]
                for j in body.joints
                if marker in body.segments[j["child"]] and "RFIN" not in body.segments[j["child"]]
            ]
        if not found:
            out.append("not found")
            continue
        diff = joints.position.sel(marker=found[0]).values - true
        out.append(f"{np.nanmedian(np.linalg.norm(diff, axis=1)):.1f}")
    return out


def main() -> int:
    warnings.simplefilter("ignore")
    rows = [[*map(str, case), *errors(*case)] for case in CASES]
    print(
        table(
            rows,
            ["seed", "s", "Hz", "noise mm", "gaps/min", "R elbow", "R shoulder", "nod pivot"],
        )
    )
    print("median distance to the true centre, mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

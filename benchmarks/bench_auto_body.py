"""The cost of ``--joints auto`` when no rule fits: the body inferred from the motion.

Usage::

    python benchmarks/bench_auto_body.py [--minutes 1 10] [--repeats 3]

For a synthetic dancer (39 markers, 120 Hz, head nods and left-hand reaches) of N minutes
whose labels no rule knows (random names), the CPU seconds (``time.process_time``, median
of ``--repeats``) of:

- ``auto_body`` -- the verdict alone (props on at most 2000 frames, the body fitted on at
  most 3000, the checks on those frames): :func:`kinelab.joint_centres.functional.auto_body`;
- ``auto unlabelled`` -- ``kinelab.joint_centres(ds)``: the verdict plus the inferred joint
  centres of every frame;
- ``auto labelled`` -- the same recording under its Plug-in Gait labels (the rule; no
  inference: ``auto`` only tries the body when no rule fits).

Ratios are within the run (the machine is shared: give ``uptime`` with the numbers).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import table  # noqa: E402


def _cpu(func, arg, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        func(arg)
        times.append(time.process_time() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    import kinelab
    from kinelab.joint_centres.functional import auto_body

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[1.0, 10.0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    rows = []
    for minutes in args.minutes:
        rec = kinelab.synthetic_dancer(
            duration=60.0 * minutes, rate=120.0, distractors=("head_nod", "left_reach"), seed=3
        )
        labelled = rec.positions
        rng = np.random.default_rng(0)
        names = ["".join(rng.choice(list("bcdfghjkmnpqrstvwxz"), 5)) for _ in labelled.marker]
        unlabelled = labelled.assign_coords(marker=names)
        verdict = auto_body(unlabelled)
        verdict_s = _cpu(auto_body, unlabelled, args.repeats)
        auto_s = _cpu(kinelab.joint_centres, unlabelled, args.repeats)
        rule_s = _cpu(kinelab.joint_centres, labelled, args.repeats)
        rows.append(
            [
                f"{minutes:g}",
                str(labelled.sizes["time"]),
                str(verdict.frames),
                "used" if verdict.accepted else "refused",
                f"{verdict_s:.2f}",
                f"{auto_s:.2f}",
                f"{rule_s:.2f}",
            ]
        )
    header = ["min", "frames", "read", "verdict", "auto_body s", "auto unlabelled s", "labelled s"]
    print(table(rows, header))
    print("CPU seconds (process_time), median of --repeats; read: frames auto_body reads")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

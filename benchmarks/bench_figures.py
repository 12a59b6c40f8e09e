"""``kinelab segment --figures`` against ``kinelab segment`` on the bundled 30-s sample.

Usage::

    python benchmarks/bench_figures.py [--repeats 5]

Both commands run as a user runs them (``python -m kinelab.cli``, fresh processes, each
writing into a new folder), alternating so that the load of a shared machine hits them
alike; the ratio is the median of the per-round ratios. ``--figures`` adds the two PNG
figures and the HTML animation. Goal: within 3x. A JSON copy goes to
benchmarks/_results/bench_figures.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, ROOT, table  # noqa: E402

SAMPLE = ROOT / "data_samples" / "dancer_30s.c3d"


def _cli_seconds(out: Path, *extra: str) -> float:
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    command = [sys.executable, "-m", "kinelab.cli", "segment", str(SAMPLE), "--out", str(out)]
    start = time.perf_counter()
    subprocess.run([*command, *extra], check=True, env=env, cwd=ROOT, capture_output=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5 (medians)")
    plain, figures = [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _cli_seconds(folder / "warm", "--figures")  # file cache, .pyc, matplotlib font cache
        for i in range(args.repeats):
            plain.append(_cli_seconds(folder / f"plain{i}"))
            figures.append(_cli_seconds(folder / f"figures{i}", "--figures"))
    ratio = statistics.median(f / p for f, p in zip(figures, plain, strict=True))
    report = {
        "repeats": args.repeats,
        "cores": os.cpu_count(),
        "loadavg": os.getloadavg()[0],
        "segment_times": plain,
        "figures_times": figures,
        "segment_s": statistics.median(plain),
        "figures_s": statistics.median(figures),
        "ratio": ratio,
    }
    print(f"kinelab segment on {SAMPLE.name}, whole processes, median of {args.repeats}")
    rows = [
        ["kinelab segment", f"{report['segment_s']:.2f}", "1.00"],
        ["kinelab segment --figures", f"{report['figures_s']:.2f}", f"{ratio:.2f}"],
    ]
    print(table(rows, ["what", "seconds", "x segment"]))
    print(f"goal: --figures <= 3x segment: {'met' if ratio <= 3 else 'NOT met'}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_figures.json").write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

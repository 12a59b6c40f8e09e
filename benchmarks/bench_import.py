"""How long ``import kinelab`` takes, against ``import xarray``, as whole Python processes.

Usage::

    python benchmarks/bench_import.py [--repeats 7]

Each statement runs in a fresh ``python -c`` process (what a user starting a script pays),
the processes alternating so that the load of a shared machine hits them alike; the ratio
is the median of the per-round ratios. Measured:

- ``import xarray``: the baseline (kinelab's data are xarray objects);
- ``import kinelab``: public names are imported on first use (PEP 562), so this is the
  cost of the package itself plus numpy/xarray, which it needs for its data;
- ``from kinelab import segment``: everything :func:`kinelab.segment` needs up front
  (the pipeline; scipy.signal is imported at the first filter call, not here).

Goal: ``import kinelab`` within 1.2x ``import xarray``. A JSON copy goes to
benchmarks/_results/bench_import.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, ROOT, table  # noqa: E402

STATEMENTS = {
    "import xarray": "import xarray",
    "import kinelab": "import kinelab",
    "from kinelab import segment": "from kinelab import segment",
}


def _process_seconds(statement: str) -> float:
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", statement], check=True, env=env, cwd=ROOT)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5 (medians)")
    for statement in STATEMENTS.values():  # warm the file cache (and .pyc files) once
        _process_seconds(statement)
    times: dict[str, list[float]] = {name: [] for name in STATEMENTS}
    for _ in range(args.repeats):
        for name, statement in STATEMENTS.items():
            times[name].append(_process_seconds(statement))
    base = times["import xarray"]
    rows, report = [], {"repeats": args.repeats, "cores": os.cpu_count(), "statements": {}}
    for name, seconds in times.items():
        ratio = statistics.median(t / b for t, b in zip(seconds, base, strict=True))
        report["statements"][name] = {
            "times": seconds,
            "median_s": statistics.median(seconds),
            "ratio": ratio,
        }
        rows.append([name, f"{statistics.median(seconds):.3f}", f"{ratio:.2f}"])
    print(f"whole processes, median of {args.repeats}, {os.cpu_count()} cores")
    print(table(rows, ["what", "seconds", "x import xarray"]))
    ratio = report["statements"]["import kinelab"]["ratio"]
    print(f"goal: import kinelab <= 1.2x import xarray: {'met' if ratio <= 1.2 else 'NOT met'}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_import.json").write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

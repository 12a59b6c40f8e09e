"""Loading a long C3D file: ``kinelab.load`` vs ezc3d's full read vs reading the bytes.

Usage::

    python benchmarks/bench_load.py [--minutes 1 10 60] [--repeats 5] [--methods ...]

Generates (once; never committed) float C3D files of N minutes x 39 markers x 120 Hz in
``benchmarks/_data/`` (gitignored), then measures, each method in a fresh process, the
median wall time of ``--repeats`` runs and the peak resident memory above the process
baseline of:

- ``kinelab``  -- ``kinelab.load(path)``, the public path: a validated position dataset
  (header and parameters parsed, the fast numpy decoder, NaN / units / labels rules);
- ``ezc3d``    -- ``ezc3d.c3d(path)``, a full read (ezc3d 1.7.2 reads > 65,535 frames from
  these files, which carry POINT:LONG_FRAMES and TRIAL:ACTUAL_*_FIELD);
- ``fromfile`` -- ``np.fromfile`` of the whole file (the I/O floor);
- ``kinelab_ezc3d`` (only with ``--methods``) -- ``kinelab.load(path, engine="ezc3d")``,
  the fallback engine, for comparison.

The table gives ratios against ezc3d and against np.fromfile measured in the same run;
there is no absolute pass/fail (machines differ). A JSON copy goes to benchmarks/_results/.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import DATA, RESULTS, run_worker, table, worker_report  # noqa: E402

MARKERS = 39
RATE = 120.0
METHODS = ("kinelab", "ezc3d", "fromfile")
OPTIONAL = ("kinelab_ezc3d",)


def data_file(minutes: float) -> Path:
    """Generate (if absent) the float C3D of ``minutes`` x 39 markers x 120 Hz."""
    from kinelab.io.c3d.decoder import _write_float_c3d, read_c3d_header, read_c3d_parameters

    frames = int(round(minutes * 60 * RATE))
    path = DATA / f"float_{minutes:g}min_{MARKERS}mk_{RATE:g}hz.c3d"
    if path.exists():
        try:
            header = read_c3d_header(path)
            long = read_c3d_parameters(path, header=header)["POINT"].get("LONG_FRAMES")
            count = int(long) if long else header["last_frame"] - header["first_frame"] + 1
            if count == frames and header["point_count"] == MARKERS:
                return path
        except Exception:  # noqa: BLE001 - regenerate anything unreadable
            pass
    DATA.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(int(minutes * 1000))
    t = (np.arange(frames, dtype=np.float32) / np.float32(RATE))[:, None]
    xyz = np.empty((frames, MARKERS, 3), dtype=np.float32)
    centre = rng.uniform(-800, 800, (MARKERS, 3)).astype(np.float32)
    freq = rng.uniform(0.2, 2.0, (MARKERS, 3)).astype(np.float32)
    for axis in range(3):  # smooth movement around each marker's centre
        xyz[..., axis] = centre[:, axis] + 150 * np.sin(2 * np.pi * freq[:, axis] * t)
    gaps = rng.random((frames, MARKERS)) < 0.01  # 1 % occluded samples
    xyz[gaps] = np.nan
    labels = [f"M{i:02d}" for i in range(MARKERS)]
    part = path.with_name(path.name + ".part")
    _write_float_c3d(part, xyz, labels, rate=RATE)
    os.replace(part, path)
    return path


def worker(method: str, path: str, repeats: int) -> None:
    """Run one method in this fresh process and print its JSON report."""
    if method in ("kinelab", "kinelab_ezc3d"):
        import kinelab

        options = {"engine": "ezc3d"} if method == "kinelab_ezc3d" else {}

        def run() -> object:
            return kinelab.load(path, **options)
    elif method == "ezc3d":
        import ezc3d

        def run() -> object:
            return ezc3d.c3d(path)
    elif method == "fromfile":

        def run() -> object:
            return np.fromfile(path, dtype=np.uint8)
    else:
        raise SystemExit(f"unknown method {method!r}")
    print(json.dumps(worker_report(run, repeats)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[1.0, 10.0, 60.0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--methods", nargs="+", choices=METHODS + OPTIONAL, default=METHODS)
    parser.add_argument("--worker", nargs=2, metavar=("METHOD", "PATH"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.worker[0], args.worker[1], args.repeats)
        return 0
    if args.repeats < 3:
        parser.error("--repeats must be at least 3 (medians)")
    methods = list(dict.fromkeys([*args.methods, "ezc3d", "fromfile"]))  # with the references
    script = Path(__file__).resolve()
    report = []
    for minutes in args.minutes:
        path = data_file(minutes)
        size_mb = path.stat().st_size / 2**20
        results = {
            m: run_worker(script, m, str(path), "--repeats", str(args.repeats)) for m in methods
        }
        ezc3d_s, bytes_s = results["ezc3d"]["median"], results["fromfile"]["median"]
        rows = [
            [
                method,
                f"{r['median']:.3f}",
                f"{min(r['times']):.3f}-{max(r['times']):.3f}",
                f"{r['peak_mb']:.0f}",
                f"{ezc3d_s / r['median']:.1f}x",
                f"{r['median'] / bytes_s:.1f}",
            ]
            for method, r in results.items()
        ]
        frames = int(round(minutes * 60 * RATE))
        print(
            f"\n{minutes:g} min x {MARKERS} markers x {RATE:g} Hz = {frames} frames, "
            f"float C3D {size_mb:.0f} MB, median of {args.repeats}"
        )
        header = ["method", "median s", "range s", "peak MB", "faster than ezc3d", "x fromfile"]
        print(table(rows, header))
        report.append({"minutes": minutes, "frames": frames, "mb": size_mb, "results": results})
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_load.json").write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

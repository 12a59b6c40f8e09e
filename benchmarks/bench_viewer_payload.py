"""Size and build time of the WebGL viewer's data (kinelab.viz.webgl.viewer_payload).

Usage (from the repository root)::

    python benchmarks/bench_viewer_payload.py [--minutes 1 10] [--repeats 3]

For a synthetic dancer of each length (39 Plug-in Gait markers at 100 Hz, 0.5 mm noise,
occlusions), segmented marker by marker (39 joints, the issue's "40 joints at 100 Hz") and
as 20 joint centres, reports

- the payload's JSON size in MB per recorded minute (goal: <= 1 MB/min with the page's
  0.55 MB bundle counted once per file), against the baseline of the same positions and
  speeds as raw float32, base64-encoded (what a page without quantisation or compression
  would embed), measured in the same run;
- the time to build the payload, against the time of ``kinelab.segment`` on the same
  recording (the viewer's share of an export), and the largest quantisation error in mm.

Numbers are written to ``benchmarks/_results/bench_viewer_payload.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, timed  # noqa: E402
from kinelab import segment, synthetic_dancer  # noqa: E402
from kinelab.viz.scene import display_frame  # noqa: E402
from kinelab.viz.webgl import bundle_path, decode_channels, viewer_payload  # noqa: E402


def measure(minutes: float, model: str, repeats: int) -> dict:
    rec = synthetic_dancer(duration=60.0 * minutes, seed=7, gaps=2.0)
    seg_times = timed(lambda: segment(rec.positions, model=model), repeats)
    result = segment(rec.positions, model=model)
    build_times = timed(lambda: viewer_payload(result), repeats)
    payload = viewer_payload(result)
    size = len(json.dumps(payload, separators=(",", ":")))
    n, joints = payload["n"], len(payload["joints"])
    raw = 4 * n * joints * 4  # float32 x, y, z and speed per joint and frame
    baseline = (raw + 2) // 3 * 4  # base64
    pos = result.joints["position"].transpose("time", "marker", "axis").values / 1000.0
    matrix, _ = display_frame(result.joint_names, pos)
    truth = np.transpose(pos @ matrix.T, (1, 2, 0)).reshape(3 * joints, n)
    error = np.nanmax(np.abs(decode_channels(payload["positions"]) - truth)) * 1000.0
    return {
        "minutes": minutes,
        "model": model,
        "joints": joints,
        "payload_mb_per_min": size / 1e6 / minutes,
        "page_mb_per_min": (size + bundle_path().stat().st_size) / 1e6 / minutes
        if bundle_path().is_file()
        else None,
        "float32_base64_mb_per_min": baseline / 1e6 / minutes,
        "size_ratio_to_float32": size / baseline,
        "build_s": statistics.median(build_times),
        "segment_s": statistics.median(seg_times),
        "build_ratio_to_segment": statistics.median(build_times) / statistics.median(seg_times),
        "max_error_mm": float(error),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[1.0, 10.0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = [measure(m, model, args.repeats) for m in args.minutes for model in ("markers", "auto")]
    print(
        f"{'min':>5} {'joints':>6} {'MB/min':>7} {'page MB/min':>11} {'float32 MB/min':>14} "
        f"{'size ratio':>10} {'build s':>8} {'/ segment':>9} {'max err mm':>10}"
    )
    for r in rows:
        page = f"{r['page_mb_per_min']:.2f}" if r["page_mb_per_min"] is not None else "-"
        print(
            f"{r['minutes']:>5g} {r['joints']:>6} {r['payload_mb_per_min']:>7.2f} {page:>11} "
            f"{r['float32_base64_mb_per_min']:>14.2f} {r['size_ratio_to_float32']:>10.3f} "
            f"{r['build_s']:>8.2f} {r['build_ratio_to_segment']:>9.2f} {r['max_error_mm']:>10.3f}"
        )
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_viewer_payload.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()

"""``kinelab.segment`` on long recordings: time and memory against one sosfiltfilt pass.

Usage::

    python benchmarks/bench_segment.py [--minutes 1 10 60] [--repeats 3] [--clock cpu]

For each duration, in a fresh process, a synthetic dancer (``kinelab.synthetic_dancer``,
39 Plug-in Gait markers, 120 Hz, no gaps) is generated in memory, then measured:

- ``segment``: wall time of ``kinelab.segment(ds)`` (median of ``--repeats``; 1 repeat
  for recordings of 30 min or more unless ``--repeats-long`` says otherwise);
- the baseline, in the same process: ONE ``scipy.signal.sosfiltfilt`` pass (4th-order
  Butterworth low-pass, 6 Hz) over all 117 position channels of the same recording, timed
  alternately with ``segment``; the ratio shown is the median of the per-repeat ratios,
  which is robust to the load of a shared machine;
- each stage on its own (validate, joint_centres, speed, extrema, bells, prune), with the
  previous stage's output as input, called as ``segment`` calls it: the extrema with the
  joints' rest noise (``kinelab.speed.RestNoise``, estimated in the call), the default
  pruning rule (``DEFAULTS.rule``; before 2026-12-22 the extrema had no noise and the
  rule was ``"paper"``);
- peak memory (tracemalloc, Python + numpy allocations, measured in separate runs so the
  tracing does not slow the timed ones) of ``segment`` and of each stage, against the
  size of the position array;
- ``segment_chunked`` (``kinelab.pipeline``) on the dask-backed dataset
  ``ds.chunk({"marker": 5})``, sync scheduler: time and peak memory.

``--clock cpu`` times with the process's CPU time (``time.process_time``, all its threads)
instead of the wall clock: on a shared, loaded machine the waits for a core drop out of
both ``segment`` and the baseline, so ratios and before/after comparisons are steadier
(everything timed runs in one thread, so on an idle machine the two clocks agree). The
goals are stated for the wall clock on an idle machine.

Goals (issue 16): ``segment`` within 1.0x one sosfiltfilt pass on recordings of up to 10 min,
within 0.55x at 60 min with a peak memory below 1x the position array (below 3x on shorter
ones), and a flat time per minute of recording from 1 to 60 min (no super-linear step). The
table prints the ratios; a JSON copy goes to benchmarks/_results/bench_segment.json, which
``benchmarks/summary.py`` reads.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import MB, RESULTS, run_worker, table  # noqa: E402

RATE = 120.0
STAGES = ("validate", "joint_centres", "speed", "extrema", "bells", "prune")
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
_clock = time.perf_counter  # the worker's clock (--clock)


def _median_time(func, repeats: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(repeats):
        gc.collect()
        start = _clock()
        result = func()
        times.append(_clock() - start)
        del result
    return statistics.median(times), times


def _peak(func) -> int:
    """Peak traced memory (bytes) allocated by ``func`` above what existed before."""
    gc.collect()
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    result = func()
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    del result
    return peak


def worker(minutes: float, repeats: int) -> None:
    """Measure one duration in this fresh process and print the JSON report."""
    import numpy as np
    from scipy.signal import butter, sosfiltfilt

    import kinelab
    from kinelab.bells import find_bells
    from kinelab.extrema import find_extrema
    from kinelab.joint_centres import joint_centres, skeleton
    from kinelab.model.contracts import validate_positions
    from kinelab.pipeline import segment_chunked
    from kinelab.pruning import prune
    from kinelab.settings import DEFAULTS
    from kinelab.speed import RestNoise, speed

    started = time.perf_counter()
    ds = kinelab.synthetic_dancer(duration=minutes * 60.0, rate=RATE, seed=1).positions
    generated = time.perf_counter() - started
    pos = ds["position"].values
    frames, markers, _ = pos.shape
    sos = butter(4, 6.0, btype="low", output="sos", fs=RATE)

    def baseline():
        return sosfiltfilt(sos, pos, axis=0)

    def run_segment():
        return kinelab.segment(ds)

    # one untimed warm-up of each (imports, caches)
    kinelab.segment(ds.isel(time=slice(0, 1200)))
    # interleaved, so that the load of a shared machine hits both alike; the ratio is the
    # median of the per-repeat ratios
    baseline_times, segment_times = [], []
    for _ in range(repeats):
        baseline_times.append(_median_time(baseline, 1)[0])
        segment_times.append(_median_time(run_segment, 1)[0])
    baseline_s = statistics.median(baseline_times)
    segment_s = statistics.median(segment_times)
    ratio = statistics.median(s / b for s, b in zip(segment_times, baseline_times, strict=True))

    # stage by stage, each on the previous stage's output
    joints = joint_centres(ds)
    sk = skeleton(joints)
    v = speed(joints)
    extrema = find_extrema(v, noise_speed=RestNoise(joints))
    bells = find_bells(extrema, v)
    # as segment calls them: the extrema with the joints' rest noise (estimated afresh each
    # call, for the joints with a brief stop), the default pruning rule
    stage_calls = {
        "validate": lambda: validate_positions(ds),
        "joint_centres": lambda: joint_centres(ds),
        "speed": lambda: speed(joints),
        "extrema": lambda: find_extrema(v, noise_speed=RestNoise(joints)),
        "bells": lambda: find_bells(extrema, v),
        "prune": lambda: prune(bells, v, rule=DEFAULTS.rule, skeleton=sk),
    }
    stages = {}
    for name, call in stage_calls.items():
        median, _ = _median_time(call, repeats)
        stages[name] = {"seconds": median, "peak_mb": _peak(call) / MB}

    chunked = ds.chunk({"marker": 5})

    def run_chunked():
        return segment_chunked(chunked, scheduler="sync")

    chunked_s, _ = _median_time(run_chunked, max(1, min(repeats, 3)))
    report = {
        "minutes": minutes,
        "frames": frames,
        "markers": markers,
        "position_mb": pos.nbytes / MB,
        "generate_s": generated,
        "repeats": repeats,
        "baseline_s": baseline_s,
        "baseline_times": baseline_times,
        "segment_s": segment_s,
        "segment_times": segment_times,
        "segment_ratio": ratio,
        "segment_peak_mb": _peak(run_segment) / MB,
        "baseline_peak_mb": _peak(baseline) / MB,
        "chunked_s": chunked_s,
        "chunked_peak_mb": _peak(run_chunked) / MB,
        "stages": stages,
        "bells": int(len(bells)),
        "joints": int(joints.sizes["marker"]),
        "nan_free": bool(np.isfinite(pos).all()),
        "cores": os.cpu_count(),
        "loadavg": os.getloadavg()[0],
        "clock": next(name for name, f in CLOCKS.items() if f is _clock),
    }
    print(json.dumps(report))


def _goals(minutes: float) -> tuple[float, float]:
    """(time ratio, peak memory ratio) goals of a recording of ``minutes`` (issue 16)."""
    if minutes <= 10:
        return 1.0, 3.0
    return 0.55, (1.0 if minutes >= 30 else 3.0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[1.0, 10.0, 60.0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--repeats-long", type=int, default=1, help="repeats for recordings of >= 30 min"
    )
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="wall",
        help="wall: elapsed time (the goals); cpu: the process's CPU time (steadier under load)",
    )
    parser.add_argument("--worker", type=float, metavar="MINUTES", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker is not None:
        global _clock
        _clock = CLOCKS[args.clock]
        worker(args.worker, args.repeats)
        return 0
    if args.repeats < 3:
        parser.error("--repeats must be at least 3 (medians)")
    script = Path(__file__).resolve()
    reports = []
    for minutes in args.minutes:
        repeats = args.repeats if minutes < 30 else max(1, args.repeats_long)
        r = run_worker(script, f"{minutes:g}", "--repeats", str(repeats), "--clock", args.clock)
        reports.append(r)
        print(
            f"\n{minutes:g} min x {r['markers']} markers x {RATE:g} Hz = {r['frames']} frames "
            f"(positions {r['position_mb']:.0f} MB), {r['bells']} bells, "
            f"median of {r['repeats']}, {r['clock']} clock, {r['cores']} cores, "
            f"load {r['loadavg']:.1f}"
        )
        rows = [
            [
                "segment",
                f"{r['segment_s']:.3f}",
                f"{r['segment_ratio']:.2f}",
                f"{r['segment_peak_mb']:.0f}",
                f"{r['segment_peak_mb'] / r['position_mb']:.2f}",
            ],
            [
                "sosfiltfilt x1",
                f"{r['baseline_s']:.3f}",
                "1.00",
                f"{r['baseline_peak_mb']:.0f}",
                f"{r['baseline_peak_mb'] / r['position_mb']:.2f}",
            ],
            [
                "segment_chunked",
                f"{r['chunked_s']:.3f}",
                f"{r['chunked_s'] / r['baseline_s']:.2f}",
                f"{r['chunked_peak_mb']:.0f}",
                f"{r['chunked_peak_mb'] / r['position_mb']:.2f}",
            ],
        ]
        for name in STAGES:
            st = r["stages"][name]
            rows.append(
                [
                    f"  {name}",
                    f"{st['seconds']:.3f}",
                    f"{st['seconds'] / r['baseline_s']:.2f}",
                    f"{st['peak_mb']:.0f}",
                    f"{st['peak_mb'] / r['position_mb']:.2f}",
                ]
            )
        header = ["what", "seconds", "x sosfiltfilt", "peak MB", "x positions"]
        print(table(rows, header))
        time_goal, mem_goal = _goals(r["minutes"])
        ok_time = r["segment_ratio"] <= time_goal
        ok_mem = r["segment_peak_mb"] < mem_goal * r["position_mb"]
        print(
            f"goals: time <= {time_goal:g}x sosfiltfilt: {'met' if ok_time else 'NOT met'}; "
            f"peak < {mem_goal:g}x positions: {'met' if ok_mem else 'NOT met'}"
        )
    if len(reports) > 1:
        first = reports[0]
        per_min0 = first["segment_s"] / first["minutes"]
        rows = [
            [
                f"{r['minutes']:g}",
                f"{r['segment_s'] / r['minutes']:.3f}",
                f"{(r['segment_s'] / r['minutes']) / per_min0:.2f}",
                f"{r['baseline_s'] / r['minutes']:.3f}",
            ]
            for r in reports
        ]
        print("\nscaling (time per minute of recording; flat = linear cost)")
        print(table(rows, ["minutes", "segment s/min", "vs first", "sosfiltfilt s/min"]))
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_segment.json").write_text(json.dumps(reports, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The online segmenter: throughput on a long recording, and how right its events are.

Usage (from the repository root)::

    python benchmarks/bench_online.py [--minutes 10] [--frames 3000] [--seeds 6] [--no-real]

Part 1 -- speed, measured in this run:

- a ``--minutes`` long, 39-marker Plug-in Gait recording (:func:`kinelab.synthetic_dancer`,
  100 Hz, written as C3D to ``benchmarks/_data``; 10 min at 120 Hz would not fit in a C3D
  file) replayed by the whole process ``kinelab stream FILE --replay --out EVENTS.jsonl``
  (its default chunk, ``settings.replay_chunk`` = 1 s), as a multiple of real time; the
  same file through the offline ``kinelab segment`` as the baseline;
- the cost per frame of :meth:`OnlineSegmenter.push` for 40 joints (the dancer's 20 joint
  centres and a jittered copy; channels are joints, ``model="markers"``) fed one frame at
  a time and 10 frames at a time, against the frame period (goal <= 1 ms per frame).

Part 2 -- accuracy, on data the online settings were not chosen on (the peak and rise
hysteresis were set on synthetic seeds 0-3, 11 and 12; no setting was tuned on the real
runs, but the choice of the default prediction, the symmetric one, was made on them, as the
adaptive one does no better there):

- synthetic separate minimum-jerk reaches (seeds 100...; durations 0.4-1.2 s, 0.1-0.5 m,
  0.5 mm noise, 100 Hz): start F1 at +-83 ms, peak event latency after the true peak
  (median), predicted end time error (MAE), predicted end point error / amplitude
  (median), and agreement of the online bell boundaries with offline ``segment``
  (``placement="crossing"``, the offline rule; +-100 ms);
- the labelled vMCI pick-and-place reaches (``../shared/data``; both subjects): the same
  (and the predictions of ``prediction="adaptive"``, the learnt bell shape, in brackets;
  the agreement also for the default onset placement, and for ``placement="flank"``,
  against offline onset placement, with the paper's thresholds, without and with the
  offline default's brief-stop rule ``min_pause``),
  with the labelled top-level segments as truth (starts of movements: not of ``idle``
  segments, nor the segment that starts at the recording's first frame), and the
  predictions also against the offline bell they were made for; and both predictions over
  each subject's runs streamed one after another (2 s of missing frames between runs), so
  that the adaptive shape learns from every earlier run;
- the online Plug-in Gait joint centres (trial constants over the first
  ``settings.online_calibration`` s) against the offline ones (constants over the whole
  trial), on the long synthetic file and the real tennis serve.

The numbers are also written to ``benchmarks/_results/bench_online.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import DATA, RESULTS, ROOT, table  # noqa: E402
from benchmarks.online_eval import (  # noqa: E402
    offline_agreement,
    run_online,
    score_labelled,
    score_reaches,
    separate_reaches,
    session,
    shifted,
    vmci_runs,
)

RATE = 100.0  # 10 min at 120 Hz (72000 frames) is more than C3D can hold (65535)


def long_file(minutes: float) -> Path:
    """The long Plug-in Gait recording as C3D (generated once, cached in benchmarks/_data)."""
    import kinelab

    DATA.mkdir(parents=True, exist_ok=True)
    path = DATA / f"dancer_{minutes:g}min_{RATE:g}hz.c3d"
    if not path.exists():
        ds = kinelab.synthetic_dancer(duration=minutes * 60.0, rate=RATE, seed=1).positions
        kinelab.save(ds, path)
    return path


def whole_process(args: list[str]) -> tuple[float, float]:
    """Wall-clock and CPU (user + system) seconds of ``python -m kinelab.cli ARGS``.

    A fresh process; the CPU time says what the wall clock would be on an idle machine
    (the benchmark machine is often shared).
    """
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    result = subprocess.run(
        [sys.executable, "-m", "kinelab.cli", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=3600,
    )
    elapsed = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if result.returncode != 0:
        raise RuntimeError(f"kinelab {' '.join(args)} failed: {result.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return elapsed, cpu


def per_frame(frames: int) -> dict[str, float]:
    """ms per frame of OnlineSegmenter.push for 40 joints, 1 and 10 frames at a time."""
    import kinelab

    rec = kinelab.synthetic_dancer(duration=frames / 100.0 + 1.0, rate=100.0, seed=2)
    base = rec.joint_centres
    names = [str(m) for m in base["marker"].values]
    xyz = base["position"].values[:frames]
    rng = np.random.default_rng(2)
    copy = xyz + np.array([800.0, 0.0, 0.0]) + rng.normal(0, 0.5, xyz.shape)
    x = np.concatenate([xyz, copy], axis=1)
    labels = names + [n + "_2" for n in names]
    out = {"joints": float(len(labels)), "frames": float(frames)}
    for chunk in (1, 10):
        seg = kinelab.OnlineSegmenter(labels, rate=100.0, units="mm", model="markers")
        cpu0, wall0 = time.process_time(), time.perf_counter()
        n_events = 0
        for k in range(0, frames, chunk):
            n_events += len(seg.push(x[k : k + chunk]))
        out[f"ms_per_frame_chunk{chunk}"] = 1000 * (time.perf_counter() - wall0) / frames
        out[f"cpu_ms_per_frame_chunk{chunk}"] = 1000 * (time.process_time() - cpu0) / frames
        out[f"events_chunk{chunk}"] = float(n_events)
    return out


def calibration_difference(ds: Any) -> dict[str, float]:
    """Online joint centres (trial constants measured causally over the first
    ``settings.online_calibration`` s, chunks of 1 s) against the offline ones (constants
    over the whole recording): distances in mm over every joint and frame."""
    import kinelab
    from kinelab.joint_centres.plan import joint_plan
    from kinelab.settings import DEFAULTS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        offline = kinelab.joint_centres(ds)["position"].values
    rate, units = float(ds.attrs["rate"]), str(ds.attrs["units"])
    plan = joint_plan(
        [str(m) for m in ds["marker"].values],
        units=units,
        attrs=ds.attrs,
        calibration=int(round(DEFAULTS.online_calibration * rate)),
    )
    x = ds["position"].values
    chunk = int(round(rate))
    online = np.empty_like(offline)
    for k in range(0, x.shape[0], chunk):
        plan.calibrate(x[k : k + chunk])
        online[k : k + chunk] = plan(x[k : k + chunk])
    d = np.linalg.norm(online - offline, axis=-1) * (1.0 if units == "mm" else 1000.0)
    d = d[np.isfinite(d)]
    return {
        "model": plan.joint_model,
        "duration_s": x.shape[0] / rate,
        "median_mm": float(np.median(d)),
        "p99_mm": float(np.percentile(d, 99)),
        "max_mm": float(np.max(d)),
    }


def synthetic(seeds: int) -> dict[str, Any]:
    rows = []
    lat, end_err, pos_err = [], [], []
    for seed in range(100, 100 + seeds):
        ds, reaches = separate_reaches(seed)
        events = run_online(ds, chunk=1)
        s = score_reaches(events, reaches)
        agree = offline_agreement(ds, run_online(ds, chunk=1, placement="crossing"))
        lat += s["latencies"]
        end_err += s["end_errors"]
        pos_err += s["point_errors"]
        rows.append({**{k: v for k, v in s.items() if not isinstance(v, list)}, "agree": agree})
    return {
        "per_seed": rows,
        "start_f1_min": min(r["start_f1"] for r in rows),
        "agreement_f1_min": min(r["agree"]["f1"] for r in rows),
        "peak_latency_median": float(np.median(lat)),
        "end_time_mae": float(np.mean(end_err)),
        "end_point_error_median": float(np.median(pos_err)),
        "n_reaches": len(lat),
    }


def real(folder: Path) -> dict[str, Any] | None:
    from kinelab.settings import DEFAULTS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        runs = vmci_runs(folder)
    if not runs:
        return None
    per_subject: dict[str, dict[str, list]] = {}
    for name, ds, labels in runs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # predictions from the kinematics alone (the README's table; the landing sites
            # of the default are measured by benchmarks/online_landing.py)
            events = run_online(ds, chunk=1, landing="kinematic")
            s = score_labelled(ds, events, labels)
            adaptive = score_labelled(
                ds, run_online(ds, chunk=1, prediction="adaptive", landing="kinematic"), labels
            )
            agree = offline_agreement(ds, run_online(ds, chunk=1, placement="crossing"))
            # the default (onset placement) against offline onset placement, fixed thresholds
            onset = offline_agreement(
                ds, events, extrema=_OFFLINE_ONSET, rest_speed=0.05, min_distance=0.02
            )
            flank_events = run_online(ds, chunk=1, placement="flank")
            flank = offline_agreement(
                ds, flank_events, extrema=_OFFLINE_ONSET, rest_speed=0.05, min_distance=0.02
            )
            flank_labels = score_labelled(ds, flank_events, labels)
            # the same, with the offline default's brief-stop rule (min_pause): a stop
            # shorter than it is one boundary at its middle offline, two online
            pause = {**_OFFLINE_ONSET, "min_pause": DEFAULTS.min_pause}
            flank_pause = offline_agreement(
                ds, flank_events, extrema=pause, rest_speed=0.05, min_distance=0.02
            )
        acc = per_subject.setdefault(name.split("_")[0], {k: [] for k in _REAL_KEYS})
        acc["adaptive_end_errors"] += adaptive["end_errors"]
        acc["adaptive_point_errors"] += adaptive["point_errors"]
        acc["agree_onset"].append(onset["f1"])
        acc["agree_flank"].append(flank["f1"])
        acc["agree_flank_pause"].append(flank_pause["f1"])
        acc["flank_f1_83ms"].append(flank_labels["start_f1_83ms"])
        for k in (
            "latencies",
            "end_errors",
            "point_errors",
            "bell_end_errors",
            "bell_point_errors",
        ):
            acc[k] += s[k]
        acc["start_f1_83ms"].append(s["start_f1_83ms"])
        acc["start_f1_200ms"].append(s["start_f1_200ms"])
        acc["agree"].append(agree["f1"])
    out = {}
    for subject, acc in per_subject.items():
        out[subject] = {
            "runs": len(acc["agree"]),
            "start_f1_83ms": float(np.mean(acc["start_f1_83ms"])),
            "start_f1_200ms": float(np.mean(acc["start_f1_200ms"])),
            "peak_latency_median": float(np.median(acc["latencies"])),
            "end_time_mae": float(np.mean(acc["end_errors"])),
            "end_point_error_median": float(np.median(acc["point_errors"])),
            "bell_end_time_mae": float(np.mean(acc["bell_end_errors"])),
            "bell_end_point_error_median": float(np.median(acc["bell_point_errors"])),
            "agreement_f1_mean": float(np.mean(acc["agree"])),
            "agreement_f1_min": float(np.min(acc["agree"])),
            "agreement_onset_f1_mean": float(np.mean(acc["agree_onset"])),
            "agreement_flank_f1_mean": float(np.mean(acc["agree_flank"])),
            "agreement_flank_f1_min": float(np.min(acc["agree_flank"])),
            "agreement_flank_pause_f1_mean": float(np.mean(acc["agree_flank_pause"])),
            "flank_start_f1_83ms": float(np.mean(acc["flank_f1_83ms"])),
            "adaptive_end_time_mae": float(np.mean(acc["adaptive_end_errors"])),
            "adaptive_end_point_error_median": float(np.median(acc["adaptive_point_errors"])),
        }
    by_subject: dict[str, list] = {}
    for run in runs:
        by_subject.setdefault(run[0].split("_")[0], []).append(run)
    for subject, items in by_subject.items():
        out[subject]["session"] = session_scores(items)
    return out


def session_scores(items: list) -> dict[str, dict[str, float]]:
    """Both predictions over one subject's runs streamed one after another (2 s apart).

    The adaptive shape then learns from every earlier run's bells, not only the 5-9 of a
    run; scored per run against its labels as :func:`real`, pooled, and over the later
    half of the runs alone (where most has been learnt).
    """
    ds, placed = session(items)
    out = {}
    for prediction in ("minimum-jerk", "adaptive"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # the kinematic landing point: what the learnt shape alone does (the README's
            # rows; benchmarks/online_landing.py measures the landing sites)
            events = run_online(ds, chunk=10, prediction=prediction, landing="kinematic")
            end, point, late_end, late_point = [], [], [], []
            for k, (offset, (_, run, labels)) in enumerate(placed):
                duration = run.sizes["time"] / float(run.attrs["rate"])
                s = score_labelled(run, shifted(events, offset, duration), labels)
                end += s["end_errors"]
                point += s["point_errors"]
                if k >= len(placed) // 2:
                    late_end += s["end_errors"]
                    late_point += s["point_errors"]
        peaks = [e for e in events if e["type"] == "peak" and e["joint"] == "RHand"]
        out[prediction] = {
            "end_time_mae": float(np.mean(end)),
            "end_point_error_median": float(np.median(point)),
            "later_runs_end_time_mae": float(np.mean(late_end)),
            "later_runs_end_point_error_median": float(np.median(late_point)),
            "deceleration_ratio_last": float(peaks[-1]["deceleration_ratio"]),
            "distance_ratio_last": float(peaks[-1]["distance_ratio"]),
        }
    return out


_REAL_KEYS = (
    "latencies",
    "end_errors",
    "point_errors",
    "bell_end_errors",
    "bell_point_errors",
    "start_f1_83ms",
    "start_f1_200ms",
    "agree",
    "agree_onset",
    "agree_flank",
    "agree_flank_pause",
    "flank_f1_83ms",
    "adaptive_end_errors",
    "adaptive_point_errors",
)
#: Offline extrema settings of the online default (onset placement, with the paper's fixed
#: thresholds, Osaki's merging, no pause rule and no knees, as online).
_OFFLINE_ONSET = {"placement": "onset", "merge": "osaki", "min_pause": 0.0, "knee_level": 0.0}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--minutes", type=float, nargs="+", default=[10.0], help="the longest <= 10 is used"
    )
    parser.add_argument("--frames", type=int, default=3000)
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--no-real", action="store_true")
    args = parser.parse_args(argv)
    args.minutes = min(10.0, max(args.minutes))
    report: dict[str, Any] = {"loadavg": os.getloadavg()[0]}

    path = long_file(args.minutes)
    duration = args.minutes * 60.0
    out = DATA / "bench_online_events.jsonl"
    offline_dir = DATA / "bench_online_segment"
    t_offline, cpu_offline = whole_process(["segment", str(path), "--out", str(offline_dir)])
    # the default chunk: settings.replay_chunk (1 s) of frames
    t_replay, cpu_replay = whole_process(["stream", str(path), "--replay", "--out", str(out)])
    n_events = sum(1 for _ in out.open())
    report["replay"] = {
        "file": path.name,
        "duration_s": duration,
        "stream_replay_s": t_replay,
        "stream_replay_cpu_s": cpu_replay,
        "realtime_factor": duration / t_replay,
        "realtime_factor_cpu": duration / cpu_replay,
        "segment_offline_s": t_offline,
        "segment_offline_cpu_s": cpu_offline,
        "replay_over_offline": t_replay / t_offline,
        "events": n_events,
    }
    print(
        table(
            [
                [
                    "kinelab segment (offline baseline)",
                    f"{t_offline:.1f}",
                    f"{duration / t_offline:.0f}x",
                    f"{cpu_offline:.1f}",
                    f"{duration / cpu_offline:.0f}x",
                ],
                [
                    "kinelab stream --replay (default: 1 s chunks)",
                    f"{t_replay:.1f}",
                    f"{duration / t_replay:.0f}x",
                    f"{cpu_replay:.1f}",
                    f"{duration / cpu_replay:.0f}x",
                ],
            ],
            [
                f"{args.minutes:g} min, 39 markers, {RATE:g} Hz, whole process",
                "wall s",
                "real time",
                "CPU s",
                "real time (CPU)",
            ],
        )
    )
    pf = per_frame(args.frames)
    report["per_frame"] = pf
    print()
    print(
        table(
            [
                [
                    f"push, {c} frame{'s' if c > 1 else ''} at a time",
                    f"{pf[f'ms_per_frame_chunk{c}']:.3f}",
                    f"{pf[f'cpu_ms_per_frame_chunk{c}']:.3f}",
                    f"{pf[f'cpu_ms_per_frame_chunk{c}'] / 10.0:.3f}",
                ]
                for c in (1, 10)
            ],
            [
                f"{int(pf['joints'])} joints, 100 Hz",
                "ms/frame",
                "CPU ms/frame",
                "CPU / frame period",
            ],
        )
    )

    import kinelab
    from kinelab.settings import DEFAULTS

    calib = {"synthetic PiG, " + path.name: calibration_difference(kinelab.load(path))}
    tennis = args.data / "kineticstoolkit" / "kinematics_tennis_serve.c3d"
    if tennis.exists():
        calib["real PiG, " + tennis.name] = calibration_difference(kinelab.load(tennis))
    report["calibration"] = calib
    print()
    print(
        table(
            [
                [
                    f"{name} ({v['duration_s']:.0f} s)",
                    f"{v['median_mm']:.3f}",
                    f"{v['p99_mm']:.3f}",
                    f"{v['max_mm']:.3f}",
                ]
                for name, v in calib.items()
            ],
            [
                "online joint centres vs offline (constants over the first 10 s)",
                "median mm",
                "p99 mm",
                "max mm",
            ],
        )
    )

    syn = synthetic(args.seeds)
    report["synthetic"] = syn
    print()
    print(
        table(
            [
                ["start F1 at +-83 ms (worst seed)", f"{syn['start_f1_min']:.3f}", ">= 0.95"],
                [
                    "peak event after the true peak (median)",
                    f"{1000 * syn['peak_latency_median']:.0f} ms",
                    "<= 60 ms",
                ],
                [
                    "predicted end time error (MAE)",
                    f"{1000 * syn['end_time_mae']:.0f} ms",
                    "<= 40 ms",
                ],
                [
                    "predicted end point error / amplitude (median)",
                    f"{100 * syn['end_point_error_median']:.1f} %",
                    "<= 10 %",
                ],
                [
                    "agreement with offline segment, F1 +-100 ms (worst)",
                    f"{syn['agreement_f1_min']:.3f}",
                    ">= 0.95",
                ],
            ],
            [
                f"synthetic separate reaches ({syn['n_reaches']} reaches, {args.seeds} seeds)",
                "online",
                "goal",
            ],
        )
    )
    if not args.no_real:
        r = real(args.data / "vMCI_segmentation")
        report["real"] = r
        print()
        if r is None:
            print(f"real labelled reaches skipped: {args.data / 'vMCI_segmentation'} is absent")
        else:
            rows = []
            for subject, v in r.items():
                rows.append(
                    [
                        f"{subject} ({v['runs']} runs)",
                        f"{v['start_f1_83ms']:.2f} / {v['start_f1_200ms']:.2f}",
                        f"{1000 * v['peak_latency_median']:.0f}",
                        f"{1000 * v['end_time_mae']:.0f} / {1000 * v['bell_end_time_mae']:.0f}"
                        f" ({1000 * v['adaptive_end_time_mae']:.0f})",
                        f"{100 * v['end_point_error_median']:.0f}"
                        f" / {100 * v['bell_end_point_error_median']:.0f}"
                        f" ({100 * v['adaptive_end_point_error_median']:.0f})",
                        f"{v['agreement_f1_mean']:.3f} ({v['agreement_f1_min']:.3f})",
                        f"{v['agreement_onset_f1_mean']:.3f}",
                        f"{v['agreement_flank_f1_mean']:.3f} ({v['agreement_flank_f1_min']:.3f})"
                        f" / {v['flank_start_f1_83ms']:.2f}",
                    ]
                )
            print(
                table(
                    rows,
                    [
                        "vMCI labelled reaches",
                        "start F1 83/200 ms",
                        "peak lat. ms",
                        "end MAE ms label/bell (adaptive)",
                        "end pt % label/bell (adaptive)",
                        "agree F1 crossing mean (min)",
                        "agree F1 onset",
                        "flank: agree F1 mean (min) / start F1 83",
                    ],
                )
            )
            for subject, v in r.items():
                print(
                    f"{subject}: flank vs offline onset placement with the brief-stop rule "
                    f"(min_pause {DEFAULTS.min_pause:g} s), F1 +-100 ms: "
                    f"{v['agreement_flank_pause_f1_mean']:.3f} (without: "
                    f"{v['agreement_flank_f1_mean']:.3f})"
                )
            rows = []
            for subject, v in r.items():
                for prediction, w in v["session"].items():
                    rows.append(
                        [
                            f"{subject} ({v['runs']} runs), {prediction}",
                            f"{1000 * w['end_time_mae']:.0f}"
                            f" / {100 * w['end_point_error_median']:.1f}",
                            f"{1000 * w['later_runs_end_time_mae']:.0f}"
                            f" / {100 * w['later_runs_end_point_error_median']:.1f}",
                            f"{w['deceleration_ratio_last']:.2f} / {w['distance_ratio_last']:.2f}",
                        ]
                    )
            print()
            print(
                table(
                    rows,
                    [
                        "vMCI runs streamed one after another",
                        "end MAE ms / end pt %",
                        "later half of the runs",
                        "shape at the last peak",
                    ],
                )
            )
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_online.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

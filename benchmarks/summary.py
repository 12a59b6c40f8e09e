"""One table of every speed ratio that ``make bench`` measured, with the machine's core count.

Usage::

    python benchmarks/summary.py

Reads what the benchmarks wrote to benchmarks/_results/ (bench_import.json,
bench_segment.json, bench_figures.json, bench_viewer_fps.json, bench_online.json; a
missing one is said, not guessed) and prints each ratio with its goal and the 1-minute load
average when it was measured: ratios are same-run medians, but a loaded machine still
shifts them, so the load is part of the number.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make `benchmarks` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS, table  # noqa: E402


def _read(name: str) -> Any:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.exists() else None


def _load(report: dict[str, Any]) -> str:
    load = report.get("loadavg")
    return f"{load:.1f}" if isinstance(load, int | float) else "?"


def rows() -> tuple[list[list[str]], list[str]]:
    """The table's rows and the notes on what is missing."""
    out: list[list[str]] = []
    missing: list[str] = []
    imports = _read("bench_import.json")
    if imports:
        for name in ("import kinelab", "from kinelab import segment"):
            st = imports["statements"][name]
            goal = "<= 1.2" if name == "import kinelab" else ""
            out.append([f"{name} vs import xarray", "", f"{st['ratio']:.2f}", goal, _load(imports)])
    else:
        missing.append("bench_import.json (python benchmarks/bench_import.py)")
    segment = _read("bench_segment.json")
    if segment:
        for r in segment:
            minutes = f"{r['minutes']:g}"
            goal = "<= 1.0" if r["minutes"] <= 10 else "<= 0.55"
            load = _load(r)
            out.append(
                [
                    "segment vs one sosfiltfilt pass",
                    minutes,
                    f"{r['segment_ratio']:.2f}",
                    goal,
                    load,
                ]
            )
            memory = r["segment_peak_mb"] / r["position_mb"]
            mem_goal = "< 1" if r["minutes"] >= 30 else ""  # the memory goal is a 60-min one
            out.append(
                ["segment peak memory vs positions", minutes, f"{memory:.2f}", mem_goal, load]
            )
    else:
        missing.append("bench_segment.json (python benchmarks/bench_segment.py)")
    figures = _read("bench_figures.json")
    if figures:
        out.append(
            ["segment --figures vs segment (30-s sample)", "", f"{figures['ratio']:.2f}", "<= 3"]
            + [_load(figures)]
        )
    else:
        missing.append("bench_figures.json (python benchmarks/bench_figures.py)")
    fps = _read("bench_viewer_fps.json")
    if fps:
        out.append(
            ["viewer frames/s playing vs empty page (2 min, 39 markers)", "2"]
            + [f"{fps['ratio']:.2f}", f">= {fps['goal_fps'] / 60:.2f}", _load(fps)]
        )
    else:
        missing.append("bench_viewer_fps.json (python benchmarks/bench_viewer_fps.py)")
    online = _read("bench_online.json")
    replay = (online or {}).get("replay")
    if replay:
        load = _load(online)
        minutes = f"{replay['duration_s'] / 60:g}"
        what = "online replay vs offline segment (whole processes)"
        out.append([what, minutes, f"{replay['replay_over_offline']:.2f}", "", load])
        what = "online replay, times real time (wall clock)"
        out.append([what, minutes, f"{replay['realtime_factor']:.0f}", ">= 100", load])
        if "realtime_factor_cpu" in replay:
            what = "online replay, times real time (CPU time: an idle machine's wall clock)"
            out.append([what, minutes, f"{replay['realtime_factor_cpu']:.0f}", ">= 100", load])
        per_frame = online.get("per_frame") or {}
        for chunk in (1, 10):
            key = f"cpu_ms_per_frame_chunk{chunk}"
            if key in per_frame:
                what = f"online CPU ms per frame, {int(per_frame['joints'])} joints, chunk {chunk}"
                out.append([what, "", f"{per_frame[key]:.3f}", "<= 1", load])
    else:
        missing.append("bench_online.json (python benchmarks/bench_online.py)")
    return out, missing


def main() -> int:
    table_rows, missing = rows()
    load_now = os.getloadavg()[0]
    print(f"\nkinelab speed summary: {os.cpu_count()} cores, load average now {load_now:.1f}")
    if table_rows:
        print(table(table_rows, ["ratio", "minutes", "measured", "goal", "load"]))
    for name in missing:
        print(f"not measured: {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

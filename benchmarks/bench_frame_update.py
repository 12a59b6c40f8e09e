"""Time one frame of the attention-point animation: AttentionAnimator.update(i) + draw.

Usage (from the repository root)::

    python benchmarks/bench_frame_update.py [--frames 100] [--joints 40]

Builds a synthetic result with 40 joints (the synthetic dancer's 20 joint centres plus a
jittered copy standing 0.8 m to its left, each copy with its own skeleton), segments it
with the real pipeline, and reports the median time per frame of

- ``update(i) + figure.canvas.draw()`` — the animation as exported (goal: <= 20 ms);
- the same with ``style="axes"`` (matplotlib's 3-D axes and ticks);
- baseline "redraw only": ``figure.canvas.draw()`` of the same figure without update;
- baseline "rebuild": clearing the 3-D axes and creating the stick figure's artists from
  scratch every frame (what a naive animation does), then drawing;
- a re-segmentation shown by the notebook player: ``AttentionAnimator.set_result`` (new
  highlight arrays and timeline bars, same figure and artists) + draw, against building a
  new ``AttentionAnimator`` in a new figure + draw (what the player did before);

as wall-clock and CPU time of this process (``time.process_time``; on a shared, loaded
machine the wall clock also counts time spent waiting for the CPU), with the CPU-time
ratio of each to the "redraw only" baseline measured in the same run. The numbers are also
written to ``benchmarks/_results/bench_frame_update.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

if __package__ in (None, ""):  # run as a script: make `benchmarks` and `kinelab` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks._common import RESULTS  # noqa: E402
from kinelab.model.positions import make_positions  # noqa: E402
from kinelab.model.skeleton import Skeleton  # noqa: E402
from kinelab.pipeline import segment  # noqa: E402
from kinelab.synthetic.dancer import synthetic_dancer  # noqa: E402
from kinelab.viz.animation import AttentionAnimator  # noqa: E402


def forty_joint_result(n_joints: int = 40, duration: float = 10.0, seed: int = 1):
    """A segmentation with ``n_joints`` joints: dancer joint centres + jittered copies."""
    rec = synthetic_dancer(duration=duration, seed=seed)
    base = rec.joint_centres
    names = [str(m) for m in base["marker"].values]
    xyz = base["position"].values  # mm
    rng = np.random.default_rng(seed)
    copies, labels = [xyz], list(names)
    edges = list(Skeleton.from_attr(base.attrs["skeleton_edges"]).edges)
    k = 1
    while len(labels) < n_joints:
        shift = np.array([-800.0 * k, 0.0, 0.0])
        jitter = rng.normal(0.0, 2.0, xyz.shape)
        copies.append(xyz + shift + jitter)
        labels += [f"{n}_{k}" for n in names]
        edges += [(f"{a}_{k}", f"{b}_{k}") for a, b in edges[: len(names) - 1]]
        k += 1
    data = np.concatenate(copies, axis=1)[:, :n_joints]
    labels = labels[:n_joints]
    keep = set(labels)
    edges = [(a, b) for a, b in edges if a in keep and b in keep]
    ds = make_positions(
        data,
        labels,
        rate=float(base.attrs["rate"]),
        units="mm",
        source=f"benchmark: {n_joints} joints",
        format="synthetic",
        attrs={"kind": "joints", "skeleton_edges": Skeleton(edges).to_attr()},
    )
    return segment(ds)


def _median_ms(func, frames: int) -> tuple[float, float]:
    """Median wall-clock and CPU (this process) milliseconds per call."""
    func(0)  # warm up caches (fonts, paths)
    wall, cpu = [], []
    for i in range(frames):
        w0, c0 = time.perf_counter(), time.process_time()
        func(i)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--joints", type=int, default=40)
    args = parser.parse_args()

    result = forty_joint_result(args.joints)
    anim = AttentionAnimator(result, fps=25)
    frames = min(args.frames, anim.n_frames)
    # spread the frames over the recording so that moving and resting poses both count
    order = np.linspace(0, anim.n_frames - 1, frames).astype(int)
    canvas = anim.figure.canvas

    def animated(i: int) -> None:
        anim.update(int(order[i % frames]))
        canvas.draw()

    t_anim = _median_ms(animated, frames)
    t_redraw = _median_ms(lambda i: canvas.draw(), frames)

    axes_anim = AttentionAnimator(result, fps=25, style="axes")

    def animated_axes(i: int) -> None:
        axes_anim.update(int(order[i % frames]))
        axes_anim.figure.canvas.draw()

    t_axes = _median_ms(animated_axes, frames)

    # naive: rebuild the stick figure's artists every frame on an identical figure
    naive = AttentionAnimator(result, fps=25)
    ax = naive.ax
    limits = (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())
    bones, points = naive._bones, naive._points

    def rebuilt(i: int) -> None:
        f = int(order[i % frames])
        ax.cla()
        ax.set_axis_off()
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
        ax.set_zlim(*limits[2])
        ax.view_init(elev=naive.elev, azim=naive.azim)
        xs, ys, zs = bones[f]
        for e in range(0, xs.size, 3):
            ax.plot(xs[e : e + 2], ys[e : e + 2], zs[e : e + 2], color="0.35", lw=1.8)
        ax.scatter(*points[f], s=naive.sizes[f], c=naive.colours[f], depthshade=False)
        naive.figure.canvas.draw()

    t_rebuild = _median_ms(rebuilt, frames)

    # a re-segmentation: alternate between two rules' results of the same joints
    other = segment(result.joints, rule="none")
    swaps = max(3, min(10, frames // 10))
    reused = AttentionAnimator(result, fps=25)

    def swap(i: int) -> None:
        reused.set_result(other if i % 2 == 0 else result)
        reused.figure.canvas.draw()

    def fresh(i: int) -> None:
        AttentionAnimator(other if i % 2 == 0 else result, fps=25).figure.canvas.draw()

    t_swap = _median_ms(swap, swaps)
    t_fresh = _median_ms(fresh, swaps)

    width, height = canvas.get_width_height()
    print(
        f"kinelab frame update benchmark: {len(result.joint_names)} joints, "
        f"{len(result.skeleton.edges)} bones, {int(result.bells['kept'].sum())} kept bells, "
        f"{frames} frames, figure {width}x{height} px, matplotlib {matplotlib.__version__}"
    )
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")
    rows = [
        ("update + draw (style='floor', default)", t_anim),
        ("update + draw (style='axes')", t_axes),
        ("baseline: redraw only, no update", t_redraw),
        ("baseline: rebuild artists every frame + draw", t_rebuild),
        ("re-segmentation: set_result + draw", t_swap),
        ("re-segmentation: new AttentionAnimator + draw", t_fresh),
    ]
    print(f"  {'median per frame':<46s} {'wall ms':>8s} {'CPU ms':>8s}  CPU ratio to redraw-only")
    for label, (wall, cpu) in rows:
        print(f"  {label:<46s} {wall:8.2f} {cpu:8.2f}  x{cpu / t_redraw[1]:5.2f}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    wall, cpu = t_anim
    verdict = "meets" if cpu <= 20.0 else "MISSES"
    RESULTS.mkdir(parents=True, exist_ok=True)
    report = {
        "joints": len(result.joint_names),
        "frames": frames,
        "figure_px": [width, height],
        "matplotlib": matplotlib.__version__,
        "load_average_1min": load,
        "ms_per_frame": {label: {"wall": w, "cpu": c} for label, (w, c) in rows},
        "goal_ms": 20.0,
        "meets_goal": cpu <= 20.0,
    }
    (RESULTS / "bench_frame_update.json").write_text(json.dumps(report, indent=1))
    print(
        f"goal <= 20 ms per frame update: {verdict} ({cpu:.1f} ms CPU, {wall:.1f} ms wall; "
        f"1-min load average {load:.2f} on {os.cpu_count()} CPUs: wall time includes "
        "waiting for other processes)"
    )


if __name__ == "__main__":
    main()

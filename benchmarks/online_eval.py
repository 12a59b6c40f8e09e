"""Scoring the online segmenter: synthetic reaches with known truth, real labelled reaches.

Shared by ``benchmarks/bench_online.py`` and ``tests/test_online.py``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from kinelab import OnlineSegmenter, segment
from kinelab.synthetic.reaches import Reach, reach_positions, score_boundaries


def separate_reaches(
    seed: int,
    *,
    n: int = 12,
    rate: float = 100.0,
    noise: float = 0.0005,
    joints: Sequence[str] = ("RHand", "Head"),
) -> tuple[Any, list[Reach]]:
    """A recording of ``n`` separate minimum-jerk reaches of RHand (random, seeded).

    Durations 0.4-1.2 s, distances 0.1-0.5 m in random directions, pauses 0.4-1.0 s; the
    other joints stay still. Returns (dataset in m, reaches).
    """
    rng = np.random.default_rng(seed)
    t = 0.6 + rng.uniform(0, 0.3)
    reaches = []
    for _ in range(n):
        dur = float(rng.uniform(0.4, 1.2))
        dist = float(rng.uniform(0.1, 0.5))
        d = rng.normal(size=3)
        d *= dist / np.linalg.norm(d)
        reaches.append(Reach(round(t, 4), dur, tuple(float(x) for x in d), ("RHand",)))
        t += dur + float(rng.uniform(0.4, 1.0))
    ds = reach_positions(reaches, rate=rate, joints=list(joints), noise=noise, seed=seed)
    return ds, reaches


def target_reaches(
    seed: int,
    *,
    n: int = 16,
    targets: int = 4,
    scatter: float = 0.01,
    rate: float = 100.0,
    noise: float = 0.0005,
) -> tuple[Any, list[Reach]]:
    """Separate minimum-jerk RHand reaches among a task's few fixed targets (random, seeded).

    ``targets`` points in a 0.6 m cube, at least 0.1 m apart; each reach goes from where
    the hand is to another target, plus ``scatter`` m of Gaussian scatter per axis.
    Durations 0.4-1.2 s, pauses 0.4-1.0 s. Returns (dataset in m, reaches), the hand
    starting at ``(0, 0, 1)`` (as :func:`score_reaches` assumes), on the first target.
    """
    rng = np.random.default_rng(seed)
    origin = np.array([0.0, 0.0, 1.0])
    sites = [origin]
    while len(sites) < targets:
        p = origin + rng.uniform(-0.3, 0.3, size=3)
        if min(np.linalg.norm(p - q) for q in sites) >= 0.1:
            sites.append(p)
    here, at, t = origin.copy(), 0, 0.6 + rng.uniform(0, 0.3)
    reaches = []
    for _ in range(n):
        at = int(rng.choice([k for k in range(targets) if k != at]))
        goal = sites[at] + rng.normal(scale=scatter, size=3)
        dur = float(rng.uniform(0.4, 1.2))
        d = goal - here
        reaches.append(Reach(round(t, 4), dur, tuple(float(x) for x in d), ("RHand",)))
        here = here + d
        t += dur + float(rng.uniform(0.4, 1.0))
    ds = reach_positions(reaches, rate=rate, joints=["RHand", "Head"], noise=noise, seed=seed)
    return ds, reaches


def arc_reaches(seed: int, n: int = 8, rate: float = 100.0, noise: float = 0.0005):
    """Separate reaches of RHand along circular arcs (radius 0.1-0.3 m, 30-120 degrees),
    minimum-jerk along the arc; (dataset in m, [(start s, end s, start point, end point)])."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, n * 2.2 + 1.5, 1 / rate)
    x = np.zeros((t.size, 3)) + (0.0, 0.0, 1.0)
    here, t0, truth = x[0].copy(), 0.7, []
    for _ in range(n):
        dur, radius = rng.uniform(0.5, 1.2), rng.uniform(0.1, 0.3)
        angle = np.radians(rng.uniform(30.0, 120.0))
        e1, e2 = rng.normal(size=3), rng.normal(size=3)
        e1 /= np.linalg.norm(e1)
        e2 -= (e2 @ e1) * e1
        e2 /= np.linalg.norm(e2)
        s = np.clip((t - t0) / dur, 0.0, 1.0)
        theta = angle * s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
        arc = (
            here
            - radius * e1
            + radius * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)
        )
        x[t >= t0] = arc[t >= t0]
        truth.append((t0, t0 + dur, here.copy(), arc[-1].copy()))
        here, t0 = arc[-1].copy(), t0 + dur + rng.uniform(0.5, 1.0)
    ds = reach_positions([Reach(0.5, 0.5, (0.1, 0.0, 0.0))], rate=rate, joints=["RHand"])
    ds = ds.isel(time=slice(0, 1)).reindex(time=t, method="nearest")  # the dataset's layout
    out = x + np.random.default_rng(seed + 1).normal(0.0, noise, x.shape)
    ds["position"] = (ds["position"].dims, out[:, None, :], ds["position"].attrs)
    return ds, truth


def run_online(ds: Any, /, *, chunk: int = 1, **settings: Any) -> list[dict[str, Any]]:
    """All events of a dataset pushed through an :class:`OnlineSegmenter` in chunks."""
    seg = OnlineSegmenter.for_dataset(ds, **settings)
    x = ds["position"].values
    events: list[dict[str, Any]] = []
    for k in range(0, x.shape[0], chunk):
        events += seg.push(x[k : k + chunk])
    events += seg.close()
    return events


def of(events: Iterable[dict[str, Any]], kind: str, joint: str | None = None) -> list[dict]:
    return [e for e in events if e["type"] == kind and (joint is None or e["joint"] == joint)]


def score_reaches(
    events: list[dict[str, Any]], reaches: list[Reach], joint: str = "RHand", origin=None
) -> dict[str, float]:
    """Start F1 at ±83 ms, peak latency, predicted end time / end point errors."""
    starts = [e["time"] for e in of(events, "start", joint)]
    truth = [r.t0 for r in reaches]
    f1 = score_boundaries(starts, truth, 0.083)
    peaks = of(events, "peak", joint)
    lat, end_err, pos_err = [], [], []
    pos = np.asarray(origin if origin is not None else (0.0, 0.0, 1.0), dtype=float)
    ends = []
    for r in reaches:
        pos_end = pos + np.asarray(r.displacement)
        # the first peak event emitted inside the reach
        cands = [p for p in peaks if r.t0 <= p["time"] <= r.end]
        if cands:
            p = cands[0]
            lat.append(p["emitted_at"] - r.peak_time)
            end_err.append(abs(p["predicted_end"] - r.end))
            pos_err.append(
                np.linalg.norm(np.asarray(p["predicted_position"]) - pos_end) / r.distance
            )
        ends.append(r.end)
        pos = pos_end
    end_f1 = score_boundaries([e["time"] for e in of(events, "end", joint)], ends, 0.083)
    return {
        "start_f1": f1["f1"],
        "end_f1": end_f1["f1"],
        "n_reaches": len(reaches),
        "n_peaks": len(lat),
        "peak_latency_median": float(np.median(lat)) if lat else float("nan"),
        "end_time_mae": float(np.mean(end_err)) if end_err else float("nan"),
        "end_point_error_median": float(np.median(pos_err)) if pos_err else float("nan"),
        "latencies": lat,
        "end_errors": end_err,
        "point_errors": pos_err,
    }


def offline_agreement(
    ds: Any, events: list[dict[str, Any]], /, *, tolerance: float = 0.1, **settings: Any
) -> dict[str, float]:
    """Online start/end times against the offline bells' (same settings), pooled.

    Every bell on both sides (the online events are emitted for every bell; pruning only
    decides attention); boundaries at the recording's edges are left out.
    """
    # The online segmenter uses the paper's fixed thresholds (a live stream cannot calibrate
    # on the whole recording), so the offline reference runs with the same settings.
    settings = {"extrema": "paper", "rule": "paper", **settings}
    seg = segment(ds, **settings)
    kept = seg.bells
    found, ref = [], []
    matched = n_found = n_ref = 0
    for joint in seg.joint_names:
        rows = kept[kept["joint"] == joint]
        off_s, off_e = rows["start"].to_numpy(), rows["end"].to_numpy()
        on_s = [e["time"] for e in of(events, "start", joint)]
        on_e = [e["time"] for e in of(events, "end", joint) if e.get("kind") != "edge"]
        off_e = off_e[rows["end_kind"].to_numpy() != "edge"]
        off_s = off_s[rows["start_kind"].to_numpy() != "edge"]
        for a, b in ((on_s, off_s), (on_e, off_e)):
            sc = score_boundaries(a, b, tolerance)
            matched += sc["n_matched"]
            n_found += sc["n_found"]
            n_ref += sc["n_truth"]
        found += on_s + on_e
        ref += list(off_s) + list(off_e)
    p = matched / n_found if n_found else 1.0
    r = matched / n_ref if n_ref else 1.0
    return {
        "precision": p,
        "recall": r,
        "f1": 2 * p * r / (p + r) if p + r else 0.0,
        "n_online": n_found,
        "n_offline": n_ref,
    }


def vmci_runs(folder: Any, /) -> list[tuple[str, Any, Any]]:
    """The labelled vMCI pick-and-place runs in ``folder``: (name, dataset, labels)."""
    from pathlib import Path

    from kinelab import load
    from kinelab.evaluation import read_labelled_segments

    out = []
    for tsv in sorted(Path(folder).glob("subject*_run*.tsv")):
        labels = tsv.with_name(tsv.stem + "_manually_segmented.json")
        if labels.exists():
            out.append((tsv.stem, load(tsv), read_labelled_segments(labels)))
    return out


def session(runs: Sequence[tuple[str, Any, Any]], /, *, gap: float = 2.0) -> tuple[Any, list]:
    """Runs of one subject streamed one after another: (dataset, [(offset s, run), ...]).

    The markers every run has, in the first run's order; ``gap`` s of missing frames
    between runs (longer than ``max_gap``: every bell ends at an edge, the filter restarts;
    only the learnt bell shape carries over). Attrs of the first run.
    """
    import xarray as xr

    first = runs[0][1]
    rate = float(first.attrs["rate"])
    names = [m for m in first["marker"].values if all(m in r[1]["marker"].values for r in runs)]
    parts, placed, n = [], [], 0
    for run in runs:
        x = run[1]["position"].sel(marker=names).values
        placed.append((n / rate, run))
        parts += [x, np.full((int(round(gap * rate)),) + x.shape[1:], np.nan)]
        n += x.shape[0] + parts[-1].shape[0]
    x = np.concatenate(parts)
    ds = xr.Dataset(
        {"position": (first["position"].dims, x, dict(first["position"].attrs))},
        coords={"time": np.arange(x.shape[0]) / rate, "marker": names, "axis": first["axis"]},
        attrs=dict(first.attrs),
    )
    return ds, placed


def shifted(events: Iterable[dict[str, Any]], offset: float, duration: float) -> list[dict]:
    """The events that happened in ``[offset, offset + duration)`` s, times from ``offset``."""
    out = []
    for e in events:
        if offset - 1e-9 <= e["time"] < offset + duration:
            e = dict(e)
            for key in ("time", "emitted_at", "predicted_end", "start"):
                if key in e:
                    e[key] -= offset
            out.append(e)
    return out


def score_labelled(
    ds: Any, events: list[dict[str, Any]], labels: Any, /, *, joint: str = "RHand"
) -> dict[str, Any]:
    """Online events of one vMCI run against its hand labels (top-level segments).

    Truth per labelled segment (``top`` level: parents, not their ``_part``\\ s): start and
    end frame; the peak is the maximum of the offline (zero-phase) hand speed inside it;
    the end point is the hand's position at the labelled end; the amplitude its
    straight-line distance from the labelled start. The start F1 counts the starts of
    movements only: not of ``idle`` segments (the hand at rest: their start is a movement's
    end), nor of a segment that starts at the recording's first frame (its onset is not in
    the recording; the online segmenter calls it an edge).
    """
    from kinelab import joint_centres, speed

    rate = float(ds.attrs["rate"])
    first = int(ds.attrs.get("first_frame", 0))
    top = labels[~labels["label"].astype(str).str.endswith("_part")]
    joints = joint_centres(ds, model="vmci-arm")
    p = joints["position"].sel(marker=joint).values * (1e-3 if ds.attrs["units"] == "mm" else 1)
    v = speed(joints).sel(marker=joint).values
    t = joints["time"].values
    moves = top[(top["label"].astype(str) != "idle") & (top["start_frame"] > first)]
    starts = (moves["start_frame"].to_numpy() - first) / rate
    found = [e["time"] for e in of(events, "start", joint) if e.get("kind") != "edge"]
    f1 = score_boundaries(found, starts, 0.083)
    f1_200 = score_boundaries(found, starts, 0.2)
    peaks = of(events, "peak", joint)
    lat, end_err, pos_err = [], [], []
    a_all, b_all = top["start_frame"].to_numpy() - first, top["end_frame"].to_numpy() - first
    frames = zip(a_all, b_all, strict=True)
    for a, b in frames:
        a, b = int(max(a, 0)), int(min(b, len(t) - 1))
        if b - a < 3 or not np.isfinite(v[a : b + 1]).any():
            continue
        k = a + int(np.nanargmax(v[a : b + 1]))
        amp = float(np.linalg.norm(p[b] - p[a]))
        cands = [e for e in peaks if t[a] <= e["time"] <= t[b]]
        if not cands or not np.isfinite(amp) or amp < 0.02:
            continue
        e = min(cands, key=lambda c: abs(c["time"] - t[k]))  # the movement's main peak
        lat.append(e["emitted_at"] - t[k])
        end_err.append(abs(e["predicted_end"] - t[b]))
        pos_err.append(float(np.linalg.norm(np.asarray(e["predicted_position"]) - p[b])) / amp)
    # the same predictions against the bell they were made for: the offline (zero-phase)
    # bell of the hand holding the peak event, its end and the hand's position there
    bells = segment(ds, model="vmci-arm").bells
    bells = bells[bells["joint"] == joint]
    bell_end, bell_point = [], []
    for e in peaks:
        row = bells[(bells["start"] <= e["time"]) & (bells["end"] >= e["time"])]
        if row.empty:
            continue
        a, b = int(row["start_index"].iloc[0]), int(row["end_index"].iloc[0])
        amp = float(np.linalg.norm(p[b] - p[a]))
        if not np.isfinite(amp) or amp < 0.02:
            continue
        bell_end.append(abs(e["predicted_end"] - t[b]))
        bell_point.append(float(np.linalg.norm(np.asarray(e["predicted_position"]) - p[b])) / amp)
    return {
        "bell_end_errors": bell_end,
        "bell_point_errors": bell_point,
        "start_f1_83ms": f1["f1"],
        "start_f1_200ms": f1_200["f1"],
        "start_precision_83ms": f1["precision"],
        "start_recall_83ms": f1["recall"],
        "n_starts": int(len(starts)),
        "n_segments": int(len(top)),
        "n_scored": len(lat),
        "latencies": lat,
        "end_errors": end_err,
        "point_errors": pos_err,
    }

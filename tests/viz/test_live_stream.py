"""The live widget of a stream with no recording (kinelab.LiveAttention.for_stream)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("ipywidgets")
pytest.importorskip("anywidget")

import kinelab  # noqa: E402
from kinelab.errors import KinelabError  # noqa: E402
from kinelab.settings import DEFAULTS  # noqa: E402
from kinelab.viz.webgl import bundle_path, display_matrix  # noqa: E402

pytestmark = pytest.mark.skipif(
    not bundle_path().is_file(), reason="viewer bundle not built (make viewer)"
)

from kinelab.viz.widgets import LiveAttention  # noqa: E402

HOSTILE = "</script><img src=x onerror=alert(1)>"


def _drawn(live) -> np.ndarray:
    """The ``frames`` trait as positions (frames, points, 3), m in the display frame."""
    state = live.viewer.live
    return np.frombuffer(live.viewer.frames, "<f4").reshape(state["frames"], -1, 3)


def _y_up(ds):
    """The recording with its vertical on the data's y axis (display z is then data y)."""
    out = ds.copy(deep=True)
    out["position"].values = ds["position"].values[..., [1, 2, 0]]
    return out


@pytest.fixture(scope="module")
def dancer():
    return _y_up(kinelab.synthetic_dancer(duration=3.0, seed=4, gaps=0).positions)


def test_a_plug_in_gait_stream_is_drawn_from_its_labels_alone(dancer):
    """From the labels, rate and units only: the last frame drawn holds the joint centres
    (equal to the offline ones: the trial constants are measured over the whole 3 s) and
    the markers, in the display frame the offline viewer chooses (y up here)."""
    labels = [str(m) for m in dancer["marker"].values]
    seg = kinelab.OnlineSegmenter(labels, rate=100.0, units="mm")
    live = LiveAttention.for_stream(seg)
    payload = live.viewer.payload
    assert payload["live"] is True and payload["positions"] is None
    joints = kinelab.joint_centres(dancer)
    names = [str(j) for j in joints["marker"].values]
    assert payload["joints"][: len(names)] == names == seg.joints
    assert sorted(payload["joints"][len(names) :]) == sorted(labels)  # the markers too
    assert payload["prop"] == [False] * len(names) + [True] * len(labels)
    edges = {(payload["joints"][a], payload["joints"][b]) for a, b in payload["edges"]}
    assert ("Pelvis", "Thorax") in edges and ("RElbow", "RWrist") in edges
    x = dancer["position"].values
    for k in range(0, len(x), 7):
        live.push(x[k : k + 7])
    live.flush()
    matrix = display_matrix(kinelab.segment(dancer))
    assert not np.allclose(matrix, np.eye(3))  # y up: a real change of frame
    assert np.array_equal(live._scene.matrix, matrix)
    assert live.viewer.live["axes"] == ["z", "x", "y"]
    drawn = _drawn(live)
    assert drawn.shape == (31, len(names) + len(labels), 3)  # 0.3 s of trail at 100 Hz
    centres = joints["position"].values[-1] / 1000.0 @ matrix.T
    assert np.abs(drawn[-1, : len(names)] - centres).max() < 1e-6  # m (float32)
    order = [labels.index(m) for m in payload["joints"][len(names) :]]
    assert np.abs(drawn[-1, len(names) :] - x[-1, order] / 1000.0 @ matrix.T).max() < 1e-6
    # the trail: the frames before, oldest first (the markers: the joints of a frame are
    # those of the trial constants measured up to its push, causal)
    earlier = x[-31, order] / 1000.0 @ matrix.T
    assert np.abs(drawn[0, len(names) :] - earlier).max() < 1e-6


def _reach(hand="RHand", **kw):
    from kinelab.synthetic.reaches import Reach, reach_positions

    ds = reach_positions(
        [Reach(0.5, 0.8, (0.3, 0.1, 0.0), (hand,))], joints=["Head", hand], noise=0.0005
    )
    seg = kinelab.OnlineSegmenter([str(m) for m in ds["marker"].values], rate=100.0,
                                  units="m", model="markers")  # fmt: skip
    return ds, LiveAttention.for_stream(seg, **kw)


def _run(live, frames, chunk):
    """Push ``chunk`` frames at a time; per push (events, state sent or None, frame index)."""
    steps = []
    for k in range(0, len(frames), chunk):
        before = live.updates
        events = live.push(frames[k : k + chunk])
        sent = dict(live.viewer.live) if live.updates > before else None
        if sent is not None:
            sent["drawn"] = _drawn(live)
        steps.append((events, sent, min(k + chunk, len(frames)) - 1))
    return steps


def test_crosses_appear_after_the_peak_and_vanish_at_the_end():
    ds, live = _reach()
    frames = ds["position"].values
    steps = _run(live, frames, chunk=3)
    types = [[e["type"] for e in events if e["joint"] == "RHand"] for events, _, _ in steps]
    at_peak = next(k for k, t in enumerate(types) if "peak" in t)
    at_end = next(k for k, t in enumerate(types) if "end" in t)
    peak = next(e for e in steps[at_peak][0] if e["type"] == "peak")
    sent = [(k, s) for k, (_, s, _) in enumerate(steps) if s is not None]
    matrix = live._scene.matrix  # as the offline viewer's (two points: their widest axis up)
    assert np.array_equal(matrix, display_matrix(kinelab.segment(ds)))
    for k, state in sent:
        crosses = state["predictions"]["joint"]
        assert crosses == ([1] if at_peak <= k < at_end else []), k  # RHand: point 1
        # every update draws the last frame pushed, in the display frame
        last = steps[k][2]
        assert state["time"] == pytest.approx(last / 100.0)
        assert np.abs(state["drawn"][-1] - frames[last] @ matrix.T).max() < 1e-6
        if crosses:
            where = np.asarray(state["predictions"]["position"][0])
            expected = matrix @ np.asarray(peak["predicted_position"])
            assert np.abs(where - expected).max() < 1e-4
            assert state["predictions"]["predicted_end"] == [round(peak["predicted_end"], 4)]
    assert any(at_peak <= k < at_end for k, _ in sent)
    # the prediction lands near the true end (0.3, 0.2, 1.0) m at about 1.3 s
    assert np.linalg.norm(np.asarray(peak["predicted_position"]) - [0.3, 0.2, 1.0]) < 0.03
    assert abs(peak["predicted_end"] - 1.3) < 0.05
    assert live.active == {} and live.viewer.live["predictions"]["joint"] == []


def test_the_bell_in_progress_is_sent_from_its_start_to_its_end():
    ds, live = _reach()
    steps = _run(live, ds["position"].values, chunk=5)
    started = next(k for k, (ev, _, _) in enumerate(steps) if any(e["type"] == "start" for e in ev))
    peaked = next(k for k, (ev, _, _) in enumerate(steps) if any(e["type"] == "peak" for e in ev))
    ended = next(k for k, (ev, _, _) in enumerate(steps) if any(e["type"] == "end" for e in ev))
    start = next(e for e in steps[started][0] if e["type"] == "start")
    peak = next(e for e in steps[peaked][0] if e["type"] == "peak")
    for k, (_, state, last) in enumerate(steps):
        if state is None:
            continue
        bells = state["bells"]
        if not started <= k < ended:
            assert bells["joint"] == []
            continue
        assert bells["joint"] == [1] and bells["kept"] == [True]
        assert bells["start"] == [round(start["time"], 4)]
        if k < peaked:  # rising: its middle is the last frame
            assert bells["middle"] == [pytest.approx(last / 100.0, abs=1e-4)]
        else:
            assert bells["middle"] == [round(peak["time"], 4)]
            assert bells["end"][0] >= round(peak["predicted_end"], 4) - 1e-9


def test_updates_are_coalesced_to_the_rate_and_the_ring_is_bounded():
    ds, live = _reach(rate=10.0, trail=0.05)
    frames = ds["position"].values
    steps = _run(live, frames, chunk=1)  # 180 pushes of one frame
    sent = [s for _, s, _ in steps if s is not None]
    # one update at most per push, 10 a second of stream: every 10th frame
    assert len(sent) == live.updates == 18
    assert [s["time"] for s in sent] == pytest.approx([k / 10.0 for k in range(18)])
    assert all(s["frames"] <= 6 and s["drawn"].shape[0] == s["frames"] for s in sent)
    assert sent[-1]["frames"] == 6  # 0.05 s at 100 Hz, and the frame itself
    assert len(live.viewer.frames) == 6 * 2 * 3 * 4  # bytes: frames x points x xyz x float32
    live.close()  # the pending frames (1.71-1.79 s) are sent
    assert live.updates == 19 and live.viewer.live["time"] == pytest.approx(1.79)
    assert np.abs(_drawn(live)[-1] - frames[-1] @ live._scene.matrix.T).max() < 1e-6
    # a high rate and a long trail: the ring stays at settings.live_trail_frames
    seg = kinelab.OnlineSegmenter(["a", "b"], rate=1000.0, units="m", model="markers")
    fast = LiveAttention.for_stream(seg, trail=2.0)
    fast.push(np.zeros((500, 2, 3)))
    fast.flush()
    assert _drawn(fast).shape == (DEFAULTS.live_trail_frames, 2, 3)


def test_labels_and_title_stay_data():
    ds, live = _reach(hand=HOSTILE, title=HOSTILE)
    steps = _run(live, ds["position"].values, chunk=5)
    assert live.viewer.payload["joints"] == ["Head", HOSTILE]
    assert live.viewer.payload["title"] == HOSTILE  # drawn with textContent
    drawn = [s for _, s, _ in steps if s is not None and s["predictions"]["joint"]]
    assert drawn and all(s["predictions"]["joint"] == [1] for s in drawn)  # an index
    text = json.dumps([{k: v for k, v in s.items() if k != "drawn"} for s in drawn])
    assert HOSTILE not in text and "<" not in text


def test_a_stream_restart_and_bad_input():
    ds, live = _reach()
    frames = ds["position"].values
    _run(live, frames[:100], chunk=10)
    assert live.active  # past the peak
    with pytest.raises(KinelabError, match="do not match"):
        live.push(np.zeros((3, 5, 3)))
    live.close()
    seg = kinelab.OnlineSegmenter(["Head", "RHand"], rate=100.0, units="m", model="markers")
    live.restart(seg)
    assert live.active == {} and live.started == {}
    live.push(frames[:10])
    assert live.viewer.live["time"] == pytest.approx(0.09)  # the new stream's clock
    other = kinelab.OnlineSegmenter(["RHand"], rate=100.0, units="m", model="markers")
    with pytest.raises(KinelabError, match="other joints"):
        live.restart(other)
    with pytest.raises(KinelabError, match="OnlineSegmenter"):
        LiveAttention.for_stream(object())
    with pytest.raises(KinelabError, match="trail"):
        LiveAttention.for_stream(seg, trail=-1.0)
    with pytest.raises(KinelabError, match="rate"):
        LiveAttention.for_stream(seg, rate=0.0)
    with pytest.raises(KinelabError, match="view"):
        LiveAttention.for_stream(seg, view="under")

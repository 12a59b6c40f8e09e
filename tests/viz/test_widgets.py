"""The notebook player (kinelab.widgets.AttentionPlayer: anywidget viewer + research controls)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("ipywidgets")
pytest.importorskip("anywidget")

import kinelab  # noqa: E402
from kinelab.errors import KinelabError  # noqa: E402
from kinelab.viz.webgl import bells_payload, bundle_path, decode_channels  # noqa: E402

pytestmark = pytest.mark.skipif(
    not bundle_path().is_file(), reason="viewer bundle not built (make viewer)"
)

from kinelab.viz.widgets import AttentionPlayer  # noqa: E402


@pytest.fixture(scope="module")
def recording():
    # 8 s: four reaches and two head nods, one of them (4.6-5.1 s) during a reach
    return kinelab.synthetic_dancer(duration=8.0, seed=4, gaps=0)


@pytest.fixture(scope="module")
def result(recording):
    return kinelab.segment(recording.positions)


@pytest.fixture
def player(result):
    return AttentionPlayer(result)


def kept_spans(result):
    kept = result.segments
    return {
        j: sorted((float(s), float(e)) for s, e in zip(g["start"], g["end"], strict=True))
        for j, g in kept.groupby("joint")
    }


def assert_timeline_matches(player):
    drawn = player.timeline_bars()
    expected = kept_spans(player.result)
    assert set(drawn) == set(expected)
    for joint, spans in expected.items():
        np.testing.assert_allclose(drawn[joint], spans, atol=1e-4)


def test_importing_kinelab_imports_neither_ipywidgets_nor_anywidget():
    code = (
        "import sys, kinelab; sys.exit('ipywidgets' in sys.modules or 'anywidget' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_rejects_what_is_not_a_segmentation(result):
    with pytest.raises(KinelabError, match="Segmentation"):
        AttentionPlayer(result.bells)


def test_the_viewer_is_the_bundle_with_the_data_sent_once(player, result):
    viewer = player.viewer
    assert viewer._esm == bundle_path().read_text(encoding="utf-8")
    payload = viewer.payload
    assert payload["format"] == "kinelab-viewer" and "bells" not in payload
    assert payload["joints"] == result.joint_names
    xyz = decode_channels(payload["positions"]).reshape(len(result.joint_names), 3, -1)
    head = result.joint_names.index("Head")
    assert np.nanmin(xyz[head, 2]) > 1.4  # display frame: z up, metres
    speed = decode_channels(viewer.speed)
    np.testing.assert_allclose(speed, result.speed.values.T, atol=0.0005 + 1e-9)
    assert viewer.bells == bells_payload(result, result.joint_names, 0.0, 7.99)
    assert_timeline_matches(player)


def test_seeking_from_python_and_the_highlighted_joints(recording):
    result = kinelab.segment(recording.positions, rule="chain")
    player = AttentionPlayer(result)
    times = np.arange(0, 8, 0.1)
    lit = [len(result.attention_at(t)) for t in times]
    t = float(times[int(np.argmax(np.array(lit) >= 2))])
    player.show_time(t)
    assert player.time == pytest.approx(t)
    assert len(player.highlighted) >= 2 and player.highlighted == result.attention_at(t)
    player.show_time(99.0)
    assert player.time == pytest.approx(7.99)


def test_a_rule_change_sends_only_the_new_bells(player, result):
    payload = player.viewer.payload
    speed = player.viewer.speed
    player.rule.value = "none"
    assert player.result.params["rule"] == "none"
    assert player.sent == {"payload": 0, "bells": 1, "speed": 0, "predictions": 0}
    assert player.viewer.payload is payload and player.viewer.speed is speed
    assert sum(player.viewer.bells["kept"]) == len(player.result.bells) > len(result.segments)
    assert_timeline_matches(player)
    assert "rule <b>none</b>" in player.status.value


def test_a_cutoff_change_sends_the_new_speed_and_bells(player, result):
    player.cutoff.value = 4.0
    assert player.result.params["cutoff"] == 4.0
    assert player.sent == {"payload": 0, "bells": 1, "speed": 1, "predictions": 0}
    np.testing.assert_allclose(
        decode_channels(player.viewer.speed), player.result.speed.values.T, atol=0.0005 + 1e-9
    )
    assert not np.allclose(player.result.speed.values, result.speed.values, equal_nan=True)
    player.rest_speed.value = 0.1
    assert player.result.params["rest_speed"] == 0.1
    assert player.result.params["cutoff"] == 4.0  # earlier settings stay
    assert player.sent["speed"] == 1
    assert_timeline_matches(player)


def test_a_registered_rule_can_be_chosen(result):
    @kinelab.register_rule("test-widgets-head-only", replace=True)
    def head_only(bells, speed, /, *, skeleton=None):
        keep = bells["joint"] == "Head"
        return pd.DataFrame({"kept": keep, "dependent_on": ""}, index=bells.index)

    player = AttentionPlayer(result)
    assert "test-widgets-head-only" in player.rule.options
    player.rule.value = "test-widgets-head-only"
    assert set(player.result.segments["joint"]) == {"Head"}
    assert set(player.timeline_bars()) == {"Head"}
    assert_timeline_matches(player)


def test_a_failed_resegmentation_keeps_the_result_and_reports(result):
    @kinelab.register_rule("test-widgets-broken", replace=True)
    def broken(bells, speed, /, *, skeleton=None):
        raise RuntimeError("this rule is broken <b>")

    player = AttentionPlayer(result)
    player.rule.value = "test-widgets-broken"
    assert player.result is result
    assert player.rule.value == "lineage"  # the control shows the rule still in use
    assert "this rule is broken &lt;b&gt;" in player.status.value
    returned = player.recompute(cutoff=1000.0)  # above the Nyquist frequency
    assert returned is result
    assert "Nyquist" in player.status.value
    assert player.cutoff.value == 6.0
    assert player.sent == {"payload": 0, "bells": 0, "speed": 0, "predictions": 0}


def test_recompute_sets_the_controls(player):
    player.recompute(rule="peak_speed", rest_speed=0.04)
    assert player.rule.value == "peak_speed"
    assert player.rest_speed.value == pytest.approx(0.04)
    assert player.result.params["rule"] == "peak_speed"
    assert player.result.params["rest_speed"] == pytest.approx(0.04)


def test_auto_thresholds_show_as_auto_with_their_calibrated_median(player, result):
    params = result.params
    assert params["rest_speed"] == "auto" and params["min_distance"] == "auto"
    for key in ("rest_speed", "min_distance"):
        slider, box = getattr(player, key), getattr(player, f"{key}_auto")
        median = float(np.median(list(params[f"{key}_by_joint"].values())))
        assert box.value and slider.disabled
        assert slider.value == pytest.approx(median, abs=1e-4)
    assert "rest speed auto (0.0" in player.status.value and "m/s by joint)" in player.status.value
    # a rule change keeps "auto": same thresholds as a fresh segment with that rule
    player.rule.value = "none"
    assert player.result.params["rest_speed"] == "auto"
    fresh = kinelab.segment(result.joints, rule="none")
    pd.testing.assert_frame_equal(player.result.bells, fresh.bells)
    # unticking fixes the threshold at the value shown; ticking gives "auto" back
    player.rest_speed_auto.value = False
    assert not player.rest_speed.disabled
    assert player.result.params["rest_speed"] == pytest.approx(player.rest_speed.value)
    player.rest_speed_auto.value = True
    assert player.result.params["rest_speed"] == "auto" and player.rest_speed.disabled
    pd.testing.assert_frame_equal(player.result.bells, fresh.bells)
    player.recompute(min_distance=0.03)
    assert not player.min_distance_auto.value and player.result.params["min_distance"] == 0.03
    player.recompute(min_distance="auto")
    assert player.min_distance_auto.value and player.result.params["min_distance"] == "auto"


def test_resegmentation_keeps_the_extrema_settings(recording):
    paper = kinelab.segment(recording.positions, extrema="paper", rule="paper")
    player = AttentionPlayer(paper)
    assert not player.rest_speed_auto.value and player.rest_speed.value == 0.05
    assert player.min_distance.value == 0.02
    player.rule.value = "none"
    new = player.result
    assert new.params["extrema"] == paper.params["extrema"]
    assert new.params["extrema"]["placement"] == "crossing"
    assert (new.params["rest_speed"], new.params["min_distance"]) == (0.05, 0.02)
    fresh = kinelab.segment(recording.positions, extrema="paper", rule="none")
    pd.testing.assert_frame_equal(new.bells, fresh.bells)
    # the default extrema would place the bells elsewhere: the settings mattered
    default = kinelab.segment(recording.positions, rule="none")
    assert not default.bells[["start", "end"]].equals(new.bells[["start", "end"]])


def test_the_player_displays_as_one_widget_box(player):
    bundle = player._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    assert player.viewer in player.widget.children
    assert "AttentionPlayer: 20 joints" in repr(player)


def test_predictions_are_sent_apart_and_follow_a_resegmentation(result):
    from kinelab.viz.webgl import predictions_payload, viewer_payload

    player = AttentionPlayer(result, predictions=True)
    sent = player.viewer.predictions
    assert "predictions" not in player.viewer.payload  # its own trait, replaced on demand
    assert sent == viewer_payload(result, predictions=True)["predictions"]
    assert len(sent["emitted_at"]) >= 4  # the dancer's reaches and nods
    assert AttentionPlayer(result).viewer.predictions == {}  # not asked: nothing sent
    player.cutoff.value = 4.0  # the online segmenter runs with the new cut-off
    assert player.sent["predictions"] == 1
    again = player.viewer.predictions
    assert again["params"]["cutoff"] == 4.0
    assert again == predictions_payload(
        player.result, player.viewer.payload["joints"], player._matrix, *player._window
    )
    assert again["predicted_end"] != sent["predicted_end"]


# ---------------------------------------------------------------------- live state
HOSTILE = '<img src=x onerror="alert(1)">&amp;'


def _live_reach(hand="RHand", chunk=7):
    """Two joints, the second reaching 0.3 m in 0.8 s from 0.5 s; pushed ``chunk`` at a time."""
    from kinelab.synthetic.reaches import Reach, reach_positions
    from kinelab.viz.widgets import LiveAttention

    ds = reach_positions(
        [Reach(0.5, 0.8, (0.3, 0.1, 0.0), (hand,))], joints=["Head", hand], noise=0.0005
    )
    live = LiveAttention(
        AttentionPlayer(kinelab.segment(ds)), kinelab.OnlineSegmenter.for_dataset(ds)
    )
    frames = ds["position"].values
    steps = []  # per push: (events, predictions trait, viewer time)
    for k in range(0, len(frames), chunk):
        events = live.push(frames[k : k + chunk])
        steps.append((events, live.player.viewer.predictions, live.player.time))
    return live, steps


def test_live_prediction_appears_at_the_peak_and_goes_with_the_end():
    from kinelab.viz.webgl import display_matrix

    live, steps = _live_reach(chunk=3)
    kinds = [[e["type"] for e in events if e["joint"] == "RHand"] for events, _, _ in steps]
    at_peak = next(k for k, types in enumerate(kinds) if "peak" in types)
    at_end = next(k for k, types in enumerate(kinds) if "end" in types)
    # the bell closes (RHand leaves the attention) before its end event, at the fitted end
    at_rest = next(
        k
        for k, (events, _, _) in enumerate(steps)
        if k > at_peak and any(e["type"] == "attention" and not e["joints"] for e in events)
    )
    assert at_peak < at_rest < at_end
    shown = [len(p["joint"]) for _, p, _ in steps]
    assert shown == [0] * at_peak + [1] * (at_end - at_peak) + [0] * (len(steps) - at_end)
    peak = next(e for e in steps[at_peak][0] if e["type"] == "peak")
    for _, predictions, _ in steps[at_peak:at_end]:  # drawn unchanged until the end event
        assert predictions["joint"] == [1]  # RHand, the player's second joint
        assert predictions["predicted_end"] == [pytest.approx(peak["predicted_end"], abs=1e-4)]
        assert predictions["emitted_at"][0] <= peak["emitted_at"]
        assert predictions["shown_until"] == [None]  # until removed
        where = display_matrix(live.player.result) @ np.asarray(peak["predicted_position"])
        assert np.abs(np.asarray(predictions["position"][0]) - where).max() < 0.001  # m
    # the prediction itself lands near the true end point (0.3, 0.2, 1.0) at about 1.3 s
    assert np.linalg.norm(np.asarray(peak["predicted_position"]) - [0.3, 0.2, 1.0]) < 0.03
    assert abs(peak["predicted_end"] - 1.3) < 0.05
    # the viewer follows the last frame pushed
    for k, (_, _, t) in enumerate(steps):
        assert t == pytest.approx(min(3 * (k + 1) - 1, 179) / 100.0)
    assert live.active == {}
    # only the changes went to the browser: the empty state, the prediction, its removal
    assert live.player.sent["predictions"] == 3


def test_live_prediction_of_a_dependent_joint_is_not_drawn():
    live, steps = _live_reach()
    events = next(events for events, predictions, _ in steps if predictions["joint"])
    assert live.active == {}  # the reach is over: replay its peak, then find RHand dependent
    live.update([e for e in events if e["type"] == "peak"])
    assert live.player.viewer.predictions["joint"] == [1]
    live.update([{"type": "attention", "joint": "", "joints": [], "dependent": {"RHand": "Head"}}])
    assert live.player.viewer.predictions["joint"] == []
    assert set(live.active) == {"RHand"}  # kept: drawn again if it becomes independent


def test_live_joint_labels_stay_data():
    import json

    live, steps = _live_reach(hand=HOSTILE)
    assert live.player.viewer.payload["joints"] == ["Head", HOSTILE]  # the label, as data
    drawn = [p for _, p, _ in steps if p["joint"]]
    assert drawn and all(p["joint"] == [1] for p in drawn)  # an index, never the label
    text = json.dumps(drawn)
    assert "<" not in text and "&" not in text


def test_live_attention_refuses_what_is_not_a_player_and_a_segmenter(result):
    from kinelab.viz.widgets import LiveAttention

    with pytest.raises(KinelabError, match="AttentionPlayer"):
        LiveAttention(result, object())
    with pytest.raises(KinelabError, match="OnlineSegmenter"):
        LiveAttention(AttentionPlayer(result), object())

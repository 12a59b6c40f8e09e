"""The notebook player (kinelab.viz.widgets.AttentionPlayer), driven programmatically."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("ipywidgets")

import kinelab  # noqa: E402
from kinelab.errors import KinelabError  # noqa: E402
from kinelab.viz.figures import view_angles  # noqa: E402
from kinelab.viz.widgets import AttentionPlayer  # noqa: E402

FPS = 5.0


@pytest.fixture(scope="module")
def recording():
    # 8 s: four reaches and two head nods, one of them (4.6-5.1 s) during a reach
    return kinelab.synthetic_dancer(duration=8.0, seed=4, gaps=0)


@pytest.fixture(scope="module")
def result(recording):
    return kinelab.segment(recording.positions)


@pytest.fixture
def player(result):
    return AttentionPlayer(result, fps=FPS)


def kept_spans(result):
    kept = result.segments
    return {j: sorted(zip(g["start"], g["end"], strict=True)) for j, g in kept.groupby("joint")}


def assert_timeline_matches(player):
    drawn = player.timeline_bars()
    expected = kept_spans(player.result)
    assert set(drawn) == set(player.timeline_rows)
    for joint in player.timeline_rows:
        want = np.array(expected.get(joint, []), dtype=float).reshape(-1, 2)
        got = np.array(drawn[joint], dtype=float).reshape(-1, 2)
        np.testing.assert_allclose(got, want, atol=1e-9)
    # every kept bell's joint has a row
    assert set(expected) <= set(drawn)


def test_importing_kinelab_does_not_import_ipywidgets():
    code = "import sys, kinelab; sys.exit('ipywidgets' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_rejects_what_is_not_a_segmentation(result):
    with pytest.raises(KinelabError, match="Segmentation"):
        AttentionPlayer(result.bells)


def test_slider_moves_the_animator_and_highlights_the_attention_points(recording):
    # the chain rule keeps the head nod made during the reach at 4.3-5.3 s
    result = kinelab.segment(recording.positions, rule="chain")
    player = AttentionPlayer(result, fps=FPS)
    times = player.animator.times
    lit = [len(result.attention_at(t)) for t in times]
    assert max(lit) >= 2, "the 8 s dancer has a nod during a reach"
    frames = [int(np.argmax(np.array(lit) >= 2)), int(np.argmax(np.array(lit) == 1)), 0]
    assert len(set(frames)) == 3
    renders = player.renders
    images = set()
    for frame in frames:
        player.frame_slider.value = frame
        assert player.animator.frame == frame
        assert player.play.value == frame  # linked both ways
        assert player.highlighted == result.attention_at(times[frame])
        assert player.highlighted == result.attention_at(player.time)
        cursor = player._cursor.get_xdata()
        assert cursor[0] == pytest.approx(times[frame])
        assert player.image.value[:8] == b"\x89PNG\r\n\x1a\n"
        images.add(player.image.value)
    assert player.renders == renders + 3
    assert len(images) == 3  # each frame drew something different
    assert "Head" in result.attention_at(times[frames[0]])


def test_play_widget_drives_the_frame(player):
    player.play.value = 7
    assert player.frame_slider.value == 7
    assert player.animator.frame == 7
    assert player.play.max == player.frame_slider.max == player.animator.n_frames - 1
    assert player.animator.n_frames == 40  # 8 s at 5 frames/s


def test_playback_speed_sets_the_play_interval(player):
    assert player.play.interval == 200  # 1000 / 5 fps
    player.speed.value = 2.0
    assert player.play.interval == 100
    player.speed.value = 0.25
    assert player.play.interval == 800


def test_view_controls_turn_the_stick_figure(player, result):
    joints = kinelab.to_units(result.joints, "m")
    display = joints.position.transpose("time", "marker", "axis").values @ player.animator.matrix.T
    azim, elev = view_angles("side", player.animator.joints, display)
    player.view.value = "side"
    assert player.azimuth.value == pytest.approx(azim)
    assert player.elevation.value == pytest.approx(elev)
    assert player.animator.ax.azim == pytest.approx(azim)
    player.azimuth.value = 45.0
    assert player.view.value == "custom"
    assert player.animator.ax.azim == pytest.approx(45.0)
    player.elevation.value = 30.0
    assert player.animator.ax.elev == pytest.approx(30.0)


def test_rule_dropdown_resegments_and_updates_the_timeline_in_place(player, result):
    assert set(player.rule.options) == set(kinelab.rules())
    assert player.rule.value == "paper"
    assert_timeline_matches(player)
    figure, axes, bars = player.figure, player.timeline_ax, dict(player.bars)
    player.frame_slider.value = 6  # t = 1.2 s, during the first reach
    assert player.highlighted == ["RHand"]
    n_paper = int(player.result.bells["kept"].sum())

    player.rule.value = "none"
    assert player.result.params["rule"] == "none"
    assert player.result is not result
    assert int(player.result.bells["kept"].sum()) == len(result.bells) > n_paper
    assert player.figure is figure and player.timeline_ax is axes
    assert all(player.bars[j] is bars[j] for j in bars)  # same artists, new vertices
    assert_timeline_matches(player)
    assert player.animator.frame == 6  # the frame shown is kept
    assert player.highlighted == player.result.attention_at(player.time)
    assert {"RElbow", "RWrist", "RHand"} <= set(player.highlighted)  # dependent bells too

    player.rule.value = "chain"
    assert player.result.params["rule"] == "chain"
    assert player.result.params["rule_params"] == {"max_links": 1, "min_overlap": 0.5}
    assert_timeline_matches(player)
    pd.testing.assert_series_equal(
        player.result.bells["kept"], kinelab.segment(result.joints, rule="chain").bells["kept"]
    )


def test_resegmentation_reuses_the_animator_its_axes_and_artists(player, result):
    animator, ax = player.animator, player.animator.ax
    points, skeleton = animator.artists["points"], animator.artists["skeleton"]
    n_texts, n_axes = len(player.figure.texts), len(player.figure.axes)
    player.elevation.value = 25.0  # a custom view survives the re-segmentation
    player.frame_slider.value = 6
    player.rule.value = "none"
    assert player.animator is animator and animator.ax is ax
    assert animator.result is player.result
    assert animator.artists["points"] is points and animator.artists["skeleton"] is skeleton
    assert len(player.figure.texts) == n_texts and len(player.figure.axes) == n_axes
    assert ax.elev == pytest.approx(25.0)
    sizes = np.asarray(points._sizes3d)  # joint order (get_sizes is in drawing order)
    lit = [n for n, size in zip(animator.joints, sizes, strict=True) if size > 14.0]
    assert lit == player.result.attention_at(player.time) == player.highlighted
    assert {"RElbow", "RWrist", "RHand"} <= set(animator.artists["trails"])


def test_timeline_and_trails_share_the_joint_colours(player):
    from matplotlib.colors import to_rgba

    from kinelab.viz.figures import joint_colours

    colours = joint_colours(player.result.joint_names)
    before = {j: tuple(c.get_facecolor()[0]) for j, c in player.bars.items()}
    player.rule.value = "none"
    for joint, bars in player.bars.items():
        assert tuple(bars.get_facecolor()[0]) == colours[joint] == before[joint]
    for joint, line in player.animator.artists["trails"].items():
        assert to_rgba(line.get_color()) == colours[joint]


def test_a_registered_rule_can_be_chosen(result):
    @kinelab.register_rule("test-widgets-head-only", replace=True)
    def head_only(bells, speed, /, *, skeleton=None):
        keep = bells["joint"] == "Head"
        return pd.DataFrame({"kept": keep, "dependent_on": ""}, index=bells.index)

    player = AttentionPlayer(result, fps=FPS)
    assert "test-widgets-head-only" in player.rule.options
    player.rule.value = "test-widgets-head-only"
    assert set(player.result.segments["joint"]) == {"Head"}
    assert set(player.timeline_bars()["RHand"]) == set()
    assert_timeline_matches(player)


def test_sliders_resegment_with_the_new_settings(player, result):
    player.cutoff.value = 4.0
    assert player.result.params["cutoff"] == 4.0
    assert player.result.speed.attrs["cutoff"] == 4.0
    assert not np.allclose(player.result.speed.values, result.speed.values, equal_nan=True)
    player.rest_speed.value = 0.1
    assert player.result.params["rest_speed"] == 0.1
    assert player.result.extrema.attrs["rest_speed"] == 0.1
    assert player.result.params["cutoff"] == 4.0  # earlier settings stay
    assert_timeline_matches(player)


def test_a_change_of_rows_redraws_the_timeline_in_the_same_axes(player):
    assert "Head" in player.timeline_rows
    axes, figure = player.timeline_ax, player.figure
    player.min_distance.value = 0.1  # more than a nod travels (4-6 cm): no Head bells left
    assert player.result.params["min_distance"] == 0.1
    assert "Head" not in set(player.result.bells["joint"])
    assert "Head" not in player.timeline_rows
    assert player.timeline_ax is axes and player.figure is figure
    assert_timeline_matches(player)
    assert len(figure.axes) == 2  # the old stick-figure axes were removed


def test_a_failed_resegmentation_keeps_the_result_and_reports(result):
    @kinelab.register_rule("test-widgets-broken", replace=True)
    def broken(bells, speed, /, *, skeleton=None):
        raise RuntimeError("this rule is broken")

    player = AttentionPlayer(result, fps=FPS)
    player.rule.value = "test-widgets-broken"
    assert player.result is result
    assert player.rule.value == "paper"  # the control shows the rule still in use
    assert "this rule is broken" in player.status.value
    returned = player.recompute(cutoff=1000.0)  # above the Nyquist frequency
    assert returned is result
    assert "Nyquist" in player.status.value
    assert player.cutoff.value == 6.0


def test_recompute_sets_the_controls(player):
    player.recompute(rule="peak_speed", rest_speed=0.04)
    assert player.rule.value == "peak_speed"
    assert player.rest_speed.value == pytest.approx(0.04)
    assert player.result.params["rule"] == "peak_speed"
    assert player.result.params["rest_speed"] == pytest.approx(0.04)

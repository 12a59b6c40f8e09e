"""kinelab.viz.animation and .export: precomputed frames, artists reused, files as promised."""

from __future__ import annotations

import io
import json
import re
import shutil

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.animation import FuncAnimation  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402
from PIL import Image  # noqa: E402

from kinelab.errors import KinelabError, OutputError  # noqa: E402
from kinelab.pipeline import segment  # noqa: E402
from kinelab.synthetic.dancer import synthetic_dancer  # noqa: E402
from kinelab.viz.animation import AttentionAnimator, animate  # noqa: E402
from kinelab.viz.export import FFMPEG_MISSING, export_animation  # noqa: E402
from kinelab.viz.figures import plot_timeline  # noqa: E402
from kinelab.viz.style import BASE_SIZE, GREY, HIGHLIGHT_MAX_SIZE, joint_colours  # noqa: E402
from kinelab.viz.webgl import bundle_path  # noqa: E402

#: The HTML size budget for the 30 s sample, in bytes.
HTML_BUDGET = 10_000_000


@pytest.fixture(scope="module")
def result():
    return segment(synthetic_dancer(duration=5).positions)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _artist_ids(fig) -> list[int]:
    return sorted(id(a) for a in fig.findobj())


def test_frames_times_and_highlights_follow_attention_at(result):
    anim = AttentionAnimator(result, fps=10)
    assert anim.n_frames == 50
    np.testing.assert_allclose(anim.times, np.arange(50) / 10)
    points = anim.artists["points"]
    pos_m = result.joints["position"].values / 1000.0
    n_active_frames = 0
    for i in range(anim.n_frames):
        anim.update(i)
        t = anim.times[i]
        sizes = np.asarray(points._sizes3d)
        colours = PathCollection.get_facecolor(points)
        lit = [n for n, s in zip(anim.joints, sizes, strict=True) if s > BASE_SIZE]
        assert lit == result.attention_at(t), f"frame {i}, t = {t}"
        n_active_frames += bool(lit)
        grey = np.all(np.isclose(colours, GREY), axis=1)
        assert [n for n, g in zip(anim.joints, grey, strict=True) if not g] == lit
        xyz = np.column_stack(points._offsets3d)
        np.testing.assert_allclose(xyz, pos_m[int(round(t * 100))] @ anim.matrix.T)
        assert anim.artists["time_text"].get_text() == f"t = {t:.2f} s"
        assert anim.artists["active_text"].get_text().endswith(", ".join(lit) if lit else "–")
        np.testing.assert_allclose(anim.artists["cursor"].get_xdata(), [t, t])
    assert 5 < n_active_frames < 50  # the dancer both moves and rests in 5 s


def test_highlight_size_and_colour_follow_the_bell_from_start_to_end(result):
    anim = AttentionAnimator(result, fps=100)  # one animation frame per recording frame
    row = result.segments.iloc[0]
    j = anim.joints.index(row["joint"])
    start, middle, end = (anim.frame_at(row[k]) for k in ("start", "middle", "end"))
    sizes = anim.sizes[start : end + 1, j]
    assert sizes.max() == pytest.approx(HIGHLIGHT_MAX_SIZE)
    assert np.argmax(sizes) == middle - start
    assert np.all(np.diff(sizes[: middle - start + 1]) > 0)
    assert np.all(np.diff(sizes[middle - start :]) < 0)
    colours = anim.colours[start : end + 1, j, :3]
    assert not np.allclose(colours[0], colours[-1])  # yellow at the start, purple at the end
    assert colours[0, 0] > 0.9 and colours[0, 2] < 0.3  # plasma_r starts yellow


def test_update_reuses_artists_and_never_reads_the_result_again(result):
    class Spy:
        """Forwards attribute reads to a Segmentation and counts them."""

        def __init__(self, inner):
            object.__setattr__(self, "_inner", inner)
            object.__setattr__(self, "reads", 0)

        def __getattr__(self, name):
            object.__setattr__(self, "reads", self.reads + 1)
            return getattr(self._inner, name)

    spy = Spy(result)
    anim = AttentionAnimator(spy, fps=10)
    fig = anim.figure
    fig.canvas.draw()
    before = _artist_ids(fig)
    spy.reads = 0
    texts = set()
    for i in (0, 7, 13, 21, 34, 49, 3):
        changed = anim.update(i)
        fig.canvas.draw()
        texts.add(anim.artists["time_text"].get_text())
        assert all(a.figure is fig for a in changed)
    assert _artist_ids(fig) == before  # no artist added or replaced
    assert spy.reads == 0  # nothing recomputed from the result
    assert len(texts) == 7
    with pytest.raises(KinelabError, match="out of range"):
        anim.update(50)


def _bar_spans(collection) -> list[tuple[float, float]]:
    return sorted(
        (float(path.vertices[:, 0].min()), float(path.vertices[:, 0].max()))
        for path in collection.get_paths()
    )


def test_set_result_updates_highlights_and_timeline_in_place(result):
    rows = ["Head", "RElbow", "RWrist", "RHand"]  # fixed rows: the bars change in place
    anim = AttentionAnimator(result, fps=10, joints=rows)
    anim.update(12)
    fig, ax, tax = anim.figure, anim.ax, anim.timeline_ax
    art = dict(anim.artists)
    n_axes, n_texts = len(fig.axes), len(fig.texts)
    every = segment(result.joints, rule="none")  # same joints, every bell kept
    assert int(every.bells["kept"].sum()) > int(result.bells["kept"].sum())

    anim.set_result(every)
    assert anim.result is every and anim.frame == 12
    assert (anim.figure, anim.ax, anim.timeline_ax) == (fig, ax, tax)
    for name in ("skeleton", "points", "time_text", "active_text", "cursor"):
        assert anim.artists[name] is art[name]
    assert len(fig.axes) == n_axes and len(fig.texts) == n_texts
    assert (ax.azim, ax.elev) == (anim.azim, anim.elev)
    fresh = AttentionAnimator(every, fps=10, joints=rows)  # what a new animator computes
    np.testing.assert_array_equal(anim.active, fresh.active)
    np.testing.assert_allclose(anim.sizes, fresh.sizes)
    np.testing.assert_allclose(anim.colours, fresh.colours)
    assert anim._active_text == fresh._active_text
    assert set(anim.artists["trails"]) == set(fresh.artists["trails"])
    points = anim.artists["points"]
    np.testing.assert_allclose(points._sizes3d, fresh.sizes[12])  # frame 12 redrawn
    # the timeline's rows are unchanged: the same bar artists, with the new bells
    assert list(anim.artists["bars"]) == rows
    assert all(anim.artists["bars"][j] is art["bars"][j] for j in rows)
    for joint in rows:
        kept = every.segments[every.segments["joint"] == joint]
        expected = sorted(zip(kept["start"], kept["end"], strict=True))
        np.testing.assert_allclose(_bar_spans(anim.artists["bars"][joint]), expected, atol=1e-9)
    band = plot_timeline(every, joints=rows)["overlap"]  # the multi-joint band, redone
    assert band is not None
    np.testing.assert_allclose(_bar_spans(anim.artists["overlap"]), _bar_spans(band))
    for i in range(anim.n_frames):  # and every frame shows the new attention points
        anim.update(i)
        lit = [n for n, s in zip(anim.joints, points._sizes3d, strict=True) if s > BASE_SIZE]
        assert lit == every.attention_at(anim.times[i])
    fig.canvas.draw()

    back = AttentionAnimator(result, fps=10, joints=rows)
    anim.set_result(result)  # and back: trail artists are reused, not added
    assert set(anim.artists["trails"]) == set(back.artists["trails"])
    np.testing.assert_array_equal(anim.active, back.active)
    assert len(fig.axes) == n_axes and len(fig.texts) == n_texts


def test_set_result_redraws_the_timeline_rows_in_the_same_axes(result):
    from kinelab.pruning import register_rule

    @register_rule("test-animation-head-only", replace=True)
    def head_only(bells, speed, /, *, skeleton=None):
        import pandas as pd

        return pd.DataFrame({"kept": bells["joint"] == "Head", "dependent_on": ""}, bells.index)

    anim = AttentionAnimator(result, fps=5)
    tax, n_axes, n_images = anim.timeline_ax, len(anim.figure.axes), len(anim.figure.artists)
    assert "RHand" in anim.artists["bars"]
    heads = segment(result.joints, rule="test-animation-head-only")
    anim.set_result(heads)
    assert anim.timeline_ax is tax and len(anim.figure.axes) == n_axes
    assert list(anim.artists["bars"]) == ["Head"]
    assert len(anim.figure.artists) == n_images  # the old ticks image was replaced
    assert not anim.active[:, anim.joints.index("RHand")].any()
    anim.figure.canvas.draw()
    other = segment(synthetic_dancer(duration=3).positions)
    with pytest.raises(KinelabError, match="same joints and frames"):
        anim.set_result(other)


def test_labels_name_the_highlighted_joints_and_keep_apart(result):
    every = segment(result.joints, rule="none")  # hand, wrist and elbow lit together
    anim = AttentionAnimator(every, fps=25)
    colours = joint_colours(every.joint_names)
    busiest = int(np.argmax(anim.active.sum(axis=1)))
    assert anim.active[busiest].sum() >= 3
    anim.update(busiest)
    shown = {n: t for n, t in anim.artists["labels"].items() if t.get_visible()}
    lit = [n for n, on in zip(anim.joints, anim.active[busiest], strict=True) if on]
    assert sorted(shown) == sorted(lit)
    heights = sorted(float(t.get_position_3d()[2]) for t in shown.values())
    body = np.nanmax(anim._points[..., 2, :]) - np.nanmin(anim._points[..., 2, :])
    assert np.min(np.diff(heights)) >= 0.045 * body - 1e-9  # no two names on one line
    for name, text in shown.items():
        j = anim.joints.index(name)
        xyz = np.asarray(text.get_position_3d(), float)
        np.testing.assert_allclose(xyz[:2], anim._points[busiest, :2, j])  # beside its joint
        assert text.get_text().strip() == name
        assert matplotlib.colors.to_rgba(text.get_color()) == colours[name]
    rest = next(k for k in range(anim.n_frames) if not anim.active[k].any())
    anim.update(rest)
    assert not [t for t in anim.artists["labels"].values() if t.get_visible()]
    assert AttentionAnimator(every, fps=5, labels=False).artists["labels"] == {}


def test_the_key_names_the_recording_and_rule_and_follows_set_result(result):
    anim = AttentionAnimator(result, fps=5, stop=1.0)
    key = anim.artists["key"]
    first = np.asarray(key.get_array()).copy()
    assert first.shape[2] == 4 and (first[..., 3] > 0).mean() > 0.05  # drawn, cropped
    anim.set_result(segment(result.joints, rule="none"))  # "rule none" instead of "paper"
    assert anim.artists["key"] is key
    assert np.asarray(key.get_array()).shape != first.shape or not np.array_equal(
        np.asarray(key.get_array()), first
    )
    # drawn at its own resolution it is copied as is; at another dpi it is resampled
    anim.figure.canvas.draw()
    buffer = io.BytesIO()
    anim.figure.savefig(buffer, format="png", dpi=50)
    assert Image.open(buffer).size == (320, 360)
    assert AttentionAnimator(result, fps=5, stop=1.0, key=False).artists["key"] is None


def test_missing_joints_are_named_in_the_frame(result):
    joints = result.joints.copy(deep=True)
    values = joints["position"].values.copy()
    values[100:110, result.joint_names.index("LHand")] = np.nan
    joints["position"] = joints["position"].copy(data=values)
    anim = AttentionAnimator(segment(joints), fps=100)
    anim.update(105)
    assert anim.artists["missing_text"].get_text() == "no data: LHand"
    anim.update(50)
    assert anim.artists["missing_text"].get_text() == ""


def test_trail_follows_the_active_joint_and_vanishes_at_rest(result):
    anim = AttentionAnimator(result, fps=100, trail=0.3)
    row = result.segments.iloc[0]
    joint = row["joint"]
    line = anim.artists["trails"][joint]
    pos_m = result.joints["position"].sel(marker=joint).values / 1000.0 @ anim.matrix.T
    i = anim.frame_at(row["middle"])
    anim.update(i)
    xs, ys, zs = (np.asarray(a) for a in line.get_data_3d())
    drawn = np.column_stack([xs, ys, zs])
    drawn = drawn[np.isfinite(drawn).all(axis=1)]
    np.testing.assert_allclose(drawn[-1], pos_m[i])  # ends at the joint
    first_frame = i - 30
    assert any(np.allclose(drawn[0], pos_m[k]) for k in range(first_frame, first_frame + 3))
    rest = next(k for k in range(anim.n_frames) if not anim.active[k].any())
    anim.update(rest)
    for trail in anim.artists["trails"].values():
        assert np.isnan(np.asarray(trail.get_data_3d()[0])).all()


def test_start_stop_view_and_bad_settings(result):
    anim = AttentionAnimator(result, fps=20, start=1.0, stop=2.0, view=(30, 20), timeline=False)
    assert anim.n_frames == 21 and anim.times[0] == 1.0 and anim.times[-1] == pytest.approx(2.0)
    assert (anim.ax.azim, anim.ax.elev) == (30, 20)
    assert anim.timeline_ax is None and anim.artists["cursor"] is None
    anim.update(20)
    front = AttentionAnimator(result, fps=5)
    assert front.ax.azim == pytest.approx(90.0, abs=5)  # the dancer faces +y
    with pytest.raises(KinelabError, match="start/stop"):
        AttentionAnimator(result, start=3.0, stop=1.0)
    with pytest.raises(KinelabError, match="fps"):
        AttentionAnimator(result, fps=0)


def test_equal_aspect_in_metres(result):
    anim = AttentionAnimator(result, fps=5, style="axes")
    limits = np.array([anim.ax.get_xlim(), anim.ax.get_ylim(), anim.ax.get_zlim()])
    extents = limits[:, 1] - limits[:, 0]
    aspect = np.asarray(anim.ax.get_box_aspect())
    np.testing.assert_allclose(aspect / aspect.max(), extents / extents.max(), rtol=1e-6)
    assert 1.6 < extents[2] < 2.0  # a 1.7 m tall subject, in metres
    assert anim.ax.get_zlabel() == "z (m)"


def test_animate_returns_a_funcanimation_that_saves(result, tmp_path):
    anim = animate(result, fps=10, start=1.0, stop=1.4)
    assert isinstance(anim, FuncAnimation)
    assert anim.animator.n_frames == 5
    out = tmp_path / "clip.gif"
    anim.save(out, writer="pillow", dpi=40)
    assert Image.open(out).n_frames == 5


# ------------------------------------------------------------------------------ export
@pytest.mark.skipif(not bundle_path().is_file(), reason="viewer bundle not built (make viewer)")
def test_html_export_is_the_webgl_viewer_in_one_offline_file(result, tmp_path):
    path = export_animation(result, tmp_path / "dancer.html", stop=3.0, view="side")
    assert [p.name for p in tmp_path.iterdir()] == ["dancer.html"]  # no temporary left
    text = path.read_text(encoding="utf-8")
    data = text.split('id="kinelab-viewer-data">')[1].split("</script>")[0]
    payload = json.loads(data)
    assert payload["format"] == "kinelab-viewer" and payload["n"] == 301  # 0..3 s at 100 Hz
    assert payload["view"] == "side" and payload["autoplay"] is True
    page = text.replace(data, "").replace(bundle_path().read_text(encoding="utf-8"), "")
    assert len(page) < 2_000
    assert not re.search(r"<(script|img|link|iframe)[^>]*\s(src|href)\s*=", page, re.I)
    assert "@import" not in page and "url(" not in page
    # 30 s of 20 joints: far under the old 10 MB budget
    assert len(text) + len(data) * 9 < HTML_BUDGET / 10


def test_html_export_refuses_frame_settings(result, tmp_path):
    with pytest.raises(KinelabError, match="fps and dpi apply to .gif/.mp4"):
        export_animation(result, tmp_path / "d.htm", fps=5)
    with pytest.raises(KinelabError, match="format must be"):
        export_animation(result, tmp_path / "d.htm", format="webm")
    assert list(tmp_path.iterdir()) == []


def test_gif_export_has_one_frame_per_animation_frame(result, tmp_path):
    path = export_animation(result, tmp_path / "dancer.gif", fps=10, stop=2.0, progress=False)
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == 21
        assert gif.size == (384, 432)
        assert gif.info["duration"] == 100
        assert gif.info.get("loop") == 0


def test_mp4_without_ffmpeg_says_what_to_do_and_writes_nothing(result, tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda *a, **k: None)
    with pytest.raises(KinelabError, match="ffmpeg not found; install it or use .html/.gif"):
        export_animation(result, tmp_path / "dancer.mp4", progress=False)
    assert FFMPEG_MISSING in "ffmpeg not found; install it or use .html/.gif"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_mp4_export_with_ffmpeg(result, tmp_path):
    path = export_animation(result, tmp_path / "dancer.mp4", fps=10, stop=1.0, progress=False)
    data = path.read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000
    assert list(tmp_path.iterdir()) == [path]


def test_export_rejects_unknown_suffixes_and_missing_folders(result, tmp_path):
    with pytest.raises(KinelabError, match=r"cannot export to '\.avi'"):
        export_animation(result, tmp_path / "a.avi")
    with pytest.raises(OutputError, match="does not exist"):
        export_animation(result, tmp_path / "nowhere" / "a.html")
    assert list(tmp_path.iterdir()) == []

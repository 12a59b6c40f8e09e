"""kinelab.viz.figures: the figures' artists hold exactly the segmentation's numbers."""

from __future__ import annotations

import subprocess
import sys
from itertools import combinations
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402

from kinelab.errors import KinelabError  # noqa: E402
from kinelab.model.positions import make_positions  # noqa: E402
from kinelab.pipeline import Segmentation, segment  # noqa: E402
from kinelab.synthetic.dancer import synthetic_dancer  # noqa: E402
from kinelab.viz.figures import plot_pose, plot_speed_bells, plot_timeline  # noqa: E402
from kinelab.viz.scene import DEFAULT_VIEW, bell_state, display_frame, view_angles  # noqa: E402
from kinelab.viz.style import (  # noqa: E402
    BASE_SIZE,
    GREY,
    HIGHLIGHT_MAX_SIZE,
    HIGHLIGHT_MIN_SIZE,
    JOINT_PALETTE,
    joint_colours,
)

JOINT_PALETTE_RGBA = {name: matplotlib.colors.to_rgba(c) for name, c in JOINT_PALETTE.items()}
SAMPLE = Path(__file__).resolve().parents[2] / "data_samples" / "dancer_30s.c3d"


@pytest.fixture(scope="module")
def dancer():
    rec = synthetic_dancer(duration=5)
    return rec, segment(rec.positions)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _rects(collection) -> list[tuple[float, float]]:
    """(x, width) of each rectangle of a broken_barh collection."""
    out = []
    for path in collection.get_paths():
        xs = path.vertices[:, 0]
        out.append((float(xs.min()), float(xs.max() - xs.min())))
    return sorted(out)


def _screen_x(ax, xyz: np.ndarray) -> float:
    x, _, _ = proj3d.proj_transform(*xyz, ax.get_proj())
    return float(x)


def _with_joints(result: Segmentation, joints) -> Segmentation:
    return Segmentation(
        joints=joints,
        skeleton=result.skeleton,
        speed=result.speed,
        extrema=result.extrema,
        bells=result.bells,
        params=result.params,
    )


def test_importing_kinelab_and_the_plot_modules_does_not_import_pyplot():
    code = (
        "import sys, kinelab, kinelab.viz.figures, kinelab.viz.animation, kinelab.viz.export; "
        "print('matplotlib.pyplot' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------------- speed bells
def test_speed_bells_fill_each_bell_from_start_to_end_kept_opaque_removed_faint(dancer):
    _, result = dancer
    out = plot_speed_bells(result, ["RHand", "RWrist", "Head"])
    bells = result.bells[result.bells["joint"].isin(["RHand", "RWrist", "Head"])]
    assert set(out["fills"]) == set(bells.index)
    assert bells["kept"].any() and (~bells["kept"]).any()
    t = result.speed["time"].values
    for index, row in bells.iterrows():
        fill = out["fills"][index]
        xs = np.concatenate([p.vertices[:, 0] for p in fill.get_paths()])
        assert xs.min() == pytest.approx(t[row["start_index"]])
        assert xs.max() == pytest.approx(t[row["end_index"]])
        ys = np.concatenate([p.vertices[:, 1] for p in fill.get_paths()])
        assert ys.max() == pytest.approx(row["peak_speed"], rel=1e-6)
        assert fill.get_alpha() == (0.35 if row["kept"] else 0.1)
    # few removed bells: one "→ <joint it depends on>" note per removed bell, at its middle,
    # in the removed bell's joint colour, and none for kept bells
    removed = bells[~bells["kept"]]
    assert out["notes_mode"] == "all"
    assert set(out["notes"]) == set(removed.index)
    colours = joint_colours(result.joint_names)
    for index, row in removed.iterrows():
        note = out["notes"][index]
        assert note.get_text() == f"→ {row['dependent_on']}"
        assert note.xy[0] == pytest.approx(t[row["middle_index"]])
        assert note.get_alpha() < 1
        assert note.get_color() == colours[row["joint"]]
    # start/middle/end marks sit on the curve at the bells' frames
    speed = result.speed.sel(marker="RHand").values
    kept = bells[(bells["joint"] == "RHand") & bells["kept"]]
    for part in ("start", "middle", "end"):
        mark = out["marks"][("RHand", "kept")][part]
        np.testing.assert_allclose(mark.get_xdata(), t[kept[f"{part}_index"]])
        np.testing.assert_allclose(mark.get_ydata(), speed[kept[f"{part}_index"]])
    removed_mark = out["marks"][("RWrist", "removed")]["middle"]
    assert removed_mark.get_alpha() < out["marks"][("RHand", "kept")]["middle"].get_alpha()
    np.testing.assert_allclose(out["lines"]["Head"].get_ydata(), result.speed.sel(marker="Head"))


def test_speed_bells_default_joints_are_those_with_bells_and_unknown_joints_fail(dancer):
    _, result = dancer
    out = plot_speed_bells(result)
    expected = [j for j in result.joint_names if j in set(result.bells["joint"])]
    assert list(out["lines"]) == expected
    with pytest.raises(KinelabError, match="unknown joint"):
        plot_speed_bells(result, ["Tail"])


def test_speed_bells_draws_on_a_given_axes_and_returns_its_figure(dancer):
    _, result = dancer
    fig, ax = plt.subplots()
    out = plot_speed_bells(result, "RHand", ax=ax)
    assert out.ax is ax and out.figure is fig
    assert ax.get_ylabel() == "speed (m/s)"


@pytest.fixture(scope="module")
def sample():
    """The bundled 30 s recording, the paper's method: 84 bells, 53 removed (crowded)."""
    import kinelab

    return segment(kinelab.load(SAMPLE), extrema="paper", rule="paper")


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 - 0.5 and b.x0 < a.x1 - 0.5 and a.y0 < b.y1 - 0.5 and b.y0 < a.y1 - 0.5


def test_speed_bells_notes_for_many_removed_bells_never_overlap(sample):
    joints = ["Head", "RElbow", "RHand"]
    out = plot_speed_bells(sample, joints, notes="all")
    bells = sample.bells[sample.bells["joint"].isin(joints)]
    removed = bells[~bells["kept"]]
    assert len(removed) == 24
    assert out["notes_mode"] == "all" and set(out["notes"]) == set(removed.index)
    out.figure.canvas.draw()
    renderer = out.figure.canvas.get_renderer()
    boxes = [note.get_window_extent(renderer) for note in out["notes"].values()]
    assert not [pair for pair in combinations(boxes, 2) if _overlap(*pair)]
    frame = out.ax.get_window_extent(renderer)
    assert all(frame.y0 <= b.y0 and b.y1 <= frame.y1 + 0.5 for b in boxes)  # inside the axes
    for index, row in removed.iterrows():  # each note names its bell's dependency
        assert out["notes"][index].get_text() == f"→ {row['dependent_on']}"
        assert out["notes"][index].xy[0] == pytest.approx(float(row["middle"]), abs=0.006)


def test_speed_bells_summary_names_every_removed_bells_dependency(sample):
    out = plot_speed_bells(sample)  # "auto": 53 removed bells are too many for notes
    assert out["notes_mode"] == "summary"
    removed = sample.bells[~sample.bells["kept"]]
    assert set(out["notes"]) == set(removed.index)
    legend_texts = {t.get_text() for t in out["legend"].get_texts()}
    for index, row in removed.iterrows():
        text = out["notes"][index]
        assert text.get_text() in legend_texts  # the joint's legend entry
        joint_bells = sample.bells[sample.bells["joint"] == row["joint"]]
        n_removed = int((~joint_bells["kept"]).sum())
        assert text.get_text().startswith(f"{row['joint']}: {int(joint_bells['kept'].sum())} kept")
        assert f"{n_removed} removed" in text.get_text()
        assert f"depending on {row['dependent_on']}" in text.get_text()
    assert "dancer_30s.c3d" in out.ax.get_title() and "rule paper" in out.ax.get_title()
    assert not [t for t in out.ax.texts if t.get_text().startswith("→")]  # no crowded notes
    none = plot_speed_bells(sample, notes=None, title=None)
    assert none["notes"] == {} and none["notes_mode"] is None and none.ax.get_title() == ""
    with pytest.raises(KinelabError, match="notes must be"):
        plot_speed_bells(sample, notes="some")


# ---------------------------------------------------------------------------- timeline
def test_timeline_bars_are_the_kept_bells_per_joint(dancer):
    rec, result = dancer
    out = plot_timeline(result)
    kept = result.segments
    assert set(out["bars"]) == set(kept["joint"])
    for joint, bars in out["bars"].items():
        rows = kept[kept["joint"] == joint]
        expected = sorted(zip(rows["start"], rows["end"] - rows["start"], strict=True))
        np.testing.assert_allclose(_rects(bars), expected)
    # rows run top to bottom in the joints dataset's order
    ys = [out["rows"][j] for j in result.joint_names if j in out["rows"]]
    assert ys == sorted(ys)


def test_timeline_truth_rows_and_multi_joint_overlap(dancer):
    rec, result = dancer
    out = plot_timeline(result, truth=rec.truth)
    for joint, bars in out["truth_bars"].items():
        rows = rec.truth[rec.truth["joint"] == joint]
        np.testing.assert_allclose(
            _rects(bars), sorted(zip(rows["start"], rows["end"] - rows["start"], strict=True))
        )
        np.testing.assert_allclose(
            sorted(out["truth_peaks"][joint].get_xdata()), sorted(rows["peak"])
        )
        assert f"{joint} truth" in out["rows"]
    # Head has truth (nods) but no kept bell here: it still gets its (empty) row
    assert "Head" in out["rows"] and "Head" in set(rec.truth["joint"])

    # the overlap band covers exactly the times when >= 2 shown joints hold attention
    shown = list(out["bars"])
    t = result.speed["time"].values
    mask = result.attention_mask(t).sel(marker=shown).values.sum(axis=1) >= 2
    if out["overlap"] is None:
        assert not mask.any()
    else:
        spans = _rects(out["overlap"])
        covered = np.zeros_like(mask)
        for x, w in spans:
            covered |= (t >= x - 1e-9) & (t <= x + w + 1e-9)
        np.testing.assert_array_equal(covered, mask)


def test_timeline_overlap_band_on_a_hand_made_result(dancer):
    _, result = dancer
    bells = result.bells.copy()
    # make two joints' kept bells overlap on [1.0, 1.5] s
    base = bells.iloc[0].copy()
    rows = []
    for joint, start, end in [("RHand", 0.5, 1.5), ("Head", 1.0, 2.0)]:
        row = base.copy()
        row["joint"], row["start"], row["middle"], row["end"] = joint, start, (start + end) / 2, end
        row["start_index"], row["end_index"] = int(start * 100), int(end * 100)
        row["middle_index"] = int((start + end) * 50)
        row["kept"], row["dependent_on"] = True, ""
        rows.append(row)
    fake = Segmentation(
        joints=result.joints,
        skeleton=result.skeleton,
        speed=result.speed,
        extrema=result.extrema,
        bells=pd.DataFrame(rows).reset_index(drop=True),
        params={},
    )
    out = plot_timeline(fake)
    (span,) = _rects(out["overlap"])
    assert span == pytest.approx((1.0, 0.5))
    assert _rects(out["bars"]["Head"]) == [pytest.approx((1.0, 1.0))]


def test_timeline_title_and_legend_say_what_is_drawn(dancer):
    rec, result = dancer
    out = plot_timeline(result, truth=rec.truth)
    labels = [t.get_text() for t in out["legend"].get_texts()]
    assert labels[0] == "kept bell: one movement"
    assert "true movement" in labels and "true peak" in labels
    assert ("2 or more joints at once" in labels) == (out["overlap"] is not None)
    assert out.ax.get_title().startswith("Attention points (kept bells) — synthetic_dancer")
    bare = plot_timeline(result, title=None, legend=False)
    assert bare["legend"] is None and bare.ax.get_legend() is None and bare.ax.get_title() == ""


def test_timeline_rejects_a_truth_table_without_times(dancer):
    _, result = dancer
    with pytest.raises(KinelabError, match="truth table needs columns"):
        plot_timeline(result, truth=pd.DataFrame({"joint": ["RHand"], "peak": [1.0]}))


# -------------------------------------------------------------------------------- pose
def test_pose_highlights_exactly_the_attention_joints_at_their_positions(dancer):
    _, result = dancer
    kept = result.segments
    row = kept.iloc[0]
    names = result.joint_names
    pos_m = result.joints["position"].values / 1000.0  # dancer joints are in mm
    times = [row["start"] + 1e-3, row["middle"], row["end"], row["end"] + 0.05, 0.0]
    for t in times:
        out = plot_pose(result, t)
        points = out["points"]
        sizes = np.asarray(points._sizes3d)
        colours = PathCollection.get_facecolor(points)
        highlighted = [n for n, s in zip(out["joints"], sizes, strict=True) if s > BASE_SIZE]
        assert highlighted == result.attention_at(t) == out["attention"]
        frame = int(round(t * 100))
        xyz = np.column_stack(points._offsets3d)
        np.testing.assert_allclose(xyz, pos_m[frame] @ out["matrix"].T)
        for n, s, c in zip(out["joints"], sizes, colours, strict=True):
            if n in highlighted:
                assert HIGHLIGHT_MIN_SIZE <= s <= HIGHLIGHT_MAX_SIZE
                assert not np.allclose(c, GREY)
            else:
                assert s == BASE_SIZE and np.allclose(c, GREY)
        assert set(out["labels"]) == set(highlighted)
        plt.close(out.figure)
    # at the bell's middle the point is at its largest
    out = plot_pose(result, row["middle"])
    j = names.index(row["joint"])
    assert out["points"]._sizes3d[j] == pytest.approx(HIGHLIGHT_MAX_SIZE)


def test_pose_default_figure_shows_a_tall_body_with_readable_ticks(dancer, monkeypatch):
    import matplotlib.text

    drawn: dict[int, object] = {}  # where each text was drawn (3-D tick labels move per draw)
    text_draw = matplotlib.text.Text.draw

    def spy(self, renderer):
        text_draw(self, renderer)
        if self.get_visible() and self.get_text():
            drawn[id(self)] = self.get_window_extent(renderer)

    monkeypatch.setattr(matplotlib.text.Text, "draw", spy)
    _, result = dancer
    out = plot_pose(result, 1.0)
    fig, ax = out.figure, out.ax
    fig.canvas.draw()
    xyz = np.column_stack(out["points"]._offsets3d)
    sx, sy, _ = proj3d.proj_transform(*xyz.T, ax.get_proj())
    px = ax.transData.transform(np.column_stack([sx, sy]))
    tall = (px[:, 1].max() - px[:, 1].min()) / fig.bbox.height
    assert tall > 0.57 and tall * fig.get_size_inches()[1] > 3.6  # was 0.55, 3.3 in
    assert (px[:, 0] > 0).all() and (px[:, 0] < fig.bbox.width).all()
    # front view: the depth axis is seen end-on and gets no ticks; the others keep theirs
    assert list(ax.get_yticks()) == [] and ax.get_ylabel() == ""
    assert ax.get_xlabel() == "x (m)" and ax.get_zlabel() == "z (m)"
    for axis in (ax.xaxis, ax.zaxis):
        boxes = [drawn[id(t)] for t in axis.get_ticklabels() if id(t) in drawn]
        boxes = [b for b in boxes if fig.bbox.contains(b.x0, b.y0)]
        assert 2 <= len(boxes) <= 5
        assert not [pair for pair in combinations(boxes, 2) if _overlap(*pair)]
    title = ax.get_title()
    assert title.startswith("t = 1.00 s — attention:") and "synthetic_dancer" in title
    assert out["key"] is not None and len(out["key"]["dots"].get_sizes()) == 5
    assert plot_pose(result, 1.0, ax=plt.figure().add_subplot(projection="3d"))["key"] is None


def test_pose_title_names_the_joints_without_data(dancer):
    _, result = dancer
    joints = result.joints.copy(deep=True)
    values = joints["position"].values.copy()
    values[100, [0, 3]] = np.nan  # Head and Pelvis occluded at frame 100
    joints["position"] = joints["position"].copy(data=values)
    out = plot_pose(_with_joints(result, joints), 1.0)
    assert out["missing"] == ["Head", "Pelvis"]
    assert "no data at this frame: Head, Pelvis" in out.ax.get_title()
    assert plot_pose(result, 1.0)["missing"] == []


def test_pose_skeleton_line_joins_the_edges(dancer):
    _, result = dancer
    out = plot_pose(result, 1.0, markers=["RShoulder", "RElbow", "RWrist", "RHand", "Head"])
    xs, ys, zs = out["skeleton"].get_data_3d()
    pts = np.column_stack([xs, ys, zs]).reshape(-1, 3, 3)
    assert len(pts) == 3  # shoulder-elbow, elbow-wrist, wrist-hand (Head's parent not drawn)
    assert np.isnan(pts[:, 2]).all()
    pos = result.joints["position"].sel(time=1.0, method="nearest") / 1000.0
    shoulder = pos.sel(marker="RShoulder").values @ out["matrix"].T
    np.testing.assert_allclose(pts[0, 0], shoulder)
    assert out["joints"] == ["RShoulder", "RElbow", "RWrist", "RHand", "Head"]


def test_pose_rejects_times_outside_and_2d_axes(dancer):
    _, result = dancer
    with pytest.raises(KinelabError, match="outside the recording"):
        plot_pose(result, 99.0)
    _, ax = plt.subplots()
    with pytest.raises(KinelabError, match="3-D axes"):
        plot_pose(result, 1.0, ax=ax)


def test_front_view_shows_the_subjects_right_on_the_viewers_left(dancer):
    _, result = dancer
    out = plot_pose(result, 1.0)
    out.figure.canvas.draw()
    azim, elev = out.ax.azim, out.ax.elev
    assert azim == pytest.approx(90.0, abs=5.0)  # the dancer faces +y
    assert elev == pytest.approx(10.0)
    xyz = np.column_stack(out["points"]._offsets3d)
    right = _screen_x(out.ax, xyz[result.joint_names.index("RShoulder")])
    left = _screen_x(out.ax, xyz[result.joint_names.index("LShoulder")])
    assert right < left


def test_y_up_data_is_turned_upright_and_still_seen_from_the_front(dancer):
    _, result = dancer
    # rotate the recording so that y is up and the subject faces -z
    rot = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    joints = result.joints.copy(deep=True)
    joints["position"] = joints["position"].copy(data=result.joints["position"].values @ rot.T)
    matrix, labels = display_frame(result.joint_names, joints["position"].values)
    assert labels == ("z", "x", "y")
    out = plot_pose(_with_joints(result, joints), 1.0)
    out.figure.canvas.draw()
    xyz = np.column_stack(out["points"]._offsets3d)
    head, toe = xyz[result.joint_names.index("Head")], xyz[result.joint_names.index("LToe")]
    assert head[2] - toe[2] > 1.4  # display z is up: head ~1.6 m above the toes
    right = _screen_x(out.ax, xyz[result.joint_names.index("RShoulder")])
    left = _screen_x(out.ax, xyz[result.joint_names.index("LShoulder")])
    assert right < left


def test_negative_up_axis_is_flipped_with_a_proper_rotation():
    # two joints, head below the pelvis along z: "up" is -z
    pos = np.array([[[0.0, 0.0, -0.9], [0.0, 0.0, -1.6]]])
    matrix, labels = display_frame(["Pelvis", "Head"], pos)
    assert np.linalg.det(matrix) == pytest.approx(1.0)
    up = pos[0] @ matrix.T
    assert up[1, 2] > up[0, 2]
    assert labels == ("x", "-y", "-z")


def test_views_named_explicit_and_fallback(dancer):
    _, result = dancer
    pos = result.joints["position"].values / 1000
    names = result.joint_names
    assert view_angles("side", names, pos)[0] == pytest.approx(0.0, abs=5.0)  # camera at +x
    assert view_angles("back", names, pos)[0] == pytest.approx(-90.0, abs=5.0)
    assert view_angles("top", names, pos)[1] == 90.0
    assert view_angles((30, 45), names, pos) == (30.0, 45.0)
    assert view_angles("front", ["A", "B"], pos[:, :2]) == DEFAULT_VIEW
    with pytest.raises(KinelabError, match="unknown view"):
        view_angles("diagonal", names, pos)


def test_bell_state_matches_attention_at_and_peaks_at_the_middle(dancer):
    _, result = dancer
    t = result.speed["time"].values
    active, weight, progress = bell_state(result, t)
    np.testing.assert_array_equal(active, result.attention_mask(t).values)
    assert np.all(weight[~active] == 0) and np.all(np.isnan(progress[~active]))
    assert np.nanmin(progress) >= 0 and np.nanmax(progress) <= 1
    row = result.segments.iloc[0]
    j = result.joint_names.index(row["joint"])
    w = bell_state(result, [row["start"], row["middle"], row["end"]])[1][:, j]
    np.testing.assert_allclose(w, [0.0, 1.0, 0.0], atol=1e-12)


def test_joint_colours_are_distinct_for_the_first_eighteen():
    names = [f"J{k}" for k in range(18)]
    colours = joint_colours(names)
    assert len(set(colours.values())) == 18


def test_joint_colours_follow_the_name_and_the_side():
    standard = list(JOINT_PALETTE)
    colours = joint_colours(standard)
    assert len(set(colours.values())) == 20
    for name in standard:  # a standard joint keeps its colour whatever the list around it
        assert joint_colours([name])[name] == colours[name]
        assert joint_colours(["Xtra", *reversed(standard), "RFinger"])[name] == colours[name]
    assert joint_colours(["RightHand"])["RightHand"] == colours["RHand"]
    for name, (r, _, b, _) in colours.items():  # right warm, left cool
        if name[0] == "R":
            assert r > b, name
        elif name[0] == "L":
            assert b > r, name
    # other names: a colour of their side's family, not one a listed joint already has
    extra = joint_colours([*standard, "RFinger_1", "LFinger_1", "Spine"])
    assert len(set(extra.values())) == 23
    assert extra["RFinger_1"][0] > extra["RFinger_1"][2]
    assert extra["LFinger_1"][2] > extra["LFinger_1"][0]
    assert joint_colours(["Spine", "Hips"]) == joint_colours(["Spine", "Hips"])  # stable


def _facecolour(collection) -> tuple:
    return tuple(float(v) for v in collection.get_facecolor()[0])


def test_a_joint_has_one_colour_in_every_figure_and_after_resegmentation(dancer):
    from kinelab.pruning import register_rule
    from kinelab.viz.animation import AttentionAnimator

    @register_rule("test-plot-head-only", replace=True)
    def head_only(bells, speed, /, *, skeleton=None):
        return pd.DataFrame({"kept": bells["joint"] == "Head", "dependent_on": ""}, bells.index)

    _, paper = dancer
    everything = segment(paper.joints, rule="none")
    heads = segment(paper.joints, rule="test-plot-head-only")
    assert set(heads.segments["joint"]) == {"Head"}  # RHand lost its kept bells here
    full = joint_colours(paper.joint_names)
    expected = {name: full[name] for name in ("RHand", "Head")}
    assert expected["RHand"] == JOINT_PALETTE_RGBA["RHand"]
    for result in (paper, everything, heads):
        timeline = plot_timeline(result, joints=["RHand", "Head"])
        bells = plot_speed_bells(result, ["RHand", "Head"])
        anim = AttentionAnimator(result, fps=5, stop=2.0)
        for name, colour in expected.items():
            assert _facecolour(timeline["bars"][name]) == colour
            assert matplotlib.colors.to_rgba(bells["lines"][name].get_color()) == colour
            assert anim.joint_colours[name] == colour
        for name, line in anim.artists["trails"].items():
            assert matplotlib.colors.to_rgba(line.get_color()) == full[name]
        plt.close("all")
    t = float(paper.segments.query("joint == 'RHand'")["middle"].iloc[0])
    label = plot_pose(everything, t)["labels"]["RHand"]
    assert matplotlib.colors.to_rgba(label.get_color()) == expected["RHand"]


def test_plot_pose_in_metres_for_a_dataset_already_in_metres():
    t = np.arange(50) / 50.0
    xyz = np.zeros((50, 2, 3))
    xyz[:, 1, 2] = 1.0  # B is 1 m above A
    xyz[:, 1, 0] = np.sin(t)
    ds = make_positions(xyz, ["A", "B"], rate=50.0, units="m", attrs={"kind": "joints"})
    result = segment(ds, model="markers")
    out = plot_pose(result, 0.5)
    xyz_drawn = np.column_stack(out["points"]._offsets3d)
    np.testing.assert_allclose(xyz_drawn, xyz[25] @ out["matrix"].T)

"""The WebGL viewer's data payload and page (kinelab.viz.webgl), without a browser."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import kinelab
from kinelab.errors import KinelabError
from kinelab.settings import DEFAULTS
from kinelab.viz import webgl
from kinelab.viz.scene import display_frame
from kinelab.viz.webgl import (
    POSITION_STEP,
    bells_payload,
    decode_channels,
    viewer_html,
    viewer_payload,
)

HOSTILE = "</script><img src=x onerror=alert(1)>"
needs_bundle = pytest.mark.skipif(
    not webgl.bundle_path().is_file(), reason="viewer bundle not built (make viewer)"
)


@pytest.fixture(scope="module")
def markers():
    """20 s of the dancer's 39 markers, with occlusions, segmented marker by marker."""
    rec = kinelab.synthetic_dancer(duration=20.0, seed=11, gaps=6)
    return kinelab.segment(rec.positions, model="markers")


def _display_m(result):
    pos = result.joints["position"].transpose("time", "marker", "axis").values / 1000.0
    matrix, _ = display_frame(result.joint_names, pos)
    return pos @ matrix.T  # (time, joint, 3)


def test_quantisation_error_is_at_most_a_quarter_millimetre(markers):
    p = viewer_payload(markers)
    xyz = decode_channels(p["positions"])  # (3 * joint, time)
    truth = np.transpose(_display_m(markers), (1, 2, 0)).reshape(xyz.shape)
    missing = np.isnan(truth)
    assert missing.any(), "the recording has occlusions"
    np.testing.assert_array_equal(np.isnan(xyz), missing)  # gaps stay gaps
    error = np.abs(xyz - truth)[~missing]
    assert error.max() <= POSITION_STEP / 2 + 1e-12  # 0.25 mm
    assert 0.1e-3 < np.sqrt(np.mean(error**2)) < 0.16e-3  # ~ step / sqrt(12) = 0.144 mm


def test_speed_and_bells_are_sent_with_their_numbers(markers):
    p = viewer_payload(markers)
    speed = decode_channels(p["speed"])
    np.testing.assert_allclose(speed, markers.speed.values.T, atol=0.0005 + 1e-12, equal_nan=True)
    b = p["bells"]
    names = p["joints"]
    assert len(b["start"]) == len(markers.bells) and sum(b["kept"]) == len(markers.segments)
    got = sorted(
        (names[j], s, e)
        for j, s, e, k in zip(b["joint"], b["start"], b["end"], b["kept"], strict=True)
        if k
    )
    want = sorted(
        (str(r.joint), round(float(r.start), 4), round(float(r.end), 4))
        for r in markers.segments.itertuples()
    )
    assert got == want
    removed = [k for k, kept in enumerate(b["kept"]) if not kept]
    assert removed and all(b["dependent_on"][k] >= 0 for k in removed)
    assert b["start"] == sorted(b["start"])


def test_a_window_sends_its_frames_and_its_bells_only(markers):
    p = viewer_payload(markers, start=5.0, stop=9.0)
    assert p["t0"] == pytest.approx(5.0) and p["n"] == 401
    assert p["positions"]["shape"] == [3 * 39, 401]
    b = p["bells"]
    assert all(e >= 5.0 for e in b["end"]) and all(s <= 9.0 for s in b["start"])
    assert len(b["start"]) == len(bells_payload(markers, None, 5.0, 9.0)["start"])
    with pytest.raises(KinelabError, match="start/stop"):
        viewer_payload(markers, start=9.0, stop=5.0)


def test_size_per_minute_of_39_markers_at_100_hz(markers):
    p = viewer_payload(markers)
    size = len(json.dumps(p))
    per_minute = size * 60.0 / 20.0
    assert per_minute < 0.7e6, f"{per_minute / 1e6:.2f} MB of data per minute"


def test_a_long_sprint_still_fits_int16_with_a_coarser_step():
    rec = kinelab.synthetic_dancer(duration=4.0, seed=2)
    ds = rec.positions.copy(deep=True)
    travel = np.linspace(0.0, 40_000.0, ds.sizes["time"])  # 40 m along x, in mm
    ds["position"].loc[{"axis": "x"}] = ds["position"].sel(axis="x") + travel[:, None]
    result = kinelab.segment(ds)
    p = viewer_payload(result)
    assert p["follow"] is True  # the camera follows a body that travels
    step = p["positions"]["step"]
    assert POSITION_STEP < step < 0.001  # 40 m / 65000 = 0.6 mm
    xyz = decode_channels(p["positions"])
    truth = np.transpose(_display_m(result), (1, 2, 0)).reshape(xyz.shape)
    assert np.nanmax(np.abs(xyz - truth)) <= step / 2 + 1e-9
    assert viewer_payload(kinelab.segment(rec.positions))["follow"] is False


def test_views_subjects_props_and_colours():
    rec = kinelab.synthetic_dancer(duration=3.0, seed=1)
    joints = rec.joint_centres
    names = [str(m) for m in joints["marker"].values]
    two = joints.assign_coords(marker=[f"Ann:{n}" for n in names])
    other = joints.assign_coords(marker=[f"Bob:{n}" for n in names])
    other = other.assign(position=other["position"] + np.array([800.0, 0.0, 0.0]))
    import xarray as xr

    both = xr.concat([two, other], dim="marker", combine_attrs="override")
    both = both.assign_attrs(skeleton_edges=[])
    result = kinelab.segment(both, model="markers")
    p = viewer_payload(result, props=["Bob:Head"], view=(30, 20))
    assert p["subjects"] == ["Ann", "Bob"]
    assert p["subject"] == [0] * 20 + [1] * 20
    assert p["subject_colours"][0] != p["subject_colours"][1]
    assert p["prop"].count(True) == 1 and p["prop"][p["joints"].index("Bob:Head")]
    assert p["view"] == "custom" and p["views"]["custom"] == [30.0, 20.0]
    assert all(re.fullmatch("#[0-9a-f]{6}", c) for c in p["colours"] + p["lut"])
    assert len(p["lut"]) == 32 and p["lut"][0] != p["lut"][-1]
    with pytest.raises(KinelabError, match="props"):
        viewer_payload(result, props=["Nobody"])
    with pytest.raises(KinelabError, match="view"):
        viewer_payload(result, view="under")


def test_front_view_is_the_inferred_front(markers):
    from kinelab.viz.scene import view_angles

    p = viewer_payload(markers)
    display = _display_m(markers)
    assert p["views"]["front"] == [
        round(v, 3) for v in view_angles("front", markers.joint_names, display)
    ]
    assert p["views"]["top"][1] == 90.0


@needs_bundle
def test_the_page_keeps_hostile_labels_as_json_data():
    rec = kinelab.synthetic_dancer(duration=2.0, seed=5)
    ds = rec.positions
    labels = [str(m) for m in ds["marker"].values]
    labels[0] = HOSTILE
    ds = ds.assign_coords(marker=labels)
    ds.attrs["source"] = f"{HOSTILE} & <!-- .c3d"
    p = viewer_payload(kinelab.segment(ds, model="markers"))
    page = viewer_html(p)
    head, rest = page.split('<script type="application/json" id="kinelab-viewer-data">')
    data, module = rest.split("</script>", 1)
    assert "<" not in data and ">" not in data and "&" not in data
    assert json.loads(data)["joints"][0] == HOSTILE  # the same text, decoded
    assert "&lt;/script&gt;&lt;img" in head and "<img" not in head
    assert module.count("</script>") == 1 and "<img" not in module
    assert "<link" not in page  # nothing loaded from elsewhere


def test_an_unbuilt_bundle_is_one_clear_error(monkeypatch, tmp_path, markers):
    monkeypatch.setattr(webgl, "bundle_path", lambda: tmp_path / "viewer.js")
    with pytest.raises(KinelabError, match="not built; run `make`"):
        viewer_html(viewer_payload(markers, stop=1.0))


def test_bad_input_is_refused(markers):
    with pytest.raises(KinelabError, match="Segmentation"):
        viewer_payload(markers.bells)
    with pytest.raises(KinelabError, match="trail"):
        viewer_payload(markers, trail=-1)
    with pytest.raises(KinelabError, match="step"):
        viewer_payload(markers, step=0)
    with pytest.raises(KinelabError, match="channel block"):
        decode_channels({"coding": "raw"})


def test_input_is_not_modified(markers):
    before = markers.joints["position"].values.copy()
    bells = markers.bells.copy()
    viewer_payload(markers)
    np.testing.assert_array_equal(markers.joints["position"].values, before)
    assert markers.bells.equals(bells)


def test_the_bundle_is_package_data_and_ignored_by_git():
    from pathlib import Path

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    root = Path(__file__).resolve().parents[2]
    data = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "viz/static/viewer.js" in data["package-data"]["kinelab"]
    assert webgl.bundle_path() == root / "kinelab" / "viz" / "static" / "viewer.js"
    assert "/kinelab/viz/static/viewer.js" in (root / ".gitignore").read_text().splitlines()
    lock = (root / "js" / "package-lock.json").read_text()
    assert '"node_modules/three"' in lock and '"node_modules/esbuild"' in lock


def test_markers_left_out_of_the_joints_are_shown_as_props():
    import warnings

    from tests.joint_centres import markerset_files as mf

    a, b = mf.dancer(seed=5, duration=4.0), mf.dancer(seed=6, duration=4.0)
    one = mf.with_props(a.positions)
    two = mf.with_props(mf.two_subjects(a, b), sync=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinelab.KinelabWarning)  # "left out of the joints"
        seg_one, seg_two = kinelab.segment(one), kinelab.segment(two)
    left_out = ["Stick1", "Stick2", "Sync"]
    p = viewer_payload(seg_one, markers=one)
    assert p["joints"] == seg_one.joint_names + left_out
    assert p["prop"] == [False] * 20 + [True] * 3 and p["subjects"] == [""]
    assert all(i < 20 and j < 20 for i, j in p["edges"]) and len(p["edges"]) == 19
    assert all(j < 20 for j in p["bells"]["joint"])
    xyz = decode_channels(p["positions"]).reshape(23, 3, -1)
    pos = seg_one.joints["position"].transpose("time", "marker", "axis").values / 1000.0
    matrix, _ = display_frame(seg_one.joint_names, pos)
    stick = one["position"].sel(marker="Stick1").values / 1000.0 @ matrix.T
    assert np.nanmax(np.abs(xyz[20].T - stick)) <= POSITION_STEP / 2 + 1e-9
    speed = decode_channels(p["speed"])
    assert np.isnan(speed[20:]).all() and np.isfinite(speed[:20]).mean() > 0.9
    assert viewer_payload(seg_one)["joints"] == seg_one.joint_names  # without markers: none
    # two subjects: the markers of no subject's group (the stick) are props of no subject
    q = viewer_payload(seg_two, markers=two)
    assert q["subjects"] == ["Derrick", "Anna"] and len(set(q["subject_colours"])) == 2
    assert q["joints"][40:] == ["Sync", "Stick1", "Stick2"] and q["subject"][40:] == [-1] * 3
    assert q["subject"][:40] == [0] * 20 + [1] * 20 and q["prop"].count(True) == 3
    with pytest.raises(KinelabError, match="frames"):
        viewer_payload(seg_one, markers=one.isel(time=slice(0, 100)))
    with pytest.raises(KinelabError, match="position dataset"):
        viewer_payload(seg_one, markers=seg_one.bells)


# ----------------------------------------------------------------------------- predictions
@pytest.fixture(scope="module")
def reaches():
    """12 separate minimum-jerk reaches of RHand (Head still), segmented as by default."""
    from benchmarks.online_eval import separate_reaches

    ds, truth = separate_reaches(21)
    return ds, truth, kinelab.segment(ds)


def test_no_predictions_unless_asked(reaches):
    _, _, seg = reaches
    assert "predictions" not in viewer_payload(seg)


def test_predictions_are_sent_with_their_numbers_on_synthetic_reaches(reaches):
    ds, truth, seg = reaches
    p = viewer_payload(seg, predictions=True)
    pred = p["predictions"]
    names = p["joints"]
    assert {names[j] for j in pred["joint"]} == {"RHand"}  # the still head never predicts
    assert len(pred["emitted_at"]) == len(truth)
    assert pred["emitted_at"] == sorted(pred["emitted_at"])
    matrix = webgl.display_matrix(seg)
    times = ds["time"].values
    hand = ds["position"].sel(marker="RHand").values  # m, data frame
    end_errors, point_errors = [], []
    for k, reach in enumerate(truth):
        end = reach.t0 + reach.duration
        # emitted after the true peak (causal) and before the movement ends
        assert reach.peak_time <= pred["emitted_at"][k] < end
        assert pred["time"][k] <= pred["emitted_at"][k]
        end_errors.append(abs(pred["predicted_end"][k] - end))
        # the landing point in the display frame: the hand where the reach ended, rotated
        at_end = matrix @ hand[int(np.argmin(np.abs(times - end)))]
        amplitude = float(np.linalg.norm(reach.displacement))
        point_errors.append(np.linalg.norm(np.asarray(pred["position"][k]) - at_end) / amplitude)
        # shown until the movement's end as the segmenter found it (within 0.1 s of the truth)
        assert pred["end"][k] is not None and abs(pred["end"][k] - end) < 0.1
        assert pred["shown_until"][k] == pred["end"][k] > pred["emitted_at"][k]
        # and the end of the offline bell holding the peak, from the whole recording
        assert pred["bell_end"][k] is not None and abs(pred["bell_end"][k] - end) < 0.1
        bell = seg.bells[(seg.bells["joint"] == "RHand") & (seg.bells["start"] <= pred["time"][k])]
        assert pred["bell_end"][k] == round(float(bell["end"].iloc[-1]), 4)
    # the online segmenter's tolerances (tests/test_online.py, issue 14)
    assert np.mean(end_errors) <= 0.040, end_errors
    assert np.median(point_errors) <= 0.10, point_errors
    # the same numbers as the segmenter's peak events on the joints, rotated to the display
    _, events = kinelab.online.stream_dataset(seg.joints, model="markers")
    peaks = [e for e in events if e["type"] == "peak"]
    np.testing.assert_allclose(
        pred["predicted_end"], [e["predicted_end"] for e in peaks], atol=1e-4
    )
    np.testing.assert_allclose(
        pred["position"], [matrix @ e["predicted_position"] for e in peaks], atol=1e-4
    )
    assert pred["params"]["cutoff"] == seg.params["cutoff"]
    # (the online segmenter's own placement setting: it has no "settle")
    assert pred["params"]["placement"] == DEFAULTS.online_placement


def test_only_attention_points_get_a_prediction():
    from kinelab.synthetic.reaches import Reach, reach_positions

    # the elbow is carried by the hand's reach (it travels a third as far); the head nods
    # on its own later: pruning makes the elbow's bell dependent, so no cross for it
    ds = reach_positions(
        [
            Reach(0.5, 0.8, (0.3, 0.0, 0.0), ("RHand",)),
            Reach(0.5, 0.8, (0.1, 0.0, 0.0), ("RElbow",)),
            Reach(2.0, 0.6, (0.0, 0.0, 0.05), ("Head",)),
        ],
        joints=["RHand", "RElbow", "Head"],
        duration=3.5,
        noise=0.0005,
    )
    seg = kinelab.segment(ds, rule="paper")
    verdict = dict(zip(seg.bells["joint"], seg.bells["kept"], strict=True))
    assert verdict == {"RHand": True, "RElbow": False, "Head": True}
    p = viewer_payload(seg, predictions=True)
    pred, names = p["predictions"], p["joints"]
    assert sorted(names[j] for j in pred["joint"]) == ["Head", "RHand"]
    # the elbow did peak online: its prediction exists, it is just not an attention point
    _, events = kinelab.online.stream_dataset(seg.joints, model="markers")
    assert "RElbow" in {e["joint"] for e in events if e["type"] == "peak"}


def test_predictions_in_millimetres_are_in_the_viewer_metres(reaches):
    ds, _, seg_m = reaches
    mm = ds.assign(position=ds["position"] * 1000.0)
    mm.attrs = {**ds.attrs, "units": "mm"}
    a = viewer_payload(seg_m, predictions=True)["predictions"]
    b = viewer_payload(kinelab.segment(mm), predictions=True)["predictions"]
    assert len(a["position"]) == len(b["position"])
    np.testing.assert_allclose(a["position"], b["position"], atol=2e-4)  # m, both
    decoded = decode_channels(viewer_payload(seg_m)["positions"])
    assert np.nanmax(np.abs(decoded)) < 3.0  # the payload's positions are in m too


def test_a_window_sends_the_predictions_shown_in_it(reaches):
    _, truth, seg = reaches
    start, stop = truth[3].t0, truth[6].t0
    pred = viewer_payload(seg, start=start, stop=stop, predictions=True)["predictions"]
    assert pred["emitted_at"] and all(
        u >= start and e <= stop
        for e, u in zip(pred["emitted_at"], pred["shown_until"], strict=True)
    )
    assert len(pred["emitted_at"]) == 3  # reaches 3, 4 and 5


@needs_bundle
def test_hostile_labels_in_the_predictions_stay_json_data():
    from kinelab.synthetic.reaches import Reach, reach_positions

    ds = reach_positions(
        [Reach(0.5, 0.8, (0.3, 0.0, 0.0), (HOSTILE,))], joints=[HOSTILE, "Head&<b>"], noise=5e-4
    )
    ds.attrs["source"] = f"{HOSTILE}.c3d"
    p = viewer_payload(kinelab.segment(ds), predictions=True)
    page = viewer_html(p)
    _, rest = page.split('<script type="application/json" id="kinelab-viewer-data">')
    data, _ = rest.split("</script>", 1)
    assert "<" not in data and ">" not in data and "&" not in data
    decoded = json.loads(data)
    pred = decoded["predictions"]
    assert [decoded["joints"][j] for j in pred["joint"]] == [HOSTILE]  # by index: data
    assert all(isinstance(v, float) for v in pred["position"][0])
    assert json.dumps(pred).isascii() and "script" not in json.dumps(pred)

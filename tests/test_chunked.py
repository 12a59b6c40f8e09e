"""kinelab.chunked: dask-backed joint centres, group by group, in worker threads."""

from __future__ import annotations

import threading
import warnings

import numpy as np
import pytest

from kinelab import segment
from kinelab.errors import KinelabWarning
from kinelab.joint_centres import joint_centres, skipped_joints_unreported
from kinelab.synthetic.dancer import synthetic_dancer

ARM = ["RSHO", "RELB", "RWRA", "RWRB", "C7", "CLAV", "STRN", "T10"]


def test_skipped_joints_are_unreported_in_the_thread_that_asked_only():
    """The chunked path silences the groups' skipped joints per thread: a warnings filter
    (process-wide) let one thread's exit re-enable another's warnings, a flaky error."""
    few = synthetic_dancer(duration=1.0, seed=2).positions.sel(marker=ARM)
    inside, release = threading.Event(), threading.Event()
    caught: list[warnings.WarningMessage] = []

    def quiet() -> None:
        with skipped_joints_unreported():
            with warnings.catch_warnings(record=True) as got:
                warnings.simplefilter("always")
                joint_centres(few, model="plug-in-gait")
            caught.extend(got)
            inside.set()
            release.wait(timeout=30)

    worker = threading.Thread(target=quiet)
    worker.start()
    try:
        assert inside.wait(timeout=30)
        with pytest.warns(KinelabWarning, match="skipped"):  # this thread still hears it
            joints = joint_centres(few, model="plug-in-gait")
    finally:
        release.set()
        worker.join(timeout=30)
    assert not [w for w in caught if issubclass(w.category, KinelabWarning)]
    assert {"RShoulder", "RElbow", "RWrist"} <= set(joints["marker"].values)


def test_dask_segmentation_of_a_full_body_warns_about_nothing():
    """Many groups in two threads, repeated: no skipped-joint warning leaks out of a group."""
    pytest.importorskip("dask")
    ds = synthetic_dancer(duration=4.0, seed=5).positions
    expected = segment(ds).bells
    for _ in range(3):
        with warnings.catch_warnings():
            warnings.simplefilter("error", KinelabWarning)
            bells = segment(ds.chunk({"marker": 5})).bells
        np.testing.assert_allclose(bells["start"], expected["start"])


def test_chunked_noise_is_read_in_the_speed_tasks_not_by_computing_the_joints_again(
    monkeypatch,
):
    """The brief-stop rule reads each joint's position noise: on the chunked path it comes
    from the tasks that compute the joint centres (each group computed once), and it equals
    the in-memory estimate (7,200 frames: the triplets of long recordings)."""
    pytest.importorskip("dask")
    import kinelab.chunked as chunked
    from kinelab.pipeline import segment_chunked

    ds = synthetic_dancer(duration=60.0, rate=120.0, seed=1).positions
    expected = segment(ds)
    calls = []
    group_joints = chunked._group_joints

    def counted(sub, model, names):
        calls.append(tuple(names))
        return group_joints(sub, model, names)

    monkeypatch.setattr(chunked, "_group_joints", counted)
    seg = segment_chunked(ds.chunk({"marker": 5}), joints_per_chunk=4, scheduler="sync")
    brief = [j for j, v in seg.params["pause_speed_by_joint"].items() if v is not None]
    assert brief  # some joint has a brief stop: its noise was read
    assert len(calls) == len(set(calls)) == -(-seg.joints.sizes["marker"] // 4)
    assert seg.params == expected.params
    assert seg.bells.equals(expected.bells)


def test_rest_noise_at_frames_must_match_the_frames_it_reads():
    from kinelab.errors import KinelabError
    from kinelab.speed import RestNoise, rest_noise_frames

    ds = synthetic_dancer(duration=60.0, rate=120.0, seed=1).positions.isel(marker=[0, 1])
    frames = rest_noise_frames(ds.sizes["time"])
    assert frames is not None  # 7,200 frames: triplets
    at = ds["position"].values[frames]
    noise = RestNoise(ds, at_frames=at)
    assert dict(noise.items()) == dict(RestNoise(ds).items())
    with pytest.raises(KinelabError, match="at_frames"):
        RestNoise(ds, at_frames=at[:-1])


def _awkward_trial():
    """Four hand reaches in descriptive labels, the Sternum missing for the first 0.4 s and
    an empty marker: the chunked path's probe, once its first frame alone, left Thorax out
    (the in-memory joints have it) and read no marker as empty."""
    from kinelab.model.positions import make_positions
    from kinelab.synthetic.reaches import Reach, reach_positions

    arm = ("LateralEpicondyleR", "GloveR1", "GloveR2", "GloveR3")
    names = ["Head1", "Head2", "Head3", "Sternum", *arm, "RFB"]
    reaches = [Reach(0.5 + 1.5 * k, 0.8, (0.3 * (-1) ** k, 0.05, 0.0), arm) for k in range(4)]
    ds = reach_positions(reaches, joints=names, noise=0.0005, duration=7.0, units="mm")
    xyz = ds["position"].values.copy()
    xyz[:40, names.index("Sternum")] = np.nan
    xyz[:, names.index("RFB")] = np.nan
    return make_positions(xyz, names, ds.attrs["rate"], units="mm")


def test_chunked_equals_memory_with_missing_first_frames_and_an_empty_marker():
    ds = _awkward_trial()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KinelabWarning)
        whole = segment(ds)
        lazy = segment(ds.chunk({"time": 128}))
    assert list(lazy.joints["marker"].values) == list(whole.joints["marker"].values)
    assert "Thorax" in list(whole.joints["marker"].values)
    assert lazy.skeleton == whole.skeleton
    assert lazy.bells.equals(whole.bells)
    assert lazy.params["rest_speed_by_joint"] == whole.params["rest_speed_by_joint"]


@pytest.mark.parametrize(
    "relative",
    [
        "UE_ADLdatabase/ADL001FR1.csv",  # empty markers a cluster joint falls back from
        "kineticstoolkit/kinematics_racing_propulsion.c3d",  # Sternum missing at frame 0
        "kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d",
    ],
)
def test_chunked_equals_memory_on_real_recordings_it_once_misread(relative):
    from kinelab import load
    from tests.conftest import shared_file

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KinelabWarning)
        ds = load(shared_file(relative))
        whole = segment(ds)
        lazy = segment(ds.chunk({"time": 256}))
    assert list(lazy.joints["marker"].values) == list(whole.joints["marker"].values)
    assert lazy.bells.equals(whole.bells)

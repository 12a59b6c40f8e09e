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

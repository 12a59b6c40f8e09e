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

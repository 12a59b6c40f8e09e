"""speed_bells.png stays readable with many joints: the busiest drawn, no layout warning."""

from __future__ import annotations

import warnings

import matplotlib
import pandas as pd
import pytest

import kinelab
from kinelab.viz.export import SPEED_BELLS_JOINTS, busiest_joints, write_figures
from tests.conftest import shared_file

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def markers39():
    """The tennis serve's 39 markers as joints, every bell kept: 39 joints with bells."""
    ds = kinelab.load(shared_file("kineticstoolkit/kinematics_tennis_serve.c3d"))
    return kinelab.segment(ds.isel(time=slice(0, 400)), model="markers", rule="none")  # 8 s


def test_all_39_curves_overflow_the_layout(markers39):
    import matplotlib.pyplot as plt

    joints = list(dict.fromkeys(markers39.segments["joint"]))
    assert len(joints) == 39
    with pytest.warns(UserWarning, match="constrained_layout not applied"):
        artists = kinelab.plot_speed_bells(markers39, joints)
        artists.figure.savefig(__import__("io").BytesIO(), format="png", dpi=110)
    plt.close(artists.figure)


def test_written_figure_shows_the_busiest_joints_without_warnings(markers39, tmp_path):
    from PIL import Image

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        written = write_figures(markers39, tmp_path, animation=False)
    assert [str(w.message) for w in caught] == []
    assert [p.name for p in written] == ["speed_bells.png", "timeline.png"]
    width, height = Image.open(tmp_path / "speed_bells.png").size
    assert width < 1400 and height < 700  # one 9 x 4 in plot and its legend, at 110 dpi
    chosen = busiest_joints(markers39)
    assert len(chosen) == SPEED_BELLS_JOINTS == 8
    kept = markers39.segments
    counts = kept.groupby("joint").size()
    assert counts[chosen].min() >= counts.drop(chosen).max()  # no joint left out is busier
    assert chosen == [j for j in markers39.joint_names if j in chosen]


def test_few_joints_are_all_drawn(tmp_path):
    seg = kinelab.segment(kinelab.synthetic_dancer(duration=6, seed=1).positions)
    joints = list(dict.fromkeys(seg.segments["joint"]))
    assert 0 < len(joints) <= SPEED_BELLS_JOINTS
    assert busiest_joints(seg, 50) == [j for j in seg.joint_names if j in joints]
    with pytest.raises(kinelab.KinelabError, match="integer >= 1"):
        busiest_joints(seg, 0)
    assert isinstance(seg.segments, pd.DataFrame)

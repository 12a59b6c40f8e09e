"""kinelab.joint_centres.plan: the joint models compiled for frame-by-frame use."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from kinelab import KinelabError, MissingMarkersError, joint_centres, load
from kinelab.joint_centres.plan import joint_plan
from kinelab.model.positions import make_positions
from kinelab.synthetic.dancer import synthetic_dancer
from tests.conftest import shared_file

# (file under ../shared/data, load keywords, the model "auto" picks there)
REAL = [
    ("kineticstoolkit/kinematics_tennis_serve.c3d", {}, "plug-in-gait"),
    ("kineticstoolkit/kinematics_tennis_serve_nan.c3d", {}, "plug-in-gait"),
    ("ezc3d-testFiles/Vicon.c3d", {}, "isb-upper-limb"),
    ("vMCI_segmentation/subject1_run1.tsv", {}, "vmci-arm"),
    ("mocaptoolbox/mcdemodata.mat", {"name": "dance1"}, "mocaptoolbox-28"),
    ("kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d", {}, "isb-cast"),
    ("bvh11/131_01.bvh", {}, "bvh"),
]


def offline_and_plan(ds, **plan_settings):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        offline = joint_centres(ds)
    plan = joint_plan(
        [str(m) for m in ds["marker"].values],
        units=ds.attrs["units"],
        attrs=ds.attrs,
        **plan_settings,
    )
    return offline, plan


@pytest.mark.parametrize("relative, keywords, model", REAL, ids=[r[0] for r in REAL])
def test_same_joints_as_offline_on_real_recordings(relative, keywords, model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = load(shared_file(relative), **keywords)
    offline, plan = offline_and_plan(ds)
    assert plan.joint_model == offline.attrs["joint_model"] == model
    assert plan.joints == [str(m) for m in offline["marker"].values]
    x = ds["position"].values.copy()
    plan.calibrate(x)
    # any chunking gives the same numbers once the constants are measured
    got = np.concatenate([plan(x[k : k + 37]) for k in range(0, x.shape[0], 37)])
    np.testing.assert_array_equal(x, ds["position"].values)  # input untouched
    want = offline["position"].values
    assert np.array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(
        got, want, rtol=0, atol=1e-9 * (1e3 if ds.attrs["units"] == "mm" else 1)
    )


def test_absent_labels_are_left_out_of_the_choice_as_offline():
    """UE-ADL: anatomical markers empty in the motion trials; offline ignores them."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = load(shared_file("UE_ADLdatabase/ADL001FR1.csv"))
    x = ds["position"].values
    absent = [
        str(m)
        for m, e in zip(ds["marker"].values, ~np.isfinite(x).any(axis=(0, 2)), strict=True)
        if e
    ]
    assert absent  # the file has empty columns
    offline, blind = offline_and_plan(ds)
    assert blind.joints != [str(m) for m in offline["marker"].values]  # labels alone differ
    plan = joint_plan([str(m) for m in ds["marker"].values], units="mm", absent=absent)
    assert plan.joints == [str(m) for m in offline["marker"].values]
    plan.calibrate(x)
    np.testing.assert_allclose(plan(x), offline["position"].values, atol=1e-9)


def test_same_joints_as_offline_on_the_synthetic_dancer_and_two_subjects():
    ds = synthetic_dancer(duration=6.0, rate=100.0, seed=3).positions
    offline, plan = offline_and_plan(ds)
    plan.calibrate(ds["position"].values)
    assert plan.joint_model == "plug-in-gait" and len(plan.joints) == 20
    np.testing.assert_allclose(plan(ds["position"].values), offline["position"].values, atol=1e-9)
    c = plan.constants()
    assert 150 < c["pelvis_width_mm"] < 400 and len(c["R_elbow_axis"]) == 3

    other = synthetic_dancer(duration=6.0, rate=100.0, seed=4).positions
    labels = [f"Ann:{m}" for m in ds["marker"].values] + [
        f"Bob:{m}" for m in other["marker"].values
    ]
    x = np.concatenate([ds["position"].values, other["position"].values + 900.0], axis=1)
    both = make_positions(x, labels, 100.0, units="mm")
    offline, plan = offline_and_plan(both)
    plan.calibrate(x)
    assert plan.joint_model == offline.attrs["joint_model"] == "Ann:plug-in-gait,Bob:plug-in-gait"
    assert plan.joints == [str(m) for m in offline["marker"].values]
    np.testing.assert_allclose(plan(x), offline["position"].values, atol=1e-9)


def test_causal_calibration_stops_after_its_frames_and_stays_close():
    ds = synthetic_dancer(duration=20.0, rate=50.0, seed=5).positions
    x = ds["position"].values
    offline, plan = offline_and_plan(ds, calibration=100)  # 2 s
    assert plan.calibrating
    for k in range(0, x.shape[0], 10):  # as a stream: calibrate, then compute
        plan.calibrate(x[k : k + 10])
        if k == 0:
            early = plan(x[:10])
    assert not plan.calibrating
    frozen = plan.constants()
    plan.calibrate(x[::-1])  # takes no more frames
    assert plan.constants() == frozen
    error = np.linalg.norm(plan(x) - offline["position"].values, axis=-1)  # mm
    assert np.nanmax(error) < 5.0  # two seconds already give the trial constants closely
    assert np.isfinite(early).all()  # the first chunk calibrates itself


def test_mapping_markers_and_bad_input():
    plan = joint_plan(["a", "b", "c"], model={"J": ["a", "b", "b"], "K": ["c"]})
    x = np.arange(9.0).reshape(1, 3, 3)
    np.testing.assert_array_equal(
        plan(x)[0], [[(0 + 3 + 3) / 3, (1 + 4 + 4) / 3, (2 + 5 + 5) / 3], x[0, 2]]
    )
    x[0, 0, 0] = np.nan
    out = plan(x)
    np.testing.assert_array_equal(out[0, 0], [np.nan, 3.0, 4.0])  # as offline, per coordinate
    assert np.isfinite(out[0, 1]).all()
    markers = joint_plan(["a", "b"], model="markers")
    assert markers.joints == ["a", "b"] and markers.joint_model == "markers"
    with pytest.raises(KinelabError, match=r"shape \(2, 4, 3\) do not match the plan's 3 markers"):
        plan(np.zeros((2, 4, 3)))
    with pytest.raises(MissingMarkersError):
        joint_plan(["a"], model="plug-in-gait")
    with pytest.raises(KinelabError, match="calibration"):
        joint_plan(["a"], model="markers", calibration=0)


@pytest.mark.parametrize(
    ("measurements", "message"),
    [
        ({"knee_width": -5.0}, "measurement 'knee_width' must be a number >= 0 mm"),
        ({"knee_width": "wide"}, "measurement 'knee_width' must be a number >= 0 mm"),
        ({"shoe_size": 42.0}, "unknown Plug-in Gait measurement"),
    ],
)
def test_plan_checks_measurements_as_offline(measurements, message):
    ds = synthetic_dancer(duration=1.0).positions
    labels = [str(m) for m in ds["marker"].values]
    with pytest.raises(KinelabError, match=message):
        joint_plan(labels, model="plug-in-gait", measurements=measurements)
    with pytest.raises(KinelabError, match=message):
        joint_centres(ds, model="plug-in-gait", measurements=measurements)

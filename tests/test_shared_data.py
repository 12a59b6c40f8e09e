"""Every real recording in ../shared/data loads with the right facts, or gives the documented error.

The expected values come from ../shared/data/MANIFEST.md (read with ezc3d 1.7.2, py-c3d and
independent parsers). The test also fails when a new recording appears there that this table
does not cover, so the table stays complete.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pytest

import kinelab
from kinelab import FileReadError, KinelabWarning
from tests.conftest import SHARED_DATA, shared_file


@dataclass(frozen=True)
class Expect:
    rate: float | None = None
    frames: int | None = None
    markers: int | None = None
    units: str | None = None
    labels: tuple[str, ...] = ()  # a few labels that must be present
    error: str | None = None  # regex the FileReadError message must match
    warns: str | None = None  # regex of a KinelabWarning that must be given
    options: dict = field(default_factory=dict)


VMCI_FRAMES = {1: 738, 2: 722, 3: 683, 4: 972, 5: 1057, 6: 835, 7: 864, 8: 984, 9: 865}
# subject 2: data rows of each TSV (the headers say NO_OF_FRAMES 2252 or 2923: a warning)
VMCI2_FRAMES = {1: 474, 2: 473, 3: 457, 4: 629, 5: 644, 6: 622}
ARM = ("Shoulder", "Elbow", "Hand top", "Thumb", "Box left")
SAMPLE01 = ("RFT1", "LSK4", "PV3", "pv4")
SAMPLE02 = ("RFT1", "RTA1", "LFA3")
TENNIS = ("LSHO", "RWRA", "RFIN", "T10")
ADL = ("RSHO1", "RFTP", "STRN")

CASES: dict[str, Expect] = {
    **{
        f"vMCI_segmentation/subject1_run{i}.tsv": Expect(
            60, n, 13, "mm", ARM, warns="NO_OF_FRAMES|frames"
        )
        for i, n in VMCI_FRAMES.items()
    },
    **{
        f"vMCI_segmentation/subject2_run{i}.tsv": Expect(
            60, n, 13, "mm", ARM, warns="NO_OF_FRAMES|frames"
        )
        for i, n in VMCI2_FRAMES.items()
    },
    "UE_ADLdatabase/ADL001FR1.csv": Expect(100, 339, 49, "mm", ADL, warns="no data"),
    "UE_ADLdatabase/ADL001FR2.csv": Expect(100, 391, 49, "mm", ADL, warns="no data"),
    "UE_ADLdatabase/ADL001_static.csv": Expect(100, 41, 49, "mm", ADL + ("RLEP",)),
    "UE_ADLdatabase/ADL001FR1angles.csv": Expect(error="Trajectories"),
    "bvh11/131_01.bvh": Expect(120, 994, 31, "mm", ("Hips", "RightWrist", "Head"), warns="unit"),
    "ezc3d-testFiles/C3DRotationExample.c3d": Expect(error="no 3-D points"),
    "ezc3d-testFiles/FP_Type3.c3d": Expect(250, 2, 34, "mm", ("LPSIS", "RH")),
    "ezc3d-testFiles/Kistler.c3d": Expect(error="no 3-D points"),
    "ezc3d-testFiles/Optotrak.c3d": Expect(
        30, 29, 54, "mm", ("Marker_1", "Marker_54"), warns="declares"
    ),
    "ezc3d-testFiles/Vicon.c3d": Expect(100, 580, 51, "mm"),
    **{
        f"kineticstoolkit/c3d_test_suite/Sample01/Eb015{v}.c3d": Expect(50, 450, 26, "mm", SAMPLE01)
        for v in ("pi", "pr", "vi", "vr")
    },
    **{
        f"kineticstoolkit/c3d_test_suite/Sample02/{v}.c3d": Expect(50, 89, 36, "mm", SAMPLE02)
        for v in ("dec_int", "dec_real", "pc_int", "pc_real")
    },
    # MIPS (SGI, big-endian): read by kinelab's own decoder (ezc3d refuses them).
    "kineticstoolkit/c3d_test_suite/Sample02/sgi_int.c3d": Expect(50, 89, 36, "mm", SAMPLE02),
    "kineticstoolkit/c3d_test_suite/Sample02/sgi_real.c3d": Expect(50, 89, 36, "mm", SAMPLE02),
    **{
        f"kineticstoolkit/c3d_test_suite/Sample08/TEST{v}PI.c3d": Expect(
            50, 450, 26, "mm", SAMPLE01
        )
        for v in "ABCD"
    },
    "kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d": Expect(
        100, 1050, 48, "mm", ("TEMPG", "CLAVD"), warns="duplicate"
    ),
    "kineticstoolkit/kinematics_racing_propulsion.c3d": Expect(
        69.992615, 700, 41, "m", ("Probe1", "GloveR2")
    ),
    "kineticstoolkit/kinematics_tennis_serve.c3d": Expect(50, 1092, 39, "m", TENNIS),
    "kineticstoolkit/kinematics_tennis_serve_nan.c3d": Expect(50, 1092, 39, "m", TENNIS),
    "mocaptoolbox/mcdemodata.mat": Expect(error="dance1.*dance2|dance2.*dance1"),
    "pyomeca/markers.trc": Expect(100, 93, 51, "mm", ("ASISl", "WRIST"), warns="652|frames"),
}

NAMED = {
    "dance1": Expect(60, 1500, 28, "mm", ("Head_FL", "Finger_R", "BigToe_R")),
    "dance2": Expect(60, 1500, 28, "mm", ("Head_FL", "Finger_R")),
    "walk1": Expect(60, 351, 28, "mm"),
    "walk2": Expect(60, 401, 28, "mm"),
}

NOT_RECORDINGS = {".md", ".txt", ".json", ""}


def _check(path, expect: Expect, **options):
    if expect.error:
        with pytest.raises(FileReadError, match=expect.error) as info:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", KinelabWarning)
                kinelab.load(path, **options)
        assert path.name in str(info.value)
        assert "\n" not in str(info.value)
        return None
    if expect.warns:
        with pytest.warns(KinelabWarning, match=expect.warns):
            ds = kinelab.load(path, **options)
    else:
        ds = kinelab.load(path, **options)
    assert ds.attrs["rate"] == pytest.approx(expect.rate, rel=1e-12)
    assert ds.sizes["time"] == expect.frames
    assert ds.sizes["marker"] == expect.markers
    if expect.units:
        assert ds.attrs["units"] == expect.units
    labels = set(ds["marker"].values)
    assert set(expect.labels) <= labels, sorted(set(expect.labels) - labels)
    assert ds.attrs["source"] == path.name
    assert np.isfinite(ds.position.values).any()
    return ds


@pytest.mark.parametrize("relative", sorted(CASES))
def test_real_recording(relative):
    path = shared_file(relative)
    before = path.stat().st_mtime_ns
    _check(path, CASES[relative])
    assert path.stat().st_mtime_ns == before


@pytest.mark.parametrize("name", sorted(NAMED))
def test_mocap_toolbox_structs(name):
    _check(shared_file("mocaptoolbox/mcdemodata.mat"), NAMED[name], name=name)


def test_non_integer_rate_is_kept_exactly():
    # POINT:RATE is the float32 69.99261474609375 (the manifest rounds it to 69.99); kinelab
    # keeps the shortest decimal that is that float32, so 700 frames last 10.0011 s.
    ds = kinelab.load(shared_file("kineticstoolkit/kinematics_racing_propulsion.c3d"))
    assert ds.attrs["rate"] == 69.992615
    assert np.float32(ds.attrs["rate"]) == np.float32(69.99261474609375)


@pytest.mark.parametrize("kind", ["int", "real"])
def test_mips_c3d_equals_its_intel_twin(kind):
    folder = "kineticstoolkit/c3d_test_suite/Sample02/"
    sgi = kinelab.load(shared_file(f"{folder}sgi_{kind}.c3d"))
    pc = kinelab.load(shared_file(f"{folder}pc_{kind}.c3d"))
    assert sgi.attrs["source"] == f"sgi_{kind}.c3d"
    assert sgi.drop_attrs(deep=False).identical(pc.drop_attrs(deep=False))
    assert np.isnan(sgi.position.values).any()  # the twins share their 7.1 % gaps


def test_table_covers_every_recording(shared_data):
    files = {
        str(p.relative_to(SHARED_DATA))
        for p in SHARED_DATA.rglob("*")
        if p.is_file() and p.suffix.lower() not in NOT_RECORDINGS and p.name != "LICENSE"
    }
    assert files - set(CASES) == set(), "add these recordings to CASES"

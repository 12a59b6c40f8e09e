"""Tests of the C3D reader and writer: every real C3D in ../shared/data (with both engines,
which must agree), generated files (a 72,000-frame one), and damaged copies (truncated,
flipped bytes, random bytes, crafted ezc3d crashers)."""

from __future__ import annotations

import hashlib
import json
import struct
import subprocess
import sys
import warnings
from pathlib import Path

import ezc3d
import numpy as np
import pytest
import xarray as xr

import kinelab
from kinelab.errors import FileReadError, KinelabError, KinelabWarning, OutputError
from kinelab.io.c3d.decoder import _write_float_c3d
from kinelab.io.c3d.reader import MAX_FRAMES, write_c3d
from tests.conftest import shared_file

SAMPLE01 = "kineticstoolkit/c3d_test_suite/Sample01/"
SAMPLE02 = "kineticstoolkit/c3d_test_suite/Sample02/"
SAMPLE08 = "kineticstoolkit/c3d_test_suite/Sample08/"
TENNIS = "kineticstoolkit/kinematics_tennis_serve.c3d"
TENNIS_NAN = "kineticstoolkit/kinematics_tennis_serve_nan.c3d"
VICON = "ezc3d-testFiles/Vicon.c3d"

# file: (rate Hz, frames, markers, units, first label, last label, expected warning or None)
# From ../shared/data/MANIFEST.md, except the racing rate: the file stores 69.992615 Hz
# (float32 0x428BFC2A, in the header and POINT:RATE), which the manifest rounds to 69.99.
READABLE = {
    "ezc3d-testFiles/FP_Type3.c3d": (250.0, 2, 34, "mm", "LPSIS", "RH", None),
    "ezc3d-testFiles/Optotrak.c3d": (
        30.0, 29, 54, "mm", "Marker_1", "Marker_54",
        "declares 1149 frames but the file holds only 29 whole frames",
    ),
    VICON: (100.0, 580, 51, "mm", "boite:gauche_ext", "Daphnee:LATH", None),
    **{
        f"{SAMPLE01}{name}.c3d": (50.0, 450, 26, "mm", "RFT1", "pv4", None)
        for name in ("Eb015pi", "Eb015pr", "Eb015vi", "Eb015vr")
    },
    **{
        f"{SAMPLE02}{name}.c3d": (50.0, 89, 36, "mm", "RFT1", "LFA3", None)
        for name in ("pc_int", "pc_real", "dec_int", "dec_real", "sgi_int", "sgi_real")
    },
    **{
        f"{SAMPLE08}TEST{x}PI.c3d": (50.0, 450, 26, "mm", "RFT1", "pv4", None) for x in "ABCD"
    },
    "kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d": (
        100.0, 1050, 48, "mm", "T8", "T8_3", "duplicate labels made unique",
    ),
    "kineticstoolkit/kinematics_racing_propulsion.c3d": (
        69.992615, 700, 41, "m", "Probe1", "GloveR3", None,
    ),
    TENNIS: (50.0, 1092, 39, "m", "C7", "T10", None),
    TENNIS_NAN: (50.0, 1092, 39, "m", "C7", "T10", None),
}  # fmt: skip

UNREADABLE = {
    "ezc3d-testFiles/Kistler.c3d": r"no 3-D points .*analog-only",
    "ezc3d-testFiles/C3DRotationExample.c3d": r"no 3-D points .*rotations only",
}
# MIPS (SGI, big-endian) files: the fast decoder reads them, ezc3d 1.7.2 refuses them.
MIPS = {
    f"{SAMPLE02}sgi_int.c3d": f"{SAMPLE02}pc_int.c3d",
    f"{SAMPLE02}sgi_real.c3d": f"{SAMPLE02}pc_real.c3d",
}


def load_quietly(path, **options):
    """Load, returning (dataset, warning messages)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", KinelabWarning)
        ds = kinelab.load(path, **options)
    return ds, [str(w.message) for w in caught]


def outcome(path, **options):
    """(dataset or the FileReadError message, warning messages) of kinelab.load."""
    try:
        return load_quietly(path, **options)
    except FileReadError as err:
        return str(err), []


def assert_one_line_error(err: pytest.ExceptionInfo, path: Path) -> None:
    message = str(err.value)
    assert repr(str(path)) in message, message
    assert "\n" not in message


# --------------------------------------------------------------------------------------
# Every real C3D file.


@pytest.mark.shared_data
def test_every_c3d_in_shared_data_is_in_the_tables(shared_data):
    found = {str(p.relative_to(shared_data)) for p in shared_data.rglob("*.c3d")}
    assert found == set(READABLE) | set(UNREADABLE)


@pytest.mark.shared_data
@pytest.mark.parametrize("relative", sorted(READABLE))
def test_real_file_loads(relative):
    rate, frames, n_markers, units, first, last, warning = READABLE[relative]
    path = shared_file(relative)
    ds, messages = load_quietly(path)
    assert ds.attrs["rate"] == rate  # exact: the float32 rounded to its shortest decimal
    assert ds.sizes["time"] == frames
    assert ds.sizes["marker"] == n_markers
    assert ds.attrs["units"] == units
    assert ds.attrs["format"] == "c3d" and ds.attrs["source"] == path.name
    assert isinstance(ds.attrs["first_frame"], int)
    assert list(ds.marker.values[[0, -1]]) == [first, last]
    assert np.allclose(np.diff(ds.time.values), 1 / rate)
    if warning is None:
        assert messages == []
    else:
        assert len(messages) == 1 and warning in messages[0]
    assert np.isfinite(ds.position.values).mean() > 0.25


@pytest.mark.shared_data
@pytest.mark.parametrize("relative", sorted(UNREADABLE))
def test_real_file_refused_with_reason(relative):
    path = shared_file(relative)
    with pytest.raises(FileReadError, match=UNREADABLE[relative]) as err:
        kinelab.load(path)
    assert_one_line_error(err, path)


@pytest.mark.shared_data
@pytest.mark.parametrize("relative", sorted(set(READABLE) - set(MIPS) | set(UNREADABLE)))
def test_fast_and_ezc3d_engines_identical(relative):
    # The performance goal's contract: on every C3D that ezc3d reads, the fast decoder
    # (the default) gives the identical dataset -- values, NaN pattern, coordinates,
    # attrs -- and the identical warnings, or the identical error.
    path = shared_file(relative)
    fast, fast_warnings = outcome(path, engine="fast")
    slow, slow_warnings = outcome(path, engine="ezc3d")
    auto, auto_warnings = outcome(path)
    if relative in UNREADABLE:
        assert fast == slow == auto and isinstance(fast, str)
        return
    xr.testing.assert_identical(fast, slow)
    xr.testing.assert_identical(fast, auto)
    assert np.array_equal(np.isnan(fast.position.values), np.isnan(slow.position.values))
    assert fast.attrs == slow.attrs
    assert fast_warnings == slow_warnings == auto_warnings


@pytest.mark.shared_data
@pytest.mark.parametrize("relative", sorted(MIPS))
def test_mips_files_load_like_their_intel_twins(relative):
    # Sample02 saved by an SGI (big-endian) and by a PC: the same dataset.
    sgi = kinelab.load(shared_file(relative))
    pc = kinelab.load(shared_file(MIPS[relative]))
    assert (sgi.attrs["rate"], sgi.sizes["time"], sgi.sizes["marker"]) == (50.0, 89, 36)
    assert sgi.attrs["units"] == "mm"
    xr.testing.assert_identical(sgi.drop_attrs(deep=False), pc.drop_attrs(deep=False))
    assert {k: v for k, v in sgi.attrs.items() if k != "source"} == {
        k: v for k, v in pc.attrs.items() if k != "source"
    }
    assert 0.05 < np.isnan(sgi.position.values[..., 0]).mean() < 0.1  # 7.1 % (manifest)
    with pytest.raises(FileReadError, match="MIPS .* not supported by ezc3d"):
        kinelab.load(shared_file(relative), engine="ezc3d")


def test_unknown_engine_is_refused(tmp_path):
    path = ezc3d_file(tmp_path / "a.c3d", ["A"])
    with pytest.raises(KinelabError, match="engine must be one of 'auto', 'fast', 'ezc3d'"):
        kinelab.load(path, engine="gpu")


N_LONG = 72_000  # 10 min at 120 Hz: more frames than the 16-bit C3D header can count


def test_long_file_loads_every_frame(tmp_path):
    rng = np.random.default_rng(72)
    xyz = (rng.standard_normal((N_LONG, 4, 3)) * 400).astype(np.float32).astype(np.float64)
    xyz[70_000:70_050, 2] = np.nan  # a gap beyond frame 65 535
    path = tmp_path / "long.c3d"
    _write_float_c3d(path, xyz, ["HEAD", "HAND", "KNEE", "FOOT"], rate=120.0)
    ds = kinelab.load(path)
    assert ds.sizes["time"] == N_LONG and ds.attrs["rate"] == 120.0
    assert ds.time.values[-1] == (N_LONG - 1) / 120.0
    np.testing.assert_array_equal(ds.position.values, xyz)  # every frame, NaN included
    assert np.isnan(ds.position.values[70_000:70_050, 2]).all()
    assert ds.attrs["first_frame"] == 1
    xr.testing.assert_identical(ds, kinelab.load(path, engine="ezc3d"))


def test_auto_falls_back_to_ezc3d_where_the_fast_decoder_declines(tmp_path):
    # Header word 2 says 2 points, POINT:USED (and the frame records) 3: the fast decoder
    # refuses to guess; ezc3d follows the parameters, and "auto" uses it, with a warning.
    path = ezc3d_file(tmp_path / "ok.c3d", ["A", "B", "C"], n_frames=6)
    reference = kinelab.load(path)
    buf = bytearray(path.read_bytes())
    struct.pack_into("<H", buf, 2, 2)
    odd = tmp_path / "odd.c3d"
    odd.write_bytes(bytes(buf))
    with pytest.raises(FileReadError, match="header stores 2 points per frame but POINT:USED is 3"):
        kinelab.load(odd, engine="fast")
    with pytest.warns(KinelabWarning, match="POINT:USED is 3; read with ezc3d") as record:
        auto = kinelab.load(odd)
    assert len(record) == 1
    slow = kinelab.load(odd, engine="ezc3d")
    xr.testing.assert_identical(auto, slow)
    xr.testing.assert_identical(auto.drop_attrs(deep=False), reference.drop_attrs(deep=False))


@pytest.mark.shared_data
def test_first_frame_from_header():
    ds = kinelab.load(shared_file("ezc3d-testFiles/FP_Type3.c3d"))
    assert ds.attrs["first_frame"] == 1166  # 1-based, as stored (ezc3d reports 1165)
    assert kinelab.load(shared_file(VICON)).attrs["first_frame"] == 1


@pytest.mark.shared_data
@pytest.mark.parametrize(
    ("reference", "others", "tolerance"),
    [
        # Integer files hold multiples of POINT:SCALE (0.0833 mm); the REAL ones were made
        # from them, so they agree to float32 rounding (measured 1.0e-4 mm).
        (f"{SAMPLE01}Eb015pr.c3d", [f"{SAMPLE01}Eb015vr.c3d"], 1e-6),
        (
            f"{SAMPLE01}Eb015pr.c3d",
            [f"{SAMPLE01}Eb015pi.c3d", f"{SAMPLE01}Eb015vi.c3d"]
            + [f"{SAMPLE08}TEST{x}PI.c3d" for x in "ABCD"],
            0.0834,
        ),
        # Sample02: scale 0.2812 mm; pc_int is one step off pc_real (measured 0.28118).
        (f"{SAMPLE02}pc_real.c3d", [f"{SAMPLE02}dec_real.c3d"], 1e-6),
        (f"{SAMPLE02}pc_real.c3d", [f"{SAMPLE02}pc_int.c3d", f"{SAMPLE02}dec_int.c3d"], 0.282),
    ],
)
def test_intel_dec_int_float_variants_agree(reference, others, tolerance):
    ref = kinelab.load(shared_file(reference)).position.values
    for other in others:
        ds = kinelab.load(shared_file(other))
        pos = ds.position.values
        assert np.array_equal(np.isnan(pos), np.isnan(ref)), other
        assert np.nanmax(np.abs(pos - ref)) <= tolerance, other
    assert 2400 < np.nanmax(np.abs(ref)) < 2600  # real positions, in mm


@pytest.mark.shared_data
def test_tennis_serve_with_and_without_rsho_gaps():
    full = kinelab.load(shared_file(TENNIS))
    gaps = kinelab.load(shared_file(TENNIS_NAN))
    assert full.attrs["subjects"] == ["Derrick"] == gaps.attrs["subjects"]
    assert list(full.marker.values) == list(gaps.marker.values)
    a, b = full.position.values, gaps.position.values
    assert not np.isnan(a).any()
    present = ~np.isnan(b)
    assert np.array_equal(a[present], b[present])
    nan_markers = [m for m in gaps.marker.values if np.isnan(gaps.position.sel(marker=m)).any()]
    assert nan_markers == ["RSHO"]
    rsho = np.isnan(gaps.position.sel(marker="RSHO").values).all(axis=1)
    assert rsho.sum() == 145  # 13.3 % of 1092 frames (manifest)
    assert round(rsho.mean() * 100, 1) == 13.3


@pytest.mark.shared_data
def test_subject_prefix_kept_when_asked():
    ds = kinelab.load(shared_file(TENNIS), strip_subject=False)
    assert ds.marker.values[0] == "Derrick:C7"
    assert ds.attrs["subjects"] == ["Derrick"]


@pytest.mark.shared_data
def test_vicon_two_subjects_and_negative_residual_gaps():
    ds = kinelab.load(shared_file(VICON))
    labels = list(ds.marker.values)
    assert ds.attrs["subjects"] == ["boite", "Daphnee"]
    assert sum(m.startswith("boite:") for m in labels) == 8
    assert sum(m.startswith("Daphnee:") for m in labels) == 43
    # Residual < 0 -> NaN: manifest says NaN 1.0 % overall and 16 % on SCAP_CP.
    pos = ds.position.values
    assert np.array_equal(np.isnan(pos).any(axis=2), np.isnan(pos).all(axis=2))
    assert abs(np.isnan(pos[..., 0]).mean() - 0.0103) < 0.0005
    scap = np.isnan(ds.position.sel(marker="Daphnee:SCAP_CP").values[:, 0]).mean()
    assert abs(scap - 0.16) < 0.005
    raw = ezc3d.c3d(str(shared_file(VICON)))["data"]["meta_points"]["residuals"][0].T
    assert np.array_equal(np.isnan(pos[..., 0]), raw < 0)


@pytest.mark.shared_data
def test_duplicate_labels_made_unique_with_one_warning():
    path = shared_file("kineticstoolkit/c3d_test_suite/others/duplicate_labels.c3d")
    with pytest.warns(KinelabWarning, match="duplicate labels made unique") as record:
        ds = kinelab.load(path)
    assert len(record) == 1
    labels = list(ds.marker.values)
    assert len(set(labels)) == 48
    assert labels.count("TEMPG") == 1 and "TEMPG_2" in labels and "TEMPG_4" in labels
    for name in ("TEMPG", "TEMPD", "CLAVD", "MTTETE"):
        assert name in str(record[0].message)


@pytest.mark.shared_data
def test_labels_longer_than_used_are_cut():
    # Sample01 stores 48 POINT:LABELS entries for 26 points: the first 26 are the points.
    ds = kinelab.load(shared_file(f"{SAMPLE01}Eb015pi.c3d"))
    assert list(ds.marker.values[:6]) == ["RFT1", "RFT2", "RFT3", "LFT1", "LFT2", "LFT3"]
    assert ds.sizes["marker"] == 26


@pytest.mark.shared_data
def test_racing_rate_is_the_stored_float32():
    path = shared_file("kineticstoolkit/kinematics_racing_propulsion.c3d")
    stored = np.frombuffer(path.read_bytes()[20:24], "<f4")[0]
    ds = kinelab.load(path)
    assert ds.attrs["rate"] == 69.992615
    assert np.float32(ds.attrs["rate"]) == stored  # round-trips through float32
    assert 0.22 < np.isnan(ds.position.values[..., 0]).mean() < 0.225  # gaps stored as NaN


# --------------------------------------------------------------------------------------
# Generated files (ezc3d's writer).


def ezc3d_file(path, labels, n_frames=4, *, rate=100.0, units=("mm",), points=None):
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = list(units)
    if points is None:
        points = np.ones((4, len(labels), n_frames))
        points[:3] = np.arange(3 * len(labels) * n_frames).reshape(3, len(labels), n_frames) + 1
    c3d["data"]["points"] = points
    c3d.write(str(path))
    return path


def test_more_than_255_points(tmp_path):
    labels = [f"M{i:03d}" for i in range(300)]
    path = ezc3d_file(tmp_path / "many.c3d", labels)
    ds = kinelab.load(path)
    assert list(ds.marker.values) == labels  # LABELS (255) + LABELS2 (45)
    assert float(ds.position.sel(marker="M299")[0, 2]) == 2 * 300 * 4 + 299 * 4 + 1


def test_float32_rate_69_99_is_exact(tmp_path):
    ds = kinelab.load(ezc3d_file(tmp_path / "r.c3d", ["A"], rate=69.99))
    assert ds.attrs["rate"] == 69.99


def test_zeros_are_missing_option(tmp_path):
    points = np.ones((4, 2, 3))
    points[:3, 1, 1] = 0.0
    path = ezc3d_file(tmp_path / "z.c3d", ["A", "B"], points=points)
    assert np.isnan(kinelab.load(path).position.values[1, 1]).all()
    kept = kinelab.load(path, zeros_are_missing=False).position.values
    assert not np.isnan(kept).any() and (kept[1, 1] == 0).all()


@pytest.mark.parametrize(("unit", "factor"), [("cm", 10.0), ("in", 25.4)])
def test_other_length_units_converted_to_mm(tmp_path, unit, factor):
    path = ezc3d_file(tmp_path / "u.c3d", ["A"], units=(unit,))
    with pytest.warns(KinelabWarning, match=f"stored in '{unit}'; converted to mm"):
        ds = kinelab.load(path)
    assert ds.attrs["units"] == "mm"
    assert np.allclose(ds.position.values[0, 0], np.array([1, 5, 9]) * factor)


def test_unknown_units_refused(tmp_path):
    path = ezc3d_file(tmp_path / "u.c3d", ["A"], units=("furlong",))
    with pytest.raises(FileReadError, match="unknown POINT:UNITS 'furlong'") as err:
        kinelab.load(path)
    assert_one_line_error(err, path)


def test_empty_label_gets_a_name(tmp_path):
    path = ezc3d_file(tmp_path / "e.c3d", ["A", "", "C"])
    with pytest.warns(KinelabWarning, match="1 empty label"):
        ds = kinelab.load(path)
    assert list(ds.marker.values) == ["A", "point_2", "C"]


def test_sniffed_without_suffix(tmp_path):
    path = ezc3d_file(tmp_path / "trial.c3d", ["A"])
    bare = path.rename(tmp_path / "trial.bin")
    assert kinelab.load(bare).attrs["format"] == "c3d"


# --------------------------------------------------------------------------------------
# Writing.


def synthetic(n_frames=120, n_markers=5, units="mm", rate=100.0, seed=1):
    rng = np.random.default_rng(seed)
    data = np.cumsum(rng.normal(0, 2, (n_frames, n_markers, 3)), axis=0) + 500
    data[10:25, 1] = np.nan
    data[40, 3, 2] = np.nan  # a partial NaN: the whole point becomes missing in C3D
    return kinelab.make_positions(data, [f"J{i}" for i in range(n_markers)], rate, units=units)


@pytest.mark.parametrize(("units", "rate"), [("mm", 100.0), ("m", 69.99)])
def test_round_trip(tmp_path, units, rate):
    ds = synthetic(units=units, rate=rate)
    if units == "m":
        ds = kinelab.to_units(ds, "m")
    path = kinelab.save(ds, tmp_path / "out.c3d")
    back = kinelab.load(path)
    assert back.attrs["rate"] == rate and back.attrs["units"] == units
    assert list(back.marker.values) == list(ds.marker.values)
    expected = ds.position.values.copy()
    expected[np.isnan(expected).any(axis=2)] = np.nan
    assert np.array_equal(np.isnan(back.position.values), np.isnan(expected))
    assert np.allclose(
        back.position.values, expected.astype(np.float32), rtol=0, atol=0, equal_nan=True
    )
    assert back.attrs["first_frame"] == 1


def test_write_is_deterministic(tmp_path):
    ds = synthetic(n_frames=300, n_markers=260)
    first = kinelab.save(ds, tmp_path / "a.c3d").read_bytes()
    second = kinelab.save(ds, tmp_path / "b.c3d").read_bytes()
    assert hashlib.sha256(first).digest() == hashlib.sha256(second).digest()
    assert kinelab.load(tmp_path / "b.c3d").sizes["marker"] == 260


def test_first_frame_written(tmp_path):
    ds = synthetic()
    ds.attrs["first_frame"] = 37
    assert kinelab.load(kinelab.save(ds, tmp_path / "f.c3d")).attrs["first_frame"] == 37


def test_too_many_frames_is_an_output_error(tmp_path):
    ds = kinelab.make_positions(np.ones((MAX_FRAMES + 1, 1, 3)), ["A"], rate=1000.0)
    target = tmp_path / "long.c3d"
    with pytest.raises(OutputError, match="65536 frames is more than C3D can store") as err:
        kinelab.save(ds, target)
    assert repr(str(target)) in str(err.value)
    assert list(tmp_path.iterdir()) == []  # no partial or temporary file left


def test_longest_recording_round_trips(tmp_path):
    ds = kinelab.make_positions(np.ones((MAX_FRAMES, 1, 3)), ["A"], rate=1000.0)
    assert kinelab.load(kinelab.save(ds, tmp_path / "long.c3d")).sizes["time"] == MAX_FRAMES


def test_write_c3d_does_not_modify_input(tmp_path):
    ds = synthetic()
    before = ds.copy(deep=True)
    write_c3d(ds, tmp_path / "x.c3d")
    assert ds.identical(before)


# --------------------------------------------------------------------------------------
# Bad input.


def param_value_offset(buf: bytes, group: str, name: str) -> int:
    """Byte offset of the first value of GROUP:NAME in a little-endian C3D file."""
    start = (buf[0] - 1) * 512
    pos, groups, found = start + 4, {}, {}
    while True:
        n_name, gid = struct.unpack_from("<bb", buf, pos)
        if n_name == 0:
            break
        label = buf[pos + 2 : pos + 2 + abs(n_name)].decode()
        at = pos + 2 + abs(n_name)
        (offset,) = struct.unpack_from("<H", buf, at)
        if gid < 0:
            groups[-gid] = label
        else:
            found[(gid, label)] = at + 4 + buf[at + 3]
        if offset == 0:
            break
        pos = at + offset
    gid = next(g for g, label in groups.items() if label == group)
    return found[(gid, name)]


def test_zero_frames(tmp_path):
    buf = bytearray(ezc3d_file(tmp_path / "src.c3d", ["A", "B"], 3).read_bytes())
    struct.pack_into("<H", buf, param_value_offset(buf, "POINT", "FRAMES"), 0)
    struct.pack_into("<HH", buf, 6, 1, 0)  # header first frame 1, last frame 0
    path = tmp_path / "empty.c3d"
    path.write_bytes(bytes(buf[: (buf[16] - 1) * 512]))  # and no data blocks
    with pytest.raises(FileReadError, match="no frames") as err:
        kinelab.load(path)
    assert_one_line_error(err, path)


def test_random_bytes_and_text(tmp_path):
    rng = np.random.default_rng(7)
    cases = {
        "random.c3d": rng.integers(0, 256, 5000, dtype=np.uint8).tobytes(),
        "notes.c3d": b"Trial notes: subject 3, 100 Hz\n" * 20,
        "PP.c3d": b"PP: text whose second byte is 0x50, like a C3D's\n" * 20,
        "tiny.c3d": b"\x02P",
        "header-only.c3d": b"\x02P" + bytes(300),
    }
    random_p = bytearray(rng.integers(0, 256, 20000, dtype=np.uint8).tobytes())
    random_p[0], random_p[1] = 2, 0x50
    cases["random-0x50.c3d"] = bytes(random_p)
    for name, content in cases.items():
        path = tmp_path / name
        path.write_bytes(content)
        with pytest.raises(FileReadError) as err:
            kinelab.load(path)
        assert_one_line_error(err, path)
    for name in ("notes.c3d", "PP.c3d"):
        with pytest.raises(FileReadError, match="not a C3D file"):
            kinelab.load(tmp_path / name)
    with pytest.raises(FileReadError, match="truncated inside the 512-byte header"):
        kinelab.load(tmp_path / "header-only.c3d")


@pytest.mark.shared_data
def test_truncated_copies(tmp_path):
    # Eb015pi: parameters at byte 512-4725, data from byte 5120, 336-byte frames.
    source = shared_file(f"{SAMPLE01}Eb015pi.c3d")
    content = source.read_bytes()
    digest = hashlib.sha256(content).hexdigest()
    where = {
        1: "not a C3D", 100: "header", 511: "header", 515: "before the parameter section",
        600: "parameter section", 2000: "parameter section", 4700: "parameter section",
        5120 + 336 * 100 + 17: "data section", 78337: "data section",
        156320 - 100: "data section",
    }  # fmt: skip
    for size, part in where.items():
        path = tmp_path / f"cut{size}.c3d"
        path.write_bytes(content[:size])
        with pytest.raises(FileReadError, match=part) as err:
            kinelab.load(path)
        assert_one_line_error(err, path)
    assert hashlib.sha256(source.read_bytes()).hexdigest() == digest


@pytest.mark.shared_data
def test_flipped_parameter_bytes(tmp_path):
    # 40 copies of Vicon.c3d with 1-4 random bytes of the parameter section changed: each
    # gives a valid dataset or a one-line FileReadError, with either engine, and where
    # both engines read a copy they give the same dataset.
    source = shared_file(VICON)
    content = source.read_bytes()
    digest = hashlib.sha256(content).hexdigest()
    rng = np.random.default_rng(2024)
    paths = []
    for k in range(40):
        buf = bytearray(content)
        for i in rng.integers(512, 14333, size=rng.integers(1, 5)):
            buf[i] = rng.integers(0, 256)
        paths.append(tmp_path / f"flip{k}.c3d")
        paths[-1].write_bytes(bytes(buf))
    results = read_in_child(["auto", "ezc3d"], paths)
    outcomes = {"error": 0, "dataset": 0, "both": 0}
    for path in map(str, paths):
        auto, slow = results["auto"][path], results["ezc3d"][path]
        for result in (auto, slow):
            if result.startswith("FileReadError"):
                assert repr(path) in result and "\n" not in result
            else:
                assert result.startswith("dataset 51 markers"), result  # validated, 51 points
        outcomes["error" if auto.startswith("FileReadError") else "dataset"] += 1
        if auto.startswith("dataset") and slow.startswith("dataset"):
            assert auto == slow, path  # same values, labels and attrs
            outcomes["both"] += 1
    # measured 4 errors, 36 datasets, 35 of them read by both engines
    assert outcomes["error"] >= 3 and outcomes["both"] >= 20, outcomes
    assert hashlib.sha256(source.read_bytes()).hexdigest() == digest


@pytest.mark.shared_data
def test_zero_rate_and_numeric_units(tmp_path):
    # Found by fuzzing: POINT:RATE and the header rate 0 in a file with analog channels
    # (ANALOG:RATE / POINT:RATE), and POINT:UNITS stored as bytes instead of characters.
    buf = bytearray(shared_file("ezc3d-testFiles/FP_Type3.c3d").read_bytes())
    struct.pack_into("<f", buf, param_value_offset(buf, "POINT", "RATE"), 0.0)
    struct.pack_into("<f", buf, 20, 0.0)
    path = tmp_path / "rate0.c3d"
    path.write_bytes(bytes(buf))
    for engine in ("fast", "ezc3d"):
        with pytest.raises(FileReadError, match=r"invalid POINT:RATE \(0 Hz\)"):
            kinelab.load(path, engine=engine)
    source = shared_file(f"{SAMPLE02}pc_int.c3d")
    buf = bytearray(source.read_bytes())
    struct.pack_into("<b", buf, param_value_offset(buf, "POINT", "UNITS") - 3, 1)
    path = tmp_path / "units.c3d"
    path.write_bytes(bytes(buf))
    with pytest.warns(KinelabWarning, match="POINT:UNITS is missing \\(or not text\\)"):
        ds = kinelab.load(path)
    assert ds.attrs["units"] == "mm"
    assert ds.position.equals(kinelab.load(source).position)


@pytest.mark.shared_data
def test_scale_and_header_disagreeing_is_refused(tmp_path):
    buf = bytearray(shared_file(f"{SAMPLE01}Eb015pr.c3d").read_bytes())
    struct.pack_into("<f", buf, param_value_offset(buf, "POINT", "SCALE"), 0.0833)
    path = tmp_path / "scale.c3d"
    path.write_bytes(bytes(buf))
    with pytest.raises(FileReadError, match="disagree on integer or float storage"):
        kinelab.load(path)


# Damaged files that crash, hang or exhaust memory in ezc3d 1.7.2 when given to it
# directly (found by fuzzing). They are read in a child process, so a regression in the
# pre-checks fails a test instead of killing or hanging the test run.
CHILD = """
import hashlib, json, sys, warnings
warnings.simplefilter("ignore")
from kinelab.io.c3d.reader import read_c3d
from kinelab.errors import FileReadError
out = {}
for engine in sys.argv[1].split(","):
    out[engine] = {}
    for path in sys.argv[2:]:
        try:
            ds = read_c3d(path, engine=engine)
        except FileReadError as err:
            out[engine][path] = "FileReadError: " + str(err)
            continue
        content = hashlib.sha256(ds.position.values.tobytes())
        content.update(json.dumps([list(ds.marker.values), ds.attrs]).encode())
        out[engine][path] = f"dataset {ds.sizes['marker']} markers {content.hexdigest()}"
print(json.dumps(out))
"""


def read_in_child(engines, paths):
    """{engine: {path: "dataset ..." or "FileReadError: ..."}}, read in a fresh process."""
    child = subprocess.run(
        [sys.executable, "-c", CHILD, ",".join(engines), *map(str, paths)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(kinelab.__file__).parents[1],
    )
    assert child.returncode == 0, child.stderr[-2000:]
    return json.loads(child.stdout)


@pytest.mark.shared_data
def test_ezc3d_crashers_are_refused_before_ezc3d(tmp_path):
    optotrak = shared_file("ezc3d-testFiles/Optotrak.c3d").read_bytes()
    racing = shared_file("kineticstoolkit/kinematics_racing_propulsion.c3d").read_bytes()
    fp_type3 = shared_file("ezc3d-testFiles/FP_Type3.c3d").read_bytes()
    # name: (content, expected with engine="ezc3d", expected with engine="auto")
    cases: dict[str, tuple[bytes, str, str]] = {}

    def edit(buf, offset, fmt, value):
        buf = bytearray(buf)
        struct.pack_into(fmt, buf, offset, value)
        return bytes(buf)

    used = param_value_offset(optotrak, "FORCE_PLATFORM", "USED")
    # ezc3d reads description lengths as signed bytes: 200 makes it ask for ~4 GB buffers
    # (a hang, or std::bad_alloc under a memory limit), 255 a segmentation fault. The
    # parameter walk, shared by both engines, refuses them.
    for length in (200, 255):
        problem = f"description of {length}"
        cases[f"desc{length}"] = (edit(optotrak, used + 2, "<B", length), problem, problem)
    # Truncated just inside the parameter section: segmentation fault / std::bad_alloc.
    for size in (522, 612):
        problem = "truncated inside the parameter section"
        cases[f"cut{size}"] = (fp_type3[:size], problem, problem)
    # ANALOG:RATE 1e9 Hz: ezc3d builds 14 million empty analog sub-frames per frame
    # (std::bad_alloc, or gigabytes); a negative rate gives std::length_error. The file
    # has no analog channel, so the fast decoder, which skips analog data, reads it.
    rate_at = param_value_offset(racing, "ANALOG", "RATE")
    cases["analog_rate"] = (edit(racing, rate_at, "<f", 1e9), "corrupt analog", "dataset")
    cases["analog_rate_neg"] = (edit(racing, rate_at, "<f", -1e30), "ANALOG:RATE", "dataset")
    # With 16 analog channels, ANALOG:RATE 1e9 Hz makes the frame record the parameters
    # describe differ from the header's: "auto" falls back to ezc3d's reading, whose
    # layout is checked first (4 million samples per channel do not fit in the file).
    rate_at = param_value_offset(fp_type3, "ANALOG", "RATE")
    fp_rate = edit(fp_type3, rate_at, "<f", 1e9)
    truncated = "truncated inside the data section: the header says 2 frames of 256000544 bytes"
    cases["fallback_analog_rate"] = (fp_rate, truncated, truncated)
    # The same ANALOG:RATE in a file whose header says 40 points and POINT:USED 41: "auto"
    # falls back to ezc3d, whose own checks refuse it.
    guarded = edit(cases["analog_rate"][0], 2, "<H", 40)
    cases["fallback_guarded"] = (guarded, "corrupt analog", "corrupt analog")
    # A group id of 0 (ezc3d would index group -1; 1.7.2 happens to check it).
    cases["gid0"] = (edit(fp_type3, 517, "<b", 0), "group id 0", "group id 0")
    paths = {}
    for name, (content, *_) in cases.items():
        paths[name] = tmp_path / f"{name}.c3d"
        paths[name].write_bytes(content)
    results = read_in_child(["ezc3d", "auto", "fast"], paths.values())
    for name, (_, slow, auto) in cases.items():
        for engine, expected in (("ezc3d", slow), ("auto", auto)):
            result = results[engine][str(paths[name])]
            if expected == "dataset":
                assert result.startswith("dataset"), (name, engine, result)
            else:
                assert result.startswith("FileReadError") and expected in result, (name, result)
    fast = results["fast"][str(paths["fallback_guarded"])]
    assert "the header stores 40 points per frame but POINT:USED is 41" in fast

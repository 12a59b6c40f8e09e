"""The fast C3D decoder (kinelab.io.c3d.decoder) against ezc3d, py-c3d and corrupt files."""

from __future__ import annotations

import struct
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest

from kinelab.errors import FileReadError, KinelabWarning
from kinelab.io.c3d import decoder as cb
from tests.conftest import shared_file

SUITE = "kineticstoolkit/c3d_test_suite/"
# Every .c3d under ../shared/data that ezc3d 1.7.2 reads (MANIFEST.md); the two MIPS files
# (which ezc3d refuses) are checked against their Intel twins below.
EZC3D_FILES = [
    "ezc3d-testFiles/C3DRotationExample.c3d",
    "ezc3d-testFiles/FP_Type3.c3d",
    "ezc3d-testFiles/Kistler.c3d",
    "ezc3d-testFiles/Optotrak.c3d",
    "ezc3d-testFiles/Vicon.c3d",
    SUITE + "Sample01/Eb015pi.c3d",
    SUITE + "Sample01/Eb015pr.c3d",
    SUITE + "Sample01/Eb015vi.c3d",
    SUITE + "Sample01/Eb015vr.c3d",
    SUITE + "Sample02/dec_int.c3d",
    SUITE + "Sample02/dec_real.c3d",
    SUITE + "Sample02/pc_int.c3d",
    SUITE + "Sample02/pc_real.c3d",
    SUITE + "Sample08/TESTAPI.c3d",
    SUITE + "Sample08/TESTBPI.c3d",
    SUITE + "Sample08/TESTCPI.c3d",
    SUITE + "Sample08/TESTDPI.c3d",
    SUITE + "others/duplicate_labels.c3d",
    "kineticstoolkit/kinematics_racing_propulsion.c3d",
    "kineticstoolkit/kinematics_tennis_serve.c3d",
    "kineticstoolkit/kinematics_tennis_serve_nan.c3d",
]
# Optotrak.c3d's header and POINT:FRAMES claim 1149 frames; its data stop (on a frame
# boundary) after 29, which ezc3d reads (and writes back into POINT:FRAMES).
SHORT_FILES = {"ezc3d-testFiles/Optotrak.c3d": 29}


def _read(path: Path, relative: str) -> cb.C3DPoints:
    if relative in SHORT_FILES:
        with pytest.warns(KinelabWarning, match="holds only 29 whole frames; using 29"):
            return cb.read_c3d_points(path)
    return cb.read_c3d_points(path)


def _same_values(mine: object, theirs: object) -> bool:
    if isinstance(mine, list):
        return mine == list(theirs)
    return np.shape(mine) in ((), np.shape(theirs)) and np.array_equal(
        np.ravel(mine), np.ravel(theirs)
    )


# --------------------------------------------------------------------------- real files


@pytest.mark.shared_data
@pytest.mark.parametrize("relative", EZC3D_FILES)
def test_identical_to_ezc3d(relative: str) -> None:
    ezc3d = pytest.importorskip("ezc3d")
    path = shared_file(relative)
    mine = _read(path, relative)
    theirs = ezc3d.c3d(str(path))
    # ezc3d: (4, points, frames), NaN where the residual is negative; same rule here.
    expected = np.moveaxis(theirs["data"]["points"][:3], 0, -1).transpose(1, 0, 2)
    assert mine.positions.dtype == np.float64
    np.testing.assert_array_equal(mine.positions, expected)
    # Same invalid points: residual -1 here exactly where ezc3d's residual is negative.
    np.testing.assert_array_equal(
        mine.residuals == -1.0, theirs["data"]["meta_points"]["residuals"][0].T < 0
    )
    point = theirs["parameters"]["POINT"]
    labels = list(point["LABELS"]["value"]) + list(point.get("LABELS2", {}).get("value", []))
    assert mine.labels == labels[: expected.shape[1]]
    assert (
        mine.positions.shape[0]
        == theirs["header"]["points"]["last_frame"]
        + 1
        - (theirs["header"]["points"]["first_frame"])
    )
    if "POINT" in mine.parameters:  # Kistler.c3d has no POINT group: ezc3d invents one
        assert mine.rate == point["RATE"]["value"][0]
        units = list(point["UNITS"]["value"])
        assert mine.units == (units[0] if units else "")
    # Every parameter read equals ezc3d's (ezc3d adds defaults and rewrites FRAMES).
    for group, params in mine.parameters.items():
        for name, value in params.items():
            if relative in SHORT_FILES and (group, name) == ("POINT", "FRAMES"):
                continue
            assert _same_values(value, theirs["parameters"][group][name]["value"]), (
                group,
                name,
            )


@pytest.mark.shared_data
def test_known_values_vicon() -> None:
    # Vicon.c3d: 580 frames x 51 points at 100 Hz, 1 % occlusions (MANIFEST.md).
    mine = cb.read_c3d_points(shared_file("ezc3d-testFiles/Vicon.c3d"))
    assert mine.positions.shape == (580, 51, 3)
    assert (mine.rate, mine.units, mine.first_frame) == (100.0, "mm", 1)
    assert mine.labels[0] == "boite:gauche_ext" and mine.labels[8] == "Daphnee:ASISr"
    assert mine.header["analog_per_frame"] == 760  # 38 channels x 20 samples, skipped
    np.testing.assert_allclose(mine.positions[0, 0], [44.16279, -276.86194, 675.69684])
    assert np.isnan(mine.positions[..., 0]).sum() == 305
    assert np.array_equal(np.isnan(mine.positions[..., 0]), mine.residuals == -1.0)


@pytest.mark.shared_data
@pytest.mark.parametrize(
    "relative",
    [
        SUITE + "Sample01/Eb015pi.c3d",
        SUITE + "Sample01/Eb015vr.c3d",
        SUITE + "Sample02/pc_real.c3d",
        SUITE + "Sample02/dec_int.c3d",
        SUITE + "Sample02/sgi_int.c3d",
        SUITE + "others/duplicate_labels.c3d",
    ],
)
def test_residuals_follow_the_specification(relative: str) -> None:
    # Low byte of the residual word x |POINT:SCALE|, -1 when invalid: what py-c3d computes
    # (in float32). (ezc3d 1.7.2 reports the high byte, the camera mask, instead.)
    c3d = pytest.importorskip("c3d")
    path = shared_file(relative)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # py-c3d: "No analog data found"
        with open(path, "rb") as handle:
            frames = [points for _, points, _ in c3d.Reader(handle).read_frames()]
    reference = np.asarray(frames)[..., 3]
    mine = cb.read_c3d_points(path).residuals
    np.testing.assert_array_equal(mine.astype(np.float32), reference.astype(np.float32))
    assert (mine[mine >= 0] > 0).mean() > 0.5  # most valid points carry a residual


@pytest.mark.shared_data
@pytest.mark.parametrize("kind", ["int", "real"])
def test_mips_equals_intel(kind: str) -> None:
    # Sample02: the same recording saved by an SGI (MIPS, big-endian) and a PC.
    sgi = cb.read_c3d_points(shared_file(SUITE + f"Sample02/sgi_{kind}.c3d"))
    pc = cb.read_c3d_points(shared_file(SUITE + f"Sample02/pc_{kind}.c3d"))
    assert sgi.header["processor"] == "mips" and pc.header["processor"] == "intel"
    assert sgi.positions.shape == (89, 36, 3)
    np.testing.assert_array_equal(sgi.positions, pc.positions)
    np.testing.assert_array_equal(sgi.residuals, pc.residuals)
    assert (sgi.labels, sgi.rate, sgi.units) == (pc.labels, pc.rate, pc.units)
    assert 0.05 < np.isnan(sgi.positions[..., 0]).mean() < 0.1  # 7.1 % invalid
    for group, params in pc.parameters.items():
        for name, value in params.items():
            assert _same_values(sgi.parameters[group][name], value), (group, name)


@pytest.mark.shared_data
@pytest.mark.parametrize(
    ("dec", "intel"),
    [
        ("Sample01/Eb015vr.c3d", "Sample01/Eb015pr.c3d"),
        ("Sample01/Eb015vi.c3d", "Sample01/Eb015pi.c3d"),
        ("Sample02/dec_real.c3d", "Sample02/pc_real.c3d"),
    ],
)
def test_dec_equals_intel(dec: str, intel: str) -> None:
    a = cb.read_c3d_points(shared_file(SUITE + dec))
    b = cb.read_c3d_points(shared_file(SUITE + intel))
    assert a.header["processor"] == "dec"
    # The header floats are VAX F-floats: decoded, they equal the Intel copy.
    assert (a.header["scale"], a.header["rate"]) == (b.header["scale"], b.header["rate"])
    np.testing.assert_array_max_ulp(
        a.positions.astype(np.float32), b.positions.astype(np.float32), maxulp=1
    )
    np.testing.assert_array_equal(np.isnan(a.positions), np.isnan(b.positions))
    np.testing.assert_array_equal(a.residuals, b.residuals)


@pytest.mark.shared_data
def test_dec_int_sample02_differs_from_pc_by_one_count_at_most() -> None:
    # The c3d.org DEC and PC integer copies of Sample02 differ in 59 of 9612 stored
    # integers by one count (both decoders agree: ezc3d gives the same values).
    a = cb.read_c3d_points(shared_file(SUITE + "Sample02/dec_int.c3d"))
    b = cb.read_c3d_points(shared_file(SUITE + "Sample02/pc_int.c3d"))
    counts = np.abs(a.positions - b.positions) / b.parameters["POINT"]["SCALE"]
    np.testing.assert_allclose(counts[~np.isnan(counts)], np.round(counts[~np.isnan(counts)]))
    assert np.nanmax(counts) == pytest.approx(1.0) and np.sum(counts > 0.5) == 59
    np.testing.assert_array_equal(np.isnan(a.positions), np.isnan(b.positions))


@pytest.mark.shared_data
def test_labels_longer_than_used_and_first_frame() -> None:
    path = shared_file(SUITE + "Sample01/Eb015pi.c3d")
    params = cb.read_c3d_parameters(path)
    assert len(params["POINT"]["LABELS"]) == 48 and params["POINT"]["USED"] == 26
    mine = cb.read_c3d_points(path)
    assert len(mine.labels) == 26 and mine.labels[-1] == "pv4"
    assert cb.read_c3d_points(shared_file("ezc3d-testFiles/FP_Type3.c3d")).first_frame == 1166


def test_point_labels_continue_in_labels2() -> None:
    params = {"POINT": {"LABELS": [f"M{i}" for i in range(255)], "LABELS2": ["X", "Y", "Z"]}}
    labels = cb.point_labels(params, 257)
    assert labels[254:] == ["M254", "X", "Y"]
    assert cb.point_labels({"POINT": {"LABELS": ["A"]}}, 3) == ["A", "", ""]
    assert cb.point_labels({}, 0) == []


# --------------------------------------------------------------------------- DEC floats


def test_dec_float_conversion_is_exact() -> None:
    # VAX F 1.0 is stored as the bytes 80 40 00 00; zero exponent means 0.
    raw = np.frombuffer(bytes([0x80, 0x40, 0, 0, 0x80, 0xC0, 0, 0, 0, 0, 0x12, 0x34]), "<u4")
    np.testing.assert_array_equal(cb._dec_bits_to_float32(raw), [1.0, -1.0, 0.0])
    rng = np.random.default_rng(0)
    values = (rng.standard_normal(10_000) * 10.0 ** rng.integers(-30, 30, 10_000)).astype(
        np.float32
    )
    ieee = (values * np.float32(4)).view(np.uint32)  # VAX exponent = IEEE exponent + 2
    stored = (ieee << np.uint32(16)) | (ieee >> np.uint32(16))  # swap the 16-bit words
    np.testing.assert_array_equal(cb._dec_bits_to_float32(stored), values)


# --------------------------------------------------------------------------- long files


N_LONG = 72_000  # 10 min at 120 Hz, beyond the 16-bit frame counts of C3D


@pytest.fixture(scope="module")
def long_file(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray]:
    """A 72,000-frame float C3D written by the pure-Python ``c3d`` package."""
    c3d = pytest.importorskip("c3d")
    rng = np.random.default_rng(7)
    xyz = (rng.standard_normal((N_LONG, 3, 3)) * 500).astype(np.float32)
    xyz[1000:1010, 1] = np.nan
    points = np.zeros((N_LONG, 3, 5), dtype=np.float32)
    points[..., :3] = np.nan_to_num(xyz)
    points[..., 3] = np.where(np.isnan(xyz[..., 0]), -1.0, 0.5)  # residual 0.5 mm
    writer = c3d.Writer(point_rate=120.0, point_scale=-0.1)
    writer.set_point_labels(["HEAD", "HAND", "FOOT"])
    writer.add_frames([(points[i], np.zeros((0, 0))) for i in range(N_LONG)])
    path = tmp_path_factory.mktemp("long") / "long.c3d"
    with open(path, "wb") as handle, warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "No analog data found in file."
        writer.write(handle)
    return path, xyz.astype(np.float64)


def _record_name_at(data: bytes, name: bytes) -> int:
    """Byte index of a parameter/group record's name (preceded by its length and id)."""
    index = data.find(name, 512)
    while index >= 0 and abs(struct.unpack("b", data[index - 2 : index - 1])[0]) != len(name):
        index = data.find(name, index + 1)
    assert index > 0, name
    return index


def _patched(src: Path, dst: Path, *edits: tuple[int, bytes]) -> Path:
    data = bytearray(src.read_bytes())
    for at, new in edits:
        data[at : at + len(new)] = new
    dst.write_bytes(bytes(data))
    return dst


def _value_at(data: bytes, name: bytes) -> int:
    """Byte index of the data of a parameter record (name, offset, type, ndims, dims)."""
    index = _record_name_at(data, name) + len(name) + 2
    return index + 2 + data[index + 1]


def test_long_file_every_frame(long_file: tuple[Path, np.ndarray]) -> None:
    path, xyz = long_file
    header = cb.read_c3d_header(path)
    assert header["last_frame"] == 65535  # the 16-bit header is capped
    mine = cb.read_c3d_points(path)
    assert mine.frame_source == "POINT:LONG_FRAMES"
    assert mine.positions.shape == (N_LONG, 3, 3)
    np.testing.assert_array_equal(mine.positions, xyz)
    assert np.isnan(mine.positions[1000:1010, 1]).all()
    assert (mine.labels, mine.rate, mine.units) == (["HEAD", "HAND", "FOOT"], 120.0, "mm")
    residuals = np.where(np.isnan(xyz[..., 0]), -1.0, np.float64(np.float32(0.1)) * 5)
    np.testing.assert_array_equal(mine.residuals, residuals)


def test_long_file_trial_fields_or_size(long_file: tuple[Path, np.ndarray], tmp_path) -> None:
    path, xyz = long_file
    data = path.read_bytes()
    hide_long = (_record_name_at(data, b"LONG_FRAMES"), b"XONG_FRAMES")
    only_trial = _patched(path, tmp_path / "trial.c3d", hide_long)
    mine = cb.read_c3d_points(only_trial)
    assert mine.frame_source == "TRIAL:ACTUAL_START/END_FIELD"
    np.testing.assert_array_equal(mine.positions, xyz)

    hide_trial = (_record_name_at(data, b"TRIAL"), b"XRIAL")
    neither = _patched(path, tmp_path / "neither.c3d", hide_long, hide_trial)
    with pytest.warns(KinelabWarning, match=f"using the data section size: {N_LONG} frames"):
        mine = cb.read_c3d_points(neither)  # zero frames in the block padding dropped
    np.testing.assert_array_equal(mine.positions, xyz)


def test_long_file_disagreeing_counts(long_file: tuple[Path, np.ndarray], tmp_path) -> None:
    path, xyz = long_file
    data = path.read_bytes()
    at = _value_at(data, b"LONG_FRAMES")
    fewer = _patched(path, tmp_path / "fewer.c3d", (at, struct.pack("<f", 71_000.0)))
    with pytest.warns(KinelabWarning, match="TRIAL.* says 72000.*using 71000 frames from POINT"):
        positions, _ = cb.decode_points(fewer)
    np.testing.assert_array_equal(positions, xyz[:71_000])

    # A writer that lets the 16-bit counts wrap (header and POINT:FRAMES): 72000 -> 6464.
    wrap = struct.pack("<H", N_LONG % 65536)
    frames_at = _value_at(data, b"FRAMES")
    wrapped = _patched(path, tmp_path / "wrapped.c3d", (8, wrap), (frames_at, wrap))
    with pytest.warns(KinelabWarning, match="header says 6464.*using 72000 frames"):
        positions, _ = cb.decode_points(wrapped)
    np.testing.assert_array_equal(positions, xyz)


def test_long_file_like_ezc3d(long_file: tuple[Path, np.ndarray]) -> None:
    ezc3d = pytest.importorskip("ezc3d")
    path, _ = long_file
    expected = ezc3d.c3d(str(path))["data"]["points"][:3].transpose(2, 1, 0)
    np.testing.assert_array_equal(cb.decode_points(path)[0], expected)


def test_own_writer_round_trip_long(tmp_path) -> None:
    xyz = np.random.default_rng(3).standard_normal((70_000, 2, 3)).astype(np.float32)
    xyz[5, 0] = np.nan
    path = tmp_path / "own.c3d"
    cb._write_float_c3d(path, xyz, ["A", "B"], rate=120.0)
    params = cb.read_c3d_parameters(path)
    assert params["POINT"]["LONG_FRAMES"] == 70_000.0
    assert list(params["TRIAL"]["ACTUAL_END_FIELD"]) == [70_000 - 65536, 1]
    np.testing.assert_array_equal(cb.decode_points(path)[0], xyz.astype(np.float64))


# --------------------------------------------------------------------------- corrupt files


@pytest.fixture
def small_file(tmp_path) -> tuple[Path, np.ndarray]:
    """A 200-frame x 4-point float C3D (≈ 14 KB) and its coordinates."""
    xyz = np.random.default_rng(1).uniform(-900, 900, (200, 4, 3)).astype(np.float32)
    path = tmp_path / "small.c3d"
    cb._write_float_c3d(path, xyz, ["A", "B", "C", "D"], rate=100.0)
    return path, xyz.astype(np.float64)


def _peak_bytes(func, *args) -> int:
    tracemalloc.start()
    try:
        func(*args)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak


def _fails(path: Path, match: str) -> None:
    """read_c3d_points raises FileReadError naming the file, without a large allocation."""

    def read() -> None:
        with pytest.raises(FileReadError, match=match) as info:
            cb.read_c3d_points(path)
        assert str(path) in str(info.value) and "\n" not in str(info.value)

    assert _peak_bytes(read) < 2_000_000


def test_truncated_copies(small_file, tmp_path) -> None:
    path, _ = small_file
    data = path.read_bytes()
    data_start = (cb.read_c3d_header(path)["data_block"] - 1) * 512
    cases = {
        0: "file is empty",
        300: "truncated inside the 512-byte header",
        514: "truncated before the parameter section",
        600: "truncated inside the parameter section",
        data_start: "truncated inside the data section.*ends after 0 whole frames",
        data_start + 512 * 5: "truncated inside the data section.*after 40 whole frames",
        data_start + 100 * 64 + 30: "truncated inside the data section.*ends inside frame 101",
    }
    for size, match in cases.items():
        cut = tmp_path / f"cut{size}.c3d"
        cut.write_bytes(data[:size])
        _fails(cut, match)
    # Cut between two parameter records: the declared section is incomplete.
    at = _record_name_at(data, b"LABELS") - 2
    cut = tmp_path / "between.c3d"
    cut.write_bytes(data[:at])
    _fails(cut, "truncated inside the parameter section")


def test_cut_on_a_frame_boundary_reads_the_frames_present(small_file, tmp_path) -> None:
    path, xyz = small_file
    data = path.read_bytes()
    data_start = (cb.read_c3d_header(path)["data_block"] - 1) * 512
    cut = tmp_path / "boundary.c3d"
    cut.write_bytes(data[: data_start + 150 * 64])  # 150 whole frames of 4 x 16 bytes
    with pytest.warns(KinelabWarning, match="header declares 200 frames.*only 150 whole frames"):
        positions, _ = cb.decode_points(cut)
    np.testing.assert_array_equal(positions, xyz[:150])


def test_absurd_counts_are_checked_before_allocating(small_file, tmp_path) -> None:
    path, xyz = small_file
    data = path.read_bytes()
    # 65 535 points per frame (header and POINT:USED): 1 MB frames in a 14 KB file.
    points = struct.pack("<H", 65535)
    used_at = _value_at(data, b"USED")
    many_points = _patched(path, tmp_path / "points.c3d", (2, points), (used_at, points))
    _fails(many_points, "truncated inside the data section")
    # 10**9 frames (header capped at 65535, TRIAL:ACTUAL_END_FIELD = 10**9), data cut
    # inside a frame: truncated.
    end_at = _value_at(data, b"ACTUAL_END_FIELD")
    billion = struct.pack("<2H", 10**9 & 0xFFFF, 10**9 >> 16)
    claims = _patched(path, tmp_path / "billion.c3d", (8, b"\xff\xff"), (end_at, billion))
    size = (cb.read_c3d_header(path)["data_block"] - 1) * 512 + 150 * 64 + 20
    claims.write_bytes(claims.read_bytes()[:size])
    _fails(claims, "TRIAL.* says 1000000000 frames")
    # The same claim over data ending at a block boundary (as a cut copy would): truncated.
    complete = _patched(path, tmp_path / "billion2.c3d", (8, b"\xff\xff"), (end_at, billion))
    _fails(complete, "says 1000000000 frames.*ends after 200 whole frames")
    # ... but over data where the writer visibly stopped (file ends off a block boundary):
    # the frames present are read, with a warning.
    stopped = tmp_path / "billion3.c3d"
    stopped.write_bytes(claims.read_bytes()[: size - 20])

    def read() -> None:
        with pytest.warns(KinelabWarning, match="declares 1000000000 frames.*using 150"):
            positions, _ = cb.decode_points(stopped)
        np.testing.assert_array_equal(positions, xyz[:150])

    assert _peak_bytes(read) < 2_000_000


def test_corrupt_parameter_records(small_file, tmp_path) -> None:
    path, _ = small_file
    data = path.read_bytes()
    name_at = _record_name_at(data, b"RATE")
    offset_at = name_at + len(b"RATE")
    past_end = _patched(path, tmp_path / "past.c3d", (offset_at, struct.pack("<H", 65000)))
    _fails(past_end, "corrupt parameter section: record 'RATE'.*past the end of the file")
    bad_type = _patched(path, tmp_path / "type.c3d", (offset_at + 2, b"\x03"))
    _fails(bad_type, "parameter 'RATE' at byte .* has data type 3")
    huge_dims = _patched(path, tmp_path / "dims.c3d", (offset_at + 3, b"\x02\xff\xff"))
    _fails(huge_dims, "truncated inside the parameter section \\(data of 'RATE'")
    many_dims = _patched(path, tmp_path / "ndims.c3d", (offset_at + 3, b"\xf0"))
    _fails(many_dims, "has 240 dimensions")


def test_parameter_records_must_chain(small_file, tmp_path) -> None:
    # One parser for both engines: a record whose offset does not lead to the byte after
    # its description, a group id of 0 or a description of 128-255 characters (a signed
    # byte, which ezc3d 1.7.2 turns into a 4 GB allocation) is corrupt, not skipped.
    path, xyz = small_file
    data = path.read_bytes()
    offset_at = _record_name_at(data, b"RATE") + len(b"RATE")
    (offset,) = struct.unpack_from("<H", data, offset_at)
    longer = _patched(path, tmp_path / "chain.c3d", (offset_at, struct.pack("<H", offset + 7)))
    _fails(longer, "record 'RATE' says the next one is at byte 59., but it ends at byte 58.")
    gid_at = _record_name_at(data, b"UNITS") - 1
    _fails(_patched(path, tmp_path / "gid.c3d", (gid_at, b"\0")), "has group id 0")
    description_at = offset_at + offset - 1  # RATE's description length byte (0)
    long_text = _patched(path, tmp_path / "desc.c3d", (description_at, b"\xc8"))
    _fails(long_text, "record 'RATE' has a description of 200 characters \\(at most 127\\)")
    c3d = cb.open_c3d(path)
    assert c3d.quirks == () and c3d.parameter_end < (c3d.header["data_block"] - 1) * 512
    np.testing.assert_array_equal(cb.decode(path, cb.point_layout(c3d))[0], xyz)


@pytest.mark.shared_data
def test_sgi_last_record_offset_is_a_quirk() -> None:
    # sgi_int.c3d stores the offset of its last record (POINT:LABELS, 319 bytes) in the
    # wrong byte order (16129); the terminator follows the record, so it is read as the
    # last one, and the walk notes it (the ezc3d engine refuses files with quirks).
    c3d = cb.open_c3d(shared_file(SUITE + "Sample02/sgi_int.c3d"))
    assert len(c3d.quirks) == 1 and "'LABELS' is followed by the end" in c3d.quirks[0]
    assert len(c3d.parameters["POINT"]["LABELS"]) == 75
    pc = cb.open_c3d(shared_file(SUITE + "Sample02/pc_int.c3d"))
    assert pc.quirks == () and c3d.parameter_end == pc.parameter_end == 5748


def test_header_and_parameters_disagreeing_on_the_record(small_file, tmp_path) -> None:
    # Header word 2 says 3 points, POINT:USED says 4: the fast decoder does not guess.
    path, xyz = small_file
    three = _patched(path, tmp_path / "three.c3d", (2, struct.pack("<H", 3)))
    _fails(three, "the header stores 3 points per frame but POINT:USED is 4")
    with pytest.raises(cb.UnsupportedLayout):
        cb.point_layout(cb.open_c3d(three))
    # Following the parameters (as ezc3d does) reads the file as written.
    layout = cb.point_layout(cb.open_c3d(three), counts="parameters")
    assert (layout.points, layout.frames, layout.stride) == (4, 200, 64)
    np.testing.assert_array_equal(cb.decode(three, layout)[0], xyz)
    # Analog values per frame (header word 3) against ANALOG:USED (0 here).
    analog = _patched(path, tmp_path / "analog.c3d", (4, struct.pack("<H", 8)))
    _fails(analog, "stores 8 analog values per frame but ANALOG:USED x samples per frame is 0")
    # Integer (POINT:SCALE > 0) against float storage (header scale < 0): refused.
    scale_at = _value_at(path.read_bytes(), b"SCALE")
    scale = _patched(path, tmp_path / "scale.c3d", (scale_at, struct.pack("<f", 0.1)))
    _fails(scale, "disagree on integer or float storage")


def test_not_c3d_files(small_file, tmp_path) -> None:
    path, _ = small_file
    rng = np.random.default_rng(5)
    for i in range(5):
        noise = tmp_path / f"noise{i}.c3d"
        noise.write_bytes(rng.integers(0, 256, 5000, dtype=np.uint8).tobytes())
        _fails(noise, "not a C3D file|corrupt")
    text = tmp_path / "text.c3d"
    text.write_text("Frame,Time,X,Y,Z\n" * 100)
    _fails(text, "not a C3D file: it is text")
    not_key = _patched(path, tmp_path / "key.c3d", (1, b"\x51"))
    _fails(not_key, "not a C3D file: header key byte \\(byte 2\\) is 0x51, not 0x50")
    _fails(tmp_path / "missing.c3d", "cannot read the file")
    bad_processor = _patched(path, tmp_path / "cpu.c3d", (515, b"\x57"))
    _fails(bad_processor, "unknown processor type 87")
    bad_block = _patched(path, tmp_path / "block.c3d", (0, b"\x01"))
    _fails(bad_block, "parameter section is said to start at block 1")


def test_data_start_from_header_then_parameter(small_file, tmp_path) -> None:
    path, xyz = small_file
    data = path.read_bytes()
    # Header word 9 zeroed: POINT:DATA_START is used, with a warning.
    no_header = _patched(path, tmp_path / "nohdr.c3d", (16, b"\0\0"))
    with pytest.warns(KinelabWarning, match=r"header's data block \(0\).*POINT:DATA_START \(3\)"):
        np.testing.assert_array_equal(cb.decode_points(no_header)[0], xyz)
    # POINT:DATA_START wrong: the header wins (as in ezc3d).
    at = _value_at(data, b"DATA_START")
    wrong = _patched(path, tmp_path / "wrongpar.c3d", (at, struct.pack("<H", 40)))
    np.testing.assert_array_equal(cb.decode_points(wrong)[0], xyz)
    both = _patched(path, tmp_path / "both.c3d", (16, b"\0\0"), (at, b"\0\0"))
    _fails(both, "data section is said to start at block 0")
    # A data block inside the parameter section (200 labels of 30 characters: 12 blocks).
    wide = tmp_path / "wide.c3d"
    cb._write_float_c3d(wide, np.ones((3, 200, 3)), [f"{i:030d}" for i in range(200)], rate=50.0)
    assert cb.read_c3d_header(wide)["data_block"] == 15
    inside = _patched(wide, tmp_path / "inside.c3d", (16, struct.pack("<H", 3)))
    _fails(inside, r"data section \(block 3\) starts inside the parameter section")


def test_random_corruption_only_raises_file_read_error(small_file, tmp_path) -> None:
    """300 damaged copies: each one is read or raises FileReadError, nothing else."""
    path, _ = small_file
    data = path.read_bytes()
    rng = np.random.default_rng(11)
    target = tmp_path / "damaged.c3d"
    outcomes = {"read": 0, "error": 0}
    peak = 0
    for i in range(300):
        damaged = bytearray(data)
        if i % 3 == 0:  # a few random bytes in the header or the parameter section
            for at in rng.integers(0, 1536, rng.integers(1, 5)):
                damaged[at] = rng.integers(0, 256)
        elif i % 3 == 1:  # a random run of 8 bytes
            at = int(rng.integers(512, 1536))
            damaged[at : at + 8] = rng.integers(0, 256, 8, dtype=np.uint8).tobytes()
        else:  # truncated anywhere
            damaged = damaged[: int(rng.integers(0, len(damaged)))]
        target.write_bytes(bytes(damaged))
        tracemalloc.start()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", KinelabWarning)
                cb.read_c3d_points(target)
            outcomes["read"] += 1
        except FileReadError:
            outcomes["error"] += 1
        finally:
            peak = max(peak, tracemalloc.get_traced_memory()[1])
            tracemalloc.stop()
    assert outcomes["read"] > 30 and outcomes["error"] > 30
    assert peak < 4_000_000


def test_inputs_are_given_or_read(small_file) -> None:
    path, xyz = small_file
    header = cb.read_c3d_header(path)
    params = cb.read_c3d_parameters(path, header=header)
    frozen = repr(params)
    positions, residuals = cb.decode_points(path, header=header, parameters=params)
    np.testing.assert_array_equal(positions, xyz)
    assert residuals.shape == (200, 4) and (residuals == 0).all()
    assert repr(params) == frozen  # inputs not modified

"""The command line: `kinelab info`, `kinelab formats`, and one-line errors with exit status 2."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import kinelab
from kinelab.cli import main


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "kinelab.cli", *args], capture_output=True, text=True, timeout=120
    )


@pytest.fixture
def gappy_file(tmp_path):
    data = np.ones((200, 2, 3))
    data[50:100, 1, :] = np.nan  # 25 % of marker B missing
    ds = kinelab.make_positions(data, ["A", "B"], rate=100.0, units="mm")
    return kinelab.save(ds, tmp_path / "my trial é.nc")


def test_info_prints_the_facts(gappy_file, capsys):
    assert main(["info", str(gappy_file)]) == 0
    out = capsys.readouterr().out
    assert "rate:      100 Hz" in out
    assert "frames:    200" in out
    assert "duration:  2.000 s" in out
    assert "units:     mm" in out
    assert "markers:   2" in out
    lines = {
        line.split()[0]: line.split()[-1] for line in out.splitlines() if line.startswith("  ")
    }
    assert lines["A"] == "0.0%"
    assert lines["B"] == "25.0%"


def test_formats_lists_readers(capsys):
    assert main(["formats"]) == 0
    out = capsys.readouterr().out
    for name in ("c3d", "qualisys", "vicon_csv", "trc", "bvh", "mocap_toolbox", "netcdf"):
        assert name in out


@pytest.mark.parametrize(
    ("content", "name", "fragment"),
    [
        (None, "missing.c3d", "no such file"),
        (b"", "empty.c3d", "empty"),
        (b"hello, I am text\n" * 50, "text.c3d", "text.c3d"),
        (b"\x00\x01\x02" * 100, "garbage.xyz", "unrecognised file type"),
    ],
)
def test_bad_input_is_one_line_on_stderr_with_status_2(tmp_path, content, name, fragment):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    result = run_cli("info", str(path))
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("kinelab: error: ")
    assert fragment in lines[0]
    assert "Traceback" not in result.stderr
    if content is not None:
        assert path.read_bytes() == content  # input untouched


def test_console_script_is_installed():
    from importlib.metadata import entry_points

    scripts = {ep.name: ep.value for ep in entry_points(group="console_scripts")}
    assert scripts.get("kinelab") == "kinelab.cli:main"

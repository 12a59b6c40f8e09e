"""`kinelab segment`: the outputs it writes, and the inputs it refuses."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from kinelab.cli import main
from tests.conftest import ROOT

SAMPLE = ROOT / "data_samples" / "dancer_30s.c3d"
COLUMNS = [
    "joint", "start", "middle", "end", "peak_speed", "distance", "kept", "dependent_on",
    "start_frame", "end_frame",
]  # fmt: skip


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    if not SAMPLE.exists():
        pytest.skip("bundled sample not generated yet")
    out = tmp_path_factory.mktemp("demo") / "out dir é"
    result = subprocess.run(
        [sys.executable, "-m", "kinelab.cli", "segment", str(SAMPLE), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return out, result


def test_segment_writes_table_and_params(demo_run):
    out, result = demo_run
    assert result.returncode == 0, result.stderr
    table = pd.read_csv(out / "segments.csv", keep_default_na=False)
    assert list(table.columns) == COLUMNS
    assert len(table) > 0 and table["kept"].isin([True, False]).all()
    assert (table["start"] < table["middle"]).all() and (table["middle"] < table["end"]).all()
    removed = table[~table["kept"]]
    assert (removed["dependent_on"] != "").all()
    assert (table.loc[table["kept"], "dependent_on"] == "").all()
    assert set(removed["dependent_on"]) <= set(table["joint"])
    params = json.loads((out / "params.json").read_text())
    for key in ("rule", "cutoff", "max_gap", "rest_speed", "min_distance", "input"):
        assert key in params, key
    assert params["rule"] == "lineage" and params["cutoff"] == 6.0
    assert "bells:" in result.stdout and "segments.csv" in result.stdout
    # the sample's independent movements are right-hand reaches and head nods: the kept bells
    # are mostly on the right hand / wrist, never on the legs
    kept = table[table["kept"]]
    assert kept["joint"].isin(["RHand", "RWrist", "Head"]).mean() > 0.8
    assert not kept["joint"].str.contains("Knee|Ankle|Toe|Hip").any()


def test_segment_options_are_used_and_recorded(tmp_path):
    if not SAMPLE.exists():
        pytest.skip("bundled sample not generated yet")
    out = tmp_path / "chain"
    args = ["segment", str(SAMPLE), "--out", str(out), "--rule", "chain", "--cutoff", "5"]
    args += ["--rest-speed", "0.03", "--min-distance", "0.015", "--rule-param", "max_links=2"]
    assert main(args) == 0
    params = json.loads((out / "params.json").read_text())
    assert params["rule"] == "chain"
    assert params["cutoff"] == 5.0
    assert params["rest_speed"] == 0.03
    assert params["min_distance"] == 0.015
    assert params["rule_params"]["max_links"] == 2


def test_segment_refuses_to_write_into_the_input_folder(tmp_path, capsys):
    if not SAMPLE.exists():
        pytest.skip("bundled sample not generated yet")
    trial = tmp_path / "trial.c3d"
    shutil.copy(SAMPLE, trial)
    before = trial.read_bytes()
    assert main(["segment", str(trial), "--out", str(tmp_path)]) == 2
    assert main(["segment", str(trial), "--out", str(trial)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("kinelab: error: ") for line in err)
    assert "folder holding the input" in err[0]
    assert trial.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.c3d"]


def test_segment_bad_input_and_bad_options(tmp_path, capsys):
    missing = tmp_path / "nope.c3d"
    assert main(["segment", str(missing), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err
    if SAMPLE.exists():
        args = ["segment", str(SAMPLE), "--out", str(tmp_path / "o2"), "--rule", "nosuch"]
        assert main(args) == 2
        assert "nosuch" in capsys.readouterr().err
        args = ["segment", str(SAMPLE), "--out", str(tmp_path / "o3"), "--rule-param", "oops"]
        assert main(args) == 2
        assert "NAME=VALUE" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()

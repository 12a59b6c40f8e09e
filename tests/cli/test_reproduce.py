"""Reproducible runs: --rule package.module:function, the mapping's content, --params."""

from __future__ import annotations

import hashlib
import json
import textwrap

import pytest

import kinelab
from kinelab.cli import main
from tests.joint_centres import markerset_files as mf

RULE = textwrap.dedent(
    """
    import pandas as pd


    def keep_fast(bells, speed, /, *, skeleton=None, threshold=0.3):
        fast = bells["peak_speed"] >= threshold
        return pd.DataFrame({"kept": fast, "dependent_on": ""}, index=bells.index)
    """
)


@pytest.fixture
def recording(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))  # imported modules are cleaned up after
    path = kinelab.save(mf.dancer(seed=9, duration=6.0).positions, tmp_path / "trial.c3d")
    return path


def test_custom_rule_by_import_path_is_recorded_and_repeated(recording, tmp_path):
    (tmp_path / "myrules_k.py").write_text(RULE)
    args = ["segment", str(recording), "--out", "a", "--rule", "myrules_k:keep_fast"]
    assert main([*args, "--rule-param", "threshold=0.4"]) == 0
    params = json.loads((tmp_path / "a" / "params.json").read_text())
    assert params["rule"] == "keep_fast" and params["rule_import"] == "myrules_k:keep_fast"
    source = RULE.split("\n\n\n", 1)[1]
    assert params["rule_source_sha256"] == hashlib.sha256(source.encode()).hexdigest()
    assert params["rule_params"] == {"threshold": 0.4}
    assert main(["segment", "--params", "a/params.json", "--out", "b"]) == 0
    first = (tmp_path / "a" / "segments.csv").read_text()
    assert (tmp_path / "b" / "segments.csv").read_text() == first
    again = json.loads((tmp_path / "b" / "params.json").read_text())
    assert {k: v for k, v in again.items() if k != "input"} == {
        k: v for k, v in params.items() if k != "input"
    }


def test_params_warn_when_the_rule_source_changed(recording, tmp_path, capsys):
    (tmp_path / "myrules_w.py").write_text(RULE)
    assert main(["segment", str(recording), "--out", "a", "--rule", "myrules_w:keep_fast"]) == 0
    params = json.loads((tmp_path / "a" / "params.json").read_text())
    params["rule_source_sha256"] = "0" * 64
    (tmp_path / "edited.json").write_text(json.dumps(params))
    assert main(["segment", "--params", "edited.json", "--out", "b"]) == 0
    assert "has changed since this run" in capsys.readouterr().err


def test_mapping_content_is_recorded_so_the_run_survives_the_file(recording, tmp_path):
    mapping = tmp_path / "arm.json"
    mapping.write_text('{"RElbow": ["RELB"], "RWrist": ["RWRA", "RWRB"], "RHand": ["RFIN"]}')
    assert main(["segment", str(recording), "--out", "a", "--joints", "arm.json"]) == 0
    params = json.loads((tmp_path / "a" / "params.json").read_text())
    assert params["mapping"] == {
        "name": "arm",
        "joints": {"RElbow": ["RELB"], "RWrist": ["RWRA", "RWRB"], "RHand": ["RFIN"]},
        "edges": [],
    }
    mapping.unlink()
    assert main(["segment", "--params", "a/params.json", "--out", "b"]) == 0
    first = (tmp_path / "a" / "segments.csv").read_text()
    assert (tmp_path / "b" / "segments.csv").read_text() == first


def test_bad_rule_path_and_bad_params_are_one_line_errors(recording, tmp_path, capsys):
    assert main(["segment", str(recording), "--out", "a", "--rule", "nosuchmod:f"]) == 2
    assert "cannot import 'nosuchmod'" in capsys.readouterr().err
    (tmp_path / "p.json").write_text("{}")
    assert main(["segment", "--params", "p.json", "--out", "b"]) == 2
    assert "not a params.json" in capsys.readouterr().err
    assert main(["segment", "--out", "c"]) == 2

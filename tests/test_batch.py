"""`kinelab batch` / run_batch on a 2-worker dask cluster, and segment_chunked on dask data."""

from __future__ import annotations

import contextlib
import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest
import xarray as xr

pytest.importorskip("distributed")

import kinelab  # noqa: E402
import kinelab.batch as kb  # noqa: E402
import kinelab.chunked as kc  # noqa: E402
from kinelab import cli, outputs  # noqa: E402
from kinelab.batch import SUMMARY_COLUMNS, find_inputs, process_file, run_batch  # noqa: E402
from kinelab.cli import batch as cli_batch  # noqa: E402
from kinelab.errors import KinelabError, OutputError  # noqa: E402

GOOD = ["a.c3d", "a.nc", "c.nc", "sub/b.c3d"]
BAD = {
    "empty.tsv": "file is empty",
    "text.c3d": "not a C3D file",
    "trunc.c3d": "truncated",
}
OUTPUT_OF = {"a.c3d": "a_c3d", "a.nc": "a_nc", "c.nc": "c", "sub/b.c3d": "sub/b"}


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """A folder of 4 good 6-s dancers (.c3d, .nc, one in a sub-folder) and 3 bad files."""
    root = tmp_path_factory.mktemp("batch") / "in"
    (root / "sub").mkdir(parents=True)
    for seed, name in enumerate(GOOD):
        kinelab.save(kinelab.synthetic_dancer(duration=6, seed=seed).positions, root / name)
    whole = (root / "a.c3d").read_bytes()
    (root / "trunc.c3d").write_bytes(whole[: len(whole) // 3])
    (root / "text.c3d").write_text("frame,x,y,z\n1,2,3,4\n")
    (root / "empty.tsv").write_bytes(b"")
    (root / "notes.txt").write_text("not a recording: left out of a folder batch")
    return root


def _tree(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def _parts(folder):
    return [p for p in folder.rglob("*") if p.name.endswith(".part")]


@pytest.fixture(scope="module")
def first_run(cluster, recordings, tmp_path_factory):
    out = tmp_path_factory.mktemp("batch_out") / "results"
    table = run_batch(recordings, out, scheduler=cluster, progress=False)
    return out, table


def test_summary_rows_and_statuses(first_run):
    out, table = first_run
    assert list(table.columns) == list(SUMMARY_COLUMNS)
    assert list(table["file"]) == sorted(GOOD + list(BAD))  # notes.txt is not a recording
    status = dict(zip(table["file"], table["status"], strict=True))
    assert all(status[f] == "ok" for f in GOOD)
    assert all(status[f] == "error" for f in BAD)
    good = table.set_index("file").loc[GOOD]
    assert np.allclose(good["duration"], 6.0) and (good["joints"] == 20).all()
    assert (good["bells"] >= 8).all() and (good["bells_kept"] >= 2).all()
    assert (good["bells_kept"] < good["bells"]).all() and (good["error"] == "").all()
    for name, problem in BAD.items():
        row = table.set_index("file").loc[name]
        assert problem in row["error"] and name in row["error"]
        assert "\n" not in row["error"] and pd.isna(row["bells"])
    # the file on disk is the table returned
    back = pd.read_csv(out / "summary.csv", keep_default_na=False)
    assert list(back.columns) == list(SUMMARY_COLUMNS)
    assert list(back["status"]) == list(table["status"])
    assert list(back["error"]) == list(table["error"])
    expected = {"summary.csv"} | {f"{OUTPUT_OF[f]}/{n}" for f in GOOD for n in outputs.OUTPUT_FILES}
    files = {p for p in _tree(out) if (out / p).is_file()}
    assert files == expected  # nothing for the bad files, no temporary files
    assert table.attrs["out"] == str(out)


def test_outputs_equal_kinelab_segment_of_the_same_file(first_run, recordings, tmp_path):
    out, _ = first_run
    for name in ("a.c3d", "sub/b.c3d", "a.nc"):
        single = tmp_path / name.replace("/", "_")
        assert cli.main(["segment", str(recordings / name), "--out", str(single)]) == 0
        batch_dir = out / OUTPUT_OF[name]
        assert (batch_dir / "segments.csv").read_bytes() == (single / "segments.csv").read_bytes()
        params = json.loads((batch_dir / "params.json").read_text())
        record = params.pop("batch")
        assert params == json.loads((single / "params.json").read_text())
        stat = (recordings / name).stat()
        assert record["input_size"] == stat.st_size
        assert record["input_mtime_ns"] == stat.st_mtime_ns
        assert len(record["input_sha256"]) == 64 and record["options"]["rule"] == "lineage"
        assert record["options"]["rule_params"] == {"min_overlap": 0.5, "distal_margin": 0.25}
        table = pd.read_csv(batch_dir / "segments.csv", keep_default_na=False)
        assert record["bells"] == len(table) and record["bells_kept"] == table["kept"].sum()


@pytest.fixture
def batch_cli():
    """kinelab.cli.main, which lists the batch command."""
    return cli.main


def test_rerun_skips_then_recomputes_what_changed(cluster, recordings, tmp_path, batch_cli):
    src = tmp_path / "in"
    shutil.copytree(recordings, src)
    out = tmp_path / "out"
    first = run_batch(src, out, scheduler=cluster, progress=False)
    assert (first["status"] == "ok").sum() == 4
    second = run_batch(src, out, scheduler=cluster, progress=False)
    status = dict(zip(second["file"], second["status"], strict=True))
    assert [status[f] for f in GOOD] == ["skipped"] * 4
    assert all(status[f] == "error" for f in BAD)  # failures are tried again
    skipped = second.set_index("file").loc[GOOD]
    assert (skipped["seconds"] == 0).all()
    assert list(skipped["bells"]) == list(first.set_index("file").loc[GOOD, "bells"])
    # the command line's defaults are the API's: nothing to redo
    args = ["batch", str(src), "--out", str(out), "--scheduler", cluster, "--no-progress"]
    assert batch_cli([*args, "--rule-param", "min_overlap=0.5"]) == 2  # (the bad files)
    again = pd.read_csv(out / "summary.csv", keep_default_na=False).set_index("file")
    assert list(again.loc[GOOD, "status"]) == ["skipped"] * 4

    c_table = (out / "c" / "segments.csv").read_bytes()
    # touch one input; leave a half-written table and a temporary file in another output
    st = (src / "a.nc").stat()
    os.utime(src / "a.nc", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    (out / "c" / "params.json").unlink()
    (out / "c" / "segments.csv").write_text("joint,start\nRHand,0.")
    (out / "c" / ".segments.csv.x1y2.part").write_text("joint,st")
    third = run_batch(src, out, scheduler=cluster, progress=False)
    status = dict(zip(third["file"], third["status"], strict=True))
    assert [status[f] for f in GOOD] == ["skipped", "ok", "ok", "skipped"]
    assert not _parts(out)
    assert (out / "c" / "segments.csv").read_bytes() == c_table  # recomputed whole

    # another option: everything is recomputed, and recorded
    fourth = run_batch(src, out, scheduler=cluster, progress=False, cutoff=5.0)
    assert list(fourth.set_index("file").loc[GOOD, "status"]) == ["ok"] * 4
    assert json.loads((out / "a_c3d" / "params.json").read_text())["cutoff"] == 5.0
    fifth = run_batch(src, out, scheduler=cluster, progress=False, cutoff=5.0)
    assert list(fifth.set_index("file").loc[GOOD, "status"]) == ["skipped"] * 4


def test_cli_batch_exit_status_and_messages(cluster, recordings, tmp_path, batch_cli, capsys):
    out = tmp_path / "cli out"
    args = ["batch", str(recordings), "--out", str(out), "--scheduler", cluster, "--no-progress"]
    assert batch_cli(args) == cli_batch.EXIT_FAILED == 2
    captured = capsys.readouterr()
    assert "7 file(s): 4 ok, 0 skipped (up to date), 3 failed" in captured.out
    assert "summary.csv" in captured.out
    err = captured.err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("kinelab: error: ") for line in err)
    assert all(any(name in line for line in err) for name in BAD)
    # only good files: exit 0 (a glob with its fixed part as the root of the names)
    good = ["batch", str(recordings / "a.*"), "--out", str(tmp_path / "g"), "--no-progress"]
    assert batch_cli([*good, "--scheduler", cluster, "--rule", "chain"]) == 0
    assert sorted(p.name for p in (tmp_path / "g").iterdir()) == ["a_c3d", "a_nc", "summary.csv"]
    assert json.loads((tmp_path / "g" / "a_c3d" / "params.json").read_text())["rule"] == "chain"
    capsys.readouterr()
    # usage errors: one line, exit 2, nothing started or written
    assert batch_cli([*good[:4], "--workers", "0"]) == 2
    assert batch_cli([*good[:4], "--rule", "nosuch"]) == 2
    assert batch_cli(["batch", str(tmp_path / "nothing-*.c3d"), "--out", str(tmp_path / "n")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "--workers" in err[0] and "nosuch" in err[1]
    assert "no recordings found" in err[2] and not (tmp_path / "n").exists()


def test_output_folder_overlapping_the_inputs_is_refused(recordings, tmp_path):
    before = _tree(recordings)
    for out in (recordings, recordings / "results", recordings / "sub", recordings.parent):
        with pytest.raises(OutputError, match="--out"):
            run_batch(recordings, out, progress=False)
    with pytest.raises(OutputError, match="inside the input folder"):
        run_batch(recordings / "sub" / "b.c3d", recordings / "sub" / "x", progress=False)
    assert _tree(recordings) == before  # nothing written, no cluster needed to refuse


def exploding_rule(bells, speed, /, *, skeleton=None):
    """A pruning rule with a bug that only shows on one file."""
    if speed.attrs.get("source") == "b.c3d":
        raise RuntimeError("boom")
    return pd.DataFrame({"kept": True, "dependent_on": ""}, index=bells.index)


def test_a_task_that_raises_leaves_no_partial_output(cluster, recordings, tmp_path):
    out = tmp_path / "out"
    table = run_batch(
        [recordings / "a.c3d", recordings / "sub"],
        out,
        scheduler=cluster,
        progress=False,
        rule=exploding_rule,
    )
    row = table.set_index("file")
    assert list(table["file"]) == ["a.c3d", "sub/b.c3d"]
    assert row.loc["a.c3d", "status"] == "ok"
    assert row.loc["a.c3d", "bells_kept"] == row.loc["a.c3d", "bells"]  # the rule kept all
    assert row.loc["sub/b.c3d", "status"] == "error"
    assert "internal error: RuntimeError: boom" in row.loc["sub/b.c3d", "error"]
    assert not (out / "sub" / "b").exists() and not _parts(out)


def test_interrupted_writes_leave_no_half_files(recordings, tmp_path, monkeypatch):
    path = recordings / "a.c3d"
    original = pd.DataFrame.to_csv

    def half_then_fail(self, target, *args, **kwargs):
        text = original(self, None, *args, **kwargs)
        with open(target, "w") as fh:
            fh.write(text[: len(text) // 2])
        raise OSError(28, "No space left on device")

    folder = tmp_path / "a"
    with monkeypatch.context() as m:
        m.setattr(pd.DataFrame, "to_csv", half_then_fail)
        row = process_file(path, folder, {})
    assert row["status"] == "error" and "cannot write outputs" in row["error"]
    assert "No space left" in row["error"] and not folder.exists()

    # the last write (params.json with its batch record) fails: the table goes too
    assert process_file(path, folder, {})["status"] == "ok"
    real_atomic = kb.atomic_path

    @contextlib.contextmanager
    def failing_atomic(target):
        with real_atomic(target) as tmp:
            yield tmp
            raise KeyError("killed")  # after half the content, inside the atomic block

    with monkeypatch.context() as m:
        m.setattr(kb, "atomic_path", failing_atomic)
        row = process_file(path, folder, {})
    assert row["status"] == "error" and "internal error: KeyError" in row["error"]
    assert not folder.exists()


def test_find_inputs_names_and_errors(tmp_path):
    for name in ("x/t.c3d", "x/t.C3D.tsv", "x/.hidden.c3d", "x/.git/y.c3d", "x/u.trc"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x")
    items = find_inputs(tmp_path / "x")
    assert [(i.file, i.name) for i in items] == [
        ("t.C3D.tsv", "t.C3D"),
        ("t.c3d", "t"),
        ("u.trc", "u"),
    ]
    (tmp_path / "x" / "t.trc").write_text("x")
    names = [i.name for i in find_inputs(str(tmp_path / "x" / "t.*"))]
    assert names == ["t.C3D", "t_c3d", "t_trc"]
    assert all(i.path.is_absolute() for i in items)
    # hidden only below the folder given
    assert [i.file for i in find_inputs(tmp_path / "x" / ".git")] == ["y.c3d"]
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("x")
    with pytest.raises(KinelabError, match="no recordings found"):
        find_inputs(tmp_path / "empty")
    with pytest.raises(KinelabError, match="no such file"):
        find_inputs(tmp_path / "missing")


# ---------------------------------------------------------------------------- dask-backed


@pytest.fixture(scope="module")
def dancer():
    return kinelab.synthetic_dancer(duration=12, seed=5, gaps=8).positions


@pytest.mark.parametrize(
    ("chunks", "scheduler"), [({"marker": 5}, None), ({"marker": 7, "time": 400}, "sync")]
)
def test_segment_chunked_equals_in_memory(dancer, chunks, scheduler, monkeypatch):
    loaded = []
    spy = kc._group_speed

    def recording(sub, *args):
        loaded.append(sub.sizes["marker"])
        return spy(sub, *args)

    monkeypatch.setattr(kc, "_group_speed", recording)
    lazy = dancer.chunk(chunks)
    seg = kinelab.segment_chunked(lazy, scheduler=scheduler)
    ref = kinelab.segment(dancer)
    assert len(ref.bells) > 20 and ref.bells["kept"].sum() > 5
    pd.testing.assert_frame_equal(seg.bells, ref.bells)
    pd.testing.assert_frame_equal(seg.extrema, ref.extrema)
    xr.testing.assert_identical(seg.speed, ref.speed)
    assert seg.params == ref.params and seg.skeleton == ref.skeleton
    assert hasattr(seg.joints["position"].data, "dask")  # still lazy
    xr.testing.assert_identical(seg.joints.compute(), ref.joints)
    # no task ever held all 39 markers: the 20 PiG joints in 5 groups of 4, <= 12 markers each
    assert len(loaded) == 5 and max(loaded) <= 12 and sum(loaded) < 2 * 39
    assert hasattr(lazy["position"].data, "dask")  # the input is left as it was


def test_segment_chunked_joints_input_and_warnings(dancer):
    joints = kinelab.joint_centres(dancer).chunk({"marker": 3})
    seg = kinelab.segment_chunked(joints, rule="chain", joints_per_chunk=6, max_links=2)
    ref = kinelab.segment(joints.compute(), rule="chain", max_links=2)
    pd.testing.assert_frame_equal(seg.bells, ref.bells)
    assert seg.params == ref.params
    partial = dancer.drop_sel(marker=["RFIN"]).chunk({"marker": 4})
    with pytest.warns(kinelab.KinelabWarning, match="skipped 1 joint.*RHand") as record:
        seg = kinelab.segment_chunked(partial)
    assert len(record) == 1 and "RHand" not in seg.joint_names  # warned once, not per task
    with pytest.raises(KinelabError, match="unknown pruning rule"):
        kinelab.segment_chunked(partial, rule="nosuch")
    with pytest.raises(KinelabError, match="joints_per_chunk"):
        kinelab.segment_chunked(partial, joints_per_chunk=0)

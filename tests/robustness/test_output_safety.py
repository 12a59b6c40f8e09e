"""Promise 3: inputs are only read; outputs appear complete or not at all.

``kinelab segment`` (and ``kinelab batch``, once registered) is killed part-way on a long
synthetic recording: at several delays, and deterministically inside an atomic write (a
small wrapper holds ``os.fsync``, called by ``kinelab._atomic.atomic_path`` just before the
rename, and tells the test when it is there). Afterwards every output is absent, the old
complete one, or a new complete one; no temporary ``*.part`` file is left; a re-run
completes. ``--out`` at the input file or its folder is refused with the input untouched;
a read-only output folder gives one clear line (run as an unprivileged user when the tests
run as root, for whom permission bits mean nothing).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

import kinelab
from kinelab.pipeline import CSV_COLUMNS

ROOT = Path(__file__).resolve().parents[2]
MARK = "KINELAB-TEST: inside an atomic write"

# Holds the N-th os.fsync (atomic_path calls it right before renaming) until killed.
HOLDER = textwrap.dedent(
    f"""
    import os, sys, time
    _fsync, _count = os.fsync, [0]
    def _hold(fd):
        _count[0] += 1
        if _count[0] == int(os.environ.get("KINELAB_TEST_HOLD", "1")):
            sys.stderr.write({MARK!r} + "\\n")
            sys.stderr.flush()
            time.sleep(120)
        _fsync(fd)
    os.fsync = _hold
    from kinelab.cli import main
    sys.exit(main(sys.argv[1:]))
    """
)


def _env(**extra) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).strip(os.pathsep)
    env.update(extra)
    return env


def _kinelab(*args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "kinelab.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        **kw,
    )


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def long_recording(tmp_path_factory) -> Path:
    """A 10-minute synthetic dancer (39 markers, 100 Hz) saved as netCDF (~56 MB)."""
    rec = kinelab.synthetic_dancer(duration=600.0, rate=100.0, seed=11, gaps=20)
    return kinelab.save(rec.positions, tmp_path_factory.mktemp("long input") / "dancer 10 min.nc")


@pytest.fixture(scope="module")
def old_output(tmp_path_factory) -> Path:
    """A complete output of an earlier run (on another, short recording)."""
    rec = kinelab.synthetic_dancer(duration=20.0, rate=100.0, seed=2)
    src = kinelab.save(rec.positions, tmp_path_factory.mktemp("short") / "short.nc")
    out = tmp_path_factory.mktemp("old output") / "out"
    proc = _kinelab("segment", src, "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def _fresh_out(old_output: Path, where: Path) -> Path:
    out = where / "out"
    shutil.copytree(old_output, out)
    return out


def _parts(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.name.endswith(".part"))


def _check_outputs(out: Path, old: Path) -> dict[str, str]:
    """Each output is the old file or a complete new one; say which."""
    state = {}
    for name in ("segments.csv", "params.json"):
        path, before = out / name, old / name
        if not path.exists():
            state[name] = "absent"
            continue
        if path.read_bytes() == before.read_bytes():
            state[name] = "old"
            continue
        if name == "segments.csv":
            table = pd.read_csv(path, keep_default_na=False)
            assert tuple(table.columns) == CSV_COLUMNS, f"incomplete {path}"
            assert len(table) > 100 and (table["end"].astype(float) > 0).all()
            assert path.read_bytes().endswith(b"\n")
        else:
            params = json.loads(path.read_text())
            assert params["input"].endswith("dancer 10 min.nc") and "rule" in params
        state[name] = "new"
    return state


def _hold_and_signal(args, sig, hold: int = 1, timeout: float = 120.0):
    """Run the CLI with the N-th atomic write held; send ``sig`` there; return (proc, stderr)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLDER, *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(KINELAB_TEST_HOLD=str(hold)),
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout
    lines = []
    try:
        while time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            lines.append(line)
            if MARK in line:
                proc.send_signal(sig)
                break
        else:
            pytest.fail("the run never reached an atomic write")
        _, rest = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert any(MARK in line for line in lines), "".join(lines)
    return proc, "".join(lines) + rest


# ------------------------------------------------------------------------- killing a run


def test_sigterm_at_random_moments_leaves_complete_outputs(long_recording, old_output, tmp_path):
    delays = [0.4, 1.6, 2.8]

    def kill_after(k_delay):
        k, delay = k_delay
        out = _fresh_out(old_output, tmp_path / f"run{k}")
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "kinelab.cli",
                "segment",
                str(long_recording),
                "--out",
                str(out),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=_env(),
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=120)
        return out

    with ThreadPoolExecutor(max_workers=len(delays)) as pool:
        outs = list(pool.map(kill_after, enumerate(delays)))
    states = [_check_outputs(out, old_output) for out in outs]
    assert all(s["segments.csv"] in ("old", "new") for s in states), states
    # a params.json left in place always belongs to the segments.csv beside it
    assert all(s["params.json"] in ("absent", s["segments.csv"]) for s in states), states
    # Re-running after the kill completes and replaces both files.
    proc = _kinelab("segment", long_recording, "--out", outs[-1])
    assert proc.returncode == 0, proc.stderr
    assert _check_outputs(outs[-1], old_output) == {"segments.csv": "new", "params.json": "new"}


HELD_RUNS = {
    "term-in-segments.csv": (signal.SIGTERM, 1),
    "term-in-params.json": (signal.SIGTERM, 2),
    "int-in-segments.csv": (signal.SIGINT, 1),
}


@pytest.fixture(scope="module")
def held_runs(long_recording, old_output, tmp_path_factory):
    """Each run of HELD_RUNS, signalled inside an atomic write (run two at a time)."""

    def run(item):
        label, (sig, hold) = item
        out = _fresh_out(old_output, tmp_path_factory.mktemp(label))
        proc, stderr = _hold_and_signal(["segment", long_recording, "--out", out], sig, hold)
        return label, (proc, stderr, out, _parts(out), _check_outputs(out, old_output))

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(run, HELD_RUNS.items()))


@pytest.mark.parametrize("label", ["term-in-segments.csv", "term-in-params.json"])
def test_sigterm_inside_an_atomic_write_keeps_the_old_file(
    held_runs, long_recording, old_output, label
):
    proc, stderr, out, _, state = held_runs[label]
    assert proc.returncode != 0, stderr
    # params.json is removed before segments.csv is replaced and written last, so a
    # params.json that exists always describes the segments.csv beside it.
    if label == "term-in-segments.csv":
        assert state == {"segments.csv": "old", "params.json": "absent"}
    else:
        assert state == {"segments.csv": "new", "params.json": "absent"}
    rerun = _kinelab("segment", long_recording, "--out", out)
    assert rerun.returncode == 0, rerun.stderr
    assert _check_outputs(out, old_output) == {"segments.csv": "new", "params.json": "new"}


def test_sigterm_inside_an_atomic_write_leaves_no_part_file(held_runs):
    _, _, _, parts, _ = held_runs["term-in-segments.csv"]
    assert parts == []


def test_ctrl_c_inside_an_atomic_write_cleans_up(held_runs):
    proc, stderr, _, parts, state = held_runs["int-in-segments.csv"]
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert parts == []
    assert state == {"segments.csv": "old", "params.json": "absent"}


# ------------------------------------------------------------------------- kinelab batch


def _batch_available() -> bool:
    proc = _kinelab("batch", "--help")
    return proc.returncode == 0


@pytest.fixture(scope="module")
def batch_inputs(tmp_path_factory):
    if not _batch_available():
        pytest.skip("`kinelab batch` is not registered in kinelab/cli.py yet")
    folder = tmp_path_factory.mktemp("batch inputs")
    for k in range(2):
        rec = kinelab.synthetic_dancer(duration=120.0, rate=100.0, seed=20 + k)
        kinelab.save(rec.positions, folder / f"dancer {k}.nc")
    return folder


def _check_batch_outputs(out: Path) -> None:
    for seg in out.rglob("segments.csv"):
        table = pd.read_csv(seg, keep_default_na=False)
        assert tuple(table.columns) == CSV_COLUMNS, seg
    for params in out.rglob("params.json"):
        json.loads(params.read_text())
    summary = out / "summary.csv"
    if summary.exists():
        table = pd.read_csv(summary, keep_default_na=False)
        assert {"file", "status"} <= set(table.columns)


def test_batch_killed_part_way_leaves_complete_outputs(batch_inputs, tmp_path):
    for k, delay in enumerate([3.0]):
        out = tmp_path / f"out{k}"
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "kinelab.cli",
                "batch",
                str(batch_inputs),
                "--out",
                str(out),
                "--workers",
                "1",
                "--no-progress",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=_env(),
            start_new_session=True,
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=60)
        finally:
            with_pg = proc.pid
            try:
                os.killpg(with_pg, signal.SIGKILL)  # dask workers of the killed run
            except ProcessLookupError:
                pass
        if out.exists():
            _check_batch_outputs(out)
        done = _kinelab("batch", batch_inputs, "--out", out, "--workers", "1", "--no-progress")
        assert done.returncode == 0, done.stderr
        _check_batch_outputs(out)
        assert len(list(out.rglob("segments.csv"))) == 2
        assert _parts(out) == []


def test_batch_refuses_output_inside_the_inputs(batch_inputs):
    before = {p.name: sha(p) for p in batch_inputs.iterdir() if p.is_file()}
    proc = _kinelab("batch", batch_inputs, "--out", batch_inputs / "out", "--no-progress")
    assert proc.returncode == 2
    assert proc.stderr.startswith("kinelab: error: ")
    assert {p.name: sha(p) for p in batch_inputs.iterdir() if p.is_file()} == before


# ------------------------------------------------------------------------- refusals


@pytest.fixture
def small_input(tmp_path) -> Path:
    rec = kinelab.synthetic_dancer(duration=6.0, rate=100.0, seed=5)
    return (
        kinelab.save(rec.positions, tmp_path / "inputs" / "trial 1.c3d")
        if ((tmp_path / "inputs").mkdir() or True)
        else None
    )


def _refusal_cases(path: Path):
    folder = path.parent
    link = folder.parent / "link to inputs"
    link.symlink_to(folder, target_is_directory=True)
    return {
        "the input file": [path],
        "its folder": [folder],
        "its folder, relative": ["."],
        "a symlink to its folder": [link],
    }


def test_out_at_the_input_or_its_folder_is_refused(small_input):
    folder = small_input.parent
    digest = sha(small_input)
    names = sorted(p.name for p in folder.iterdir())
    cases = _refusal_cases(small_input)

    def run(item):
        label, (out,) = item
        return label, _kinelab("segment", small_input, "--out", out, cwd=folder)

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(run, cases.items()))
    for label, proc in results:
        lines = proc.stderr.splitlines()
        assert proc.returncode == 2, (label, proc.stderr)
        assert len(lines) == 1 and lines[0].startswith("kinelab: error: "), (label, lines)
        assert "--out" in lines[0], lines[0]
    assert sha(small_input) == digest
    assert sorted(p.name for p in folder.iterdir()) == names


def test_save_never_writes_a_partial_file(tmp_path, monkeypatch):
    """kinelab.save: a writer failing half-way leaves the old file and no temporary file."""
    from kinelab.io import writers

    rec = kinelab.synthetic_dancer(duration=3.0, rate=100.0, seed=1)
    target = kinelab.save(rec.positions, tmp_path / "kept.nc")
    before = sha(target)

    def broken(ds, tmp):
        Path(tmp).write_bytes(b"half a file")
        raise OSError("disk full")

    monkeypatch.setitem(writers._WRITERS, ".nc", broken)
    with pytest.raises(OSError, match="disk full"):
        kinelab.save(rec.positions, target)
    assert sha(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.nc"]


# ------------------------------------------------------------------------- read-only folder


def _lock(folder: Path) -> None:
    """Make a folder read-only, also for root (immutable attribute, which root obeys)."""
    os.chmod(folder, 0o555)
    if os.geteuid() == 0:
        proc = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, text=True)
        if proc.returncode != 0:
            pytest.skip(f"cannot make a read-only folder as root: chattr: {proc.stderr.strip()}")


def _unlock(folder: Path) -> None:
    if os.geteuid() == 0:
        subprocess.run(["chattr", "-i", str(folder)], capture_output=True)
    os.chmod(folder, 0o755)


@pytest.fixture
def readonly_setup(tmp_path):
    """An input and a read-only output folder."""
    rec = kinelab.synthetic_dancer(duration=6.0, rate=100.0, seed=6)
    src = kinelab.save(rec.positions, tmp_path / "trial.nc")
    out = tmp_path / "locked"
    out.mkdir()
    _lock(out)
    try:
        probe = subprocess.run(["touch", str(out / "probe")], capture_output=True)
        if probe.returncode == 0:
            (out / "probe").unlink()
            pytest.skip("this file system ignores read-only folders")
        yield src, out
    finally:
        _unlock(out)


def _run(args, cwd):
    return subprocess.run(
        [sys.executable, *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        cwd=str(cwd),
    )


def test_read_only_output_folder_is_a_clear_error(readonly_setup):
    src, out = readonly_setup
    proc = _run(["-m", "kinelab.cli", "segment", str(src), "--out", str(out)], src.parent)
    lines = proc.stderr.splitlines()
    assert lines and all(line.startswith("kinelab: ") for line in lines), proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(out.iterdir()) == []
    assert proc.returncode == 2 and lines[-1].startswith("kinelab: error: "), proc.stderr


def test_save_to_a_read_only_folder_is_an_output_error(readonly_setup):
    src, out = readonly_setup
    code = (
        "import kinelab, sys\n"
        "ds = kinelab.load(sys.argv[1])\n"
        "try:\n"
        "    kinelab.save(ds, sys.argv[2])\n"
        "except kinelab.OutputError as exc:\n"
        "    print('OutputError', exc)\n"
    )
    proc = _run(["-c", code, str(src), str(out / "copy.nc")], src.parent)
    assert proc.returncode == 0 and proc.stdout.startswith("OutputError"), proc.stderr[-500:]
    assert list(out.iterdir()) == []

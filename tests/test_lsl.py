"""kinelab.lsl: stream layout, dropped samples, the loopback configuration, live streams.

The network rule of this project: traffic to 127.0.0.1 only, and no socket bound to any
other address (0.0.0.0 included). liblsl keeps discovery on loopback with the shipped
lsl_loopback.cfg, but binds every outlet's TCP data server and UDP time server to 0.0.0.0
whatever its configuration (its tcp_server.cpp / stream_outlet_impl.cpp have no setting for
the bind address; measured with pylsl 1.18.6). So the live tests below run both processes
with ``tools/loopback_bind.c`` preloaded (compiled here into a temporary folder), which turns
a bind to 0.0.0.0 into a bind to 127.0.0.1, and check every socket of both processes while
they run. Without a C compiler or pylsl they are skipped, with the reason.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from kinelab import KinelabError
from kinelab.lsl import LOOPBACK_CONFIG, channel_markers, frames_from_samples

ROOT = Path(__file__).resolve().parents[1]
SHIM_SOURCE = ROOT / "tools" / "loopback_bind.c"


@pytest.fixture(scope="module")
def loopback_env(tmp_path_factory):
    """The environment of a live LSL process: loopback config + the bind shim preloaded."""
    pytest.importorskip("pylsl")
    pytest.importorskip("psutil")
    if not sys.platform.startswith("linux"):
        pytest.skip("the bind shim (LD_PRELOAD) is Linux-only")
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler to build tools/loopback_bind.c (apt: gcc libc6-dev)")
    lib = tmp_path_factory.mktemp("shim") / "loopback_bind.so"
    built = subprocess.run(
        [cc, "-shared", "-fPIC", "-O2", "-o", str(lib), str(SHIM_SOURCE), "-ldl"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert built.returncode == 0, built.stderr
    return dict(os.environ, LSLAPICFG=str(LOOPBACK_CONFIG), LD_PRELOAD=str(lib))


def _foreign_sockets(procs) -> list:
    """Sockets of ``procs`` bound to, or talking to, anything but 127.0.0.1."""
    import psutil

    bad = []
    for proc in procs:
        try:
            conns = psutil.Process(proc.pid).net_connections(kind="inet")
        except (psutil.NoSuchProcess, psutil.ZombieProcess):
            continue
        for c in conns:
            for addr in (c.laddr, c.raddr):
                if addr and addr.ip != "127.0.0.1":
                    bad.append((proc.pid, c))
    return bad


def test_channel_labels_give_markers():
    labels = ["RHand_X", "RHand_Y", "RHand_Z", "L Elbow.x", "L Elbow.y", "L Elbow.z"]
    assert channel_markers(labels) == ["RHand", "L Elbow"]
    assert channel_markers(["a x", "a y", "a z"]) == ["a"]
    with pytest.raises(KinelabError, match="3 channels per marker"):
        channel_markers(["a_X", "a_Y"])
    with pytest.raises(KinelabError, match="not the x, y, z of one marker"):
        channel_markers(["a_X", "b_Y", "a_Z"])
    with pytest.raises(KinelabError, match="not the x, y, z"):
        channel_markers(["a_X", "a_Z", "a_Y"])
    with pytest.raises(KinelabError, match="twice"):
        channel_markers(["a_X", "a_Y", "a_Z"] * 2)


def test_dropped_samples_become_nan_frames():
    rate = 100.0
    x = np.arange(5 * 6, dtype=float).reshape(5, 6)
    ts = np.array([1.00, 1.01, 1.02, 1.06, 1.07])
    frames, dropped = frames_from_samples(x, ts, rate=rate, previous=0.99)
    assert dropped == 3 and frames.shape == (8, 2, 3)
    assert np.isnan(frames[3:6]).all() and not np.isnan(frames[[0, 1, 2, 6, 7]]).any()
    np.testing.assert_array_equal(frames[6], x[3].reshape(2, 3))
    frames, dropped = frames_from_samples(x, ts, rate=rate, previous=0.95)  # lost before
    assert dropped == 3 + 4 and np.isnan(frames[:4]).all()
    frames, dropped = frames_from_samples(x[:0], ts[:0], rate=rate, previous=None)
    assert frames.shape == (0, 2, 3) and dropped == 0
    with pytest.raises(KinelabError):
        frames_from_samples(np.zeros((3, 4)), [0, 1, 2], rate=rate, previous=None)


def test_the_shipped_config_keeps_discovery_on_loopback():
    text = LOOPBACK_CONFIG.read_text()
    for line in (
        "IPv6 = disable",
        "ResolveScope = machine",
        "ListenAddress = 127.0.0.1",
        "MachineAddresses = {127.0.0.1}",
        "AddressesOverride = {127.0.0.1}",
        "KnownPeers = {127.0.0.1}",
        "TTLOverride = 0",
    ):
        assert line in text, line


def test_pylsl_is_imported_with_the_loopback_config_and_opens_no_socket():
    pytest.importorskip("pylsl")
    psutil = pytest.importorskip("psutil")
    code = (
        "import os, psutil, kinelab.lsl as k\n"
        "assert 'pylsl' not in __import__('sys').modules\n"
        "k.import_pylsl()\n"
        "print(os.environ['LSLAPICFG'])\n"
        "print(len(psutil.Process().net_connections(kind='inet')))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "LSLAPICFG"}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env
    )
    assert result.returncode == 0, result.stderr
    cfg, sockets = result.stdout.split()
    assert cfg == str(LOOPBACK_CONFIG) and sockets == "0"
    assert psutil  # imported for the subprocess's check


@pytest.mark.parametrize(
    "call, message",
    [
        ("'mocap', timeout=-1", "timeout must be a finite number > 0 s, got -1"),
        ("'mocap', duration=float('nan')", "duration must be a finite number > 0 s, got nan"),
        ("'', timeout=1", "the stream name must be a non-empty string, got ''"),
        ("'mocap', settings={'rate': 100}", "unknown setting(s) of kinelab.OnlineSegmenter: rate"),
    ],
)
def test_segment_stream_checks_its_arguments_before_pylsl_or_a_socket(call, message):
    """Bad arguments fail at once with one line, without importing pylsl or looking for streams."""
    code = (
        "import sys, kinelab.lsl as k\n"
        "try:\n"
        f"    k.segment_stream({call})\n"
        "except k.KinelabError as exc:\n"
        "    print(exc)\n"
        "print('pylsl' in sys.modules)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    error, imported = result.stdout.strip().splitlines()
    assert error.startswith(message) and imported == "False"


@pytest.mark.parametrize(
    "call, message",
    [
        ("'mocap', timeout=0", "timeout must be a finite number > 0 s, got 0"),
        ("' ', timeout=1", "the stream name must be a non-empty string, got ' '"),
        (
            "'mocap', settings={'units': 'm'}",
            "unknown setting(s) of kinelab.OnlineSegmenter: units",
        ),
    ],
)
def test_live_stream_checks_its_arguments_before_pylsl_or_a_socket(call, message):
    """kinelab.lsl.LiveStream: bad arguments fail at once, without pylsl or a stream lookup."""
    code = (
        "import sys, kinelab.lsl as k\n"
        "try:\n"
        f"    k.LiveStream({call})\n"
        "except k.KinelabError as exc:\n"
        "    print(exc)\n"
        "print('pylsl' in sys.modules)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    error, imported = result.stdout.strip().splitlines()
    assert error.startswith(message) and imported == "False"


def test_the_bind_shim_moves_wildcard_binds_to_loopback(loopback_env):
    """A plain socket bound to 0.0.0.0 under the shim ends up on 127.0.0.1."""
    code = (
        "import socket\n"
        "s = socket.socket(); s.bind(('0.0.0.0', 0)); s.listen()\n"
        "u = socket.socket(type=socket.SOCK_DGRAM); u.bind(('', 0))\n"
        "print(s.getsockname()[0], u.getsockname()[0])\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=loopback_env
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["127.0.0.1", "127.0.0.1"]


def _reach_recording(tmp_path):
    from kinelab import save
    from kinelab.synthetic.reaches import Reach, reach_positions

    reaches = [Reach(0.5, 0.6, (0.25, 0.0, 0.0)), Reach(1.6, 0.6, (-0.25, 0.0, 0.0))]
    ds = reach_positions(reaches, rate=100.0, duration=2.5)
    rec = tmp_path / "reach.nc"
    save(ds, rec)
    return rec


def _lines(stream, into: list) -> threading.Thread:
    """Collect a pipe's lines in a background thread (it ends with the pipe)."""

    def read() -> None:
        for line in stream:
            into.append(line)

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    return thread


def _wait(condition, procs, bad: list, *, seconds: float) -> bool:
    """Poll ``condition`` every 0.2 s for at most ``seconds``, checking sockets meanwhile."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        bad += _foreign_sockets(procs)
        if condition():
            return True
        time.sleep(0.2)
    return False


def test_replay_and_stream_on_loopback_only(tmp_path, loopback_env):
    """Both ends live for a bounded time, every socket on 127.0.0.1; a publisher that dies
    and comes back is survived (its lost samples reported) and segmented again."""
    rec = _reach_recording(tmp_path)
    cli = [sys.executable, "-m", "kinelab.cli"]
    publish = [*cli, "replay", str(rec), "--lsl", "kl-test", "--loop"]
    pub = subprocess.Popen(publish, env=loopback_env, stderr=subprocess.DEVNULL)
    sub = subprocess.Popen(
        [*cli, "stream", "--lsl", "kl-test", "--duration", "90", "--timeout", "30"],
        env=loopback_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    procs = [pub, sub]
    out: list[str] = []
    err: list[str] = []
    readers = [_lines(sub.stdout, out), _lines(sub.stderr, err)]

    def peaks() -> int:
        return sum('"type": "peak"' in line for line in out)

    bad: list = []
    try:
        assert _wait(lambda: peaks() >= 2, procs, bad, seconds=60), "".join(err)
        pub.kill()  # the publisher dies ...
        pub.wait(timeout=10)
        before = peaks()
        time.sleep(1.0)
        pub = subprocess.Popen(publish, env=loopback_env, stderr=subprocess.DEVNULL)
        procs.append(pub)  # ... and comes back
        assert _wait(lambda: peaks() >= before + 2, procs, bad, seconds=60), "".join(err)
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
        for reader in readers:
            reader.join(timeout=10)
    assert not bad, bad
    events = [json.loads(line) for line in out if line.strip()]
    assert {"start", "peak", "end"} <= {e["type"] for e in events}
    assert all(e["emitted_at"] >= e["time"] for e in events)
    assert sub.returncode is not None and peaks() >= before + 2
    # the second or more the dead publisher did not send is reported, as a gap or a restart
    gaps = [int(n) for line in err for n in re.findall(r"(\d+) samples dropped", line)]
    assert max(gaps, default=0) >= 100 or any("restarted" in line for line in err), err


def _readme_live_loop() -> list[str]:
    """The README's live loop: the bash block after "The live loop on", comments dropped."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text[text.index("The live loop on") :].split("```bash\n", 1)[1].split("```", 1)[0]
    return [line.split("  #", 1)[0].strip() for line in block.splitlines() if line.strip()]


def test_the_readme_live_loop_runs_as_written(tmp_path, loopback_env):
    """The README's three shells, run as written (in a folder holding the sample and the
    package; only the stream's name made unique to this run): the events arrive in the file
    while the stream runs, ``tail -f`` shows them, every socket stays on 127.0.0.1, and both
    ends stop by themselves (the replay after its 30 s, the stream 5 s after the data)."""
    export, replay, stream, watch = _readme_live_loop()
    assert export.startswith("export LSLAPICFG=$PWD/kinelab/lsl_loopback.cfg")
    assert replay.startswith("kinelab replay") and stream.startswith("kinelab stream")
    assert watch == "tail -f events.jsonl" and "> events.jsonl" in stream
    name = f"dancer-{os.getpid()}"  # another run of this test on the machine: not this one
    replay, stream = (re.sub(r"--lsl dancer\b", f"--lsl {name}", c) for c in (replay, stream))
    for folder in ("data_samples", "kinelab"):
        (tmp_path / folder).symlink_to(ROOT / folder)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "kinelab").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m kinelab.cli "$@"\n')
    (bin_dir / "kinelab").chmod(0o755)
    env = dict(loopback_env, PATH=f"{bin_dir}{os.pathsep}{loopback_env['PATH']}")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))

    def shell(command: str, **kw) -> subprocess.Popen:
        return subprocess.Popen(
            ["bash", "-c", f"{export}; exec {command}"], cwd=tmp_path, env=env, **kw
        )

    events = tmp_path / "events.jsonl"
    procs = [shell(replay, stderr=subprocess.DEVNULL)]
    procs.append(shell(stream, stderr=subprocess.PIPE, text=True))
    bad: list = []
    seen: list[str] = []
    reader = None
    try:
        assert _wait(events.exists, procs, bad, seconds=20)
        tail = shell(watch, stdout=subprocess.PIPE, text=True)
        reader = _lines(tail.stdout, seen)
        procs.append(tail)
        # live: events in the file while the stream still runs
        assert _wait(lambda: '"peak"' in events.read_text(), procs, bad, seconds=40)
        assert procs[1].poll() is None
        assert _wait(lambda: procs[1].poll() is not None, procs[:2], bad, seconds=50)
        assert procs[0].wait(timeout=10) == 0 and procs[1].returncode == 0
        time.sleep(1.5)  # tail -f polls the file once a second
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    if reader is not None:
        reader.join(timeout=10)
    assert not bad, bad
    lines = events.read_text().splitlines()
    assert seen and [s.rstrip("\n") for s in seen] == lines
    got = [json.loads(line) for line in lines]
    assert {"start", "peak", "end"} <= {e["type"] for e in got}
    assert all(e["emitted_at"] >= e["time"] for e in got)
    assert "no data for 5 s; stopping" in procs[1].stderr.read()


class _FakeChannel:
    """The part of pylsl's XML element API ``kinelab.lsl`` reads (a channel list)."""

    def __init__(self, labels, k=0):
        self.labels, self.k = labels, k

    def child(self, name):
        return self

    def child_value(self, name):
        return self.labels[self.k] if name == "label" else "m"

    def empty(self):
        return self.k >= len(self.labels)

    def next_sibling(self):
        return _FakeChannel(self.labels, self.k + 1)


class _FakePylsl:
    """A stand-in for pylsl that opens no socket: one stream of ``frames`` (rate Hz, m),
    delivered a second at a time, restarting (its time stamps jumping back) halfway."""

    IRREGULAR_RATE = 0.0

    def __init__(self, markers, frames, rate):
        labels = [f"{m}_{a}" for m in markers for a in "XYZ"]
        half = len(frames) // 2
        stamps = np.r_[np.arange(half), np.arange(len(frames) - half)] / rate + 100.0
        chunks = [(frames[k : k + int(rate)], stamps[k : k + int(rate)])
                  for k in range(0, half, int(rate))]  # fmt: skip
        chunks += [(frames[k : k + int(rate)], stamps[k : k + int(rate)])
                   for k in range(half, len(frames), int(rate))]  # fmt: skip
        outer = self

        class Info:
            def name(self):
                return "fake"

            def nominal_srate(self):
                return rate

            def channel_count(self):
                return len(labels)

            def desc(self):
                return _FakeChannel(labels)

        class Inlet:
            def __init__(self, *args, **kwargs):
                pass

            def info(self, timeout=None):
                return Info()

            def pull_chunk(self, timeout=0.0, max_samples=1):
                if not chunks:
                    return [], []
                x, t = chunks.pop(0)
                return x.reshape(len(x), -1).tolist(), t.tolist()

        class Outlet:
            def __init__(self, info):
                outer.published = []

            def push_sample(self, sample):
                outer.published.append(sample[0])

        self.StreamInlet, self.StreamOutlet = Inlet, Outlet
        self.StreamInfo = lambda *args: None
        self.resolve_byprop = lambda *args: [Info()]


def test_segment_stream_keeps_and_saves_landing_sites_across_a_restart(tmp_path, monkeypatch):
    """``kinelab stream --lsl NAME --sites FILE``: read at the start, carried over when the
    stream restarts, saved at the end (a fake pylsl: no socket is opened)."""
    import io

    import kinelab.lsl as lsl
    from benchmarks.online_eval import target_reaches
    from kinelab.online import read_landing, stream_dataset

    ds, _ = target_reaches(3)
    x = ds["position"].values
    fake = _FakePylsl([str(m) for m in ds["marker"].values], x, float(ds.attrs["rate"]))
    monkeypatch.setattr(lsl, "import_pylsl", lambda: fake)
    sites = tmp_path / "sites.json"
    out = io.StringIO()
    settings = {"landing": "sites", "model": "markers"}
    code = lsl.segment_stream("fake", settings=settings, timeout=0.3, out=out, sites=sites)
    assert code == 0
    events = [json.loads(line) for line in out.getvalue().splitlines()]
    assert len(fake.published) == len(events) > 0
    saved = read_landing(sites)["sites"]["RHand"]
    # what the stream learnt before and after its restart: the two halves pushed as two
    # streams, the second starting from the first's sites
    half = len(x) // 2
    first, _ = stream_dataset(ds.isel(time=slice(0, half)), chunk=100, **settings)
    second, _ = stream_dataset(
        ds.isel(time=slice(half, None)), chunk=100, sites=first.sites, **settings
    )
    assert len(saved) == len(second.sites["RHand"]) > len(first.sites["RHand"])
    assert np.allclose(saved, second.sites["RHand"])
    # the next stream reads them
    fake2 = _FakePylsl([str(m) for m in ds["marker"].values], x, float(ds.attrs["rate"]))
    monkeypatch.setattr(lsl, "import_pylsl", lambda: fake2)
    out2 = io.StringIO()
    lsl.segment_stream("fake", settings=settings, timeout=0.3, out=out2, sites=sites)
    peaks = [json.loads(e) for e in out2.getvalue().splitlines()]
    peaks = [e for e in peaks if e["type"] == "peak" and e["joint"] == "RHand"]
    assert peaks[0]["landing"] == "site"


_WATCHER = """
import base64, json, sys
import numpy as np
from kinelab.lsl import LiveStream

view = LiveStream(sys.argv[1], timeout=60, settings={"model": "markers"})
log = []
view.live.viewer.observe(
    lambda change: log.append((change["new"]["time"], change["new"]["predictions"])), names="live"
)
events = view.pull(60, idle=3)
state = view.live.viewer.live
print(json.dumps({
    "markers": view.markers, "units": view.units, "rate": view.rate,
    "joints": view.live.viewer.payload["joints"], "state": state, "log": log,
    "frames": base64.b64encode(view.live.viewer.frames).decode(), "events": events,
    "updates": view.live.updates, "pushed": view.live.segmenter.time,
    "matrix": view.live._scene.matrix.tolist(), "dropped": view.dropped,
    "restarts": view.restarts,
}))
"""


def test_a_replayed_file_is_drawn_live_in_the_widget(tmp_path, loopback_env):
    """``kinelab.lsl.LiveStream`` on a stream ``kinelab replay`` publishes (both on loopback,
    every socket checked): the widget's traits end with the file's last frame and the crosses
    drawn after each peak event and removed at its end."""
    import base64

    pytest.importorskip("anywidget")
    from kinelab import save
    from kinelab.synthetic.reaches import Reach, reach_positions

    # rest first: the watcher may connect a little after the first samples were sent
    reaches = [Reach(3.5, 0.6, (0.25, 0.0, 0.0)), Reach(4.8, 0.6, (-0.2, 0.1, 0.0))]
    ds = reach_positions(reaches, joints=["RHand"], rate=100.0, duration=6.0, noise=0.0005)
    rec = tmp_path / "reach.nc"
    save(ds, rec)
    name = f"kl-live-{os.getpid()}"
    watcher = subprocess.Popen(
        [sys.executable, "-c", _WATCHER, name],
        env=loopback_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    out: list[str] = []
    err: list[str] = []
    readers = [_lines(watcher.stdout, out), _lines(watcher.stderr, err)]
    cli = [sys.executable, "-m", "kinelab.cli"]
    pub = subprocess.Popen(
        [*cli, "replay", str(rec), "--lsl", name], env=loopback_env, stderr=subprocess.DEVNULL
    )
    procs = [watcher, pub]
    bad: list = []
    try:
        ended = _wait(lambda: watcher.poll() is not None, procs, bad, seconds=90)
        assert ended, "".join(err)
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
        for reader in readers:
            reader.join(timeout=10)
    assert not bad, bad
    assert watcher.returncode == 0, "".join(err)
    got = json.loads("".join(out))
    assert got["markers"] == ["RHand"] and got["units"] == "m" and got["rate"] == 100.0
    assert got["joints"] == ["RHand"]
    state = got["state"]
    drawn = np.frombuffer(base64.b64decode(got["frames"]), "<f4").reshape(state["frames"], 1, 3)
    matrix = np.asarray(got["matrix"])
    # the frames drawn are the file's last frames pulled, in order (float32, display frame):
    # the publisher may exit before its last chunk leaves, and the watcher may connect after
    # the first samples, so the file's frame is found by its values (the noise makes each
    # frame unique)
    assert state["frames"] == 31 and np.isfinite(drawn).all()  # the trail: 0.3 s at 100 Hz
    shown = ds["position"].values[:, 0] @ matrix.T
    last = int(np.argmin(np.abs(shown - drawn[-1, 0]).max(axis=1)))
    assert np.abs(drawn[:, 0] - shown[last - 30 : last + 1]).max() < 1e-6
    assert last >= len(shown) - 20  # within 0.2 s of the file's end
    assert state["predictions"]["joint"] == [] and state["bells"]["joint"] == []
    # the crosses: from each peak event's emission until its end event, and only then
    events = got["events"]
    peaks = [e for e in events if e["type"] == "peak"]
    ends = [e for e in events if e["type"] == "end"]
    assert len(peaks) == 2 and len(ends) == 2
    # the replay stamps its chunks with their frames' times: no sample looks dropped
    assert got["dropped"] == 0 and got["restarts"] == 0
    for peak, end in zip(peaks, ends, strict=True):
        during = [p for t, p in got["log"] if peak["emitted_at"] <= t < end["emitted_at"]]
        assert during and all(p["predicted_end"] == [round(peak["predicted_end"], 4)]
                              for p in during)  # fmt: skip
        where = matrix @ np.asarray(peak["predicted_position"])
        assert np.abs(np.asarray(during[0]["position"][0]) - where).max() < 1e-3
    crossed = [(t, len(p["joint"])) for t, p in got["log"]]
    shown = lambda t: any(  # noqa: E731
        p["emitted_at"] <= t < e["emitted_at"] for p, e in zip(peaks, ends, strict=True)
    )
    assert all(n == int(shown(t)) for t, n in crossed)
    # at most 20 updates per second of stream, one per push
    assert got["updates"] <= 20 * got["pushed"] + 2

"""kinelab.lsl: stream layout, dropped samples, the loopback configuration.

The network rule of this project: traffic to 127.0.0.1 only, and no socket bound to any
other address (0.0.0.0 included). liblsl binds every outlet's TCP data server and UDP time
server to 0.0.0.0 whatever its configuration (its tcp_server.cpp / stream_outlet_impl.cpp
have no setting for the bind address; measured with pylsl 1.18.6: ``0.0.0.0:16572`` TCP
LISTEN and UDP, with the shipped lsl_loopback.cfg). So the live tests below, which would
run an outlet and an inlet and check every socket, do not run liblsl here: they are
skipped unless KINELAB_LSL_LIVE=1 is set on a machine where that is allowed.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from kinelab import KinelabError
from kinelab.lsl import LOOPBACK_CONFIG, channel_markers, frames_from_samples

LIVE_REASON = (
    "liblsl binds its TCP data server and UDP time server to 0.0.0.0 whatever lsl_api.cfg "
    "says; the network rule allows sockets on 127.0.0.1 only, so liblsl is not run here "
    "(set KINELAB_LSL_LIVE=1 where binding 0.0.0.0 is allowed)"
)
LIVE = os.environ.get("KINELAB_LSL_LIVE") == "1"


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


@pytest.mark.skipif(not LIVE, reason=LIVE_REASON)
def test_replay_and_stream_on_loopback_only(tmp_path):  # pragma: no cover - not run here
    """Both ends for a bounded time; every socket of both processes on 127.0.0.1."""
    import psutil

    from kinelab import save
    from kinelab.synthetic.reaches import Reach, reach_positions

    ds = reach_positions([Reach(0.5, 0.6, (0.2, 0.0, 0.0))], rate=100.0, duration=2.0)
    rec = tmp_path / "reach.nc"
    save(ds, rec)
    env = dict(os.environ, LSLAPICFG=str(LOOPBACK_CONFIG))
    cli = [sys.executable, "-m", "kinelab.cli"]
    pub = subprocess.Popen([*cli, "replay", str(rec), "--lsl", "kl-test"], env=env)
    sub = subprocess.Popen(
        [*cli, "stream", "--lsl", "kl-test", "--duration", "6", "--timeout", "3"],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        bad = []
        for _ in range(20):  # bounded: 20 looks, 0.2 s apart
            for proc in (pub, sub):
                try:
                    conns = psutil.Process(proc.pid).net_connections(kind="inet")
                except psutil.NoSuchProcess:
                    continue
                for c in conns:
                    for addr in (c.laddr, c.raddr):
                        if addr and addr.ip != "127.0.0.1":
                            bad.append((proc.pid, c))
            if sub.poll() is not None:
                break
            import time

            time.sleep(0.2)
        out, _ = sub.communicate(timeout=30)
    finally:
        for proc in (pub, sub):
            if proc.poll() is None:
                proc.kill()
    assert not bad, bad
    assert '"type": "peak"' in out

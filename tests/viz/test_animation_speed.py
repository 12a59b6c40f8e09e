"""GIF/MP4 playback speed (slow motion) on a real recording."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import kinelab
from kinelab.cli import main
from kinelab.viz.animation import AttentionAnimator
from tests.conftest import shared_file

VICON = "ezc3d-testFiles/Vicon.c3d"


def _gif(path):
    from PIL import Image

    with Image.open(path) as im:
        return im.n_frames, im.info["duration"]


def test_gif_slow_motion_has_more_frames_at_the_same_frame_rate(tmp_path, capsys):
    source = str(shared_file(VICON))
    common = ["--fps", "5", "--dpi", "30", "--start", "1", "--stop", "2", "--no-progress"]
    assert main(["animate", source, "--out", str(tmp_path / "real.gif"), *common]) == 0
    assert main(["animate", source, "--out", str(tmp_path / "slow.gif"), *common,
                 "--speed", "0.25"]) == 0  # fmt: skip
    assert _gif(tmp_path / "real.gif") == (6, 200)  # 1 s at 5 frames/s, 200 ms each
    assert _gif(tmp_path / "slow.gif") == (21, 200)  # the same second over 4 s of video
    assert "\r" not in capsys.readouterr().err


def test_animator_times_and_text_follow_the_speed():
    with pytest.warns(kinelab.KinelabWarning):
        result = kinelab.segment(kinelab.load(shared_file(VICON)))
    slow = AttentionAnimator(result, fps=10, speed=0.5, start=1.0, stop=3.0, timeline=False)
    np.testing.assert_allclose(slow.times, 1.0 + np.arange(41) * 0.05)
    assert slow.frame_at(2.0) == 20 and slow.frame_at(99.0) == 40
    slow.update(20)
    assert slow.artists["time_text"].get_text() == "t = 2.00 s  ×0.5"
    fast = AttentionAnimator(result, fps=10, speed=2.0, start=1.0, stop=3.0, timeline=False)
    assert fast.n_frames == 11 and fast.frame_at(2.0) == 5
    with pytest.raises(kinelab.KinelabError, match="speed must be a positive"):
        AttentionAnimator(result, speed=0.0)


def test_html_refuses_a_speed(tmp_path):
    with pytest.warns(kinelab.KinelabWarning):
        result = kinelab.segment(kinelab.load(shared_file(VICON)))
    with pytest.raises(kinelab.KinelabError, match="speed applies to .gif/.mp4"):
        kinelab.export_animation(result, tmp_path / "a.html", speed=0.5)
    assert not (tmp_path / "a.html").exists()


@pytest.mark.skipif(shutil.which("ffprobe") is None, reason="ffmpeg/ffprobe not installed")
def test_mp4_slow_motion_lasts_longer(tmp_path):
    source = str(shared_file(VICON))
    out = tmp_path / "slow.mp4"
    args = ["--fps", "10", "--dpi", "30", "--start", "1", "--stop", "2", "--speed", "0.5"]
    assert main(["animate", source, "--out", str(out), *args, "--no-progress"]) == 0
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
         "-show_entries", "stream=nb_read_frames,r_frame_rate", "-of", "csv=p=0", str(out)],
        capture_output=True, text=True, check=True, timeout=60,
    )  # fmt: skip
    rate, frames = probe.stdout.strip().split(",")
    assert rate == "10/1" and int(frames) == 21  # 1 s of recording over 2 s of video

"""`kinelab animate` and `kinelab segment --figures`: the pictures a user gets from the shell."""

from __future__ import annotations

import re

import pytest
from PIL import Image

import kinelab
from kinelab.cli import main


@pytest.fixture(scope="module")
def short_recording(tmp_path_factory):
    rec = kinelab.synthetic_dancer(duration=4.0, seed=1)
    return kinelab.save(rec.positions, tmp_path_factory.mktemp("rec") / "short dancer.nc")


def test_segment_with_figures_writes_pngs_and_html(short_recording, tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["segment", str(short_recording), "--out", str(out), "--figures"]) == 0
    names = sorted(p.name for p in out.iterdir())
    expected = ["animation.html", "params.json", "segments.csv", "speed_bells.png", "timeline.png"]
    assert names == expected
    for png in ("speed_bells.png", "timeline.png"):
        with Image.open(out / png) as image:
            assert image.format == "PNG" and image.width > 300 and image.height > 150
    html = (out / "animation.html").read_text()
    assert "<script" in html and not re.search(r"<(script|link|img)[^>]+(src|href)=\"http", html)
    assert "animation.html" in capsys.readouterr().out


@pytest.mark.parametrize("suffix", [".html", ".gif"])
def test_animate_writes_the_requested_format(short_recording, tmp_path, suffix, capsys):
    out = tmp_path / f"anim{suffix}"
    args = ["animate", str(short_recording), "--out", str(out), "--no-progress"]
    if suffix == ".gif":
        args += ["--fps", "5"]
    else:
        args += ["--view", "30,20"]
    assert main(args) == 0
    assert out.stat().st_size > 10_000
    if suffix == ".gif":
        with Image.open(out) as gif:
            assert gif.n_frames == 20  # 4 s at 5 frames per second
    else:
        text = out.read_text(encoding="utf-8")
        assert '<script type="module">' in text and '"custom":[30.0,20.0]' in text
    assert str(out) in capsys.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no temporary file left


def test_animate_refuses_unknown_suffix_and_its_own_input(short_recording, tmp_path, capsys):
    assert main(["animate", str(short_recording), "--out", str(tmp_path / "a.avi")]) == 2
    assert main(["animate", str(short_recording), "--out", str(short_recording)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "a.avi" in err[0] and "input file" in err[1]
    assert kinelab.load(short_recording).sizes["time"] == 400


def test_animate_html_draws_the_props_left_out_of_the_joints(tmp_path, capsys):
    import json

    from tests.joint_centres import markerset_files as mf

    path = kinelab.save(
        mf.with_props(mf.dancer(seed=7, duration=3.0).positions), tmp_path / "p.c3d"
    )
    out = tmp_path / "props.html"
    assert main(["animate", str(path), "--out", str(out), "--no-progress"]) == 0
    assert "Stick1" in capsys.readouterr().err  # left out of the joints, said so
    text = out.read_text(encoding="utf-8")
    data = json.loads(text.split('id="kinelab-viewer-data">', 1)[1].split("</script>", 1)[0])
    props = [j for j, prop in enumerate(data["prop"]) if prop]
    assert {data["joints"][j] for j in props} == {"Stick1", "Stick2", "Sync"}
    assert not set(props) & set(data["bells"]["joint"])  # drawn, never an attention point


def test_animate_html_with_predictions(tmp_path, capsys):
    import json

    from kinelab.synthetic.reaches import Reach, reach_positions

    reaches = [
        Reach(0.5, 0.8, (0.3, 0.0, 0.0), ("RHand",)),
        Reach(2.0, 0.6, (0, 0.2, 0), ("RHand",)),
    ]
    ds = reach_positions(reaches, joints=["RHand", "Head"], noise=5e-4)
    path = kinelab.save(ds, tmp_path / "reaches.nc")
    out = tmp_path / "reaches.html"
    assert main(["animate", str(path), "--out", str(out), "--predictions", "--no-progress"]) == 0
    text = out.read_text(encoding="utf-8")
    data = json.loads(text.split('id="kinelab-viewer-data">', 1)[1].split("</script>", 1)[0])
    pred = data["predictions"]
    assert [data["joints"][j] for j in pred["joint"]] == ["RHand", "RHand"]
    for k, reach in enumerate(reaches):
        assert abs(pred["predicted_end"][k] - (reach.t0 + reach.duration)) < 0.04
    plain = tmp_path / "plain.html"
    assert main(["animate", str(path), "--out", str(plain), "--no-progress"]) == 0
    text = plain.read_text(encoding="utf-8")
    data = json.loads(text.split('id="kinelab-viewer-data">', 1)[1].split("</script>", 1)[0])
    assert "predictions" not in data
    capsys.readouterr()
    gif = tmp_path / "reaches.gif"
    assert main(["animate", str(path), "--out", str(gif), "--predictions"]) == 2
    assert "--predictions applies to the .html viewer only" in capsys.readouterr().err
    assert not gif.exists()

"""kinelab.settings: every default of the method in one place, read by every unit."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from kinelab.cli.main import build_parser
from kinelab.decompose import decompose
from kinelab.extrema import PAPER as EXTREMA_PAPER
from kinelab.extrema import find_extrema
from kinelab.joint_centres.props import find_props
from kinelab.online import OnlineSegmenter, online_defaults, stream_dataset
from kinelab.pipeline import segment, segment_chunked
from kinelab.pruning import prune, rule_parameters
from kinelab.settings import DEFAULTS, PAPER, Settings
from kinelab.speed import speed
from kinelab.viz.animation import AttentionAnimator
from kinelab.viz.export import busiest_joints

#: (function, {parameter: Settings field}) of the public functions that read a default.
READERS = [
    (speed, {"cutoff": "cutoff", "order": "order", "max_gap": "max_gap"}),
    (
        find_extrema,
        {
            "rest_speed": "rest_speed",
            "min_distance": "min_distance",
            "edges": "edges",
            "placement": "placement",
            "merge": "merge",
            "min_prominence": "min_prominence",
            "min_pause": "min_pause",
        },
    ),
    (
        segment,
        {
            "model": "model",
            "rule": "rule",
            "cutoff": "cutoff",
            "max_gap": "max_gap",
            "edges": "edges",
            "extrema": "extrema",
            "level": "level",
        },
    ),
    (
        segment_chunked,
        {
            "model": "model",
            "rule": "rule",
            "cutoff": "cutoff",
            "max_gap": "max_gap",
            "edges": "edges",
            "joints_per_chunk": "joints_per_chunk",
        },
    ),
    (prune, {"rule": "prune_rule"}),
    (find_props, {"static_range": "prop_static_range", "rigid_std": "prop_rigid_std"}),
    (AttentionAnimator, {"speed": "playback_speed"}),
    (busiest_joints, {"n": "speed_bells_joints"}),
    (decompose, {"cutoff": "cutoff", "order": "order", "max_gap": "max_gap"}),
    (OnlineSegmenter, {"calibration": "online_calibration", "placement": "placement"}),
]


@pytest.mark.parametrize("func, fields", READERS, ids=[f.__name__ for f, _ in READERS])
def test_signature_defaults_are_the_settings(func, fields):
    params = inspect.signature(func).parameters
    for name, field in fields.items():
        assert params[name].default == getattr(DEFAULTS, field), (func.__name__, name)


def test_the_defaults_are_the_accuracy_protocols_and_paper_is_the_published_method():
    assert (DEFAULTS.rest_speed, DEFAULTS.min_distance) == ("auto", "auto")
    assert (DEFAULTS.placement, DEFAULTS.merge, DEFAULTS.rule) == (
        "onset",
        "prominence",
        "lineage",
    )
    assert EXTREMA_PAPER == {
        "rest_speed": 0.05,
        "min_distance": 0.02,
        "placement": "crossing",
        "merge": "osaki",
        "min_pause": 0.0,
    }
    assert list(EXTREMA_PAPER) == list(PAPER.extrema_settings())
    # decompose and the online segmenter need numbers: the paper's
    params = inspect.signature(decompose).parameters
    assert (params["rest_speed"].default, params["min_distance"].default) == (0.05, 0.02)
    assert online_defaults() == {
        "cutoff": 6.0,
        "max_gap": 0.1,
        "rest_speed": 0.05,
        "min_distance": 0.02,
        "min_overlap": rule_parameters("paper")["min_overlap"],
    }
    assert inspect.signature(OnlineSegmenter).parameters["rule"].default == PAPER.rule


def test_the_command_line_reads_the_settings():
    args = build_parser().parse_args(["segment", "x.c3d", "--out", "o"])
    assert (args.joints, args.rule, args.cutoff, args.max_gap) == (
        DEFAULTS.model,
        DEFAULTS.rule,
        DEFAULTS.cutoff,
        DEFAULTS.max_gap,
    )


def test_replay_pushes_the_settings_chunk_and_live_streams_small_ones():
    args = build_parser().parse_args(["stream", "x.c3d", "--replay", "--out", "e.jsonl"])
    assert args.chunk is None  # stream_dataset then pushes DEFAULTS.replay_chunk seconds
    assert inspect.signature(stream_dataset).parameters["chunk"].default is None
    assert DEFAULTS.replay_chunk == 1.0


def test_settings_are_frozen_and_replaceable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        DEFAULTS.cutoff = 4.0  # type: ignore[misc]
    assert dataclasses.replace(DEFAULTS, cutoff=4.0) == Settings(cutoff=4.0)
    assert set(DEFAULTS.as_dict()) == {f.name for f in dataclasses.fields(Settings)}

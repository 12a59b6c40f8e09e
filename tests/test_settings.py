"""kinelab.settings: every default of the method in one place, read by every unit."""

from __future__ import annotations

import ast
import dataclasses
import inspect

import pytest

from kinelab.cli.main import build_parser
from kinelab.decompose import decompose
from kinelab.evaluation import (
    coverage,
    evaluate_dancer,
    evaluate_family,
    evaluate_labelled,
    labelled_boundaries,
    movement_boundaries,
    movement_bounds,
)
from kinelab.extrema import PAPER as EXTREMA_PAPER
from kinelab.extrema import find_extrema
from kinelab.joint_centres import joint_centres, joint_centres_unchecked
from kinelab.joint_centres.functional import infer_body
from kinelab.joint_centres.plan import joint_plan
from kinelab.joint_centres.props import find_props
from kinelab.lsl import publish_recording, segment_stream
from kinelab.online import OnlineSegmenter, online_defaults, stream_dataset
from kinelab.pipeline import segment, segment_chunked
from kinelab.pruning import chain_rule, prune, rule_parameters
from kinelab.settings import DEFAULTS, PAPER, Settings
from kinelab.speed import speed
from kinelab.viz.animation import AttentionAnimator, animate
from kinelab.viz.export import DEFAULTS as EXPORT_DEFAULTS
from kinelab.viz.export import busiest_joints
from kinelab.viz.figures import plot_pose
from kinelab.viz.webgl import viewer_payload
from kinelab.viz.widgets import AttentionPlayer
from tests.conftest import ROOT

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
    (
        AttentionAnimator,
        {"speed": "playback_speed", "fps": "animation_fps", "view": "view", "trail": "trail"},
    ),
    (animate, {"fps": "animation_fps", "view": "view", "trail": "trail"}),
    (plot_pose, {"view": "view"}),
    (viewer_payload, {"view": "view", "trail": "trail", "predictions": "viewer_predictions"}),
    (AttentionPlayer, {"view": "view", "trail": "trail", "predictions": "viewer_predictions"}),
    (busiest_joints, {"n": "speed_bells_joints"}),
    (
        decompose,
        {
            "cutoff": "cutoff",
            "order": "order",
            "max_gap": "max_gap",
            "fit_cutoff": "fit_cutoff",
            "fit_rate": "fit_rate",
            "durations": "fit_durations",
            "max_bells": "fit_max_bells",
            "max_extra": "fit_max_extra",
            "n_starts": "fit_starts",
            "penalty": "fit_penalty",
            "floor": "fit_floor",
            "min_amplitude": "fit_min_amplitude",
            "refits": "fit_refits",
            "tau": "fit_tau",
        },
    ),
    (
        OnlineSegmenter,
        {
            "model": "model",
            "calibration": "online_calibration",
            "placement": "online_placement",
            "history": "online_history",
        },
    ),
    (joint_centres, {"model": "model"}),
    (joint_centres_unchecked, {"model": "model"}),
    (joint_plan, {"model": "model"}),
    (
        infer_body,
        {
            "rigid_tolerance": "body_rigid_tolerance",
            "max_residual": "body_max_residual",
            "min_motion": "body_min_motion",
            "max_reach": "body_max_reach",
            "regularisation": "body_regularisation",
            "axis_prior": "body_axis_prior",
        },
    ),
    (chain_rule, {"max_links": "max_links"}),
    (movement_bounds, {"joint": "eval_joint"}),
    (movement_boundaries, {"joint": "eval_joint"}),
    (labelled_boundaries, {"level": "eval_labelled_level"}),
    (coverage, {"joints": "eval_hand", "truth_joint": "eval_joint"}),
    (evaluate_dancer, {"tolerances": "eval_tolerances", "hand": "eval_hand"}),
    (evaluate_family, {"tolerances": "eval_tolerances", "hand": "eval_hand"}),
    (evaluate_labelled, {"tolerances": "eval_labelled_tolerances"}),
    (segment_stream, {"timeout": "stream_timeout"}),
    (publish_recording, {"speed": "publish_speed"}),
]


@pytest.mark.parametrize("func, fields", READERS, ids=[f.__name__ for f, _ in READERS])
def test_signature_defaults_are_the_settings(func, fields):
    params = inspect.signature(func).parameters
    for name, field in fields.items():
        assert params[name].default == getattr(DEFAULTS, field), (func.__name__, name)


def test_the_defaults_are_the_accuracy_protocols_and_paper_is_the_published_method():
    assert (DEFAULTS.rest_speed, DEFAULTS.min_distance) == ("auto", "auto")
    assert (DEFAULTS.placement, DEFAULTS.merge, DEFAULTS.rule) == (
        "settle",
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


def test_the_stream_replay_and_animate_commands_read_the_settings():
    parser = build_parser()
    args = parser.parse_args(["stream", "--lsl", "mocap"])
    assert (args.timeout, args.placement, args.rule, args.joints) == (
        DEFAULTS.stream_timeout,
        DEFAULTS.online_placement,
        PAPER.rule,
        DEFAULTS.model,
    )
    assert parser.parse_args(["replay", "x.c3d", "--lsl", "mocap"]).speed == DEFAULTS.publish_speed
    args = parser.parse_args(["animate", "x.c3d", "--out", "a.gif"])
    assert (args.view, args.joints, args.cutoff) == (DEFAULTS.view, DEFAULTS.model, DEFAULTS.cutoff)
    assert args.predictions is DEFAULTS.viewer_predictions
    assert args.fps is None  # export_animation then takes the format's, from the settings
    assert EXPORT_DEFAULTS == {
        "html": {},
        "gif": {"fps": DEFAULTS.gif_fps, "dpi": DEFAULTS.gif_dpi},
        "mp4": {"fps": DEFAULTS.mp4_fps, "dpi": DEFAULTS.mp4_dpi},
    }


# ---------------------------------------------------------------- no default written twice
#: Parts of the package whose literal defaults are not settings of the method: the synthetic
#: generators (their parameters define the data they make), the readers (format options:
#: what a file means), the exception classes, and the settings themselves.
NOT_METHOD_MODULES = (
    "kinelab/synthetic/",
    "kinelab/io/",
    "kinelab/errors.py",
    "kinelab/settings.py",
)

#: Literal defaults of public signatures that are not settings of the method, with why.
#: Any other number or string written as a default of a public function, method or CLI
#: option fails the test below: it must be read from kinelab.settings (DEFAULTS/PAPER).
LOCAL_DEFAULTS = {
    # a formula and a standalone fitter, not steps of the method
    "decompose.minimum_jerk_velocity.amplitude": "the unit submovement of the formula",
    "online.fit_minimum_jerk.duration_range": "search range of the standalone fitter "
    "(the online segmenter passes its own, from the bell seen so far)",
    # descriptions of the data given, not choices of the method
    "model.positions.make_positions.units": "the unit of the array given",
    "model.positions.make_positions.format": "the format recorded for an array given",
    "online.OnlineSegmenter.__init__.units": "the unit of the frames pushed",
    "online.OnlineSegmenter.__init__.t0": "the time of the first frame pushed",
    "joint_centres.plan.joint_plan.units": "the unit of the frames the plan is applied to",
    "evaluation.segment_boundaries.join": "0: no joining of near boundaries unless asked",
    # the look of one figure (kinelab.viz.style holds the palette)
    "viz.style.progress_key.fontsize": "figure style",
    "viz.figures.plot_speed_bells.kept_alpha": "figure style",
    "viz.figures.plot_speed_bells.removed_alpha": "figure style",
    "viz.figures.plot_speed_bells.notes": "figure style ('auto': by the number of notes)",
    "viz.figures.plot_pose.style": "figure style",
    "viz.animation.AttentionAnimator.__init__.style": "figure style",
    "viz.animation.AttentionAnimator.__init__.figsize": "figure style",
    "viz.animation.AttentionAnimator.__init__.dpi": "figure style",
}


def _literal(node: ast.expr | None) -> bool:
    """A default written as a number or a non-empty string/sequence (None, bools, "", () pass)."""
    if isinstance(node, ast.UnaryOp):
        return _literal(node.operand)
    if isinstance(node, ast.Constant):
        return not (node.value is None or isinstance(node.value, bool) or node.value == "")
    if isinstance(node, ast.Tuple | ast.List):
        return any(_literal(e) for e in node.elts)
    return False


def _public_signatures(tree: ast.Module):
    """(qualified name, function) of the module's public functions and public classes' methods."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            yield node.name, node
        if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and (
                    item.name == "__init__" or not item.name.startswith("_")
                ):
                    yield f"{node.name}.{item.name}", item


def _defaults_in(tree: ast.Module, module: str) -> dict[str, str]:
    """Literal defaults of a module's public signatures and CLI options: name → source."""
    found = {}
    for qualname, func in _public_signatures(tree):
        args = func.args
        positional = args.posonlyargs + args.args
        given = positional[len(positional) - len(args.defaults) :]
        pairs = [*zip(given, args.defaults, strict=True)]
        pairs += zip(args.kwonlyargs, args.kw_defaults, strict=True)
        for arg, default in pairs:
            if arg.arg != "seed" and _literal(default):  # a seed is not a setting
                found[f"{module}.{qualname}.{arg.arg}"] = ast.unparse(default)
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add_argument":
            for kw in node.keywords:
                if kw.arg == "default" and _literal(kw.value):
                    option = ast.unparse(node.args[0]) if node.args else "?"
                    found[f"{module}:{option}"] = ast.unparse(kw.value)
    return found


def _literal_defaults() -> dict[str, str]:
    """Every literal default of a public signature or a CLI option in the package's source."""
    found = {}
    for path in sorted((ROOT / "kinelab").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith(NOT_METHOD_MODULES):
            continue
        module = rel.removeprefix("kinelab/").removesuffix(".py").replace("/", ".")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found |= _defaults_in(tree, module.removesuffix(".__init__"))
    return found


def test_no_default_of_the_method_is_written_outside_the_settings():
    found = _literal_defaults()
    written = {name: value for name, value in found.items() if name not in LOCAL_DEFAULTS}
    assert not written, (
        "read these defaults from kinelab.settings (DEFAULTS/PAPER), or list them in "
        f"LOCAL_DEFAULTS with the reason they are not settings of the method: {written}"
    )
    stale = sorted(set(LOCAL_DEFAULTS) - set(found))
    assert not stale, f"LOCAL_DEFAULTS lists defaults that are gone: remove them: {stale}"
    assert len(found) == len(LOCAL_DEFAULTS) > 10  # the scan reads the package


def test_the_scan_sees_a_default_written_in_a_signature_or_an_option():
    source = (
        "def f(x, y=2, /, *, cutoff=6.0, view='front', flag=True, name='', seed=0, gap=-1,"
        " use=DEFAULTS.cutoff, none=None, edges=()):\n    pass\n"
        "def _private(cutoff=6.0):\n    pass\n"
        "class C:\n    def __init__(self, trail=(0.3,), units=None):\n        pass\n"
        "p.add_argument('--timeout', default=10.0)\n"
        "p.add_argument('--view', default=DEFAULTS.view)\n"
        "p.add_argument('--exclude', default=[])\n"
    )
    assert _defaults_in(ast.parse(source), "m") == {
        "m.f.y": "2",
        "m.f.cutoff": "6.0",
        "m.f.view": "'front'",
        "m.f.gap": "-1",
        "m.C.__init__.trail": "(0.3,)",
        "m:'--timeout'": "10.0",
    }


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

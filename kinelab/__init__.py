"""kinelab: attention points from motion capture.

:func:`load` reads a recording (C3D, Qualisys TSV, Vicon CSV, TRC, BVH, MoCap Toolbox,
netCDF) into a position dataset. Then the method, one unit per step (each usable alone
from a notebook), numbered as in the README, the notebooks and ``docs/architecture.md``:

1. :func:`joint_centres` — rough joint centres (Plug-in Gait rules or a marker mapping);
2. :func:`speed` — gap-aware, low-pass filtered 3-D speed of each joint (m/s);
3. :func:`find_extrema` — velocity-based segmentation (Osaki et al. 2000);
4. :func:`find_bells` — minimum–maximum–minimum triples: bell-shaped waveforms;
5. :func:`prune` — dependency pruning with a pluggable rule (:func:`rules`);
6. :func:`segment` runs them all and returns the attention segments, a
   :class:`Segmentation`.

:func:`plot_speed_bells`, :func:`plot_timeline`, :func:`plot_pose`, :func:`animate` and
:func:`export_animation` show the attention points (matplotlib is imported only then);
:func:`decompose` splits bells into minimum-jerk submovements and :class:`OnlineSegmenter`
runs steps 1-6 on a live stream. Every default lives in :data:`kinelab.settings.DEFAULTS`.

``import kinelab`` is light: each public name's module is imported the first time the name
is used (PEP 562), so a script that only loads files never imports the pipeline, pandas
or scipy, and none of scipy.signal, matplotlib, dask or ipywidgets is imported before a
function needs it.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING

# decompose, joint_centres, speed are imported now, not lazily: these names are also names
# of submodules, which the import system would bind over the functions when another module
# imports them later.
from kinelab._version import __version__ as __version__
from kinelab.decompose import decompose
from kinelab.errors import (
    FileReadError,
    KinelabError,
    KinelabWarning,
    MissingMarkersError,
    OutputError,
    UnsupportedFormatError,
    ValidationError,
)
from kinelab.joint_centres import joint_centres, joint_models
from kinelab.joint_centres import skeleton as joint_skeleton
from kinelab.speed import speed

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time __getattr__ imports these
    from kinelab.batch import run_batch
    from kinelab.bells import find_bells
    from kinelab.extrema import find_extrema
    from kinelab.io import load, readers, register_reader, save
    from kinelab.joint_centres.markersets import Recognition, recognise
    from kinelab.joint_centres.subjects import select_subject, subject_names
    from kinelab.model.contracts import validate_positions
    from kinelab.model.positions import make_positions, to_units
    from kinelab.model.skeleton import Skeleton
    from kinelab.online import OnlineSegmenter
    from kinelab.pipeline import Segmentation, segment, segment_chunked
    from kinelab.pruning import prune, register_rule, rule_parameters, rules
    from kinelab.synthetic.dancer import SyntheticRecording, synthetic_dancer
    from kinelab.synthetic.overlapping import overlapping_reaches
    from kinelab.viz.animation import AttentionAnimator, animate
    from kinelab.viz.export import export_animation
    from kinelab.viz.figures import plot_pose, plot_speed_bells, plot_timeline
    from kinelab.viz.widgets import AttentionPlayer, LiveAttention

# public name -> (module, attribute in that module); kept in step with the imports above
# by tests/test_imports.py
_LAZY: dict[str, tuple[str, str]] = {
    "run_batch": ("kinelab.batch", "run_batch"),
    "find_bells": ("kinelab.bells", "find_bells"),
    "find_extrema": ("kinelab.extrema", "find_extrema"),
    "load": ("kinelab.io", "load"),
    "readers": ("kinelab.io", "readers"),
    "register_reader": ("kinelab.io", "register_reader"),
    "save": ("kinelab.io", "save"),
    "Recognition": ("kinelab.joint_centres.markersets", "Recognition"),
    "recognise": ("kinelab.joint_centres.markersets", "recognise"),
    "select_subject": ("kinelab.joint_centres.subjects", "select_subject"),
    "subject_names": ("kinelab.joint_centres.subjects", "subject_names"),
    "validate_positions": ("kinelab.model.contracts", "validate_positions"),
    "make_positions": ("kinelab.model.positions", "make_positions"),
    "to_units": ("kinelab.model.positions", "to_units"),
    "Skeleton": ("kinelab.model.skeleton", "Skeleton"),
    "OnlineSegmenter": ("kinelab.online", "OnlineSegmenter"),
    "Segmentation": ("kinelab.pipeline", "Segmentation"),
    "segment": ("kinelab.pipeline", "segment"),
    "segment_chunked": ("kinelab.pipeline", "segment_chunked"),
    "prune": ("kinelab.pruning", "prune"),
    "register_rule": ("kinelab.pruning", "register_rule"),
    "rule_parameters": ("kinelab.pruning", "rule_parameters"),
    "rules": ("kinelab.pruning", "rules"),
    "SyntheticRecording": ("kinelab.synthetic.dancer", "SyntheticRecording"),
    "synthetic_dancer": ("kinelab.synthetic.dancer", "synthetic_dancer"),
    "overlapping_reaches": ("kinelab.synthetic.overlapping", "overlapping_reaches"),
    "AttentionAnimator": ("kinelab.viz.animation", "AttentionAnimator"),
    "animate": ("kinelab.viz.animation", "animate"),
    "export_animation": ("kinelab.viz.export", "export_animation"),
    "plot_pose": ("kinelab.viz.figures", "plot_pose"),
    "plot_speed_bells": ("kinelab.viz.figures", "plot_speed_bells"),
    "plot_timeline": ("kinelab.viz.figures", "plot_timeline"),
    "AttentionPlayer": ("kinelab.viz.widgets", "AttentionPlayer"),
    "LiveAttention": ("kinelab.viz.widgets", "LiveAttention"),
}


def __getattr__(name: str) -> object:
    """Import the module of public ``name`` on first use and cache the object (PEP 562)."""
    if name in _LAZY:
        module, attribute = _LAZY[name]
        value = getattr(importlib.import_module(module), attribute)
    elif not name.startswith("__") and importlib.util.find_spec(f"kinelab.{name}") is not None:
        value = importlib.import_module(f"kinelab.{name}")  # kinelab.viz etc., as before
    else:
        raise AttributeError(f"module 'kinelab' has no attribute {name!r}")
    globals()[name] = value  # later look-ups bypass __getattr__
    return value


def __dir__() -> list[str]:
    """The module's names, including the public ones not imported yet."""
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "AttentionAnimator",
    "AttentionPlayer",
    "FileReadError",
    "KinelabError",
    "KinelabWarning",
    "LiveAttention",
    "MissingMarkersError",
    "OnlineSegmenter",
    "OutputError",
    "Recognition",
    "Segmentation",
    "Skeleton",
    "SyntheticRecording",
    "UnsupportedFormatError",
    "ValidationError",
    "animate",
    "decompose",
    "export_animation",
    "find_bells",
    "find_extrema",
    "joint_centres",
    "joint_models",
    "joint_skeleton",
    "load",
    "make_positions",
    "overlapping_reaches",
    "plot_pose",
    "plot_speed_bells",
    "plot_timeline",
    "prune",
    "readers",
    "recognise",
    "register_reader",
    "register_rule",
    "rule_parameters",
    "run_batch",
    "rules",
    "save",
    "segment",
    "segment_chunked",
    "select_subject",
    "speed",
    "subject_names",
    "synthetic_dancer",
    "to_units",
    "validate_positions",
]

"""kinelab: attention points from motion capture.

The method, one module per step (each usable alone from a notebook):

1. :func:`load` a recording (C3D, Qualisys TSV, Vicon CSV, TRC, BVH, MoCap Toolbox, netCDF);
2. :func:`joint_centres` — rough joint centres (Plug-in Gait rules or a marker mapping);
3. :func:`speed` — gap-aware, low-pass filtered 3-D speed of each joint (m/s);
4. :func:`find_extrema` — velocity-based segmentation (Osaki et al. 2000);
5. :func:`find_bells` — minimum–maximum–minimum triples: bell-shaped waveforms;
6. :func:`prune` — dependency pruning with a pluggable rule (:func:`rules`);
7. :func:`segment` runs them all and returns a :class:`Segmentation`;
8. :func:`plot_speed_bells`, :func:`plot_timeline`, :func:`plot_pose`, :func:`animate` and
   :func:`export_animation` show the attention points (matplotlib is imported only then).
"""

from kinelab._version import __version__ as __version__
from kinelab.batch import run_batch
from kinelab.bells import find_bells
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
from kinelab.extrema import find_extrema
from kinelab.io import load, readers, register_reader, save
from kinelab.joint_centres import joint_centres, joint_models
from kinelab.joint_centres import skeleton as joint_skeleton
from kinelab.joint_centres.markersets import Recognition, recognise
from kinelab.model.contracts import validate_positions
from kinelab.model.positions import make_positions, to_units
from kinelab.model.skeleton import Skeleton
from kinelab.online import OnlineSegmenter
from kinelab.pipeline import Segmentation, segment, segment_chunked
from kinelab.pruning import prune, register_rule, rule_parameters, rules
from kinelab.speed import speed
from kinelab.synthetic.dancer import SyntheticRecording, synthetic_dancer
from kinelab.synthetic.overlapping import overlapping_reaches
from kinelab.viz.animation import AttentionAnimator, animate
from kinelab.viz.export import export_animation
from kinelab.viz.figures import plot_pose, plot_speed_bells, plot_timeline
from kinelab.viz.widgets import AttentionPlayer

__all__ = [
    "AttentionAnimator",
    "AttentionPlayer",
    "FileReadError",
    "KinelabError",
    "KinelabWarning",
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
    "speed",
    "synthetic_dancer",
    "to_units",
    "validate_positions",
]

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

from kinelab.animation import AttentionAnimator, animate
from kinelab.batch import run_batch, segment_chunked
from kinelab.dataset import make_positions, to_units
from kinelab.errors import (
    FileReadError,
    KinelabError,
    KinelabWarning,
    MissingMarkersError,
    OutputError,
    UnsupportedFormatError,
    ValidationError,
)
from kinelab.export import export_animation
from kinelab.extrema import find_extrema
from kinelab.io import load, readers, register_reader, save
from kinelab.joint_centres import joint_centres, joint_models
from kinelab.joint_centres import skeleton as joint_skeleton
from kinelab.kinematics import speed
from kinelab.markersets import Recognition, recognise
from kinelab.plot import plot_pose, plot_speed_bells, plot_timeline
from kinelab.pruning import prune, register_rule, rule_parameters, rules
from kinelab.sample_data import SyntheticRecording, synthetic_dancer
from kinelab.segmentation import Segmentation, segment
from kinelab.skeleton import Skeleton
from kinelab.validation import validate_positions
from kinelab.waveforms import find_bells
from kinelab.widgets import AttentionPlayer

__version__ = "0.1.0"

__all__ = [
    "AttentionAnimator",
    "AttentionPlayer",
    "FileReadError",
    "KinelabError",
    "KinelabWarning",
    "MissingMarkersError",
    "OutputError",
    "Recognition",
    "Segmentation",
    "Skeleton",
    "SyntheticRecording",
    "UnsupportedFormatError",
    "ValidationError",
    "animate",
    "export_animation",
    "find_bells",
    "find_extrema",
    "joint_centres",
    "joint_models",
    "joint_skeleton",
    "load",
    "make_positions",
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

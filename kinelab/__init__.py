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
:func:`export_animation` show the attention points (matplotlib is imported only then).
"""

from kinelab._version import __version__ as __version__
from kinelab.batch import run_batch
from kinelab.bells import find_bells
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
from kinelab.pipeline import Segmentation, segment, segment_chunked
from kinelab.pruning import prune, register_rule, rule_parameters, rules
from kinelab.speed import speed
from kinelab.synthetic.dancer import SyntheticRecording, synthetic_dancer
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

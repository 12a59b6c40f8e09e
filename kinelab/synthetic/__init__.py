"""Synthetic recordings with known ground truth.

:mod:`~kinelab.synthetic.reaches` builds minimum-jerk reaches of chosen joints (tests,
doctests); :mod:`~kinelab.synthetic.dancer` a randomised full-body dancer with Plug-in
Gait markers (the bundled sample); :mod:`~kinelab.synthetic.overlapping` randomised
overlapping minimum-jerk submovements of one joint (the test bed of :func:`kinelab.decompose`).
"""

from kinelab.synthetic.dancer import SyntheticRecording, synthetic_dancer
from kinelab.synthetic.overlapping import OverlappingReaches, overlapping_reaches
from kinelab.synthetic.reaches import Reach, reach_positions

__all__ = [
    "OverlappingReaches",
    "SyntheticRecording",
    "overlapping_reaches",
    "synthetic_dancer",
    "Reach",
    "reach_positions",
]

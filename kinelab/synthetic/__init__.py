"""Synthetic recordings with known ground truth.

:mod:`~kinelab.synthetic.reaches` builds minimum-jerk reaches of chosen joints (tests,
doctests); :mod:`~kinelab.synthetic.dancer` a randomised full-body dancer with Plug-in
Gait markers (the bundled sample).
"""

from kinelab.synthetic.dancer import SyntheticRecording, synthetic_dancer
from kinelab.synthetic.reaches import Reach, reach_positions

__all__ = ["SyntheticRecording", "synthetic_dancer", "Reach", "reach_positions"]

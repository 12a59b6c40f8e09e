"""Showing attention points: figures, animation, export and the notebook widget.

:mod:`~kinelab.viz.figures` draws the paper's figures, :mod:`~kinelab.viz.animation` the
3-D animation, :mod:`~kinelab.viz.export` writes it to HTML/GIF/MP4 and
:mod:`~kinelab.viz.widgets` plays it in Jupyter. matplotlib is imported when a figure is
drawn, not when kinelab is imported.
"""

from kinelab.viz.animation import AttentionAnimator, animate
from kinelab.viz.export import export_animation
from kinelab.viz.figures import plot_pose, plot_speed_bells, plot_timeline
from kinelab.viz.widgets import AttentionPlayer, LiveAttention

__all__ = [
    "AttentionAnimator",
    "AttentionPlayer",
    "LiveAttention",
    "animate",
    "export_animation",
    "plot_pose",
    "plot_speed_bells",
    "plot_timeline",
]

"""The one home of every default setting of the method (the pipeline, CLI, widget and batch).

:data:`DEFAULTS` is a :class:`Settings`; the steps' signatures (``speed(cutoff=...)``,
``find_extrema(rest_speed=...)``, ``segment(...)``), the ``kinelab segment``/``batch``
options and the notebook player's sliders all read their defaults from it, so a default
changes in one place. :data:`PAPER` holds the published method's settings (Osaki et al.
2000 with fixed thresholds and the paper's pruning rule), which ``extrema="paper"``,
:data:`kinelab.extrema.PAPER`, the online segmenter and the player's fallbacks read.
Imports nothing from kinelab.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

__all__ = ["Settings", "DEFAULTS", "PAPER", "EXTREMA_FIELDS"]

#: The fields of :class:`Settings` that are keywords of :func:`kinelab.find_extrema`
#: besides ``edges``, in the order the pipeline records them.
EXTREMA_FIELDS = ("rest_speed", "min_distance", "placement", "merge", "min_pause")


@dataclass(frozen=True)
class Settings:
    """Default settings of the method, with their units.

    Attributes
    ----------
    model : str
        Joint model of step 1 (``"auto"``: chosen from the marker labels).
    cutoff : float
        Low-pass cut-off of step 2, Hz.
    order : int
        Butterworth order of step 2 (applied forwards and backwards).
    max_gap : float
        Longest gap bridged before differentiation in step 2, s.
    rest_speed : float or "auto"
        Speed below which a joint is at rest in step 3, m/s (``"auto"``: calibrated per
        joint, :func:`kinelab.extrema.calibrate_rest`).
    min_distance : float or "auto"
        Smallest movement kept by the spatial criterion of step 3, m (``"auto"``: the
        distance covered at the rest speed in 0.4 s).
    edges : bool
        Let the first/last valid samples bound bells (steps 3-4).
    placement : str
        Where step 3 places a rest boundary (``"settle"``, ``"onset"``, ``"floor"``,
        ``"crossing"``).
    merge : str
        Over-detection criterion of step 3 (``"prominence"`` or ``"osaki"``).
    min_prominence : float
        Relative dip depth below which ``merge="prominence"`` merges a dip (fraction).
    min_pause : float
        A shorter stop gives one boundary, at its middle, s.
    pause_noise : float
        A brief stop slower on average than this multiple of the joint's speed at rest
        from position noise alone (:func:`kinelab.speed.rest_noise`) keeps two
        boundaries (0: every brief stop gives one).
    knee_level : float
        A stop the joint creeps through keeps its arrival and departure at the knee, where
        the flank meets this multiple of the stop's own (median) speed, when that is at
        least ``knee_tail`` from the onset (0: off, boundaries at the onset).
    knee_tail : float
        Shortest slow tail of a flank, between the knee and the onset, that moves a
        creeping stop's boundary to the knee, s.
    knee_shape : float
        A creeping stop's boundary also moves to the knee, by any amount, when its flank
        takes at least this many times as long from 50 % to 20 % of its rise as from its
        peak to 50 % (0.374 for a minimum-jerk flank; 0: off), a ratio.
    knees_first : bool
        The knees of creeping stops are placed before ``min_pause`` decides which stops
        are brief (False: after, on the stops it kept).
    moving_edges : bool
        A run that starts (ends) with the joint moving, its speed rising from (falling to)
        the run's edge above the ``pause_noise`` limit, starts (ends) its bell at the edge.
    extrema : str
        Extrema settings of :func:`kinelab.segment` (``"auto"``: these; ``"paper"``:
        :data:`PAPER`'s).
    level : str
        What :func:`kinelab.segment` prunes (``"bells"`` or ``"submovement"``).
    rule : str
        Pruning rule of :func:`kinelab.segment` (step 5).
    prune_rule : str
        Pruning rule of :func:`kinelab.prune` called on its own (the paper's).
    min_overlap : float
        Overlap guard of the pairing rules of step 5 (fraction of the shorter bell).
    distal_margin : float
        Rule ``"lineage"`` of step 5: how much farther (fraction) an ancestor joint must
        travel than its descendant to take a movement from it (a near tie goes to the
        joint nearer the end of the limb).
    max_links : int
        Rule ``"chain"`` of step 5: the most skeleton links between two joints it compares.
    fit_cutoff : float
        :func:`kinelab.decompose` (submovements): low-pass cut-off of the fitted velocity, Hz.
    fit_rate : float
        :func:`kinelab.decompose`: rate the velocity is fitted at, Hz.
    fit_durations : (float, float)
        :func:`kinelab.decompose`: shortest and longest submovement, s.
    fit_max_bells : int
        :func:`kinelab.decompose`: bells per fitted chunk.
    fit_max_extra : int
        :func:`kinelab.decompose`: most submovements added per chunk beyond one per bell.
    fit_starts : int
        :func:`kinelab.decompose`: starts of the first fit of a chunk.
    fit_penalty : float
        :func:`kinelab.decompose`: multiplier of the BIC penalty.
    fit_floor : float
        :func:`kinelab.decompose`: relative model-error floor (fraction of the velocity's RMS).
    fit_min_amplitude : float
        :func:`kinelab.decompose`: submovements travelling less are dropped, m.
    fit_max_path_ratio : float
        :func:`kinelab.decompose`: most a submovement may move, as a multiple of the path the
        joint travels during it.
    fit_max_total_ratio : float
        :func:`kinelab.decompose`: most a fit's submovements may move together, as a multiple
        of the path the joint travels over the fit's window.
    fit_refits : int
        :func:`kinelab.decompose`: refits per chunk for the confidence.
    fit_tau : float
        :func:`kinelab.decompose`: onset spread at which the confidence is exp(-1/2), s.
    fit_hidden_onsets : bool or str
        :func:`kinelab.decompose.submovement_segments` (``segment(level="submovement")``):
        whether a submovement whose onset the measured speed does not show (no rest, no
        speed minimum between its peak and the previous one's) starts a segment of its own
        at its fitted onset (True) or joins the previous one's (False); ``"auto"``: True on
        the joints whose one-submovement fits reach ``fit_min_single_r2``.
    fit_min_single_r2 : float
        :func:`kinelab.decompose.submovement_segments`: median R² of a joint's
        one-submovement fits at or above which its hidden onsets are trusted.
    joints_per_chunk : int
        Joints per task of the dask-backed steps 1-2.
    workers : int
        Worker processes of :func:`kinelab.run_batch`.
    prop_static_range : float
        Step 1 (``model="auto"``): a marker whose position spans less than this on every
        axis over the trial is static (a sync or reference marker, an object on a table)
        and left out of the joints, mm (:func:`kinelab.joint_centres.props.find_props`).
    prop_rigid_std : float
        Step 1: a marker whose distance to every body marker varies more than this
        (standard deviation over the trial) moves with no body segment: a prop, mm.
    body_rigid_tolerance : float
        Step 1 (``model="inferred"``, :func:`kinelab.joint_centres.functional.infer_body`):
        largest distance spread of a marker pair on one segment, m.
    body_max_residual : float
        Step 1 (``"inferred"``): largest relative residual of a joint fit (fraction).
    body_min_motion : float
        Step 1 (``"inferred"``): smallest movement of one segment in the other's frame for
        a joint to be fitted, m.
    body_max_reach : float
        Step 1 (``"inferred"``): largest distance from a joint centre to a marker, m.
    body_regularisation : float
        Step 1 (``"inferred"``): Tikhonov weight of the joint fit (times the largest
        singular value).
    body_axis_prior : float
        Step 1 (``"inferred"``): standard deviation of the prior that places a joint
        centre along its fit's weakest direction (a hinge's axis) in its parent joint's
        plane, m.
    body_min_rotation : float
        Step 1 (``"inferred"``): smallest range of rotation of a segment about its joint
        for the fitted centre to count as determined by the data, degrees.
    body_max_split : float
        Step 1 (``"inferred"``): largest distance between a joint's centres fitted on the
        trial's first and second halves, in standard errors of that difference, for the
        centre to count as determined by the data.
    body_min_joints : int
        Step 1 (``model="auto"`` when no rule fits the labels): fewest joints (root,
        joint centres and end points) an inferred body needs to be used
        (:func:`kinelab.joint_centres.functional.auto_body`).
    body_max_bone : float
        Step 1 (``model="auto"`` when no rule fits): largest change (5th-95th percentile)
        of the distance from a joint's centre to a point of the segment hanging from it
        (its markers, the joints below it) for the body to be used, m.
    eval_joint : str
        :mod:`kinelab.evaluation`: the joint whose true movements are scored (the
        synthetic dancer's reaching hand).
    eval_hand : tuple of str
        :mod:`kinelab.evaluation`: the joints whose bells count for the hand.
    eval_tolerances : (float, float)
        :mod:`kinelab.evaluation`: boundary tolerances against the synthetic truth, s.
    eval_labelled_tolerances : (float, float)
        :mod:`kinelab.evaluation`: boundary tolerances against the labelled reaches, s.
    eval_labelled_level : str
        :mod:`kinelab.evaluation`: which labelled segments give boundaries (``"union"``).
    playback_speed : float
        GIF/MP4 animations: recording seconds per second of video (1 = real time,
        0.25 = slow motion).
    speed_bells_joints : int
        Most joints drawn in ``speed_bells.png`` (``--figures``): beyond, the busiest.
    view : str
        Camera of the pose figure, the animations, the viewer and the player (``"front"``:
        facing the body, inferred from its left/right joint pairs; ``kinelab animate --view``).
    trail : float
        Trail drawn behind an active joint in the animations, the viewer and the player, s.
    animation_fps : float
        Frames per second of :func:`kinelab.animate` (its playback rate).
    gif_fps : float
        Frames per second of GIF animations (:func:`kinelab.viz.export.export_animation`,
        ``kinelab animate``).
    gif_dpi : float
        Resolution of GIF animations, dots per inch.
    mp4_fps : float
        Frames per second of MP4 animations.
    mp4_dpi : float
        Resolution of MP4 animations, dots per inch.
    online_history : float
        Speed history the online segmenter keeps per joint, s.
    online_placement : str
        Where the online segmenter places a bell's boundaries (``"onset"``, ``"crossing"``,
        ``"flank"``; see :class:`kinelab.OnlineSegmenter`).
    stream_timeout : float
        ``kinelab stream --lsl``: wait this long for the stream to appear, and stop after
        this long without data, s.
    publish_speed : float
        ``kinelab replay``: playback speed of the published recording (1 = real time).
    online_calibration : float
        The online segmenter measures Plug-in Gait's trial constants (pelvis width and
        depth, elbow axes) over the first this many seconds of valid frames, then keeps
        them, s (offline: over the whole trial).
    online_prediction : str
        How the online segmenter extrapolates a bell from its rising half at the peak:
        ``"minimum-jerk"`` (symmetric: end at twice the time and distance to the peak) or
        ``"adaptive"`` (the bell's shape learnt from the bells the stream has completed,
        see :class:`kinelab.OnlineSegmenter`; no better on the labelled real reaches, see
        the README, hence not the default).
    online_prediction_direction : str
        Along which direction the online segmenter places the predicted landing point:
        ``"heading"`` (from the joint's position at the peak event along its heading over
        the last 83 ms, see :class:`kinelab.OnlineSegmenter`) or ``"onset"`` (the straight
        line from the bell's onset position through the joint's position at the peak
        event). ``"heading"`` ties on straight synthetic reaches and is better on curved
        ones and on the labelled vMCI reaches, chosen on one subject and scored on the
        other, both ways (see the README).
    online_shape_prior : float
        ``online_prediction="adaptive"``: weight of the minimum-jerk shape (ratios 1 and 2)
        in the learnt shape, in bells (the weighted median of the bells learnt and of the
        prior counted this many times: until more bells than this agree, the prior holds).
    online_shape_memory : int
        ``online_prediction="adaptive"``: the shape is learnt from this many last
        completed bells of each joint, bells.
    online_landing : str
        Where the online segmenter's predicted landing point comes from:
        ``"kinematic"`` (the rising half extended, see ``online_prediction`` and
        ``online_prediction_direction``) or ``"sites"`` (the joint's position at one of its
        earlier ends at rest, when one lies within ``online_landing_angle`` and
        ``online_landing_ratio`` of the kinematic landing point; else the kinematic one).
    online_landing_angle : float
        ``online_landing="sites"``: largest angle between a site and the kinematic
        direction of travel, degrees.
    online_landing_ratio : float
        ``online_landing="sites"``: largest ratio (either way) between a site's distance
        and the kinematic distance still to go.
    online_landing_memory : int
        ``online_landing="sites"``: the sites are the joint's last this many ends, ends.
    replay_chunk : float
        ``kinelab stream --replay`` pushes this many seconds of frames at a time, s
        (event times do not depend on it; only ``emitted_at`` does).
    viewer_predictions : bool
        The WebGL viewer and the notebook player also show, from the peak of each movement
        until it ends, where and when the online segmenter predicts it lands
        (:func:`kinelab.viz.webgl.predictions_payload`; ``kinelab animate --predictions``).
    live_rate : float
        Most updates per second of stream time that
        :meth:`kinelab.viz.widgets.LiveAttention.for_stream` sends to the browser, Hz
        (the pushes in between are coalesced into the next update).
    live_trail_frames : int
        Most frames a live stream's widget keeps and sends for the trails (its ring
        buffer; a longer ``trail`` at a high frame rate is shortened to it), frames.

    Examples
    --------
    >>> DEFAULTS.cutoff, DEFAULTS.max_gap, DEFAULTS.rest_speed, DEFAULTS.rule
    (6.0, 0.1, 'auto', 'lineage')
    >>> PAPER.rest_speed, PAPER.min_distance, PAPER.placement, PAPER.rule
    (0.05, 0.02, 'crossing', 'paper')
    >>> Settings(cutoff=4.0).as_dict()["cutoff"]
    4.0
    """

    model: str = "auto"
    cutoff: float = 6.0
    order: int = 2
    max_gap: float = 0.1
    rest_speed: float | str = "auto"
    min_distance: float | str = "auto"
    edges: bool = True
    placement: str = "settle"
    merge: str = "prominence"
    min_prominence: float = 0.15
    min_pause: float = 0.2
    pause_noise: float = 4.75
    knee_level: float = 2.0
    knee_tail: float = 0.15
    knee_shape: float = 0.0
    knees_first: bool = True
    moving_edges: bool = True
    extrema: str = "auto"
    level: str = "bells"
    rule: str = "lineage"
    prune_rule: str = "paper"
    min_overlap: float = 0.5
    distal_margin: float = 0.25
    max_links: int = 1
    fit_cutoff: float = 10.0
    fit_rate: float = 40.0
    fit_durations: tuple[float, float] = (0.1, 2.0)
    fit_max_bells: int = 4
    fit_max_extra: int = 3
    fit_starts: int = 2
    fit_penalty: float = 1.5
    fit_floor: float = 0.02
    fit_min_amplitude: float = 0.005
    fit_max_path_ratio: float = 1.25
    fit_max_total_ratio: float = 1.5
    fit_refits: int = 3
    fit_tau: float = 0.04
    fit_hidden_onsets: bool | str = "auto"
    fit_min_single_r2: float = 0.95
    joints_per_chunk: int = 4
    workers: int = 2
    prop_static_range: float = 5.0
    prop_rigid_std: float = 15.0
    body_rigid_tolerance: float = 0.012
    body_max_residual: float = 0.05
    body_min_motion: float = 0.01
    body_max_reach: float = 0.3
    body_regularisation: float = 0.02
    body_axis_prior: float = 0.02
    body_min_rotation: float = 20.0
    body_max_split: float = 6.0
    body_min_joints: int = 3
    body_max_bone: float = 0.02
    eval_joint: str = "RHand"
    eval_hand: tuple[str, ...] = ("RHand", "RWrist")
    eval_tolerances: tuple[float, float] = (0.05, 0.1)
    eval_labelled_tolerances: tuple[float, float] = (0.1, 0.2)
    eval_labelled_level: str = "union"
    playback_speed: float = 1.0
    speed_bells_joints: int = 8
    view: str = "front"
    trail: float = 0.3
    animation_fps: float = 25.0
    gif_fps: float = 10.0
    gif_dpi: float = 60.0
    mp4_fps: float = 25.0
    mp4_dpi: float = 100.0
    online_history: float = 4.0
    online_placement: str = "onset"
    stream_timeout: float = 10.0
    publish_speed: float = 1.0
    online_calibration: float = 10.0
    online_prediction: str = "minimum-jerk"
    online_prediction_direction: str = "heading"
    online_shape_prior: float = 2.0
    online_shape_memory: int = 20
    online_landing: str = "auto"
    online_landing_angle: float = 90.0
    online_landing_ratio: float = 12.0
    online_landing_memory: int = 32
    replay_chunk: float = 1.0
    viewer_predictions: bool = False
    live_rate: float = 20.0
    live_trail_frames: int = 64

    def as_dict(self) -> dict[str, Any]:
        """The settings as a plain dict (field name → value).

        Returns
        -------
        dict
            A new dict.

        Examples
        --------
        >>> sorted(DEFAULTS.as_dict())[:3]
        ['animation_fps', 'body_axis_prior', 'body_max_bone']
        """
        return asdict(self)

    def extrema_settings(self) -> dict[str, Any]:
        """The keywords of :func:`kinelab.find_extrema` named in :data:`EXTREMA_FIELDS`.

        Returns
        -------
        dict
            A new dict, in the order of :data:`EXTREMA_FIELDS`.

        Examples
        --------
        >>> PAPER.extrema_settings()
        {'rest_speed': 0.05, 'min_distance': 0.02, 'placement': 'crossing', 'merge': 'osaki', 'min_pause': 0.0}
        """  # noqa: E501
        return {name: getattr(self, name) for name in EXTREMA_FIELDS}


#: The defaults every unit reads.
DEFAULTS = Settings()

#: The settings of the paper's method: Osaki et al. (2000) with fixed thresholds
#: (0.05 m/s, 0.02 m), boundaries at the threshold crossing, no pause merging, and the
#: paper's dependency-pruning rule.
PAPER = replace(
    DEFAULTS,
    rest_speed=0.05,
    min_distance=0.02,
    placement="crossing",
    merge="osaki",
    min_pause=0.0,
    extrema="paper",
    rule="paper",
)

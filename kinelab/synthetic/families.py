"""Randomised families of synthetic recordings, for out-of-sample accuracy checks.

:func:`kinelab.synthetic_dancer` makes one kind of recording (100 Hz, mm, 0.5 mm noise,
12-45 cm reaches) -- the kind kinelab's method was developed on. :func:`random_recording`
draws a recording from a *family* whose settings are randomised per seed, so a method can
be chosen on some families and seeds and scored on others it never saw:

============  ==================================================================
family        what varies (besides the common randomisation below)
============  ==================================================================
``still``     clean still pauses, 12-45 cm reaches (close to the development set)
``dense``     chained and overlapping reaches (60-80 % of reaches), short pauses
``creep``     the hand and wrist drift during pauses at 5-25 mm/s (a slow wobble)
``small``     2-6 cm reaches (finger-sized movements)
``large``     35-60 cm reaches
``noisy``     1-2 mm marker noise
============  ==================================================================

Common randomisation (every family): rate 50-240 Hz, units mm or m, marker noise 0-1 mm
(``noisy``: 1-2 mm), 0-20 occlusion gaps per minute, reach durations, pauses, head nods
and left-hand reaches (both distractors), and half the recordings with a subject prefix
on every marker label (``"Subj:LSHO"``), which the readers strip but a method must not
depend on. ``params`` of the result records every drawn value.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from kinelab.errors import KinelabError
from kinelab.synthetic.dancer import SyntheticRecording, synthetic_dancer

__all__ = ["FAMILIES", "random_recording"]

#: Family names understood by :func:`random_recording`.
FAMILIES = ("still", "dense", "creep", "small", "large", "noisy")

_HAND_MARKERS = ("RWRA", "RWRB", "RFIN")


def random_recording(
    family: str, seed: int, /, *, duration: float = 60.0, prefix: bool | None = None
) -> SyntheticRecording:
    """One recording of a randomised family (see the module documentation).

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    seed : int
        Seed (>= 0): the same family and seed give the same recording.
    duration : float, default 60.0
        Length in s.
    prefix : bool, optional
        Force (True) or forbid (False) the subject prefix on marker labels; default: drawn.

    Returns
    -------
    kinelab.SyntheticRecording
        As :func:`kinelab.synthetic_dancer`; ``positions`` in the drawn units (mm or m)
        and labels; ``truth`` and ``joint_centres`` as there (joint centres in mm, no
        prefix); ``params`` the dancer's plus ``family``, ``family_seed``, ``units``,
        ``creep_mm`` (drift amplitude, mm) and ``prefix``.

    Raises
    ------
    kinelab.KinelabError
        For an unknown family or a bad seed.

    Examples
    --------
    >>> rec = random_recording("small", 3, duration=6.0)
    >>> rec.params["family"], 20 <= rec.params["reach_distance"][0] < 60
    ('small', True)
    >>> 50 <= rec.positions.attrs["rate"] <= 240
    True
    """
    if family not in FAMILIES:
        raise KinelabError(f"unknown family {family!r}; choose from {', '.join(FAMILIES)}")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise KinelabError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng([FAMILIES.index(family), int(seed)])
    rate = float(rng.choice([50.0, 60.0, 100.0, 120.0, 150.0, 200.0, 240.0]))
    units = str(rng.choice(["mm", "m"]))
    noise = float(rng.uniform(1.0, 2.0) if family == "noisy" else rng.uniform(0.0, 1.0))
    gaps = float(rng.uniform(0.0, 20.0))
    reach_duration = (float(rng.uniform(0.35, 0.6)), float(rng.uniform(1.0, 1.6)))
    pause = (0.0, float(rng.uniform(0.8, 2.0)))
    p_chain, p_overlap = float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.0, 0.3))
    distance = (120.0, 450.0)
    if family == "dense":
        p_chain, p_overlap = float(rng.uniform(0.3, 0.4)), float(rng.uniform(0.3, 0.4))
        pause = (0.0, float(rng.uniform(0.3, 0.8)))
    elif family == "small":
        distance = (20.0, 60.0)
        reach_duration = (float(rng.uniform(0.3, 0.4)), float(rng.uniform(0.5, 0.8)))
        p_overlap = 0.0
    elif family == "large":
        distance = (350.0, 600.0)
    creep = float(rng.uniform(2.0, 6.0)) if family == "creep" else 0.0
    if prefix is None:
        prefix = bool(rng.random() < 0.5)
    rec = synthetic_dancer(
        duration=duration,
        rate=rate,
        seed=int(rng.integers(0, 2**31)),
        noise=noise,
        gaps=gaps,
        distractors=("head_nod", "left_reach"),
        reach_duration=reach_duration,
        pause=pause,
        p_chain=p_chain,
        p_overlap=p_overlap,
        reach_distance=distance,
    )
    positions = rec.positions.copy(deep=True)
    if creep > 0:
        t = positions["time"].values
        freq = rng.uniform(0.4, 0.8, size=3)
        phase = rng.uniform(0, 2 * np.pi, size=3)
        wobble = creep * np.sin(2 * np.pi * freq[None, :] * t[:, None] + phase[None, :])
        for m in _HAND_MARKERS:
            positions["position"].loc[{"marker": m}] = positions["position"].sel(marker=m) + wobble
    if units == "m":
        positions["position"] = positions["position"] / 1000.0
        positions.attrs["units"] = "m"
    if prefix:
        labels = [f"Subj:{m}" for m in positions["marker"].values]
        positions = positions.assign_coords(marker=np.array(labels, dtype=object))
        positions.attrs["subjects"] = ["Subj"]
    params: dict[str, Any] = dict(rec.params)
    params.update(
        family=family,
        family_seed=int(seed),
        units=units,
        creep_mm=creep,
        prefix=bool(prefix),
    )
    return SyntheticRecording(positions, rec.truth, rec.joint_centres, rec.gaps, params)

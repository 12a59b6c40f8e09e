"""The one home of every default setting of the method (the pipeline, CLI, widget and batch).

:data:`DEFAULTS` is a :class:`Settings`; the steps' signatures (``speed(cutoff=...)``,
``find_extrema(rest_speed=...)``, ``segment(...)``), the ``kinelab segment``/``batch``
options and the notebook player's sliders all read their defaults from it, so a default
changes in one place. Imports nothing from kinelab.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

__all__ = ["Settings", "DEFAULTS"]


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
    rest_speed : float
        Speed below which a joint is at rest in step 3, m/s.
    min_distance : float
        Smallest movement kept by the spatial criterion of step 3, m.
    edges : bool
        Let the first/last valid samples bound bells (steps 3-4).
    rule : str
        Pruning rule of step 5.
    min_overlap : float
        Overlap guard of the pairing rules of step 5 (fraction of the shorter bell).
    joints_per_chunk : int
        Joints per task of the dask-backed steps 1-2.
    workers : int
        Worker processes of :func:`kinelab.run_batch`.

    Examples
    --------
    >>> DEFAULTS.cutoff, DEFAULTS.max_gap, DEFAULTS.rule
    (6.0, 0.1, 'paper')
    >>> Settings(cutoff=4.0).as_dict()["cutoff"]
    4.0
    """

    model: str = "auto"
    cutoff: float = 6.0
    order: int = 2
    max_gap: float = 0.1
    rest_speed: float = 0.05
    min_distance: float = 0.02
    edges: bool = True
    rule: str = "paper"
    min_overlap: float = 0.5
    joints_per_chunk: int = 4
    workers: int = 2

    def as_dict(self) -> dict[str, Any]:
        """The settings as a plain dict (field name → value).

        Returns
        -------
        dict
            A new dict.

        Examples
        --------
        >>> sorted(DEFAULTS.as_dict())[:3]
        ['cutoff', 'edges', 'joints_per_chunk']
        """
        return asdict(self)


#: The defaults every unit reads.
DEFAULTS = Settings()

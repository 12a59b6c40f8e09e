"""The data model: positions, their contracts (validators) and skeletons.

:mod:`~kinelab.model.positions` builds position datasets, :mod:`~kinelab.model.contracts`
validates them, :mod:`~kinelab.model.skeleton` holds parent → child links between joints.
This unit imports nothing else from kinelab but :mod:`kinelab.errors`.
"""

from kinelab.model.contracts import UNITS_TO_METRES, validate_positions
from kinelab.model.positions import make_positions, to_units
from kinelab.model.skeleton import Skeleton

__all__ = ["make_positions", "to_units", "validate_positions", "UNITS_TO_METRES", "Skeleton"]

"""Scalar checks at the door of public functions: one message each, naming the setting.

A package-internal helper module: every unit may import it.
"""

from __future__ import annotations

import math
from typing import Any

from kinelab.errors import KinelabError

__all__ = ["positive", "non_negative", "fraction"]


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def positive(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a float when it is finite and > 0; else a :class:`KinelabError`.

    Parameters
    ----------
    value : Any
        The setting as given.
    name : str
        Its name, for the message.
    unit : str, optional
        Its unit, for the message.

    Returns
    -------
    float

    Raises
    ------
    kinelab.KinelabError
        ``"<name> must be a finite number > 0 <unit>, got <value>"``.

    Examples
    --------
    >>> positive("100", "rate", "Hz")
    100.0
    >>> positive(0, "rate", "Hz")
    Traceback (most recent call last):
    ...
    kinelab.errors.KinelabError: rate must be a finite number > 0 Hz, got 0
    """
    v = _float(value)
    if not (math.isfinite(v) and v > 0):
        raise KinelabError(f"{name} must be a finite number > 0{_unit(unit)}, got {value!r}")
    return v


def non_negative(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a float when it is finite and >= 0; else a :class:`KinelabError`.

    Parameters
    ----------
    value : Any
        The setting as given.
    name : str
        Its name, for the message.
    unit : str, optional
        Its unit, for the message.

    Returns
    -------
    float

    Raises
    ------
    kinelab.KinelabError
        ``"<name> must be a finite number >= 0 <unit>, got <value>"``.

    Examples
    --------
    >>> non_negative(0.0, "max_gap", "s")
    0.0
    >>> non_negative(float("inf"), "max_gap", "s")
    Traceback (most recent call last):
    ...
    kinelab.errors.KinelabError: max_gap must be a finite number >= 0 s, got inf
    """
    v = _float(value)
    if not (math.isfinite(v) and v >= 0):
        raise KinelabError(f"{name} must be a finite number >= 0{_unit(unit)}, got {value!r}")
    return v


def fraction(value: Any, name: str) -> float:
    """``value`` as a float when it is between 0 and 1; else a :class:`KinelabError`.

    Parameters
    ----------
    value : Any
        The setting as given.
    name : str
        Its name, for the message.

    Returns
    -------
    float

    Raises
    ------
    kinelab.KinelabError
        ``"<name> must be a fraction between 0 and 1, got <value>"``.

    Examples
    --------
    >>> fraction(0.5, "min_overlap")
    0.5
    >>> fraction(2, "min_overlap")
    Traceback (most recent call last):
    ...
    kinelab.errors.KinelabError: min_overlap must be a fraction between 0 and 1, got 2
    """
    f = _float(value)
    if not (0.0 <= f <= 1.0):
        raise KinelabError(f"{name} must be a fraction between 0 and 1, got {value!r}")
    return f

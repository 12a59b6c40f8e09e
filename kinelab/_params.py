"""Parameter records: what a function was called with, as JSON-friendly values.

A package-internal helper module: every unit may import it.
"""

from __future__ import annotations

import os
from typing import Any, Protocol, TypeVar

import numpy as np


class _HasAttrs(Protocol):
    """An object with an ``attrs`` dict: a pandas table or an xarray object."""

    @property
    def attrs(self) -> dict[Any, Any]: ...


_T = TypeVar("_T", bound=_HasAttrs)

__all__ = ["jsonable", "record_params"]


def jsonable(value: Any) -> Any:
    """A JSON-friendly copy of a parameter value (paths → str, numpy → Python, else repr).

    Parameters
    ----------
    value : Any
        A parameter value as given by a user (numbers, strings, paths, numpy scalars or
        arrays, dicts, lists, callables, ...).

    Returns
    -------
    Any
        ``None``, bool, str, int, float, or lists/dicts of them: ``json.dumps`` accepts it.

    Examples
    --------
    >>> import numpy as np
    >>> from pathlib import Path
    >>> jsonable({"cutoff": np.float64(6.0), "model": Path("arm.json"), "n": (1, 2)})
    {'cutoff': 6.0, 'model': 'arm.json', 'n': [1, 2]}
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if callable(value):
        return getattr(value, "__name__", repr(value))
    return repr(value)


def record_params(obj: _T, /, **params: Any) -> _T:
    """Record the parameters a result was computed with in its ``attrs``, JSON-friendly.

    The one way the pure functions record their parameters (in the spirit of movement's
    ``log_to_attrs``): each value goes through :func:`jsonable`, so ``params.json`` and
    netCDF attributes can hold them as they are.

    Parameters
    ----------
    obj : xarray.DataArray, xarray.Dataset or pandas.DataFrame
        The result (anything with a dict ``attrs``); changed in place.
    **params
        Name → value, added in this order (existing names are replaced).

    Returns
    -------
    obj
        The same object.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> table = record_params(pd.DataFrame(), cutoff=np.float64(6.0), durations=(0.1, 2.0))
    >>> table.attrs
    {'cutoff': 6.0, 'durations': [0.1, 2.0]}
    """
    obj.attrs.update({name: jsonable(value) for name, value in params.items()})
    return obj

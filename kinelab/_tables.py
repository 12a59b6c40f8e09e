"""Result tables built from fresh numpy arrays, at the cost of the arrays alone.

A package-internal helper module: every unit may import it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

__all__ = ["frame_of_arrays"]


def frame_of_arrays(columns: Mapping[str, np.ndarray], /) -> pd.DataFrame:
    """A DataFrame of ``columns`` (equal-length arrays, in order), taken without copying.

    An object array stays an object column (pandas 3 would infer a string dtype from
    Python strings); every other array keeps its dtype. The arrays must be fresh (nobody
    else writes to them): the table holds them as they are, block by block. Several times
    faster than ``pd.DataFrame(columns)`` followed by ``astype(object)`` on a result table
    of a few hundred rows.

    Parameters
    ----------
    columns : mapping of str to numpy.ndarray
        Column name -> 1-D array.

    Returns
    -------
    pandas.DataFrame
        With a default RangeIndex.

    Examples
    --------
    >>> import numpy as np
    >>> t = frame_of_arrays({"joint": np.array(["a", "b"], dtype=object),
    ...                      "start": np.array([0.5, 1.0])})
    >>> t.dtypes.astype(str).tolist()
    ['object', 'float64']
    """
    # an object array as an object Series: pandas 3 infers a string dtype from a bare one
    # (and its future.infer_string option, which would turn that off, is deprecated)
    data = {
        name: pd.Series(a, dtype=object, copy=False) if a.dtype == object else a
        for name, a in columns.items()
    }
    return pd.DataFrame(data, copy=False)

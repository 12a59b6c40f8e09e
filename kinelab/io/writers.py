"""Writers behind :func:`kinelab.save`, chosen by file suffix; every write is atomic."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import xarray as xr

from kinelab._atomic import atomic_path
from kinelab.errors import OutputError
from kinelab.model.contracts import validate_positions

__all__ = ["save", "register_writer"]

_WRITERS: dict[str, Callable[[xr.Dataset, Path], None]] = {}


def register_writer(suffix: str) -> Callable[[Callable[[xr.Dataset, Path], None]], Callable]:
    """Register ``write(ds, tmp_path)`` for a file suffix such as ``".nc"`` (decorator).

    Examples
    --------
    >>> import tempfile, kinelab
    >>> from pathlib import Path
    >>> @register_writer(".markers")
    ... def write_markers(ds, path):
    ...     path.write_text(" ".join(map(str, ds["marker"].values)))
    >>> ds = kinelab.synthetic_dancer(duration=1.0, rate=50.0, seed=0).positions
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = save(ds, Path(tmp) / "dancer.markers")
    ...     first = out.read_text().split()[0]
    >>> out.name, first == str(ds["marker"].values[0])
    ('dancer.markers', True)
    >>> del _WRITERS[".markers"]  # leave the registry as it was
    """

    def decorate(func: Callable[[xr.Dataset, Path], None]) -> Callable[[xr.Dataset, Path], None]:
        _WRITERS[suffix.lower()] = func
        return func

    return decorate


def save(ds: xr.Dataset, path: str | os.PathLike[str], /) -> Path:
    """Write a position dataset to ``path``, atomically (temporary file, then rename).

    Parameters
    ----------
    ds : xarray.Dataset
        A valid position dataset.
    path : str or os.PathLike
        Output file; its suffix chooses the format: ``.nc`` (netCDF-4, lossless: values,
        coordinates and attrs come back identical through :func:`kinelab.load`) or ``.c3d``.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    kinelab.OutputError
        For an unknown suffix or a folder that does not exist.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import kinelab
    >>> ds = kinelab.synthetic_dancer(duration=1.0, rate=50.0, seed=0).positions
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     written = save(ds, Path(tmp) / "dancer.nc")
    ...     back = kinelab.load(written)
    ...     print(written.name, back["position"].equals(ds["position"]))
    dancer.nc True
    """
    validate_positions(ds)
    from kinelab.io import _builtin  # noqa: F401  (registers the writers)

    path = Path(path)
    writer = _WRITERS.get(path.suffix.lower())
    if writer is None:
        raise OutputError(
            f"{str(path)!r}: cannot write {path.suffix or 'files without a suffix'!r}; "
            f"kinelab writes {', '.join(sorted(_WRITERS))}"
        )
    if not path.parent.is_dir():
        raise OutputError(f"{str(path)!r}: folder {str(path.parent)!r} does not exist")
    with atomic_path(path) as tmp:
        writer(ds, tmp)
    return path

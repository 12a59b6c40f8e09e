"""The reader registry behind :func:`kinelab.load`.

A reader is a function ``read(path, /, **options) -> xarray.Dataset`` registered with
:func:`register_reader` under a format name, the file suffixes it claims, and optionally a
``sniff(head: bytes) -> bool`` that recognises its content from the first bytes (used when
the suffix is unknown). Readers raise :class:`kinelab.FileReadError` naming the file for
anything they cannot read.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import xarray as xr

from kinelab.errors import FileReadError, KinelabError, UnsupportedFormatError
from kinelab.model.contracts import validate_positions

__all__ = ["Reader", "ReaderFunction", "register_reader", "readers", "load", "find_reader"]

#: How many leading bytes are handed to ``sniff`` functions.
SNIFF_BYTES = 4096


#: Signature of a reader: ``read(path, /, **options) -> xarray.Dataset``, the path
#: positional-only, then the reader's own keyword-only options (any set of them).
ReaderFunction = Callable[..., xr.Dataset]

_Read = TypeVar("_Read", bound=ReaderFunction)


@dataclass(frozen=True)
class Reader:
    """One registered file format."""

    name: str
    suffixes: tuple[str, ...]
    read: ReaderFunction
    sniff: Callable[[bytes], bool] | None = None
    description: str = ""

    @property
    def options(self) -> list[str]:
        """Names of the keyword options the reader accepts."""
        params = inspect.signature(self.read).parameters.values()
        return [p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY]


_READERS: dict[str, Reader] = {}


def register_reader(
    name: str,
    suffixes: tuple[str, ...],
    *,
    sniff: Callable[[bytes], bool] | None = None,
    description: str = "",
) -> Callable[[_Read], _Read]:
    r"""Register a reader function under a format name (decorator).

    Parameters
    ----------
    name : str
        Format name, as given to ``load(..., format=name)`` and stored in
        ``attrs["format"]``.
    suffixes : tuple of str
        Lower-case file suffixes (with the dot) this reader claims, e.g. ``(".c3d",)``.
    sniff : callable, optional
        ``sniff(head) -> bool`` on the first :data:`SNIFF_BYTES` bytes of a file.
    description : str, optional
        One line shown by ``kinelab info --formats``.

    Returns
    -------
    callable
        The decorator, which returns the reader unchanged.

    Examples
    --------
    A reader of a (made-up) ``.xyz`` text format: one frame per line, x y z in mm.

    >>> import numpy as np, tempfile
    >>> from pathlib import Path
    >>> import kinelab
    >>> @register_reader("xyz-doc", (".xyz",), description="one marker, x y z per line")
    ... def read_xyz(path, /):
    ...     xyz = np.loadtxt(path, ndmin=2)[:, None, :]
    ...     return kinelab.make_positions(xyz, ["M"], rate=100.0, units="mm")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "trial.xyz"
    ...     _ = path.write_text("0 0 0\n1 2 3\n")
    ...     ds = kinelab.load(path)
    >>> ds.attrs["source"], ds.sizes["time"], "xyz-doc" in readers()
    ('trial.xyz', 2, True)
    >>> del _READERS["xyz-doc"]  # (the example's reader, unregistered again)
    """

    def decorate(func: _Read) -> _Read:
        _READERS[name] = Reader(name, tuple(s.lower() for s in suffixes), func, sniff, description)
        return func

    return decorate


def readers() -> dict[str, Reader]:
    """Return the registered readers by format name (a copy).

    Returns
    -------
    dict of str to Reader
        Format name → its :class:`Reader` (suffixes, description, options).

    Examples
    --------
    >>> table = readers()
    >>> table["c3d"].suffixes, "name" in table["mocap_toolbox"].options
    (('.c3d',), True)
    """
    _ensure_builtin_readers()
    return dict(_READERS)


def _ensure_builtin_readers() -> None:
    # Importing the reader modules registers them; done lazily so `import kinelab` stays light.
    from kinelab.io import _builtin  # noqa: F401


def _check_input_file(path: Path) -> None:
    if not path.exists():
        raise FileReadError(path, "no such file")
    if path.is_dir():
        raise FileReadError(path, "is a directory, not a file")
    if not os.access(path, os.R_OK):
        raise FileReadError(path, "permission denied")
    if path.stat().st_size == 0:
        raise FileReadError(path, "file is empty (0 bytes)")


def find_reader(path: str | os.PathLike[str], format: str | None = None) -> Reader:
    """Choose the reader for a file: by ``format``, else by suffix, else by content.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    format : str, optional
        Force a registered format name.

    Returns
    -------
    Reader
        The registered reader.

    Raises
    ------
    kinelab.UnsupportedFormatError
        If no reader fits.

    Examples
    --------
    >>> find_reader("trial.c3d").name, find_reader("trial.tsv").name
    ('c3d', 'qualisys')
    """
    registry = readers()
    path = Path(path)
    if format is not None:
        if format not in registry:
            raise UnsupportedFormatError(
                path, f"unknown format {format!r}; known formats: {', '.join(sorted(registry))}"
            )
        return registry[format]
    suffix = path.suffix.lower()
    for reader in registry.values():
        if suffix in reader.suffixes:
            return reader
    try:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError as exc:
        raise FileReadError(path, f"cannot open: {exc.strerror or exc}") from exc
    for reader in registry.values():
        if reader.sniff is not None and reader.sniff(head):
            return reader
    known = ", ".join(sorted({s for r in registry.values() for s in r.suffixes}))
    raise UnsupportedFormatError(
        path, f"unrecognised file type {suffix or '(no suffix)'!r}; kinelab reads {known}"
    )


def load(
    path: str | os.PathLike[str], /, *, format: str | None = None, **options: Any
) -> xr.Dataset:
    """Read a motion-capture recording into a validated position dataset.

    Parameters
    ----------
    path : str or os.PathLike
        The recording: C3D, Qualisys TSV, Vicon Nexus CSV, TRC, BVH, MoCap Toolbox .mat
        or netCDF (see ``kinelab.io.readers()``).
    format : str, optional
        Force a format instead of choosing by suffix or content.
    **options
        Reader options (keyword only), e.g. ``zeros_are_missing=False`` for C3D or
        ``name="dance1"`` for a MoCap Toolbox file; unknown options are an error.

    Returns
    -------
    xarray.Dataset
        ``position(time, marker, axis)`` with attrs ``rate`` (Hz), ``units``, ``source``
        (the file name) and ``format``.

    Raises
    ------
    kinelab.FileReadError
        If the file is missing, empty, truncated, corrupt or of an unknown type; the
        message names the file and the problem. The file is only ever opened for reading.

    Examples
    --------
    The bundled sample (a synthetic dancer, 39 Plug-in Gait markers):

    >>> from pathlib import Path
    >>> import kinelab
    >>> sample = Path(kinelab.__file__).parents[1] / "data_samples" / "dancer_30s.c3d"
    >>> ds = load(sample)
    >>> ds.attrs["format"], ds.attrs["rate"], ds.attrs["units"], ds.sizes["marker"]
    ('c3d', 100.0, 'mm', 39)
    """
    path = Path(path)
    _check_input_file(path)
    reader = find_reader(path, format)
    unknown = sorted(set(options) - set(reader.options))
    if unknown:
        raise KinelabError(
            f"{str(path)!r}: unknown option(s) for the {reader.name} reader: {', '.join(unknown)}"
            f" (it accepts: {', '.join(reader.options) or 'none'})"
        )
    ds = reader.read(path, **options)
    # Readers set both; a netCDF file keeps the source and format it was saved with.
    if not ds.attrs.get("source"):
        ds.attrs["source"] = path.name
    ds.attrs.setdefault("format", reader.name)
    return validate_positions(ds)

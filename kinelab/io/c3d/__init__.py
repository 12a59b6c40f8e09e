"""C3D files: :mod:`~kinelab.io.c3d.reader` (read and write) on :mod:`~kinelab.io.c3d.decoder`.

The decoder parses the header and parameter section (bounds-checked) and decodes the
3-D points with numpy; the reader applies kinelab's data model and registers the format.
"""

from kinelab.io.c3d.reader import ENGINES, MAX_FRAMES, read_c3d, write_c3d

__all__ = ["read_c3d", "write_c3d", "MAX_FRAMES", "ENGINES"]

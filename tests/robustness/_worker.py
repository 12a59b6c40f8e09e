"""Child process that loads files for the robustness tests, isolated from pytest.

Readers built on C/C++ libraries (ezc3d for C3D, HDF5 for netCDF, scipy for MAT-files) could
crash the interpreter or hang on a hostile file; running them here lets the parent survive,
time each load out and report the input that did it. Protocol: one JSON request per line on
stdin (``{"path": ..., "options": {...}, "dump": optional .npy path}``), one JSON reply per
line on the protocol pipe (the original stdout; anything the libraries print goes to
stderr). A memory ceiling (RLIMIT_AS) makes a runaway allocation fail instead of swapping.

Run as ``python _worker.py [MAX_ADDRESS_SPACE_BYTES]``.
"""

from __future__ import annotations

import json
import os
import sys


def _serve() -> None:
    limit = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    if limit > 0:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    # The protocol gets the original stdout; stray prints by C libraries go to stderr.
    proto = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    os.dup2(2, 1)
    sys.stdout = sys.stderr

    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    import numpy as np

    import kinelab
    from kinelab.io import _builtin  # noqa: F401

    # Import costs paid once, before the first request: `import kinelab` is lazy, so the
    # first dataset pulls in xarray and pandas (seconds on a loaded machine), which would
    # otherwise count against the first file's time limit.
    kinelab.make_positions(np.zeros((2, 1, 3)), ["warm-up"], 100.0, units="mm")
    from tests.robustness._harness import load_outcome

    proto.write(json.dumps({"ready": True}) + "\n")
    for line in sys.stdin:
        if not line.strip():
            continue
        request = json.loads(line)
        outcome = load_outcome(
            request["path"], dump=request.get("dump"), **(request.get("options") or {})
        )
        proto.write(json.dumps(outcome.to_json()) + "\n")


if __name__ == "__main__":
    _serve()

"""Load a file and describe what happened, in this process or in an isolated worker.

:func:`load_outcome` runs :func:`kinelab.load` and returns an :class:`Outcome`: a clean
load (with the warnings it gave), a :class:`kinelab.KinelabError` (the promised clear
error), or anything else (a bug). Time and the Python-side memory peak (tracemalloc, which
numpy reports its buffers to) are measured. :class:`LoadWorker` does the same in a child
process (``_worker.py``) for the readers built on C/C++ libraries, so that a crash or a hang
becomes an outcome (``crash``/``timeout``) instead of killing the test run.

Used by the corpus and fuzz tests and by ``fuzz/run.py``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import selectors
import subprocess
import sys
import tempfile
import time
import traceback
import tracemalloc
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
WORKER = Path(__file__).with_name("_worker.py")

#: Suffixes whose readers run C/C++ code on the file's bytes (ezc3d, HDF5, scipy.io).
ISOLATED_SUFFIXES = {".c3d", ".nc", ".mat"}

#: Address-space ceiling of the worker: a reader that tries to allocate more fails fast.
WORKER_ADDRESS_SPACE = 3 << 30


@dataclass
class Outcome:
    """What loading one file did."""

    path: str
    kind: str  # "ok", "error" (KinelabError), "bug" (any other exception), "crash", "timeout"
    error_type: str = ""
    message: str = ""
    where: str = ""  # for bugs: the innermost traceback line ("file:line in function")
    tb: str = ""
    warnings: list[tuple[str, str]] = field(default_factory=list)
    seconds: float = 0.0
    peak_bytes: int = 0
    shape: list[int] | None = None
    markers: list[str] | None = None
    rate: float | None = None
    units: str | None = None
    digest: str = ""
    valid: bool = False
    invalid_reason: str = ""
    dataset: Any = None  # in-process loads only; never serialised

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out.pop("dataset")
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Outcome:
        data = dict(data)
        data["warnings"] = [tuple(w) for w in data.get("warnings", [])]
        return cls(**data)

    @property
    def kinelab_warnings(self) -> list[str]:
        return [msg for cat, msg in self.warnings if cat == "KinelabWarning"]

    def describe(self) -> str:
        """One paragraph for assertion messages."""
        text = f"{self.kind} on {self.path!r}"
        if self.error_type:
            text += f": {self.error_type}: {self.message}"
        if self.where:
            text += f" (at {self.where})"
        if self.kind == "ok":
            text += f": shape {self.shape}, units {self.units}, rate {self.rate}"
            if not self.valid:
                text += f", INVALID: {self.invalid_reason}"
        if self.warnings:
            text += f"; warnings: {self.warnings}"
        if self.tb:
            text += "\n" + self.tb
        return text


def position_digest(values: np.ndarray) -> str:
    """sha256 of a float array, with every NaN made the same NaN."""
    canonical = np.where(np.isnan(values), np.nan, values).astype("<f8")
    return hashlib.sha256(np.ascontiguousarray(canonical).tobytes()).hexdigest()


def sha256_file(path: str | os.PathLike[str]) -> str:
    """sha256 of a file's bytes (a directory hashes as its name)."""
    path = Path(path)
    if path.is_dir():
        return "dir:" + str(path)
    return hashlib.sha256(path.read_bytes()).hexdigest()


def load_outcome(
    path: str | os.PathLike[str], /, *, dump: str | None = None, **options: Any
) -> Outcome:
    """Run ``kinelab.load(path, **options)`` and describe the result (never raises)."""
    import kinelab
    from kinelab.model.contracts import validate_positions

    path = os.fspath(path)
    started_tracing = not tracemalloc.is_tracing()
    if started_tracing:
        tracemalloc.start()
    tracemalloc.reset_peak()
    base, _ = tracemalloc.get_traced_memory()
    t0 = time.perf_counter()
    out = Outcome(path=path, kind="ok")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ds = kinelab.load(path, **options)
        except kinelab.KinelabError as exc:
            out.kind, out.error_type, out.message = "error", type(exc).__name__, str(exc)
            ds = None
        except Exception as exc:  # a bug: kept with where it happened
            out.kind, out.error_type, out.message = "bug", type(exc).__name__, str(exc)
            frames = traceback.extract_tb(exc.__traceback__)
            if frames:
                last = frames[-1]
                out.where = f"{last.filename}:{last.lineno} in {last.name}"
            out.tb = "".join(traceback.format_exception(exc)[-12:])
            ds = None
    out.seconds = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    out.peak_bytes = max(0, peak - base)
    if started_tracing:
        tracemalloc.stop()
    out.warnings = [(w.category.__name__, str(w.message)) for w in caught]
    if ds is not None:
        out.dataset = ds
        try:
            validate_positions(ds)
            out.valid = True
        except Exception as exc:  # noqa: BLE001 - any failure is reported
            out.invalid_reason = f"{type(exc).__name__}: {exc}"
        try:
            values = np.asarray(ds["position"].values, dtype=np.float64)
            out.shape = list(values.shape)
            out.markers = [str(m) for m in ds["marker"].values]
            out.rate = float(ds.attrs.get("rate", float("nan")))
            out.units = str(ds.attrs.get("units"))
            out.digest = position_digest(values)
            if dump:
                np.save(dump, values)
        except Exception as exc:  # noqa: BLE001
            out.valid = False
            out.invalid_reason = f"cannot inspect the dataset: {type(exc).__name__}: {exc}"
    return out


def needs_isolation(path: str | os.PathLike[str], options: dict[str, Any] | None = None) -> bool:
    """Whether a load should run in the worker (a C/C++ reader will see the bytes)."""
    fmt = (options or {}).get("format")
    if fmt is not None:
        return fmt in ("c3d", "netcdf", "mocap_toolbox")
    return Path(path).suffix.lower() in ISOLATED_SUFFIXES


class LoadWorker:
    """A child process running :func:`load_outcome`; survives crashes and hangs.

    Parameters
    ----------
    timeout : float
        Default limit per load, s; past it the child is killed (outcome ``timeout``).
    address_space : int
        RLIMIT_AS of the child, bytes.
    """

    def __init__(self, timeout: float = 60.0, address_space: int = WORKER_ADDRESS_SPACE) -> None:
        self.timeout = timeout
        self.address_space = address_space
        self.proc: subprocess.Popen[bytes] | None = None
        self._buffer = b""
        self._stderr: Any = None
        self.restarts = 0
        self.loads = 0

    # -- process management
    def start(self) -> None:
        env = dict(os.environ)
        env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).strip(
            os.pathsep
        )
        self._stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [sys.executable, str(WORKER), str(self.address_space)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            env=env,
            cwd=str(ROOT),
        )
        self._buffer = b""
        reply = self._readline(time.monotonic() + 120.0)
        if reply is None or not json.loads(reply).get("ready"):
            tail = self._stderr_tail()
            self.close()
            raise RuntimeError(f"load worker did not start: {tail}")

    def close(self) -> None:
        if self.proc is not None:
            with contextlib.suppress(Exception):
                self.proc.stdin.close()
            with contextlib.suppress(Exception):
                self.proc.wait(timeout=5)
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
            with contextlib.suppress(Exception):
                self.proc.stdout.close()
            self.proc = None
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def __enter__(self) -> LoadWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _stderr_tail(self, n: int = 1500) -> str:
        if self._stderr is None:
            return ""
        self._stderr.seek(0, os.SEEK_END)
        size = self._stderr.tell()
        self._stderr.seek(max(0, size - n))
        return self._stderr.read().decode("utf-8", "replace")

    def _readline(self, deadline: float) -> bytes | None:
        assert self.proc is not None and self.proc.stdout is not None
        fd = self.proc.stdout.fileno()
        with selectors.DefaultSelector() as sel:
            sel.register(fd, selectors.EVENT_READ)
            while b"\n" not in self._buffer:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise TimeoutError
                if not sel.select(remaining):
                    continue
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    return None  # the child died
                self._buffer += chunk
        line, _, self._buffer = self._buffer.partition(b"\n")
        return line

    # -- loading
    def load(
        self,
        path: str | os.PathLike[str],
        *,
        options: dict[str, Any] | None = None,
        dump: str | None = None,
        timeout: float | None = None,
    ) -> Outcome:
        """Load ``path`` in the child; crashes and hangs become outcomes."""
        if self.proc is None or self.proc.poll() is not None:
            if self.proc is not None:
                self.close()
                self.restarts += 1
            self.start()
        assert self.proc is not None and self.proc.stdin is not None
        self.loads += 1
        request = {"path": os.fspath(path), "options": options or {}, "dump": dump}
        t0 = time.monotonic()
        limit = self.timeout if timeout is None else timeout
        try:
            self.proc.stdin.write((json.dumps(request) + "\n").encode())
            self.proc.stdin.flush()
            reply = self._readline(t0 + limit)
        except TimeoutError:
            self.proc.kill()
            self.proc.wait()
            self.close()
            return Outcome(
                path=os.fspath(path),
                kind="timeout",
                message=f"no answer within {limit:g} s",
                seconds=time.monotonic() - t0,
            )
        except BrokenPipeError:
            reply = None
        if reply is None:
            self.proc.wait()
            code = self.proc.returncode
            tail = self._stderr_tail()
            self.close()
            how = f"signal {-code}" if code is not None and code < 0 else f"exit status {code}"
            return Outcome(
                path=os.fspath(path),
                kind="crash",
                error_type="crash",
                message=f"the reader killed the process ({how})",
                tb=tail,
                seconds=time.monotonic() - t0,
            )
        return Outcome.from_json(json.loads(reply))


class Loader:
    """Load in-process, or in a shared :class:`LoadWorker` when the reader runs C code."""

    def __init__(self, timeout: float = 60.0) -> None:
        self.worker = LoadWorker(timeout=timeout)

    def load(
        self,
        path: str | os.PathLike[str],
        *,
        options: dict[str, Any] | None = None,
        dump: str | None = None,
    ) -> Outcome:
        if needs_isolation(path, options):
            return self.worker.load(path, options=options, dump=dump)
        return load_outcome(path, dump=dump, **(options or {}))

    def close(self) -> None:
        self.worker.close()

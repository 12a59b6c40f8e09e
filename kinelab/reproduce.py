"""Reproducible runs: custom rules named by import path, and runs repeated from params.json.

A pruning rule of your own is named on the command line as ``package.module:function``
(``kinelab segment trial.c3d --out out --rule myrules:keep_fast``; the current folder is
searched first, so ``myrules.py`` beside you works). ``params.json`` then records the rule's
import path (``rule_import``) and the SHA-256 of its source (``rule_source_sha256``), the
content of a joint mapping (``mapping``: name, joints and edges, not just a file name), and
every other setting, so ``kinelab segment --params out/params.json --out again`` repeats
the run (a warning says when the rule's source has changed since).
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import json
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from kinelab.errors import FileReadError, KinelabError, KinelabWarning

__all__ = ["import_rule", "rule_record", "options_from_params"]


def import_rule(spec: str, /) -> Callable:
    """The function named ``"package.module:function"`` (the current folder searched first).

    Parameters
    ----------
    spec : str
        ``module:function``; the function may be a dotted attribute (``module:Class.method``).

    Returns
    -------
    callable

    Raises
    ------
    kinelab.KinelabError
        If the module cannot be imported or has no such callable (one line).

    Examples
    --------
    >>> import_rule("kinelab.pruning:paper_rule").__name__
    'paper_rule'
    """
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise KinelabError(f"--rule {spec!r}: expected a rule name or package.module:function")
    added = os.getcwd() not in sys.path
    if added:
        sys.path.insert(0, os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # any import failure of the user's module: one line
        raise KinelabError(
            f"--rule {spec!r}: cannot import {module_name!r} ({type(exc).__name__}: {exc})"
        ) from exc
    finally:
        if added:
            sys.path.remove(os.getcwd())
    obj: Any = module
    for part in attr.split("."):
        obj = getattr(obj, part, None)
    if not callable(obj):
        raise KinelabError(f"--rule {spec!r}: {module_name!r} has no function {attr!r}")
    return obj


def rule_record(rule: Any, /) -> dict[str, Any]:
    """``rule_import`` and ``rule_source_sha256`` of a rule function ({} for a rule name).

    Parameters
    ----------
    rule : str or callable
        The rule as given to :func:`kinelab.segment`.

    Returns
    -------
    dict
        ``{"rule_import": "module:qualname", "rule_source_sha256": hex or None}``; None
        when the source cannot be read (a rule typed at an interactive prompt).

    Examples
    --------
    >>> from kinelab.pruning import paper_rule
    >>> rule_record(paper_rule)["rule_import"]
    'kinelab.pruning:paper_rule'
    >>> rule_record("paper")
    {}
    """
    if isinstance(rule, str) or not callable(rule):
        return {}
    module = getattr(rule, "__module__", None) or ""
    name = getattr(rule, "__qualname__", None) or getattr(rule, "__name__", "")
    return {"rule_import": f"{module}:{name}", "rule_source_sha256": _source_hash(rule)}


def _source_hash(func: Callable) -> str | None:
    try:
        source = inspect.getsource(func)
    except (OSError, TypeError):
        return None
    return hashlib.sha256(source.encode("utf-8")).hexdigest()


def options_from_params(path: str | os.PathLike[str], /) -> tuple[Path, dict[str, Any]]:
    """The input and :func:`kinelab.pipeline.segment_file` options of a recorded run.

    Parameters
    ----------
    path : str or os.PathLike
        A ``params.json`` written by ``kinelab segment``.

    Returns
    -------
    (pathlib.Path, dict)
        The recording it was made from and the options that repeat the run (the mapping's
        content as a dict, the rule imported from ``rule_import``).

    Raises
    ------
    kinelab.FileReadError
        If the file is not such a ``params.json``.

    Warns
    -----
    kinelab.KinelabWarning
        When the rule's source differs from the one recorded.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     params = Path(tmp) / "params.json"
    ...     _ = params.write_text(json.dumps({"input": "take.c3d", "rule": "paper",
    ...                                       "mapping": "vicon_pig", "cutoff": 6.0}))
    ...     source, options = options_from_params(params)
    >>> source.name, options["model"], options["rule"], options["cutoff"]
    ('take.c3d', 'vicon_pig', 'paper', 6.0)
    """
    path = Path(path)
    try:
        params = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise FileReadError(path, f"cannot read params: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise FileReadError(path, f"not valid JSON ({exc.msg} at line {exc.lineno})") from exc
    if not isinstance(params, dict) or "input" not in params or "rule" not in params:
        raise FileReadError(path, "not a params.json of `kinelab segment` (no input or rule)")
    rule: Any = params["rule"]
    if params.get("rule_import"):
        rule = import_rule(str(params["rule_import"]))
        recorded = params.get("rule_source_sha256")
        if recorded and _source_hash(rule) != recorded:
            warnings.warn(
                f"{str(path)!r}: the source of rule {params['rule_import']} has changed since "
                "this run (SHA-256 differs); the results may differ",
                KinelabWarning,
                stacklevel=2,
            )
    options: dict[str, Any] = {
        "model": params.get("mapping") or params.get("model", "auto"),
        "rule": rule,
    }
    for key in ("cutoff", "max_gap", "edges", "rest_speed", "min_distance", "level"):
        if params.get(key) is not None:  # absent: kinelab.segment's default
            options[key] = params[key]
    extrema = {k: v for k, v in (params.get("extrema") or {}).items() if v is not None}
    if extrema:  # the other settings of find_extrema, as used
        options["extrema"] = extrema
    for key in ("subject", "exclude", "include"):
        if params.get(key):
            options[key] = params[key]
    options.update(params.get("rule_params") or {})
    return Path(str(params["input"])), options

r"""Step 5 of the method: dependency pruning, dropping bells of one movement seen on two joints.

When the hand reaches, the wrist, elbow and shoulder move too; each shows a bell of its
own at about the same time. The pruning step keeps the bell of the joint that *drives* the
movement (the one that travels furthest) and marks the others dependent on it.

Pruning rules are plain callables registered by name, so a notebook widget can list them
(:func:`rules`) and a user can pass their own (:func:`prune` accepts a callable)::

    rule(bells, speed, /, *, skeleton=None, **params) -> pd.DataFrame

returning, indexed like ``bells``, a bool column ``kept`` and a str column ``dependent_on``
(the joint of the bell that won; ``""`` for kept bells).

Built-in rules
--------------
``"paper"`` (default)
    The published mutual-nearest-start rule on every pair of joints, with an overlap guard.
``"chain"``
    The same test, only between joints at most ``max_links`` links apart in the skeleton.
``"peak_speed"``
    Same pairing, but the bell with the lower peak speed is dependent.
``"none"``
    Keep every bell.

Notes
-----
**The pairing test.** For bells :math:`a_i` of joint A and :math:`b_j` of joint B, the pair
is a candidate when :math:`b_j`'s start is the nearest B start to :math:`a_i`'s start *and*
:math:`a_i`'s start is the nearest A start to :math:`b_j`'s (mutual nearest neighbours; on a
tie in |Δt| the earlier start is taken). Their overlap is
:math:`[t_0, t_1] = [\max(s_a, s_b), \min(e_a, e_b)]`; pairs with :math:`t_1 \le t_0` do not
overlap and are left alone. Otherwise each joint's speed is integrated over the overlap,
:math:`d_X = \int_{t_0}^{t_1} v_X\,dt` (trapezoid rule on the speed samples, NaN speed
counted as 0; the cumulative integral is interpolated linearly when :math:`t_0, t_1` fall
between samples), and the bell with the smaller :math:`d` is dependent on the other. On an
exact tie both are kept (nothing says which one drives).

Nearest starts are found per joint pair with :func:`numpy.searchsorted` on the sorted start
times, so a pair costs :math:`O((n_A + n_B)\log n)` and the whole step
:math:`O(J\,N \log N)` for :math:`N` bells on :math:`J` joints; there is no loop over bells.

**The overlap guard** (``min_overlap``, default 0.5). The literal rule compares distances
only over the overlap. When one bell starts a frame before the other ends, the overlap is
a single frame at the tail of one bell and the head of the other: on a real reach a 16 mm
elbow bell thus deleted a 579 mm hand reach, because the elbow was a little faster during
that one frame. The guard requires the overlap to last at least ``min_overlap`` times the
duration of the shorter bell before the pair is judged. With 0.5 the comparison covers at
least half of the shorter bell, i.e. mostly the bell itself rather than its tail; a
dependent joint's bell during a reach lies almost wholly inside the driving bell (fraction
near 1), while consecutive, distinct movements that merely touch have a fraction near 0,
so the result is insensitive to the exact value between about 0.2 and 0.8.
``min_overlap=0`` reproduces the published rule exactly (any overlap longer than zero).

**Many joints: simultaneous removal.** Every pair of joints considered by the rule is
judged on the *original* bells; afterwards every bell that lost at least one comparison is
removed at once. The result therefore does not depend on the order of joints or rows in
the input (removing bells as one goes would: after A removes B's bell, B could no longer
remove C's). A bell that lost to several joints records in ``dependent_on`` the winner
whose bell travelled furthest over their overlap (for ``"peak_speed"``: the fastest), ties
broken by joint name. Which joint pairs are considered: all pairs of distinct joints
(``"paper"``, ``"peak_speed"``), or pairs at most ``max_links`` links apart in the skeleton
(``"chain"``; joints absent from the skeleton are compared with nobody; skeleton joints
never observed — no finite speed — are bridged, so their neighbours count one link apart).

**Why a chain variant.** Comparing all pairs also deletes genuinely independent movements
that happen to start together, e.g. a head nod during a reach: the nod travels less than
the hand and is removed. Restricting the test to neighbours in the kinematic chain keeps
it, as only parent/child (``max_links=1``) or near relatives can drag each other along.
"""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Callable
from itertools import combinations
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from kinelab._checks import fraction, non_negative
from kinelab._params import jsonable, record_params
from kinelab.errors import KinelabError
from kinelab.model.contracts import PRUNE_COLUMNS, validate_bells, validate_speed
from kinelab.model.skeleton import Skeleton
from kinelab.settings import DEFAULTS

__all__ = [
    "prune",
    "register_rule",
    "rules",
    "rule_parameters",
    "resolve_rule",
    "bind_rule_params",
]


def __getattr__(name: str) -> Any:
    """``kinelab.pruning.BELL_COLUMNS``: deprecated, see ``kinelab.model.contracts``."""
    if name == "BELL_COLUMNS":
        warnings.warn(
            "kinelab.pruning.BELL_COLUMNS is deprecated: the columns prune needs are "
            "kinelab.model.contracts.PRUNE_COLUMNS (the bells schema is BELL_COLUMNS there)",
            DeprecationWarning,
            stacklevel=2,
        )
        return PRUNE_COLUMNS
    raise AttributeError(f"module 'kinelab.pruning' has no attribute {name!r}")


#: Default fraction of the shorter bell the overlap must cover (see module Notes).
DEFAULT_MIN_OVERLAP = DEFAULTS.min_overlap

Rule = Callable[..., pd.DataFrame]
_RULES: dict[str, Rule] = {}


# ------------------------------------------------------------------------------- registry
def register_rule(name: str, *, replace: bool = False) -> Callable[[Rule], Rule]:
    """Register a pruning rule under ``name`` (decorator).

    Parameters
    ----------
    name : str
        Name used with ``prune(..., rule=name)``.
    replace : bool, default False
        Allow replacing a rule already registered under ``name`` by a different function.
        Re-registering the same function (same module and qualified name, e.g. a notebook
        cell run twice) is always allowed.

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.

    Raises
    ------
    kinelab.KinelabError
        If ``name`` is empty or already taken by another function and ``replace`` is False.

    Examples
    --------
    >>> import pandas as pd
    >>> @register_rule("keep-fast", replace=True)
    ... def keep_fast(bells, speed, /, *, skeleton=None, threshold=0.5):
    ...     fast = bells["peak_speed"] >= threshold
    ...     return pd.DataFrame({"kept": fast, "dependent_on": ""}, index=bells.index)
    >>> "keep-fast" in rules()
    True
    """
    if not isinstance(name, str) or not name.strip():
        raise KinelabError(f"a pruning rule needs a non-empty name, got {name!r}")

    def decorate(func: Rule) -> Rule:
        if not callable(func):
            raise KinelabError(f"pruning rule {name!r} must be callable, got {type(func).__name__}")
        old = _RULES.get(name)
        if old is not None and not replace and _qualname(old) != _qualname(func):
            raise KinelabError(
                f"a pruning rule named {name!r} is already registered ({_qualname(old)}); "
                "pass replace=True to replace it"
            )
        _RULES[name] = func
        return func

    return decorate


def rules() -> dict[str, Rule]:
    """The registered pruning rules, ``{name: function}`` (a copy).

    Examples
    --------
    >>> {"paper", "chain", "peak_speed", "none"} <= set(rules())
    True
    """
    return dict(_RULES)


def rule_parameters(rule: str | Rule, /) -> dict[str, Any]:
    """The tunable parameters of a rule and their defaults (``skeleton`` excluded).

    Parameters
    ----------
    rule : str or callable
        A registered name or a rule function.

    Returns
    -------
    dict
        ``{parameter: default}``; a parameter without default maps to ``None``.

    Examples
    --------
    >>> rule_parameters("chain")
    {'max_links': 1, 'min_overlap': 0.5}
    """
    func, _ = resolve_rule(rule)
    return {
        p.name: (None if p.default is inspect.Parameter.empty else p.default)
        for p in _tunable(func)
    }


def _qualname(func: Callable) -> str:
    return f"{getattr(func, '__module__', '?')}.{getattr(func, '__qualname__', repr(func))}"


def resolve_rule(rule: str | Rule, /) -> tuple[Rule, str]:
    """The rule function and its name, from a registered name or a rule function.

    Parameters
    ----------
    rule : str or callable
        A name of :func:`rules` or a rule function.

    Returns
    -------
    tuple of (callable, str)
        The rule and its name (a function's ``__name__``).

    Raises
    ------
    kinelab.KinelabError
        For an unknown name or something that is neither a name nor callable.

    Examples
    --------
    >>> func, name = resolve_rule("paper")
    >>> name, func.__name__
    ('paper', 'paper_rule')
    """
    if isinstance(rule, str):
        if rule not in _RULES:
            raise KinelabError(
                f"unknown pruning rule {rule!r}; known rules: {', '.join(sorted(_RULES))}"
            )
        return _RULES[rule], rule
    if callable(rule):
        return rule, getattr(rule, "__name__", type(rule).__name__)
    raise KinelabError(
        f"rule must be a rule name or a callable, got {type(rule).__name__}; "
        f"known rules: {', '.join(sorted(_RULES))}"
    )


def _signature(func: Callable) -> inspect.Signature | None:
    try:
        return inspect.signature(func)
    except (TypeError, ValueError):  # some builtins / C callables
        return None


def _tunable(func: Callable) -> list[inspect.Parameter]:
    sig = _signature(func)
    if sig is None:
        return []
    kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    params = [p for p in sig.parameters.values() if p.kind in kinds and p.name != "skeleton"]
    # the first two positional parameters are (bells, speed)
    positional = [p for p in sig.parameters.values() if p.kind != inspect.Parameter.KEYWORD_ONLY]
    skip = {p.name for p in positional[:2]}
    return [p for p in params if p.name not in skip]


def _accepts(func: Callable, name: str) -> bool:
    sig = _signature(func)
    if sig is None:
        return True
    return name in sig.parameters or any(
        p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()
    )


def bind_rule_params(func: Rule, name: str, params: dict[str, Any], /) -> dict[str, Any]:
    """Check ``params`` against the rule's signature; return defaults + given values.

    Parameters
    ----------
    func : callable
        The rule function (see :func:`resolve_rule`).
    name : str
        Its name, for the messages.
    params : dict
        The parameters given for it.

    Returns
    -------
    dict
        Every tunable parameter with a default, updated with ``params`` (numpy scalars
        as Python numbers).

    Raises
    ------
    kinelab.KinelabError
        For a parameter the rule does not have, or a required one that is missing.

    Examples
    --------
    >>> func, name = resolve_rule("paper")
    >>> bind_rule_params(func, name, {})
    {'min_overlap': 0.5}
    """
    tunable = _tunable(func)
    known = {p.name for p in tunable}
    sig = _signature(func)
    var_kw = sig is None or any(
        p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()
    )
    unknown = sorted(set(params) - known)
    if unknown and not var_kw:
        raise KinelabError(
            f"pruning rule {name!r} has no parameter(s) {', '.join(unknown)}; "
            f"its parameters: {', '.join(sorted(known)) or 'none'}"
        )
    missing = [
        p.name for p in tunable if p.default is inspect.Parameter.empty and p.name not in params
    ]
    if missing:
        raise KinelabError(f"pruning rule {name!r} needs parameter(s) {', '.join(missing)}")
    used = {p.name: p.default for p in tunable if p.default is not inspect.Parameter.empty}
    used.update(params)
    return {k: jsonable(v) for k, v in used.items()}


# ------------------------------------------------------------------------------- prune
def prune(
    bells: pd.DataFrame,
    speed: xr.DataArray,
    /,
    *,
    rule: str | Rule = DEFAULTS.prune_rule,
    skeleton: Skeleton | None = None,
    **params: Any,
) -> pd.DataFrame:
    """Mark each bell kept or dependent on a bell of another joint.

    Parameters
    ----------
    bells : pandas.DataFrame
        One row per bell (stage 4, :func:`kinelab.bells.find_bells`): at least columns
        ``joint`` (str), ``start``, ``middle``, ``end`` (s), ``peak_speed`` (m/s) and
        ``distance`` (m). Not modified.
    speed : xarray.DataArray
        Joint speed on dims ``("time", "marker")`` in m/s (stage 2); must hold every joint
        named in ``bells``.
    rule : str or callable, default "paper"
        A registered rule name (see :func:`rules`) or a function with the rule signature
        ``rule(bells, speed, /, *, skeleton=None, **params) -> DataFrame``.
    skeleton : kinelab.model.skeleton.Skeleton, optional
        Parent → child links between joints; required by ``"chain"``.
    **params
        Parameters of the rule, e.g. ``min_overlap`` (fraction, 0–1) or ``max_links``
        (number of skeleton links); see :func:`rule_parameters`.

    Returns
    -------
    pandas.DataFrame
        ``bells`` (same index and columns) plus ``kept`` (bool) and ``dependent_on`` (str,
        ``""`` when kept). ``.attrs`` holds the input's attrs plus ``rule`` (the name, or
        the function's ``__name__``), ``rule_params`` (every parameter used, defaults
        included) and ``skeleton_edges`` (``["parent>child", ...]``, empty without skeleton).

    Raises
    ------
    kinelab.KinelabError
        For an unknown rule name (the known ones are listed), an unknown parameter, a bells
        table without the needed columns, a speed array without the bells' joints, or a
        rule whose result does not have the documented shape.

    Examples
    --------
    >>> import numpy as np, pandas as pd, xarray as xr
    >>> t = np.arange(200) / 100.0
    >>> hand = np.sin(np.pi * np.clip(t - 0.5, 0, 1)) * 0.6        # 1 s reach, ~0.38 m
    >>> elbow = 0.3 * np.sin(np.pi * np.clip(t - 0.52, 0, 1))      # dragged along
    >>> speed = xr.DataArray(np.c_[hand, elbow], dims=("time", "marker"),
    ...                      coords={"time": t, "marker": ["RHand", "RElbow"]})
    >>> bells = pd.DataFrame({"joint": ["RElbow", "RHand"], "start": [0.52, 0.5],
    ...                       "middle": [1.02, 1.0], "end": [1.52, 1.5],
    ...                       "peak_speed": [0.3, 0.6], "distance": [0.19, 0.38]})
    >>> out = prune(bells, speed)
    >>> out["kept"].tolist(), out["dependent_on"].tolist()
    ([False, True], ['RHand', ''])
    >>> out.attrs["rule"], out.attrs["rule_params"]
    ('paper', {'min_overlap': 0.5})
    """
    func, name = resolve_rule(rule)
    # its columns read without copying the attrs each time
    table = validate_bells(_bare(bells) if isinstance(bells, pd.DataFrame) else bells)
    validate_speed(speed)
    joints = sorted({str(j) for j in table["joint"]})
    absent = sorted(set(joints) - {str(m) for m in speed["marker"].values})
    if absent:
        raise KinelabError(f"speed has no data for joint(s) named in bells: {', '.join(absent)}")
    if skeleton is not None and not isinstance(skeleton, Skeleton):
        raise KinelabError(
            f"skeleton must be a kinelab.model.skeleton.Skeleton, got {type(skeleton).__name__}"
        )
    used = bind_rule_params(func, name, params)
    call_kw = dict(params)
    if _accepts(func, "skeleton"):
        call_kw["skeleton"] = skeleton
    result = func(bells.copy(), speed, **call_kw)
    kept, dependent_on = _check_result(result, bells, name)

    out = table.copy()
    out["kept"] = kept
    out["dependent_on"] = dependent_on
    out.attrs = dict(bells.attrs)
    return record_params(
        out,
        rule=name,
        rule_params=used,
        skeleton_edges=skeleton.to_attr() if skeleton is not None else [],
    )


def _bare(table: pd.DataFrame) -> pd.DataFrame:
    """``table``'s columns (shared, not copied) in a frame without its ``attrs``.

    pandas deep-copies a table's attrs into every column read from it and every copy of it;
    a bells table carries the extrema's per-joint settings, so reading a few columns cost
    more than the rule itself (1-min recording).
    """
    out = pd.DataFrame(table, copy=False)
    out.attrs = {}
    return out


def _check_result(result: Any, bells: pd.DataFrame, name: str) -> tuple[np.ndarray, np.ndarray]:
    where = f"pruning rule {name!r}"
    if not isinstance(result, pd.DataFrame):
        raise KinelabError(
            f"{where} returned {type(result).__name__}; expected a DataFrame with columns "
            "kept (bool) and dependent_on (str), indexed like bells"
        )
    result = _bare(result)
    missing = [c for c in ("kept", "dependent_on") if c not in result.columns]
    if missing:
        raise KinelabError(
            f"{where} returned no column(s) {', '.join(missing)} "
            f"(got {', '.join(map(str, result.columns)) or 'none'}); expected kept, dependent_on"
        )
    if len(result) != len(bells):
        raise KinelabError(f"{where} returned {len(result)} rows for {len(bells)} bells")
    if not result.index.equals(bells.index):
        if not (result.index.is_unique and set(result.index) == set(bells.index)):
            raise KinelabError(f"{where} returned rows not indexed like the bells table")
        result = result.reindex(bells.index)
    kept_raw = result["kept"]
    if kept_raw.dtype != bool:
        values = set(kept_raw.tolist())
        if not values <= {True, False}:  # 0/1 and numpy bools pass; NaN, "yes" do not
            raise KinelabError(f"{where} returned non-boolean 'kept' values")
    kept = kept_raw.to_numpy(dtype=bool)
    dep = result["dependent_on"].to_numpy(dtype=object)
    dep = np.array(
        ["" if (d is None or (isinstance(d, float) and np.isnan(d))) else d for d in dep],
        dtype=object,
    )
    if not all(isinstance(d, str) for d in dep):
        raise KinelabError(f"{where} returned non-string 'dependent_on' values")
    if any(k and d for k, d in zip(kept, dep, strict=True)):
        raise KinelabError(f"{where} marked a bell both kept and dependent on another joint")
    return kept, dep


# ------------------------------------------------------------------------------- engine
def _check_links(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise KinelabError(f"max_links must be an integer >= 1 (skeleton links), got {value!r}")
    return int(value)


def _nearest(sorted_values: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Index of the nearest value in ``sorted_values`` for each query (ties → the earlier)."""
    n = sorted_values.size
    idx = np.searchsorted(sorted_values, queries)
    left = np.clip(idx - 1, 0, n - 1)
    right = np.clip(idx, 0, n - 1)
    closer_right = np.abs(sorted_values[right] - queries) < np.abs(queries - sorted_values[left])
    return np.where(closer_right, right, left)


def _observed(speed: xr.DataArray) -> set[str]:
    """Joints of ``speed`` with at least one finite sample."""
    finite = np.isfinite(np.asarray(speed.values, dtype=float)).any(axis=0)
    return {str(m) for m, ok in zip(speed["marker"].values, finite, strict=True) if ok}


#: The error of the chain rule on joints without a skeleton (the "markers" model, a mapping
#: without "edges"): it would otherwise keep every bell, silently.
NO_SKELETON = (
    "the 'chain' rule needs a skeleton and these joints have none (joint model 'markers' or a "
    'mapping without "edges"); pass --joints a mapping with "edges" (see the README, '
    "'How --joints auto chooses the joint model') or use --rule lineage or --rule paper"
)


def _chain_pairs(
    joints: list[str], skeleton: Skeleton | None, max_links: int, speed: xr.DataArray
) -> list:
    if skeleton is None:
        raise KinelabError(
            "the 'chain' rule needs the skeleton (prune(..., skeleton=...)); "
            "segment() passes the one of the joint model"
        )
    if not skeleton.edges and len(joints) > 1:
        raise KinelabError(NO_SKELETON)
    present = _observed(speed) & set(skeleton.joints)
    pairs = []
    for i, a in enumerate(joints):
        links = skeleton.link_distances(a, present=present)
        for b in joints[i + 1 :]:
            n = links.get(b)
            if n is not None and 1 <= n <= max_links:
                pairs.append((a, b))
    return pairs


def _travelled(speed: xr.DataArray, joints: list[str]) -> Callable[..., np.ndarray]:
    """``travelled(joint, t0, t1)``: the distance (m) each joint covers from t0 to t1 (s).

    The speed integrated by the trapezoid rule as scipy.integrate.cumulative_trapezoid
    computes it (same operations, same order: bit-identical), without importing
    scipy.integrate (~0.5 s); missing speed counts as 0. Each joint's cumulative distance
    is one contiguous row (``numpy.interp`` reads it without a copy), computed in place.
    """
    time = np.asarray(speed["time"].values, dtype=float)
    names = [str(m) for m in speed["marker"].values]
    if len(set(names)) == len(names):  # columns by position: no xarray selection
        column_of = {name: i for i, name in enumerate(names)}
        # (joint, time) rows picked straight from speed()'s (joint-major) memory
        rows = np.asarray(speed.values, dtype=float).T[[column_of[j] for j in joints]]
    else:
        rows = np.asarray(speed.sel(marker=joints).values, dtype=float).T
    values = np.array(rows, order="C")  # a copy, written below
    values[np.isnan(values)] = 0.0
    cumulative = np.zeros_like(values)
    if time.size > 1:
        steps = cumulative[:, 1:]
        np.add(values[:, 1:], values[:, :-1], out=steps)
        np.multiply(np.diff(time), steps, out=steps)
        np.divide(steps, 2.0, out=steps)
        np.cumsum(steps, axis=1, out=steps)
    del values
    column = {j: i for i, j in enumerate(joints)}

    def travelled(joint: str, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
        c = cumulative[column[joint]]
        return np.interp(t1, time, c) - np.interp(t0, time, c)

    return travelled


def _verdicts(
    index: pd.Index,
    losers: list[np.ndarray],
    winners: list[np.ndarray],
    strength: list[np.ndarray],
) -> pd.DataFrame:
    """``kept``/``dependent_on`` of the bells: each loser depends on its strongest winner.

    ``losers`` are row positions, ``winners`` joint names, ``strength`` the winner's score
    (ties: the first winner by name).
    """
    n = len(index)
    kept = np.ones(n, dtype=bool)
    dependent_on = np.full(n, "", dtype=object)
    if losers:
        loser = np.concatenate(losers).astype(int)
        winner = np.concatenate(winners).astype(object)
        score = np.concatenate(strength).astype(float)
        if loser.size:
            # by loser, then strength (highest first), then winner's name; stable
            names, code = np.unique(winner, return_inverse=True)
            order = np.lexsort((code, -score, loser))
            first = order[np.concatenate(([True], loser[order][1:] != loser[order][:-1]))]
            kept[loser[first]] = False
            dependent_on[loser[first]] = names[code[first]]
    return pd.DataFrame({"kept": kept, "dependent_on": dependent_on}, index=index)


def _mutual_overlap(
    bells: pd.DataFrame,
    speed: xr.DataArray,
    pairs: list[tuple[str, str]],
    *,
    score: str,
    min_overlap: float,
) -> pd.DataFrame:
    """Judge mutual-nearest-start pairs of bells; remove every loser at once."""
    if len(bells) == 0 or not pairs:
        return _verdicts(bells.index, [], [], [])

    bells = _bare(bells)
    joint_col = bells["joint"].astype(str).to_numpy()
    starts = bells["start"].to_numpy(dtype=float)
    ends = bells["end"].to_numpy(dtype=float)
    peaks = bells["peak_speed"].to_numpy(dtype=float)

    # per joint: row positions sorted by (start, end)
    per_joint: dict[str, np.ndarray] = {}
    for joint in {a for p in pairs for a in p}:
        rows = np.flatnonzero(joint_col == joint)
        per_joint[joint] = rows[np.lexsort((ends[rows], starts[rows]))]

    if score == "distance":
        travelled = _travelled(speed, sorted(j for j in per_joint if per_joint[j].size))

    losers: list[np.ndarray] = []
    winners: list[np.ndarray] = []
    strength: list[np.ndarray] = []
    for a, b in pairs:
        ra, rb = per_joint[a], per_joint[b]
        if ra.size == 0 or rb.size == 0:
            continue
        sa, sb = starts[ra], starts[rb]
        nn_ab = _nearest(sb, sa)  # for each a: nearest b
        nn_ba = _nearest(sa, sb)  # for each b: nearest a
        ia = np.flatnonzero(nn_ba[nn_ab] == np.arange(ra.size))
        ib = nn_ab[ia]
        ga, gb = ra[ia], rb[ib]
        t0 = np.maximum(starts[ga], starts[gb])
        t1 = np.minimum(ends[ga], ends[gb])
        overlap = t1 - t0
        shorter = np.minimum(ends[ga] - starts[ga], ends[gb] - starts[gb])
        judged = (overlap > 0) & (overlap >= min_overlap * shorter)
        if not judged.any():
            continue
        ga, gb, t0, t1 = ga[judged], gb[judged], t0[judged], t1[judged]
        if score == "distance":
            va, vb = travelled(a, t0, t1), travelled(b, t0, t1)
        else:
            va, vb = peaks[ga], peaks[gb]
        a_loses = va < vb
        b_loses = vb < va
        losers += [ga[a_loses], gb[b_loses]]
        winners += [
            np.full(a_loses.sum(), b, dtype=object),
            np.full(b_loses.sum(), a, dtype=object),
        ]
        strength += [vb[a_loses], va[b_loses]]

    return _verdicts(bells.index, losers, winners, strength)


def _joints(bells: pd.DataFrame) -> list[str]:
    return sorted({str(j) for j in _bare(bells)["joint"]})


# ------------------------------------------------------------------------------- rules
@register_rule("paper")
def paper_rule(
    bells: pd.DataFrame,
    speed: xr.DataArray,
    /,
    *,
    skeleton: Skeleton | None = None,
    min_overlap: float = DEFAULT_MIN_OVERLAP,
) -> pd.DataFrame:
    """The published rule on every pair of joints: shorter overlap distance is dependent.

    Parameters
    ----------
    bells : pandas.DataFrame
        Bells table (columns joint, start, end in s, ...).
    speed : xarray.DataArray
        Speed in m/s on dims ``("time", "marker")``.
    skeleton : Skeleton, optional
        Ignored (all joint pairs are compared).
    min_overlap : float, default 0.5
        Fraction (0–1) of the shorter bell's duration the overlap must cover for the pair
        to be judged; 0 = the literal published rule (any overlap longer than zero).

    Returns
    -------
    pandas.DataFrame
        Columns ``kept``, ``dependent_on``, indexed like ``bells``.

    Notes
    -----
    See the module documentation: mutual nearest starts, overlap distance by the trapezoid
    rule, simultaneous removal.
    """
    min_overlap = fraction(min_overlap, "min_overlap")
    pairs = list(combinations(_joints(bells), 2))
    return _mutual_overlap(bells, speed, pairs, score="distance", min_overlap=min_overlap)


@register_rule("chain")
def chain_rule(
    bells: pd.DataFrame,
    speed: xr.DataArray,
    /,
    *,
    skeleton: Skeleton | None = None,
    max_links: int = DEFAULTS.max_links,
    min_overlap: float = DEFAULT_MIN_OVERLAP,
) -> pd.DataFrame:
    """The paper's test, only between joints close in the kinematic chain.

    Parameters
    ----------
    bells : pandas.DataFrame
        Bells table (columns joint, start, end in s, ...).
    speed : xarray.DataArray
        Speed in m/s on dims ``("time", "marker")``.
    skeleton : Skeleton
        Parent → child links (required).
    max_links : int, default 1
        Compare joints at most this many skeleton links apart (1 = parent/child, 2 adds
        grandparents and siblings, ...).
    min_overlap : float, default 0.5
        As in ``"paper"``.

    Returns
    -------
    pandas.DataFrame
        Columns ``kept``, ``dependent_on``, indexed like ``bells``.

    Notes
    -----
    Joints not in the skeleton are compared with no one, so their bells are all kept.
    Links are counted over joints that were observed: a joint of the skeleton without a
    single finite speed sample (marker lost for the whole trial, or absent from ``speed``)
    is bridged, so its parent and child count as one link apart — the treatment
    :func:`kinelab.joint_centres.joint_centres` gives to joints it cannot compute. A
    still joint (finite, small speed) is observed and is not bridged.
    """
    min_overlap = fraction(min_overlap, "min_overlap")
    pairs = _chain_pairs(_joints(bells), skeleton, _check_links(max_links), speed)
    return _mutual_overlap(bells, speed, pairs, score="distance", min_overlap=min_overlap)


@register_rule("peak_speed")
def peak_speed_rule(
    bells: pd.DataFrame,
    speed: xr.DataArray,
    /,
    *,
    skeleton: Skeleton | None = None,
    min_overlap: float = DEFAULT_MIN_OVERLAP,
    max_links: int | None = None,
) -> pd.DataFrame:
    """Same pairing as ``"paper"``, but the bell with the lower peak speed is dependent.

    Peak speed does not depend on where the overlap falls, so a one-frame overlap cannot
    flip the verdict as it can for the overlap distance; it favours short fast flicks over
    long slow movements, though.

    Parameters
    ----------
    bells : pandas.DataFrame
        Bells table (columns joint, start, end in s, peak_speed in m/s, ...).
    speed : xarray.DataArray
        Speed in m/s (only its joints are checked).
    skeleton : Skeleton, optional
        Required when ``max_links`` is given.
    min_overlap : float, default 0.5
        As in ``"paper"``.
    max_links : int, optional
        When given, compare only joints at most this many skeleton links apart.

    Returns
    -------
    pandas.DataFrame
        Columns ``kept``, ``dependent_on``, indexed like ``bells``.
    """
    min_overlap = fraction(min_overlap, "min_overlap")
    joints = _joints(bells)
    if max_links is None:
        pairs = list(combinations(joints, 2))
    else:
        pairs = _chain_pairs(joints, skeleton, _check_links(max_links), speed)
    return _mutual_overlap(bells, speed, pairs, score="peak", min_overlap=min_overlap)


@register_rule("none")
def keep_all(
    bells: pd.DataFrame, speed: xr.DataArray, /, *, skeleton: Skeleton | None = None
) -> pd.DataFrame:
    """Keep every bell (no pruning).

    Parameters
    ----------
    bells : pandas.DataFrame
        Bells table.
    speed : xarray.DataArray
        Unused.
    skeleton : Skeleton, optional
        Unused.

    Returns
    -------
    pandas.DataFrame
        ``kept`` all True, ``dependent_on`` all ``""``.
    """
    return pd.DataFrame(
        {"kept": np.ones(len(bells), dtype=bool), "dependent_on": np.full(len(bells), "", object)},
        index=bells.index,
    )


# ------------------------------------------------------------------------------- lineage
def _covered(starts: np.ndarray, ends: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Time (s) within each ``[t0, t1]`` covered by the union of intervals ``[starts, ends]``."""
    order = np.argsort(starts, kind="mergesort")
    s, e = starts[order], np.maximum.accumulate(ends[order])
    new = np.concatenate(([True], s[1:] > e[:-1]))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:] - 1, [s.size - 1]))
    s, e = s[first], e[last]
    knots = np.column_stack([s, e]).ravel()
    cum = np.column_stack([np.zeros_like(s), e - s]).ravel()
    cum = np.cumsum(cum)
    return np.interp(t1, knots, cum) - np.interp(t0, knots, cum)


def _lineage_pairs(joints: list[str], skeleton: Skeleton | None) -> list[tuple[str, str, bool]]:
    """``(a, b, lineal)`` pairs of ``joints``: ``lineal`` when ``a`` is an ancestor of ``b``.

    Pairs of a joint the skeleton does not name with every other joint are not lineal
    (``a < b`` by name).
    """
    if skeleton is None:
        raise KinelabError(
            "the 'lineage' rule needs the skeleton (prune(..., skeleton=...)); "
            "segment() passes the one of the joint model"
        )
    parent = {c: p for p, c in skeleton.edges}
    present = set(joints)
    linked = set(skeleton.joints)
    pairs = set()
    for j in joints:
        seen = set()
        a = parent.get(j)
        while a is not None and a not in seen:
            seen.add(a)
            if a in present:
                pairs.add((a, j, True))
            a = parent.get(a)
        if j not in linked:  # no lineage known: compared with every joint, as in "paper"
            pairs |= {(min(j, k), max(j, k), False) for k in joints if k != j}
    return sorted(pairs)


@register_rule("lineage")
def lineage_rule(
    bells: pd.DataFrame,
    speed: xr.DataArray,
    /,
    *,
    skeleton: Skeleton | None = None,
    min_overlap: float = DEFAULT_MIN_OVERLAP,
    distal_margin: float = DEFAULTS.distal_margin,
) -> pd.DataFrame:
    """A bell is dependent on a movement of its own limb that travels farther.

    Parameters
    ----------
    bells : pandas.DataFrame
        Bells table (columns joint, start, middle, end in s, ...).
    speed : xarray.DataArray
        Speed in m/s on dims ``("time", "marker")``.
    skeleton : Skeleton
        Parent → child links (required).
    min_overlap : float, default 0.5
        Fraction (0-1) of the bell's own duration that the other bell must cover.
    distal_margin : float, default 0.25
        How much farther (fraction, >= 0) an ancestor must travel than its descendant to
        take a movement from it: a descendant (the hand) is dependent on its ancestor (the
        elbow) only when the ancestor travels more than ``1 + distal_margin`` times as far;
        otherwise the ancestor's bell is the dependent one. 0 is the paper's comparison.

    Returns
    -------
    pandas.DataFrame
        Columns ``kept``, ``dependent_on``, indexed like ``bells``.

    Notes
    -----
    Only joints on one line of descent are compared: a joint and its ancestors and
    descendants in the skeleton (RElbow with RShoulder, Neck, Thorax, Pelvis, RWrist,
    RHand), never siblings or cousins (Head and RHand share the ancestor Neck but neither
    descends from the other). A joint the skeleton does not name (no lineage known, e.g.
    ``model="markers"``) is compared with every other joint, as by ``"paper"``. For each
    such pair and each bell *b* of one joint: when the
    other joint's bells cover at least ``min_overlap`` of *b*'s span (the other joint is
    moving too) and the other joint travels farther over *b*'s span (∫ speed dt), *b* is
    dependent on it, except that between an ancestor and its descendant a near tie goes
    to the descendant (``distal_margin``). Every bell is judged
    against its rivals on the original table and the losers are removed at once.

    Why the margin: when the elbow and the hand travel about as far, the forearm is
    carried and the measured distances differ by noise (at 0.5-1 mm marker noise and
    2-6 cm reaches, by 10-20 %), so the plain comparison hands about half of such reaches
    to the elbow. The end effector is what goal-directed movements are planned for (its
    path is straight and its speed bell-shaped, Morasso 1981; Flash & Hogan 1985), so a
    tie is read as the hand's movement; an elbow that moves on its own (the hand stays
    put) still travels far more than the hand and keeps its bell.

    Unlike the mutual-nearest-start pairing of ``"paper"``, a bell need not start near
    its rival, nor match it one to one: two elbow bells inside one hand reach are both
    judged (and removed), and an elbow bell spanning two hand bells too; and a
    head nod during a reach is not compared with the hand at all (kept) -- the two
    failures of the paper's rule that the synthetic families of
    :mod:`kinelab.synthetic.families` measure (``benchmarks/bench_accuracy.py``).

    Examples
    --------
    >>> import numpy as np, pandas as pd, xarray as xr
    >>> from kinelab.model.skeleton import Skeleton
    >>> t = np.arange(200) / 100.0
    >>> hand = np.sin(np.pi * np.clip(t - 0.5, 0, 1)) * 0.6
    >>> elbow = 0.3 * np.sin(np.pi * np.clip(t - 0.52, 0, 1))
    >>> head = 0.2 * np.sin(np.pi * np.clip(t - 0.6, 0, 0.5) / 0.5)
    >>> speed = xr.DataArray(np.c_[hand, elbow, head], dims=("time", "marker"),
    ...                      coords={"time": t, "marker": ["RHand", "RElbow", "Head"]})
    >>> bells = pd.DataFrame({"joint": ["RElbow", "RHand", "Head"],
    ...                       "start": [0.52, 0.5, 0.6], "middle": [1.02, 1.0, 0.85],
    ...                       "end": [1.52, 1.5, 1.1], "peak_speed": [0.3, 0.6, 0.2],
    ...                       "distance": [0.19, 0.38, 0.06]})
    >>> sk = Skeleton([("Neck", "Head"), ("Neck", "RElbow"), ("RElbow", "RHand")])
    >>> lineage_rule(bells, speed, skeleton=sk)["kept"].tolist()
    [False, True, True]
    """
    min_overlap = fraction(min_overlap, "min_overlap")
    distal_margin = non_negative(distal_margin, "distal_margin")
    pairs = _lineage_pairs(_joints(bells), skeleton)
    if len(bells) == 0 or not pairs:
        return _verdicts(bells.index, [], [], [])
    bells = _bare(bells)
    joint_col = bells["joint"].astype(str).to_numpy()
    starts = bells["start"].to_numpy(dtype=float)
    ends = bells["end"].to_numpy(dtype=float)
    involved = sorted({j for p in pairs for j in p[:2]})
    travelled = _travelled(speed, involved)
    rows = {j: np.flatnonzero(joint_col == j) for j in involved}
    for j in rows:
        rows[j] = rows[j][np.argsort(starts[rows[j]], kind="mergesort")]

    # Every (bell's joint, other joint) direction judged, grouped by the other joint: its
    # coverage and its distance over all the bells it is compared with in one call each,
    # and each joint's own distance over its bells once (numpy.interp is elementwise, so
    # the values are those of one call per pair).
    sides: dict[str, list[tuple[str, float, float]]] = {}
    for a, b, lineal in pairs:
        # Between an ancestor (a) and its descendant (b) the descendant's distance
        # counts 1 + distal_margin times: a near tie goes to the descendant.
        boost = 1.0 + distal_margin if lineal else 1.0
        for me, other, mine_w, other_w in ((a, b, 1.0, boost), (b, a, boost, 1.0)):
            if rows[me].size and rows[other].size:
                sides.setdefault(other, []).append((me, mine_w, other_w))
    own = {
        j: travelled(j, starts[rows[j]], ends[rows[j]])
        for j in sorted({me for group in sides.values() for me, _, _ in group})
    }
    losers, winners, strength = [], [], []
    for other, group in sides.items():
        mine = np.concatenate([rows[me] for me, _, _ in group])
        t0, t1 = starts[mine], ends[mine]
        covered = _covered(starts[rows[other]], ends[rows[other]], t0, t1)
        ok = (t1 > t0) & (covered >= min_overlap * (t1 - t0))
        if not ok.any():
            continue
        d_other = travelled(other, t0, t1)
        d_me = np.concatenate([own[me] for me, _, _ in group])
        w_me = np.concatenate([np.full(rows[me].size, w) for me, w, _ in group])
        w_other = np.concatenate([np.full(rows[me].size, w) for me, _, w in group])
        lose = ok & (d_me * w_me < d_other * w_other)
        losers.append(mine[lose])
        winners.append(np.full(int(lose.sum()), other, dtype=object))
        strength.append(d_other[lose])
    return _verdicts(bells.index, losers, winners, strength)

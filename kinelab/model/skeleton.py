"""The skeleton: parent → child links between joints, for drawing and kinematic-chain rules."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

__all__ = ["Skeleton", "bridge_edges"]


@dataclass(frozen=True)
class Skeleton:
    """Parent → child edges between named joints (a forest: several roots allowed).

    Parameters
    ----------
    edges : iterable of (str, str)
        ``(parent, child)`` pairs, e.g. ``("RShoulder", "RElbow")``.

    Examples
    --------
    >>> sk = Skeleton([("RShoulder", "RElbow"), ("RElbow", "RWrist")])
    >>> sk.link_distance("RShoulder", "RWrist")
    2
    >>> sk.children("RElbow")
    ('RWrist',)
    """

    edges: tuple[tuple[str, str], ...]
    _adjacent: dict[str, tuple[str, ...]] = field(init=False, repr=False, compare=False)

    def __init__(self, edges: Iterable[tuple[str, str]] = ()) -> None:
        clean = tuple((str(p), str(c)) for p, c in edges)
        object.__setattr__(self, "edges", clean)
        adjacent: dict[str, list[str]] = {}
        for parent, child in clean:
            adjacent.setdefault(parent, []).append(child)
            adjacent.setdefault(child, []).append(parent)
        object.__setattr__(self, "_adjacent", {k: tuple(v) for k, v in adjacent.items()})

    @property
    def joints(self) -> tuple[str, ...]:
        """Every joint named in an edge, in first-seen order."""
        seen: dict[str, None] = {}
        for parent, child in self.edges:
            seen.setdefault(parent, None)
            seen.setdefault(child, None)
        return tuple(seen)

    def children(self, joint: str) -> tuple[str, ...]:
        """Direct children of ``joint``."""
        return tuple(c for p, c in self.edges if p == joint)

    def parent(self, joint: str) -> str | None:
        """The parent of ``joint`` (None for a root or an unknown joint)."""
        for p, c in self.edges:
            if c == joint:
                return p
        return None

    def link_distance(self, a: str, b: str) -> int | None:
        """Number of links on the path between two joints; None when not connected.

        Parameters
        ----------
        a, b : str
            Joint names.

        Returns
        -------
        int or None
            0 when ``a == b``, 1 for parent/child, 2 for grandparent or siblings, ...
        """
        if a == b:
            return 0
        if a not in self._adjacent or b not in self._adjacent:
            return None
        return self.link_distances(a).get(b)

    def link_distances(self, source: str, /, *, present: set[str] | None = None) -> dict[str, int]:
        """Links from ``source`` to every joint it is connected to.

        Parameters
        ----------
        source : str
            A joint name.
        present : set of str, optional
            The joints that count: stepping onto a joint outside it costs no link (an
            absent joint is bridged), so RElbow–RHand counts 1 link when the RWrist between
            them was never observed. Default: every joint counts.

        Returns
        -------
        dict
            Joint → links (``source`` → 0); joints not connected to ``source`` are absent.

        Examples
        --------
        >>> sk = Skeleton([("RShoulder", "RElbow"), ("RElbow", "RWrist"), ("RWrist", "RHand")])
        >>> sk.link_distances("RElbow")
        {'RElbow': 0, 'RShoulder': 1, 'RWrist': 1, 'RHand': 2}
        >>> sk.link_distances("RElbow", present={"RElbow", "RHand"})["RHand"]
        1
        """
        # a 0-1 breadth-first search: a present joint costs one link, an absent one none
        best = {source: 0}
        queue = deque([source])
        while queue:
            node = queue.popleft()
            for nxt in self._adjacent.get(node, ()):
                counts = present is None or nxt in present
                cost = best[node] + (1 if counts else 0)
                if cost < best.get(nxt, cost + 1):
                    best[nxt] = cost
                    if counts:
                        queue.append(nxt)
                    else:
                        queue.appendleft(nxt)
        return best

    def restrict(self, joints: Iterable[str]) -> Skeleton:
        """The edges whose two ends are both in ``joints``."""
        keep = set(joints)
        return Skeleton((p, c) for p, c in self.edges if p in keep and c in keep)

    def to_attr(self) -> list[str]:
        """Edges as ``["parent>child", ...]`` (netCDF-friendly attribute)."""
        return [f"{p}>{c}" for p, c in self.edges]

    @classmethod
    def from_attr(cls, value: Iterable[str] | str) -> Skeleton:
        """Inverse of :meth:`to_attr`."""
        items = [value] if isinstance(value, str) else list(value)
        pairs = (item.split(">", 1) for item in items if ">" in item)
        return cls((parent, child) for parent, child in pairs)


def bridge_edges(edges: Sequence[tuple[str, str]], keep: set[str]) -> list[tuple[str, str]]:
    """Edges among ``keep``; an absent joint's present parent adopts its present descendants.

    Parameters
    ----------
    edges : sequence of (str, str)
        Parent → child pairs (a forest).
    keep : set of str
        The joints present.

    Returns
    -------
    list of (str, str)
        In the order of ``edges``, each edge once.

    Examples
    --------
    >>> bridge_edges([("A", "B"), ("B", "C"), ("C", "D")], {"A", "D"})
    [('A', 'D')]
    """
    children: dict[str, list[str]] = {}
    for parent, child in edges:
        children.setdefault(parent, []).append(child)
    out: list[tuple[str, str]] = []
    for parent, first in edges:  # the original order is kept
        if parent not in keep:
            continue
        queue, seen = [first], {parent}
        while queue:
            child = queue.pop(0)
            if child in seen:
                continue
            seen.add(child)
            if child in keep:
                out.append((parent, child))
            else:
                queue[0:0] = children.get(child, [])
    return list(dict.fromkeys(out))

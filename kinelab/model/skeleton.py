"""The skeleton: parent → child links between joints, for drawing and kinematic-chain rules."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field

__all__ = ["Skeleton"]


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
        frontier = deque([(a, 0)])
        seen = {a}
        while frontier:
            node, depth = frontier.popleft()
            for nxt in self._adjacent[node]:
                if nxt == b:
                    return depth + 1
                if nxt not in seen:
                    seen.add(nxt)
                    frontier.append((nxt, depth + 1))
        return None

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
        return cls(tuple(item.split(">", 1)) for item in items if ">" in item)  # type: ignore[misc]

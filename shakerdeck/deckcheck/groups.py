"""Which atoms a LAMMPS group holds, as far as a deck says, so that rules can ask whether two groups overlap.

Atoms are sorted into cells: one per atom type and per combination of the regions that ``group ID region``
commands select by (each such command is its own region bit, since atoms move between commands). A group is a
set of cells (``mask``, a bit field) when the deck makes that possible (``type``, ``region``, ``union``,
``intersect``, ``subtract``, ``empty``, ``all``), else unknown. Besides cells, each group version remembers
which groups it surely lies within and which it surely shares no atom with (``subtract``), which decides some
overlaps of unknown groups too.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field

MAX_REGION_BITS = 10
MAX_RANGE = 1000  # a type range wider than this is left undecided
_COMPARISONS = {
    "<": lambda t, v: t < v[0],
    "<=": lambda t, v: t <= v[0],
    ">": lambda t, v: t > v[0],
    ">=": lambda t, v: t >= v[0],
    "==": lambda t, v: t == v[0],
    "!=": lambda t, v: t != v[0],
    "<>": lambda t, v: v[0] <= t <= v[-1],
}


def type_list(words: tuple[str, ...], ntypes: int | None) -> frozenset[int] | None:
    """Atom types named by ``group ID type ...`` arguments (``1 2``, ``1*3``, ``2*``, ``1:3``, ``<> 1 3``, ``< 3``).

    ``None`` where they cannot be decided (variables, an open range without a known number of types).
    """
    if not words:
        return frozenset()
    if words[0] in _COMPARISONS:
        try:
            vals = [int(w) for w in words[1:]]
        except ValueError:
            return None
        if not vals or ntypes is None or ntypes > MAX_RANGE:
            return None
        return frozenset(t for t in range(1, ntypes + 1) if _COMPARISONS[words[0]](t, vals))
    out: set[int] = set()
    for w in words:
        m = re.fullmatch(r"(\d*)[*:](\d*)(?::\d+)?", w)
        try:
            if m:
                lo = int(m.group(1)) if m.group(1) else 1
                if not m.group(2) and ntypes is None:
                    return None
                hi = int(m.group(2)) if m.group(2) else int(ntypes or lo)
                if hi - lo > MAX_RANGE:
                    return None
                out.update(range(lo, hi + 1))
            else:
                out.add(int(w))
        except ValueError:
            return None
    return frozenset(out)


@dataclass(frozen=True)
class Group:
    """One version of a group (a group command that adds atoms makes a new version).

    Attributes
    ----------
    token
        Unique id of this version (``0`` is ``all``).
    mask
        The cells it holds, ``None`` if unknown.
    within
        Tokens of the versions it surely lies within (itself and ``all`` included).
    outside
        Tokens of the versions it surely shares no atom with.
    """

    token: int
    mask: int | None
    within: frozenset[int]
    outside: frozenset[int] = frozenset()


@dataclass
class Groups:
    """The groups a deck defines, updated command by command.

    Parameters
    ----------
    region_bits
        How many ``group ID region`` commands the whole deck has (each gets a cell bit, at most
        :data:`MAX_REGION_BITS`).
    """

    region_bits: int = 0
    ntypes: int | None = None
    current: dict[str, Group] = field(default_factory=dict)
    _tokens: itertools.count = field(default_factory=lambda: itertools.count(1))
    _regions_seen: int = 0
    _frozen_ntypes: int | None = None

    # -- cells --------------------------------------------------------------------------------------------
    @property
    def _bits(self) -> int:
        return min(self.region_bits, MAX_REGION_BITS)

    def _types(self) -> int:
        """Types the cells distinguish: fixed the first time a group needs them (one pseudo-type if unknown)."""
        if self._frozen_ntypes is None:
            self._frozen_ntypes = self.ntypes or 0
        return self._frozen_ntypes

    def _slab(self, t: int) -> int:
        """Cells of atom type ``t`` (1-based; 0 is the pseudo-type when the number of types is unknown)."""
        width = 1 << self._bits
        return ((1 << width) - 1) << (max(t - 1, 0) * width)

    def _full(self) -> int:
        return (1 << ((1 << self._bits) * max(self._types(), 1))) - 1

    def _region_mask(self, bit: int) -> int:
        width = 1 << self._bits
        one_type = sum(1 << c for c in range(width) if c >> bit & 1)
        return sum(one_type << (k * width) for k in range(max(self._types(), 1)))

    # -- definitions --------------------------------------------------------------------------------------
    def get(self, name: str) -> Group | None:
        """The current version of group ``name`` (``None`` if the deck has not defined it)."""
        if name == "all":
            return Group(0, self._full(), frozenset({0}))
        return self.current.get(name)

    def unknown(self) -> Group:
        """A new group version whose atoms the deck does not tell."""
        return self._new(None)

    def _new(
        self, mask: int | None, within: frozenset[int] = frozenset(), outside: frozenset[int] = frozenset()
    ) -> Group:
        token = next(self._tokens)
        return Group(token, mask, within | {token, 0}, outside)

    def define(self, words: tuple[str, ...]) -> None:
        """Apply one ``group ID STYLE ARGS`` command."""
        if len(words) < 3:
            return
        gid, style, args = words[1], words[2], words[3:]
        bit = None
        if style == "region":
            bit, self._regions_seen = self._regions_seen, self._regions_seen + 1
        if gid == "all":
            return
        if style == "delete":
            self.current.pop(gid, None)
            return
        if style == "clear":
            self.current[gid] = self._new(0)
            return
        new = self._style(style, args, bit)
        old = self.current.get(gid)
        self.current[gid] = new if old is None else self._union([old, new])

    def _style(self, style: str, args: tuple[str, ...], bit: int | None) -> Group:
        if style == "empty":
            return self._new(0)
        if style == "type":
            types = type_list(args, self.ntypes) if self._types() else None
            if types is None or any(t < 1 or t > self._types() for t in types):
                return self._new(None)
            return self._new(sum((self._slab(t) for t in types), 0))
        if bit is not None:
            return self._new(self._region_mask(bit) if bit < self._bits else None)
        members = [self.get(a) for a in args]
        if style in ("union", "intersect", "subtract") and members and all(m is not None for m in members):
            known = [m for m in members if m is not None]
            return {"union": self._union, "intersect": self._intersect, "subtract": self._subtract}[style](known)
        return self._new(None)

    def _union(self, parts: list[Group]) -> Group:
        masks = [p.mask for p in parts]
        mask = None if None in masks else sum_or(masks)
        return self._new(
            mask,
            frozenset.intersection(*(p.within for p in parts)),
            frozenset.intersection(*(p.outside for p in parts)),
        )

    def _intersect(self, parts: list[Group]) -> Group:
        masks = [p.mask for p in parts]
        mask = None if None in masks else and_all(masks, self._full())
        return self._new(
            mask, frozenset().union(*(p.within for p in parts)), frozenset().union(*(p.outside for p in parts))
        )

    def _subtract(self, parts: list[Group]) -> Group:
        first, rest = parts[0], parts[1:]
        masks = [p.mask for p in rest]
        mask = None if first.mask is None or None in masks else first.mask & ~sum_or(masks) & self._full()
        return self._new(mask, first.within, first.outside | {p.token for p in rest})

    # -- questions ----------------------------------------------------------------------------------------
    def overlap(self, a: Group, b: Group) -> bool | None:
        """Whether groups ``a`` and ``b`` share atoms: ``True``/``False`` where the deck decides it, else ``None``.

        Groups that fixes act on are taken to be non-empty, so a group lying within another overlaps it.
        """
        if a.outside & b.within or b.outside & a.within:
            return False
        if a.mask is not None and b.mask is not None:
            both = a.mask & b.mask
            if both == 0:
                return False
            if both in (a.mask, b.mask):
                return True
            if self._types() and any(both & self._slab(t) == self._slab(t) for t in range(1, self._types() + 1)):
                return True
        if a.token in b.within or b.token in a.within:
            return True
        return None

    def types_of(self, group: Group) -> frozenset[int] | None:
        """The atom types that make up ``group`` when it is exactly a set of whole types, else ``None``."""
        if group.mask is None or not self._types():
            return None
        out = set()
        for t in range(1, self._types() + 1):
            part = group.mask & self._slab(t)
            if part == self._slab(t):
                out.add(t)
            elif part:
                return None
        return frozenset(out)


def sum_or(masks: list[int | None]) -> int:
    """Bitwise OR of known masks."""
    out = 0
    for m in masks:
        out |= m or 0
    return out


def and_all(masks: list[int | None], full: int) -> int:
    """Bitwise AND of known masks (``full`` for none)."""
    out = full
    for m in masks:
        out &= m if m is not None else full
    return out
